"""Thermal DEM benchmarks: LIGGGHTS side by side, cost of the thermal update, what S changes.

    .venv/bin/python benchmarks/dem_thermal.py liggghts [--data F] [--seconds 5]
    .venv/bin/python benchmarks/dem_thermal.py cost [--data F] [--seconds 1] [--repeats 3]
    .venv/bin/python benchmarks/dem_thermal.py scaling [--S 1e4,1e5]

`liggghts`: the LIGGGHTS anchor's 5-s heat run (the reference case's in.heat: 0.356 W into
the bed with `area_correction yes`, 3.40 W without) on the same bed: the anchor's state after
fill + settle + one revolution (`post/rot_E25e6_cf0.5.data`, written by the anchor's `in.fill`;
`--data`), mapped to our frame (LIGGGHTS x, y, z -> ours -x, z, y - L/2: axis along z, gravity
-y, the same counter-clockwise rotation), tangential histories not carried over. Mechanics as
the anchor: E = 25 MPa (25 GPa softened 1000x), nu 0.4, 84.5 mg, e 0.5, mu 0.5, mu_r 0.01, steel
200 GPa, dt = 2.0055e-5 s, 6 rpm, drum radius 59.968 mm (the mesh's facet-centre radius) and
R* = R on the cylinder (LIGGGHTS' wall geometry). Thermal as the anchor: bead k = 0.9 W/(m K)
(law with X = 0, porosity 0, lam_dry = 0.9), cp = 2318 J/(kg K), 233.15 K beads, 293.15 K
cylinder, adiabatic caps, S = 1, drying off. Several thermal couplings read the same contacts
of one mechanical run: conductance with the real modulus (our law) at n_th and n_th / 2 steps
per update, and with the softened modulus in the radius (what LIGGGHTS does without its area
correction). The equal-law comparison multiplies ours by sqrt(2 pi) (LIGGGHTS' geometric overlap
area, anchor README §3) and by (R / sqrt(R R'))^(1/3) (our concave R* in the radius).

`cost`: the paper scene's effects (wall + bead conduction + drying, mass feedback) on the same
bed, mechanics alone vs mechanics + thermal update, interleaved, wall time of `advance`.

`scaling`: a small scene (40 beads, 50 mm x 15 mm drum, 30 rpm, paper material) dried to the
end at two thermal time scalings S; drying end, primary drying end and the spread of drying times.
"""
from __future__ import annotations

import argparse
import json
import math
import time
from pathlib import Path

import bench_record  # noqa: E402  (a sibling: scripts run as benchmarks/X.py)


import numpy as np  # noqa: E402

from dem.effects import Effects  # noqa: E402
from dem.params import MechParams  # noqa: E402
from dem.simulate import Simulation  # noqa: E402
from dem.state import BeadState  # noqa: E402
from dem.thermal.conduction import thermal_params  # noqa: E402
from dem.thermal.conductance_hertz import geometric_area_factor  # noqa: E402
from dem.thermal.run import ThermalCoupling  # noqa: E402
from dem.thermal.state import ThermalState  # noqa: E402
from reduced.law import make_law  # noqa: E402

DATA = Path("/tmp/thermal_anchor/post/rot_E25e6_cf0.5.data")
OMEGA = 2 * math.pi / 10.0
DT = 2.0055e-5
R = 2.5e-3
R_DRUM = 0.059968
L = 0.04


def read_liggghts_data(path: Path):
    """Positions, velocities, spins of a LIGGGHTS `write_data` file, in our frame."""
    lines = path.read_text().splitlines()
    a = lines.index("Atoms")
    v = lines.index("Velocities")
    atoms = {}
    for ln in lines[a + 2:v]:
        w = ln.split()
        if len(w) >= 7:
            atoms[int(w[0])] = [float(x) for x in w[4:7]]
    vel = {}
    for ln in lines[v + 2:]:
        w = ln.split()
        if len(w) == 7:
            vel[int(w[0])] = [float(x) for x in w[1:7]]
    ids = sorted(atoms)
    xl = np.array([atoms[i] for i in ids])
    vl = np.array([vel[i] for i in ids])

    def frame(q):  # (x, y, z)_L -> (-x, z, y)_ours (a proper rotation)
        return np.stack([-q[:, 0], q[:, 2], q[:, 1]], axis=1)

    x = frame(xl) - [0.0, 0.0, 0.5 * L]
    return x, frame(vl[:, :3]), frame(vl[:, 3:])


def anchor_params(**kw):
    base = dict(bead_radius=R, dry_mass=84.5e-6, water_content=0.0, youngs_modulus=25e9,
                stiffness_scaling=1e-3, poisson_ratio=0.4, restitution=0.5, friction=0.5,
                rolling_friction=0.01, drum_radius=R_DRUM, drum_length=L, drum_speed=OMEGA,
                time_step=DT, cylinder_radius="bead")
    base.update(kw)
    return MechParams(**base)


