"""Does the reduced model reproduce the full thermal DEM on the paper scene? Reduced model vs full thermal DEM at one S.

    .venv/bin/python benchmarks/validate_paper.py [--S 1e4] [--seeds 3] [--scene F.toml] [--set KEY=VALUE ...] [--out benchmarks/results/validate_paper.json]

(`--set effects.gas_conduction=true` etc.: the heat paths beyond the paper.)

Uses the shipped calibrated statistics (scenes/paper_drum.stats.json, from `lyodrum calibrate`),
so the reduced model sees only mechanics; the DEM runs `--seeds` seeds from a steady rolling bed
(two revolutions of warm-up without heat) until every bead is dry. Writes the validate JSON
(with the acceptance criteria of `validate`) and the two runs' curves next to it (.dem.csv, .reduced.csv).

Replay against renewal: the JSON's `renewal` block compares the same DEM with the reduced
model's renewal process (`reduced.contacts`, `force_mode="exact"`) instead of the replay of the recorded contact network (`reduced.network`, the default for scaled runs).
"""
import argparse
import json
from pathlib import Path

import bench_record  # noqa: E402  (a sibling: scripts run as benchmarks/X.py)

ROOT = Path(__file__).resolve().parents[1]

from coupling.commands.validate import TOLERANCES, verdict  # noqa: E402
from coupling.studies.compare import curve_differences, relative_error  # noqa: E402
from coupling.estimate.reduced_run import run_reduced  # noqa: E402
from coupling.scene.load import load  # noqa: E402
from coupling.statistics.file import read_statistics  # noqa: E402
from coupling.output.tables import json_text  # noqa: E402
from coupling.studies.validate import validate, with_scaling  # noqa: E402


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("--S", type=float, default=1e4)
    ap.add_argument("--seeds", type=int, default=3)
    ap.add_argument("--scene", default=str(ROOT / "scenes" / "paper_drum.toml"))
    ap.add_argument("--set", action="append", default=[], metavar="KEY=VALUE")
    ap.add_argument("--out", default=str(ROOT / "benchmarks" / "results" / "validate_paper.json"))
    a = ap.parse_args()
    scene = load(a.scene, a.set)
    stats = read_statistics(scene.reduced.statistics)
    out = validate(scene, S=a.S, stats=stats, n_seeds=a.seeds)
    tables = out.pop("tables")
    out["acceptance"] = verdict(out)
    # the renewal process (exact walk, independent wall cycles) on the same DEM curves
    old = run_reduced(with_scaling(scene, a.S), S=a.S, stats=stats,
                      every=scene.process.duration / 1000.0, force_mode="exact")
    diff = curve_differences(tables["dem"], old.ts)
    out["renewal"] = {
        "drying_end_s": old.summary["drying_end_s"],
        "primary_drying_end_s": old.summary["primary_drying_end_s"],
        "drying_end_rel_error": relative_error(old.summary["drying_end_s"],
                                               out["drying_end_s"]["dem"]),
        "primary_drying_end_rel_error": relative_error(old.summary["primary_drying_end_s"],
                                                       out["primary_drying_end_s"]["dem"]),
        **{k: diff[k] for k in ("max_abs_dX_mean", "max_abs_dT_mean_K", "max_abs_dX_min",
                                "max_abs_dX_max")},
        "solver_mode": old.summary["solver_mode"],
    }
    out["tolerances"] = dict(TOLERANCES)
    p = Path(a.out)
    p.write_text(json_text(bench_record.stamp(out), indent=1) + "\n")
    tables["dem"].to_csv(p.with_suffix(".dem.csv"), index=False)
    tables["reduced"].to_csv(p.with_suffix(".reduced.csv"), index=False)
    print(json.dumps({k: out[k] for k in ("drying_end_s", "primary_drying_end_s",
                                          "drying_end_rel_error", "primary_drying_end_rel_error",
                                          "max_abs_dX_mean", "max_abs_dT_mean_K",
                                          "max_abs_dX_min", "max_abs_dX_max", "acceptance",
                                          "dem_wall_time_s", "reduced_wall_time_s",
                                          "reduced_solver_mode", "renewal")}, indent=1))


if __name__ == "__main__":
    main()
