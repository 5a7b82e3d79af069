"""Glue between a running `dem.simulate.Simulation` and the thermal update.

    coupling = ThermalCoupling(law, tp, wall=True, pairs=True, drying=True, heated_caps=False,
                               state=ThermalState.create(...), interval_steps=50)
    coupling.attach(sim)          # the update runs every `interval_steps` mechanical steps
    # paths=ThermalPaths(gas, radiation, pp, table): gas gap and radiation (dem.thermal.paths)
    sampler = ThermalSampler(period, coupling)   # an observer: time-series rows (+ checkpoints)
    ...run_observed(sim, end, [sampler, ...]); coupling.advance_to(sim); sampler.finish(sim)

`advance_to(sim)` integrates the thermal state from its last time `t_last` to `sim.time` with
the contacts of the current step held (operator splitting, `dem.thermal.conduction`). It runs on
the callback steps and whenever the sampler takes a row, so rows are exact in time; both happen
at absolute step numbers, so a run resumed from a checkpoint (the sampler's state holds the
thermal state) repeats the same intervals and ends bit for bit where the uninterrupted one does.

Mass feedback (docs/model.md §1-2): with drying on, each update sets every bead's mechanical mass to
m_d (1 + X_i) (`Simulation.set_mass`, inertia 2/5 m R^2 follows), so a drying bead presses less on
the wall and its neighbours and its contact conductances fall as F^(1/3) by themselves; the
reduced model's explicit `bead.size_factor` is not applied here (it would count that twice).

Everything here is in simulated units: the law's capacities and enthalpies are divided by the
thermal time scaling S, times are simulated seconds; `coupling.dem_run.thermal` converts to process
units (docs/model.md §6).
"""
from __future__ import annotations

import time
from dataclasses import dataclass

import numpy as np

from dem.observers import Observer, SnapshotSampler
from dem.thermal.conduction import TP_T_WALL, make_thermal_update, stages, stored_heats
from dem.thermal.paths import PP_L_REF, path_params
from dem.thermal.state import ThermalState
from reduced import bead
from reduced.law import M_D, VAPOUR, X_DES
from reduced.pressure import LAW_P, law_at, law_rows, set_law, to_pressure
from reduced.product import track_icy_peak
from reduced.recipe import step_means

#: columns of a sampler row (simulated units)
ROW_COLUMNS = ("t", "T_mean", "T_min", "T_max", "T_std", "X_mean", "X_min", "X_max", "X_std",
               "n_heating", "n_sublimating", "n_desorbing", "wall_heat")


def interval_steps(dt: float, target_s: float = 1e-3, max_s: float | None = None) -> int:
    """Mechanical steps per thermal update: round(target / dt), at least 1, at most max_s / dt."""
    n = max(1, int(round(target_s / dt)))
    if max_s is not None:
        n = max(1, min(n, int(max_s / dt)))
    return n


@dataclass(frozen=True)
class ThermalPaths:
    """The heat paths beyond the paper (`dem.thermal.paths`, docs/model.md §5): which are on,
    their packed parameters `pp` (`dem.thermal.paths.path_params`) and the gas-gap table
    `table` (`reduced.gas_gap_table.GasGapTable.G`; zeros (3, 2) without gas)."""

    gas: bool
    radiation: bool
    pp: np.ndarray
    table: np.ndarray
    collisional: bool = False


