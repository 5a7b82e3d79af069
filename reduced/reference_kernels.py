"""Numba kernels of the reference solver: contact heat flows, stage-wise rates, switch functions
and a column-grouped difference-quotient Jacobian (docs/model.md §1-2, `reduced.history`).

State vector of `n` beads: `y = [s_0..s_{n-1}, X_0..X_{n-1}, W]` with `s = T - T_sub` [K] (so
that the tolerances act on the small deviations near the plateau), `W` the cumulative heat the
wall delivered (scaled J). Every `T` argument below is such an `s`, and `T_wall` is
`T_wall - T_sub`: only differences of temperature enter the heat flows. The discrete stage of
each bead is an argument (frozen between events), so every rate here is smooth within one stage
and one history step.
"""
from __future__ import annotations

import numpy as np
from numba import njit

from reduced.history import FIXED
from reduced.reference_law import DESORPTION, HEATING, SUBLIMATION
from reduced.law import (
    C_DES, C_DRY, C_ICE, C_W, DH_SUB, DH_TOT, DRYING, EPS_DRY, LAM_DRY, LAM_ICE, M_D, RHO_ICE,
    V_BEAD, X_DES, X_INI,
)

# Hysteresis of the switches back onto a boundary [K]: a bead in a cooling stage (1, 4) reaches
# its plateau or isobar only this far beyond it. A bead that has come to the temperature of what
# it touches right on its boundary then stays in the stage it is in, instead of switching at
# every wobble of its state: rounding (~1e-14 K at 50 K) and, on the GMRES path, the inexact
# Newton solves (a stiff pair at the wall temperature on its isobar wobbled by ~1e-10 K and
# chattered with a 1e-12 K margin). On the isobar, far from T_sub, the margin grows with the
# solver's relative error allowance there: ENTRY_MARGIN_REL rtol |T_iso - T_sub| more (GMRES
# drops Newton corrections below its tolerance, a fraction of rtol |s|: ~1e-9 K at 47 K). The
# excursions allowed, 1e-10 K with ice above T_sub, 5e-8 K above the isobar at 47 K (C_des
# times that in X), are far below every tolerance on T and X; and the re-entry is a flash,
# with the stored heat kept (`reference_switching`).
ENTRY_MARGIN_T = 1e-10
ENTRY_MARGIN_REL = 0.1


@njit(cache=True)
def _harmonic_mean(a, b):
    s = a + b
    return 2.0 * a * b / s if s > 0.0 else 0.0


@njit(cache=True)
def contact_heat_inflow(law, T, X, g_wall, wall_mode, lam_wall, T_wall, pi, pj, pg, Q, K_wall,
                        K_sum, lam, size):
    """`Q_i = Σ_j K_ij (T_j - T_i) + K_w,i (T_wall - T_i)` [W] (docs/model.md §1-2).

    Bead conductivity `λ_i = (1 - ε) λ_dry + φ_i λ_ice`, `φ_i = min(ε, X_i m_d/(ρ_ice V))`;
    contact-size factor `s_i = ((1 + X_i)/(1 + X_ini))^(1/3)`; wall `K = λ_iw s_i g` (GEOMETRY)
    or `K = g` (FIXED); pairs `K = λ_ij (s_i + s_j)/2 g`; λ_ab harmonic means.
    Fills `Q`, `K_wall`, `K_sum` (all of a bead's conductances) and the work arrays `lam`, `size`.
    """
    n = T.size
    eps = law[EPS_DRY]
    for i in range(n):
        phi = min(eps, X[i] * law[M_D] / (law[RHO_ICE] * law[V_BEAD]))
        lam[i] = (1.0 - eps) * law[LAM_DRY] + phi * law[LAM_ICE]
        size[i] = np.cbrt((1.0 + X[i]) / (1.0 + law[X_INI]))
        if wall_mode == FIXED:
            k = g_wall[i]
        else:
            k = _harmonic_mean(lam[i], lam_wall) * size[i] * g_wall[i]
        K_wall[i] = k
        K_sum[i] = k
        Q[i] = k * (T_wall - T[i])
    for p in range(pi.size):
        i = pi[p]
        j = pj[p]
        k = _harmonic_mean(lam[i], lam[j]) * 0.5 * (size[i] + size[j]) * pg[p]
        f = k * (T[j] - T[i])
        K_sum[i] += k
        K_sum[j] += k
        Q[i] += f
        Q[j] -= f


