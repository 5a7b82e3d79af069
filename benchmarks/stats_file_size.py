"""How big is a contact statistics file, and what does a calibration hold in memory, by bed size?

    .venv/bin/python benchmarks/stats_file_size.py [--runs 500:3,2000:3,5000:3,2000:6]
    .venv/bin/python benchmarks/stats_file_size.py --compare
    .venv/bin/python benchmarks/stats_file_size.py --refit results/stats_file_size.json

1. The shipped paper file (`scenes/paper_drum.stats.json`), part by part (the network, each
   long list), beside the same file in version 1 (`git show OLD_COMMIT:...`, when the history
   is there).
2. `lyodrum calibrate` of the paper bed scaled along the axis (`drum.length` = 40 mm x N / 500,
   so the cross-section, the fill and the flow per unit length are the paper's) for each
   `N:SECONDS` of `--runs` (simulated seconds, with `--allow-short`), one numba thread, under
   `/usr/bin/time -v`: the file's size and parts and the peak resident memory. Both are fitted
   as `a + b * beads + c * bead-frames` (the file by the window's frames, the memory by the
   frames sampled, warm-up included) and projected to 50,000 beads over the default
   calibration length (9 drum revolutions: 90 s at 6 rpm, 4500 frames at 0.02 s, taken as
   the window too: an upper bound), with the bead-frames such a bed may sample within 4 GiB.
Writes `results/stats_file_size.json`. ~25 min on the 2-core machine (the 5,000-bead runs
most of it).

`--compare`: are the results the same on the rewritten paper file? `lyodrum estimate` of the
paper scene (its own effects; and with the gas gap, radiation and collisional conduction on),
and `benchmarks/revalidate_reduced.py` of each stored `validate_paper*.json` (the reduced side
against the same DEM runs, its heat paths as those runs had them), once on the version-1 file
of `OLD_COMMIT` and once on today's. Writes `results/stats_file_size_compare.json` (~10 min).
"""
from __future__ import annotations

import argparse
import json
import os
import re
import subprocess
import sys
import tempfile
from pathlib import Path

import bench_record  # noqa: E402  (a sibling: scripts run as benchmarks/X.py)

import numpy as np

from coupling.statistics.window_length import DEFAULT_RUN_REVOLUTIONS

ROOT = Path(__file__).resolve().parents[1]
PAPER = ROOT / "scenes" / "paper_drum.toml"
STATS = ROOT / "scenes" / "paper_drum.stats.json"
#: the last commit whose paper file is version 1 (before the packing of issue 19 item 5)
OLD_COMMIT = "bafe251"
#: the projection: 50,000 beads over the default calibration of the paper's drum (6 rpm:
#: 10 s a revolution), the window taken as the whole run (an upper bound)
TARGET_BEADS = 50_000
TARGET_REVOLUTIONS = DEFAULT_RUN_REVOLUTIONS
TARGET_FRAMES = int(round(TARGET_REVOLUTIONS * 10.0 / 0.02))
LIMITS = {"file_MB": 200.0, "peak_rss_GiB": 4.0}
SAMPLING_S = 0.02  # the paper's sampling interval (coupling.statistics.calibrate)
LISTS = (("pairs", "lifetime_s"), ("pairs", "a_m"), ("wall", "episode_s"),
         ("wall", "episode_a_m"), ("wall", "gap_s"), ("caps", "episode_s"),
         ("caps", "episode_a_m"), ("caps", "gap_s"))


def parts(text: str) -> dict:
    """Bytes of the file and of its large parts (as JSON text, as the file holds them)."""
    obj = json.loads(text)
    out = {"file_bytes": len(text.encode()), "schema_version": obj["schema_version"],
           "network_bytes": len(json.dumps(obj.get("network"))),
           "network_encoding": (obj.get("network") or {}).get("encoding")}
    for sec, key in LISTS:
        if obj.get(sec) is not None:
            out[f"{sec}.{key}_bytes"] = len(json.dumps(obj[sec][key]))
    net = obj.get("network") or {}
    out["network_n_frames"] = net.get("n_frames")
    out["network_n_beads"] = net.get("n_beads")
    return out


def paper_files() -> dict:
    out = {"new": parts(STATS.read_text())}
    old = subprocess.run(["git", "show", f"{OLD_COMMIT}:scenes/paper_drum.stats.json"],
                         cwd=ROOT, capture_output=True, text=True)
    out["old"] = parts(old.stdout) if old.returncode == 0 else None
    out["old_commit"] = OLD_COMMIT
    return out


def _max_rss_kB(stderr: str) -> int:
    m = re.search(r"Maximum resident set size \(kbytes\): (\d+)", stderr)
    return int(m.group(1)) if m else -1


