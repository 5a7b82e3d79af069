"""Reference solver of one reduced-model realisation: scikit-sundae CVODE on a recorded
`ContactHistory` (MODEL.md §1-2, issue 2 item 5).

An implementation independent of the fast path-map integrator (`reduced.bead`,
`reduced.ensemble`), so that comparing the two is a test. Each bead carries `(T, X)` and a
discrete stage flag; the flags are frozen while CVODE (BDF, tight tolerances) integrates, and
every stage switch is a root of a switch function (`reference_kernels.stage_switch_functions`).
At a root the switching beads are moved exactly onto their boundary (`T = T_sub`, `X = X_des`
or `T = T_iso(X)`), their flags change and CVODE restarts there. At every history step boundary
the coefficients change, CVODE restarts, and beads on a boundary are re-classified by the sign
of the heat they now receive (MODEL.md §1 "Heat loss", "Below the isobar").

Heat is in the law's scaled units (capacities and enthalpies already ÷ S): "scaled J".
"""
from __future__ import annotations

import time
from dataclasses import dataclass

import numpy as np
import scipy.sparse as sp
from sksundae.cvode import CVODE, CVODEPrecond

from reduced.history import ContactHistory
from reduced.law import C_DES, C_DRY, DRYING, M_D, T_SUB, X_DES
from reduced.reference_kernels import (
    bead_rates, contact_heat_inflow, distance2_colouring, grouped_dq_jacobian, own_heat_blocks,
    stage_switch_functions,
)
from reduced.reference_law import (
    DESORPTION, HEATING, SENSIBLE, SUBLIMATION, flash_to_equilibrium, stored_heat,
)

_CV_ROOT_RETURN = 2
# A bead within this distance of a boundary at a step start counts as on it (then projected):
# far below the solver's own error (rtol * T ~ 1e-6 K), so the ledger does not notice.
_ON_BOUNDARY_T = 1e-12  # [K]
_ON_BOUNDARY_X = 1e-13  # [kg/kg]
# A bead that starts to cool on its boundary starts this far inside (`_start_cooling`), in units
# of the solver's absolute error allowance on T - T_sub near zero: inside that band CVODE's
# solution can wobble, and each wobble across the boundary would be a spurious switch. The heat
# this moves, m_d c * 10 atol (1e-7 K at the default rtol 1e-8), is ~1e-9 of a bead's budget.
_INSIDE_ATOL = 10.0


@dataclass(frozen=True)
class ReferenceResult:
    """States at the output times and the solver's ledger and cost.

    `wall_heat_J` is the heat the wall delivered to all beads since `t_out`'s start of the
    history (integrated as an extra ODE state), `stored_heat_J` the beads' stored heat
    `Σ m_d [h(T, X) - h(T_0, X_0)]` from the state function alone; `energy_closure` is
    `max_t |stored - wall| / max_t max(|wall|, Σ_i |stored_i|)`. Both in scaled J.
    """

    t_out: np.ndarray  # (n_out,) [s]
    T: np.ndarray  # (n_out, n_beads) [K]
    X: np.ndarray  # (n_out, n_beads) [kg/kg]
    stage: np.ndarray  # (n_out, n_beads) int8, MODEL.md §1 codes 1-4
    wall_heat_J: np.ndarray  # (n_out,) cumulative heat from the wall [scaled J]
    stored_heat_J: np.ndarray  # (n_out,) heat stored by all beads [scaled J]
    energy_closure: float  # relative ledger error
    flashed: np.ndarray  # (n_beads,) bool: initial state moved onto its boundary first
    T_start: np.ndarray  # (n_beads,) [K] initial state after the flash
    X_start: np.ndarray  # (n_beads,)
    n_rhs: int  # right-hand-side calls by CVODE (Jacobian difference quotients excluded)
    n_jac: int  # Jacobian evaluations
    n_rhs_jac: int  # rhs evaluations inside the difference-quotient Jacobians
    n_events: int  # stage switches located as roots
    n_restarts: int  # CVODE (re)initialisations: history steps + root returns
    wall_time_s: float


@dataclass
class _Step:
    """Coefficients and Jacobian structure of one history step."""

    g_wall: np.ndarray
    pi: np.ndarray
    pj: np.ndarray
    pg: np.ndarray
    pattern: sp.csc_matrix | None  # the dense path's Jacobian pattern and column groups
    group_ptr: np.ndarray | None
    group_beads: np.ndarray | None


