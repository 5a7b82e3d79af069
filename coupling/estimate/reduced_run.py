"""Run the reduced model for a scene and turn its raw rows into the tables and the summary of
docs/outputs.md §8, §9, §2 (time series, per-bead state, the `estimate --json` object).

Process units: the reduced model integrates simulated time at the scene's thermal time scaling S
(1 for an estimate); thermal times and heats are multiplied back by S, rates divided by S, heat
flows unchanged (docs/model.md §6).
"""
from __future__ import annotations

import time
from dataclasses import dataclass, replace

import numpy as np
import pandas as pd

from coupling.scene import recipe
from coupling.estimate.product_temperature import product_temperature
from coupling.estimate import batch as batch_mod
from coupling.estimate import by_size
from coupling.estimate.engineering import process_quantities
from coupling import interrupts, sizes
from coupling.estimate.indicators import add_rates, indicators
from coupling.estimate.error_budget import error_budget
from coupling.estimate.reasons import why_no_drying
from coupling.output.tables import json_ready
from coupling.statistics.environment import environment_for, load_environment
from coupling.scene.settings import Scene
from reduced import bead
from reduced.ensemble import (EnsembleResult, EnsembleSettings, run_ensemble, run_plan,
                              thermal_time_constant)
from reduced.kernel import (O_N_DES, O_N_HEAT, O_N_SUB, O_T_MAX, O_T_MIN, O_T_SQ, O_T_SUM,
                            O_WALL_HEAT, O_X_MAX, O_X_MIN, O_X_SQ, O_X_SUM)


TS_COLUMNS = ("time_s", "T_mean_C", "T_min_C", "T_max_C", "T_std_K", "X_mean", "X_min", "X_max",
              "X_std", "heating_rate_K_per_s", "drying_rate_per_s", "frac_heating",
              "frac_sublimating", "frac_desorbing", "wall_heat_J", "wall_heat_flow_W")


@dataclass
class ReducedOutcome:
    ts: pd.DataFrame
    beads: pd.DataFrame
    summary: dict
    result: EnsembleResult
    S: float
    hist: np.ndarray | None = None  # (rows of ts, bins) water-content histogram, all replicates


#: the solver resolves the drying with at least this many steps (and rows, `reduced.ensemble`)
MIN_ROWS = 500
#: rows written without --every: the solver's rows thinned to about this many up to the stop
OUTPUT_ROWS = 1000


def ensemble_settings(scene: Scene, S: float, every: float | None = None, **over
                      ) -> EnsembleSettings:
    """The ensemble settings of a scene (simulated time at scaling S). The step resolves the
    drying itself (`min_rows`); `every` is kept for callers that set `min_rows = 0`."""
    duration = scene.process.duration / S
    every_sim = (every if every is not None else scene.process.duration / 1000.0) / S
    st = EnsembleSettings(
        replicates=scene.reduced.replicates, beads=scene.reduced.beads, batch=scene.beads.count,
        duration=duration, every=min(every_sim, duration),
        limit=scene.process.water_content_limit, T_wall=scene.drum.wall_temperature,
        lam_wall=scene.drum.conductivity, T0=scene.beads.initial_temperature,
        X0=scene.beads.initial_water_content, seed=scene.beads.seed,
        wall=scene.effects.wall_conduction, pairs=scene.effects.bead_conduction,
        drying=scene.effects.drying,
        time_step=None if scene.reduced.time_step is None else scene.reduced.time_step / S,
        min_rows=MIN_ROWS, wall_recipe=recipe.schedule(scene, S),
        pressure_recipe=recipe.pressure_schedule(scene, S))
    return replace(st, **over) if over else st


def integrate(law, env, st: EnsembleSettings, progress=None) -> EnsembleResult:
    """`reduced.ensemble.run_ensemble` with SIGINT and SIGTERM deferred to its chunk ends
    (`coupling.interrupts`): an interrupted run returns what it computed (`interrupted`)."""
    with interrupts.deferred():
        return run_ensemble(law, env, st, progress=progress, should_stop=interrupts.requested)


