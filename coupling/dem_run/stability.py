"""Hard cases of a DEM run: the stable time step, impacts too fast for the contacts, beads
that leave the drum (used by `lyodrum dem` through `coupling.dem_run.setup`).

- `check_time_step` before the run: a step above the stable one (min of the Rayleigh time and
  half the Hertz contact time, five automatic steps) is refused, exit 2 naming dem.time_step
  and the stable step; a given step above the automatic one is run with a warning; an impact
  speed that would sink a bead deeper than its radius into the wall is refused.
- `check_containment` after every compiled chunk: a bead with a non-finite position or its
  centre outside the drum raises `BeadLeftDrum`; `instability_error` turns it into the one-line
  InputError naming the bead, the time and the stable step.
"""
from __future__ import annotations

import math

import numpy as np

from coupling.errors import InputError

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
                            "; give dem.time_step below it for placements this fast"))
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
