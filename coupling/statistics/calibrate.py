"""Contact statistics from a short, mechanics-only DEM run (`lyodrum calibrate`) (docs/model.md §6).

The run compiles the scene's mechanical effects only (gravity, rolling friction; no thermal
effect), fills and settles the bed, turns the drum for D simulated seconds (default
`DEFAULT_REVOLUTIONS` revolutions, `STILL_DURATION_S` at 0 rpm) and samples every bead's
contacts every `SAMPLE_S`. The warm-up is *detected*, not assumed: the per-frame wall-contact
fraction, coordination number, mean speed and angle of repose are cut into blocks, and the statistics window starts with the
first block that agrees with all later blocks within their errors
(`coupling.statistics.calibration.steady_state_start`). The discarded warm-up, the sampling error of each
statistic (batch means) and whether a steady state was found are in the file.
"""
from __future__ import annotations

import math
import sys
import time
from datetime import datetime, timezone
from pathlib import Path

import numpy as np

from coupling import sizes
from coupling.errors import InputError
from coupling.statistics.calibration import (DEFAULT_BRIDGING_S, contact_statistics, steady_state_start)
from coupling.dem_run.guard import run_contained
from coupling.dem_run.stability import check_time_step
from coupling.statistics.file import mechanics_of
from coupling.statistics.window_length import (DEFAULT_RUN_REVOLUTIONS,
                                               ESTIMATE_WINDOW_REVOLUTIONS, MIN_RUN_REVOLUTIONS)
from dem.observers import ContactSampler, FlowSampler, PathSampler

SAMPLE_S = 0.02  # [s simulated] the anchor's sampling interval
#: a window shorter than this is flagged short, and a run too short for it (under
#: MIN_RUN_REVOLUTIONS) refused unless --allow-short; the default run holds the detected warm-up
#: (~0.1-0.3 revolutions) and such a window: the estimate's ends are within 1 % from here on
#: (coupling.statistics.window_length)
MIN_REVOLUTIONS = ESTIMATE_WINDOW_REVOLUTIONS
DEFAULT_REVOLUTIONS = DEFAULT_RUN_REVOLUTIONS
STILL_DURATION_S = 2.0  # default at 0 rpm: the bed is at rest after settling
BLOCK_MIN_S = 0.5  # warm-up detection blocks: a tenth of a revolution, at least this
MIN_WINDOW_FRACTION = 0.5  # the window keeps at least this fraction of the run
#: peak memory of a calibration per sampled bead-frame [bytes]: 250 measured by
#: benchmarks/stats_file_size.py (peak RSS of 500-5,000 beads, 2026-12-24; 247 on 2026-12-25,
#: after compact samples, blocks and the cached chunk loop lowered the fixed part: a 2,000-bead
#: 12 s calibration 910 -> 629 MB). A 50,000-bead default calibration (4500 frames) needs ~52 GiB.
PEAK_BYTES_PER_BEAD_FRAME = 250.0


def default_duration(scene) -> float:
    """Simulated seconds of the default calibration run."""
    w = abs(scene.drum.speed)
    return DEFAULT_REVOLUTIONS * 2.0 * math.pi / w if w > 0 else STILL_DURATION_S


def revolutions(scene, seconds: float) -> float:
    """Drum revolutions in `seconds` of simulated time (inf at 0 rpm: a bed at rest)."""
    w = abs(scene.drum.speed)
    return seconds * w / (2.0 * math.pi) if w > 0 else math.inf


#: Wall cost of a calibration per bead and DEM step, with its samplers: the shipped
#: scenes/paper_drum.stats.json (500 beads, 5,486,338 steps, 443.6 s wall; 2026-12-15, one
#: thread of a 2-core AMD EPYC virtual machine shared with other jobs).
NS_PER_BEAD_STEP = 162.0
COST_BASIS = ("162 ns per bead-step, measured by the shipped paper_drum calibration on one "
              "thread of a 2-core AMD EPYC VM; a loaded machine takes 2-3x, the first run adds "
              "~10-25 s of numba compilation")


def calibration_mechanics(scene):
    """(MechParams, dem Effects) of a calibration run: the scene's mechanics with its mechanical
    effects only (gravity, rolling friction), whichever engine runs it."""
    import dataclasses

    from coupling.dem_run.setup import mechanics

    mech_effects = dataclasses.replace(
        scene.effects, **{f.name: False for f in dataclasses.fields(scene.effects)
                          if f.name not in ("gravity", "rolling_friction")})
    return mechanics(scene, mech_effects)