def anchor_law():
    """k = 0.9 W/(m K), cp = 2318 J/(kg K), drying off: X = 0, porosity 0, lam_dry = 0.9."""
    return make_law(T_sub=200.0, X_des=0.105, C_des=0.001, c_dry=2318.0, c_ice=1950.0,
                    c_w=4180.0, dh_sub=2.83e6, dh_vap=2.45e6, m_d=84.5e-6, lam_dry=0.9,
                    lam_ice=2.4, eps_dry=0.0, V_bead=math.pi / 6 * (2 * R) ** 3, X_ini=0.0,
                    drying=False, S=1.0)


def anchor_sim(data: Path):
    p = anchor_params()
    x, v, w = read_liggghts_data(data)
    beads = BeadState.create(x, v, w, radius=R, mass=p.bead_mass)
    return p, Simulation(p, Effects(gravity=True, rolling_friction=True), beads)


def coupling(p, lw, *, Y_bw, Y_bb, n_th, wall=True, pairs=True, drying=False, T0=233.15,
             X0=0.0, n=500, limit=0.07):
    tp = thermal_params(T_wall=293.15, lam_wall=16.0, Y_real_bead_bead=Y_bb,
                        Y_real_bead_wall=Y_bw, R_drum=p.drum_radius, limit=limit)
    st = ThermalState.create(n, T0, X0, limit=limit, X_des=lw[1])
    return ThermalCoupling(lw, tp, wall=wall, pairs=pairs, drying=drying, heated_caps=False,
                           state=st, interval_steps=n_th)


