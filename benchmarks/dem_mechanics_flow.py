"""Flow statistics of the bare mechanics (dem.simulate) on the anchor's protocol.

    NUMBA_NUM_THREADS=1 .venv/bin/python benchmarks/dem_mechanics_flow.py SEED [concave|bead|liggghts|facets]

E = 25 MPa, dt = 2.0055e-5 s (benchmarks/dem_speed.py's scene), fill + 0.5 s settling,
20 s (2 revolutions) of rotation, then 10 s observed every 0.02 s. Prints one JSON line:
coordination number, fractions of beads on the cylinder and on a cap, force percentiles
(mean, p10, p50, p90 in mN), cylinder-contact beads above 60 deg on the rising side, median
repose angle (dem.observers.repose_angle_deg). Mode `liggghts`: R* = R on the cylinder and
the CDT wall torque against omega_i (LIGGGHTS 3.8's conventions); mode `facets`: in addition
the cylinder as the anchor's 96-facet prism turning with the drum (MechParams.cylinder_facets). ~5-8 min per seed on a
loaded 2-core machine. The `lyodrum dem` pipeline's own comparison is dem_flow_statistics.py.
"""
import json
import os
import sys

import bench_record  # noqa: E402  (a sibling: scripts run as benchmarks/X.py)

os.environ.setdefault("NUMBA_NUM_THREADS", "1")

import numpy as np  # noqa: E402

import dem_speed as d  # noqa: E402
from dem.effects import Effects  # noqa: E402
from dem.fill import fill_and_settle  # noqa: E402
from dem.observers import repose_angle_deg  # noqa: E402
from dem.simulate import Simulation  # noqa: E402


def main() -> int:
    seed = int(sys.argv[1]) if len(sys.argv) > 1 else 1
    mode = sys.argv[2] if len(sys.argv) > 2 else "concave"
    if mode == "liggghts":
        p = d.params("a", cylinder_radius="bead", wall_rolling_relative=False)
    elif mode == "facets":
        p = d.params("a", cylinder_facets=96, wall_rolling_relative=False)
    else:
        p = d.params("a", cylinder_radius=mode)
    bed = fill_and_settle(p, Effects(), 500, seed, t_min=0.5, t_max=0.5)
    sim = Simulation(p, Effects(), bed.beads, bed.contacts)
    sim.run_for(20.0)
    coord, wallf, capf, rep, Fw, Fp, high = [], [], [], [], [], [], []
    R = p.bead_radius

    def observe(s):
        pc, wc = s.pair_contacts(), s.wall_contacts()
        cyl = wc.kind == 0
        coord.append(2 * len(pc.i) / s.n)
        wallf.append(len(np.unique(wc.i[cyl])) / s.n)
        capf.append(len(np.unique(wc.i[~cyl])) / s.n)
        Fw.extend(wc.F_n[cyl])
        Fp.extend(pc.F_n)
        rep.append(repose_angle_deg(s.x[:, 0], s.x[:, 1], R))
        # angle from the bottom, + on the rising side (+x at the bottom for Omega > 0)
        ang = np.degrees(np.arctan2(s.x[wc.i[cyl], 0], -s.x[wc.i[cyl], 1]))
        high.append(int(np.sum(ang > 60)))

    sim.add_callback(observe, every=int(round(0.02 / sim.dt)))
    sim.run_for(10.0)

    def q(a):
        return [1e3 * float(v) for v in (np.mean(a), *np.percentile(a, [10, 50, 90]))]

    row = {"seed": seed, "mode": mode, "coordination": float(np.mean(coord)),
                      "wall_fraction": float(np.mean(wallf)), "cap_fraction": float(np.mean(capf)),
                      "repose_median_deg": float(np.nanmedian(rep)),
                      "wall_force_mean_p10_p50_p90_mN": q(Fw), "pair_force_mN": q(Fp),
                      "wall_beads_above_60deg_mean": float(np.mean(high)),
                      "particle_steps_per_s": sim.particle_steps_per_s}
    print(json.dumps(row))
    bench_record.write(f"dem_mechanics_flow_{mode}_seed{seed}", row)
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
