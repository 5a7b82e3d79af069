"""Cross-validation of the reduced model against full thermal DEM (docs/model.md §6).

Honest calibration: the reduced model sees only the mechanical contact statistics of a short
mechanics-only DEM run (`calibrate`), never the DEM's thermal results. Then both run the same
scene at the same thermal time scaling S (like for like, docs/model.md §6):

- the full thermal DEM with `n_seeds` seeds, each: random fill and settling, a warm-up of
  `WARMUP_REVOLUTIONS` drum revolutions without heat (so that, as in the calibration window,
  the bed is in its steady rolling flow when heat starts: t = 0), then conduction and drying
  until its last bead is dry;
- the reduced model with `reduced.replicates` replicates of one batch each.

S is chosen to fit the wall-time budget from the DEM's measured speed and the reduced model's
own estimate of the drying end at S = 1.
"""
from __future__ import annotations

import dataclasses
import math
import sys
import time
from dataclasses import dataclass

import numpy as np
import pandas as pd

from coupling.statistics.window_length import (CALIBRATION_WARMUP_REVOLUTIONS,
                                               VALIDATE_WINDOW_REVOLUTIONS)
from coupling.estimate import batch as batch_mod
from coupling.studies.compare import curve_differences, relative_error, relative_standard_error
from coupling.studies.seed_pool import rounds, run_seeds, worker_slot
from coupling.dem_run.guard import run_contained
from coupling.dem_run.stability import check_time_step
from coupling.estimate.indicators import indicators
from coupling.estimate.reduced_run import TS_COLUMNS, run_reduced
from coupling.scene.recipe import sublimation_temperature_at
from coupling.scene.settings import Scene
from coupling import interrupts

WARMUP_REVOLUTIONS = 2.0
DEFAULT_SEEDS = 3
BUDGET_SHARE_DEM = 0.75  # of the budget left after calibration; the rest is slack
DRY_MARGIN = 1.5  # the DEM may run this much beyond the reduced estimate of the drying end
# The reduced model replays the calibration window's contacts in a scaled run and cuts the bed's
# memory at the window's length: the replay's ends fall within 3 % of the DEM from a window of
# 16 revolutions on (8: -3.4 % on the paper scene at S = 1e4; coupling.statistics.window_length).
# The run adds the warm-up its detection discards.
CALIBRATION_REVOLUTIONS = VALIDATE_WINDOW_REVOLUTIONS + CALIBRATION_WARMUP_REVOLUTIONS


def with_scaling(scene: Scene, S: float) -> Scene:
    return dataclasses.replace(scene, dem=dataclasses.replace(scene.dem, thermal_time_scaling=S))


@dataclass
class DemRun:
    ts: pd.DataFrame
    beads: pd.DataFrame
    summary: dict
    wall_time_s: float
    particle_steps_per_s: float


def warmup_seconds(scene: Scene) -> float:
    w = abs(scene.drum.speed)
    return WARMUP_REVOLUTIONS * 2.0 * math.pi / w if w > 0 else 0.0


