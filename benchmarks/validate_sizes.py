"""Does the reduced model reproduce full thermal DEM on beds of several sizes, and does their segregation change the batch end? Reduced model vs full thermal DEM at one S, per size class.

    .venv/bin/python benchmarks/validate_sizes.py [--case bidisperse|lognormal|both] [--S 1e4] [--seeds 3] [--revolutions 11] [--store DIR] [--out benchmarks/results/validate_sizes.json]

Two polydisperse copies of scenes/validate_small.toml (80 x 20 mm drum at 12 rpm, the paper's
physics; bed volume about validate_small's 100 beads of 5 mm):

- `bidisperse`: 160 beads of 3 mm and 5 mm, 50/50 by number;
- `lognormal`: 170 beads, diameter lognormal with mean 4 mm and sd 0.8 mm, truncated to
  2.5-6 mm (4 quantile classes).

Per case: a mechanics-only calibration of `validate`'s length (11 revolutions), the thermal DEM
with `--seeds` seeds and the reduced model (its auto mode: the replay of the recorded contacts,
each bead in roles of its own size class) at equal S, `validate`'s criteria and tolerances, the
drying ends per size class of both, and the renewal process (exact walk) on the same DEM. Then
the finding: the S = 1 estimate with each class's own wall statistics against the same batch
with every class given the bed's mean wall statistics (each bead still its own mass): the
difference is what the size classes' different wall exposure does to the ends; and against
each class keeping its own contact radii but touching the wall as often as the bed does (the
segregation of wall contact alone);
the same at S on the renewal walk (the replay plays the recorded beads' own contacts, where
the segregation is part of the recording).
"""
import argparse
import dataclasses
import json
import re
import tempfile
import time
from pathlib import Path

import bench_record  # noqa: E402  (a sibling: scripts run as benchmarks/X.py)

ROOT = Path(__file__).resolve().parents[1]

from coupling.commands.validate import TOLERANCES, verdict  # noqa: E402
from coupling.estimate.reduced_run import run_reduced  # noqa: E402
from coupling.output.tables import json_text  # noqa: E402
from coupling.scene.load import load  # noqa: E402
from coupling.statistics.calibrate import calibrate  # noqa: E402
from coupling.statistics.file import (check_mechanics, read_statistics,  # noqa: E402
                                      write_statistics)
from coupling.statistics.environment import exposure_exponent  # noqa: E402
from coupling.studies.compare import curve_differences, relative_error  # noqa: E402
from coupling.studies.validate import CALIBRATION_REVOLUTIONS, validate, with_scaling  # noqa: E402

CASES = {
    "bidisperse": (160, '{ sizes = ["3 mm", "5 mm"], fractions = [0.5, 0.5] }'),
    "lognormal": (170, '{ distribution = "lognormal", mean = "4 mm", sd = "0.8 mm", '
                       'min = "2.5 mm", max = "6 mm" }'),
}


def scene_text(case: str) -> str:
    """validate_small.toml with the case's beads (its own statistics file line dropped)."""
    count, diameter = CASES[case]
    text = (ROOT / "scenes" / "validate_small.toml").read_text()
    text = re.sub(r'(?m)^name = .*$', f'name = "validate-sizes-{case}"', text)
    text = re.sub(r'(?m)^count = .*$', f"count = {count}", text)
    text = re.sub(r'(?m)^diameter = "5 mm".*$', f"diameter = {diameter}", text)
    text = re.sub(r'(?m)^dry_mass = .*$', 'dry_density = "970 kg/m^3"', text)
    return re.sub(r'(?m)^statistics = .*$', "", text)


def unsegregated(stats):
    """The same record with every size class given the bed's wall statistics: each bead keeps
    its mass, no class touches the wall more than another."""
    sc = stats.size_classes
    same = tuple(dataclasses.replace(c, wall=stats.wall, caps=stats.caps) for c in sc.classes)
    return dataclasses.replace(stats, size_classes=dataclasses.replace(sc, classes=same))


def bed_fraction(stats):
    """The same record with every size class touching the wall as often as the bed does (its
    contact fraction the bed's), each keeping its own contact radii and episodes: the
    segregation of wall contact removed, the size dependence of the contacts kept."""
    sc = stats.size_classes
    phi = stats.wall.contact_fraction
    same = tuple(dataclasses.replace(c, wall=dataclasses.replace(c.wall, contact_fraction=phi))
                 for c in sc.classes)
    return dataclasses.replace(stats, size_classes=dataclasses.replace(sc, classes=same))


def ends(summary: dict) -> dict:
    return {"drying_end_s": summary["drying_end_s"],
            "primary_drying_end_s": summary["primary_drying_end_s"],
            "size_classes": [{k: c[k] for k in ("class", "diameter_mean_m", "drying_end_s",
                                                 "primary_drying_end_s")}
                             for c in summary.get("size_classes") or []]}