@njit(cache=True)
def bead_rates(y, yp, stage, law, g_wall, wall_mode, lam_wall, T_wall, pi, pj, pg, work):
    """Right-hand side `dy/dt` for frozen stages (docs/model.md §1 table).

    1: `m_d (c_dry + X c_ice) dT/dt = Q`, `dX/dt = 0`;  2: `dT/dt = 0`, `-m_d Δh_sub dX/dt = Q`;
    3: `m_d c_app dT/dt = Q`, `dX/dt = -C_des dT/dt`;   4: `m_d (c_dry + X c_w) dT/dt = Q`.
    Drying off: sensible with the current capacity, `dX/dt = 0`. `dW/dt = Σ K_w,i (T_wall - T_i)`.
    """
    n = stage.size
    T = y[:n]
    X = y[n:2 * n]
    Q = work[0]
    K_wall = work[1]
    contact_heat_inflow(law, T, X, g_wall, wall_mode, lam_wall, T_wall, pi, pj, pg, Q, K_wall,
                        work[4], work[2], work[3])
    m = law[M_D]
    wall = 0.0
    for i in range(n):
        wall += K_wall[i] * (T_wall - T[i])
        st = stage[i]
        dT = 0.0
        dX = 0.0
        if law[DRYING] == 0.0:
            if X[i] > law[X_DES]:
                dT = Q[i] / (m * (law[C_DRY] + X[i] * law[C_ICE]))
            else:
                dT = Q[i] / (m * (law[C_DRY] + X[i] * law[C_W]))
        elif st == HEATING:
            dT = Q[i] / (m * (law[C_DRY] + X[i] * law[C_ICE]))
        elif st == SUBLIMATION:
            dX = -Q[i] / (m * law[DH_SUB])
        elif st == DESORPTION:
            c_app = law[C_DRY] + X[i] * law[C_W] + law[C_DES] * law[DH_TOT]
            dT = Q[i] / (m * c_app)
            dX = -law[C_DES] * dT
        else:
            dT = Q[i] / (m * (law[C_DRY] + X[i] * law[C_W]))
        yp[i] = dT
        yp[n + i] = dX
    yp[2 * n] = wall