def thermal_dem(scene: Scene, seed: int, max_process_s: float, *, every: float | None = None,
                progress: bool = True, checkpoint=None) -> DemRun:
    """One thermal DEM run of `scene` (its S) from a steady rolling bed, until every bead is dry
    or `max_process_s` of process time.

    With `checkpoint` (a folder) the thermal run saves its state there periodically and when a
    signal stops it, and a call with the same arguments and folder continues from there bit for
    bit (`coupling.studies.seed_checkpoint`); the wall time counts every part."""
    from coupling.dem_run.setup import CheckpointObserver, Progress, initial_simulation
    from coupling.dem_run.thermal import bead_table, setup_thermal, summary, timeseries
    from coupling.studies import seed_checkpoint
    from dem.checkpoint import checkpoint_path

    S = float(scene.dem.thermal_time_scaling)
    params, effects = scene.resolved.mechanics
    check_time_step(scene, params)  # a step above the stable one: exit 2 before the run
    wall0 = time.perf_counter()
    sim_duration = max_process_s / S
    ck_steps = seed_checkpoint.period_steps(scene.beads.count)
    key = (None if checkpoint is None else
           seed_checkpoint.run_key(scene, seed, max_process_s, every, ck_steps))
    payload = None if checkpoint is None else seed_checkpoint.load(checkpoint, key)
    # a bed that blows up or loses a bead: exit 2 naming it, never a comparison with it
    outcome = f"DEM seed {seed} of validate, nothing written"
    if payload is None:
        sim, _ = initial_simulation(scene, params, effects, seed)
        run_contained(scene, sim, sim.step + int(round(warmup_seconds(scene) / sim.dt)), [],
                      outcome=outcome)
        t0, start_step = sim.time, sim.step
        before = {"wall_s": 0.0, "timed_steps": 0, "timed_s": 0.0}
    else:
        sim = seed_checkpoint.simulation(payload, params, effects, scene.beads.count, checkpoint)
        extra = payload["extra"]
        t0 = float(extra["t0"])
        start_step = int(extra["start_step"])
        before = {k: extra[k] for k in ("wall_s", "timed_steps", "timed_s")}
        print(f"validate: DEM seed {seed} at S = {S:g}: continuing from "
              f"{checkpoint_path(checkpoint)} at {(sim.time - t0) * S / 3600:.3f} h of process "
              "time", file=sys.stderr, flush=True)
    end_step = start_step + int(round(sim_duration / sim.dt))  # this call's cap
    run = setup_thermal(scene, sim, params, sim_duration, every=every, t0=t0)
    observers = [run.sampler]
    steps0, tw = sim.step, time.perf_counter()

    def spent() -> dict:
        now = time.perf_counter()
        return {"t0": t0, "start_step": start_step, "wall_s": before["wall_s"] + now - wall0,
                "timed_steps": before["timed_steps"] + sim.step - steps0,
                "timed_s": before["timed_s"] + now - tw}

    ck = None
    if checkpoint is not None:
        ck = CheckpointObserver(ck_steps * sim.dt, checkpoint, key, [run.sampler], start=t0,
                                extra=spent)
        observers.append(ck)
        if payload is not None:
            seed_checkpoint.restore_observers(payload, observers, checkpoint)
    bar = (Progress(end_step, sim.step, sim.dt, sim.n, f"dem seed {seed}",
                    position=worker_slot()) if progress else None)

    def all_dry() -> bool:  # the coupling's state now (a resumed run replaced the first one)
        return not np.isnan(run.coupling.state.drying_time).any()

    stopped = False
    try:
        run_contained(scene, sim, end_step, observers, on_chunk=bar, outcome=outcome,
                      should_stop=all_dry)
    except KeyboardInterrupt:
        stopped = True
        if ck is not None:  # stopped between chunks: the state is whole
            ck.save(sim, saved_count=ck.count)
        raise
    finally:
        if bar is not None:  # an interrupted run's bar keeps its total (not 100 %)
            bar.close(sim, "interrupted, checkpoint saved" if stopped and ck is not None
                      else "interrupted" if stopped else "every bead dry" if all_dry() else None,
                      complete=not stopped)
    run.sampler.finish(sim)
    total = spent()
    rate = sim.n * total["timed_steps"] / max(total["timed_s"], 1e-9)
    ts = timeseries(run)
    ts["time_s"] = ts["time_s"] - t0 * S
    beads = bead_table(run, sim)
    for col in ("drying_time_s", "primary_time_s"):
        beads[col] = beads[col] - t0 * S
    s = summary(run, scene, sim)
    for key_ in ("drying_end_s", "primary_drying_end_s"):
        if s.get(key_) is not None:
            s[key_] -= t0 * S
    return DemRun(ts, beads, s, total["wall_s"], rate)


def mean_curves(runs: list[pd.DataFrame]) -> pd.DataFrame:
    """Average time series over DEM seeds on their common rows (minima and maxima averaged over
    the batches, docs/outputs.md §8)."""
    n = min(len(r) for r in runs)
    stack = np.stack([r[list(TS_COLUMNS)].to_numpy(float)[:n] for r in runs])
    return pd.DataFrame(stack.mean(axis=0), columns=list(TS_COLUMNS))


def envelope_standard_errors(runs: list[pd.DataFrame], mean: pd.DataFrame,
                             candidate: pd.DataFrame) -> dict:
    """Largest standard error over the seeds of the DEM's batch minimum and maximum of X on the
    rows both runs cover: the scatter the DEM's own envelopes carry (a batch extreme is noisy)."""
    n = len(mean)
    t = mean["time_s"].to_numpy(float)
    inside = t <= float(candidate["time_s"].iloc[-1])
    out = {}
    for col in ("X_min", "X_max"):
        if len(runs) < 2 or inside.sum() < 1:
            out[col] = None
            continue
        stack = np.stack([r[col].to_numpy(float)[:n] for r in runs])
        se = stack.std(axis=0, ddof=1) / math.sqrt(len(runs))
        out[col] = float(se[inside].max())
    return out


#: the fastest the DEM runs here [particle-steps per wall second] (benchmarks/README.md:
#: 2-6e6 on one core), for a lower bound of what a validation costs
FASTEST_DEM_RATE = 6e6