def _prepare_step(history: ContactHistory, k: int, dense: bool) -> _Step:
    n = history.n_beads
    pi, pj, pg = history.pairs(k)
    pi = np.ascontiguousarray(pi, dtype=np.int64)
    pj = np.ascontiguousarray(pj, dtype=np.int64)
    pg = np.ascontiguousarray(pg, dtype=np.float64)
    g_wall = np.ascontiguousarray(history.g_wall[k], dtype=np.float64)
    if not dense:  # GMRES needs no Jacobian pattern
        return _Step(g_wall, pi, pj, pg, None, None, None)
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
    return _Step(g_wall, pi, pj, pg, pattern, group_ptr, order)


def _heat_inflow(law, y, n, step, wall_mode, lam_wall, s_wall):
    Q, K, K_sum, lam, size = (np.empty(n) for _ in range(5))
    contact_heat_inflow(law, y[:n], y[n:2 * n], step.g_wall, wall_mode, lam_wall, s_wall,
                        step.pi, step.pj, step.pg, Q, K, K_sum, lam, size)
    return Q


def _on_isobar(law, s, X):
    if law[C_DES] > 0.0:
        return s >= (law[X_DES] - X) / law[C_DES] - _ON_BOUNDARY_T
    return X >= law[X_DES] - _ON_BOUNDARY_X


def _start_cooling(law, y, stage, i, inside_T):
    """Bead `i` on its boundary (plateau or isobar) loses heat: stage 1 or 4, just inside.

    It starts `inside_T` below the boundary, so that its switch function (`T_sub - T`, or
    `T_iso(X) - T`) begins clearly positive: right at zero, roundoff (1 ulp of T) and the
    solver's error wobble would read as crossings and restart it over and over.
    """
    n = stage.size
    if stage[i] in (HEATING, SUBLIMATION):
        stage[i] = HEATING
        y[i] = min(y[i], -inside_T)
    else:
        stage[i] = SENSIBLE
        if law[C_DES] > 0.0:
            s_iso = (law[X_DES] - y[n + i]) / law[C_DES]
            y[i] = min(y[i], s_iso - inside_T)


def _start_heating_on_boundary(law, y, stage, i):
    """Bead `i` on its boundary gains heat: sublimation at T_sub (desorption once the ice is
    gone) or desorption on its isobar, projected exactly onto it."""
    n = stage.size
    X_des = law[X_DES]
    if stage[i] in (HEATING, SUBLIMATION):
        y[i] = 0.0
        if y[n + i] <= X_des + _ON_BOUNDARY_X:
            stage[i] = DESORPTION
            y[n + i] = X_des
        else:
            stage[i] = SUBLIMATION
    else:
        stage[i] = DESORPTION
        if law[C_DES] > 0.0:
            y[i] = (X_des - y[n + i]) / law[C_DES]


def _classify_at_step_start(law, y, stage, Q, inside_T):
    """Stages of beads on a boundary, now that the coefficients (and so `Q`) changed."""
    n = stage.size
    for i in range(n):
        st = stage[i]
        if st == HEATING and y[i] >= -_ON_BOUNDARY_T and Q[i] >= 0.0:
            _start_heating_on_boundary(law, y, stage, i)
        elif st == SUBLIMATION:
            if Q[i] < 0.0:
                _start_cooling(law, y, stage, i, inside_T)
            else:
                _start_heating_on_boundary(law, y, stage, i)  # ice gone at the step's end?
        if stage[i] == DESORPTION and Q[i] < 0.0:
            _start_cooling(law, y, stage, i, inside_T)
        elif stage[i] == SENSIBLE and Q[i] >= 0.0 and _on_isobar(law, y[i], y[n + i]):
            _start_heating_on_boundary(law, y, stage, i)


