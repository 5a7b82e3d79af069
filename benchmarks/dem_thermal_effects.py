"""Cost per DEM step of each heat path: mechanics alone against mechanics + the thermal
update with the paper's effects (Hertz contacts, drying), + gas gap, + radiation,
+ collisional conduction, + all three.

    NUMBA_NUM_THREADS=1 .venv/bin/python benchmarks/dem_thermal_effects.py \
        [--data F] [--seconds 0.5] [--repeats 3] [--json OUT]
    NUMBA_NUM_THREADS=1 .venv/bin/python benchmarks/dem_thermal_effects.py --drying \
        [--cases gas:300,radiation:2000,gas+radiation:300] [--seed 1] [--json OUT]

`--drying` dries the paper scene in the thermal DEM for each case (heat paths) at its own
thermal time scaling S, every case from the same rolling bed (`drying`'s docstring).

The bed: the LIGGGHTS anchor's rolling bed (500 beads after fill, settling and one revolution,
`benchmarks/dem_thermal.py`'s `--data`, mechanics as the anchor: 25 GPa softened 1000x, 6 rpm)
when the file exists, else the paper scene's own fill (`lyodrum dem`'s, settled, not rolling).
Thermal numbers from `scenes/paper_drum.toml` (S = 1: the costs do not depend on S), the gas
and radiation parameters its defaults. Every mode starts from the same state; modes are
interleaved within each repeat, in an order rotated by one each repeat (so a change of the
machine's load hits them alike and none always runs first), and the
figures are medians over repeats of the wall time of `Simulation.advance` (compilation
outside the timing, by a warm-up chunk). Also reported: the time inside the thermal kernel
itself (`ThermalCoupling.wall_time_s`), which the load of a shared machine disturbs less, per
update and per mechanical step, and the beads on each path at the end.
"""
from __future__ import annotations

import argparse
import json
import math
import sys
import time
from pathlib import Path

import bench_record  # noqa: E402  (a sibling: scripts run as benchmarks/X.py)


import numpy as np  # noqa: E402

ROOT = Path(__file__).resolve().parents[1]
MODES = ("mechanics", "contact", "contact+gas", "contact+radiation", "contact+collisional",
         "contact+gas+radiation+collisional")


def bed(data: Path):
    """(scene, params, effects, state) of the benchmark's bed."""
    from coupling.scene.load import load
    from dem.effects import Effects
    from dem.simulate import Simulation

    scene = load(ROOT / "scenes" / "paper_drum.toml")
    if data.exists():
        from dem_thermal import anchor_sim

        p0, sim0 = anchor_sim(data)
        p = p0.with_(dry_mass=scene.beads.dry_mass,
                     water_content=scene.beads.initial_water_content)
        sim = Simulation.from_state(p, Effects(), sim0.get_state())
        sim.set_mass(np.full(sim.n, p.bead_mass))
        return scene, p, Effects(), sim.get_state(), f"LIGGGHTS anchor bed {data}"
    from coupling.dem_run.setup import initial_simulation, mechanics

    p, eff = mechanics(scene)
    sim, _ = initial_simulation(scene, p, eff)
    return scene, p, eff, sim.get_state(), "paper scene fill (settled)"


def thermal(scene, sim, p, mode: str):
    """A ThermalCoupling of `mode` attached to `sim` (None for mechanics alone)."""
    from coupling.dem_run.thermal import heat_paths
    from coupling.scene.resolved import law_from_scene
    from dataclasses import replace

    from dem.thermal.conduction import thermal_params
    from dem.thermal.run import ThermalCoupling, interval_steps
    from dem.thermal.state import ThermalState

    if mode == "mechanics":
        return None
    e = replace(scene.effects, gas_conduction="gas" in mode, radiation="radiation" in mode,
                collisional_conduction="collisional" in mode)
    sc = replace(scene, effects=e)
    law = law_from_scene(sc, 1.0)
    T0, X0 = sc.beads.initial_temperature, sc.beads.initial_water_content
    paths, _ = heat_paths(sc, sim, p, T0)
    tp = thermal_params(T_wall=sc.drum.wall_temperature, lam_wall=sc.drum.conductivity,
                        Y_real_bead_bead=p.Y_eff_real_bead_bead,
                        Y_real_bead_wall=p.Y_eff_real_bead_wall, R_drum=p.drum_radius,
                        limit=sc.process.water_content_limit)
    st = ThermalState.create(sim.n, T0, X0, limit=sc.process.water_content_limit,
                             X_des=sc.material.desorption_threshold)
    c = ThermalCoupling(law, tp, wall=True, pairs=True, drying=True, heated_caps=False,
                        state=st, interval_steps=interval_steps(sim.dt), paths=paths)
    c.attach(sim)
    return c


