"""Cost per DEM step of each heat path (issue 9): mechanics alone against mechanics + the thermal
update with the paper's effects (Hertz contacts, drying), + gas gap, + radiation, + both.

    NUMBA_NUM_THREADS=1 /work/venv/bin/python benchmarks/dem_thermal_effects.py \
        [--data F] [--seconds 0.5] [--repeats 3] [--json OUT]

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
import sys
import time
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parents[1]))

import numpy as np  # noqa: E402

ROOT = Path(__file__).resolve().parents[1]
MODES = ("mechanics", "contact", "contact+gas", "contact+radiation", "contact+gas+radiation")


def bed(data: Path):
    """(scene, params, effects, state) of the benchmark's bed."""
    from coupling.scene import load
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
    from coupling.commands.dem import initial_simulation, mechanics

    p, eff = mechanics(scene)
    sim, _ = initial_simulation(scene, p, eff)
    return scene, p, eff, sim.get_state(), "paper scene fill (settled)"


def thermal(scene, sim, p, mode: str):
    """A ThermalCoupling of `mode` attached to `sim` (None for mechanics alone)."""
    from coupling.dem_thermal import heat_paths
    from coupling.parameters import law_from_scene
    from dataclasses import replace

    from dem.thermal.conduction import thermal_params
    from dem.thermal.run import ThermalCoupling, interval_steps
    from dem.thermal.state import ThermalState

    if mode == "mechanics":
        return None
    e = replace(scene.effects, gas_conduction="gas" in mode, radiation="radiation" in mode)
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


def main():
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--data", default="/tmp/thermal_anchor/post/rot_E25e6_cf0.5.data")
    ap.add_argument("--seconds", type=float, default=0.5)
    ap.add_argument("--repeats", type=int, default=3)
    ap.add_argument("--json")
    args = ap.parse_args()
    sys.path.insert(0, str(Path(__file__).resolve().parent))
    res = run(args)
    text = json.dumps(res, indent=1)
    print(text)
    if args.json:
        Path(args.json).write_text(text + "\n")


if __name__ == "__main__":
    main()
