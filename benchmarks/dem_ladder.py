"""Thermal DEM runs of a thermal-time-scaling ladder, stored one per (S, seed).

    .venv/bin/python benchmarks/dem_ladder.py --name gasrad --S 300,100,30 --seeds 3 \
        --set effects.gas_conduction=true --set effects.radiation=true

Question it answers: what full thermal DEM gives at each S as S falls towards 1. Only the DEM
runs here (the expensive part, hours on 2 cores); `lyodrum validate SCENE --scaling ...
--resume benchmarks/results/ladder/NAME` compares the reduced model with them, in either mode,
without rerunning them. Each run starts from a steady rolling bed
(`coupling.studies.validate.thermal_dem`: two revolutions of warm-up without heat) with the
seeds `validate` uses (`beads.seed + 1000 k`, k = 1..N) and runs until every bead is dry.
Finished runs are kept by `coupling.studies.dem_store` and never redone; an unfinished one saves a
checkpoint in its folder every ~6 min of one core and at Ctrl-C or SIGTERM
(`coupling.studies.seed_checkpoint`), so rerunning the command continues the ladder, an
interrupted run included, bit for bit. Runs go from the largest S (cheapest) down; the seeds of
one S run side by side, one process and one numba thread per core (`coupling.studies.seed_pool`).

Cost on the 2-core machine, one numba thread: ~4 s of wall time per simulated second of the
paper bed (500 beads) when the machine is otherwise idle; simulated time = drying time / S +
20 s of warm-up (two revolutions at 6 rpm).
"""
import argparse
import math
import sys
from pathlib import Path

from coupling.scene.load import load
from coupling.scene.units import parse_duration
from coupling import interrupts
from coupling.studies.dem_store import load_run, run_dir, save_run
from coupling.studies.seed_pool import run_seeds
from coupling.studies.validate import thermal_dem, with_scaling

ROOT = Path(__file__).resolve().parents[1]


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--name", required=True, help="folder under benchmarks/results/ladder")
    ap.add_argument("--scene", default=str(ROOT / "scenes" / "paper_drum.toml"))
    ap.add_argument("--S", required=True, help="comma list of thermal time scalings")
    ap.add_argument("--seeds", type=int, default=3)
    ap.add_argument("--only", default=None, metavar="K[,K..]",
                    help="run only these seed indices (1..--seeds), e.g. to spread a ladder over "
                         "machines; on one machine the seeds of one S already run side by side, "
                         "one per core")
    ap.add_argument("--set", action="append", default=[], metavar="KEY=VALUE")
    ap.add_argument("--every", default="1 min", help="output interval [process time]")
    ap.add_argument("--cap", default="10 h", help="process-time cap of one run")
    a = ap.parse_args()
    interrupts.install()  # Ctrl-C, SIGTERM: stop between chunks, save the checkpoint
    scene = load(a.scene, a.set)
    every = parse_duration(a.every, "--every")
    cap = parse_duration(a.cap, "--cap")
    root = ROOT / "benchmarks" / "results" / "ladder" / a.name
    only = [int(k) for k in a.only.split(",")] if a.only else None
    for S in sorted((float(s) for s in a.S.split(",")), reverse=True):
        todo = []
        for k in only or range(1, a.seeds + 1):
            seed = scene.beads.seed + 1000 * k
            if load_run(root, scene, S, seed) is not None:
                print(f"S = {S:g}, seed {seed}: done before, kept", flush=True)
            else:
                todo.append(seed)
        if not todo:
            continue

        def finished(seed, run, S=S):
            save_run(root, scene, S, seed, run, every)
            de = run.summary.get("drying_end_s")
            print(f"S = {S:g}, seed {seed}: drying end "
                  f"{de / 3600 if de is not None else math.nan:.3f} h, "
                  f"{run.wall_time_s:.0f} s wall", flush=True)

        print(f"S = {S:g}, seeds {', '.join(map(str, todo))}: running", flush=True)
        try:
            run_seeds(thermal_dem, with_scaling(scene, S), todo, cap, every, finished,
                      log=print, checkpoint_of=lambda seed, S=S: run_dir(root, S, seed))
        except KeyboardInterrupt:
            print(f"S = {S:g}: interrupted; the unfinished seeds' checkpoints are in "
                  f"{root / f'S{S:g}'}; rerun the command to continue", flush=True)
            sys.exit(130)

if __name__ == "__main__":
    main()
