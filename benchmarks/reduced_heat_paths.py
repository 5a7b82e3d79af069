"""What does the reduced model give with each heat path? The paper scene with contact only, + collisional,
+ gas gap, + radiation, + both, at S = 1 (a user's estimate: the renewal modes) and at the S of
the DEM comparison (the replay of the recorded window), with each run's wall time.

    .venv/bin/python benchmarks/reduced_heat_paths.py [--scene F.toml] [--repeats 3] [--out benchmarks/results/reduced_heat_paths.json]

Cost: each case runs once untimed (numba compiles and caches its variant), then `--repeats`
times; the median wall time of the whole estimate and of the solver alone are reported, side by
side in one run (the machine is shared: compare the ratios, not the seconds).

Uses the shipped statistics (scenes/paper_drum.stats.json: `lyodrum calibrate --duration 110s`,
mechanics only, with the path geometry and the impacts). The DEM figures to set beside these
are `benchmarks/validate_paper.py --set ...` (3 seeds) and `benchmarks/dem_thermal_effects.py
--drying` (1 seed); benchmarks/README.md, "What do the heat paths give in the
reduced model, and does it match the DEM?".
"""
import argparse
import json
import time
from pathlib import Path

import bench_record  # noqa: E402  (a sibling: scripts run as benchmarks/X.py)

import numpy as np

ROOT = Path(__file__).resolve().parents[1]

from coupling.estimate.reduced_run import run_reduced  # noqa: E402
from coupling.scene.load import load  # noqa: E402
from coupling.statistics.file import read_statistics  # noqa: E402
from coupling.studies.validate import with_scaling  # noqa: E402

GAS, RAD, COLL = ("effects.gas_conduction=true", "effects.radiation=true",
                  "effects.collisional_conduction=true")
#: (name, overrides, S of the DEM comparison: a wall bead's scaled time constant ~1 s)
CASES = [("contact", [], 1e4), ("collisional", [COLL], 1e4), ("gas", [GAS], 300.0),
         ("radiation", [RAD], 2000.0), ("gas+radiation", [GAS, RAD], 300.0),
         ("all", [GAS, RAD, COLL], 300.0)]


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("--scene", default=str(ROOT / "scenes" / "paper_drum.toml"))
    ap.add_argument("--repeats", type=int, default=3)
    ap.add_argument("--out", default=str(ROOT / "benchmarks" / "results" /
                                         "reduced_heat_paths.json"))
    a = ap.parse_args()
    stats = read_statistics(load(a.scene).reduced.statistics)
    rows = []
    for name, sets, S_dem in CASES:
        scene = load(a.scene, sets)
        for S in (1.0, S_dem):
            sc = with_scaling(scene, S) if S != 1.0 else scene
            walls, solver = [], []
            for _ in range(1 + a.repeats):
                t = time.perf_counter()
                out = run_reduced(sc, S=S, stats=stats, every=scene.process.duration / 1000.0)
                walls.append(time.perf_counter() - t)
                solver.append(out.summary["solver_wall_time_s"])
            s = out.summary
            rows.append({"paths": name, "S": S, "drying_end_h": s["drying_end_s"] / 3600,
                         "primary_drying_end_h": s["primary_drying_end_s"] / 3600,
                         # as the DEM's table: the mean of the beads' drying times
                         "bead_mean_end_h": float(out.beads["drying_time_s"].mean()) / 3600,
                         "solver_mode": s["solver_mode"],
                         "wall_s": float(np.median(walls[1:])),
                         "solver_wall_s": float(np.median(solver[1:])),
                         "energy_closure": s["energy_closure"]})
            r = rows[-1]
            print(f"{name:14s} S={S:<7g} drying end {r['drying_end_h']:8.3f} h  primary "
                  f"{r['primary_drying_end_h']:8.3f} h  bead mean {r['bead_mean_end_h']:8.3f} h"
                  f"  {r['solver_mode']:6s} {r['wall_s']:6.1f} s (solver {r['solver_wall_s']:.1f} s)",
                  flush=True)
    Path(a.out).write_text(json.dumps(bench_record.stamp({"rows": rows}), indent=1) + "\n")


if __name__ == "__main__":
    main()
