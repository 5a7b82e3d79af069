"""The thermal DEM of a scene: set-up of the thermal update and its outputs in process units.

`setup_thermal(scene, sim, params, sim_duration)` builds the bead law at the scene's thermal time
scaling S (`Scene.resolved.law`: capacities and enthalpies / S), the thermal state
at t = 0 (after the adiabatic flash of an off-equilibrium start, docs/model.md §1), and attaches the
update to the simulation; it returns None (and compiles nothing) when the scene has no thermal
effect. The DEM simulates `duration / S`; here every thermal time and heat is multiplied back by
S, rates divided by S (they are formed on the process-time series), heat flows and conductances
unchanged (docs/model.md §6). The tables have the columns of docs/outputs.md §8 of the reduced model
(`coupling.estimate.reduced_run.TS_COLUMNS`); the DEM bed is one batch, so its minima and maxima are the
bed's. Rows come every `every` of process time (default: 1/1000 of the run, i.e.
process.duration / 1000 unless --duration shortens it), on whole mechanical steps.

The heat paths beyond the paper (docs/model.md §5), `effects.gas_conduction`, `effects.radiation`
and `effects.collisional_conduction`, are set up by `coupling.dem_run.heat_paths.heat_paths` from
`[process.gas]`, `drum.emissivity`, `material.emissivity`, the bed's segment and the moduli
(`dem.thermal.paths`); the summary splits the wall heat over the paths
(`wall_heat_by_path_J`) and states their models.

When S is valid (benchmarks/README.md, "What the thermal time scaling S changes"): a bead's
scaled time constant `m_d c / (K S)` (~1e4 s / S for the paper's beads) must stay long against
its contact episodes and gaps (~0.1-5 s), or each bead stops averaging over its contacts and the
bead-to-bead spread, and with it the batch's drying end, grows faster than sqrt(S). A scaled run
is always a like-for-like reference for the reduced model at the same S (docs/model.md §6).
"""
from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
import pandas as pd

from coupling.estimate.indicators import add_rates
from coupling.estimate.product_temperature import product_temperature
from coupling.scene import recipe
from coupling.dem_run.heat_paths import heat_paths, paths_summary
from coupling.estimate.reduced_run import TS_COLUMNS
from reduced import bead
from reduced.law import M_D, X_DES

#: target length of a thermal update interval [s simulated] (operator splitting)
UPDATE_INTERVAL_S = 1e-3

THERMAL_EFFECTS = ("wall_conduction", "bead_conduction", "drying", "gas_conduction", "radiation",
                   "collisional_conduction")
#: the effects that bring heat from the wall
WALL_PATHS = ("wall_conduction", "gas_conduction", "radiation", "collisional_conduction")


def thermal_requested(scene) -> bool:
    """True when the scene switches on any thermal effect the DEM simulates."""
    return any(getattr(scene.effects, e) for e in THERMAL_EFFECTS)


@dataclass
class ThermalRun:
    coupling: object  # dem.thermal.run.ThermalCoupling
    sampler: object  # dem.thermal.run.ThermalSampler
    S: float
    notes: list
    law: np.ndarray
    paths_info: object = None  # dem.thermal.paths_setup.PathsInfo of the paths beyond the paper
    diameters: np.ndarray | None = None  # each bead's [m], of a polydisperse bed