def expected_cost(scene, duration: float | None = None) -> dict:
    """The default (or given) duration of a scene's calibration and its expected wall time."""
    duration = default_duration(scene) if duration is None else float(duration)
    dt = calibration_mechanics(scene)[0].dt
    steps = duration / dt
    return {"duration_s": duration, "revolutions": revolutions(scene, duration),
            "time_step_s": dt, "steps": steps, "beads": scene.beads.count,
            "wall_s": steps * scene.beads.count * NS_PER_BEAD_STEP * 1e-9, "basis": COST_BASIS}


def cost_text(scene) -> str:
    """The `calibrate SCENE --help` paragraph of a scene."""
    c = expected_cost(scene)
    rev = "" if not math.isfinite(c["revolutions"]) else f" ({c['revolutions']:g} revolutions)"
    return (f"For {scene.path}: default --duration {c['duration_s']:.3g} s{rev}; "
            f"{c['beads']} beads x {c['steps']:.3g} steps of {c['time_step_s']:.3g} s -> expected "
            f"wall time ~{c['wall_s']:.0f} s ({c['wall_s'] / 60:.1f} min) at {c['basis']}.")


def detect_warmup(samples, flow: dict, scene) -> tuple[int, bool, int]:
    """(first frame of the window, steady state found, block frames).

    Detection series per frame: wall-contact fraction, coordination number, mean bead speed
    and angle of repose (the last two show the onset of the flow, to which the contact
    statistics are slow to react).
    """
    w = abs(scene.drum.speed)
    block_s = max(BLOCK_MIN_S, 0.1 * 2.0 * math.pi / w) if w > 0 else BLOCK_MIN_S
    block = max(8, int(round(block_s / samples.dt)))
    touch = (samples.wall_F > 0).mean(axis=1)
    coord = 2.0 * np.bincount(samples.pair_frame, minlength=samples.n_frames) / samples.n_beads
    series = [touch, coord, np.asarray(flow["mean_speed_m_per_s"], float)]
    repose = np.asarray(flow["repose_deg"], float)
    if np.isfinite(repose).mean() > 0.9:  # a bed with a surface (not a few scattered beads)
        series.append(np.where(np.isfinite(repose), repose, np.nanmedian(repose)))
    start = steady_state_start(np.stack(series, axis=1), block)
    limit = int((1.0 - MIN_WINDOW_FRACTION) * samples.n_frames)
    if start is None or start > limit:
        return limit, False, block
    return start, True, block


def _code_version() -> str:
    from importlib.metadata import PackageNotFoundError, version

    try:
        return version("lyodrum")
    except PackageNotFoundError:
        return "unknown"


#: an interrupted calibration keeps its window only when it sampled at least this many frames
MIN_PARTIAL_FRAMES = 10


def partial_path(out) -> Path:
    """Where an interrupted calibration keeps its statistics: beside --out, never over it
    (``x.stats.json`` -> ``x.stats.partial.json``)."""
    out = Path(out)
    stem = out.name[:-len(".json")] if out.name.endswith(".json") else out.name
    return out.with_name(stem + ".partial.json")


def calibrate(scene, duration: float | None = None, *, progress: bool = True,
              keep_partial: bool = False):
    """Run the mechanics-only DEM of `scene` and reduce it to `ContactStatistics`.

    SIGINT or SIGTERM stop the run at the end of a chunk: KeyboardInterrupt, or, with
    `keep_partial`, the statistics of the frames sampled so far, with
    ``provenance["interrupted"]`` saying how far it got (KeyboardInterrupt still when fewer
    than `MIN_PARTIAL_FRAMES` were sampled)."""
    duration = default_duration(scene) if duration is None else float(duration)
    params, samplers, run, segregation = sample_run(scene, duration, progress=progress,
                                                    keep_partial=keep_partial)
    return reduce_samples(scene, params, samplers, run, requested_s=duration,
                          segregation=segregation)