def run(args) -> dict:
    from dem.simulate import Simulation

    scene, p, eff, state0, source = bed(Path(args.data))
    dt = p.dt
    n_steps = int(round(args.seconds / dt))
    rows = []
    for rep in range(args.repeats):
        for mode in MODES[rep % len(MODES):] + MODES[:rep % len(MODES)]:  # rotated order
            sim = Simulation.from_state(p, eff, state0)
            c = thermal(scene, sim, p, mode)
            sim.advance(500)  # compile and warm outside the timing
            k0 = c.wall_time_s if c else 0.0
            u0 = c.state.updates if c else 0
            t = time.perf_counter()
            sim.advance(n_steps)
            wall = time.perf_counter() - t
            row = {"mode": mode, "repeat": rep, "wall_s": wall,
                   "kernel_s": (c.wall_time_s - k0) if c else 0.0,
                   "updates": (c.state.updates - u0) if c else 0}
            if c is not None:
                row["path_heat_J"] = c.state.path_heat.tolist()
                row["energy_closure"] = c.energy_closure()
            rows.append(row)
            print(json.dumps(row), file=sys.stderr)
    med = {m: float(np.median([r["wall_s"] for r in rows if r["mode"] == m])) for m in MODES}
    ker = {m: float(np.median([r["kernel_s"] for r in rows if r["mode"] == m])) for m in MODES}
    upd = {m: max(r["updates"] for r in rows if r["mode"] == m) for m in MODES}
    mech = med["mechanics"]
    per_step_mech = mech / n_steps
    out = {"bed": source, "beads": int(state0["beads.x"].shape[0]), "time_step_s": dt,
           "steps": n_steps, "repeats": args.repeats, "median_wall_s": med,
           "ratio_to_mechanics": {m: med[m] / mech for m in MODES},
           "kernel_median_s": ker,
           "kernel_per_update_us": {m: (1e6 * ker[m] / upd[m] if upd[m] else 0.0) for m in MODES},
           "kernel_per_step_over_mechanics_step": {m: ker[m] / n_steps / per_step_mech
                                                   for m in MODES},
           "mechanics_step_us": 1e6 * per_step_mech, "rows": rows}
    return out


CASE_SETS = {"contact": [], "gas": ["effects.gas_conduction=true"],
             "radiation": ["effects.radiation=true"],
             "collisional": ["effects.collisional_conduction=true"],
             "gas+radiation": ["effects.gas_conduction=true", "effects.radiation=true"]}


def drying(args) -> dict:
    """The paper scene dried in the thermal DEM with each case's paths, every case from the same
    rolling bed (fill and settle with beads.seed, `--warmup` revolutions without heat, as
    `lyodrum validate`), at its own S, until every bead is at the limit."""
    from coupling.dem_run.setup import initial_simulation, mechanics
    from coupling.dem_run.thermal import setup_thermal, summary
    from coupling.scene.load import load
    from dem.observers import run_observed
    from dem.simulate import Simulation

    path = ROOT / "scenes" / "paper_drum.toml"
    scene0 = load(path)
    p, eff = mechanics(scene0)
    w0 = time.perf_counter()
    sim, _ = initial_simulation(scene0, p, eff, args.seed)
    sim.advance(int(round(args.warmup * 2 * math.pi / abs(scene0.drum.speed) / sim.dt)))
    state0, t0 = sim.get_state(), sim.time
    out = {"scene": str(path), "seed": args.seed, "warmup_revolutions": args.warmup,
           "fill_and_warmup_wall_s": time.perf_counter() - w0, "runs": []}
    for item in args.cases.split(","):
        case, S = item.split(":")
        S = float(S)
        scene = load(path, CASE_SETS[case] + [f"dem.thermal_time_scaling={S:g}",
                                              f"process.duration={args.max_hours * 3600:g} s"])
        sim = Simulation.from_state(p, eff, state0)
        sim_duration = scene.process.duration / S
        run = setup_thermal(scene, sim, p, sim_duration, t0=t0)
        st = run.coupling.state
        end = sim.step + int(round(sim_duration / sim.dt))
        chunk = int(round(0.2 / sim.dt))  # the dry check every 0.2 s simulated
        w = time.perf_counter()
        while sim.step < end and np.isnan(st.drying_time).any():
            run_observed(sim, min(end, sim.step + chunk), [run.sampler])
        run.sampler.finish(sim)
        s = summary(run, scene, sim)
        process_s = (sim.time - t0) * S
        dry = (st.drying_time - t0) * S
        row = {"case": case, "S": S, "simulated_s": sim.time - t0, "process_s": process_s,
               "wall_s": time.perf_counter() - w,
               "drying_end_s": None if s["drying_end_s"] is None else s["drying_end_s"] - t0 * S,
               "primary_drying_end_s": (None if s["primary_drying_end_s"] is None
                                        else s["primary_drying_end_s"] - t0 * S),
               "drying_time_mean_s": float(np.nanmean(dry)),
               "drying_time_p50_s": float(np.nanquantile(dry, 0.5)),
               "wet_beads": s["wet_beads"], "energy_closure": s["energy_closure"],
               "wall_heat_flow_mean_W": s["wall_heat_J"] / process_s,
               "wall_heat_by_path_J": s["wall_heat_by_path_J"]}
        out["runs"].append(row)
        print(json.dumps(row), file=sys.stderr)
    return out


def main():
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--data", default="/tmp/thermal_anchor/post/rot_E25e6_cf0.5.data")
    ap.add_argument("--seconds", type=float, default=0.5)
    ap.add_argument("--repeats", type=int, default=3)
    ap.add_argument("--json")
    ap.add_argument("--drying", action="store_true",
                    help="dry the paper scene instead (cases --cases, seed --seed)")
    ap.add_argument("--cases", default="gas:300,radiation:2000,gas+radiation:300",
                    help="CASE:S,... with CASE one of " + ", ".join(CASE_SETS))
    ap.add_argument("--seed", type=int, default=1)
    ap.add_argument("--warmup", type=float, default=2.0, help="revolutions without heat")
    ap.add_argument("--max-hours", type=float, default=40.0, help="process time at most")
    args = ap.parse_args()
    res = drying(args) if args.drying else run(args)
    print(json.dumps(res, indent=1))
    bench_record.write("dem_thermal_effects_drying" if args.drying else "dem_thermal_effects_cost",
                       res, args.json)


if __name__ == "__main__":
    main()