def minimum_wall_time(scene: Scene, n_seeds: int = DEFAULT_SEEDS) -> tuple[float, str]:
    """A lower bound of a validation's wall time [s] before any of its DEM runs, and what it
    counts: the calibration (`CALIBRATION_REVOLUTIONS`) and the seeds' warm-ups (side by side on
    the cores, `coupling.studies.seed_pool.rounds`), at the scene's measured DEM rate (its
    statistics file) or `FASTEST_DEM_RATE`, whichever is faster."""
    from coupling.statistics.calibrate import default_duration

    dt = scene.resolved.mechanics[0].dt
    w = abs(scene.drum.speed)
    calibration_s = (CALIBRATION_REVOLUTIONS * 2.0 * math.pi / w if w > 0
                     else default_duration(scene))
    rate = max(FASTEST_DEM_RATE, _measured_rate(scene))
    n = scene.beads.count
    steps = (calibration_s + rounds(n_seeds) * warmup_seconds(scene)) / dt
    what = (f"the calibration ({calibration_s:.3g} s simulated) and {n_seeds} DEM warm-ups of "
            f"{warmup_seconds(scene):.3g} s, {steps:.3g} steps of {n} beads at most "
            f"{rate:.2g} particle-steps/s")
    return steps * n / rate, what


def _measured_rate(scene: Scene) -> float:
    """The particle-steps per second the scene's statistics file measured (0: none)."""
    import json

    path = scene.reduced.statistics
    try:
        with open(path, encoding="utf-8") as f:
            rate = json.load(f)["provenance"]["dem"]["particle_steps_per_s"]
        return float(rate) if isinstance(rate, (int, float)) and 0 < rate < 1e12 else 0.0
    except Exception:  # no file, or not one of ours: the default bound
        return 0.0


def choose_scaling(*, budget_s: float, spent_s: float, seed_rounds: int, n_beads: int,
                   dt: float, rate: float, warmup_s: float, drying_end_s: float) -> float:
    """The smallest S whose DEM runs fit the budget: wall = rounds x (warm-up + DRY_MARGIN x
    drying end / S) / dt x N / rate, where `seed_rounds` is how many seeds' run times the seeds
    take one after the other (`coupling.studies.seed_pool.rounds`: side by side on the cores)."""
    per_step = n_beads / rate
    fixed = seed_rounds * warmup_s / dt * per_step
    left = BUDGET_SHARE_DEM * (budget_s - spent_s) - fixed
    if left <= 0:
        return math.inf
    return max(1.0, seed_rounds * DRY_MARGIN * drying_end_s / dt * per_step / left)


def reusable_statistics(scene: Scene, min_simulated_s: float):
    """(path, record) of a DEM calibration of the scene's mechanics at least `min_simulated_s`
    long: the scene's own statistics file, else the calibration cache; None when neither."""
    from coupling.statistics import cache as calibration_cache
    from coupling.errors import InputError
    from coupling.statistics.file import read_statistics

    own = scene.reduced.statistics
    if scene.reduced.contacts.model == "statistics" and own is not None and own.is_file():
        try:
            stats = read_statistics(own)
        except InputError:
            stats = None
        if (stats is not None and calibration_cache.matches(stats, scene)
                and calibration_cache.simulated_s(stats) >= min_simulated_s
                * (1.0 - calibration_cache.TOLERANCE)):
            return own, stats
    return calibration_cache.lookup(scene, min_simulated_s)


def reduced_force_mode(mode: str) -> str | None:
    """`validate --reduced-mode` -> `EnsembleSettings.force_mode`: ``auto`` is the estimate's own
    choice at that S, ``replay`` the recorded contact network, ``renewal`` the modes an S = 1
    estimate uses (the exact walk or the coarse draws, chosen by the step as `estimate` does)."""
    return {"auto": None, "replay": "replay", "renewal": "renewal"}[mode]


def dem_runs(scene: Scene, S: float, n_seeds: int, max_process: float, every: float | None,
             store=None, log=None) -> tuple[list, list[str]]:
    """The `n_seeds` thermal DEM runs of `scene` at S (seeds ``beads.seed + 1000 k``); with a
    `store` folder (`coupling.studies.dem_store`) a stored run is reused and a new one stored,
    and an unfinished one continues from the checkpoint it left in the store.
    The seeds still to run go side by side on the machine's cores
    (`coupling.studies.seed_pool`)."""
    from coupling.studies.dem_store import load_run, run_dir, save_run

    seeds = [scene.beads.seed + 1000 * (k + 1) for k in range(n_seeds)]
    done, notes = {}, []
    for seed in seeds:
        stored = None if store is None else load_run(store, scene, S, seed)
        if stored is not None:
            if log:
                log(f"validate: S = {S:g}, DEM seed {seed}: stored run reused")
            notes.extend(stored.notes)
            done[seed] = stored

    def finished(seed, run):
        if store is not None:
            save_run(store, scene, S, seed, run, every)

    done.update(run_seeds(thermal_dem, with_scaling(scene, S),
                          [s for s in seeds if s not in done], max_process, every, finished,
                          log, checkpoint_of=None if store is None else
                          (lambda seed: run_dir(store, S, seed))))
    return [done[seed] for seed in seeds], notes


