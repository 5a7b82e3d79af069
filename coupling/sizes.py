"""What a run will cost, estimated before it allocates anything: refuse what cannot fit (exit 2,
with the numbers), warn of what will take long.

- The reduced model (`check_reduced`): its output rows and per-bead arrays against the memory,
  its bead-steps (replicates x beads x steps over `process.duration`) against `MAX_BEAD_STEPS`.
- The DEM (`check_dem`): its steps (particle-steps against `MAX_PARTICLE_STEPS`), its cell list
  (a drum of 1e308 m is ~inf cells), its bead arrays and the frames its samplers keep.
- A sweep grid (`check_grid`): at most `MAX_SWEEP_POINTS` points.

Rates in the messages are typical figures of this code on one core (benchmarks/README.md):
they say the order of the wall time, not a promise.
"""
from __future__ import annotations

import math
import os
import sys

from coupling.errors import InputError

#: the most bead-steps a reduced run may need (~1 day at `REDUCED_RATE`)
MAX_BEAD_STEPS = 2e11
#: above this many, the run says how long it may take (~1.5 h)
WARN_BEAD_STEPS = 1e10
#: bead-steps per wall second, typical on one core (coarse draws 2-5e6, benchmarks/README.md;
#: the replay of recorded contacts ~1-2e6)
REDUCED_RATE = 2e6
#: more output rows than this: the output interval, not the ensemble, sets the memory
MANY_ROWS = 1e6
#: the most particle-steps a DEM run may need (~1 year at `DEM_RATE`)
MAX_PARTICLE_STEPS = 1e14
WARN_PARTICLE_STEPS = 1e10
DEM_RATE = 3e6  # particle-steps per wall second, typical (benchmarks/README.md)
#: the most cells of the DEM's neighbour grid (8 bytes each, plus per-cell work per build)
MAX_CELLS = 1e8
MAX_SWEEP_POINTS = 1e6
#: memory per DEM bead [bytes]: state, contacts (~6 listed pairs each), thermal arrays
DEM_BYTES_PER_BEAD = 2000.0


def memory_limit() -> float:
    """The memory a run may plan to use [bytes]: 80 % of this machine's physical memory."""
    try:
        return 0.8 * os.sysconf("SC_PAGE_SIZE") * os.sysconf("SC_PHYS_PAGES")
    except (ValueError, OSError, AttributeError):
        return 8e9


def _bytes(n: float) -> str:
    for unit, size in (("TB", 1e12), ("GB", 1e9), ("MB", 1e6)):
        if n >= size:
            return f"{n / size:.3g} {unit}"
    return f"{n:.3g} bytes"


def wall_time_text(seconds: float) -> str:
    """"~3.2 h", "~140 days" (an order of magnitude)."""
    if not math.isfinite(seconds):
        return "forever"
    for unit, size in (("years", 3.156e7), ("days", 86400.0), ("h", 3600.0), ("min", 60.0)):
        if seconds >= 2 * size if unit in ("years", "days") else seconds >= size:
            return f"~{seconds / size:.3g} {unit}"
    return f"~{seconds:.2g} s"


def check_reduced(scene, st, plan, every_option: str | None = None, warn=None) -> None:
    """Refuse a reduced run (`reduced.ensemble.run_plan`) that cannot fit: InputError naming
    the keys that set the size; warn (``warn(text)``) of one that will take long."""
    file = str(scene.path)
    limit = memory_limit()
    if not plan.bytes <= limit:
        if plan.rows > MANY_ROWS:  # the output interval, not the ensemble
            keys = (every_option or "process.duration",)
            what = (f"{plan.rows:.3g} output rows (one every {plan.every:.3g} s of "
                    f"{st.duration:.3g} s simulated) of {st.replicates} replicates")
        else:
            keys = ("reduced.replicates", "reduced.beads")
            what = f"{st.replicates} replicates x {st.beads} beads ({plan.rows} output rows)"
        raise InputError(file if keys[0][:2] != "--" else keys[0], () if keys[0][:2] == "--"
                         else keys, f"{what} need {_bytes(plan.bytes)} of memory, more than the "
                         f"{_bytes(limit)} this machine allows a run")
    if not plan.bead_steps <= MAX_BEAD_STEPS:
        keys = (("reduced.time_step",) if scene.reduced.time_step is not None else ()) + (
            "process.duration",)
        steps = plan.bead_steps / max(st.replicates * st.beads, 1)
        how = " (the recorded contacts replayed frame by frame)" if plan.replay else ""
        raise InputError(file, keys, f"steps of {plan.dt:.3g} s{how} over {st.duration:.3g} s "
                         f"simulated are {steps:.3g} steps per bead, {plan.bead_steps:.3g} "
                         f"bead-steps for {st.replicates} x {st.beads} beads: more than the "
                         f"{MAX_BEAD_STEPS:.0e} a run may take ({wall_time_text(plan.bead_steps / REDUCED_RATE)} "
                         f"at ~{REDUCED_RATE:.0e} bead-steps/s): set reduced.time_step = "
                         '"auto" or a larger step, or shorten process.duration')
    if plan.bead_steps > WARN_BEAD_STEPS and warn is not None:
        warn(f"up to {plan.bead_steps:.3g} bead-steps (steps of {plan.dt:.3g} s): "
             f"{wall_time_text(plan.bead_steps / REDUCED_RATE)} at a typical "
             f"{REDUCED_RATE:.0e} bead-steps/s (the run stops earlier once every bead is dry)")


