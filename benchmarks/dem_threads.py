"""Do the DEM's threads pay on the paper scene? The thermal DEM on 1 thread against 2, side by
side, and the bed size from which the threaded step is faster.

    .venv/bin/python benchmarks/dem_threads.py [--repeats 5] [--seconds 0.4]
        [--beads 125,250,500,1000,2000,4000] [--json F]

1. The paper scene (`scenes/paper_drum.toml`, 500 beads) rolling: fill, settle and one
   revolution at 6 rpm (cached in the temporary folder), then `--seconds` of simulated time
   from that state three ways: the mechanics alone, the thermal DEM with the scene's own heat
   paths (wall and bead-bead contact conduction, drying), and with the gas gap and radiation on
   as well (the physically complete scene at 0.5 mbar). Each way on one thread (the serial
   step) and on two (the threaded step, `Simulation(parallel=True)`: bit for bit the serial
   one). Every configuration starts from the same state; within a repeat the six run in an
   order rotated by one each repeat, so that a change of the machine's load hits them alike;
   figures are medians over repeats of the wall time of `Simulation.advance` (compiled before
   the timing by a warm-up chunk). The thermal kernels are serial: their share of a step is
   what the threads cannot divide.
2. The mechanics of the paper bed scaled along the axis (`drum.length` = 40 mm x N / 500: the
   paper's cross-section and fill) for each N of `--beads`, settled, 1 thread against 2
   interleaved the same way: where the threaded step starts to pay
   (`dem.simulate.PARALLEL_MIN_BEADS`).
3. The same mechanics of the paper bed on a busy machine: a second process burning one core
   the whole time (another job), the serial step, the threaded step and the step
   `Simulation` chooses itself (`parallel=None`, `dem.threads.StepChooser`), interleaved.
Writes `results/dem_threads.json`. ~10 min on the 2-core machine.

`--seeds S`: instead, the validation's DEM seeds of the paper scene with the gas gap and
radiation at thermal time scaling S (two seeds, `validate`'s warm-up and stop rule) one after
the other in this process (the step as chosen by the run, 2 threads allowed) against side by
side (`coupling.studies.seed_pool`: one process, one thread each). Writes
`results/dem_threads_seeds.json`; ~15 min at S = 300.
"""
from __future__ import annotations

import argparse
import math
import sys
import tempfile
import time
from pathlib import Path

import bench_record  # noqa: E402  (a sibling: scripts run as benchmarks/X.py)

import numba  # noqa: E402
import numpy as np  # noqa: E402

ROOT = Path(__file__).resolve().parents[1]
PAPER = ROOT / "scenes" / "paper_drum.toml"
MODES = ("mechanics", "contact", "contact+gas+radiation")
CONFIGS = ((1, False), (2, True))  # (numba threads, threaded step)


def rolling_paper_bed(cache: Path):
    """(scene, params, effects, state): the paper scene filled, settled and turned once."""
    from coupling.dem_run.setup import initial_simulation, mechanics
    from coupling.scene.load import load
    from dem.simulate import Simulation

    scene = load(PAPER)
    p, eff = mechanics(scene)
    f = cache / "paper_rolling.npz"
    if f.exists():
        with np.load(f) as z:
            return scene, p, eff, dict(z)
    sim, _ = initial_simulation(scene, p, eff)
    sim.advance(int(round(2 * math.pi / abs(scene.drum.speed) / sim.dt)))
    state = Simulation.from_state(p, eff, sim.get_state()).get_state()
    np.savez(f, **state)
    return scene, p, eff, state


def thermal(scene, sim, p, mode: str):
    """The thermal coupling of `mode` on `sim` (None for the mechanics alone)."""
    from dem_thermal_effects import thermal as coupling_of

    return coupling_of(scene, sim, p, mode)


