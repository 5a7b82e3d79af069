"""CVODE set-up of the reference solver for one history step: coefficients, Jacobian pattern,
linear solver and preconditioner (`reduced.reference`).
"""
from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import scipy.sparse as sp
from scipy.sparse.linalg import splu
from sksundae.cvode import CVODE, CVODEPrecond

from reduced.history import ContactHistory
from reduced.law import C_DRY, DRYING, M_D
from reduced.reference_kernels import (
    ENTRY_MARGIN_REL, bead_rates, contact_heat_inflow, coupled_increments, distance2_colouring,
    grouped_dq_jacobian, heat_coupling, stage_switch_functions,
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
    margin_rel = ENTRY_MARGIN_REL * rtol
    lim = 0.0 if limit is None else float(limit)

    def events(t, y, e):
        stage_switch_functions(y, e, *args, work, margin_rel, lim, watch)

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
            grouped_dq_jacobian(y, yp, args, work_j, step.group_ptr, step.group_beads,
                                pat.indptr, pat.indices, out, y_tmp, f_tmp)

        cols = np.repeat(np.arange(2 * n + 1), np.diff(pat.indptr))
        rows = pat.indices.astype(np.int64)

        def jac(t, y, yp, JJ):
            dq_jacobian(y, yp, data)
            JJ[rows, cols] = data

        return CVODE(rhs, linsolver="dense", jacfn=jac, **options), events
    precond = CouplingPreconditioner(n, step, args, counters)
    return CVODE(rhs, linsolver="gmres", krylov_dim=krylov_dim,
                 precond=CVODEPrecond(precond.setup, precond.solve, side="left"),
                 **options), events


# A pair whose off-diagonal entry of I - γJ reaches this (relative to the diagonal's 1) is
# factored exactly; weaker ones are left to GMRES: each is then at most this part of its row, and
# with a few partners per bead the preconditioned matrix stays within ~0.5 of the identity.
STIFF_PAIR = 0.05


class CouplingPreconditioner:
    """Left preconditioner of GMRES: `I - γJ` with J's temperature columns (`heat_coupling`).

    Block lower-triangular over `[T, X, W]`: `A = I - γ diag(f_T) G` on the temperatures (`G =
    ∂Q/∂T`: the wall and pair conductances), then `z_X = r_X + γ diag(f_X) G z_T` and `z_W = r_W -
    γ K_w · z_T` exactly. `A` keeps its whole diagonal and the pairs that are stiff on this step
    (`STIFF_PAIR`), solved with a sparse LU (`scipy.sparse.linalg.splu`); with none, it is
    diagonal. Random partners make a full LU fill in badly (57 ms for 1000 beads), but stiff
    pairs are rare where the beads are many (contact conductances ~1e-4 W/K on beads of
    ~0.1 J/K) and are the whole difficulty where they occur: a stiffly coupled group exchanges
    heat far faster than the step, and a preconditioner without its coupling leaves GMRES one
    nearly singular mode per group (1e-7 kg beads, 1 W/K pairs, 3e3 s steps: CVODE gave up).
    """

    def __init__(self, n, step, args, counters):
        self.n = n
        self.step = step
        self.args = args
        self.counters = counters
        self.work = np.empty((5, n))
        self.k_pair = np.empty(step.pi.size)
        self.f_T = np.empty(n)
        self.f_X = np.empty(n)
        self.K_sum = np.empty(n)
        self.K_wall = np.empty(n)
        self.gamma = 0.0
        self.diag = np.ones(n)
        self.lu = None

    def setup(self, t, y, yp, jok, jnew, gamma):
        if not jok:
            self.counters.jac += 1
            heat_coupling(y, *self.args, self.work, self.k_pair, self.f_T, self.f_X)
            self.K_sum[:] = self.work[4]
            self.K_wall[:] = self.work[1]
        jnew[0] = 0 if jok else 1
        self.gamma = gamma
        n, st = self.n, self.step
        self.diag = 1.0 + gamma * self.f_T * self.K_sum
        a_ij = gamma * self.f_T[st.pi] * self.k_pair  # row i, column j
        a_ji = gamma * self.f_T[st.pj] * self.k_pair
        stiff = np.flatnonzero(np.maximum(a_ij, a_ji) > STIFF_PAIR)
        if stiff.size == 0:
            self.lu = None
            return
        pi, pj = st.pi[stiff], st.pj[stiff]
        rows = np.concatenate([np.arange(n), pi, pj])
        cols = np.concatenate([np.arange(n), pj, pi])
        vals = np.concatenate([self.diag, -a_ij[stiff], -a_ji[stiff]])
        A = sp.csc_matrix((vals, (rows, cols)), shape=(n, n))  # duplicates summed
        self.lu = splu(A, permc_spec="MMD_AT_PLUS_A")

    def solve(self, t, y, yp, r, z, gamma, delta, lr):
        n, st = self.n, self.step
        r_T = r[:n]
        z_T = r_T / self.diag if self.lu is None else self.lu.solve(r_T)
        z[:n] = z_T
        wall = coupled_increments(st.pi, st.pj, self.k_pair, self.K_wall, self.f_X, self.gamma,
                                  z_T, r[n:2 * n], z[n:2 * n])
        z[2 * n] = r[2 * n] - self.gamma * wall


def forget_roots(events):
    """scikit-sundae appends every root (with a copy of y) to the events function: keep the
    memory bounded over thousands of switches."""
    for name in ("_i", "_t", "_y"):
        getattr(events, name).clear()