def reduced_at(scene: Scene, S: float, stats, every: float | None, mode: str):
    """(the reduced run at S in `mode`, its wall time [s])."""
    t = time.perf_counter()
    red = run_reduced(with_scaling(scene, S), S=S, stats=stats, every=every,
                      force_mode=reduced_force_mode(mode))
    return red, time.perf_counter() - t


def batch_icy_peak(beads: pd.DataFrame) -> float | None:
    """The hottest icy bead of a batch [degC], the mean over the batches (`replicate`): the DEM
    seeds' and the reduced replicates' peaks alike, whatever their numbers (docs/model.md §9)."""
    if "max_icy_T_C" not in beads or not np.isfinite(beads["max_icy_T_C"]).any():
        return None
    return float(beads.groupby("replicate")["max_icy_T_C"].max().mean())


def compare(scene: Scene, S: float, stats, dem: list, every: float | None,
            mode: str = "auto", reduced=None) -> dict:
    """The reduced model at S (`mode`, see `reduced_force_mode`; `reduced` = a
    `reduced_at` result already run) against the DEM runs `dem`: the `validate --json` object
    of docs/outputs.md §5 plus `tables` (not JSON)."""
    red, reduced_wall = reduced or reduced_at(scene, S, stats, every, mode)
    dem_wall = sum(r.wall_time_s for r in dem)
    dem_beads = pd.concat([r.beads.assign(replicate=k) for k, r in enumerate(dem)],
                          ignore_index=True)
    ends = {c: batch_mod.batch_end(dem_beads, scene.beads.count, c)
            for c in ("drying_time_s", "primary_time_s")}
    dem_ts = mean_curves([r.ts for r in dem])
    envelope_se = envelope_standard_errors([r.ts for r in dem], dem_ts, red.ts)
    diff = curve_differences(dem_ts, red.ts)
    rse = {c: relative_standard_error(e) for c, e in ends.items()}
    dem_primary = ends["primary_time_s"]["estimate_s"]
    peak_dem, peak_red = batch_icy_peak(dem_beads), batch_icy_peak(red.beads)
    return {
        "scene": str(scene.path),
        "thermal_time_scaling": S,
        "drying_end_s": {"dem": ends["drying_time_s"]["estimate_s"],
                         "reduced": red.summary["drying_end_s"]},
        "primary_drying_end_s": {"dem": dem_primary,
                                 "reduced": red.summary["primary_drying_end_s"]},
        "drying_end_rel_error": relative_error(red.summary["drying_end_s"],
                                               ends["drying_time_s"]["estimate_s"]),
        "primary_drying_end_rel_error": relative_error(red.summary["primary_drying_end_s"],
                                                       dem_primary),
        **{k: diff[k] for k in ("max_abs_dX_mean", "max_abs_dT_mean_K", "max_abs_dX_min",
                                "max_abs_dX_max")},
        "compared_span_s": diff["compared_span_s"],
        "dem_X_min_se": envelope_se["X_min"],
        "dem_X_max_se": envelope_se["X_max"],
        "drying_end_dem_rel_se": rse["drying_time_s"],
        "primary_drying_end_dem_rel_se": rse["primary_time_s"],
        "max_icy_C": {"dem": peak_dem, "reduced": peak_red},
        # a criterion only where icy beads can rise above T_sub (the paper's law pins them)
        "max_icy_abs_error_K": (None if peak_dem is None or peak_red is None
                                or not scene.effects.vapour_transport
                                else abs(peak_red - peak_dem)),
        "drying_end_dem_per_seed_s": ends["drying_time_s"]["per_replicate_s"],
        "dem_seeds": len(dem),
        "dem_wall_time_s": dem_wall,
        "dem_particle_steps_per_s": float(np.median([r.particle_steps_per_s for r in dem])),
        "dem_energy_closure": max(r.summary["energy_closure"] or 0.0 for r in dem),
        "reduced_mode": mode,
        "reduced_wall_time_s": reduced_wall,
        "reduced_replicates": red.summary["replicates"],
        "reduced_solver_mode": red.summary["solver_mode"],
        "indicators": {"dem": indicators(dem_ts, sublimation_temperature_at(
                           scene, dem_ts["time_s"].to_numpy(float)), dem_primary,
                           scene.indicators),
                       "reduced": red.summary["indicators"]},
        "tables": {"dem": dem_ts, "reduced": red.ts},
        **_class_comparison(scene, stats, dem_beads, red.summary),
    }


