"""Does the reduced model match full thermal DEM with vapour transport, product temperature
included?

    .venv/bin/python benchmarks/validate_vapour.py [--pores 1,10] [--S 100] [--seeds 3]

`coupling.studies.validate.validate` (what `lyodrum validate` runs) on `scenes/validate_small.toml`
at 0.5 mbar with the gas gap, radiation and `effects.vapour_transport` on
(``process.sublimation_temperature = "auto"``), its shipped statistics, at thermal time scaling
``--S`` with ``--seeds`` DEM seeds, the reduced model replaying the recorded contacts, for each
``material.pore_diameter`` of ``--pores`` (um): the drying and primary ends, the mean curves, the
envelopes and the hottest icy bead of a batch (`max_icy_C`), with the acceptance of
`lyodrum validate` (docs/outputs.md §5; the hottest icy bead within 2 K). Writes
`results/validate_vapour.json`. ~5 min per pore size on the 2-core machine (3 DEM seeds).
"""
from __future__ import annotations

import argparse
import json
import time
from pathlib import Path

import bench_record  # noqa: E402  (a sibling: scripts run as benchmarks/X.py)

from coupling.commands.validate import verdict
from coupling.scene.load import load
from coupling.statistics.file import read_statistics
from coupling.studies.validate import validate

ROOT = Path(__file__).resolve().parents[1]
SCENE = ROOT / "scenes" / "validate_small.toml"
SETS = ["effects.gas_conduction=true", "effects.radiation=true", "effects.vapour_transport=true",
        'process.sublimation_temperature="auto"']
KEYS = ("drying_end_s", "primary_drying_end_s", "drying_end_rel_error",
        "primary_drying_end_rel_error", "max_abs_dX_mean", "max_abs_dT_mean_K", "max_abs_dX_min",
        "max_abs_dX_max", "drying_end_dem_rel_se", "primary_drying_end_dem_rel_se", "max_icy_C",
        "max_icy_abs_error_K", "dem_energy_closure", "dem_wall_time_s", "reduced_wall_time_s")


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--pores", default="1,10", help="pore diameters [um], comma list")
    ap.add_argument("--S", type=float, default=100.0)
    ap.add_argument("--seeds", type=int, default=3)
    a = ap.parse_args()
    stats = read_statistics(ROOT / "scenes" / "validate_small.stats.json")
    rows = []
    for d in a.pores.split(","):
        scene = load(SCENE, [*SETS, f"material.pore_diameter={d} um"])
        t0 = time.perf_counter()
        out = validate(scene, S=a.S, stats=stats, n_seeds=a.seeds, log=lambda m: None,
                       mode="replay")
        row = {"pore_diameter_um": float(d), **{k: out[k] for k in KEYS},
               "acceptance": verdict(out), "wall_time_s": time.perf_counter() - t0}
        print(json.dumps(row, default=float), flush=True)
        rows.append(row)
    bench_record.write("validate_vapour", {"rows": rows, "S": a.S, "seeds": a.seeds,
                                           "scene": str(SCENE.relative_to(ROOT)), "sets": SETS})


if __name__ == "__main__":
    main()