def _switch_at_root(law, y, stage, fired, Q, inside_T):
    """Apply the stage switches whose switch functions fell through zero (`fired`), with `Q`
    the beads' heat flows at the root."""
    n = stage.size
    X_des = law[X_DES]
    for i in np.flatnonzero((fired[0::2] != 0) | (fired[1::2] != 0)):
        st = stage[i]
        first, second = fired[2 * i] != 0, fired[2 * i + 1] != 0
        if st == SUBLIMATION and second:  # ice gone: on the isobar at its foot
            y[n + i] = X_des
            y[i] = 0.0
            stage[i] = DESORPTION
        if st == HEATING or (st == SENSIBLE and first):  # reached its plateau / isobar
            _start_heating_on_boundary(law, y, stage, i)
        elif st in (SUBLIMATION, DESORPTION) and first:  # began to lose heat
            _start_cooling(law, y, stage, i, inside_T)
    _leave_on_heat_loss(law, y, stage, Q, inside_T)


def _leave_on_heat_loss(law, y, stage, Q, inside_T):
    """After a root: no bead may sit in a heat-gaining stage (2, 3) while it loses heat.

    A bead whose plateau (or isobar) is reached just as its heat flow changes sign can arrive
    there with `Q < 0` already; CVODE would then never see its `Q` fall through zero (it is
    negative from the restart on) and the bead would re-freeze vapour. Switching it now is
    what its own root would have done a moment later.
    """
    for i in np.flatnonzero(((stage == SUBLIMATION) | (stage == DESORPTION)) & (Q < 0.0)):
        _start_cooling(law, y, stage, i, inside_T)


def _default_atol(law, n, rtol):
    """Absolute tolerances: 1 K of T - T_sub, 1e-3 of X, the batch's sensible heat per K for
    W, each times rtol (they govern near the plateau, at small X and at the start of W)."""
    atol = np.empty(2 * n + 1)
    atol[:n] = rtol * 1.0
    atol[n:2 * n] = rtol * 1e-3
    atol[2 * n] = rtol * n * law[M_D] * law[C_DRY] * 1.0
    return atol


class _Counters:
    def __init__(self):
        self.rhs = 0
        self.jac = 0
        self.rhs_jac = 0


def _make_solver(law, step, stage, wall_mode, lam_wall, s_wall, rtol, atol, dense, krylov_dim,
                 counters):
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

    def events(t, y, e):
        stage_switch_functions(y, e, *args, work)

    events.terminal = [True] * (2 * n)
    events.direction = [-1] * (2 * n)

    drying = law[DRYING] != 0.0
    options = dict(method="BDF", rtol=rtol, atol=atol, max_num_steps=1_000_000,
                   eventsfn=events if drying else None, num_events=2 * n if drying else 0)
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


def _forget_roots(events):
    """scikit-sundae appends every root (with a copy of y) to the events function: keep the
    memory bounded over thousands of switches."""
    for name in ("_i", "_t", "_y"):
        getattr(events, name).clear()


