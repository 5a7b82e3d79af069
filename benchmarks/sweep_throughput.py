"""Throughput of `lyodrum sweep` on 1 and 2 local Dask workers, and the scheduler's overhead.

    .venv/bin/python benchmarks/sweep_throughput.py [--repeat 1] [--json]

The paper scene with ``reduced.beads = 2000`` (8 replicates: 16 000 beads a point), a 4 x 2
grid of ``drum.wall_temperature`` x ``beads.seed`` (mechanics unchanged, so every point runs on
the scene's statistics file). For each worker count, in one run of this script (interleaved
when ``--repeat`` > 1, so both see the same machine load):

- ``start_s``: the local cluster's start (the command's own `_client`);
- ``warm_s``: one point per worker first, the numba kernels loaded from their cache (or
  compiled) once per worker process — the part of a sweep's cost that does not grow with
  points;
- ``points_per_min``: the grid's points over the wall time from the first submission to the
  last row (warm workers, the table written as the command does);
- ``overhead_per_point_s``: wall time x workers / points minus the mean point's own
  ``wall_time_s`` (what scheduling, transfer and the table add per point);
- ``cpu_share``: CPU seconds the worker processes used (getrusage, via ``client.run``) over
  wall time x workers — how much of a core each worker got on the shared machine — and
  ``points_per_cpu_min``, the throughput per CPU-minute, which the load does not change much.

The scheduler's bare overhead: ``--trivial`` (default 200) no-op tasks submitted at once to the
2-worker cluster, wall time per task.

The machine is shared (2 cores, several other jobs): the load average is printed with the figures;
compare the ratios of one run, not absolute figures across runs.
"""
from __future__ import annotations

import argparse
import json
import os
import statistics
import sys
import tempfile
import time
from argparse import Namespace
from pathlib import Path

import bench_record  # noqa: E402  (a sibling: scripts run as benchmarks/X.py)

ROOT = Path(__file__).resolve().parents[1]
SCENE = ROOT / "scenes" / "paper_drum.toml"
AXES = [("drum.wall_temperature", ("10 degC", "20 degC", "30 degC", "40 degC")),
        ("beads.seed", ("1", "2"))]
BASE = ["reduced.beads=2000"]
WARM = (("reduced.replicates", "1"), ("process.duration", "1 h"))  # loads the kernels


def _cpu_s() -> float:
    """CPU seconds this process (a worker) has used."""
    import resource

    r = resource.getrusage(resource.RUSAGE_SELF)
    return r.ru_utime + r.ru_stime


def _noop(i):
    return i


def measure(workers: int, trivial: int) -> dict:
    from distributed import as_completed

    from coupling.studies import sweep as sw
    from coupling.commands import sweep as command
    from coupling.scene.load import load

    scene_text = SCENE.read_text()
    base = load(SCENE, BASE)
    axes = [(k.split("=")[0], (k.split("=")[1],)) for k in BASE] + AXES
    points = sw.plan(base, axes)
    t0 = time.perf_counter()
    client, cluster, _ = command._client(Namespace(scheduler=None, workers=workers))
    start_s = time.perf_counter() - t0
    try:
        t0 = time.perf_counter()
        warm = [client.submit(sw.run_point, scene_text, str(SCENE), WARM, pure=False, workers=[w])
                for w in client.scheduler_info()["workers"]]
        client.gather(warm)
        warm_s = time.perf_counter() - t0
        with tempfile.TemporaryDirectory() as d:
            table = sw.SweepTable(Path(d) / "bench.parquet", [k for k, _ in axes], points)

            class _Bar:
                def update(self, n):
                    pass

            cpu0 = client.run(_cpu_s)
            t0 = time.perf_counter()
            command._run_points(client, points, table, _Bar(), scene_text, SCENE, {},
                                Path(d) / "cal", None)
            table.flush()
            wall = time.perf_counter() - t0
            cpu = sum(v - cpu0[k] for k, v in client.run(_cpu_s).items())
            df = table.frame()
        assert table.added == len(points) and (df["status"] == "ok").all(), df["error"].tolist()
        point_s = float(df["wall_time_s"].mean())
        out = {"workers": workers, "points": len(points), "start_s": start_s, "warm_s": warm_s,
               "sweep_s": wall, "points_per_min": 60.0 * len(points) / wall,
               "mean_point_wall_time_s": point_s,
               "overhead_per_point_s": wall * workers / len(points) - point_s,
               "worker_cpu_s": cpu, "cpu_share": cpu / (wall * workers),
               "points_per_cpu_min": 60.0 * len(points) / cpu}
        if trivial:
            t0 = time.perf_counter()
            futures = [client.submit(_noop, i, pure=False) for i in range(trivial)]
            for f in as_completed(futures):
                f.result()
            out["trivial_task_s"] = (time.perf_counter() - t0) / trivial
        return out
    finally:
        command._close(client, cluster)


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--repeat", type=int, default=1)
    ap.add_argument("--trivial", type=int, default=200)
    ap.add_argument("--json", action="store_true")
    a = ap.parse_args()
    load0 = os.getloadavg()
    runs = []
    for _ in range(a.repeat):
        for workers in (1, 2):
            r = measure(workers, a.trivial)
            runs.append(r)
            print(f"{workers} worker(s): {r['points_per_min']:.2f} points/min ({r['points']} points "
                  f"in {r['sweep_s']:.1f} s; a point {r['mean_point_wall_time_s']:.1f} s), start "
                  f"{r['start_s']:.1f} s, warm-up {r['warm_s']:.1f} s, overhead/point "
                  f"{r['overhead_per_point_s']:+.2f} s, trivial task "
                  f"{1e3 * r.get('trivial_task_s', float('nan')):.2f} ms; workers got "
                  f"{r['cpu_share']:.0%} of a core each, {r['points_per_cpu_min']:.2f} "
                  f"points/CPU-min", file=sys.stderr)
    one = [r["points_per_min"] for r in runs if r["workers"] == 1]
    two = [r["points_per_min"] for r in runs if r["workers"] == 2]
    summary = {"runs": runs, "speedup_2_over_1": statistics.median(two) / statistics.median(one),
               "load_average_start": load0, "load_average_end": os.getloadavg(),
               "cpu_count": os.cpu_count()}
    print(f"2 workers / 1 worker: x{summary['speedup_2_over_1']:.2f}; load average "
          f"{load0[0]:.1f} -> {summary['load_average_end'][0]:.1f} on {os.cpu_count()} cores",
          file=sys.stderr)
    if a.json:
        print(json.dumps(summary, indent=1))
    bench_record.write("sweep_throughput", summary)
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
