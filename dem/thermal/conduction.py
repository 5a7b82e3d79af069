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

With `drying` off the `_sensible` variants are used (X stays, no plateau). The heat paths
beyond the paper (gas gap, radiation, impacts; `dem.thermal.paths` describes them and packs
their numbers) are added in the same wall exchange and pair exchange. `make_thermal_update`
captures the seven switches as compile-time constants: a switched-off path is removed by
numba, so the paper's variant computes only the Hertz contacts; one disk-cache entry (and one
symbol name) per combination.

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

from dem.contact.geometry import cylinder_radius, pair_radius
from dem.neighbors import build_pairs
from dem.thermal.collisional import touching_pair_conductance, wall_impact_conductance
from dem.thermal.conductance_hertz import hertz_conductance
from dem.thermal.path_geometry import pair_surface_gap, surface_gaps
from dem.thermal.paths import (PATH_COLLISION, PATH_CONTACT, PATH_GAS, PATH_RAD_FREE,
                               PATH_RAD_WALL, PP_CUTOFF, PP_D_LN_L, PP_HALF_L, PP_L_REF,
                               PP_LN_L0, PP_RAD_FREE, PP_RAD_NEAR, PP_RAD_WALL, PP_ROUGH,
                               PP_SKIN, PP_T_REF, PP_Y_SOFT_BB, PP_Y_SOFT_BW)