def timed(p, eff, state, n_steps: int, threads: int, threaded: bool, attach=None) -> dict:
    from dem.simulate import Simulation

    numba.set_num_threads(threads)
    sim = Simulation.from_state(p, eff, state, parallel=threaded)
    c = attach(sim) if attach else None
    sim.advance(200)  # compile and warm outside the timing
    k0 = c.wall_time_s if c else 0.0
    t = time.perf_counter()
    sim.advance(n_steps)
    wall = time.perf_counter() - t
    return {"wall_s": wall, "thermal_kernel_s": (c.wall_time_s - k0) if c else 0.0,
            "x_digest": float(np.sum(sim.beads.x * np.arange(1, sim.n + 1)[:, None]))}


def paper_threads(args, cache: Path) -> dict:
    scene, p, eff, state = rolling_paper_bed(cache)
    n_steps = int(round(args.seconds / p.dt))
    runs = [(m, t, par) for m in MODES for t, par in CONFIGS]
    rows = []
    for rep in range(args.repeats):
        k = rep % len(runs)
        for mode, threads, threaded in runs[k:] + runs[:k]:
            attach = (None if mode == "mechanics"
                      else (lambda sim, mode=mode: thermal(scene, sim, p, mode)))
            r = timed(p, eff, state, n_steps, threads, threaded, attach)
            rows.append({"mode": mode, "threads": threads, "repeat": rep, **r})
            print(rows[-1], file=sys.stderr)
    table = []
    for mode in MODES:
        med = {t: float(np.median([r["wall_s"] for r in rows
                                   if r["mode"] == mode and r["threads"] == t]))
               for t, _ in CONFIGS}
        ker = {t: float(np.median([r["thermal_kernel_s"] for r in rows
                                   if r["mode"] == mode and r["threads"] == t]))
               for t, _ in CONFIGS}
        same = len({r["x_digest"] for r in rows if r["mode"] == mode}) == 1
        table.append({"mode": mode, "wall_1_thread_s": med[1], "wall_2_threads_s": med[2],
                      "speedup": med[1] / med[2],
                      "us_per_step_1_thread": 1e6 * med[1] / n_steps,
                      "us_per_step_2_threads": 1e6 * med[2] / n_steps,
                      "thermal_share_1_thread": ker[1] / med[1],
                      "identical_positions": same})
    return {"beads": int(state["beads.x"].shape[0]), "time_step_s": p.dt, "steps": n_steps,
            "simulated_s": n_steps * p.dt, "repeats": args.repeats, "table": table,
            "rows": rows}


def size_threads(args, cache: Path) -> list:
    from coupling.dem_run.setup import initial_simulation
    from coupling.scene.load import load
    from coupling.statistics.calibrate import calibration_mechanics

    out = []
    for n in [int(x) for x in args.beads.split(",")]:
        scene = load(PAPER, [f"beads.count={n}", f"drum.length={40.0 * n / 500:g} mm"])
        p, eff = calibration_mechanics(scene)
        f = cache / f"settled_{n}.npz"
        if f.exists():
            with np.load(f) as z:
                state = dict(z)
        else:
            numba.set_num_threads(1)
            sim, _ = initial_simulation(scene, p, eff)
            state = sim.get_state()
            np.savez(f, **state)
        n_steps = max(200, int(round(4e6 / n)))  # ~0.3-0.7 s of wall per run
        walls = {1: [], 2: []}
        for rep in range(args.repeats):
            for threads, threaded in (CONFIGS if rep % 2 == 0 else CONFIGS[::-1]):
                walls[threads].append(timed(p, eff, state, n_steps, threads, threaded)["wall_s"])
        med = {t: float(np.median(w)) for t, w in walls.items()}
        out.append({"beads": n, "steps": n_steps,
                    "ns_per_bead_step_1_thread": 1e9 * med[1] / (n * n_steps),
                    "ns_per_bead_step_2_threads": 1e9 * med[2] / (n * n_steps),
                    "speedup": med[1] / med[2]})
        print(out[-1], file=sys.stderr)
    return out


BURN = "import time\nt = time.time()\nwhile time.time() - t < {s}:\n    sum(range(10000))\n"


