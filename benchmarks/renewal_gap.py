"""Why do the renewal modes miss a thermally scaled batch that the replay matches?

    .venv/bin/python benchmarks/renewal_gap.py [--S 300,100,30] [--replicates 4]

The reduced model alone, on the paper scene with the gas gap (0.5 mbar, `effects.gas_conduction`)
and the shipped statistics: at each S the drying and primary drying ends in the replay (the
recorded contact network, which matches full thermal DEM within 1.6 % at S = 300-30,
docs/validation.md §5) and in the renewal modes (each bead walks a random recorded bead's wall
and gas-gap series from a random frame, switching to another at the window's end; bead-bead
exchange between random partners), for four variants that take away one difference at a time:

- `as shipped`;
- `start at frame 0`: every renewal bead starts its recorded bead's series at the window's
  start, each recorded bead played once per replicate, so that the walk's wall and gas-gap
  exposure equals the replay's for a whole window (the memory the window's end cuts is kept as
  long as the replay keeps it);
- `no bead-bead exchange`: bead-bead contact conduction off (`effects.bead_conduction = false`)
  and the near pairs' gas conductance zero in both modes, so that only the wall paths remain
  (the renewal's random partners then cannot matter);
- both.

The gap between the modes that a variant closes is the part of the renewal's miss its
difference explains. Writes `results/renewal_gap.json`. ~5 min on the 2-core machine.
"""
from __future__ import annotations

import argparse
import time
from pathlib import Path

import bench_record  # noqa: E402  (a sibling: scripts run as benchmarks/X.py)

import numpy as np

import reduced.ensemble as ensemble
from coupling.estimate.reduced_run import run_reduced
from coupling.scene.load import load
from coupling.statistics.file import read_statistics
from coupling.studies.validate import with_scaling

ROOT = Path(__file__).resolve().parents[1]
PAPER = ROOT / "scenes" / "paper_drum.toml"
STATS = ROOT / "scenes" / "paper_drum.stats.json"
VARIANTS = {"as shipped": (False, False), "start at frame 0": (True, False),
            "no bead-bead exchange": (False, True), "both": (True, True)}


def patched_path_arrays(original, start_at_zero: bool, no_pairs: bool):
    """`reduced.ensemble._path_arrays` with the variant's changes to what it returns (a study's
    switch, not a model option: each takes away one difference between the modes)."""
    def path_arrays(env, R, M, seed, dt, replay):
        renewal, replayed = original(env, R, M, seed, dt, replay)
        if renewal is not None and env.paths is not None:
            if start_at_zero:
                rng = np.random.default_rng(np.random.SeedSequence([seed, 12]))
                n = env.network.n_beads
                roles = np.stack([rng.permutation(np.arange(M) % n) for _ in range(R)])
                renewal = renewal._replace(srole=roles.astype(np.int64), spos=np.zeros((R, M)))
            if no_pairs:
                renewal = renewal._replace(g_gas_samples=renewal.g_gas_samples * 0.0)
        if replayed is not None and no_pairs and env.paths is not None:
            paths, near, impacts = replayed
            replayed = (paths, near._replace(w=near.w * 0.0), impacts)
        return renewal, replayed
    return path_arrays


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--S", default="300,100,30")
    ap.add_argument("--replicates", type=int, default=4)
    a = ap.parse_args()
    stats = read_statistics(STATS)
    original = ensemble._path_arrays
    rows = []
    for name, (zero, no_pairs) in VARIANTS.items():
        ensemble._path_arrays = patched_path_arrays(original, zero, no_pairs)
        sets = ["effects.gas_conduction=true", f"reduced.replicates={a.replicates}"]
        scene = load(PAPER, sets + (["effects.bead_conduction=false"] if no_pairs else []))
        for S in (float(s) for s in a.S.split(",")):
            row = {"variant": name, "S": S}
            for mode in ("replay", "renewal"):
                t = time.perf_counter()
                r = run_reduced(with_scaling(scene, S), S=S, stats=stats,
                                every=scene.process.duration / 1000.0, force_mode=mode)
                row[mode] = {"drying_end_s": r.summary["drying_end_s"],
                             "primary_drying_end_s": r.summary["primary_drying_end_s"],
                             "wall_s": time.perf_counter() - t}
            for key in ("drying_end_s", "primary_drying_end_s"):
                row[f"renewal_vs_replay_{key}"] = row["renewal"][key] / row["replay"][key] - 1.0
            rows.append(row)
            print(f"{name:24s} S = {S:5g}: renewal against replay "
                  f"{100 * row['renewal_vs_replay_drying_end_s']:+.1f} % drying, "
                  f"{100 * row['renewal_vs_replay_primary_drying_end_s']:+.1f} % primary",
                  flush=True)
    ensemble._path_arrays = original
    bench_record.write("renewal_gap", {"scene": "paper_drum.toml + gas gap (0.5 mbar)",
                                       "replicates": a.replicates, "rows": rows})


if __name__ == "__main__":
    main()
