"""How does the LIGGGHTS calibration scale over MPI ranks? A 20,000-bead calibration on 1 and 2 ranks, and the projection to 10^6 beads.

    .venv/bin/python benchmarks/engine_scaling.py [--beads 20000] [--ranks 1 2] [--repeats 1] [--duration 0.2s] [--mpirun CMD] [--out benchmarks/results/engine_scaling.json]

The scene is the paper's (5 mm beads, its contact parameters and time step) in a production-size
drum holding 20,000 beads at the paper's fill: 300 mm across, 256 mm long (7 % of the volume,
the paper's 7.3 %), turning at the paper drum's Froude number (6 rpm x sqrt(120 / 300) = 3.79
rpm). Each run is the deck `lyodrum calibrate --engine liggghts --write-only` writes, run as
written (pour, 0.5 s settling, then `--duration` of turning with a dump every 0.02 s) on 1 and
2 ranks, alternating, `--repeats` times; the figures are LIGGGHTS' own `Loop time` of the two
phases (settling includes the pour; turning includes the dumps), the speed-up and the parallel
efficiency, and the dumps are read back into a statistics file once (the reduction's wall time,
which runs here whatever the ranks).

The projection to 10^6 beads on N cores takes the measured one-rank rate of the turning phase
and the measured 2-rank efficiency as the efficiency at every N with >= 20,000 beads per rank
(domain decomposition: the halo a rank exchanges grows as its surface, its work as its volume);
it states the time step and the calibration length it assumes.
"""
from __future__ import annotations

import argparse
import math
import os
import re
import shlex
import shutil
import statistics as st
import sys
import tempfile
import time
from pathlib import Path

import bench_record  # noqa: E402  (a sibling: scripts run as benchmarks/X.py)

ROOT = Path(__file__).resolve().parents[1]

from coupling.engines import liggghts_run as engine  # noqa: E402
from coupling.engines.liggghts_input import SETTLE_S  # noqa: E402
from coupling.scene.load import load  # noqa: E402
from coupling.scene.units import parse_duration  # noqa: E402
from coupling.statistics.file import write_statistics  # noqa: E402

PAPER_DRUM_M = 0.120
PAPER_SPEED_RPM = 6.0


def production_overrides(beads: int) -> list[str]:
    D = 0.300
    # the paper's fill fraction: 500 beads in 120 x 40 mm; same bead, D = 300 mm
    L = 0.040 * (beads / 500) * (PAPER_DRUM_M / D) ** 2
    rpm = PAPER_SPEED_RPM * math.sqrt(PAPER_DRUM_M / D)  # Froude number w^2 R / g kept
    return [f"beads.count={beads}", f"drum.diameter={D * 1e3:.6g} mm",
            f"drum.length={L * 1e3:.6g} mm", f"drum.speed={rpm:.6g} rpm"]


def one_run(scene, ranks: int, duration: float, mpirun: str) -> dict:
    d = Path(tempfile.mkdtemp(prefix=f"lyodrum_scaling_{ranks}_"))
    m = engine.prepare(scene, d, duration, mpi=ranks if ranks > 1 else None,
                       mpirun=mpirun if ranks > 1 else None)
    wall = engine.run(d, m)
    info = engine.check_log(d, scene)
    settle_loop, turn_loop = info["loop_s"][0], info["loop_s"][-1]
    settle_steps, turn_steps = info["steps"][0], info["steps"][-1]
    n = scene.beads.count
    row = {"ranks": ranks, "wall_s": wall, "settle_loop_s": settle_loop,
           "turn_loop_s": turn_loop, "settle_steps": settle_steps, "turn_steps": turn_steps,
           "turn_particle_steps_per_s": n * turn_steps / turn_loop,
           "settle_particle_steps_per_s": n * settle_steps / settle_loop,
           "breakdown": breakdown(d / "log.liggghts"), "directory": str(d)}
    return row


