"""Do LIGGGHTS and lyodrum's own DEM give the same calibration? Statistics and estimates side by side.

    .venv/bin/python benchmarks/engine_agreement.py [--seeds 1 2 3] [--duration 20s] [--jobs 2] [--work DIR] [--out benchmarks/results/engine_agreement.json]

For every seed it runs `lyodrum calibrate SCENE --set beads.seed=S --duration D` on both engines
(`--engine lyodrum` and `--engine liggghts`, one core each, `--jobs` at a time), then `lyodrum
estimate` on each file twice: contact only (the scene as written) and with gas gap + radiation.
The statistics files stay in `--work` (default: a folder in the system's temporary directory),
so an interrupted study resumes where it stopped; delete a file to redo its run.

The JSON holds per engine and seed the statistics the reduced model uses (wall-contact fraction,
coordination, wall episode and gap distributions, contact radius, exposure variance rate) with
their sampling errors, and the estimates; per engine the mean and the seed scatter (sample
standard deviation); and the differences of the engines' means against the scatter of a mean
(the acceptance of issue 20: statistics within their seed scatter, estimates within 2 %).
"""
from __future__ import annotations

import argparse
import json
import statistics as st
import subprocess
import sys
import tempfile
import time
from concurrent.futures import ThreadPoolExecutor
from pathlib import Path

import numpy as np

import bench_record  # noqa: E402  (a sibling: scripts run as benchmarks/X.py)

ROOT = Path(__file__).resolve().parents[1]
LYODRUM = [sys.executable, "-m", "cli"]
ENGINES = ("lyodrum", "liggghts")
HEAT = {"contact": [], "gas_radiation": ["--set", "effects.gas_conduction=true",
                                         "--set", "effects.radiation=true"]}
ESTIMATE_KEYS = ("drying_end_s", "primary_drying_end_s")
#: an estimate's acceptance (issue 20): the engines' mean estimates within this fraction
ESTIMATE_TOLERANCE = 0.02


def calibrate(scene: str, engine: str, seed: int, duration: str, work: Path) -> dict:
    """The statistics file of one engine and seed (reused when there). LIGGGHTS runs in a kept
    folder (`--write-only`, the printed command, then `--from`): a change to the reader
    re-reduces its dumps without rerunning it (delete the .stats.json, keep the folder)."""
    out = work / f"{engine}_seed{seed}.stats.json"
    if out.exists():
        return {"file": out, "wall_s": None, "cached": True}
    t = time.perf_counter()
    part = out.with_suffix(".part.json")
    base = LYODRUM + ["calibrate", scene, "--set", f"beads.seed={seed}", "--duration", duration,
                      "--engine", engine]
    if engine == "liggghts":
        run_dir = work / f"liggghts_seed{seed}.run"
        log = run_dir / "log.liggghts"
        if not (log.is_file() and "LYODRUM_DONE" in log.read_text(errors="replace")):
            _call(base + ["--write-only", str(run_dir)])
            m = json.loads((run_dir / "lyodrum-engine.json").read_text())
            with open(run_dir / "stdout.txt", "w") as sink:
                if subprocess.call(m["command"], cwd=run_dir, stdout=sink,
                                   stderr=subprocess.STDOUT) != 0:
                    raise SystemExit(f"LIGGGHTS failed in {run_dir} (see its log)")
        _call(base + ["--from", str(run_dir), "--out", str(part)])
    else:
        _call(base + ["--out", str(part)])
    part.rename(out)
    return {"file": out, "wall_s": time.perf_counter() - t, "cached": False}


def _call(cmd: list[str]) -> None:
    r = subprocess.run(cmd, cwd=ROOT, capture_output=True, text=True)
    if r.returncode != 0:
        raise SystemExit(f"{' '.join(cmd)} failed ({r.returncode}): {r.stderr.strip()[-400:]}")


def estimate(scene: str, stats: Path, heat: list[str]) -> dict:
    cmd = LYODRUM + ["estimate", scene, "--set", f"reduced.statistics={stats}", *heat, "--json"]
    r = subprocess.run(cmd, cwd=ROOT, capture_output=True, text=True)
    if r.returncode != 0:
        raise SystemExit(f"{' '.join(cmd)} failed ({r.returncode}): {r.stderr.strip()[-400:]}")
    out = json.loads(r.stdout)
    return {k: out[k] for k in ESTIMATE_KEYS}


def _distribution(values) -> dict:
    v = np.asarray(values, float)
    if v.size == 0:
        return {"n": 0}
    return {"n": int(v.size), "mean": float(v.mean()), "median": float(np.median(v)),
            "p90": float(np.percentile(v, 90))}


def statistics_of(path: Path) -> dict:
    """The numbers the reduced model takes from a statistics file, flat."""
    from coupling.statistics.file import read_statistics

    s = read_statistics(path)
    d = json.loads(Path(path).read_text())
    wall, pairs = d["wall"], d["pairs"]
    ep, gap = _distribution(s.wall.episode_s), _distribution(s.wall.gap_s)
    prov = d["provenance"]
    return {
        "wall.contact_fraction": wall["contact_fraction"],
        "pairs.coordination_number": pairs["coordination_number"],
        "wall.mean_a_m": wall["mean_a_m"],
        "pairs.mean_a_m": pairs["mean_a_m"],
        "wall.exposure_variance_rate": wall["exposure_variance_rate"],
        # a rate, not a count: the windows differ by the detected warm-up (1 or 2 s of 20)
        "wall.episode_rate_per_s": ep["n"] / (d["window_s"] or float("nan")),
        "wall.episode_mean_s": ep.get("mean"),
        "wall.episode_median_s": ep.get("median"), "wall.episode_p90_s": ep.get("p90"),
        "wall.gap_mean_s": gap.get("mean"), "wall.gap_median_s": gap.get("median"),
        "wall.gap_p90_s": gap.get("p90"),
        "sampling_errors": d.get("sampling_errors", {}),
        "warmup_s": d.get("warmup_s"), "window_s": d.get("window_s"),
        "engine_particle_steps_per_s": prov.get("dem", {}).get("particle_steps_per_s"),
        "mpi_ranks": prov.get("dem", {}).get("mpi_ranks"),
    }


