"""Set-up and run-loop helpers shared by the DEM commands (`dem`, `calibrate`, `validate`).

The scene's mechanics (`mechanics`), the bed at t = 0 (`initial_simulation`: the settled random
fill or the `[[beads.at]]` placement), the warm-up before flow statistics (`warmup_window`,
INTERFACE.md: two drum revolutions after filling, none at 0 rpm), Ctrl-C as a flag checked
between compiled chunks (`SigintFlag`), the progress bar (`Progress`) and the periodic
checkpoint observer (`CheckpointObserver`).
"""
from __future__ import annotations

import math
import signal
import sys
import time

import numpy as np

from coupling.errors import InputError
from dem.checkpoint import save_checkpoint
from dem.observers import Observer

#: revolutions of warm-up after filling before the flow statistics (INTERFACE.md)
WARMUP_REVOLUTIONS = 2.0


def mechanics(scene, effects=None):
    """(MechParams, dem Effects) of a scene; `effects` overrides the scene's switches."""
    from dem.effects import Effects
    from dem.params import MechParams

    params = MechParams.from_scene(scene)
    eff = Effects.from_settings(scene.effects if effects is None else effects)
    return params, eff


def initial_simulation(scene, params, effects, seed: int | None = None):
    """The simulation at t = 0: the settled random fill, or the explicit placement.

    Returns (sim, info) with info about the filling (settling time, whether it settled).
    """
    from dem.fill import fill_and_settle, place
    from dem.simulate import Simulation

    seed = scene.beads.seed if seed is None else seed
    if scene.beads.at:
        beads = place(params, [p.position for p in scene.beads.at],
                      [p.velocity for p in scene.beads.at])
        return Simulation(params, effects, beads), {"filling": "placement", "settle_s": 0.0}
    from coupling.staged_fill import DrumFull, staged_fill_and_settle

    t = time.perf_counter()
    n = scene.beads.count
    how = "random insertion + settling at rest"
    try:
        try:
            bed = fill_and_settle(params, effects, n, seed)
        except ValueError as exc:  # more than one random insertion places
            if not effects.gravity:
                raise
            print(f"lyodrum: {exc}; pouring the rest in stages above the settled bed",
                  file=sys.stderr)
            bed, stages = staged_fill_and_settle(params, effects, n, seed)
            how = f"random insertion in {stages} stages above the settled bed + settling at rest"
    except ValueError as exc:  # beads that do not fit the drum even in stages
        reach = (f"a bed poured in stages holds here "
                 f"({100 * solid_fraction(params, exc.placed):.0f} %)"
                 if isinstance(exc, DrumFull) else
                 "one random insertion without overlap reaches (about 25-30 %)")
        raise InputError(scene.path, ("beads.count", "beads.diameter", "drum.diameter",
                                      "drum.length"),
                         f"{exc}: the {n} beads are {100 * solid_fraction(params, n):.0f} % of "
                         f"the drum volume, more than {reach}; use fewer beads or a larger "
                         "drum") from None
    except FloatingPointError as exc:  # the bed blew up while settling
        raise InputError(scene.path, _stability_keys(scene),
                         f"the bed became unstable while settling before t = 0 ({exc}); "
                         f"{_stable_step_text(params)}") from None
    sim = Simulation(params, effects, bed.beads, bed.contacts, step=0, t0=0.0)
    return sim, {"filling": how, "settle_s": bed.settle_time,
                 "settled": bool(bed.settled), "settle_wall_s": time.perf_counter() - t}


def revolution_s(scene) -> float:
    """One drum revolution [s], inf at 0 rpm."""
    w = abs(scene.drum.speed)
    return 2.0 * math.pi / w if w > 0 else math.inf