def busy_machine(args, cache: Path) -> dict:
    """Mechanics of the rolling paper bed with one core taken by another process."""
    import subprocess

    scene, p, eff, state = rolling_paper_bed(cache)
    n_steps = int(round(args.seconds / p.dt))
    ways = (("serial", 1, False), ("threaded", 2, True), ("chosen", 2, None))
    walls = {w: [] for w, _, _ in ways}
    chosen = []
    burner = subprocess.Popen([sys.executable, "-c", BURN.format(s=3600)])
    try:
        time.sleep(1.0)
        for rep in range(args.repeats):
            k = rep % len(ways)
            for name, threads, threaded in ways[k:] + ways[:k]:
                from dem.simulate import Simulation

                numba.set_num_threads(threads)
                sim = Simulation.from_state(p, eff, state, parallel=threaded)
                sim.advance(200)
                t = time.perf_counter()
                sim.advance(n_steps)
                walls[name].append(time.perf_counter() - t)
                if threaded is None:
                    chosen.append(sim._chooser.summary())
                print(name, walls[name][-1], file=sys.stderr)
    finally:
        burner.kill()
    med = {w: float(np.median(v)) for w, v in walls.items()}
    return {"steps": n_steps, "repeats": args.repeats, "median_wall_s": med,
            "us_per_step": {w: 1e6 * v / n_steps for w, v in med.items()},
            "threaded_over_serial": med["threaded"] / med["serial"],
            "chosen_over_serial": med["chosen"] / med["serial"], "chosen_runs": chosen}


def seeds_side_by_side(S: float) -> dict:
    from coupling.scene.load import load
    from coupling.studies.seed_pool import run_seeds
    from coupling.studies.validate import thermal_dem, with_scaling

    scene = with_scaling(load(PAPER, ["effects.gas_conduction=true", "effects.radiation=true"]),
                         S)
    seeds = [scene.beads.seed + 1000, scene.beads.seed + 2000]
    max_process = 4 * 3600.0
    t = time.perf_counter()
    alone = {s: thermal_dem(scene, s, max_process) for s in seeds}
    one_after = time.perf_counter() - t
    t = time.perf_counter()
    pooled = run_seeds(thermal_dem, scene, seeds, max_process, None, lambda s, r: None)
    side = time.perf_counter() - t
    return {"S": S, "seeds": seeds, "one_after_the_other_wall_s": one_after,
            "side_by_side_wall_s": side, "throughput_gain": one_after / side,
            "per_seed_wall_s": {"one_after_the_other": [alone[s].wall_time_s for s in seeds],
                                "side_by_side": [pooled[s].wall_time_s for s in seeds]},
            "same_drying_end": all(alone[s].summary["drying_end_s"]
                                   == pooled[s].summary["drying_end_s"] for s in seeds),
            "drying_end_h": [alone[s].summary["drying_end_s"] / 3600 for s in seeds]}


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--repeats", type=int, default=5)
    ap.add_argument("--seconds", type=float, default=0.4, help="simulated seconds per run")
    ap.add_argument("--beads", default="125,250,500,1000,2000,4000")
    ap.add_argument("--json", default=None)
    ap.add_argument("--seeds", type=float, default=None, metavar="S",
                    help="only the seeds side by side, at this thermal time scaling")
    args = ap.parse_args(argv)
    if args.seeds is not None:
        bench_record.write("dem_threads_seeds", seeds_side_by_side(args.seeds), args.json)
        return 0
    if numba.config.NUMBA_NUM_THREADS < 2:
        raise SystemExit("dem_threads.py: needs 2 numba threads (unset NUMBA_NUM_THREADS)")
    cache = Path(tempfile.gettempdir()) / "lyodrum_dem_threads"
    cache.mkdir(exist_ok=True)
    from dem.simulate import PARALLEL_MIN_BEADS

    figures = {"threading_layer": None, "paper": paper_threads(args, cache),
               "by_beads": size_threads(args, cache),
               "busy_machine": busy_machine(args, cache),
               "parallel_min_beads": PARALLEL_MIN_BEADS}
    figures["threading_layer"] = numba.threading_layer()
    bench_record.write("dem_threads", figures, args.json)
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