def check_dem(scene, params, sim_duration: float, *, frames: dict | None = None,
              option: str = "--duration", warn=None) -> None:
    """Refuse a DEM run of `sim_duration` simulated seconds that cannot fit: too many steps,
    a neighbour grid of too many cells, bead arrays or sampled frames beyond the memory.

    `frames` maps an option or key to (frames kept, bytes per frame) of a sampler (the
    trajectory, the calibration's contact samples)."""
    file = str(scene.path)
    n, dt = scene.beads.count, params.dt
    cell = 2.0 * params.bead_radius
    cells = (2.0 * params.drum_radius / cell) ** 2 * max(params.drum_length / cell, 1.0) \
        if cell > 0 else math.inf
    if not cells <= MAX_CELLS:
        raise InputError(file, ("drum.diameter", "drum.length", "beads.diameter"),
                         f"a drum of {2 * params.drum_radius:.3g} x {params.drum_length:.3g} m for "
                         f"beads of {2 * params.bead_radius:.3g} m is {cells:.3g} cells of the "
                         f"DEM's neighbour grid, more than {MAX_CELLS:.0e}")
    limit = memory_limit()
    need = n * DEM_BYTES_PER_BEAD
    if not need <= limit:
        raise InputError(file, ("beads.count",), f"{n} beads need ~{_bytes(need)} of memory in "
                         f"the DEM, more than the {_bytes(limit)} this machine allows a run")
    for what, (count, per_frame) in (frames or {}).items():
        total = count * per_frame
        if not total <= limit:
            raise InputError(what if what.startswith("--") else file,
                             () if what.startswith("--") else (what,),
                             f"{count:.3g} frames of {n} beads are {_bytes(total)}, more than the "
                             f"{_bytes(limit)} this machine allows a run")
    steps = sim_duration / dt
    particle_steps = steps * n
    if not particle_steps <= MAX_PARTICLE_STEPS:
        keys = ("dem.time_step",) if scene.dem.time_step is not None else ()
        raise InputError(option if not keys else file, keys or (),
                         f"{sim_duration:.3g} s simulated in steps of {dt:.3g} s are {steps:.3g} "
                         f"steps of {n} beads ({particle_steps:.3g} particle-steps), more than the "
                         f"{MAX_PARTICLE_STEPS:.0e} a run may take "
                         f"({wall_time_text(particle_steps / DEM_RATE)} at ~{DEM_RATE:.0e} "
                         "particle-steps/s)")
    if particle_steps > WARN_PARTICLE_STEPS and warn is not None:
        warn(f"{steps:.3g} steps of {dt:.3g} s for {n} beads ({particle_steps:.3g} particle-steps) "
             f"take {wall_time_text(particle_steps / DEM_RATE)} at a typical "
             f"{DEM_RATE:.0e} particle-steps/s")


#: the most rows a time series of the bed-average model may have
MAX_TABLE_ROWS = 1e7


def check_rows(duration: float, every: float, option: str | None, file: str) -> None:
    """Refuse a time series of more than `MAX_TABLE_ROWS` rows (``--every`` far below the
    duration) before it is built."""
    rows = duration / every
    if not rows <= MAX_TABLE_ROWS:
        raise InputError(option or file, () if option else ("process.duration",),
                         f"one row every {every:.3g} s over {duration:.3g} s is {rows:.3g} rows, "
                         f"more than the {MAX_TABLE_ROWS:.0e} a time series holds")


def check_grid(axes) -> None:
    """Refuse a sweep grid of more than `MAX_SWEEP_POINTS` points before it is built."""
    points = math.prod(len(v) for _, v in axes) if axes else 1
    if points > MAX_SWEEP_POINTS:
        sizes = " x ".join(f"{len(v)} ({k})" for k, v in axes)
        raise InputError("--set", tuple(k for k, _ in axes),
                         f"the grid has {sizes} = {points:.3g} points, more than the "
                         f"{MAX_SWEEP_POINTS:.0e} a sweep runs")


def stderr_warning(prefix: str):
    """A `warn` callback printing one line, ``prefix: warning: TEXT``, on stderr."""
    return lambda text: print(f"{prefix}: warning: {text}", file=sys.stderr)