def setup_thermal(scene, sim, params, sim_duration: float, *, every: float | None = None,
                  update_interval_s: float = UPDATE_INTERVAL_S, t0: float = 0.0
                  ) -> ThermalRun | None:
    """Attach the thermal update to `sim`; the process starts at simulated time `t0` (0: the
    end of the settling or the placement; a resumed run restores its state afterwards through
    the sampler's `set_state`).

    `every` is the output interval in process seconds (default process.duration / 1000)."""
    if not thermal_requested(scene):
        return None
    from dem.thermal.conduction import thermal_params
    from dem.thermal.run import ThermalCoupling, ThermalSampler, interval_steps
    from dem.thermal.state import ThermalState

    S = float(scene.dem.thermal_time_scaling)
    e = scene.effects
    law = scene.resolved.law(S)
    notes = []
    T0, X0 = scene.beads.initial_temperature, scene.beads.initial_water_content
    if e.drying:
        T0f, X0f, flashed = bead.flash(law, T0, X0)
        if flashed:
            notes.append(f"the initial state ({T0 - 273.15:.2f} degC, X = {X0:g}) is off "
                         f"equilibrium: flashed adiabatically to ({T0f - 273.15:.2f} degC, "
                         f"X = {X0f:.5g})")
            T0, X0 = T0f, X0f
    limit = scene.process.water_content_limit
    state = ThermalState.create(sim.n, T0, X0, limit=limit, X_des=law[X_DES], t0=t0)
    tp = thermal_params(T_wall=scene.drum.wall_temperature, lam_wall=scene.drum.conductivity,
                        Y_real_bead_bead=params.Y_eff_real_bead_bead,
                        Y_real_bead_wall=params.Y_eff_real_bead_wall,
                        R_drum=params.drum_radius, limit=limit)
    # rows every `every` of process time, by default 1/1000 of the run (process.duration / 1000
    # when the run is not shortened by --duration)
    period = every / S if every is not None else sim_duration / 1000.0
    period = min(period, sim_duration) if sim_duration > 0 else max(period, sim.dt)
    n_th = interval_steps(sim.dt, update_interval_s, max_s=period)
    paths, info = heat_paths(scene, sim, params, T0)
    b = scene.beads
    # a polydisperse bed: the law is the batch's mean bead (m_d = beads.dry_mass, its volume at
    # beads.dry_density), each bead its own multiple of it
    dry_scale = b.dry_masses() / law[M_D] if b.polydisperse else None
    coupling = ThermalCoupling(law, tp, wall=e.wall_conduction, pairs=e.bead_conduction,
                               drying=e.drying, heated_caps=scene.drum.end_caps == "heated",
                               state=state, interval_steps=n_th, paths=paths,
                               dry_scale=dry_scale)
    wall = recipe.schedule(scene, S)
    if wall is not None:  # the recipe's clock starts with the thermal run
        coupling.wall_schedule = (wall[0] + t0, wall[1])
    pressure = recipe.pressure_schedule(scene, S)
    if pressure is not None:
        coupling.set_pressure_schedule(pressure[0] + t0, pressure[1], scene.process.pressure)
    coupling.attach(sim)
    sampler = ThermalSampler(period, coupling, start=t0)
    diameters = np.array(b.diameters()) if b.polydisperse else None
    return ThermalRun(coupling, sampler, S, notes, law, info, diameters)


def timeseries(run: ThermalRun) -> pd.DataFrame:
    """Time series (docs/outputs.md §8) of the DEM bed in process units."""
    r = run.sampler.table()
    S = run.S
    n = run.coupling.state.n
    t = r["t"] * S
    heat = r["wall_heat"] * S
    flow = np.zeros(t.size)
    if t.size > 1:
        flow[1:] = np.diff(heat) / np.diff(t)
        flow[0] = flow[1]
    ts = pd.DataFrame({
        "time_s": t,
        "T_mean_C": r["T_mean"] - 273.15, "T_min_C": r["T_min"] - 273.15,
        "T_max_C": r["T_max"] - 273.15, "T_std_K": r["T_std"],
        "X_mean": r["X_mean"], "X_min": r["X_min"], "X_max": r["X_max"], "X_std": r["X_std"],
        "frac_heating": r["n_heating"] / n, "frac_sublimating": r["n_sublimating"] / n,
        "frac_desorbing": r["n_desorbing"] / n,
        "wall_heat_J": heat, "wall_heat_flow_W": flow,
    })
    return add_rates(ts)[list(TS_COLUMNS)]


def bead_table(run: ThermalRun, sim) -> pd.DataFrame:
    """Per-bead state (docs/outputs.md §9) at the end (process units), with positions."""
    st = run.coupling.state
    S = run.S
    return pd.DataFrame({
        "bead": np.arange(st.n),
        "T_C": st.T - 273.15, "X": st.X, "stage": run.coupling.stage_codes(),
        "drying_time_s": st.drying_time * S, "primary_time_s": st.primary_time * S,
        "x_m": sim.x[:, 0].copy(), "y_m": sim.x[:, 1].copy(), "z_m": sim.x[:, 2].copy(),
        **({"diameter_m": run.diameters} if run.diameters is not None else {}),
        **({"max_icy_T_C": st.icy_peak - 273.15, "max_icy_time_s": st.icy_peak_time * S}
           if st.icy_peak.shape[0] == st.n else {}),
    })