class ThermalCoupling:
    """The thermal update attached to a simulation (module docstring)."""

    def __init__(self, law: np.ndarray, tp: np.ndarray, *, wall: bool, pairs: bool, drying: bool,
                 heated_caps: bool, state: ThermalState, interval_steps: int,
                 paths: ThermalPaths | None = None, dry_scale: np.ndarray | None = None):
        if interval_steps < 1:
            raise ValueError("interval_steps must be >= 1")
        # the run's own copy: its sublimation temperature follows a changing pressure
        self.law = np.array(law, dtype=np.float64)
        self.law0 = self.law.copy()  # the law the beads started on (the ledger's reference)
        self.tp = np.ascontiguousarray(tp, dtype=np.float64)
        self.drying = bool(drying)
        self.switches = (bool(wall), bool(pairs), bool(drying), bool(heated_caps))
        # the paths beyond the paper only when one is on: otherwise the kernel (and every
        # result) is exactly the one without them
        self.paths = (paths if paths is not None
                      and (paths.gas or paths.radiation or paths.collisional) else None)
        pa = self.paths
        # vapour transport is the bead law's own switch (reduced.law.VAPOUR)
        options = {"vapour": True} if self.drying and self.law[VAPOUR] > 0.0 else {}
        # a polydisperse bed: each bead's dry mass over the law's (`make_thermal_update`)
        self.dry_scale = (None if dry_scale is None
                          else np.ascontiguousarray(dry_scale, dtype=np.float64))
        if self.dry_scale is not None:
            options["sizes"] = True
            self.sizes = (self.dry_scale, self.dry_scale ** (2.0 / 3.0))
        else:
            self.sizes = (np.zeros(0), np.zeros(0))
        self.kernel = make_thermal_update(*self.switches, *(
            (pa.gas, pa.radiation, pa.collisional) if pa is not None else ()), **options)
        # the numbers of the paths beyond the paper (never read by the paper's variant)
        self.pp = pa.pp if pa is not None else path_params(half_length=0.0)
        self.table = pa.table if pa is not None else np.zeros((3, 2))
        # the gas path's near list (dem.thermal.paths): built at the first update; not part of
        # the state, since the pairs it yields do not depend on when it was built
        self.near_i = np.zeros(0, np.int64)
        self.near_j = np.zeros(0, np.int64)
        self.near_ref = np.full((state.n, 3), np.nan)
        self.state = state
        self.n_th = int(interval_steps)
        self.wall_time_s = 0.0
        self.sim = None
        # a wall-temperature recipe: (node times [s simulated, on the simulation's clock], K);
        # each update takes its mean over the update's interval (reduced.recipe)
        self.wall_schedule = None
        # a pressure that changes during the run: (node times [s simulated, on the simulation's
        # clock], pressures [Pa]) and the pressure the gas table's mean free path is at; each
        # update takes the recipe's mean pressure over its interval (reduced.pressure)
        self.pressure_schedule = None
        self.table_pressure = 0.0

    def attach(self, sim) -> None:
        """Run the update every `n_th` steps of `sim`; with drying, set the masses from X now."""
        if sim.n != self.state.n:
            raise ValueError(f"thermal state of {self.state.n} beads, simulation of {sim.n}")
        self.sim = sim
        if self.drying:
            self.set_masses(sim)
        if self.paths is not None and self.paths.collisional:
            self.set_touching(sim)
        sim.add_callback(self.advance_to, self.n_th)

    def set_touching(self, sim) -> None:
        """Take the contacts touching now as the previous update's (collisional conduction:
        contacts already there when the thermal run starts are not impacts)."""
        c, st = sim.contacts, self.state
        on = c.pair_F_n > 0.0
        st.touch_keys = (c.pair_i[on] * sim.n + c.pair_j[on]).astype(np.int64)
        st.touch_wall = (c.wall_F_n > 0.0).astype(np.int8)

    def update(self, sim, t_start: float, dt: float) -> None:
        """One thermal update over [t_start, t_start + dt] with `sim`'s contacts and positions
        as they are now (the compiled kernel; `advance_to` does the bookkeeping)."""
        st, c, b = self.state, sim.contacts, sim.beads
        pa = self.paths
        if self.near_ref.shape[0] != sim.n:
            self.near_ref = np.full((sim.n, 3), np.nan)
        if pa is not None and pa.collisional and st.touch_wall.shape[0] != sim.n:
            self.set_touching(sim)
        if self.wall_schedule is not None:
            self.tp[TP_T_WALL] = step_means(*self.wall_schedule, t_start, dt, 1)[0]
        if self.pressure_schedule is not None:
            self.follow_pressure(t_start, dt)
        self.near_i, self.near_j, st.touch_keys = self.kernel(
            self.law, self.tp, self.pp, self.table,
            (st.T, st.X, st.wall_heat, st.path_heat, st.drying_time, st.primary_time),
            (c.pair_i, c.pair_j, c.pair_F_n, c.wall_F_n), (b.radius, b.x, b.v, b.mass),
            (self.near_i, self.near_j, self.near_ref, st.touch_keys, st.touch_wall),
            t_start, dt, self.sizes)
        if self.drying and st.icy_peak.shape[0] == st.n:
            track_icy_peak(st.T, st.X, self.law[X_DES], t_start + dt, st.icy_peak,
                           st.icy_peak_time)

    def set_pressure_schedule(self, times: np.ndarray, pressures: np.ndarray,
                              table_pressure: float) -> None:
        """Follow a changing pressure (module docstring of `reduced.pressure`); the beads start
        on the law at the pressure at the schedule's first node."""
        self.pressure_schedule = (np.asarray(times, float), np.asarray(pressures, float))
        self.table_pressure = float(table_pressure)
        self.pp = np.array(self.pp)  # the run's own copy: its mean free path moves
        self.l_ref0 = float(self.pp[PP_L_REF])
        first = law_rows([pressures[0]])[0]
        self.law0 = law_at(self.law0, first)
        st = self.state
        if st.law_row.size == 0:
            st.law_row = first
            st.heat_shift = np.zeros(st.n)
        self.restore_law()

    def restore_law(self) -> None:
        """The law (and the gas path's mean free path) of the row the beads are on."""
        st = self.state
        if self.pressure_schedule is None or st.law_row.size == 0:
            return
        self.law = law_at(self.law0, st.law_row)
        self._gas_at(st.law_row)

    def follow_pressure(self, t_start: float, dt: float) -> None:
        """Move the law and every bead to the recipe's mean pressure over the interval."""
        st = self.state
        row = law_rows(step_means(*self.pressure_schedule, t_start, dt, 1))[0]
        if self.drying:
            to_pressure(self.law, row, st.T, st.X, st.heat_shift)
        else:
            set_law(self.law, row)
        st.law_row = row
        self._gas_at(row)

    def _gas_at(self, row) -> None:
        """The gas path's mean free path at a law row's pressure (l ~ 1/p)."""
        if self.paths is not None and self.paths.gas:
            self.pp[PP_L_REF] = self.l_ref0 * self.table_pressure / row[LAW_P]

    def set_masses(self, sim) -> None:
        m_d = self.law[M_D] if self.dry_scale is None else self.law[M_D] * self.dry_scale
        sim.set_mass(m_d * (1.0 + self.state.X))

    def advance_to(self, sim) -> None:
        """Integrate from `state.t_last` to `sim.time` with the current contacts held."""
        st = self.state
        t = sim.time
        dt = t - st.t_last
        if dt <= 0.0:
            return
        w0 = time.perf_counter()
        self.update(sim, st.t_last, dt)
        st.t_last = t
        st.updates += 1
        if self.drying:
            self.set_masses(sim)
        self.wall_time_s += time.perf_counter() - w0

    # ---- ledger -------------------------------------------------------------------------
    def stored_heat(self) -> np.ndarray:
        """Heat each bead stored since its start, m_d [h(T, X) - h(T0, X0)] [J simulated]."""
        st = self.state
        now = np.empty(st.n)
        start = np.empty(st.n)
        stored_heats(self.law, st.T, st.X, now)
        stored_heats(self.law0, st.T0, st.X0, start)
        if st.heat_shift.size:  # the reference moves of a changing pressure (reduced.pressure)
            now -= self.law0[M_D] * st.heat_shift
        if self.dry_scale is not None:  # per law bead: each bead holds its own dry mass
            return (now - start) * self.dry_scale
        return now - start

    def energy_closure(self) -> float:
        """|sum stored - sum wall heat| / max(|sum wall heat|, sum |stored_i|) (docs/model.md §1).

        The denominator is the wall heat whenever the wall delivered any; with bead-bead
        conduction alone it is the heat the beads moved, whose sum must vanish."""
        stored = self.stored_heat()
        wall = float(self.state.wall_heat.sum())
        denom = max(abs(wall), float(np.abs(stored).sum()))
        if denom == 0.0:
            return 0.0
        return abs(float(stored.sum()) - wall) / denom

    def stage_codes(self) -> np.ndarray:
        out = np.empty(self.state.n, np.int8)
        stages(self.law, self.state.T, self.state.X, out)
        return out

    def row(self) -> tuple:
        """One time-series row of the whole bed at `state.t_last` (ROW_COLUMNS)."""
        st = self.state
        s = self.stage_codes()
        return (float(st.t_last), float(st.T.mean()), float(st.T.min()), float(st.T.max()),
                float(st.T.std()), float(st.X.mean()), float(st.X.min()), float(st.X.max()),
                float(st.X.std()), int(np.count_nonzero((s == bead.HEATING) | (s == bead.SENSIBLE))),
                int(np.count_nonzero(s == bead.SUBLIMATION)),
                int(np.count_nonzero(s == bead.DESORPTION)),
                float(st.wall_heat.sum()))


