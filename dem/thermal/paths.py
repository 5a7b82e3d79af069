"""The thermal DEM update with the heat paths beyond the paper: gas-gap conduction, wall
radiation and collisional conduction (docs/model.md §5), beside the static Hertz contacts of
`dem.thermal.conduction`.

Used only when a scene switches on `gas_conduction`, `radiation` or `collisional_conduction`;
otherwise the run keeps `dem.thermal.conduction.make_thermal_update`'s kernel, so a scene
without them compiles and computes exactly the paper's kernel. `make_paths_update` captures the seven switches as
compile-time constants (a switched-off path is removed by numba; one symbol name per variant).
Operator splitting and the held contacts are those of `dem.thermal.conduction`; per interval:

1. wall: every bead's conductances to the wall at ``T_wall`` are summed and exchanged in one
   piecewise-exact step (`reduced.bead.exchange_fixed`):
   - Hertz contact ``2 lam_iw a(F_n)`` (wall_conduction; cylinder and heated caps);
   - gas gap (gas_conduction): the lens integral ``G(h + l(T_m) + delta)`` of a bead whose
     surface is within the cut-off of the cylinder (or a heated cap), ``h`` its surface gap
     (0 when it touches), ``T_m = (T_i + T_wall)/2`` (`reduced.gas_gap_table`);
   - radiation (radiation): ``K_rad`` of the wall layer or the free surface
     (`dem.thermal.radiation_view`);
   - collisional (collisional_conduction): a wall contact that did not touch at the previous
     update is an impact: Sun & Chen's heat with the real modulus, sampled
     (`dem.thermal.collisional`), instead of its static Hertz conductance for this interval.
   The heat goes to the bead's wall-heat ledger and is split over the paths in proportion to
   their conductances (they share the driving difference) into ``path_heat`` =
   [Hertz contact, gas gap, radiation to the wall layer, to the free surface, impacts];
2. bead-bead: with gas conduction, every pair whose surfaces are less than the cut-off apart
   exchanges through ``G_pair(h + l(T_ij) + delta)`` plus, when touching and bead_conduction
   is on, its Hertz conductance, in one exact two-body step
   (`reduced.bead.pair_exchange`); without gas the touching pairs of the Verlet list as in
   `dem.thermal.conduction`. The near pairs come from a Verlet list of the gas path's own
   (pairs closer than cutoff + `skin` when built by `dem.neighbors.build_pairs`; rebuilt once
   two beads may together have moved `skin` since, so it always holds every pair closer than
   the cut-off; the mechanics' list does not guarantee that). Only the pairs closer than the
   cut-off exchange, in (i, j) order, whenever the list was built: a run's result does not
   depend on the list's history (a resumed run rebuilds it). One merge with the mechanics'
   (sorted) list finds each touching pair's force. A touching pair that is new since the
   previous update exchanges its sampled impact heat instead of its Hertz conductance
   (collisional);
3. first crossings of the limit and of X_des (`dem.thermal.conduction.record_crossings`).

A table or a coefficient of a path that is off is never read (pass zeros).
"""
from __future__ import annotations

import math
from functools import lru_cache

import numpy as np
from numba import njit

from dem.neighbors import build_pairs
from dem.thermal.collisional import touching_pair_conductance, wall_impact_conductance
from dem.thermal.conductance_hertz import hertz_conductance
from dem.thermal.conduction import (TP_LAM_WALL, TP_LIMIT, TP_R_DRUM, TP_T_WALL, TP_Y_BB,
                                    TP_Y_BW, record_crossings)
from reduced.gas_gap_table import (ROW_CAP, ROW_CYLINDER, ROW_PAIR, mean_free_path,
                                       table_conductance)
from dem.thermal.path_geometry import pair_surface_gap, surface_gaps
from dem.thermal.radiation_view import free_surface_beads, radiative_conductance
from reduced import bead