@njit(cache=True)
def stage_switch_functions(y, e, stage, law, g_wall, wall_mode, lam_wall, T_wall, pi, pj, pg,
                           work, margin_rel, limit, watch):
    """Root functions, two per bead, each falling through zero where its stage ends.

    1: `T_sub + δ - T` (reaches the plateau); 2: `Q` (loses heat -> 1) and `X - X_des` (ice
    gone -> 3); 3: `Q` (loses heat -> 4) and `X` (dry: the isobar ends -> 4); 4:
    `T_iso(X) + δ - T` (heats up to its isobar -> 3; none once dry), or with `C_des = 0` and
    `X = X_des` (on the vertical isobar) `δ K_sum - Q` (gains heat again -> 3); `δ` is the
    hysteresis `ENTRY_MARGIN_T`, on the isobar plus `margin_rel |T_iso - T_sub|`
    (`margin_rel = ENTRY_MARGIN_REL rtol`).
    Inactive slots hold 1, exact zeros are reported as +1e-300, and so do the heat-sign
    functions of a bead without any contact in this step (its `Q` is identically zero: nothing
    can switch). When `e` has `3n` slots, `e[2n + i] = X_i - limit` for the beads still
    watched (`watch[i] != 0`): their first crossing of the water-content limit.
    """
    n = stage.size
    T = y[:n]
    X = y[n:2 * n]
    Q = work[0]
    K_sum = work[4]
    contact_heat_inflow(law, T, X, g_wall, wall_mode, lam_wall, T_wall, pi, pj, pg, Q, work[1],
                        K_sum, work[2], work[3])
    for i in range(n):
        e[2 * i] = 1.0
        e[2 * i + 1] = 1.0
        st = stage[i]
        isolated = K_sum[i] == 0.0
        if st == HEATING:
            e[2 * i] = ENTRY_MARGIN_T - T[i]
        elif st == SUBLIMATION:
            e[2 * i] = 1.0 if isolated else Q[i]
            e[2 * i + 1] = X[i] - law[X_DES]
        elif st == DESORPTION:
            e[2 * i] = 1.0 if isolated else Q[i]
            if law[C_DES] > 0.0:
                e[2 * i + 1] = X[i]  # the isobar's dry end
        elif law[C_DES] > 0.0:
            if X[i] > 0.0:
                s_iso = (law[X_DES] - X[i]) / law[C_DES]
                e[2 * i] = s_iso + ENTRY_MARGIN_T + margin_rel * abs(s_iso) - T[i]
        elif X[i] >= law[X_DES] and not isolated:
            e[2 * i] = ENTRY_MARGIN_T * K_sum[i] - Q[i]
        # A bead just moved onto a boundary sits exactly at the zero of its new stage's function;
        # count that as inside the stage (CVODE would otherwise find it "identically zero" and
        # warn). Only a later fall below zero is a switch (direction -1).
        for q in range(2 * i, 2 * i + 2):
            if e[q] == 0.0:
                e[q] = 1e-300
    if e.size > 2 * n:
        for i in range(n):
            e[2 * n + i] = X[i] - limit if watch[i] != 0 else 1.0


@njit(cache=True)
def distance2_colouring(n, adj_ptr, adj):
    """Greedy colouring of beads so that no two of one colour share a neighbour or touch.

    Columns `T_j` (and `X_j`) of the Jacobian touch rows of `j` and its partners only, so all
    beads of one colour can be perturbed in one rhs call. Returns (n_colours, colour).
    """
    colour = -np.ones(n, dtype=np.int64)
    mark = -np.ones(n + 1, dtype=np.int64)
    n_colours = 0
    for j in range(n):
        for a in range(adj_ptr[j], adj_ptr[j + 1]):
            u = adj[a]
            if colour[u] >= 0:
                mark[colour[u]] = j
            for b in range(adj_ptr[u], adj_ptr[u + 1]):
                v = adj[b]
                if v != j and colour[v] >= 0:
                    mark[colour[v]] = j
        c = 0
        while mark[c] == j:
            c += 1
        colour[j] = c
        if c + 1 > n_colours:
            n_colours = c + 1
    return n_colours, colour


@njit(cache=True)
def grouped_dq_jacobian(y, f0, system, work, group_ptr, group_beads, indptr, indices, data,
                        y_tmp, f_tmp):
    """Difference-quotient Jacobian on the CSC pattern `indptr, indices`, filling `data`.

    Columns `T_j` then `X_j`, perturbed a colour group at a time with the very rates of
    `bead_rates`; the row of `W` (which feeds back into nothing) keeps only its zero diagonal.
    `system = (stage, law, g_wall, wall_mode, lam_wall, T_wall, pi, pj, pg)`: `bead_rates`'s
    arguments after the state, one plain tuple.
    """
    stage, law, g_wall, wall_mode, lam_wall, T_wall, pi, pj, pg = system
    n = stage.size
    srur = np.sqrt(np.finfo(np.float64).eps)
    inc = np.empty(n)
    for k in range(indptr[-1]):
        data[k] = 0.0
    for c in range(group_ptr.size - 1):
        for comp in range(2):
            for q in range(y.size):
                y_tmp[q] = y[q]
            for g in range(group_ptr[c], group_ptr[c + 1]):
                j = group_beads[g]
                col = comp * n + j
                typical = 1.0 if comp == 0 else 1e-3
                h = srur * max(abs(y[col]), typical)
                y_tmp[col] = y[col] + h
                inc[j] = y_tmp[col] - y[col]
            bead_rates(y_tmp, f_tmp, stage, law, g_wall, wall_mode, lam_wall, T_wall, pi, pj, pg,
                       work)
            for g in range(group_ptr[c], group_ptr[c + 1]):
                j = group_beads[g]
                col = comp * n + j
                for k in range(indptr[col], indptr[col + 1]):
                    r = indices[k]
                    if r < 2 * n:
                        data[k] = (f_tmp[r] - f0[r]) / inc[j]