def warmup_window(scene, sim_duration: float) -> tuple[float, str]:
    """Warm-up before the flow statistics [s simulated] and the rule that chose it."""
    rev = revolution_s(scene)
    if not math.isfinite(rev):
        return 0.0, "0 rpm: none beyond the settling before t = 0 (or the placement)"
    w = WARMUP_REVOLUTIONS * rev
    if w < sim_duration:
        return w, f"{WARMUP_REVOLUTIONS:g} drum revolutions after filling"
    return 0.5 * sim_duration, (f"first half of the run: the run is not longer than the default "
                                f"warm-up ({WARMUP_REVOLUTIONS:g} revolutions = {w:g} s); the "
                                "bed may not have reached its steady flow")


class SigintFlag:
    """Turns Ctrl-C into a flag checked between compiled chunks (the state stays whole)."""

    def __init__(self):
        self.hit = False
        self._old = None

    def __enter__(self):
        self._old = signal.signal(signal.SIGINT, self._handle)
        return self

    def _handle(self, signum, frame):
        if self.hit:  # a second Ctrl-C: give up at once
            raise KeyboardInterrupt
        self.hit = True
        print("\nlyodrum: interrupted, writing what was computed so far ...", file=sys.stderr)

    def __exit__(self, *exc):
        signal.signal(signal.SIGINT, self._old)
        return False


class Progress:
    """tqdm bar on stderr: simulated time and steps per second; also times the chunks."""

    def __init__(self, end_step: int, start_step: int, dt: float, n_beads: int, label: str):
        from tqdm import tqdm

        self.bar = tqdm(total=end_step, initial=start_step, unit="step", file=sys.stderr,
                        desc=label, dynamic_ncols=True, mininterval=0.5, leave=False)
        self.dt, self.n = dt, n_beads
        self.first = None  # (wall time, step) after the first chunk: excludes compilation
        self.last = None

    def __call__(self, sim) -> None:
        now = time.perf_counter()
        if self.first is None:
            self.first = (now, sim.step)
        self.last = (now, sim.step)
        self.bar.n = sim.step
        rate = self.steps_per_s()
        self.bar.set_postfix_str(f"t={sim.time:.3f} s sim, {rate:.0f} steps/s"
                                 if math.isfinite(rate) else f"t={sim.time:.3f} s sim",
                                 refresh=False)
        self.bar.update(0)

    def steps_per_s(self) -> float:
        if self.first is None or self.last[1] == self.first[1]:
            return math.nan
        return (self.last[1] - self.first[1]) / (self.last[0] - self.first[0])

    def close(self):
        self.bar.close()


class CheckpointObserver(Observer):
    """Saves the simulation and the other observers every `period` (put it last)."""

    name = "checkpoint"

    def __init__(self, period, directory, key, observers, start=0.0):
        super().__init__(period, start)
        self.directory, self.key, self.observers = directory, key, observers

    def save(self, sim, saved_count=None):
        states = {o.name: o.get_state() for o in self.observers}
        # the count this observer will have once this call returns
        states[self.name] = {"count": self.count + 1 if saved_count is None else saved_count}
        return save_checkpoint(self.directory, key=self.key, step=sim.step,
                               state=sim.get_state(), observers=states)

    def observe(self, sim) -> None:
        if sim.step > 0:  # nothing to keep at the very start
            self.save(sim)


# ------------------------------------------------------------------ hard cases (agent ROBUST)
#: the stable step is this fraction of the undamped Hertz contact time at the highest expected
#: impact speed: velocity Verlet needs at least ~2 steps per contact (a linear spring is stable
#: below (2/pi) t_c = 0.64 t_c; the Hertz spring stiffens with the overlap)
STABLE_HERTZ_FRACTION = 0.5


def solid_fraction(params, n: int) -> float:
    """Volume of n beads over the drum volume, n (4/3) pi R^3 / (pi R_drum^2 L)."""
    beads = n * 4.0 / 3.0 * math.pi * params.bead_radius ** 3
    return beads / (math.pi * params.drum_radius ** 2 * params.drum_length)


