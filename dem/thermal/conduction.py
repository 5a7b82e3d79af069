"""The DEM's thermal update: contact conduction and each bead's drying (docs/model.md §1-2).

Operator splitting. The mechanics run `n_th` steps; then `update` moves every bead's heat and
water over that interval `dt_th = n_th dt` with the contacts of that moment held fixed (the
elastic normal forces of the last mechanical step). Each contact's conductance is the static
Hertz one with the real modulus (`dem.thermal.conductance_hertz`), its coefficients (bead
conductivities) frozen at the start of the interval, as in the reduced model's kernel:

1. wall: a bead touching the cylinder (and, when heated, an end cap) exchanges heat with the
   wall at fixed `T_wall` through the sum of its wall conductances, by the piecewise-exact path
   map `reduced.bead.exchange_fixed` (sensible / plateau / isobar pieces, split where one ends:
   no overshoot of a stage switch for any conductance or interval). The heat is added to the
   bead's wall-heat ledger;
2. bead-bead: each touching pair exchanges heat by the exact two-body path map
   `reduced.bead.pair_exchange` (pairs in list order; the heat one bead gains the other loses,
   so the ledger is untouched);
3. first crossings of the water-content limit and of X_des (ice gone), interpolated linearly
   in X within the interval (as `reduced.kernel`).

With `drying` off the `_sensible` variants are used (X stays, no plateau). `make_thermal_update`
captures the four switches as compile-time constants: a switched-off path is removed by numba,
one disk-cache entry (and one symbol name) per combination.

The held-contact approximation needs `dt_th` short against the contact episodes that carry the
heat (lasting contacts: 10 ms - s) and against no thermal time, since each piece is exact.
Short impacts (~0.5 ms at 25 MPa) are sampled with probability proportional to their duration,
which keeps the time integral of K unbiased.
"""
from __future__ import annotations

import math
from functools import lru_cache

import numpy as np
from numba import njit

from dem.thermal.conductance_hertz import hertz_conductance
from reduced import bead
from reduced.kernel import first_crossings
from reduced.law import M_D, X_DES

# layout of the thermal parameter array `tp`
TP_T_WALL = 0  # [K] wall (cylinder, heated caps) temperature
TP_LAM_WALL = 1  # [W/(m K)] wall conductivity
TP_Y_BB = 2  # [Pa] REAL effective modulus bead-bead
TP_Y_BW = 3  # [Pa] REAL effective modulus bead-wall
TP_R_DRUM = 4  # [m] drum inner radius
TP_LIMIT = 5  # water-content limit [kg/kg]
TP_SIZE = 6


def thermal_params(*, T_wall: float, lam_wall: float, Y_real_bead_bead: float,
                   Y_real_bead_wall: float, R_drum: float, limit: float) -> np.ndarray:
    """Pack the thermal update's numbers (SI) into the array `tp`."""
    tp = np.zeros(TP_SIZE)
    tp[TP_T_WALL] = T_wall
    tp[TP_LAM_WALL] = lam_wall
    tp[TP_Y_BB] = Y_real_bead_bead
    tp[TP_Y_BW] = Y_real_bead_wall
    tp[TP_R_DRUM] = R_drum
    tp[TP_LIMIT] = limit
    return tp