@njit(cache=True)
def heat_coupling(y, stage, law, g_wall, wall_mode, lam_wall, T_wall, pi, pj, pg, work, k_pair,
                  f_T, f_X):
    """The temperature columns of the Jacobian, as conductances and stage factors.

    `∂Q_i/∂T_j = K_ij` (pair `p`: `k_pair[p]`), `∂Q_i/∂T_i = -K_sum,i` (all of the bead's
    conductances, in `work[4]`; the wall's `K_w,i` in `work[1]`), so that
    `∂(dT_i/dt)/∂T_j = f_T,i ∂Q_i/∂T_j` and `∂(dX_i/dt)/∂T_j = f_X,i ∂Q_i/∂T_j` with the
    stage's factors of `bead_rates` (1: `f_T = 1/(m_d c1)`; 2: `f_X = -1/(m_d Δh_sub)`; 3:
    `f_T = 1/(m_d c_app)`, `f_X = -C_des f_T`; 4: `f_T = 1/(m_d c4)`). The X-derivatives
    (capacities and conductivities change with X) are left out: this is a preconditioner for
    GMRES, which makes up the rest.
    """
    n = stage.size
    T = y[:n]
    X = y[n:2 * n]
    lam = work[2]
    size = work[3]
    contact_heat_inflow(law, T, X, g_wall, wall_mode, lam_wall, T_wall, pi, pj, pg, work[0],
                        work[1], work[4], lam, size)
    for p in range(pi.size):
        i = pi[p]
        j = pj[p]
        k_pair[p] = _harmonic_mean(lam[i], lam[j]) * 0.5 * (size[i] + size[j]) * pg[p]
    m = law[M_D]
    for i in range(n):
        st = stage[i]
        ft = 0.0
        fx = 0.0
        if law[DRYING] == 0.0:
            if X[i] > law[X_DES]:
                ft = 1.0 / (m * (law[C_DRY] + X[i] * law[C_ICE]))
            else:
                ft = 1.0 / (m * (law[C_DRY] + X[i] * law[C_W]))
        elif st == HEATING:
            ft = 1.0 / (m * (law[C_DRY] + X[i] * law[C_ICE]))
        elif st == SUBLIMATION:
            fx = -1.0 / (m * law[DH_SUB])
        elif st == DESORPTION:
            ft = 1.0 / (m * (law[C_DRY] + X[i] * law[C_W] + law[C_DES] * law[DH_TOT]))
            fx = -law[C_DES] * ft
        else:
            ft = 1.0 / (m * (law[C_DRY] + X[i] * law[C_W]))
        f_T[i] = ft
        f_X[i] = fx


@njit(cache=True)
def coupled_increments(pi, pj, k_pair, K_wall, f_X, gamma, z_T, r_X, z_X):
    """`z_X = r_X + γ f_X (G z_T)` with `(G z)_i = Σ_j K_ij (z_j - z_i) - K_w,i z_i` (the X rows
    of the GMRES preconditioner, `reference_cvode.CouplingPreconditioner`); returns
    `Σ_i K_w,i z_i` for its W row."""
    n = z_T.size
    g = -K_wall * z_T
    for p in range(pi.size):
        i = pi[p]
        j = pj[p]
        f = k_pair[p] * (z_T[j] - z_T[i])
        g[i] += f
        g[j] -= f
    wall = 0.0
    for i in range(n):
        z_X[i] = r_X[i] + gamma * f_X[i] * g[i]
        wall += K_wall[i] * z_T[i]
    return wall
