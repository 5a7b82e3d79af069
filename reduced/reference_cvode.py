"""CVODE set-up of the reference solver for one history step: coefficients, Jacobian pattern,
linear solver and preconditioner (`reduced.reference`).
"""
from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import scipy.sparse as sp
from sksundae.cvode import CVODE, CVODEPrecond

from reduced.history import ContactHistory
from reduced.law import C_DRY, DRYING, M_D
from reduced.reference_kernels import (
    bead_rates, contact_heat_inflow, distance2_colouring, grouped_dq_jacobian, own_heat_blocks,
    stage_switch_functions,
)

@dataclass
class Step:
    """Coefficients and Jacobian structure of one history step."""

    g_wall: np.ndarray
    pi: np.ndarray
    pj: np.ndarray
    pg: np.ndarray
    pattern: sp.csc_matrix | None  # the dense path's Jacobian pattern and column groups
    group_ptr: np.ndarray | None
    group_beads: np.ndarray | None


def prepare_step(history: ContactHistory, k: int, dense: bool) -> Step:
    n = history.n_beads
    pi, pj, pg = history.pairs(k)
    pi = np.ascontiguousarray(pi, dtype=np.int64)
    pj = np.ascontiguousarray(pj, dtype=np.int64)
    pg = np.ascontiguousarray(pg, dtype=np.float64)
    g_wall = np.ascontiguousarray(history.g_wall[k], dtype=np.float64)
    if not dense:  # GMRES needs no Jacobian pattern
        return Step(g_wall, pi, pj, pg, None, None, None)
    # bead adjacency (self included) without duplicates
    a = np.concatenate([pi, pj, np.arange(n)])
    b = np.concatenate([pj, pi, np.arange(n)])
    key = np.unique(a * n + b)
    a, b = key // n, key % n
    adj_ptr = np.searchsorted(a, np.arange(n + 1)).astype(np.int64)
    n_col, colour = distance2_colouring(n, adj_ptr, b.astype(np.int64))
    order = np.argsort(colour, kind="stable").astype(np.int64)
    group_ptr = np.searchsorted(colour[order], np.arange(n_col + 1)).astype(np.int64)
    # Jacobian pattern: column T_j or X_j reaches rows T_i, X_i of every i adjacent to j
    rows = np.concatenate([a, a + n, a, a + n, [2 * n]])
    cols = np.concatenate([b, b, b + n, b + n, [2 * n]])
    pattern = sp.csc_matrix((np.ones(rows.size), (rows, cols)), shape=(2 * n + 1, 2 * n + 1))
    pattern.sum_duplicates()
    pattern.sort_indices()
    pattern.indices = pattern.indices.astype(np.int32)
    pattern.indptr = pattern.indptr.astype(np.int32)
    return Step(g_wall, pi, pj, pg, pattern, group_ptr, order)


def heat_inflow(law, y, n, step, wall_mode, lam_wall, s_wall):
    """Each bead's heat inflow `Q` [W] and the sum `K_sum` of all its conductances [W/K]
    (`Q / K_sum`: how far the K-weighted temperature of what it touches lies above it)."""
    Q, K, K_sum, lam, size = (np.empty(n) for _ in range(5))
    contact_heat_inflow(law, y[:n], y[n:2 * n], step.g_wall, wall_mode, lam_wall, s_wall,
                        step.pi, step.pj, step.pg, Q, K, K_sum, lam, size)
    return Q, K_sum


def default_atol(law, n, rtol):
    """Absolute tolerances: 1 K of T - T_sub, 1e-3 of X, the batch's sensible heat per K for
    W, each times rtol (they govern near the plateau, at small X and at the start of W)."""
    atol = np.empty(2 * n + 1)
    atol[:n] = rtol * 1.0
    atol[n:2 * n] = rtol * 1e-3
    atol[2 * n] = rtol * n * law[M_D] * law[C_DRY] * 1.0
    return atol