# layout of the path parameter array `pp`
PP_HALF_L = 0  # [m] half the drum length
PP_CUTOFF = 1  # [m] surface gap beyond which a pair or a bead-wall gap carries no gas
PP_L_REF = 2  # [m] modified mean free path at PP_T_REF
PP_T_REF = 3  # [K]
PP_ROUGH = 4  # [m] roughness delta
PP_LN_L0 = 5  # ln of the table's first node [ln m]
PP_D_LN_L = 6  # node spacing in ln L
PP_RAD_WALL = 7  # [W/K^4] sigma eps_WS A_cell of a wall-layer bead
PP_RAD_FREE = 8  # [W/K^4] sigma eps_s A_cell of a free-surface bead
PP_RAD_NEAR = 9  # [m] surface gap below which a bead belongs to the wall layer
PP_SKIN = 10  # [m] skin of the gas list (pairs closer than cutoff + skin at its build)
PP_Y_SOFT_BB = 11  # [Pa] effective modulus the mechanics use, bead-bead (collisional)
PP_Y_SOFT_BW = 12  # [Pa] the same, bead-wall
PP_SIZE = 13

#: indices of `path_heat`
PATH_CONTACT, PATH_GAS, PATH_RAD_WALL, PATH_RAD_FREE, PATH_COLLISION = 0, 1, 2, 3, 4
PATH_NAMES = ("contact", "gas_gap", "radiation_wall_layer", "radiation_free_surface",
              "collisional")


def path_params(*, half_length: float, cutoff: float = 0.0, l_ref: float = 0.0,
                T_ref: float = 1.0, roughness: float = 0.0, ln_L0: float = 0.0,
                d_ln_L: float = 1.0, rad_wall: float = 0.0, rad_free: float = 0.0,
                rad_near: float = 0.0, skin: float = 0.0, Y_soft_bead_bead: float = 0.0,
                Y_soft_bead_wall: float = 0.0) -> np.ndarray:
    """Pack the path parameters (SI) into the array `pp`."""
    pp = np.zeros(PP_SIZE)
    pp[PP_HALF_L] = half_length
    pp[PP_CUTOFF] = cutoff
    pp[PP_L_REF] = l_ref
    pp[PP_T_REF] = T_ref
    pp[PP_ROUGH] = roughness
    pp[PP_LN_L0] = ln_L0
    pp[PP_D_LN_L] = d_ln_L
    pp[PP_RAD_WALL] = rad_wall
    pp[PP_RAD_FREE] = rad_free
    pp[PP_RAD_NEAR] = rad_near
    pp[PP_SKIN] = skin
    pp[PP_Y_SOFT_BB] = Y_soft_bead_bead
    pp[PP_Y_SOFT_BW] = Y_soft_bead_wall
    return pp


