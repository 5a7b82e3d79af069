"""Flow statistics of the paper drum, lyodrum DEM side by side with the LIGGGHTS anchor.

Same protocol as the anchor (the LIGGGHTS 3.8 reference case's README, section 2): E = 25 MPa (the scene's
stiffness scaling 1e-3), fill + settle at rest, 2 revolutions of warm-up, statistics over the
3rd revolution (t = 20-30 s), contacts sampled every 0.02 s. Two seeds for the run-to-run
scatter. Each run is `lyodrum dem scenes/paper_drum.toml --duration 30s --set beads.seed=N`.

    python benchmarks/dem_flow_statistics.py [--seeds 1 2] [--out benchmarks/out/flow]

~3-6 min per seed on one free core. Prints a Markdown table (the one in benchmarks/README.md).
"""
from __future__ import annotations

import argparse
import json
import subprocess
import sys
import time
from pathlib import Path

import bench_record  # noqa: E402  (a sibling: scripts run as benchmarks/X.py)

ROOT = Path(__file__).resolve().parents[1]

# LIGGGHTS 3.8.0, case A (as specified), the reference case's README, section 2.
# angle_of_repose_deg is the anchor's column-top fit with its rising wall at low x; the same
# LIGGGHTS frames read 22.3 deg with the rising wall at high x, as lyodrum's observer has it,
# and 23.2 deg with centred columns (benchmarks/README.md, "Why did the repose angle read lower than LIGGGHTS'?").
ANCHOR = {
    "angle_of_repose_deg": 24.8, "angle_of_repose_centroid_deg": 28.6, "coordination_number": 2.95, "wall_contact_fraction": 0.260,
    "cap_contact_fraction": 0.106, "mean_speed_m_per_s": 0.027,
    "wall_force_N.mean": 3.02e-3, "wall_force_N.p10": 0.40e-3, "wall_force_N.p50": 2.09e-3,
    "wall_force_N.p90": 6.84e-3,
    "pair_force_N.mean": 2.85e-3, "pair_force_N.p10": 0.31e-3, "pair_force_N.p50": 1.87e-3,
    "pair_force_N.p90": 6.54e-3,
    "cap_force_N.mean": 4.40e-3, "cap_force_N.p50": 2.61e-3, "cap_force_N.p90": 10.9e-3,
    "wall_contact_angle_deg.p5": -16, "wall_contact_angle_deg.p50": 27,
    "wall_contact_angle_deg.p95": 77, "wall_contact_angle_deg.max": 92,
    "wall_contact_angle_deg.share_above_60": 0.165,
    "beads_high_on_rising_wall.mean": 47,
    "wall_episodes_s.raw.mean": 0.136, "wall_episodes_s.raw.p50": 0.04,
    "wall_episodes_s.raw.p90": 0.36,
    "wall_gaps_s.raw.mean": 0.084, "wall_gaps_s.raw.p50": 0.02, "wall_gaps_s.raw.p90": 0.08,
    "wall_episodes_s.bridged_0.1_s.mean": 1.42, "wall_episodes_s.bridged_0.1_s.p50": 0.42,
    "wall_episodes_s.bridged_0.1_s.p90": 4.86,
    "wall_gaps_s.bridged_0.1_s.mean": 0.77, "wall_gaps_s.bridged_0.1_s.p50": 0.16,
    "wall_gaps_s.bridged_0.1_s.p90": 2.73,
}


def get(d, dotted):
    """d["a"]["b"] for "a.b"; the key "bridged_0.1_s" keeps its dot."""
    protected = dotted.replace("bridged_0.1_s", "bridged_0\0" + "1_s")
    for part in protected.split("."):
        d = d.get(part.replace("\0", ".")) if isinstance(d, dict) else None
    return d


def main() -> int:
    ap = argparse.ArgumentParser()
    ap.add_argument("--seeds", type=int, nargs="+", default=[1, 2])
    ap.add_argument("--out", default=str(ROOT / "benchmarks" / "out" / "flow"))
    ap.add_argument("--duration", default="30s")
    a = ap.parse_args()
    runs = []
    for seed in a.seeds:
        out = Path(a.out) / f"seed{seed}"
        t = time.perf_counter()
        cmd = [sys.executable, "-m", "cli", "dem", str(ROOT / "scenes" / "paper_drum.toml"),
               "--out", str(out), "--duration", a.duration, "--set", f"beads.seed={seed}", "--json"]
        r = subprocess.run(cmd, capture_output=True, text=True)
        if r.returncode != 0:
            print(r.stderr, file=sys.stderr)
            return 1
        s = json.loads(r.stdout)
        s["_wall"] = time.perf_counter() - t
        runs.append(s)
    print("| quantity | LIGGGHTS A | " + " | ".join(f"lyodrum seed {s}" for s in a.seeds) + " |")
    print("|---|---|" + "---|" * len(a.seeds))
    for k, ref in ANCHOR.items():
        vals = [get(s, k) for s in runs]
        scale = 1e3 if k.endswith(("_N.mean", "_N.p10", "_N.p50", "_N.p90")) else 1.0
        unit = " (mN)" if scale == 1e3 else ""
        fmt = lambda v: "n/a" if v is None else f"{v * scale:.3g}"  # noqa: E731
        print(f"| {k}{unit} | {fmt(ref)} | " + " | ".join(fmt(v) for v in vals) + " |")
    bench_record.write("dem_flow_statistics", {
        "liggghts_anchor": ANCHOR,
        "lyodrum": {f"seed {seed}": {k: get(s, k) for k in ANCHOR} for s, seed in zip(runs, a.seeds)},
        "runs": runs})
    for s, seed in zip(runs, a.seeds):
        se = s.get("sampling_errors", {})
        print(f"\nseed {seed}: {s['steps']} steps of {s['time_step_s']:.4g} s, "
              f"{s['particle_steps_per_s']:.3g} particle-steps/s, wall {s['_wall']:.0f} s; "
              f"window {s['statistics_window']['start_s']:.1f}-{s['statistics_window']['end_s']:.1f} s; "
              "batch-means SE: " + ", ".join(f"{k} {v:.3g}" for k, v in se.items()))
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