def run_case(case: str, S: float, seeds: int, folder: Path,
             revolutions: float = CALIBRATION_REVOLUTIONS, store: Path | None = None) -> dict:
    path = folder / f"{case}.toml"
    path.write_text(scene_text(case))
    scene = load(path)
    t0 = time.perf_counter()
    cal_s = revolutions * 2 * 3.141592653589793 / abs(scene.drum.speed)
    kept = None if store is None else store / case / f"calibration_{revolutions:g}rev.stats.json"
    stats = None
    if kept is not None and kept.exists():  # the calibration is deterministic: reuse it
        stats = read_statistics(kept)
        if check_mechanics(stats, scene):  # kept by an older lyodrum: not vouched for
            stats = None
    if stats is None:
        stats = calibrate(scene, cal_s)
        if kept is not None:
            write_statistics(stats, kept)
    cal_wall = stats.provenance.get("wall_time_s") or time.perf_counter() - t0
    out = validate(scene, S=S, stats=stats, n_seeds=seeds,
                   store=None if store is None else store / case)
    tables = out.pop("tables")
    out["acceptance"] = verdict(out)
    out["tolerances"] = dict(TOLERANCES)
    out["calibration"] = {
        "simulated_s": cal_s, "wall_time_s": cal_wall,
        "window_s": stats.window_s, "rule": stats.size_classes.rule,
        "segregation": stats.size_classes.segregation,
        "wall_contact_fraction": stats.wall.contact_fraction,
        "coordination_number": stats.pairs.coordination_number,
        "classes": [{"diameter_mean_m": c.diameter_mean_m, "beads": c.beads,
                     "wall_contact_fraction": c.wall.contact_fraction,
                     "wall_contact_fraction_se": c.sampling_errors.get("wall.contact_fraction"),
                     "wall_mean_a_m": c.wall.mean_a_m,
                     "coordination_number": c.pairs.coordination_number,
                     "pair_mean_a_m": c.pairs.mean_a_m,
                     "exposure_variance_rate": c.wall.exposure_variance_rate}
                    for c in stats.size_classes.classes]}
    # the renewal process (exact walk) on the same DEM curves
    old = run_reduced(with_scaling(scene, S), S=S, stats=stats,
                      every=scene.process.duration / 1000.0, force_mode="exact")
    diff = curve_differences(tables["dem"], old.ts)
    out["renewal"] = {
        **ends(old.summary),
        "drying_end_rel_error": relative_error(old.summary["drying_end_s"],
                                               out["drying_end_s"]["dem"]),
        "primary_drying_end_rel_error": relative_error(old.summary["primary_drying_end_s"],
                                                       out["primary_drying_end_s"]["dem"]),
        **{k: diff[k] for k in ("max_abs_dX_mean", "max_abs_dT_mean_K", "max_abs_dX_min",
                                "max_abs_dX_max")},
        "solver_mode": old.summary["solver_mode"]}
    # the finding at S = 1: per-class wall statistics against the bed's mean ones
    own = run_reduced(scene, S=1.0, stats=stats).summary
    mixed = run_reduced(scene, S=1.0, stats=unsegregated(stats)).summary
    fraction = run_reduced(scene, S=1.0, stats=bed_fraction(stats)).summary
    # at S the replay plays the recorded beads' own contacts (the segregation is in them):
    # the bed-mean walls are compared on the renewal walk, against `renewal`
    at_S = run_reduced(with_scaling(scene, S), S=S, stats=unsegregated(stats),
                       every=scene.process.duration / 1000.0, force_mode="exact").summary
    out["segregation_effect"] = {
        "S1_per_class": ends(own), "S1_bed_mean_walls": ends(mixed),
        "S1_drying_end_change": relative_error(own["drying_end_s"], mixed["drying_end_s"]),
        "S1_primary_end_change": relative_error(own["primary_drying_end_s"],
                                                mixed["primary_drying_end_s"]),
        "S1_bed_wall_fraction": ends(fraction),
        "S1_drying_end_change_vs_bed_wall_fraction": relative_error(
            own["drying_end_s"], fraction["drying_end_s"]),
        "S1_primary_end_change_vs_bed_wall_fraction": relative_error(
            own["primary_drying_end_s"], fraction["primary_drying_end_s"]),
        "exposure_exponent_alpha": exposure_exponent(stats.size_classes),
        "S_renewal_bed_mean_walls": ends(at_S),
        "S_renewal_drying_end_change": relative_error(old.summary["drying_end_s"],
                                                      at_S["drying_end_s"]),
        "S_renewal_bed_mean_walls_drying_end_rel_error_vs_dem": relative_error(
            at_S["drying_end_s"], out["drying_end_s"]["dem"]),
        "note": "bed_mean_walls: every size class given the whole bed's wall episodes, gaps "
                "and exposure (each bead its own mass): what the ends would be if the sizes "
                "did not differ in their wall contact; bed_wall_fraction: each class its own "
                "contact radii and episodes but the bed's wall-contact fraction: the "
                "segregation of wall contact alone removed"}
    out["scene_text"] = scene_text(case)
    return out


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("--case", choices=[*CASES, "both"], default="both")
    ap.add_argument("--S", type=float, default=1e4)
    ap.add_argument("--seeds", type=int, default=3)
    ap.add_argument("--revolutions", type=float, default=CALIBRATION_REVOLUTIONS,
                    help="calibration run (validate's default; fewer for a quick try)")
    ap.add_argument("--out", default=str(ROOT / "benchmarks" / "results" / "validate_sizes.json"))
    ap.add_argument("--store", default=None, metavar="DIR",
                    help="keep the calibrations and DEM runs there and reuse them (the reduced "
                         "runs are redone)")
    a = ap.parse_args()
    p = Path(a.out)
    done = json.loads(p.read_text()) if p.exists() else {}
    cases = list(CASES) if a.case == "both" else [a.case]
    with tempfile.TemporaryDirectory() as tmp:
        for case in cases:
            done[case] = run_case(case, a.S, a.seeds, Path(tmp), a.revolutions,
                                  None if a.store is None else Path(a.store))
            p.write_text(json_text(bench_record.stamp(done), indent=1) + "\n")
            print(json.dumps({k: done[case][k] for k in (
                "drying_end_s", "primary_drying_end_s", "drying_end_rel_error",
                "primary_drying_end_rel_error", "max_abs_dX_mean", "max_abs_dT_mean_K",
                "max_abs_dX_min", "max_abs_dX_max", "acceptance", "size_classes",
                "segregation_index", "dem_wall_time_s", "renewal", "segregation_effect")},
                indent=1, default=str))


if __name__ == "__main__":
    main()