@lru_cache(maxsize=None)
def make_thermal_update(wall: bool, pairs: bool, drying: bool, heated_caps: bool):
    """Compile the thermal update for this combination of effects (module docstring).

    Returns `update(law, tp, T, X, wall_heat, drying_time, primary_time, pair_i, pair_j,
    pair_F_n, wall_F_n, radius, t_start, dt)`: arrays updated in place; `law` is the packed
    bead law (`reduced.law`, capacities / S), `tp` from `thermal_params`, `wall_F_n` (N, 2) the
    elastic normal forces on cylinder and cap, `t_start` the interval's start and `dt` its
    length [s simulated]."""
    WALL = bool(wall)
    PAIRS = bool(pairs)
    DRYING = bool(drying)
    CAPS = bool(heated_caps) and WALL

    def update(law, tp, T, X, wall_heat, drying_time, primary_time, pair_i, pair_j, pair_F_n,
               wall_F_n, radius, t_start, dt):
        n = T.shape[0]
        T_wall = tp[TP_T_WALL]
        lam_wall = tp[TP_LAM_WALL]
        Y_bb = tp[TP_Y_BB]
        Y_bw = tp[TP_Y_BW]
        R_drum = tp[TP_R_DRUM]
        limit = tp[TP_LIMIT]
        x_start = np.empty(n)
        lam = np.empty(n)  # conductivities frozen over the interval
        for i in range(n):
            x_start[i] = X[i]
            lam[i] = bead.conductivity(law, X[i])
        if WALL:
            for i in range(n):
                R = radius[i]
                lam_iw = bead.harmonic_mean(lam[i], lam_wall)
                K = 0.0
                F = wall_F_n[i, 0]
                if F > 0.0:
                    K += hertz_conductance(lam_iw, F, R * math.sqrt(R_drum / (R_drum - R)), Y_bw)
                if CAPS:
                    F = wall_F_n[i, 1]
                    if F > 0.0:
                        K += hertz_conductance(lam_iw, F, R, Y_bw)
                if K > 0.0:
                    if DRYING:
                        Tn, Xn, q = bead.exchange_fixed(law, T[i], X[i], K, T_wall, dt)
                    else:
                        Tn, Xn, q = bead.exchange_fixed_sensible(law, T[i], X[i], K, T_wall, dt)
                    T[i] = Tn
                    X[i] = Xn
                    wall_heat[i] += q
        if PAIRS:
            for k in range(pair_i.shape[0]):
                F = pair_F_n[k]
                if F <= 0.0:
                    continue
                i = pair_i[k]
                j = pair_j[k]
                R_eff = radius[i] * radius[j] / (radius[i] + radius[j])
                K = hertz_conductance(bead.harmonic_mean(lam[i], lam[j]), F, R_eff, Y_bb)
                if DRYING:
                    a, b_, c, d, q = bead.pair_exchange(law, T[i], X[i], T[j], X[j], K, dt)
                else:
                    a, b_, c, d, q = bead.pair_exchange_sensible(law, T[i], X[i], T[j], X[j],
                                                                 K, dt)
                T[i] = a
                X[i] = b_
                T[j] = c
                X[j] = d
        if DRYING:
            record_crossings(law, limit, x_start, X, drying_time, primary_time, t_start, dt)

    # one symbol name per variant (numba names cached symbols after the qualname; see dem.step)
    name = "thermal_update_" + "_".join(
        f"{f}{int(v)}" for f, v in zip(("w", "p", "d", "c"), (WALL, PAIRS, DRYING, CAPS)))
    update.__name__ = name
    update.__qualname__ = name
    return njit(cache=True)(update)


@njit(cache=True)
def record_crossings(law, limit, x_start, X, drying_time, primary_time, t_start, dt):
    """First crossings of the water-content limit and of X_des (ice gone) within the interval
    [t_start, t_start + dt], interpolated linearly in X from `x_start` to `X` (as
    `reduced.kernel.first_crossings`, the same rule); times stay NaN until then."""
    first_crossings(x_start, X, limit, law[X_DES], t_start, dt, drying_time, primary_time)


@njit(cache=True)
def stages(law, T, X, out):
    """Stage code (docs/model.md §1) of every bead into `out` (int8)."""
    for i in range(T.shape[0]):
        out[i] = bead.stage(law, T[i], X[i])


@njit(cache=True)
def stored_heats(law, T, X, out):
    """Stored heat of every bead m_d h(T, X) [J per bead, simulated units] into `out`."""
    m = law[M_D]
    for i in range(T.shape[0]):
        out[i] = m * bead.stored_heat(law, T[i], X[i])
