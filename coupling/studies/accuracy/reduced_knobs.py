"""The accuracy study's reduced-model knobs: beads, replicates, the step, the contact model,
the CVODE reference."""
from __future__ import annotations

import dataclasses
import math
import time

import numpy as np
import pandas as pd

from coupling.estimate import batch as batch_mod
from coupling.statistics.environment import load_environment
from coupling import interrupts
from coupling.estimate.reduced_run import (bead_table, ensemble_settings, integrate, run_reduced,
                                           time_series)
from coupling.scene.settings import Scene
from reduced import bead
from reduced.contacts import Environment
from reduced.ensemble import thermal_time_constant
from coupling.studies.accuracy.ledger import Run, Study, add_rows, ladder

BEAD_FACTORS = (1, 2, 4, 8)  # reduced.beads = factor x beads.count (expected-maximum route)
REPLICATES = (2, 4, 8, 16)
STEP_FRACTIONS = (0.4, 0.2, 0.1, 0.05, 0.02, 0.01)
REFERENCE_MAX_BEADS = 1000  # the CVODE reference is ~15-30x the fast solver (benchmarks/README)
HISTORY_MARGIN = 1.3  # the recorded history's length, x the pilot's drying end
REFERENCE_COST_FACTOR = 30.0  # its cost estimate: this x the fast solver's recorded run


#: the study's runs keep the grid it is designed on: rows every output interval, which the
#: step divides (`reduced.ensemble`, min_rows = 0), so that curves compare row by row
STUDY_GRID = {"min_rows": 0}


def reduced_run(scene: Scene, every=None, **over) -> Run:
    t = time.perf_counter()
    out = run_reduced(scene, S=1.0, every=every, **{**STUDY_GRID, **over})
    return Run(out.ts, out.summary["drying_end_s"], time.perf_counter() - t,
               out.summary["solver_wall_time_s"])


def run_with_environment(scene: Scene, env: Environment, **over) -> Run:
    """The reduced model on an explicit environment (the mean-field one), as `run_reduced`."""
    law = scene.resolved.law(1.0)
    st = ensemble_settings(scene, 1.0, None, **{**STUDY_GRID, **over})
    # one output row first, so that compiling this kernel variant is not counted
    integrate(law, env, dataclasses.replace(st, duration=st.every))
    t = time.perf_counter()
    res = integrate(law, env, st)
    beads = bead_table(law, res, 1.0)
    end = batch_mod.batch_end(beads, scene.beads.count, "drying_time_s")
    return Run(time_series(res, 1.0, scene.beads.count), end["estimate_s"],
               time.perf_counter() - t, res.wall_time_s)


def mean_field(env: Environment) -> Environment:
    """Every bead receives the mean wall exposure `rate_g` each step (no variance: the coarse
    draw is then deterministic) and no pair exchange (identical beads exchange nothing)."""
    walls = tuple(dataclasses.replace(w, var_g=0.0) for w in env.walls)
    return Environment(walls, None, env.fixed_K)


def wall_time_constant(scene: Scene) -> float:
    """m_d c_dry / K of a bead under the mean wall conductance [s] (the step's scale)."""
    law = scene.resolved.law(1.0)
    env, _ = load_environment(scene, warn=lambda msg: None)
    return thermal_time_constant(law, env, bead.conductivity(law, scene.beads.initial_water_content))


def reduced_knobs(scene: Scene, study: Study, pilot: Run, n_knobs_left: int) -> int:
    """The reduced model's knobs; returns how many knobs are still to come after them."""
    N, R = scene.beads.count, scene.reduced.replicates
    M = scene.reduced.beads
    pilot_st = ensemble_settings(scene, 1.0)
    tau = wall_time_constant(scene)
    dt0 = min(pilot_st.step_fraction * tau, pilot_st.every)
    overhead = pilot.wall_time_s - (pilot.solver_wall_time_s or 0.0)
    rate = [max(pilot.solver_wall_time_s or pilot.wall_time_s, 1e-3) / (R * M / dt0), overhead]

    def share():
        nonlocal n_knobs_left
        n_knobs_left -= 1
        return study.left() / (n_knobs_left + 1)

    # number of beads per replicate
    ladder(study, "reduced.beads", [(f"{f * N}", f * N) for f in BEAD_FACTORS],
           lambda m: R * m / dt0, lambda m: reduced_run(scene, beads=m), rate, share(),
           f"the finest bead count that ran ({R} replicates; > beads.count: expected maximum "
           "of a batch from the per-bead distribution)")
    # replicates
    ladder(study, "reduced.replicates", [(f"{r}", r) for r in REPLICATES],
           lambda r: r * M / dt0, lambda r: reduced_run(scene, replicates=r), rate, share(),
           f"the most replicates that ran ({M} beads each)")
    # macro time step: output every coarsest step, so every step is a whole fraction of it
    every = min(STEP_FRACTIONS[0] * tau, scene.process.duration) if math.isfinite(tau) \
        else scene.process.duration / 1000.0
    ladder(study, "reduced.step_fraction",
           [(f"{f:g}", every / math.ceil(STEP_FRACTIONS[0] / f - 1e-9)) for f in STEP_FRACTIONS],
           lambda dt: R * M / dt,
           lambda dt: reduced_run(scene, every=every, time_step=dt), rate, share(),
           f"the finest macro step that ran (fractions of the wall time constant "
           f"m_d c / K = {tau:.4g} s; output every {every:.4g} s)")
    solver_knob(scene, study, rate, share(), pilot.drying_end_s)
    s = share()
    if scene.reduced.contacts.model == "constant":
        study.omit("reduced.contacts", "mean-field", "the scene's contact model is already the "
                   "constant (mean-field) one: nothing to compare")
    else:
        env, _ = load_environment(scene, warn=lambda msg: None)
        ladder(study, "reduced.contacts", [("mean-field", "mean"), ("stochastic", "stoch")],
               lambda v: (1 if v == "mean" else R) * M / dt0,
               lambda v: run_with_environment(scene, mean_field(env), replicates=1,
                                              force_mode="coarse") if v == "mean"
               else reduced_run(scene), rate, s,
               "the stochastic contact model from the statistics (the scene's own)")
    return n_knobs_left