def calibrate(n: int, seconds: float, folder: Path) -> dict:
    out = folder / f"n{n}_{seconds:g}s.stats.json"
    duration = f"{seconds:g} s"
    length_mm = 40.0 * n / 500
    argv = ["/usr/bin/time", "-v", sys.executable, "-m", "cli", "calibrate", str(PAPER),
            "--set", f"beads.count={n}", "--set", f"drum.length={length_mm:g} mm",
            "--duration", duration, "--allow-short", "--out", str(out), "--json"]
    env = {**os.environ, "NUMBA_NUM_THREADS": "1",
           "LYODRUM_CACHE_DIR": str(folder / "cache")}  # not the user's cache
    p = subprocess.run(argv, cwd=ROOT, env=env, capture_output=True, text=True)
    if p.returncode != 0:
        raise SystemExit(f"calibrate of {n} beads failed:\n{p.stderr[-3000:]}")
    row = {"beads": n, "drum_length_mm": length_mm, "duration": duration,
           "peak_rss_bytes": 1024 * _max_rss_kB(p.stderr), **parts(out.read_text())}
    row["bead_frames"] = row["network_n_frames"] * n
    row["sampled_bead_frames"] = int(round(seconds / SAMPLING_S)) * n
    try:
        row["wall_time_s"] = json.loads(p.stdout).get("wall_time_s")
    except json.JSONDecodeError:
        row["wall_time_s"] = None
    return row


def fit(rows, key, frames, per_bead=True) -> dict:
    """Least squares `key = a + b * beads + c * frames` (`frames` the rows' bead-frames key; `b`
    dropped when the runs cannot tell it apart or `per_bead` is false), and the projection to
    the target bed."""
    n = np.array([r["beads"] for r in rows], float)
    x = np.array([r[frames] for r in rows], float)
    y = np.array([r[key] for r in rows], float)
    cols = [np.ones_like(n), n, x]
    if not per_bead or np.linalg.matrix_rank(np.column_stack(cols)) < 3:
        cols = [np.ones_like(n), x]
    coef = np.linalg.lstsq(np.column_stack(cols), y, rcond=None)[0]
    a, b, c = (coef[0], coef[1], coef[2]) if len(cols) == 3 else (coef[0], 0.0, coef[1])
    target = TARGET_BEADS * TARGET_FRAMES
    resid = y - np.column_stack(cols) @ coef
    return {"a": float(a), "b_per_bead": float(b), "c_per_bead_frame": float(c),
            "max_abs_residual": float(np.abs(resid).max()), "target_bead_frames": target,
            "projected": float(a + b * TARGET_BEADS + c * target)}


ESTIMATES = {"paper": [], "gas+radiation+collisional": [
    "effects.gas_conduction=true", "effects.radiation=true", "effects.collisional_conduction=true"]}
#: the stored validations and the heat paths their DEM runs had (the JSON does not keep them)
VALIDATIONS = {"validate_paper": [],
               "validate_paper_coll": ["effects.collisional_conduction=true"],
               "validate_paper_gas": ["effects.gas_conduction=true"],
               "validate_paper_rad": ["effects.radiation=true"],
               "validate_paper_gasrad": ["effects.gas_conduction=true", "effects.radiation=true"]}
VALIDATION_KEYS = ("drying_end_rel_error", "primary_drying_end_rel_error", "max_abs_dX_mean",
                   "max_abs_dT_mean_K", "max_abs_dX_min", "max_abs_dX_max")


def _sets(items):
    return [a for x in items for a in ("--set", x)]


def _rel(new, old):
    return None if old in (None, 0) or new is None else new / old - 1.0


def compare() -> dict:
    """The same estimates and revalidations on the version-1 and the version-2 paper file."""
    results = ROOT / "benchmarks" / "results"
    with tempfile.TemporaryDirectory() as d:
        d = Path(d)
        old = subprocess.run(["git", "show", f"{OLD_COMMIT}:scenes/paper_drum.stats.json"],
                             cwd=ROOT, capture_output=True, text=True, check=True).stdout
        files = {"old": d / "old.stats.json", "new": STATS}
        files["old"].write_text(old)
        out = {"old_commit": OLD_COMMIT, "estimates": {}, "validations": {}}
        for name, extra in ESTIMATES.items():
            got = {}
            for which, f in files.items():
                p = subprocess.run([sys.executable, "-m", "cli", "estimate", str(PAPER), "--json",
                                    *_sets([f"reduced.statistics={f}", *extra])],
                                   cwd=ROOT, capture_output=True, text=True, check=True)
                r = json.loads(p.stdout)
                got[which] = {k: r[k] for k in ("drying_end_s", "primary_drying_end_s",
                                                "drying_end_ci_s", "solver_mode")}
            got["rel_diff"] = {k: _rel(got["new"][k], got["old"][k])
                               for k in ("drying_end_s", "primary_drying_end_s")}
            out["estimates"][name] = got
        for name, extra in VALIDATIONS.items():
            got = {}
            for which, f in files.items():
                src = d / f"{name}_{which}.json"
                src.write_text((results / f"{name}.json").read_text())
                (d / f"{name}_{which}.dem.csv").write_text(
                    (results / f"{name}.dem.csv").read_text())
                subprocess.run([sys.executable, str(ROOT / "benchmarks" / "revalidate_reduced.py"),
                                str(src), *_sets([f"reduced.statistics={f}", *extra])],
                               cwd=ROOT, capture_output=True, text=True, check=True)
                r = json.loads(src.read_text())
                got[which] = {**{k: r[k] for k in VALIDATION_KEYS},
                              "drying_end_s": r["drying_end_s"]["reduced"],
                              "primary_drying_end_s": r["primary_drying_end_s"]["reduced"],
                              "thermal_time_scaling": r["thermal_time_scaling"],
                              "solver_mode": r["reduced_solver_mode"],
                              "acceptance": r["acceptance"]}
            got["diff"] = {k: got["new"][k] - got["old"][k] for k in VALIDATION_KEYS}
            got["rel_diff"] = {k: _rel(got["new"][k], got["old"][k])
                               for k in ("drying_end_s", "primary_drying_end_s")}
            got["same_verdicts"] = got["new"]["acceptance"] == got["old"]["acceptance"]
            out["validations"][name] = got
            print(name, json.dumps(got["rel_diff"]), got["same_verdicts"], file=sys.stderr)
    return out


