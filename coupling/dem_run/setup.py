"""Set-up and run-loop helpers shared by the DEM commands (`dem`, `calibrate`, `validate`).

The scene's mechanics (`mechanics`), the bed at t = 0 (`initial_simulation`: the settled random
fill or the `[[beads.at]]` placement), the warm-up before flow statistics (`warmup_window`,
docs/outputs.md §3: two drum revolutions after filling, none at 0 rpm), the progress bar (`Progress`)
and the periodic checkpoint observer (`CheckpointObserver`). Ctrl-C and SIGTERM are flags
checked between compiled chunks (`coupling.interrupts`).
"""
from __future__ import annotations

import math
import sys
import time

import numpy as np

from coupling.dem_run.stability import _stability_keys, _stable_step_text, solid_fraction
from coupling.errors import InputError
from dem.checkpoint import save_checkpoint
from dem.observers import Observer

#: revolutions of warm-up after filling before the flow statistics (docs/outputs.md §3)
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
    sizes = bead_sizes(scene)  # {} for one size: the params' bead
    if scene.beads.at:
        beads = place(params, [p.position for p in scene.beads.at],
                      [p.velocity for p in scene.beads.at], **sizes)
        return Simulation(params, effects, beads), {"filling": "placement", "settle_s": 0.0}
    from coupling.dem_run.staged_fill import DrumFull, staged_fill_and_settle, staged_fill_sized

    t = time.perf_counter()
    n = scene.beads.count
    how = "random insertion + settling at rest"
    try:
        try:
            bed = fill_and_settle(params, effects, n, seed, **sizes)
        except ValueError as exc:  # more than one random insertion places
            if not effects.gravity:
                raise
            print(f"lyodrum: {exc}; pouring the rest in stages above the settled bed",
                  file=sys.stderr)
            if sizes:
                bed, stages = staged_fill_sized(params, effects, sizes["radius"],
                                                sizes["mass"], seed)
            else:
                bed, stages = staged_fill_and_settle(params, effects, n, seed)
            how = f"random insertion in {stages} stages above the settled bed + settling at rest"
    except ValueError as exc:  # beads that do not fit the drum even in stages
        reach = (f"a bed poured in stages holds here "
                 f"({100 * _fraction(params, exc.placed, sizes):.0f} %)"
                 if isinstance(exc, DrumFull) else
                 "one random insertion without overlap reaches (about 25-30 %)")
        raise InputError(scene.path, ("beads.count", "beads.diameter", "drum.diameter",
                                      "drum.length"),
                         f"{exc}: the {n} beads are {100 * _fraction(params, n, sizes):.0f} % of "
                         f"the drum volume, more than {reach}; use fewer beads or a larger "
                         "drum") from None
    except FloatingPointError as exc:  # the bed blew up while settling
        raise InputError(scene.path, _stability_keys(scene),
                         f"the bed became unstable while settling before t = 0 ({exc}); "
                         f"{_stable_step_text(params)}") from None
    sim = Simulation(params, effects, bed.beads, bed.contacts, step=0, t0=0.0)
    return sim, {"filling": how, "settle_s": bed.settle_time,
                 "settled": bool(bed.settled), "settle_wall_s": time.perf_counter() - t}


def _fraction(params, k: int, sizes: dict) -> float:
    """The drum volume k beads fill (`solid_fraction`; of a distribution at its mean volume)."""
    if not sizes:
        return solid_fraction(params, k)
    volume = float(np.mean(4.0 / 3.0 * np.pi * sizes["radius"] ** 3))
    return k * volume / (np.pi * params.drum_radius ** 2 * params.drum_length)


def bead_sizes(scene) -> dict:
    """Each bead's radius and mechanical mass m_d,i (1 + X_0) of a polydisperse scene, as the
    keyword arguments `radius`, `mass` of `dem.fill`; {} for one size."""
    b = scene.beads
    if b.size_distribution is None:
        return {}
    return {"radius": 0.5 * np.asarray(b.diameters()),
            "mass": b.dry_masses() * (1.0 + b.initial_water_content)}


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


class Progress:
    """tqdm bar on stderr: simulated time and steps per second; also times the chunks."""

    def __init__(self, end_step: int, start_step: int, dt: float, n_beads: int, label: str,
                 position: int | None = None):
        """`position`: the bar's line among the bars of parallel processes (tqdm's; they share
        tqdm's lock, `coupling.studies.seed_pool`), so that they do not overwrite each other."""
        from tqdm import tqdm

        # one rate: the postfix's, which leaves out the first chunk (numba compilation)
        self.bar = tqdm(total=end_step, initial=start_step, unit="step", file=sys.stderr,
                        desc=label, dynamic_ncols=True, mininterval=0.5, leave=False,
                        position=position,
                        bar_format="{desc}: {percentage:3.0f}%|{bar}| {n_fmt}/{total_fmt} "
                                   "steps [{elapsed}]{postfix}")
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

    def close(self, sim=None, why: str | None = None, complete: bool = True):
        """End the bar at the run's actual stop (`sim`'s step: the end, or earlier when the run
        was complete before it, e.g. every bead dry) and keep that line; an incomplete run
        (interrupted) keeps its total."""
        if sim is not None:
            self(sim)
            if complete:
                self.bar.total = max(min(self.bar.total, sim.step), 1)
            if why:
                self.bar.set_postfix_str(f"{self.bar.postfix}, {why}" if self.bar.postfix
                                         else why, refresh=False)
            self.bar.leave = True
            self.bar.refresh()
        self.bar.close()


class CheckpointObserver(Observer):
    """Saves the simulation and the other observers every `period` (put it last); `extra`, a
    callable, gives the checkpoint's ``extra`` member at each save (what the run's caller must
    know to continue it)."""

    name = "checkpoint"

    def __init__(self, period, directory, key, observers, start=0.0, extra=None):
        super().__init__(period, start)
        self.directory, self.key, self.observers = directory, key, observers
        self.extra = extra

    def save(self, sim, saved_count=None):
        states = {o.name: o.get_state() for o in self.observers}
        # the count this observer will have once this call returns
        states[self.name] = {"count": self.count + 1 if saved_count is None else saved_count}
        return save_checkpoint(self.directory, key=self.key, step=sim.step,
                               state=sim.get_state(), observers=states,
                               extra=None if self.extra is None else self.extra())

    def observe(self, sim) -> None:
        if sim.step > 0:  # nothing to keep at the very start
            self.save(sim)

