"""The model's time series at the measured times, as a function of the free parameters.

Common random numbers make the reduced model's output a smooth function of the parameters:
every evaluation runs with the scene's seed, the same replicates and beads, and the same step
and solver mode (those an estimate at the start values chooses), to the same end (the last
measured time, never stopping early when the beads are dry). Then the random draws (episode
lengths, initial phases, pair partners) are the same in every evaluation and only the physics
moves with the parameters; a step re-chosen per evaluation would redraw them and the objective
would jitter by the model's own scatter, which no finite-difference Jacobian survives.
"""
from __future__ import annotations

import math
import time
from dataclasses import dataclass, field, replace

import numpy as np

from coupling.fit.data import Measurements
from coupling.fit.free import override

#: beads per evaluation at least (replicates of reduced.beads): the curves' own scatter is then
#: far below a pilot plant's measurement noise
MIN_FIT_BEADS = 1000
#: at most this many model rows (interpolated to the measured times)
MAX_MODEL_ROWS = 5000


@dataclass
class ModelCurves:
    """`curves(x)`: the model's columns at the data's times for the SI values `x` of `free`."""

    scene: object
    free: list
    data: Measurements
    model: str = "reduced"
    S: float = 1.0
    replicates: int | None = None
    evaluations: int = 0
    wall_time_s: float = 0.0
    pinned: dict = field(default_factory=dict)
    tables: dict = field(default_factory=dict)  # tuple(x) -> the model's time series
    _stats: tuple | None = None

    def __post_init__(self):
        if self.model == "reduced":
            self._pin()

    def scene_at(self, x):
        """The scene at the SI values x (at S = 1 its thermal time scaling is 1, as an
        estimate's)."""
        from coupling.scene.load import load

        sets = list(self.scene.overrides) + [override(fk, xi) for fk, xi in zip(self.free, x)]
        sc = load(self.scene.path, sets)
        if self.S == 1.0 and sc.dem.thermal_time_scaling != 1.0:
            sc = replace(sc, dem=replace(sc.dem, thermal_time_scaling=1.0))
        return sc

    # --- the reduced model ------------------------------------------------------------------
    def _environment(self, sc):
        from coupling.statistics.environment import (_statistics_or_cached, environment_for,
                                                     load_environment)

        if sc.reduced.contacts.model != "statistics":
            return load_environment(sc)[0]
        if self._stats is None:  # read once: every evaluation has the same mechanics
            path, stats, _ = _statistics_or_cached(sc)
            self._stats = (path, stats)
        return environment_for(sc, self._stats[1], self._stats[0], warn=lambda _m: None)[0]

    def _settings(self, sc):
        from coupling.estimate.reduced_run import ensemble_settings

        p = self.pinned
        return ensemble_settings(
            sc, self.S, p["every"], replicates=p["replicates"], time_step=p["dt"], min_rows=0,
            duration=p["duration"], stop_when_dry=False, force_mode=p["mode"])

    def _pin(self):
        """The step and mode an estimate at the start values takes (module docstring)."""
        from coupling.estimate.reduced_run import ensemble_settings

        sc = self.scene_at([fk.value for fk in self.free])
        law = sc.resolved.law(self.S)
        env = self._environment(sc)
        R = self.replicates or min(sc.reduced.replicates,
                                   max(1, math.ceil(MIN_FIT_BEADS / sc.reduced.beads)))
        t_end = float(self.data.time_s[-1]) / self.S  # simulated
        # the estimate's own choice: the thermal step resolving the drying in >= 500 steps
        probe = ensemble_settings(sc, self.S, None, replicates=min(R, 2),
                                  duration=max(t_end, sc.process.duration / self.S))
        from reduced import bead
        from reduced.ensemble import COARSE_CYCLES, resolved_step, thermal_step_of, use_replay

        step0 = thermal_step_of(law, env, probe, bead.conductivity(law, probe.X0))
        if use_replay(env, probe, step0):
            dt, mode = env.network.frame_dt, "replay"
        else:
            dt, _ = resolved_step(law, env, probe, step0)
            dt = min(dt, t_end / 500.0)
            mode = "coarse" if dt >= COARSE_CYCLES * env.shortest_cycle_s else "exact"
        k = max(1, math.ceil(t_end / dt / MAX_MODEL_ROWS))
        n_rows = math.ceil(t_end / (k * dt) - 1e-9) + 1
        self.pinned = {"dt": dt, "mode": mode, "replicates": R, "every": k * dt * self.S,
                       "duration": n_rows * k * dt}

    def _reduced(self, x):
        from coupling.estimate.reduced_run import integrate, time_series

        sc = self.scene_at(x)
        law = sc.resolved.law(self.S)
        env = self._environment(sc)
        st = self._settings(sc)
        res = integrate(law, env, st)
        if res.interrupted:
            raise KeyboardInterrupt
        return time_series(res, self.S, sc.beads.count)

    def _penetration(self, x):
        from coupling.estimate.penetration_run import run_penetration

        sc = self.scene_at(x)
        t_end = float(self.data.time_s[-1])
        sc = replace(sc, process=replace(sc.process, duration=max(t_end * 1.001, 1.0)))
        return run_penetration(sc, every=max(t_end / 2000.0, 1e-3)).ts

    # --- the curves ---------------------------------------------------------------------------
    def table(self, x):
        """The model's whole time series at the SI values x."""
        t0 = time.perf_counter()
        ts = self._reduced(x) if self.model == "reduced" else self._penetration(x)
        self.evaluations += 1
        self.wall_time_s += time.perf_counter() - t0
        return ts

    def curves(self, x) -> dict:
        """{column: model values at the data's times} for the data's columns."""
        ts = self.table(x)
        self.tables[tuple(float(v) for v in x)] = ts
        t = ts["time_s"].to_numpy(float)
        return {c: np.interp(self.data.time_s, t, ts[c].to_numpy(float)) for c in self.data.columns}
