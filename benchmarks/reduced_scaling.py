"""How the reduced model's answer depends on the thermal time scaling S, per contact mode.

    .venv/bin/python benchmarks/reduced_scaling.py [--scene scenes/paper_drum.toml] [--S 1 100 1000 10000]
        [--set KEY=VALUE ...] [--replay-at-S1] [--name reduced_scaling_NAME]

For each S the reduced model runs (shipped statistics, the scene's replicates) with the
replayed contact network (`replay`, the default of a scaled run), the renewal walk of
independent wall cycles (`exact`) and the renewal process' central-limit draws (`coarse`, the default
at S = 1); modes a setting cannot use are skipped (coarse needs steps spanning several wall
cycles). Prints one JSON line per run: S, mode, drying end and primary drying end (process
hours), the spread of the per-bead drying time, wall seconds.

The replay at S = 1 replays ~50 frames per simulated second frame by frame, minutes per process
hour: it runs only with `--replay-at-S1`, and then needs a short `process.duration` (`--set
"process.duration=3 h"` for the gas + radiation scene). `--set` edits the scene as the CLI's
`--set` does; `--name` names the result file (default `reduced_scaling`).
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
from coupling.studies.validate import with_scaling  # noqa: E402


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("--scene", default=str(ROOT / "scenes" / "paper_drum.toml"))
    ap.add_argument("--S", type=float, nargs="+", default=[1.0, 100.0, 1000.0, 10000.0])
    ap.add_argument("--modes", nargs="+", default=["replay", "exact", "coarse"])
    ap.add_argument("--set", action="append", default=[], metavar="KEY=VALUE")
    ap.add_argument("--replay-at-S1", action="store_true")
    ap.add_argument("--name", default="reduced_scaling")
    a = ap.parse_args()
    scene = load(a.scene, a.set)
    rows = []
    for S in a.S:
        sc = with_scaling(scene, S) if S != 1.0 else scene
        for mode in a.modes:
            if mode == "replay" and S == 1.0 and not a.replay_at_S1:
                continue  # frame by frame over the whole process: minutes per process hour
            t = time.perf_counter()
            out = run_reduced(sc, S=S, every=scene.process.duration / 1000.0, force_mode=mode)
            s = out.summary
            d = out.beads["drying_time_s"].to_numpy(float) / 3600.0
            rows.append({
                "S": S, "mode": s["solver_mode"],
                "drying_end_h": s["drying_end_s"] / 3600.0 if s["drying_end_s"] else None,
                "primary_drying_end_h": (s["primary_drying_end_s"] / 3600.0
                                         if s["primary_drying_end_s"] else None),
                "beads": s.get("beads"), "replicates": scene.reduced.replicates,
                "per_bead_p50_h": float(np.nanmedian(d)), "per_bead_p99_h":
                    float(np.nanpercentile(d, 99)), "wall_s": round(time.perf_counter() - t, 2)})
            print(json.dumps(rows[-1]), flush=True)
    bench_record.write(a.name, {"scene": a.scene, "sets": a.set, "rows": rows}
                       if a.set or a.name != "reduced_scaling" else rows)


if __name__ == "__main__":
    main()