def sample_run(scene, duration: float, *, progress: bool = True, keep_partial: bool = False):
    """The calibration's DEM run without its reduction: (params, `[ContactSampler,
    FlowSampler, PathSampler]`, the run's provenance for `reduce_samples`, the segregation
    sampler or None). `calibrate` reduces it to one window; a study of the window's length
    cuts the same samples into many (`window_statistics`)."""
    from coupling.dem_run.setup import Progress, initial_simulation

    params, effects = calibration_mechanics(scene)
    if duration < MIN_PARTIAL_FRAMES * SAMPLE_S:
        raise InputError("--duration", (), f"{duration:g} s: the contacts are sampled every "
                         f"{SAMPLE_S:g} s; a calibration needs at least "
                         f"{MIN_PARTIAL_FRAMES * SAMPLE_S:g} s")
    # the samples kept and their reduction (forces, gap codes and flags per bead, ~3 pairs and
    # near pairs per bead, widened to float64/int64 and sorted): refused before the run when
    # they cannot fit, not killed by the kernel an hour into it
    sizes.check_dem(scene, params, duration, option="--duration",
                    frames={"--duration": (duration / SAMPLE_S,
                                           scene.beads.count * PEAK_BYTES_PER_BEAD_FRAME)},
                    warn=sizes.stderr_warning("lyodrum calibrate"))
    # a step above the stable one, or an impact too fast for the stiffness: exit 2 before the run
    time_step_warning = check_time_step(
        scene, params, warn=lambda text: print(f"lyodrum calibrate: warning: {text}",
                                               file=sys.stderr))
    wall0 = time.perf_counter()
    sim, fill = initial_simulation(scene, params, effects)
    sampler = ContactSampler(SAMPLE_S)
    flow = FlowSampler(SAMPLE_S)
    # the gas gap's and radiation's geometry at the scene's cut-off, whatever effects it asks
    # for: one calibration serves the scene with and without them
    path_sampler = PathSampler(SAMPLE_S, scene.process.gas.cutoff, moduli=(
        params.Y_eff_real_bead_bead, params.Y_eff_bead_bead, params.Y_eff_real_bead_wall,
        params.Y_eff_bead_wall))
    end_step = int(round(duration / sim.dt))
    bar = Progress(end_step, sim.step, sim.dt, sim.n, "calibrate") if progress else None
    interrupted = None
    # a polydisperse bed: where its small beads are, every frame (the segregation index)
    segregation = segregation_sampler(scene)
    observers = [sampler, flow, path_sampler] + ([segregation] if segregation else [])
    try:
        # a bed that blows up or loses a bead: exit 2 naming it, never statistics of it
        run_contained(scene, sim, end_step, observers, on_chunk=bar,
                      outcome="no statistics file written")
    except KeyboardInterrupt:
        if not keep_partial or sampler.count < MIN_PARTIAL_FRAMES:
            raise
        interrupted = {"at_s": sim.time, "of_s": duration,
                       "note": "interrupted: the window is what was sampled up to here"}
    finally:
        if bar is not None:
            bar.close(sim)
    rate = bar.steps_per_s() if bar is not None else math.nan
    samplers = [sampler, flow, path_sampler]
    del sampler, path_sampler, observers  # reduce_samples lets go of their blocks as it goes
    return params, samplers, {
        "method": ("lyodrum calibrate: mechanics-only DEM (effects "
                   f"{', '.join(effects.on()) or 'none'}), contacts sampled every "
                   f"{SAMPLE_S:g} s; Hertz radii from the elastic normal force with the real "
                   "moduli; warm-up detected by block means of the wall-contact fraction and "
                   "coordination number; gaps to the walls, layer flags and near pairs "
                   f"(surfaces < {scene.process.gas.cutoff * 1e3:g} mm apart) sampled with "
                   "them for the gas gap and radiation; new contacts as impacts with their speed "
                   "from the contact's energy balance (collisional conduction)"),
        "dem": {"time_step_s": sim.dt, "steps": sim.step, "simulated_s": sim.time,
                "stiffness_scaling": params.stiffness_scaling,
                "youngs_modulus_real_Pa": params.youngs_modulus,
                "youngs_modulus_used_Pa": params.youngs_modulus_used,
                "seed": scene.beads.seed, "filling": fill,
                "particle_steps_per_s": sim.n * rate if math.isfinite(rate) else None,
                "time_step_warning": time_step_warning},
        "wall_time_s": time.perf_counter() - wall0,
        "interrupted": interrupted}, segregation


def size_classes_of(scene) -> tuple[np.ndarray, str, np.ndarray] | None:
    """(interior class edges [m], rule, each bead's diameter [m]) of a polydisperse scene's
    batch (`coupling.statistics.by_size.class_bounds`); None for one size."""
    if not scene.beads.polydisperse:
        return None
    from coupling.statistics.by_size import class_bounds

    d = np.asarray(scene.beads.diameters(), float)
    bounds, rule = class_bounds(scene.beads.size_distribution, d)
    return bounds, rule, d


def segregation_sampler(scene):
    """The `dem.segregation.SegregationSampler` of a polydisperse scene, None for one size."""
    spec = size_classes_of(scene)
    if spec is None:
        return None
    from coupling.statistics.by_size import small_classes
    from dem.segregation import SegregationSampler

    from reduced.statistics_record import class_index

    bounds, _, d = spec
    cls = class_index(bounds, d)
    small = small_classes(np.bincount(cls, minlength=bounds.size + 1))[cls]
    return SegregationSampler(SAMPLE_S, small)


