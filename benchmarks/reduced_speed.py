"""Benchmark of the reduced model's fast solver: how fast, how accurate.

    .venv/bin/python benchmarks/reduced_speed.py [--repeats 3] [--quick]

1. 10,000 beads x 8 replicates on a stochastic scene that dries within 24 h: the paper scene
   with a real bead modulus of 25 MPa (contact radii 10x the paper's), its own geometric
   contact statistics, `process.duration = 24 h`; wall time (median of the repeats), bead-steps
   per second, and that the last bead of every replicate is dry.
2. Accuracy of that run's macro step: drying end and X_mean/X_max curves against the same
   solver at a 18x finer step (exact episode walk) on 2 replicates x 2,000 beads.
3. Cost from 1e3 to 1e5 beads (8 replicates; 2 for 1e5).
4. `lyodrum estimate scenes/paper_drum.toml` end to end: cold (empty numba cache) and cached.

Prints a markdown table; figures go to benchmarks/README.md by hand with the date and machine.
"""
from __future__ import annotations

import argparse
import os
import statistics
import subprocess
import sys
import tempfile
import time
from dataclasses import replace
from pathlib import Path

import bench_record  # noqa: E402  (a sibling: scripts run as benchmarks/X.py)

import numpy as np

ROOT = Path(__file__).resolve().parents[1]

from coupling.scene.resolved import law_from_scene  # noqa: E402
from coupling.statistics.provisional import provisional_statistics  # noqa: E402
from coupling.estimate.reduced_run import ensemble_settings, time_series  # noqa: E402
from coupling.scene.load import load  # noqa: E402
from reduced.contacts import environment_from_statistics  # noqa: E402
from reduced.ensemble import run_ensemble  # noqa: E402

SOFT = ["beads.youngs_modulus=25 MPa", "process.duration=24 h"]


def soft_case(beads: int, replicates: int):
    sc = load(ROOT / "scenes" / "paper_drum.toml",
              SOFT + [f"reduced.beads={beads}", f"reduced.replicates={replicates}"])
    env = environment_from_statistics(provisional_statistics(sc), False)
    return sc, env, law_from_scene(sc, 1.0), ensemble_settings(sc, 1.0)