def stable_time_step(params, impact_speed: float | None = None) -> dict[str, float]:
    """The largest step the mechanics stay stable with, and its pieces [s].

    stable = min(dt_R, 0.5 t_c(v)) with the Rayleigh time dt_R and the Hertz contact time
    t_c of `dem.timestep` (used modulus) at the impact speed v: `impact_speed`, else the one
    the automatic step expects. The automatic step is 0.2 dt_R or 0.1 t_c, five times below.
    Measured on a 30-bead bed in a 40 x 20 mm drum (tests/dem/test_hard_cases.py): dt_R runs,
    2 dt_R blows up while the bed settles.
    Returns `stable`, `auto`, `rayleigh`, `hertz`, `impact_speed`.
    """
    from dem.timestep import auto_time_step_parts, expected_impact_speed

    auto = auto_time_step_parts(params)["dt"]
    v = expected_impact_speed(params) if impact_speed is None else impact_speed
    parts = auto_time_step_parts(params.with_(impact_speed=v))
    stable = min(parts["rayleigh"], STABLE_HERTZ_FRACTION * parts["hertz"])
    return {"stable": stable, "auto": auto, "rayleigh": parts["rayleigh"],
            "hertz": parts["hertz"], "impact_speed": v}


def impact_speed(scene, params) -> float:
    """Highest expected impact speed [m/s]: the automatic step's, or a placement's speed plus
    the wall speed and a fall across the drum when a `[[beads.at]]` velocity is larger."""
    from dem.timestep import expected_impact_speed

    v = expected_impact_speed(params)
    fastest = max((math.hypot(*b.velocity) for b in scene.beads.at), default=0.0)
    return max(v, fastest + v) if fastest > 0.0 else v


def wall_impact_overlap(params, v: float) -> float:
    """Largest overlap of a bead hitting the wall head-on at speed v, undamped Hertz [m]:
    1/2 m v^2 = 8/15 Y* sqrt(R) delta^(5/2)  ->  delta = (15 m v^2 / (16 Y* sqrt(R)))^(2/5)."""
    return (15.0 * params.bead_mass * v * v
            / (16.0 * params.Y_eff_bead_wall * math.sqrt(params.bead_radius))) ** 0.4


def _stable_step_text(params, v=None) -> str:
    s = stable_time_step(params, v)
    return (f"the time step {params.dt:.3g} s is probably too large for the contact stiffness: "
            f"stable step ~{s['stable']:.3g} s (Rayleigh time {s['rayleigh']:.3g} s, Hertz "
            f"contact time {s['hertz']:.3g} s at {s['impact_speed']:.3g} m/s; faster beads need "
            f"a smaller step), automatic step {s['auto']:.3g} s")


def _stability_keys(scene) -> tuple[str, ...]:
    keys = ("dem.time_step", "dem.stiffness_scaling")
    return keys + ("beads.at",) if scene.beads.at else keys