def solve_reference(
    law: np.ndarray,
    history: ContactHistory,
    T0: np.ndarray,
    X0: np.ndarray,
    T_wall: float,
    t_out: np.ndarray,
    rtol: float = 1e-8,
    atol: np.ndarray | None = None,
    dense_max_beads: int = 60,
    krylov_dim: int = 20,
) -> ReferenceResult:
    """Integrate every bead of one realisation through the bead law on `history`.

    Parameters
    ----------
    law : packed bead law (`reduced.law.make_law`).
    history : the contact environment (`reduced.history.ContactHistory`), constant per step.
    T0, X0 : (n_beads,) initial temperatures [K] and water contents; off-equilibrium states are
        flashed onto their boundary first (MODEL.md §1), see `ReferenceResult.flashed`.
    T_wall : wall temperature [K] (cylinder and any heated caps alike).
    t_out : nondecreasing output times within `history.t_edges[0] .. t_edges[-1]` [s].
    rtol, atol : CVODE tolerances; `atol` an array over `[T - T_sub (n), X (n), W]` (default
        `_default_atol`).
    dense_max_beads : up to this many beads CVODE's dense linear solver with the difference-
        quotient Jacobian on each step's pair pattern; above it GMRES (`krylov_dim` vectors)
        preconditioned by the beads' own 2x2 blocks of that Jacobian.
    """
    start = time.perf_counter()
    n = history.n_beads
    T0 = np.broadcast_to(np.asarray(T0, dtype=float), (n,))
    X0 = np.broadcast_to(np.asarray(X0, dtype=float), (n,))
    t_out = np.asarray(t_out, dtype=float)
    t_edges = np.asarray(history.t_edges, dtype=float)
    if t_out.ndim != 1 or t_out.size == 0 or np.any(np.diff(t_out) < 0):
        raise ValueError("t_out must be a nonempty nondecreasing 1-D array")
    if t_out[0] < t_edges[0] or t_out[-1] > t_edges[-1]:
        raise ValueError("t_out must lie within the history's t_edges")
    if np.any(X0 < 0.0):
        raise ValueError("water contents must be >= 0")
    T_start, X_start, flashed = flash_to_equilibrium(law, T0, X0)
    h_start = stored_heat(law, T_start, X_start)
    stage = np.where(X_start > law[X_DES], HEATING, SENSIBLE).astype(np.int64)
    # the state holds s = T - T_sub: near the plateau the tolerances then act on what matters
    y = np.concatenate([T_start - law[T_SUB], X_start, [0.0]])
    s_wall = float(T_wall) - law[T_SUB]
    if atol is None:
        atol = _default_atol(law, n, rtol)
    dense = n <= dense_max_beads
    inside_T = _INSIDE_ATOL * float(np.max(atol[:n]))
    drying = law[DRYING] != 0.0
    wall_mode, lam_wall = int(history.wall_mode), float(history.wall_conductivity)

    n_out = t_out.size
    T_o = np.empty((n_out, n))
    X_o = np.empty((n_out, n))
    st_o = np.empty((n_out, n), dtype=np.int8)
    W_o = np.empty(n_out)
    counters = _Counters()
    n_events = 0
    n_restarts = 0
    out = 0  # next output to fill

    def record_until(t):
        nonlocal out
        while out < n_out and t_out[out] <= t:
            T_o[out] = y[:n] + law[T_SUB]
            X_o[out], st_o[out], W_o[out] = y[n:2 * n], stage, y[2 * n]
            out += 1

    for k in range(history.n_steps):
        t_a, t_b = t_edges[k], t_edges[k + 1]
        if t_b <= t_a:
            continue
        step = _prepare_step(history, k, dense)
        if drying:
            _classify_at_step_start(law, y, stage, _heat_inflow(law, y, n, step, wall_mode,
                                                                lam_wall, s_wall), inside_T)
        if k == 0:
            record_until(t_a)
        solver, events = _make_solver(law, step, stage, wall_mode, lam_wall, s_wall, rtol, atol,
                                      dense, krylov_dim, counters)
        solver.init_step(t_a, y)
        n_restarts += 1
        targets = np.unique(np.append(t_out[(t_out > t_a) & (t_out < t_b)], t_b))
        roots_here = 0
        for target in targets:
            while True:
                r = solver.step(target, tstop=t_b)
                if r.status < 0:
                    raise RuntimeError(f"CVODE failed at t = {r.t} s: {r.message}")
                y = np.array(r.y)
                if r.status != _CV_ROOT_RETURN:
                    break
                fired = np.asarray(r.i_events[-1])
                _forget_roots(events)
                _switch_at_root(law, y, stage, fired,
                                _heat_inflow(law, y, n, step, wall_mode, lam_wall, s_wall),
                                inside_T)
                n_events += int(np.count_nonzero(fired))
                roots_here += 1
                if roots_here > 50 * n + 1000:  # far beyond a few switches per bead and step
                    raise RuntimeError(f"stage switches chatter at t = {r.t} s")
                solver.init_step(r.t, y)
                n_restarts += 1
            record_until(target)
    record_until(np.inf)

    h_o = stored_heat(law, T_o, X_o) - h_start
    stored = law[M_D] * h_o.sum(axis=1)
    scale = max(float(np.max(np.abs(W_o))), float(np.max(law[M_D] * np.abs(h_o).sum(axis=1))))
    closure = float(np.max(np.abs(stored - W_o)) / scale) if scale > 0.0 else 0.0
    return ReferenceResult(
        t_out=t_out.copy(), T=T_o, X=X_o, stage=st_o, wall_heat_J=W_o, stored_heat_J=stored,
        energy_closure=closure, flashed=flashed, T_start=T_start, X_start=X_start,
        n_rhs=counters.rhs, n_jac=counters.jac, n_rhs_jac=counters.rhs_jac, n_events=n_events,
        n_restarts=n_restarts, wall_time_s=time.perf_counter() - start,
    )