def _max_or_none(times: np.ndarray):
    """The batch's end: the last bead's time, None when one never got there (docs/model.md §6)."""
    if times.size == 0 or np.isnan(times).any():
        return None
    return float(times.max())


def summary(run: ThermalRun, scene, sim) -> dict:
    """Summary keys of a thermal DEM run (process units unless a key says simulated)."""
    st = run.coupling.state
    S = run.S
    dry = st.drying_time * S
    primary = st.primary_time * S
    wall = float(st.wall_heat.sum()) * S
    end = _max_or_none(dry) if scene.effects.drying else None
    reason = None
    if end is None:
        if not scene.effects.drying:
            reason = "effects.drying is off: water contents stay"
        elif scene.drum.wall_temperature <= scene.process.sublimation_temperature:
            reason = "the wall is not above the sublimation temperature: nothing sublimates"
        elif not any(getattr(scene.effects, k) for k in WALL_PATHS):
            reason = ("effects.wall_conduction, gas_conduction, radiation and "
                      "collisional_conduction are off: no heat reaches the bed")
        else:
            reason = (f"not reached within the simulated process time "
                      f"({st.t_last * S / 3600:.4g} h): "
                      f"{int(np.isnan(dry).sum())} beads still above the limit")
    q = {}
    if np.isfinite(dry).any():
        d = dry[np.isfinite(dry)]
        q = {k: float(np.quantile(d, v)) for k, v in (("p50", 0.5), ("p90", 0.9), ("p99", 0.99))}
        q["max"] = float(d.max())
    sim_t = st.t_last - (run.sampler.start if run.sampler.start else 0.0)
    return {
        "energy_closure": run.coupling.energy_closure(),
        "thermal_time_scaling": S,
        "drying_end_s": end,
        "primary_drying_end_s": _max_or_none(primary) if scene.effects.drying else None,
        "reason": reason,
        "wet_beads": int(np.isnan(dry).sum()),
        "water_content_limit": scene.process.water_content_limit,
        "drying_time_quantiles_s": q,
        "wall_heat_J": wall,
        "wall_heat_flow_mean_W": wall / (sim_t * S) if sim_t > 0 else None,
        "thermal_update_interval_steps": run.coupling.n_th,
        "thermal_update_interval_s": run.coupling.n_th * sim.dt,
        "thermal_update_interval_note": "simulated seconds: the contacts of one step are held "
                                        "over this interval (operator splitting)",
        "thermal_updates": st.updates,
        "thermal_wall_time_s": run.coupling.wall_time_s,
        "conduction": "static Hertz, K = 2 lam_ij a, a from the elastic force with the real "
                      "modulus (docs/model.md §2)",
        **paths_summary(run),
        "thermal_notes": list(run.notes),
        "T_mean_end_C": float(st.T.mean()) - 273.15 if st.n else None,
        "X_mean_end": float(st.X.mean()) if st.n else None,
        "product_temperature": (product_temperature(scene, st.icy_peak, st.icy_peak_time, S)
                                if scene.effects.drying and st.icy_peak.shape[0] == st.n
                                else None),
    }


def finite(obj):
    if isinstance(obj, dict):
        return {k: finite(v) for k, v in obj.items()}
    if isinstance(obj, (list, tuple)):
        return [finite(v) for v in obj]
    if isinstance(obj, float) and not math.isfinite(obj):
        return None
    return obj


# ------------------------------------------------------------------ `lyodrum dem` hooks
def snapshot_sampler(run: ThermalRun, period: float, sink=None):
    """A snapshot observer that also keeps each frame's T and X (trajectory, recording)."""
    from dem.thermal.run import ThermalSnapshotSampler

    s = ThermalSnapshotSampler(period, run.coupling, sink=sink)
    s.name = "trajectory" if sink is None else "recording"
    return s