def check_time_step(scene, params, warn=None) -> str | None:
    """Refuse a time step above the stable step and placements too fast for the stiffness;
    warn when a given step is above the automatic one.

    Raises InputError (exit 2): an impact speed (`impact_speed`: a `[[beads.at]]` velocity, or
    the wall speed and a fall across the drum) that would drive a bead deeper into the wall
    than its radius (`wall_impact_overlap` >= R: the contacts are too soft for it, the bead
    would pass the wall), or a step (given, or automatic with such placements) above
    `stable_time_step` at `impact_speed`, naming dem.time_step and the stable step. Returns the
    warning text (also passed to `warn`, e.g. a print to stderr) when the automatic step < a
    given dt <= stable, else None.
    """
    v = impact_speed(scene, params)
    delta = wall_impact_overlap(params, v)
    if delta >= params.bead_radius:
        if v > stable_time_step(params)["impact_speed"]:  # a placement's velocity
            i = max(range(len(scene.beads.at)), key=lambda k: math.hypot(*scene.beads.at[k].velocity))
            keys, cure = (f"beads.at[{i}].velocity", "dem.stiffness_scaling"), "a slower bead"
        else:  # the wall speed and a fall across the drum, as the automatic step expects
            keys, cure = ("dem.stiffness_scaling", "drum.speed", "drum.diameter"), "a slower drum"
        raise InputError(scene.path, keys,
                         f"a bead hitting the wall at {v:.3g} m/s would overlap it by "
                         f"{delta * 1e3:.3g} mm, more than its radius "
                         f"{params.bead_radius * 1e3:.3g} mm, and pass through: the used "
                         f"modulus {params.youngs_modulus_used:.3g} Pa is too soft for this "
                         f"speed ({cure} or a larger dem.stiffness_scaling)")
    dt = params.dt
    s = stable_time_step(params, v)
    if dt > s["stable"]:
        given = scene.dem.time_step is not None
        raise InputError(scene.path, "dem.time_step" if given else ("dem.time_step", "beads.at"),
                         f"{dt:.3g} s{'' if given else ' (automatic)'} is too large for the "
                         f"contact stiffness: the stable step is ~{s['stable']:.3g} s (Rayleigh "
                         f"time {s['rayleigh']:.3g} s, Hertz contact time {s['hertz']:.3g} s at "
                         f"{s['impact_speed']:.3g} m/s at the used modulus)"
                         + ('; the automatic step is '
                            f'{s["auto"]:.3g} s (dem.time_step = "auto")' if given else
                            f"; give dem.time_step below it for placements this fast"))
    if scene.dem.time_step is not None and dt > s["auto"]:
        text = (f"{scene.path}: dem.time_step: {dt:.3g} s is above the automatic step "
                f"{s['auto']:.3g} s (0.2 Rayleigh time, 0.1 Hertz contact time) though below the "
                f"stable step ~{s['stable']:.3g} s: contacts are resolved coarsely")
        if warn is not None:
            warn(text)
        return text
    return None


class BeadLeftDrum(Exception):
    """A bead's position is non-finite or its centre is outside the drum (`bead`, `time`)."""

    def __init__(self, bead: int, time_s: float, what: str):
        self.bead, self.time, self.what = bead, time_s, what
        super().__init__(what)


def check_containment(sim) -> None:
    """Raise BeadLeftDrum for the first bead whose position is non-finite or whose centre is
    outside the drum (rho > R_drum or |z| > L/2: an overlap beyond a bead radius, which no
    resolved contact reaches)."""
    p = sim.params
    x = sim.x
    finite = np.isfinite(x).all(axis=1)
    rho = np.hypot(x[:, 0], x[:, 1])
    with np.errstate(invalid="ignore"):
        outside = ~finite | (rho > p.drum_radius) | (np.abs(x[:, 2]) > 0.5 * p.drum_length)
    if not outside.any():
        return
    i = int(np.argmax(outside))
    if not finite[i]:
        what = f"bead {i} has a non-finite position at t = {sim.time:.6g} s simulated"
    else:
        what = (f"bead {i} left the drum at t = {sim.time:.6g} s simulated: its centre is "
                f"{rho[i] * 1e3:.4g} mm from the axis at z = {x[i, 2] * 1e3:.4g} mm (drum radius "
                f"{p.drum_radius * 1e3:.4g} mm, half length {0.5 * p.drum_length * 1e3:.4g} mm)")
    n_out = int(outside.sum())
    if n_out > 1:
        what += f" ({n_out} beads in all)"
    raise BeadLeftDrum(i, sim.time, what)


def instability_error(scene, sim, exc: BaseException, summary_path) -> InputError:
    """The one-line error of a run whose bed became unstable (non-finite or escaped bead)."""
    try:
        check_containment(sim)
        what = str(exc)  # e.g. a FloatingPointError whose state is whole again: keep its text
    except BeadLeftDrum as left:
        what = left.what
    return InputError(scene.path, _stability_keys(scene),
                      f"{what}; {_stable_step_text(sim.params)}; the run stopped there, partial "
                      f"summary in {summary_path}")