class Counters:
    def __init__(self):
        self.rhs = 0
        self.jac = 0
        self.rhs_jac = 0


def make_solver(law, step, stage, wall_mode, lam_wall, s_wall, rtol, atol, dense, krylov_dim,
                 counters, limit=None, watch=None):
    """CVODE for one history step with the stage flags `stage` (shared, mutated between
    restarts), and its events function (2 roots per bead, plus one per bead for the limit
    crossing when `limit` is given: `watch` flags the beads not yet below it)."""
    n = stage.size
    work = np.empty((5, n))
    work_j = np.empty((5, n))
    y_tmp = np.empty(2 * n + 1)
    f_tmp = np.empty(2 * n + 1)
    pat = step.pattern
    args = (stage, law, step.g_wall, wall_mode, lam_wall, s_wall, step.pi, step.pj, step.pg)

    def rhs(t, y, yp):
        counters.rhs += 1
        bead_rates(y, yp, *args, work)

    n_events = 2 * n + (n if limit is not None else 0)
    lim = 0.0 if limit is None else float(limit)

    def events(t, y, e):
        stage_switch_functions(y, e, *args, work, lim, watch)

    events.terminal = [True] * n_events
    events.direction = [-1] * n_events

    drying = law[DRYING] != 0.0
    options = dict(method="BDF", rtol=rtol, atol=atol, max_num_steps=1_000_000,
                   eventsfn=events if drying else None, num_events=n_events if drying else 0)
    if dense:
        data = np.empty(pat.nnz)
        n_groups = step.group_ptr.size - 1

        def dq_jacobian(y, yp, out):
            counters.jac += 1
            counters.rhs_jac += 2 * n_groups
            grouped_dq_jacobian(y, yp, *args, work_j, step.group_ptr, step.group_beads,
                                pat.indptr, pat.indices, out, y_tmp, f_tmp)

        cols = np.repeat(np.arange(2 * n + 1), np.diff(pat.indptr))
        rows = pat.indices.astype(np.int64)

        def jac(t, y, yp, JJ):
            dq_jacobian(y, yp, data)
            JJ[rows, cols] = data

        return CVODE(rhs, linsolver="dense", jacfn=jac, **options), events
    # Many beads: random partners make the LU of I - γJ fill in badly (SuperLU_MT, or splu with
    # any ordering, costs 15-60 ms at 1000 beads), while γ|J| stays modest for contact
    # conductances on history steps of seconds. So: GMRES, preconditioned by each bead's own
    # (lower-triangular) 2x2 block of I - γJ: its wall and the diagonal of its pair exchange.
    J_TT = np.empty(n)
    J_XT = np.empty(n)
    work_p = np.empty((5, n))
    p_TT = np.empty(n)
    p_XT = np.empty(n)

    def psetup(t, y, yp, jok, jnew, gamma):
        if not jok:
            counters.jac += 1
            own_heat_blocks(y, *args, work_p, J_TT, J_XT)
        jnew[0] = 0 if jok else 1
        # inverse of [[1 - γ J_TT, 0], [-γ J_XT, 1]]
        p_TT[:] = 1.0 / (1.0 - gamma * J_TT)
        p_XT[:] = gamma * J_XT * p_TT

    def psolve(t, y, yp, r, z, gamma, delta, lr):
        z[:n] = p_TT * r[:n]
        z[n:2 * n] = p_XT * r[:n] + r[n:2 * n]
        z[2 * n] = r[2 * n]

    precond = CVODEPrecond(psetup, psolve, side="left")
    return CVODE(rhs, linsolver="gmres", krylov_dim=krylov_dim, precond=precond,
                 **options), events


def forget_roots(events):
    """scikit-sundae appends every root (with a copy of y) to the events function: keep the
    memory bounded over thousands of switches."""
    for name in ("_i", "_t", "_y"):
        getattr(events, name).clear()