def reduce_samples(scene, params, samplers: list, run: dict, *, requested_s: float,
                   segregation=None):
    """The `ContactStatistics` of a calibration run from its three samplers `[ContactSampler,
    FlowSampler, PathSampler]`, whichever engine ran it: warm-up detected, window cut,
    provenance completed with `run` (its "method", "dem", "wall_time_s", "interrupted", and
    anything an engine adds). The list is emptied, so that the samplers' blocks are freed as
    soon as their samples are taken (the caller must hold no other reference). A polydisperse
    scene's statistics are also kept per size class (`coupling.statistics.by_size`), with the
    segregation index from `segregation` (its `dem.segregation.SegregationSampler`, or None)."""
    sampler, flow, path_sampler = samplers
    samplers.clear()
    samples = sampler.samples(release=True)
    del sampler
    start, steady, block = detect_warmup(samples, flow.table(), scene)
    n_sampled, t0 = samples.n_frames, samples.t0
    window = samples.frames(start, n_sampled)
    del samples  # the window copies the pairs it keeps; the dense forces are shared views
    paths = path_sampler.samples(release=True).frames(start, n_sampled)
    del path_sampler
    info = {"steady_state_found": steady, "block_s": block * window.dt,
            "discarded_s": window.t0 - t0}
    core = None if segregation is None else segregation.series()[start:n_sampled]
    return window_statistics(scene, params, window, paths, run, requested_s=requested_s,
                             warmup=info, segregation_core=core)


def window_statistics(scene, params, window, paths, run: dict, *, requested_s: float,
                      warmup: dict, segregation_core=None):
    """The `ContactStatistics` of one window of a calibration's samples (`window`, `paths`:
    the `ContactSamples` and `PathSamples` of its frames), with the provenance `run` (see
    `reduce_samples`) and `warmup` (``steady_state_found``, ``block_s``, ``discarded_s``: the
    simulated time before the window)."""
    window_rev = revolutions(scene, window.window_s)
    steady = warmup["steady_state_found"]
    provenance = {
        "scene": str(scene.path), "scene_digest": scene.digest,
        "overrides": list(scene.overrides),
        "code_version": _code_version(),
        "created": datetime.now(timezone.utc).isoformat(timespec="seconds"),
        "provisional": False,
        # a window under MIN_REVOLUTIONS: the bed's slow memory (buried beads) is cut short;
        # carried into every estimate's notes (coupling.statistics.environment.environment_for)
        "short_window": bool(window_rev < MIN_REVOLUTIONS),
        "window_revolutions": window_rev if math.isfinite(window_rev) else None,
        "requested_s": requested_s,
        "method": run["method"],
        "dem": run["dem"],
        "warmup": {**warmup,
                   "series": "wall-contact fraction, coordination number, mean speed, angle of "
                             "repose per sample",
                   "rule": "first block whose means lie within 2.5 scatter units (successive "
                           "differences of the later block means) of the later blocks' mean"
                           if steady else "no steady state found: the first half discarded"},
        "wall_time_s": run.get("wall_time_s"),
        "interrupted": run.get("interrupted"),
        **{k: v for k, v in run.items() if k not in ("method", "dem", "wall_time_s", "interrupted")},
        "sampling_errors": "batch means over 8 sub-windows of the statistics window: the error "
                           "of this run's time averages (0 for a bed at rest, whose fill alone "
                           "sets them)",
    }
    sized = {}
    spec = size_classes_of(scene)
    if spec is not None:
        bounds, rule, d = spec
        sized = {"radii": 0.5 * d, "classes": (bounds, rule, segregation_core)}
    return contact_statistics(
        window, R=params.bead_radius, R_drum=params.drum_radius, E_bead=params.youngs_modulus,
        nu_bead=params.poisson_ratio, E_wall=params.wall_youngs_modulus,
        nu_wall=params.wall_poisson_ratio, caps=True, bridging_s=DEFAULT_BRIDGING_S,
        warmup_s=warmup["discarded_s"], mechanics=mechanics_of(scene), provenance=provenance,
        paths=paths, **sized)


def check_duration(scene, duration: float | None, allow_short: bool) -> None:
    """Refuse a run too short for a window of MIN_REVOLUTIONS (under MIN_RUN_REVOLUTIONS) unless
    asked for (InputError, exit 2)."""
    if duration is None or allow_short:
        return
    rev = revolutions(scene, float(duration))
    if rev < MIN_RUN_REVOLUTIONS:
        period = 2 * math.pi / abs(scene.drum.speed)
        raise InputError("--duration", (), f"{duration:g} s is {rev:.2g} drum revolutions at "
                         f"{scene.drum.speed * 60 / (2 * math.pi):g} rpm: a calibration window "
                         f"needs at least {MIN_REVOLUTIONS:g} (the estimate's ends within 1 %), "
                         f"a run at least {MIN_RUN_REVOLUTIONS:g} "
                         f"({MIN_RUN_REVOLUTIONS * period:.3g} s; "
                         f"default {default_duration(scene):.3g} s); --allow-short runs it anyway "
                         "and flags the statistics as short")
