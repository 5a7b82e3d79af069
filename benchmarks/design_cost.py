"""What does `lyodrum design` cost on the paper scene's gas + radiation variant with vapour
transport, and what design space does it show?

    .venv/bin/python benchmarks/design_cost.py [--pores 1e-6] [--out DIR]

Runs ``lyodrum design scenes/paper_drum.toml`` with the gas gap, radiation and vapour transport
on (``material.pore_diameter`` = ``--pores``, ``material.collapse_temperature = -5 degC``) over a
4 x 3 grid, wall temperature 0, 10, 20, 30 degC x pressure 0.1, 0.2, 0.5 mbar, on the command's
default local cluster of 2 workers, from scratch (no earlier table), and records the wall time,
the points per minute and the design table's fastest feasible point; then the same command with
``--optimise`` (the grid's points kept from the first run, so its wall time is the optimiser's:
~12 reduced-model estimates at 4 replicates) with the recipe against the best constant wall. The
table, the plot and the recipe scene go to ``--out`` (default `benchmarks/results/design/`). The
acceptance of issue 16 asks for each under 10 minutes on the 2-core machine.
"""
from __future__ import annotations

import argparse
import json
import os
import subprocess
import sys
import time
from pathlib import Path

import bench_record  # noqa: E402  (a sibling: scripts run as benchmarks/X.py)

ROOT = Path(__file__).resolve().parents[1]
SCENE = ROOT / "scenes" / "paper_drum.toml"
SETS = ["effects.gas_conduction=true", "effects.radiation=true", "effects.vapour_transport=true",
        "material.collapse_temperature=-5 degC"]
# 1 mbar is left out: there the bead's thermal step is short against the contact cycles and the
# estimate replays the recorded contacts frame by frame (~8 min a point here; at the shipped
# 400 h cap the size guard refuses it), which no 10-minute design fits
GRID = ["--wall-temperature", "0,10,20,30", "degC", "--pressure", "0.1,0.2,0.5", "mbar"]


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--pores", type=float, default=1e-6, help="material.pore_diameter [m]")
    ap.add_argument("--out", default=str(ROOT / "benchmarks" / "results" / "design"))
    a = ap.parse_args()
    out = Path(a.out)
    out.mkdir(parents=True, exist_ok=True)
    tag = f"{a.pores * 1e6:g}um"
    table, plot = out / f"design_{tag}.csv", out / f"design_{tag}.png"
    table.unlink(missing_ok=True)
    sets = [*SETS, f"material.pore_diameter={a.pores * 1e6:g} um"]
    cmd = [sys.executable, "-m", "cli", "design", str(SCENE.relative_to(ROOT)),
           *[x for s in sets for x in ("--set", s)], *GRID, "--out", str(table),
           "--plot", str(plot), "--json"]
    load0 = os.getloadavg()
    t0 = time.perf_counter()
    r = subprocess.run(cmd, capture_output=True, text=True, cwd=ROOT)
    wall = time.perf_counter() - t0
    if r.returncode != 0:
        sys.exit(f"design failed: {r.stderr[-2000:]}")
    summary = json.loads(r.stdout)
    t1 = time.perf_counter()
    r2 = subprocess.run([*cmd, "--optimise", "--recipe-out", str(out / f"design_{tag}.recipe.toml")],
                        capture_output=True, text=True, cwd=ROOT)
    wall_opt = time.perf_counter() - t1
    if r2.returncode != 0:
        sys.exit(f"design --optimise failed: {r2.stderr[-2000:]}")
    opt = json.loads(r2.stdout)["optimised"]
    opt["recipe_scene"] = str(Path(opt["recipe_scene"]).resolve().relative_to(ROOT))
    # the table's messages and scene column name the checkout: keep the files free of it
    for f in (table, out / f"design_{tag}.recipe.toml"):
        f.write_text(f.read_text(encoding="utf-8").replace(str(ROOT) + "/", ""), encoding="utf-8")
    figures = {"wall_time_s": wall, "optimise_wall_time_s": wall_opt, "optimised": opt,
               "points": summary["points"],
               "points_per_min": 60.0 * summary["points"] / wall,
               "feasible": summary["feasible"], "fastest_feasible": summary["fastest_feasible"],
               "pore_diameter_m": a.pores, "load_before": load0, "load_after": os.getloadavg(),
               "table": str(table.relative_to(ROOT)), "plot": str(plot.relative_to(ROOT))}
    print(json.dumps(figures, indent=1, default=float))
    bench_record.write(f"design_cost_{tag}", figures)


if __name__ == "__main__":
    main()