COMPARED = ("wall.contact_fraction", "pairs.coordination_number", "wall.mean_a_m",
            "pairs.mean_a_m", "wall.exposure_variance_rate", "wall.episode_rate_per_s",
            "wall.episode_mean_s", "wall.episode_median_s", "wall.episode_p90_s",
            "wall.gap_mean_s", "wall.gap_median_s", "wall.gap_p90_s")


def _mean_sd(values):
    v = [x for x in values if x is not None]
    return st.fmean(v), (st.stdev(v) if len(v) > 1 else 0.0), len(v)


def compare(runs: dict) -> dict:
    """Per quantity: each engine's mean and seed scatter, the difference of the means, and
    that difference in units of the combined standard error of the two means."""
    out = {}
    keys = list(COMPARED) + [f"{h}.{k}" for h in HEAT for k in ESTIMATE_KEYS]
    for key in keys:
        row = {}
        for engine in ENGINES:
            vals = [r["flat"][key] for r in runs[engine]]
            m, sd, n = _mean_sd(vals)
            row[engine] = {"values": vals, "mean": m, "sd": sd}
        a, b = row["liggghts"], row["lyodrum"]
        n = len(runs["lyodrum"])
        se = ((a["sd"] ** 2 + b["sd"] ** 2) / max(n, 1)) ** 0.5
        row["rel_difference"] = (a["mean"] - b["mean"]) / b["mean"] if b["mean"] else None
        row["difference_in_se"] = (a["mean"] - b["mean"]) / se if se > 0 else None
        # two readings of "within the seed scatter": the difference of the means no larger
        # than the larger seed-to-seed sd, and within 2 standard errors of that difference
        row["within_seed_scatter"] = abs(a["mean"] - b["mean"]) <= max(a["sd"], b["sd"]) if \
            se > 0 else a["mean"] == b["mean"]
        row["within_2_se"] = abs(a["mean"] - b["mean"]) <= 2.0 * se
        if key.split(".", 1)[0] in HEAT:
            row["within_tolerance"] = abs(row["rel_difference"]) <= ESTIMATE_TOLERANCE
        out[key] = row
    return out


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("--scene", default="scenes/paper_drum.toml")
    ap.add_argument("--seeds", type=int, nargs="+", default=[1, 2, 3])
    ap.add_argument("--duration", default="20s")
    ap.add_argument("--jobs", type=int, default=2)
    ap.add_argument("--work", default=str(Path(tempfile.gettempdir()) / "lyodrum_engine_agreement"))
    ap.add_argument("--out", default=str(ROOT / "benchmarks" / "results" / "engine_agreement.json"))
    a = ap.parse_args()
    work = Path(a.work)
    work.mkdir(parents=True, exist_ok=True)
    todo = [(e, s) for s in a.seeds for e in ("liggghts", "lyodrum")]
    with ThreadPoolExecutor(a.jobs) as pool:
        done = dict(zip(todo, pool.map(lambda es: calibrate(a.scene, es[0], es[1], a.duration,
                                                            work), todo)))
    runs = {e: [] for e in ENGINES}
    for (engine, seed), cal in sorted(done.items(), key=lambda kv: (kv[0][0], kv[0][1])):
        flat = statistics_of(cal["file"])
        for heat, args in HEAT.items():
            for k, v in estimate(a.scene, cal["file"], args).items():
                flat[f"{heat}.{k}"] = v
        runs[engine].append({"seed": seed, "calibration_wall_s": cal["wall_s"], "flat": flat})
        print(f"{engine} seed {seed}: wall fraction {flat['wall.contact_fraction']:.4f}, "
              f"coordination {flat['pairs.coordination_number']:.3f}, drying end "
              f"{flat['contact.drying_end_s'] / 3600:.2f} h / "
              f"{flat['gas_radiation.drying_end_s'] / 3600:.3f} h", file=sys.stderr)
    table = compare(runs)
    result = {"scene": a.scene, "duration": a.duration, "seeds": a.seeds, "runs": runs,
              "comparison": table,
              "acceptance": {
                  "statistics_within_seed_scatter": all(
                      table[k]["within_seed_scatter"] for k in COMPARED),
                  "statistics_within_2_se": all(table[k]["within_2_se"] for k in COMPARED),
                  "estimates_within_2_percent": all(
                      table[k]["within_tolerance"] for k in table if "within_tolerance" in
                      table[k])}}
    bench_record.write("engine_agreement", result, a.out)
    for k, row in table.items():
        print(f"{k:40s} liggghts {row['liggghts']['mean']:.5g} +- {row['liggghts']['sd']:.2g}  "
              f"lyodrum {row['lyodrum']['mean']:.5g} +- {row['lyodrum']['sd']:.2g}  "
              f"diff {100 * (row['rel_difference'] or 0):+.2f} %")
    print(json.dumps(result["acceptance"]))


if __name__ == "__main__":
    main()
