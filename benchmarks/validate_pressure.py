"""Does the reduced model match full thermal DEM when the pressure changes during the run?

    .venv/bin/python benchmarks/validate_pressure.py [--S 100] [--seeds 3] [--cases gasrad,vapour]

`coupling.studies.validate.validate` (what `lyodrum validate` runs) on `scenes/validate_small.toml`
with the gas gap and radiation on, the wall at 20 degC and a [[process.recipe]] whose pressure
falls from 0.5 to 0.1 mbar in the first half hour, is held there, and rises to 0.3 mbar from 1 to
1.25 h (`RECIPE`; `process.sublimation_temperature = "auto"`, so T_sub, the desorption isobar,
the gas gap and vapour transport follow it, docs/model.md §10), at thermal time scaling ``--S``
with ``--seeds`` DEM seeds, the reduced model replaying the recorded contacts. Cases: `gasrad`
(heat-limited) and `vapour` (+ `effects.vapour_transport`, 1 um pores). Beside each, the reduced
model at 0.5 mbar held (same S, same mode) shows what the recipe changes. Writes
`results/validate_pressure.json`. ~9 min per case on the 2-core machine (3 DEM seeds).
"""
from __future__ import annotations

import argparse
import json
import shutil
import tempfile
import time
from pathlib import Path

import bench_record  # noqa: E402  (a sibling: scripts run as benchmarks/X.py)

from coupling.commands.validate import verdict
from coupling.estimate.reduced_run import run_reduced
from coupling.scene.load import load
from coupling.statistics.file import read_statistics
from coupling.studies.validate import validate

ROOT = Path(__file__).resolve().parents[1]
SCENE = ROOT / "scenes" / "validate_small.toml"
STATS = ROOT / "scenes" / "validate_small.stats.json"
RECIPE = (("0 h", "0.5 mbar"), ("0.5 h", "0.1 mbar"), ("1 h", "0.1 mbar"), ("1.25 h", "0.3 mbar"))
SETS = ["effects.gas_conduction=true", "effects.radiation=true",
        'process.sublimation_temperature="auto"']
CASES = {"gasrad": [], "vapour": ["effects.vapour_transport=true", "material.pore_diameter=1 um"]}
KEYS = ("drying_end_s", "primary_drying_end_s", "drying_end_rel_error",
        "primary_drying_end_rel_error", "max_abs_dX_mean", "max_abs_dT_mean_K", "max_abs_dX_min",
        "max_abs_dX_max", "drying_end_dem_rel_se", "primary_drying_end_dem_rel_se", "max_icy_C",
        "max_icy_abs_error_K", "dem_energy_closure", "dem_wall_time_s", "reduced_wall_time_s")


def recipe_scene(folder: Path) -> Path:
    """validate_small without its constant wall and pressure, with `RECIPE` at 20 degC."""
    keep = [ln for ln in SCENE.read_text().splitlines()
            if not ln.startswith(("wall_temperature =", "pressure =", "sublimation_temperature ="))]
    rows = "".join(f'\n[[process.recipe]]\ntime = "{t}"\nwall_temperature = "20 degC"\n'
                   f'pressure = "{p}"\n' for t, p in RECIPE)
    f = folder / "validate_small_pressure.toml"
    f.write_text("\n".join(keep) + "\n" + rows)
    shutil.copy(STATS, folder / STATS.name)
    return f


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--S", type=float, default=100.0)
    ap.add_argument("--seeds", type=int, default=3)
    ap.add_argument("--cases", default=",".join(CASES))
    a = ap.parse_args()
    stats = read_statistics(STATS)
    rows = []
    with tempfile.TemporaryDirectory() as tmp:
        path = recipe_scene(Path(tmp))
        for case in a.cases.split(","):
            scene = load(path, [*SETS, *CASES[case]])
            held = load(SCENE, [*SETS, *CASES[case], "drum.wall_temperature=20 degC",
                                "process.pressure=0.5 mbar"])
            t0 = time.perf_counter()
            out = validate(scene, S=a.S, stats=stats, n_seeds=a.seeds, log=lambda m: None,
                           mode="replay")
            const = run_reduced(held, S=a.S, stats=stats, force_mode="replay").summary
            row = {"case": case, **{k: out[k] for k in KEYS}, "acceptance": verdict(out),
                   "held_0.5mbar_reduced_drying_end_s": const["drying_end_s"],
                   "held_0.5mbar_reduced_primary_drying_end_s": const["primary_drying_end_s"],
                   "wall_time_s": time.perf_counter() - t0}
            print(json.dumps(row, default=float), flush=True)
            rows.append(row)
    bench_record.write("validate_pressure", {"rows": rows, "S": a.S, "seeds": a.seeds,
                                             "scene": str(SCENE.relative_to(ROOT)),
                                             "recipe": RECIPE, "sets": SETS})


if __name__ == "__main__":
    main()