def breakdown(log: Path) -> dict:
    """LIGGGHTS' time breakdown of its last run (% of the loop: Pair, Neigh, Comm, Outpt, Other
    = the meshes and integration) and the beads per rank (`Nlocal` max / ave: the load
    imbalance, which bounds the efficiency at ave / max)."""
    out = {}
    lines = log.read_text(errors="replace").splitlines()
    last = max(i for i, t in enumerate(lines) if t.startswith("Loop time"))
    for line in lines[last:]:
        m = re.match(r"^(\w+)\s+time \(%\) = \S+ \((\S+)\)", line)
        if m:
            out[m.group(1) + "_percent"] = float(m.group(2))
        m = re.match(r"^Nlocal:\s+(\S+) ave (\S+) max (\S+) min", line)
        if m:
            ave, mx, _ = (float(x) for x in m.groups())
            out["beads_per_rank_max_over_mean"] = mx / ave
            break
    return out


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("--beads", type=int, default=20000)
    ap.add_argument("--ranks", type=int, nargs="+", default=[1, 2])
    ap.add_argument("--repeats", type=int, default=1)
    ap.add_argument("--duration", default="0.2s")
    ap.add_argument("--mpirun", default="mpirun --bind-to core")
    ap.add_argument("--keep", action="store_true", help="keep the runs' folders (deck, log, dumps)")
    ap.add_argument("--project-beads", type=float, default=1e6)
    ap.add_argument("--project-duration", type=float, default=20.0,
                    help="calibration length [s] of the projection (the paper scene's 20 s)")
    ap.add_argument("--out", default=str(ROOT / "benchmarks" / "results" / "engine_scaling.json"))
    a = ap.parse_args()
    if os.geteuid() == 0:  # OpenMPI refuses root unless told (containers, CI)
        os.environ.setdefault("OMPI_ALLOW_RUN_AS_ROOT", "1")
        os.environ.setdefault("OMPI_ALLOW_RUN_AS_ROOT_CONFIRM", "1")
    overrides = production_overrides(a.beads)
    scene = load(ROOT / "scenes" / "paper_drum.toml", overrides)
    duration = parse_duration(a.duration, "--duration")
    rows = []
    for rep in range(a.repeats):
        for ranks in (a.ranks if rep % 2 == 0 else a.ranks[::-1]):
            t = time.perf_counter()
            row = one_run(scene, ranks, duration, a.mpirun)
            row["repeat"] = rep
            rows.append(row)
            print(f"{ranks} rank(s): settle {row['settle_loop_s']:.1f} s, turn "
                  f"{row['turn_loop_s']:.1f} s ({row['turn_particle_steps_per_s']:.3g} "
                  f"particle-steps/s), {time.perf_counter() - t:.0f} s wall", file=sys.stderr)
    # the reduction of one run's dumps (the same on any rank count)
    t = time.perf_counter()
    stats = engine.statistics_from(rows[-1]["directory"], scene, wall_s=rows[-1]["wall_s"])
    reduction_s = time.perf_counter() - t
    write_statistics(stats, Path(rows[-1]["directory"]) / "scaling.stats.json")
    if not a.keep:  # each run's dumps: ~50 MB per 20,000 beads and 0.2 s
        for r in rows:
            shutil.rmtree(r["directory"], ignore_errors=True)
    per = {}
    for ranks in a.ranks:
        mine = [r for r in rows if r["ranks"] == ranks]
        per[ranks] = {k: st.median(r[k] for r in mine) for k in
                      ("settle_loop_s", "turn_loop_s", "wall_s", "turn_particle_steps_per_s",
                       "settle_particle_steps_per_s")}
    base = per[min(a.ranks)]
    table = []
    for ranks in a.ranks:
        p = per[ranks]
        table.append({"ranks": ranks, **p,
                      "turn_speedup": base["turn_loop_s"] / p["turn_loop_s"],
                      "settle_speedup": base["settle_loop_s"] / p["settle_loop_s"],
                      "turn_efficiency": base["turn_loop_s"] / p["turn_loop_s"] / ranks,
                      "settle_efficiency": base["settle_loop_s"] / p["settle_loop_s"] / ranks})
    eff = min(r["turn_efficiency"] for r in table if r["ranks"] > 1) if len(table) > 1 else 1.0
    rate1 = base["turn_particle_steps_per_s"]
    dt = rows[0]["turn_steps"] and duration / rows[0]["turn_steps"]
    steps = (a.project_duration + SETTLE_S) / dt
    work = a.project_beads * steps
    projection = {
        "beads": a.project_beads, "calibration_s": a.project_duration, "settle_s": SETTLE_S,
        "time_step_s": dt, "steps": steps, "one_rank_particle_steps_per_s": rate1,
        "efficiency_assumed": eff,
        "assumptions": "the measured one-rank rate of the turning phase (5 mm beads, the paper's "
                       "time step); the measured efficiency at 2 ranks held at every N with >= "
                       "20,000 beads per rank; cores as fast as this machine's; the reduction of "
                       "the dumps not included (it needs ~64 B per bead and frame: 10^6 beads x "
                       "1000 frames = 64 GB, beyond this machine; a shorter --duration or a "
                       "coarser sampling on such a bed)",
        "wall_h_by_cores": {str(n): work / (rate1 * n * (eff if n > 1 else 1.0)) / 3600
                            for n in (1, 8, 16, 32, 50) if a.project_beads / n >= 20000 or n == 1},
        "one_core_days": work / rate1 / 86400,
    }
    figures = {"scene": "scenes/paper_drum.toml", "overrides": overrides, "beads": a.beads,
               "duration_s": duration, "repeats": a.repeats, "mpirun": shlex.split(a.mpirun),
               "runs": rows, "table": table, "reduction_wall_s": reduction_s,
               "statistics": {"wall.contact_fraction": stats.wall.contact_fraction,
                              "pairs.coordination_number": stats.pairs.coordination_number},
               "projection": projection}
    bench_record.write("engine_scaling", figures, a.out)
    for r in table:
        print(f"{r['ranks']} rank(s): turn {r['turn_loop_s']:.1f} s (x{r['turn_speedup']:.2f}, "
              f"efficiency {r['turn_efficiency']:.2f}), settle {r['settle_loop_s']:.1f} s "
              f"(x{r['settle_speedup']:.2f})")
    print(f"reduction of the dumps: {reduction_s:.1f} s; projection: {projection['wall_h_by_cores']}")


if __name__ == "__main__":
    main()