def with_thermal(table: pd.DataFrame, snapshots) -> pd.DataFrame:
    """Fill the trajectory's T_C and X columns from a `ThermalSnapshotSampler`."""
    if getattr(snapshots, "T", None) and len(table):
        table = table.copy()
        table["T_C"] = np.concatenate(snapshots.T) - 273.15
        table["X"] = np.concatenate(snapshots.X)
    return table


def finish(run: ThermalRun, scene, sim, summary_in: dict, out, write_table, recording=None
           ) -> dict:
    """End of a thermal `lyodrum dem` run: integrate to the last step, write
    DIR/timeseries.parquet and DIR/beads.parquet, log the series into the recording; returns
    the summary keys to add (and drops the mechanics-only note)."""
    import sys
    from pathlib import Path

    from dem.effects import MECHANICAL

    run.sampler.finish(sim)
    ts = timeseries(run)
    beads = bead_table(run, sim)
    meta = {"scene_digest": scene.digest, "time": "process time [s]",
            "thermal_time_scaling": run.S}
    write_table(ts, Path(out) / "timeseries.parquet", metadata=meta)
    write_table(beads, Path(out) / "beads.parquet", metadata=meta)
    if recording is not None:
        from coupling.output.recording.dem_thermal import log_thermal_series

        log_thermal_series(recording, ts, T_sub_K=scene.process.sublimation_temperature,
                           limit=scene.process.water_content_limit)
    summary_in.pop("note", None)
    on = scene.effects.on()
    simulated = [e for e in on if e in MECHANICAL or e in THERMAL_EFFECTS]
    s = summary(run, scene, sim)
    s["effects"] = simulated
    s["effects_not_simulated"] = [e for e in on if e not in simulated]
    s["timeseries"] = str(Path(out) / "timeseries.parquet")
    s["beads_table"] = str(Path(out) / "beads.parquet")
    end = s["drying_end_s"]
    print(f"lyodrum dem: thermal (S = {run.S:g}): energy closure {s['energy_closure']:.2e}, "
          f"wall heat {s['wall_heat_J']:.4g} J, drying end "
          f"{'not reached' if end is None else f'{end:.4g} s'} (process time)", file=sys.stderr)
    return s


@dataclass
class DemThermalOutcome:
    ts: pd.DataFrame  # Time series (docs/outputs.md §8) (process units)
    beads: pd.DataFrame  # per-bead state at the end
    summary: dict  # `summary()` keys plus simulated_s, wall_time_s, seed
    run: ThermalRun


def simulate(scene, *, seed: int | None = None, duration: float | None = None,
             every: float | None = None, stop_when_dry: bool = True, check_every_s: float = 1.0
             ) -> DemThermalOutcome:
    """A thermal DEM run of `scene` in-process (for `validate`/`accuracy`-like callers): fill and
    settle with `seed` (default beads.seed), then `duration` of process time (default
    process.duration), stopping at the first check (every `check_every_s` simulated) at which
    every bead is at or below the limit when `stop_when_dry`. Raises ValueError for a scene
    without thermal effects."""
    import time

    from coupling.dem_run.setup import initial_simulation
    from dem.observers import run_observed

    t0 = time.perf_counter()
    S = float(scene.dem.thermal_time_scaling)
    params, eff = scene.resolved.mechanics
    sim, _ = initial_simulation(scene, params, eff, seed)
    sim_duration = (scene.process.duration if duration is None else duration) / S
    run = setup_thermal(scene, sim, params, sim_duration, every=every)
    if run is None:
        raise ValueError("the scene has no thermal effect")
    end = int(round(sim_duration / sim.dt))
    chunk = max(1, int(round(check_every_s / sim.dt)))
    while sim.step < end:
        run_observed(sim, min(end, sim.step + chunk), [run.sampler])
        if stop_when_dry and scene.effects.drying and np.isfinite(
                run.coupling.state.drying_time).all():
            break
    run.sampler.finish(sim)
    s = summary(run, scene, sim)
    s.update(simulated_s=sim.time, wall_time_s=time.perf_counter() - t0,
             seed=scene.beads.seed if seed is None else seed)
    return DemThermalOutcome(timeseries(run), bead_table(run, sim), s, run)