def _class_comparison(scene: Scene, stats, dem_beads: pd.DataFrame, reduced: dict) -> dict:
    """A polydisperse batch: `size_classes`, the drying ends per size class of both models
    (`coupling.estimate.by_size.compared_class_ends`), and the calibration's segregation
    index; nothing for one size."""
    sc = getattr(stats, "size_classes", None)
    if sc is None or "diameter_m" not in dem_beads or not reduced.get("size_classes"):
        return {}
    from coupling.estimate.by_size import compared_class_ends

    return {"size_classes": compared_class_ends(dem_beads, reduced["size_classes"], sc,
                                                scene.beads.diameters()),
            "segregation_index": sc.segregation.get("index")}


def calibrated(scene: Scene, stats, calibration_s: float | None, log):
    """The statistics to validate with: `stats` as given, else a mechanics-only calibration long
    enough that its window holds the bed's slow memory (buried beads)."""
    if stats is not None:
        return stats
    from coupling.statistics import cache as calibration_cache
    from coupling.statistics.calibrate import calibrate

    if calibration_s is None and abs(scene.drum.speed) > 0:
        calibration_s = CALIBRATION_REVOLUTIONS * 2.0 * math.pi / abs(scene.drum.speed)
    found = reusable_statistics(scene, calibration_s or 0.0)
    if found is not None:
        log(f"validate: contact statistics {found[0]} (same mechanics, a DEM run of "
            f"{calibration_cache.simulated_s(found[1]):.4g} s): no calibration needed")
        return found[1]
    log("validate: calibrating the contact statistics on a mechanics-only DEM run")
    stats = calibrate(scene, calibration_s)
    calibration_cache.store(stats, scene, warn=log)
    return stats


def validate(scene: Scene, *, budget_s: float = 1800.0, n_seeds: int = DEFAULT_SEEDS,
             S: float | None = None, calibration_s: float | None = None, stats=None,
             log=None, mode: str = "auto", store=None) -> dict:
    """Calibrate, choose S, run the reduced model and the DEM seeds, compare (module docstring).

    Returns the `validate --json` object of docs/outputs.md §5 plus `tables` (not JSON): the DEM's
    mean curves and the reduced curves."""
    log = log or (lambda msg: print(msg, file=sys.stderr))
    wall0 = time.perf_counter()
    stats = calibrated(scene, stats, calibration_s, log)
    rate = (stats.provenance.get("dem", {}) or {}).get("particle_steps_per_s") or 1e6
    dt = scene.resolved.mechanics[0].dt
    log("validate: the reduced model's estimate at S = 1 (to choose S)")
    pilot = run_reduced(scene, S=1.0, stats=stats)
    interrupts.check()  # an interrupted run is partial: stop here
    t_dry = pilot.summary["drying_end_s"]
    if t_dry is None:
        raise ValueError("the reduced model finds no drying end within process.duration: "
                         "nothing to validate")
    if S is None:
        S = choose_scaling(budget_s=budget_s, spent_s=time.perf_counter() - wall0,
                           seed_rounds=rounds(n_seeds), n_beads=scene.beads.count, dt=dt,
                           rate=rate, warmup_s=warmup_seconds(scene), drying_end_s=t_dry)
        if not math.isfinite(S):
            raise ValueError("the budget is too small for the DEM warm-up alone")
    log(f"validate: thermal time scaling S = {S:.4g} (reduced estimate of the drying end at "
        f"S = 1: {t_dry / 3600:.3g} h)")
    every = scene.process.duration / 1000.0
    reduced = reduced_at(scene, S, stats, every, mode)
    interrupts.check()
    t_red = reduced[0].summary["drying_end_s"]
    max_process = min(scene.process.duration, DRY_MARGIN * 2.0 * t_red
                      if t_red else scene.process.duration)
    dem, notes = dem_runs(scene, S, n_seeds, max_process, every, store, log)
    out = compare(scene, S, stats, dem, every, mode, reduced)
    out["statistics_provenance"] = dict(stats.provenance)
    out["notes"] = notes
    out["wall_time_s"] = time.perf_counter() - wall0
    return out