def solver_knob(scene: Scene, study: Study, rate: list, share: float, t_dry: float) -> None:
    """Fast solver vs the scikit-sundae CVODE reference on the fast solver's own recorded
    history: one replicate of one batch (the reference is slow: small ensembles only). The
    history runs 1.3 x the pilot's drying end, not stopping when the fast solver's beads are
    dry, so that the reference's beads (a little later or earlier) all dry within it too."""
    from reduced.reference import solve_reference

    knob, N = "reduced.solver", scene.beads.count
    if scene.effects.vapour_transport and scene.effects.drying:
        study.omit(knob, "all", "the CVODE reference integrates the heat-limited bead law only "
                   "(effects.vapour_transport is on); tests/reduced/test_vapour.py checks the "
                   "transport step against an independent stiff solution instead")
        return
    if N > REFERENCE_MAX_BEADS:
        study.omit(knob, "all", f"the CVODE reference is slow: at most {REFERENCE_MAX_BEADS} "
                   f"beads (one replicate), the batch has {N}")
        return
    dt0 = min(ensemble_settings(scene, 1.0).step_fraction * wall_time_constant(scene),
              ensemble_settings(scene, 1.0).every)
    est_fast = (rate[0] * N / dt0) * HISTORY_MARGIN + rate[1]
    est = est_fast * (1.0 + REFERENCE_COST_FACTOR)
    room = min(share, study.left())
    if est > room:
        study.omit(knob, "fast + CVODE reference", f"estimated {est:.3g} s ({REFERENCE_COST_FACTOR:g}x "
                   f"the fast run for the reference), {max(room, 0):.3g} s left of its share")
        return
    study.log(f"accuracy: {knob} = fast + CVODE reference (estimated {est:.3g} s)")
    t = time.perf_counter()
    with study.notes_once():
        out = run_reduced(scene, S=1.0, replicates=1, beads=N, record=True,
                          stop_when_dry=False, **STUDY_GRID,
                          duration=min(scene.process.duration, HISTORY_MARGIN * t_dry))
    interrupts.check()
    fast = Run(out.ts, out.summary["drying_end_s"], time.perf_counter() - t)
    h = out.result.history
    if fast.drying_end_s is None or h is None:
        study.omit(knob, "all", "no drying end within process.duration (no numbers)")
        return
    t = time.perf_counter()
    law = scene.resolved.law(1.0)
    ref = solve_reference(law, h, np.full(N, scene.beads.initial_temperature),
                          np.full(N, scene.beads.initial_water_content),
                          scene.drum.wall_temperature, h.t_edges,
                          limit=scene.process.water_content_limit)
    # the reference's states at the fast solver's output rows (history step edges), so that
    # the curves compare point by point, without interpolation between rows
    rows = np.searchsorted(h.t_edges, fast.ts["time_s"].to_numpy(float) - 1e-9 * h.t_edges[1])
    rows = rows[rows < h.t_edges.size]
    ref_ts = pd.DataFrame({"time_s": ref.t_out[rows], "X_mean": ref.X[rows].mean(axis=1),
                           "X_min": ref.X[rows].min(axis=1), "X_max": ref.X[rows].max(axis=1),
                           "T_mean_C": ref.T[rows].mean(axis=1) - 273.15})
    dry = ref.drying_time_s
    ref_run = Run(ref_ts, None if np.isnan(dry).any() else float(np.max(dry)),
                  time.perf_counter() - t)
    if ref_run.drying_end_s is None:
        study.omit(knob, "CVODE reference", "the reference's beads did not all dry")
        return
    add_rows(study, knob, [(f"fast (default step {h.t_edges[1]:.4g} s)", fast),
                           ("CVODE reference (rtol 1e-8)", ref_run)],
             f"scikit-sundae CVODE on the fast solver's recorded history, one replicate of "
             f"{N} beads")
