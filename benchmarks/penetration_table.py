"""What does the penetration model give with each heat path? Drying end and primary drying end of a scene with
contact only, + gas gap, + radiation, + both (and optional sensitivity rows), beside the paper's
~2500 s. A few seconds of CPU.

    .venv/bin/python benchmarks/penetration_table.py [SCENE] [--sensitivity] [--json F]
"""
from __future__ import annotations

import argparse
from pathlib import Path

import bench_record  # noqa: E402  (a sibling: scripts run as benchmarks/X.py)

ROOT = Path(__file__).resolve().parents[1]

from coupling.estimate.penetration_run import run_penetration  # noqa: E402
from coupling.scene.load import load  # noqa: E402

PAPER_S = 2500.0  # "all beads reached nearly the same water content after 2500 s"
CASES = (("contact only", []),
         ("+ gas gap", ["effects.gas_conduction=true"]),
         ("+ radiation", ["effects.radiation=true"]),
         ("+ gas gap + radiation", ["effects.gas_conduction=true", "effects.radiation=true"]))
SENSITIVITY = (
    ("both, T_sub from 50 Pa (IAPWS)", ["process.sublimation_temperature=auto"]),
    ("both, accommodation 0.9", ["process.gas.accommodation=0.9"]),
    ("both, accommodation 0.5", ["process.gas.accommodation=0.5"]),
    ("both, polished steel wall eps 0.2", ["drum.emissivity=0.2"]),
    ("both, roughness 20 um", ["process.gas.roughness=20 um"]),
)


def row(scene, label, sets):
    s = run_penetration(load(scene, sets)).summary
    pc = s["penetration"]["plateau_coefficients"]
    return {"case": label, "set": sets, "drying_end_s": s["drying_end_s"],
            "primary_drying_end_s": s["primary_drying_end_s"],
            "ratio_to_paper": None if s["drying_end_s"] is None else s["drying_end_s"] / PAPER_S,
            "alpha_WP": pc["alpha_WP"], "alpha": pc["alpha"], "Q_free_W": pc["Q_free"],
            "contact_time_s": s["penetration"]["contact_time_s"]}


def main(argv=None) -> int:
    ap = argparse.ArgumentParser()
    ap.add_argument("scene", nargs="?", default=str(ROOT / "scenes" / "paper_drum.toml"))
    ap.add_argument("--sensitivity", action="store_true")
    ap.add_argument("--json")
    a = ap.parse_args(argv)
    rows = [row(a.scene, k, v) for k, v in CASES]
    if a.sensitivity:
        both = CASES[-1][1]
        rows += [row(a.scene, k, both + v) for k, v in SENSITIVITY]
    print(f"{'case':<36} {'drying end':>22} {'primary end':>22} {'x paper':>8} {'a_WP':>6} {'a':>6}")
    for r in rows:
        d, p = r["drying_end_s"], r["primary_drying_end_s"]
        fmt = lambda t: "-" if t is None else f"{t:10.0f} s ({t / 3600:6.2f} h)"  # noqa: E731
        ratio = "-" if r["ratio_to_paper"] is None else f"{r['ratio_to_paper']:.1f}"
        print(f"{r['case']:<36} {fmt(d):>22} {fmt(p):>22} {ratio:>8} {r['alpha_WP']:6.2f} {r['alpha']:6.2f}")
    print(f"paper: ~{PAPER_S:.0f} s")
    bench_record.write("penetration_table", rows, a.json)
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
