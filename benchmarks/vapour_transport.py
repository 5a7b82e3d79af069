"""How much does vapour transport through the dried shell slow the paper scene at 0.5 mbar with
the gas gap and radiation, and how hot do its icy beads get, by pore diameter?

    .venv/bin/python benchmarks/vapour_transport.py [--pores 0.5,1,2,5,10] [--replicates 8]

The paper scene (`scenes/paper_drum.toml`, its shipped statistics) with
``effects.gas_conduction``, ``effects.radiation`` on and ``process.sublimation_temperature =
"auto"`` (50 Pa: -27.33 degC), estimated by the reduced model at S = 1: first heat-limited (the
paper's law), then with ``effects.vapour_transport`` for each ``material.pore_diameter`` (um;
tortuosity 2, porosity 0.34). Per case: the drying end and the primary end with their 95 % CIs,
the hottest icy bead of the run (``product_temperature``), the median bead's peak, the beads of a
batch above 0 degC while icy, the peak vapour flow, and the wall time. Writes
`results/vapour_transport.json`; docs/findings.md quotes it.
"""
from __future__ import annotations

import argparse
import json
import time
from dataclasses import replace
from pathlib import Path

import bench_record  # noqa: E402  (a sibling: scripts run as benchmarks/X.py)

from coupling.estimate.reduced_run import run_reduced
from coupling.scene.load import load

ROOT = Path(__file__).resolve().parents[1]
SCENE = ROOT / "scenes" / "paper_drum.toml"
BASE = ["effects.gas_conduction=true", "effects.radiation=true",
        'process.sublimation_temperature="auto"']


def case(label: str, sets: list[str], replicates: int) -> dict:
    sc = load(SCENE, [*BASE, *sets])
    sc = replace(sc, reduced=replace(sc.reduced, replicates=replicates))
    t0 = time.perf_counter()
    s = run_reduced(sc).summary
    pt, pq = s["product_temperature"], s["process_quantities"]
    row = {"case": label, "drying_end_h": s["drying_end_s"] / 3600,
           "drying_end_ci_h": [v / 3600 for v in s["drying_end_ci_s"]],
           "primary_end_h": s["primary_drying_end_s"] / 3600,
           "primary_end_ci_h": [v / 3600 for v in s["primary_drying_end_ci_s"]],
           "max_icy_C": pt["max_icy_C"], "max_icy_C_p50": pt.get("max_icy_C_p50"),
           "beads_over_0C": pt["beads_over_limit"],
           "vapour_flow_peak_kg_per_h": pq["vapour_flow_peak_kg_per_h"],
           "energy_closure": s["energy_closure"], "wall_time_s": time.perf_counter() - t0}
    print(json.dumps(row), flush=True)
    return row


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--pores", default="0.5,1,2,5,10", help="pore diameters [um], comma list")
    ap.add_argument("--replicates", type=int, default=8)
    a = ap.parse_args()
    rows = [case("heat-limited (paper law)", [], a.replicates)]
    for d in (float(v) for v in a.pores.split(",")):
        rows.append(case(f"vapour transport, d_pore = {d:g} um",
                         ["effects.vapour_transport=true", f"material.pore_diameter={d:g} um"],
                         a.replicates))
    bench_record.write("vapour_transport", {"rows": rows, "scene": str(SCENE.relative_to(ROOT)),
                                            "sets": BASE, "replicates": a.replicates})


if __name__ == "__main__":
    main()