class ThermalSampler(Observer):
    """Time-series rows of the thermal state every `period` [s simulated]; its checkpoint
    state carries the thermal state, so `--resume` restores it with the other observers."""

    name = "thermal"

    def __init__(self, period: float, coupling: ThermalCoupling, start: float = 0.0):
        super().__init__(period, start)
        self.coupling = coupling
        self.rows: list[tuple] = []

    def observe(self, sim) -> None:
        self.coupling.advance_to(sim)
        self._append()

    def _append(self) -> None:
        r = self.coupling.row()
        if not self.rows or r[0] > self.rows[-1][0]:
            self.rows.append(r)

    def finish(self, sim) -> None:
        """Integrate to the end of the run and add its row (if not already the last)."""
        self.coupling.advance_to(sim)
        self._append()

    def table(self) -> dict[str, np.ndarray]:
        a = np.array(self.rows, float).reshape(-1, len(ROW_COLUMNS))
        return {k: a[:, i] for i, k in enumerate(ROW_COLUMNS)}

    def get_state(self) -> dict:
        return {"count": self.count, "rows": list(self.rows),
                "state": self.coupling.state.as_dict(), "wall_time_s": self.coupling.wall_time_s}

    def set_state(self, state: dict) -> None:
        restored = ThermalState.from_dict(state["state"])
        now = self.coupling.state
        for k in ("T", "X", "wall_heat", "drying_time", "primary_time", "T0", "X0",
                  "path_heat"):
            if getattr(restored, k).shape != getattr(now, k).shape:  # the kernels index them
                raise ValueError(f"thermal.{k} has shape {getattr(restored, k).shape}, the run "
                                 f"{getattr(now, k).shape}")
        if restored.touch_wall.shape not in ((0, 2), (now.n, 2)) or restored.touch_keys.ndim != 1:
            raise ValueError("thermal.touch_wall or thermal.touch_keys has another shape")
        self.count, self.rows = int(state["count"]), list(state["rows"])
        self.coupling.state = restored
        self.coupling.restore_law()
        self.coupling.wall_time_s = float(state.get("wall_time_s", 0.0))
        if self.coupling.sim is not None and self.coupling.drying:
            self.coupling.set_masses(self.coupling.sim)  # the same m_d (1 + X) the run had


