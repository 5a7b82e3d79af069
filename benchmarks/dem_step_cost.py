"""What does a DEM step cost today against an earlier commit, mechanics alone and with the paper's heat?

    NUMBA_NUM_THREADS=1 .venv/bin/python benchmarks/dem_step_cost.py [--before REV]
        [--duration "3 s"] [--repeats 5]

Runs `lyodrum dem scenes/paper_drum.toml` (500 beads, S = 1) in this tree and in a checkout of
`--before` (a `git worktree` in a temporary folder, imported with PYTHONPATH pointing at it, the
same venv), alternating the two trees and the order between repeats, for two variants: the bare
mechanics (every thermal effect off) and the paper's effects (wall and bead conduction, drying).
The figure is each run's own `particle_steps_per_s` (compiled steps only: no compilation, no
set-up, the first chunk not counted); the cost per step is its inverse per bead. The first run of
each tree and variant fills numba's cache and the bed cache and is not counted. Both trees must
agree on the run's physics (`same_outputs`: steps, coordination number, wall contact fraction,
repose angle and, with heat, the wall heat, the mean temperature and water content at the end
 and the energy closure). Writes
`benchmarks/results/dem_step_cost.json`. ~10 min at the defaults on an idle machine.
"""
from __future__ import annotations

import argparse
import json
import os
import statistics
import subprocess
import sys
import tempfile
from pathlib import Path

from bench_record import write

ROOT = Path(__file__).resolve().parents[1]
BEFORE = "674eb5c"  # the last commit before the restructuring and the kernel merge
MECHANICS = ["effects.wall_conduction=false", "effects.bead_conduction=false",
             "effects.drying=false"]
VARIANTS = {"mechanics": MECHANICS, "paper": []}
#: summary keys both trees must agree on (the physics of the run)
COMPARED = ("steps", "coordination_number", "wall_contact_fraction", "angle_of_repose_deg")


def run(tree: Path, sets: list[str], duration: str, out: Path) -> dict:
    cmd = [sys.executable, "-m", "cli", "dem", str(tree / "scenes/paper_drum.toml"),
           "--out", str(out), "--duration", duration, "--json"]
    for s in sets:
        cmd += ["--set", s]
    env = {**os.environ, "PYTHONPATH": str(tree)}
    p = subprocess.run(cmd, cwd=tree, env=env, capture_output=True, text=True)
    if p.returncode != 0:
        raise SystemExit(f"{tree}: lyodrum dem failed:\n{p.stderr[-2000:]}")
    return json.loads(p.stdout.strip().splitlines()[-1])


def physics(summary: dict) -> dict:
    out = {k: summary.get(k) for k in COMPARED}
    for k in ("wall_heat_J", "T_mean_end_C", "X_mean_end", "energy_closure"):
        if k in summary:
            out[k] = summary[k]
    return out


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--before", default=BEFORE)
    ap.add_argument("--duration", default="3 s")
    ap.add_argument("--repeats", type=int, default=5)
    ap.add_argument("--json", default=None, help="result file (default results/dem_step_cost.json)")
    args = ap.parse_args()
    figures = {"before": args.before, "duration": args.duration, "repeats": args.repeats,
               "variants": {}}
    with tempfile.TemporaryDirectory() as tmp:
        before = Path(tmp) / "before"
        subprocess.run(["git", "worktree", "add", "--detach", str(before), args.before],
                       cwd=ROOT, check=True, capture_output=True)
        try:
            trees = {"before": before, "after": ROOT}
            for variant, sets in VARIANTS.items():
                rates = {k: [] for k in trees}
                seen = {}
                for key, tree in trees.items():  # warm-up: compile, fill the bed cache
                    seen[key] = physics(run(tree, sets, args.duration, Path(tmp) / f"w{key}"))
                for r in range(args.repeats):
                    order = list(trees.items()) if r % 2 == 0 else list(trees.items())[::-1]
                    for key, tree in order:
                        s = run(tree, sets, args.duration, Path(tmp) / f"{key}{r}")
                        rates[key].append(s["particle_steps_per_s"])
                        print(variant, key, r, f"{s['particle_steps_per_s']:.4g}", flush=True)
                med = {k: statistics.median(v) for k, v in rates.items()}
                figures["variants"][variant] = {
                    "sets": sets,
                    "particle_steps_per_s_median": med,
                    "particle_steps_per_s_runs": rates,
                    "ns_per_bead_step_median": {k: 1e9 / v for k, v in med.items()},
                    "cost_ratio_after_over_before": med["before"] / med["after"],
                    "same_outputs": seen["before"] == seen["after"],
                    "outputs": seen}
                print(variant, json.dumps(figures["variants"][variant]), flush=True)
        finally:
            subprocess.run(["git", "worktree", "remove", "--force", str(before)], cwd=ROOT,
                           capture_output=True)
    write("dem_step_cost", figures, args.json)


if __name__ == "__main__":
    main()