from dem.thermal.radiation_view import free_surface_beads, radiative_conductance
from reduced import bead
from reduced import vapour as vapour_law
from reduced.compiled import compiled_variant
from reduced.gas_gap_table import (ROW_CAP, ROW_CYLINDER, ROW_PAIR, mean_free_path,
                                   table_conductance)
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
def make_thermal_update(wall: bool, pairs: bool, drying: bool, heated_caps: bool,
                        gas: bool = False, radiation: bool = False, collisional: bool = False,
                        vapour: bool = False, sizes: bool = False):
    """Compile the thermal update for this combination of effects (module docstring); the
    paper's paths are the variant with `gas`, `radiation` and `collisional` off, whose extra
    branches numba removes.

    `sizes`: a polydisperse bed, whose beads have their own dry masses (the law's capacities
    and latent heats per kg of dry matter, at the law's one density): a bead of dry mass
    s_i m_d exchanges with the wall as a law bead through K / s_i, its heat times s_i (exact:
    every piece of the path map depends on K / m only), a pair by the two-mass path map
    (`reduced.bead.pair_exchange_masses`), and its radiating cell is s_i^(2/3) of the law
    bead's. Not with the gas gap or vapour transport (one bead radius in their tables).

    Returns `update(law, tp, pp, G, state, contacts, bed, lists, t_start, dt, sizes)` ->
    `(near_i, near_j, touch_keys)`, the arrays updated in place; the arguments grouped in
    plain tuples (numba types them as fast as separate arguments, unlike named tuples):
    - `law` the packed bead law (`reduced.law`, capacities / S), `tp` from `thermal_params`,
      `pp` from `dem.thermal.paths.path_params`, `G` the gas table
      (`reduced.gas_gap_table.GasGapTable.G`); a path that is off never reads its numbers;
    - `state = (T, X, wall_heat, path_heat, drying_time, primary_time)`;
    - `contacts = (pair_i, pair_j, pair_F_n, wall_F_n)`: the mechanics' pairs and the elastic
      normal forces, `wall_F_n` (N, 2) on cylinder and cap;
    - `bed = (radius, x, v, mass)`: `x`, `v` (N, 3) positions [m] and velocities [m/s];
    - `lists = (near_i, near_j, near_ref, touch_keys, touch_wall)`: the gas list and the
      positions it was built at (NaN: build it now; returned anew after a rebuild, `near_ref`
      updated in place), the previous update's touching pairs (sorted keys i n + j) and wall
      contacts (N, 2; 1 = touching; collisional: a contact not among them is new), the keys
      returned for the next update;
    - `t_start` the interval's start and `dt` its length [s simulated];
    - `sizes = (dry_scale, area_scale)`: each bead's dry mass over the law's m_d and its cross
      section over the law bead's (N,) with `sizes`, else empty arrays (never read)."""
    WALL = bool(wall)
    PAIRS = bool(pairs)
    DRYING = bool(drying)
    GAS = bool(gas)
    RAD = bool(radiation)
    COLL = bool(collisional)
    PATHS = GAS or RAD or COLL
    VAPOUR = bool(vapour) and DRYING  # icy beads sublimate every update, even unheated
    # a heated cap matters to the Hertz contact only with wall conduction, to the other paths
    # by itself: the paper's variants with caps and without wall conduction are one kernel
    CAPS = bool(heated_caps) and (WALL or PATHS)
    SIZES = bool(sizes)
    if SIZES and (GAS or VAPOUR):
        raise ValueError("the gas gap and vapour transport take one bead size so far")

    def update(law, tp, pp, G, state, contacts, bed, lists, t_start, dt, sizes):
        T, X, wall_heat, path_heat, drying_time, primary_time = state
        pair_i, pair_j, pair_F_n, wall_F_n = contacts
        radius, x, v, mass = bed
        near_i, near_j, near_ref, touch_keys, touch_wall = lists
        dry_scale, area_scale = sizes
        n = T.shape[0]
        T_wall = tp[TP_T_WALL]
        lam_wall = tp[TP_LAM_WALL]
        Y_bb = tp[TP_Y_BB]
        Y_bw = tp[TP_Y_BW]
        R_drum = tp[TP_R_DRUM]
        limit = tp[TP_LIMIT]
        half_L = pp[PP_HALF_L]
        cutoff = pp[PP_CUTOFF]
        l_ref = pp[PP_L_REF]
        T_ref = pp[PP_T_REF]
        rough = pp[PP_ROUGH]
        ln_L0 = pp[PP_LN_L0]
        d_ln_L = pp[PP_D_LN_L]
        x_start = np.empty(n)
        lam = np.empty(n)  # conductivities frozen over the interval
        for i in range(n):
            x_start[i] = X[i]
            lam[i] = bead.conductivity(law, X[i])
        surface = np.zeros(n if RAD else 0, np.int64)
        if RAD:
            free_surface_beads(x, radius, R_drum, half_L, surface)
        # ---- wall: Hertz + gas gap + radiation + impacts, one exchange per bead -----------
        if WALL or PATHS or VAPOUR:
            for i in range(n):
                R = radius[i]
                if GAS or RAD:
                    h_cyl, h_cap = surface_gaps(x, i, R, R_drum, half_L)
                else:
                    h_cyl = h_cap = 0.0
                K_c = 0.0
                K_g = 0.0
                K_rw = 0.0
                K_rf = 0.0
                K_k = 0.0
                if WALL or COLL:
                    lam_iw = bead.harmonic_mean(lam[i], lam_wall)
                    # a new contact (collisional) is an impact; else the static Hertz contact
                    F = wall_F_n[i, 0]
                    if F > 0.0:
                        if COLL and touch_wall[i, 0] == 0:
                            K_k += wall_impact_conductance(law, X, lam[i], x, v, mass, radius,
                                                           i, 0, R_drum, half_L, Y_bw,
                                                           pp[PP_Y_SOFT_BW], dt)
                        elif WALL:
                            K_c += hertz_conductance(lam_iw, F, cylinder_radius(R, R_drum), Y_bw)
                    if CAPS:
                        F = wall_F_n[i, 1]
                        if F > 0.0:
                            if COLL and touch_wall[i, 1] == 0:
                                K_k += wall_impact_conductance(law, X, lam[i], x, v, mass,
                                                               radius, i, 1, R_drum, half_L,
                                                               Y_bw, pp[PP_Y_SOFT_BW], dt)
                            elif WALL:
                                K_c += hertz_conductance(lam_iw, F, R, Y_bw)
                    if COLL:
                        touch_wall[i, 0] = 1 if wall_F_n[i, 0] > 0.0 else 0
                        touch_wall[i, 1] = 1 if wall_F_n[i, 1] > 0.0 else 0
                if GAS:
                    l_m = mean_free_path(l_ref, T_ref, 0.5 * (T[i] + T_wall))
                    if h_cyl < cutoff:
                        K_g += table_conductance(G, ROW_CYLINDER, ln_L0, d_ln_L,
                                                 max(h_cyl, 0.0) + l_m + rough)
                    if CAPS and h_cap < cutoff:
                        K_g += table_conductance(G, ROW_CAP, ln_L0, d_ln_L,
                                                 max(h_cap, 0.0) + l_m + rough)
                if RAD:
                    # the wall layer: the centre within one diameter of a heated wall
                    r_near = R if SIZES else pp[PP_RAD_NEAR]
                    near = h_cyl < r_near or (CAPS and h_cap < r_near)
                    if near:
                        K_rw = radiative_conductance(pp[PP_RAD_WALL], T_wall, T[i])
                    elif surface[i] == 1:
                        K_rf = radiative_conductance(pp[PP_RAD_FREE], T_wall, T[i])
                    if SIZES:
                        K_rw *= area_scale[i]
                        K_rf *= area_scale[i]
                # (adding the off paths' zeros leaves K_c bit for bit)
                K = K_c + K_g + K_rw + K_rf + K_k
                if K > 0.0 or VAPOUR:
                    # a bead of s times the law's dry mass is a law bead through K / s, its
                    # heat s times (one size: s = 1, exact)
                    s_i = dry_scale[i] if SIZES else 1.0
                    Tn, Xn, q = vapour_law.exchange_with_wall(law, T[i], X[i], K / s_i, T_wall,
                                                              dt, DRYING, VAPOUR)
                    q *= s_i
                    T[i] = Tn
                    X[i] = Xn
                    wall_heat[i] += q
                    if PATHS and K > 0.0:
                        path_heat[PATH_CONTACT] += q * (K_c / K)
                        path_heat[PATH_GAS] += q * (K_g / K)
                        path_heat[PATH_RAD_WALL] += q * (K_rw / K)
                        path_heat[PATH_RAD_FREE] += q * (K_rf / K)
                        path_heat[PATH_COLLISION] += q * (K_k / K)
        # ---- bead-bead ------------------------------------------------------------------
        # touching pairs come in (i, j) order: one pointer into the previous update's keys
        prev = np.zeros(1, np.int64)  # prev[0]: that pointer
        new_keys = np.empty(pair_i.shape[0] if COLL else 0, np.int64)
        n_new = 0
        if GAS:
            # the gas list holds every pair closer than the cut-off while no two beads have
            # together moved more than its skin since it was built (a NaN reference: never)
            d_max = 0.0
            for i in range(n):
                e0 = x[i, 0] - near_ref[i, 0]
                e1 = x[i, 1] - near_ref[i, 1]
                e2 = x[i, 2] - near_ref[i, 2]
                d = e0 * e0 + e1 * e1 + e2 * e2
                if not d <= d_max:
                    d_max = d
            if not 2.0 * math.sqrt(d_max) < pp[PP_SKIN]:
                lo = np.array([-R_drum, -R_drum, -half_L])
                hi = np.array([R_drum, R_drum, half_L])
                near_i, near_j = build_pairs(x, radius, cutoff + pp[PP_SKIN], lo, hi)
                near_ref[:, :] = x
            m = 0
            P = pair_i.shape[0]
            for k in range(near_i.shape[0]):
                i = near_i[k]
                j = near_j[k]
                h = pair_surface_gap(x, radius, i, j)
                if not h < cutoff:
                    continue
                K = table_conductance(G, ROW_PAIR, ln_L0, d_ln_L,
                                      max(h, 0.0)
                                      + mean_free_path(l_ref, T_ref, 0.5 * (T[i] + T[j]))
                                      + rough)
                if PAIRS or COLL:
                    while m < P and (pair_i[m] < i or (pair_i[m] == i and pair_j[m] < j)):
                        m += 1
                    if m < P and pair_i[m] == i and pair_j[m] == j and pair_F_n[m] > 0.0:
                        K += touching_pair_conductance(
                            law, X, lam, bed, i, j, pair_F_n[m], Y_bb, pp[PP_Y_SOFT_BB],
                            (touch_keys, prev, new_keys), n_new, dt, PAIRS, COLL)
                        n_new += 1
                T[i], X[i], T[j], X[j], _ = vapour_law.exchange_between(
                    law, T[i], X[i], T[j], X[j], K, dt, DRYING, VAPOUR)
        elif PAIRS or COLL:
            for k in range(pair_i.shape[0]):
                F = pair_F_n[k]
                if F <= 0.0:
                    continue
                i = pair_i[k]
                j = pair_j[k]
                if COLL:
                    K = touching_pair_conductance(
                        law, X, lam, bed, i, j, F, Y_bb, pp[PP_Y_SOFT_BB],
                        (touch_keys, prev, new_keys), n_new, dt, PAIRS, COLL)
                    n_new += 1
                else:
                    K = hertz_conductance(bead.harmonic_mean(lam[i], lam[j]), F,
                                          pair_radius(radius[i], radius[j]), Y_bb)
                if K > 0.0 and SIZES:
                    m_d = law[M_D]
                    T[i], X[i], T[j], X[j], _ = bead.exchange_between_masses(
                        law, m_d * dry_scale[i], m_d * dry_scale[j], T[i], X[i], T[j], X[j],
                        K, dt, DRYING)
                elif K > 0.0:
                    T[i], X[i], T[j], X[j], _ = vapour_law.exchange_between(
                        law, T[i], X[i], T[j], X[j], K, dt, DRYING, VAPOUR)
        if DRYING:
            record_crossings(law, limit, x_start, X, drying_time, primary_time, t_start, dt)
        if COLL:
            return near_i, near_j, new_keys[:n_new].copy()
        return near_i, near_j, touch_keys

    flags = [("w", WALL), ("p", PAIRS), ("d", DRYING), ("c", CAPS)]
    if PATHS:
        flags += [("g", GAS), ("r", RAD), ("k", COLL)]
    if VAPOUR:
        flags += [("v", True)]
    if SIZES:
        flags += [("s", True)]
    return compiled_variant(update, "thermal_update", flags)


@njit(cache=True)
def record_crossings(law, limit, x_start, X, drying_time, primary_time, t_start, dt):
    """First crossings of the water-content limit and of X_des (ice gone) within the interval
    [t_start, t_start + dt], interpolated linearly in X from `x_start` to `X` (as
    `reduced.bead.first_crossings`, the rule of the reduced kernels); times stay NaN until then."""
    bead.first_crossings(x_start, X, limit, law[X_DES], t_start, dt, drying_time, primary_time)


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