def cmd_liggghts(args) -> dict:
    p, sim = anchor_sim(Path(args.data))
    lw = anchor_law()
    n_th = max(1, int(round(1e-3 / sim.dt)))  # ~1 ms
    variants = {
        "real_modulus": coupling(p, lw, Y_bw=p.Y_eff_real_bead_wall, Y_bb=p.Y_eff_real_bead_bead,
                                 n_th=n_th),
        "real_modulus_half_interval": coupling(p, lw, Y_bw=p.Y_eff_real_bead_wall,
                                               Y_bb=p.Y_eff_real_bead_bead, n_th=n_th // 2),
        "real_modulus_every_step": coupling(p, lw, Y_bw=p.Y_eff_real_bead_wall,
                                            Y_bb=p.Y_eff_real_bead_bead, n_th=1),
        "softened_modulus": coupling(p, lw, Y_bw=p.Y_eff_bead_wall, Y_bb=p.Y_eff_bead_bead,
                                     n_th=n_th),
    }
    for c in variants.values():
        c.attach(sim)
    wall_n, wall_F13 = [], []

    def sample(s):
        F = s.contacts.wall_F_n[:, 0]
        on = F > 0
        wall_n.append(int(on.sum()))
        wall_F13.append(float(np.cbrt(F[on]).sum()))

    sim.add_callback(sample, n_th)
    t0 = time.perf_counter()
    per_s = {k: [] for k in variants}
    left = args.seconds
    while left > 1e-12:
        span = min(1.0, left)
        left -= span
        before = {k: c.state.wall_heat.sum() for k, c in variants.items()}
        sim.run_for(span)
        for k, c in variants.items():
            c.advance_to(sim)
            per_s[k].append(float(c.state.wall_heat.sum() - before[k]))
    wall = time.perf_counter() - t0
    T_total = sim.time
    out = {"simulated_s": T_total, "wall_s": wall, "n_th": n_th,
           "update_interval_s": n_th * sim.dt,
           "mean_wall_contacts": float(np.mean(wall_n)),
           "wall_contact_fraction": float(np.mean(wall_n)) / sim.n,
           "mean_sum_F_cbrt_per_contact_N13": float(np.sum(wall_F13) / max(1, np.sum(wall_n))),
           "variants": {}}
    geo = geometric_area_factor()
    concave = (R / math.sqrt(R * 1.0 / (1.0 / R - 1.0 / R_DRUM))) ** (1.0 / 3.0)
    for k, c in variants.items():
        Q = float(c.state.wall_heat.sum()) / T_total
        out["variants"][k] = {
            "wall_heat_flow_W": Q, "per_second_W": per_s[k],
            "x_sqrt_2pi_W": Q * geo, "x_sqrt_2pi_bead_R_W": Q * geo * concave,
            "T_mean_end_K": float(c.state.T.mean()), "T_max_end_K": float(c.state.T.max()),
            "energy_closure": c.energy_closure(), "thermal_wall_s": c.wall_time_s}
    out["liggghts_W"] = {"area_correction_yes": 0.356, "area_correction_no": 3.40}
    out["factors"] = {"sqrt_2pi": geo, "concave_to_bead_R_cbrt": concave}
    return out


def cmd_cost(args) -> dict:
    """Mechanics alone vs mechanics + the paper's thermal effects, same start, interleaved."""
    from coupling.scene.resolved import law_from_scene
    from coupling.scene.load import load

    scene = load(Path(__file__).resolve().parents[1] / "scenes" / "paper_drum.toml")
    lw = law_from_scene(scene, 1.0)
    p0, sim0 = anchor_sim(Path(args.data))
    p = p0.with_(dry_mass=scene.beads.dry_mass, water_content=scene.beads.initial_water_content)
    state0 = sim0.get_state()
    n_steps = int(round(args.seconds / DT))
    rows = []
    for rep in range(args.repeats):
        for mode in ("mechanics", "thermal"):
            sim = Simulation.from_state(p, Effects(), state0)
            sim.set_mass(np.full(sim.n, p.bead_mass))
            c = None
            if mode == "thermal":
                c = coupling(p, lw, Y_bw=p.Y_eff_real_bead_wall, Y_bb=p.Y_eff_real_bead_bead,
                             n_th=max(1, int(round(1e-3 / DT))), drying=True, T0=233.15,
                             X0=scene.beads.initial_water_content)
                c.attach(sim)
            sim.advance(500)  # warm (compilation outside the timing)
            t = time.perf_counter()
            sim.advance(n_steps)
            wall = time.perf_counter() - t
            rows.append({"mode": mode, "repeat": rep, "wall_s": wall,
                         "particle_steps_per_s": sim.n * n_steps / wall,
                         "thermal_kernel_s": c.wall_time_s if c else 0.0})
    mech = np.median([r["wall_s"] for r in rows if r["mode"] == "mechanics"])
    ther = np.median([r["wall_s"] for r in rows if r["mode"] == "thermal"])
    return {"rows": rows, "steps": n_steps, "median_mechanics_s": float(mech),
            "median_thermal_s": float(ther), "extra_fraction": float(ther / mech - 1.0)}


def cmd_scaling(args) -> dict:
    from coupling.dem_run.setup import initial_simulation, mechanics
    from coupling.dem_run.thermal import setup_thermal, summary
    from coupling.scene.load import load
    from dem.observers import run_observed

    scene_path = Path(__file__).resolve().parents[1] / "scenes" / "paper_drum.toml"
    small = ["beads.count=40", "drum.diameter=50 mm", "drum.length=15 mm", "drum.speed=30 rpm"]
    out = {"scene": "paper_drum.toml with " + ", ".join(small), "runs": []}
    for S in [float(s) for s in args.S.split(",")]:
        scene = load(scene_path, small + [f"dem.thermal_time_scaling={S:g}",
                                          f"process.duration={args.max_process_s:g} s"])
        p, eff = mechanics(scene)
        sim, _ = initial_simulation(scene, p, eff)
        sim_duration = scene.process.duration / S
        run = setup_thermal(scene, sim, p, sim_duration)
        t = time.perf_counter()
        chunk = int(round(1.0 / sim.dt))
        end = int(round(sim_duration / sim.dt))
        while sim.step < end:
            run_observed(sim, min(end, sim.step + chunk), [run.sampler])
            if np.isfinite(run.coupling.state.drying_time).all():
                break
        run.sampler.finish(sim)
        s = summary(run, scene, sim)
        dry = run.coupling.state.drying_time * S
        out["runs"].append({
            "S": S, "simulated_s": sim.time, "wall_s": time.perf_counter() - t,
            "drying_end_s": s["drying_end_s"], "primary_drying_end_s": s["primary_drying_end_s"],
            "drying_time_mean_s": float(np.nanmean(dry)), "drying_time_std_s": float(np.nanstd(dry)),
            "drying_time_quantiles_s": s["drying_time_quantiles_s"], "wet_beads": s["wet_beads"],
            "energy_closure": s["energy_closure"]})
    return out


def main():
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    sub = ap.add_subparsers(dest="cmd", required=True)
    a = sub.add_parser("liggghts")
    a.add_argument("--data", default=str(DATA))
    a.add_argument("--seconds", type=float, default=5.0)
    b = sub.add_parser("cost")
    b.add_argument("--data", default=str(DATA))
    b.add_argument("--seconds", type=float, default=1.0)
    b.add_argument("--repeats", type=int, default=3)
    c = sub.add_parser("scaling")
    c.add_argument("--S", default="1e4,1e5")
    c.add_argument("--max-process-s", type=float, default=5e6)
    for s in (a, b, c):
        s.add_argument("--json")
    args = ap.parse_args()
    res = {"liggghts": cmd_liggghts, "cost": cmd_cost, "scaling": cmd_scaling}[args.cmd](args)
    print(json.dumps(res, indent=1))
    bench_record.write(f"dem_thermal_{args.cmd}", res, args.json)


if __name__ == "__main__":
    main()