class ThermalSnapshotSampler(SnapshotSampler):
    """Positions and velocities with each bead's T and X (trajectory, recording frames).

    It reads the thermal state as the last update left it (at most `n_th` steps old) and does
    not integrate it itself, so asking for frames never changes a run's thermal history.
    `sink(t, x, v, T, X)` is called on every frame (and again by `replay`)."""

    def __init__(self, period: float, coupling: ThermalCoupling, start: float = 0.0, sink=None):
        super().__init__(period, start)
        self.coupling = coupling
        self.thermal_sink = sink
        self.T: list[np.ndarray] = []
        self.X: list[np.ndarray] = []

    def observe(self, sim) -> None:
        super().observe(sim)
        self.T.append(self.coupling.state.T.copy())
        self.X.append(self.coupling.state.X.copy())
        if self.thermal_sink is not None:
            self.thermal_sink(self.times[-1], self.x[-1], self.v[-1], self.T[-1], self.X[-1])

    def replay(self) -> None:
        if self.thermal_sink is not None:
            for frame in zip(self.times, self.x, self.v, self.T, self.X):
                self.thermal_sink(*frame)

    def get_state(self) -> dict:
        d = super().get_state()
        d.update(T=list(self.T), X=list(self.X))
        return d

    def set_state(self, state: dict) -> None:
        super().set_state(state)
        self.T, self.X = list(state["T"]), list(state["X"])