def output_rows(n_rows: int, row_dt: float, every: float | None = None) -> np.ndarray:
    """Which of the solver's `n_rows` rows (`row_dt` apart, the first at 0) go out: every k-th
    with k the nearest whole number of rows to `every`, or, without it, k such that about
    OUTPUT_ROWS remain (at least OUTPUT_ROWS when the solver has them); the last row (the
    run's stop) always."""
    if every is None:
        k = max(1, (n_rows - 1) // OUTPUT_ROWS)
    else:
        k = max(1, int(round(every / row_dt)))
    idx = np.arange(0, n_rows, k)
    if idx[-1] != n_rows - 1:
        idx = np.append(idx, n_rows - 1)
    return idx


def time_series(res: EnsembleResult, S: float, batch: int, index: np.ndarray | None = None
                ) -> pd.DataFrame:
    """Time-series columns (docs/outputs.md §8) from the kernel's per-replicate row sums (the rows
    `index` of them, default all)."""
    rows = res.rows if index is None else res.rows[:, index]
    t_rows = res.t_rows if index is None else res.t_rows[index]
    R, n, _ = rows.shape
    M = res.T.shape[1]
    B = R * M
    n_batches = R * max(1, M // batch)
    tot = rows.sum(axis=0)
    T_mean = tot[:, O_T_SUM] / B
    X_mean = tot[:, O_X_SUM] / B
    T_var = np.maximum(tot[:, O_T_SQ] / B - T_mean**2, 0.0)
    X_var = np.maximum(tot[:, O_X_SQ] / B - X_mean**2, 0.0)
    t = t_rows * S
    heat = tot[:, O_WALL_HEAT] * S  # process J, all simulated beads
    flow = np.zeros(n)
    if n > 1:
        flow[1:] = np.diff(heat) / np.diff(t) / n_batches
        flow[0] = flow[1]
    ts = pd.DataFrame({
        "time_s": t,
        "T_mean_C": T_mean - 273.15,
        "T_min_C": tot[:, O_T_MIN] / n_batches - 273.15,
        "T_max_C": tot[:, O_T_MAX] / n_batches - 273.15,
        "T_std_K": np.sqrt(T_var),
        "X_mean": X_mean,
        "X_min": tot[:, O_X_MIN] / n_batches,
        "X_max": tot[:, O_X_MAX] / n_batches,
        "X_std": np.sqrt(X_var),
        "frac_heating": tot[:, O_N_HEAT] / B,
        "frac_sublimating": tot[:, O_N_SUB] / B,
        "frac_desorbing": tot[:, O_N_DES] / B,
        "wall_heat_J": heat,
        "wall_heat_flow_W": flow,
    })
    return add_rates(ts)[list(TS_COLUMNS)]


def bead_table(law, res: EnsembleResult, S: float) -> pd.DataFrame:
    R, M = res.T.shape
    stage = np.array([[bead.stage(law, res.T[r, i], res.X[r, i]) for i in range(M)]
                      for r in range(R)], dtype=np.int8)
    return pd.DataFrame({
        "replicate": np.repeat(np.arange(R), M),
        "bead": np.tile(np.arange(M), R),
        "T_C": res.T.ravel() - 273.15,
        "X": res.X.ravel(),
        "stage": stage.ravel(),
        "drying_time_s": res.drying_time.ravel() * S,
        "primary_time_s": res.primary_time.ravel() * S,
        "max_icy_T_C": res.icy_peak.ravel() - 273.15,
        "max_icy_time_s": res.icy_peak_time.ravel() * S,
    })


def _why_not(scene: Scene, end: dict, res: EnsembleResult) -> str | None:
    if end["estimate_s"] is not None:
        return None
    reason = why_no_drying(scene)
    if reason is not None:
        return reason
    if res.interrupted:
        return "interrupted before every bead was dry"
    return (f"not reached within process.duration = {scene.process.duration / 3600:.4g} h: "
            f"{end['wet_beads']} beads still above the limit")


def _why_not_primary(scene: Scene, primary: dict, end: dict, res: EnsembleResult,
                     stopped_by: str) -> str | None:
    """Why the last bead did not lose its ice within the run, in words that are true."""
    if primary["estimate_s"] is not None:
        return None
    reason = why_no_drying(scene)
    if reason is not None:
        return reason
    if res.interrupted:
        return "interrupted before every bead was ice-free"
    X_des = scene.material.desorption_threshold
    if stopped_by == "dry":
        return (f"the run stops once every bead is below process.water_content_limit = "
                f"{scene.process.water_content_limit:g}, which is above the ice-free water "
                f"content (material.desorption_threshold = {X_des:g}): beads still held ice")
    return (f"not reached within process.duration = {scene.process.duration / 3600:.4g} h: "
            f"{primary['wet_beads']} beads still held ice")


def _span(t_s: float) -> str:
    from coupling.output.summary_text import format_duration

    return format_duration(t_s).split(" (")[0]


def run_reduced(scene: Scene, *, S: float = 1.0, every: float | None = None, progress=None,
                stats=None, every_option: str | None = None, **over) -> ReducedOutcome:
    """The reduced model for `scene` at thermal time scaling S (1: a user's estimate), with the
    scene's statistics file or the ContactStatistics record `stats`.

    A run whose rows or arrays cannot fit the memory, or that needs more bead-steps than
    `coupling.sizes.MAX_BEAD_STEPS`, is refused before it allocates (InputError naming the keys,
    or `every_option`, the command-line option that set `every`)."""
    t0 = time.perf_counter()
    if S == 1.0 and scene.dem.thermal_time_scaling != 1.0:
        scene = replace(scene, dem=replace(scene.dem, thermal_time_scaling=1.0))
    law = scene.resolved.law(S)
    if stats is None:
        env, info = load_environment(scene)
    else:
        env, info = environment_for(scene, stats, "<in memory>")
    st = ensemble_settings(scene, S, every, **over)
    sizes.check_reduced(scene, st, run_plan(law, env, st), every_option,
                        warn=sizes.stderr_warning("lyodrum"))
    res = integrate(law, env, st, progress)
    # the indicators from every row the solver kept, the table from the rows that go out
    dense = time_series(res, S, scene.beads.count)
    row_dt = (res.t_rows[1] - res.t_rows[0]) * S if res.t_rows.size > 1 else res.dt * S
    index = output_rows(res.t_rows.size, row_dt, every)
    ts = time_series(res, S, scene.beads.count, index)
    beads = bead_table(res.law_end if res.law_end is not None else law, res, S)
    if env.sizes is not None:
        beads = by_size.with_diameters(beads, scene.beads.diameters(), st.beads)
    end = batch_mod.batch_end(beads, scene.beads.count, "drying_time_s")
    primary = batch_mod.batch_end(beads, scene.beads.count, "primary_time_s")
    T_sub = scene.process.sublimation_temperature  # at time 0 when the pressure changes
    T_sub_rows = recipe.sublimation_temperature_at(scene, dense["time_s"].to_numpy(float))
    inds = indicators(dense, T_sub_rows, primary["estimate_s"], scene.indicators)
    stopped_by = ("interrupted" if res.interrupted
                  else "dry" if end["estimate_s"] is not None else "duration")
    notes = list(scene.notes) + list(res.notes) + list(info.get("notes", ()))
    interval = float(ts["time_s"].iloc[1] - ts["time_s"].iloc[0]) if len(ts) > 1 else 0.0
    if every is not None and len(ts) > 1 and abs(interval - every) > 1e-6 * every:
        notes.append(f"rows every {_span(interval)}: the nearest whole number of the solver's "
                     f"rows ({_span(row_dt)} apart) to --every {_span(every)}; the solver's "
                     "step is set by accuracy, not by --every")
    tau = thermal_time_constant(law, env, bead.conductivity(law, st.X0))
    budget = error_budget(scene, S, res, end, info.get("record"), tau)
    summary = {
        "scene": str(scene.path),
        "model": "reduced",
        "drying_end_s": end["estimate_s"],
        "drying_end_ci_s": end["ci_s"],
        "primary_drying_end_s": primary["estimate_s"],
        "primary_drying_end_ci_s": primary["ci_s"],
        "reason": _why_not(scene, end, res),
        "primary_drying_end_reason": _why_not_primary(scene, primary, end, res, stopped_by),
        "method": end["method"],
        "water_content_limit": scene.process.water_content_limit,
        "beads": int(beads.shape[0]),
        "batch_beads": scene.beads.count,
        "replicates": st.replicates,
        "wet_beads": end["wet_beads"],
        "drying_time_quantiles_s": batch_mod.drying_time_quantiles(beads, "drying_time_s"),
        "indicators": inds,
        "energy_closure": res.energy_closure,
        "heat_delivered_J": float(res.wall_heat.sum()) * S,
        "wall_time_s": time.perf_counter() - t0,
        "solver_wall_time_s": res.wall_time_s,
        "time_step_s": res.dt * S,
        "output_interval_s": interval if len(ts) > 1 else None,
        "solver_rows": int(res.t_rows.size),
        "stopped_by": stopped_by,
        "numerical_error_s": budget["total_s"],
        "error_budget": budget,
        "solver_mode": res.mode,
        "thermal_time_scaling": S,
        "sublimation_temperature_C": T_sub - 273.15,
        "contact_model": info["model"],
        "statistics": info["statistics"],
        "statistics_provisional": info["provisional"],
        "statistics_method": info["provenance"].get("method"),
        "effects": list(scene.effects.on()),
        "process_time_simulated_s": float(ts["time_s"].iloc[-1]),
        "interrupted": res.interrupted,
        "notes": notes,
        "process_quantities": process_quantities(scene, ts, end["estimate_s"]),
        "product_temperature": product_temperature(scene, res.icy_peak, res.icy_peak_time, S),
    }
    if env.sizes is not None:  # a polydisperse batch: the ends of each size class
        sc = info["record"].size_classes
        summary["size_classes"] = by_size.class_ends(beads, env.sizes, sc, st.beads)
        summary["segregation_index"] = sc.segregation.get("index")
    return ReducedOutcome(ts, beads, json_ready(summary), res, S,
                          res.hist[:, index].sum(axis=0))


def estimate_fields(scene: Scene, summary: dict) -> dict:
    """The `estimate --json` object of a reduced run: its summary, the scene's name and where
    its contact statistics came from (shared by `estimate` and `sweep`)."""
    fields = dict(summary)
    fields["name"] = scene.name
    fields["contact_statistics"] = {"provisional": fields.get("statistics_provisional"),
                                    "method": fields.get("statistics_method"),
                                    "file": fields.get("statistics")}
    return fields