def main():
    ap = argparse.ArgumentParser()
    # the longer runs hold more pair samples than one block of the per-pair reduction
    # (reduced.bead_blocks.MAX_BLOCK_SAMPLES), as every large bed does
    ap.add_argument("--runs", default="500:3,2000:3,2000:12,5000:6,5000:12",
                    help="BEADS:SIMULATED_SECONDS,...")
    ap.add_argument("--compare", action="store_true",
                    help="the estimates and revalidations on the old and the new paper file")
    ap.add_argument("--refit", metavar="F.json", help="refit the calibrations of a results file")
    a = ap.parse_args()
    if a.compare:
        bench_record.write("stats_file_size_compare", compare())
        return
    if a.refit:  # the projection again from a results file's calibrations (no new runs)
        old = json.loads(Path(a.refit).read_text())["figures"]
        old["projection"] = projection(old["calibrations"])
        bench_record.write("stats_file_size", old)
        return
    figures = {"paper": paper_files(), "calibrations": []}
    with tempfile.TemporaryDirectory() as d:
        for spec in a.runs.split(","):
            n, seconds = spec.split(":")
            row = calibrate(int(n), float(seconds), Path(d))
            print(json.dumps(row), file=sys.stderr)
            figures["calibrations"].append(row)
    figures["projection"] = projection(figures["calibrations"])
    bench_record.write("stats_file_size", figures)
    print(json.dumps(figures["projection"], indent=1))


def projection(rows) -> dict:
    """The fits and the 50,000-bead projection; the network's part with the cap of
    `coupling.statistics.calibration.MAX_NETWORK_BEAD_FRAMES` (the last frames kept)."""
    from coupling.statistics.calibration import MAX_NETWORK_BEAD_FRAMES

    for r in rows:
        r["rest_bytes"] = r["file_bytes"] - r["network_bytes"]
    size = fit(rows, "file_bytes", "bead_frames")
    # the DEM's own per-bead memory (~2 kB, coupling.sizes.DEM_BYTES_PER_BEAD) is below what
    # four runs can resolve (a free per-bead term came out negative): frames only
    rss = fit(rows, "peak_rss_bytes", "sampled_bead_frames", per_bead=False)
    net, rest = fit(rows, "network_bytes", "bead_frames"), fit(rows, "rest_bytes", "bead_frames")
    kept = min(TARGET_BEADS * TARGET_FRAMES, MAX_NETWORK_BEAD_FRAMES)
    capped = (net["a"] + net["b_per_bead"] * TARGET_BEADS + net["c_per_bead_frame"] * kept
              + rest["projected"])
    return {
        "beads": TARGET_BEADS, "frames": TARGET_FRAMES,
        "file": size, "peak_rss": rss, "network": net, "rest": rest,
        "file_MB_uncapped": size["projected"] / 1e6,
        "network_bead_frames_kept": kept, "file_MB": capped / 1e6,
        "peak_rss_GiB": rss["projected"] / 2 ** 30,
        "revolutions": TARGET_REVOLUTIONS,
        # what a 50,000-bead calibration may sample within the memory limit
        "bead_frames_within_memory_limit": (LIMITS["peak_rss_GiB"] * 2 ** 30 - rss["a"])
        / rss["c_per_bead_frame"],
        "limits": LIMITS,
        "within_limits": {"file": capped / 1e6 < LIMITS["file_MB"],
                          "memory": rss["projected"] / 2 ** 30 < LIMITS["peak_rss_GiB"]},
    }


if __name__ == "__main__":
    main()