def timed(law, env, st, repeats):
    run_ensemble(law, env, replace(st, duration=st.every * 2))  # compile outside the timing
    walls, cpus, res = [], [], None
    for _ in range(repeats):
        t, c = time.perf_counter(), time.process_time()
        res = run_ensemble(law, env, st)
        walls.append(time.perf_counter() - t)
        cpus.append(time.process_time() - c)
    timed.cpu = statistics.median(cpus)  # CPU seconds of all threads: robust to a shared machine
    return statistics.median(walls), walls, res


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("--repeats", type=int, default=3)
    ap.add_argument("--quick", action="store_true", help="skip the 1e5 point and the cold start")
    a = ap.parse_args()
    print(f"machine: {os.cpu_count()} cores, NUMBA_NUM_THREADS={os.environ.get('NUMBA_NUM_THREADS', 'default')}")

    sc, env, law, st = soft_case(10_000, 8)
    med, walls, res = timed(law, env, st, a.repeats)
    R, M = res.T.shape
    dried = not np.isnan(res.drying_time).any()
    fig = {"large": {"beads": M, "replicates": R, "wall_s": med, "walls_s": walls, "cpu_s": timed.cpu,
                     "step_s": res.dt, "mode": res.mode, "steps": res.n_steps,
                     "bead_steps_per_s": res.n_steps * R * M / med, "all_dry": dried,
                     "drying_end_h": float(np.nanmax(res.drying_time, axis=1).mean() / 3600)}}
    print("\n## 1. 10,000 beads x 8 replicates, soft beads (25 MPa real), 24 h duration")
    print(f"load average before: {os.getloadavg()[0]:.1f}; CPU {timed.cpu:.2f} s of all threads "
          f"(wall on 2 idle cores >= CPU / 2 = {timed.cpu / 2:.2f} s)")
    print(f"wall {med:.2f} s (runs {', '.join(f'{w:.2f}' for w in walls)}), step {res.dt:.1f} s "
          f"({res.mode}), {res.n_steps} steps to the drying end, "
          f"{res.n_steps * R * M / med:.3g} bead-steps/s, all dry: {dried}, "
          f"drying end {np.nanmax(res.drying_time, axis=1).mean() / 3600:.3f} h")

    print("\n## 2. step accuracy (2 x 2,000 beads): default step vs 18x finer, exact episodes")
    sc2, env2, law2, st2 = soft_case(2_000, 2)
    st2 = replace(st2, stop_when_dry=False, duration=12 * 3600.0, every=432.0)
    coarse = run_ensemble(law2, env2, st2)
    fine = run_ensemble(law2, env2, replace(st2, time_step=coarse.dt / 18, force_mode="exact"))
    ts_c, ts_f = time_series(coarse, 1.0, 500), time_series(fine, 1.0, 500)
    end_c = np.nanmax(coarse.drying_time, axis=1).mean()
    end_f = np.nanmax(fine.drying_time, axis=1).mean()
    fig["step_accuracy"] = {"step_s": coarse.dt, "fine_step_s": fine.dt, "drying_end_h": end_c / 3600,
                            "fine_drying_end_h": end_f / 3600,
                            "max_abs_dX_mean": float(np.max(np.abs(ts_c.X_mean - ts_f.X_mean))),
                            "max_abs_dX_max": float(np.max(np.abs(ts_c.X_max - ts_f.X_max)))}
    print(f"step {coarse.dt:.1f} s ({coarse.mode}) vs {fine.dt:.2f} s ({fine.mode}): drying end "
          f"{end_c / 3600:.4f} vs {end_f / 3600:.4f} h (rel. diff {abs(end_c - end_f) / end_f:.2%}), "
          f"max |dX_mean| {np.max(np.abs(ts_c.X_mean - ts_f.X_mean)):.4f}, "
          f"max |dX_max| {np.max(np.abs(ts_c.X_max - ts_f.X_max)):.4f}")

    print("\n## 3. cost against ensemble size (8 replicates; 1e5: 2)")
    print("| beads per replicate | replicates | wall s | CPU s | bead-steps/s (wall) | bead-steps per CPU-s |")
    print("|---|---|---|---|---|---|")
    sizes = [1_000, 10_000] + ([] if a.quick else [100_000])
    fig["cost"] = []
    for n in sizes:
        reps = 8 if n < 100_000 else 2
        sc3, env3, law3, st3 = soft_case(n, reps)
        m3, _, r3 = timed(law3, env3, st3, 1 if n >= 100_000 else a.repeats)
        bs = r3.n_steps * reps * n
        fig["cost"].append({"beads": n, "replicates": reps, "wall_s": m3, "cpu_s": timed.cpu,
                            "bead_steps_per_s": bs / m3, "bead_steps_per_cpu_s": bs / timed.cpu})
        print(f"| {n} | {reps} | {m3:.2f} | {timed.cpu:.2f} | {bs / m3:.3g} | {bs / timed.cpu:.3g} |")

    print("\n## 4. lyodrum estimate scenes/paper_drum.toml (subprocess, end to end)")
    cmd = [sys.executable, "-m", "cli", "estimate", str(ROOT / "scenes" / "paper_drum.toml"), "--json"]
    runs = []
    if not a.quick:
        with tempfile.TemporaryDirectory() as cache:
            env_cold = dict(os.environ, NUMBA_CACHE_DIR=cache)
            t = time.perf_counter()
            subprocess.run(cmd, env=env_cold, capture_output=True, check=True)
            fig["estimate_cold_s"] = time.perf_counter() - t
            print(f"cold (empty numba cache): {fig['estimate_cold_s']:.1f} s")
    for _ in range(a.repeats):
        t = time.perf_counter()
        subprocess.run(cmd, capture_output=True, check=True)
        runs.append(time.perf_counter() - t)
    print(f"cached: median {statistics.median(runs):.2f} s ({', '.join(f'{w:.2f}' for w in runs)})")
    fig["estimate_cached_s"] = runs
    bench_record.write("reduced_speed", fig)


if __name__ == "__main__":
    main()
