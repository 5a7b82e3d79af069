"""The reduced model of today against DEM runs already made: a `validate_paper.py` JSON and its
DEM mean curves (.dem.csv) — the DEM is what it was, the reduced side is run again with the
current code and statistics (a design change is judged against the same DEM runs).

    .venv/bin/python benchmarks/revalidate_reduced.py F.json [--scene F.toml] [--set KEY=VALUE ...] [--out G.json]

`--set` must repeat the overrides the DEM runs had (the JSON does not keep them).
"""
import argparse
import json
from pathlib import Path

import bench_record  # noqa: E402  (a sibling: scripts run as benchmarks/X.py)

import pandas as pd

ROOT = Path(__file__).resolve().parents[1]

from coupling.commands.validate import verdict  # noqa: E402
from coupling.studies.compare import curve_differences, relative_error  # noqa: E402
from coupling.estimate.reduced_run import run_reduced  # noqa: E402
from coupling.scene.load import load  # noqa: E402
from coupling.output.tables import json_text  # noqa: E402
from coupling.studies.validate import with_scaling  # noqa: E402


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("json")
    ap.add_argument("--scene", default=str(ROOT / "scenes" / "paper_drum.toml"))
    ap.add_argument("--set", action="append", default=[], metavar="KEY=VALUE")
    ap.add_argument("--out", default=None)
    a = ap.parse_args()
    old = json.loads(Path(a.json).read_text())
    dem_ts = pd.read_csv(Path(a.json).with_suffix(".dem.csv"))
    scene = load(a.scene, a.set)
    S = old["thermal_time_scaling"]
    red = run_reduced(with_scaling(scene, S), S=S, every=scene.process.duration / 1000.0)
    diff = curve_differences(dem_ts, red.ts)
    out = dict(old)
    out["previous_reduced"] = {k: old[k] for k in (
        "drying_end_s", "primary_drying_end_s", "drying_end_rel_error",
        "primary_drying_end_rel_error", "max_abs_dX_mean", "max_abs_dT_mean_K",
        "max_abs_dX_min", "max_abs_dX_max", "acceptance")}
    for k, err in (("drying_end_s", "drying_end_rel_error"),
                   ("primary_drying_end_s", "primary_drying_end_rel_error")):
        out[k] = {"dem": old[k]["dem"], "reduced": red.summary[k]}
        out[err] = relative_error(red.summary[k], old[k]["dem"])
    out.update({k: diff[k] for k in ("max_abs_dX_mean", "max_abs_dT_mean_K", "max_abs_dX_min",
                                     "max_abs_dX_max")})
    out["reduced_solver_mode"] = red.summary["solver_mode"]
    out["acceptance"] = verdict(out)
    out["meta"] = bench_record.provenance()  # the reduced side's; the DEM's is the old file's
    out["dem_meta"] = old.get("meta")
    Path(a.out or a.json).write_text(json_text(out, indent=1) + "\n")
    red.ts.to_csv(Path(a.out or a.json).with_suffix(".reduced.csv"), index=False)
    print(json.dumps({k: out[k] for k in ("drying_end_s", "primary_drying_end_s",
                                          "drying_end_rel_error", "primary_drying_end_rel_error",
                                          "max_abs_dX_mean", "max_abs_dT_mean_K",
                                          "max_abs_dX_min", "max_abs_dX_max", "acceptance")},
                     indent=1))


if __name__ == "__main__":
    main()
