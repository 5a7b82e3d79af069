"""Reference solver of one reduced-model realisation: scikit-sundae CVODE on a recorded
`ContactHistory` (docs/model.md §1-2).

An implementation independent of the fast path-map integrator (`reduced.bead`,
`reduced.ensemble`), so that comparing the two is a test. Each bead carries `(T, X)` and a
discrete stage flag; the flags are frozen while CVODE (BDF, tight tolerances) integrates, and
every stage switch is a root of a switch function (`reference_kernels.stage_switch_functions`).
At a root the switching beads are moved exactly onto their boundary (`T = T_sub`, `X = X_des`
or `T = T_iso(X)`), their flags change and CVODE restarts there (`reference_switching`). At
every history step boundary the coefficients change, CVODE restarts, and beads on a boundary
are re-classified by the sign of the heat they now receive (docs/model.md §1 "Heat loss", "Below the
isobar"). The temperature state is `s = T - T_sub`, so that the absolute tolerance governs the
small deviations near the plateau where the switches are decided; a bead that begins to cool
on its boundary is started up to 10 atol (1e-7 K by default) inside its cooling stage, so that
the solver's wobble cannot read as a crossing, but never more than half way to the temperature
it is heading for; a bead in a cooling stage re-enters its boundary only 1e-10 K beyond it
(hysteresis), so a bead at equilibrium on its boundary does not switch back and forth.

Heat is in the law's scaled units (capacities and enthalpies already ÷ S): "scaled J".
"""
from __future__ import annotations

import time
from dataclasses import dataclass

import numpy as np

from reduced.history import ContactHistory
from reduced.law import DRYING, M_D, T_SUB, VAPOUR, X_DES
from reduced.reference_cvode import (
    Counters, default_atol, forget_roots, heat_inflow, make_solver, prepare_step,
)
from reduced.reference_law import HEATING, SENSIBLE, flash_to_equilibrium, stored_heat
from reduced.reference_switching import INSIDE_ATOL, classify_at_step_start, switch_at_root

_CV_ROOT_RETURN = 2


@dataclass(frozen=True)
class ReferenceResult:
    """States at the output times and the solver's ledger and cost.

    `wall_heat_J` is the heat the wall delivered to all beads since the start of the history
    (integrated as an extra ODE state), `stored_heat_J` the beads' stored heat
    `Σ m_d [h(T, X) - h(T_0, X_0)]` from the state function alone; `energy_closure` is
    `max_t |stored - wall| / max_t max(|wall|, Σ_i |stored_i|)`. Both in scaled J.
    """

    t_out: np.ndarray  # (n_out,) [s]
    T: np.ndarray  # (n_out, n_beads) [K]
    X: np.ndarray  # (n_out, n_beads) [kg/kg]
    stage: np.ndarray  # (n_out, n_beads) int8, docs/model.md §1 codes 1-4 (drying off: 1 with ice, 4)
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
    drying_time_s: np.ndarray  # (n_beads,) first X <= limit [s] (nan: never, or no limit)
    primary_time_s: np.ndarray  # (n_beads,) ice gone, X reaches X_des [s] (nan: never)
    notes: tuple[str, ...] = ()  # one-line remarks (the flash of off-equilibrium states)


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
    limit: float | None = None,
) -> ReferenceResult:
    """Integrate every bead of one realisation through the bead law on `history`.

    Parameters
    ----------
    law : packed bead law (`reduced.law.make_law`).
    history : the contact environment (`reduced.history.ContactHistory`), constant per step.
    T0, X0 : (n_beads,) initial temperatures [K] and water contents; off-equilibrium states are
        flashed onto their boundary first (docs/model.md §1), see `ReferenceResult.flashed`.
    T_wall : wall temperature [K] (cylinder and any heated caps alike).
    t_out : nondecreasing output times within `history.t_edges[0] .. t_edges[-1]` [s].
    rtol, atol : CVODE tolerances; `atol` a scalar or an array over `[T - T_sub (n), X (n), W]`
        (default `reference_cvode.default_atol`: rtol times 1 K, 1e-3, the batch's heat per K).
    dense_max_beads : up to this many beads CVODE's dense linear solver with a column-grouped
        difference-quotient Jacobian on each step's pair pattern; above it GMRES (`krylov_dim`
        vectors) preconditioned by the temperature coupling of the Jacobian (analytic: walls,
        each bead's diagonal, and the pairs stiff on the step, those through a sparse LU;
        `reference_cvode.CouplingPreconditioner`).

    limit : water-content limit: when given, each bead's first crossing of it is located as a
        root (`ReferenceResult.drying_time_s`; 0 for a bead that starts at or below it).

    Returns
    -------
    ReferenceResult
        `notes` says in one line when initial states were flashed.
    """
    if law[VAPOUR] > 0.0:
        raise ValueError("the CVODE reference integrates the heat-limited bead law only: "
                         "vapour transport (reduced.vapour) is not in it")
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
        atol = default_atol(law, n, rtol)
    atol = np.broadcast_to(np.asarray(atol, dtype=float), (2 * n + 1,)).copy()
    dense = n <= dense_max_beads
    inside_T = INSIDE_ATOL * float(np.max(atol[:n]))
    drying = law[DRYING] != 0.0
    wall_mode, lam_wall = int(history.wall_mode), float(history.wall_conductivity)

    n_out = t_out.size
    T_o = np.empty((n_out, n))
    X_o = np.empty((n_out, n))
    st_o = np.empty((n_out, n), dtype=np.int8)
    W_o = np.empty(n_out)
    counters = Counters()
    n_events = 0
    n_restarts = 0
    out = 0  # next output to fill
    drying_time = np.full(n, np.nan)
    primary_time = np.full(n, np.nan)
    watch = np.zeros(n, dtype=np.int64)
    if drying and limit is not None:
        drying_time[X_start <= limit] = t_edges[0]
        watch[:] = X_start > limit

    def note_ice_gone(t):
        primary_time[np.isnan(primary_time) & (y[n:2 * n] <= law[X_DES])] = t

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
        step = prepare_step(history, k, dense)

        def inflow(y_now, step=step):
            return heat_inflow(law, y_now, n, step, wall_mode, lam_wall, s_wall)

        if drying:
            classify_at_step_start(law, y, stage, inflow, inside_T)
            note_ice_gone(t_a)
        if k == 0:
            record_until(t_a)
        solver, events = make_solver(law, step, stage, wall_mode, lam_wall, s_wall, rtol, atol,
                                      dense, krylov_dim, counters, limit, watch)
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
                forget_roots(events)
                crossed = np.flatnonzero(fired[2 * n:] != 0)
                if crossed.size:  # the limit: no discontinuity, CVODE just goes on
                    drying_time[crossed] = r.t
                    watch[crossed] = 0
                    if not np.any(fired[:2 * n]):
                        continue
                switch_at_root(law, y, stage, fired[:2 * n], inflow, inside_T)
                note_ice_gone(r.t)
                n_events += int(np.count_nonzero(fired[:2 * n]))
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
        drying_time_s=drying_time, primary_time_s=primary_time, notes=_flash_note(flashed),
    )


def _flash_note(flashed):
    if not np.any(flashed):
        return ()
    return (f"{int(flashed.sum())} of {flashed.size} beads started off equilibrium (ice above "
            "T_sub, or ice-free above the isobar) and were flashed adiabatically onto their "
            "stage boundary first",)