@lru_cache(maxsize=None)
def make_paths_update(wall: bool, pairs: bool, drying: bool, heated_caps: bool, gas: bool,
                      radiation: bool, collisional: bool = False):
    """Compile the update for this combination (module docstring).

    Returns `update(law, tp, pp, G, T, X, wall_heat, path_heat, drying_time, primary_time,
    pair_i, pair_j, pair_F_n, wall_F_n, radius, x, v, mass, near_i, near_j, near_ref,
    touch_keys, touch_wall, t_start, dt)` -> `(near_i, near_j, touch_keys)`: `tp` from
    `dem.thermal.conduction.thermal_params`, `pp` from `path_params`, `G` the gas table
    (`reduced.gas_gap_table.GasGapTable.G`), `x`, `v` (N, 3) positions [m] and velocities
    [m/s], `mass` [kg]; `near_i, near_j, near_ref` the gas list and the positions it was built
    at (NaN: build it now), returned anew after a rebuild (`near_ref` updated in place);
    `touch_keys` (sorted i n + j) and `touch_wall` (N, 2; 1 = touching) the contacts of the
    previous update (collisional: a contact not among them is new), returned / updated for
    the next; arrays updated in place."""
    WALL = bool(wall)
    PAIRS = bool(pairs)
    DRYING = bool(drying)
    CAPS = bool(heated_caps)
    GAS = bool(gas)
    RAD = bool(radiation)
    COLL = bool(collisional)

    def update(law, tp, pp, G, T, X, wall_heat, path_heat, drying_time, primary_time, pair_i,
               pair_j, pair_F_n, wall_F_n, radius, x, v, mass, near_i, near_j, near_ref,
               touch_keys, touch_wall, t_start, dt):
        n = T.shape[0]
        T_wall = tp[TP_T_WALL]
        lam_wall = tp[TP_LAM_WALL]
        R_drum = tp[TP_R_DRUM]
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
        surface = np.zeros(n, np.int64)
        if RAD:
            free_surface_beads(x, radius, R_drum, half_L, surface)
        # ---- wall: Hertz + gas gap + radiation, one exchange per bead ----------------------
        for i in range(n):
            R = radius[i]
            h_cyl, h_cap = surface_gaps(x, i, R, R_drum, half_L)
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
                        K_k += wall_impact_conductance(law, X, lam[i], x, v, mass, radius, i, 0,
                                                       R_drum, half_L, tp[TP_Y_BW],
                                                       pp[PP_Y_SOFT_BW], dt)
                    elif WALL:
                        K_c += hertz_conductance(lam_iw, F, R * math.sqrt(R_drum / (R_drum - R)),
                                                 tp[TP_Y_BW])
                if CAPS:
                    F = wall_F_n[i, 1]
                    if F > 0.0:
                        if COLL and touch_wall[i, 1] == 0:
                            K_k += wall_impact_conductance(law, X, lam[i], x, v, mass, radius,
                                                           i, 1, R_drum, half_L, tp[TP_Y_BW],
                                                           pp[PP_Y_SOFT_BW], dt)
                        elif WALL:
                            K_c += hertz_conductance(lam_iw, F, R, tp[TP_Y_BW])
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
                near = h_cyl < pp[PP_RAD_NEAR] or (CAPS and h_cap < pp[PP_RAD_NEAR])
                if near:
                    K_rw = radiative_conductance(pp[PP_RAD_WALL], T_wall, T[i])
                elif surface[i] == 1:
                    K_rf = radiative_conductance(pp[PP_RAD_FREE], T_wall, T[i])
            K = K_c + K_g + K_rw + K_rf + K_k
            if K > 0.0:
                if DRYING:
                    Tn, Xn, q = bead.exchange_fixed(law, T[i], X[i], K, T_wall, dt)
                else:
                    Tn, Xn, q = bead.exchange_fixed_sensible(law, T[i], X[i], K, T_wall, dt)
                T[i] = Tn
                X[i] = Xn
                wall_heat[i] += q
                path_heat[0] += q * (K_c / K)
                path_heat[1] += q * (K_g / K)
                path_heat[2] += q * (K_rw / K)
                path_heat[3] += q * (K_rf / K)
                path_heat[4] += q * (K_k / K)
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
                            law, X, lam, x, v, mass, radius, i, j, pair_F_n[m], tp[TP_Y_BB],
                            pp[PP_Y_SOFT_BB], touch_keys, prev, new_keys, n_new, dt, PAIRS, COLL)
                        n_new += 1
                _pair_step(law, T, X, i, j, K, dt, DRYING)
        elif PAIRS or COLL:
            for k in range(pair_i.shape[0]):
                F = pair_F_n[k]
                if F <= 0.0:
                    continue
                i = pair_i[k]
                j = pair_j[k]
                if COLL:
                    K = touching_pair_conductance(
                        law, X, lam, x, v, mass, radius, i, j, F, tp[TP_Y_BB], pp[PP_Y_SOFT_BB],
                        touch_keys, prev, new_keys, n_new, dt, PAIRS, COLL)
                    n_new += 1
                else:
                    R_eff = radius[i] * radius[j] / (radius[i] + radius[j])
                    K = hertz_conductance(bead.harmonic_mean(lam[i], lam[j]), F, R_eff,
                                          tp[TP_Y_BB])
                if K > 0.0:
                    _pair_step(law, T, X, i, j, K, dt, DRYING)
        if DRYING:
            record_crossings(law, tp[TP_LIMIT], x_start, X, drying_time, primary_time,
                             t_start, dt)
        if COLL:
            return near_i, near_j, new_keys[:n_new].copy()
        return near_i, near_j, touch_keys

    name = "thermal_paths_" + "_".join(
        f"{f}{int(s)}" for f, s in zip(("w", "p", "d", "c", "g", "r", "k"),
                                       (WALL, PAIRS, DRYING, CAPS, GAS, RAD, COLL)))
    update.__name__ = name
    update.__qualname__ = name
    return njit(cache=True)(update)


@njit(cache=True)
def _pair_step(law, T, X, i, j, K, dt, drying):
    """One exact two-body exchange of beads i and j through K over dt (in place)."""
    if drying:
        a, b_, c, d, q = bead.pair_exchange(law, T[i], X[i], T[j], X[j], K, dt)
    else:
        a, b_, c, d, q = bead.pair_exchange_sensible(law, T[i], X[i], T[j], X[j], K, dt)
    T[i] = a
    X[i] = b_
    T[j] = c
    X[j] = d
