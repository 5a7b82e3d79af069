"""DEM speed: lyodrum against LIGGGHTS 3.8 on the paper drum, one core, interleaved.

    .venv/bin/python benchmarks/dem_speed.py [--repeats 3]
        [--liggghts /tmp/lig] [--no-liggghts] [--scaling 500,2000,5000,20000,100000] [--json F]

Scene: the anchor's (the LIGGGHTS 3.8 reference case): 500 beads, 5 mm, 84.5 mg, nu 0.4, e 0.5,
mu 0.5, mu_r 0.01 (bead-bead and bead-wall, caps included), steel wall 200 GPa / 0.3,
drum 120 mm x 40 mm at 6 rpm, gravity. Cases (a) E = 25 MPa, dt = 2.0055e-5 s and
(b) E = 25 GPa, dt = 6.342e-7 s.

lyodrum: fill + settle (0.5 s) + one revolution at E = 25 MPa (cached in /tmp); (b) starts
from that bed with 5000 steps of viscous damping gamma = 0.0845 kg/s (v *= exp(-gamma dt/m)
per step, as the anchor's `fix viscous`) and 5000 free steps; each timed run is 5000 untimed
steps then 50,000 timed steps (the anchor's `in.speed`), particle-steps/s = 500 x 50,000 /
wall time of the compiled steps. LIGGGHTS: `in.speed` from a copy of the anchor folder
(needs post/rot_E25e6_cf0.5.data from in.fill), particle-steps/s from its last "Loop time".
Runs alternate lyodrum / LIGGGHTS so both see the same machine load (the machine is shared).

Also: compile time cold (empty NUMBA_CACHE_DIR) and cached (second process), the cost of
rolling friction (variant without it, same state), and the cost per bead-step from 500 to
100,000 beads in drums scaled by (N/500)^(1/3) (same filling degree), each bed three ways side
by side: beads in insertion order on one thread, in spatial order (`dem.reorder`) on one
thread, and in spatial order on every core (numba threads). Beds are made once (fill, settle,
0.3 s of rotation; ~25 min at 100,000 beads) and cached in the temporary folder.
"""
from __future__ import annotations

import argparse
import json
import math
import os
import re
import statistics
import subprocess
import sys
import tempfile
import time
from pathlib import Path

import bench_record  # noqa: E402  (a sibling: scripts run as benchmarks/X.py)

import numba  # noqa: E402
import numpy as np  # noqa: E402

from dem.effects import Effects  # noqa: E402
from dem.fill import fill_and_settle  # noqa: E402
from dem.params import MechParams  # noqa: E402
from dem.simulate import Simulation  # noqa: E402

OMEGA = 2 * math.pi / 10.0  # 6 rpm
DT = {"a": 2.0055e-5, "b": 6.342e-7}
E = {"a": 25e6, "b": 25e9}
CACHE = Path(tempfile.gettempdir()) / "lyodrum_bench_bed_E25e6.npz"


def params(case: str, **kw) -> MechParams:
    base = dict(bead_radius=2.5e-3, dry_mass=84.5e-6, water_content=0.0, youngs_modulus=E[case],
                poisson_ratio=0.4, restitution=0.5, friction=0.5, rolling_friction=0.01,
                drum_radius=0.06, drum_length=0.04, drum_speed=OMEGA, time_step=DT[case])
    base.update(kw)
    return MechParams(**base)


def rotating_bed(p: MechParams, n: int, seed: int, t_rot: float) -> dict:
    bed = fill_and_settle(p, Effects(), n, seed, t_min=0.5, t_max=1.0)
    sim = Simulation(p, Effects(), bed.beads, bed.contacts)
    sim.run_for(t_rot)
    return sim.get_state()


def soft_bed() -> dict:
    if CACHE.exists():
        return dict(np.load(CACHE))
    state = rotating_bed(params("a"), 500, 1, 10.0)
    np.savez(CACHE, **state)
    return state


def lyodrum_run(case: str, state: dict, effects=Effects(), n_timed=50_000) -> float:
    p = params(case)
    sim = Simulation.from_state(p, effects, {**state, "t0": 0.0, "step": 0})
    if case == "b":
        factor = math.exp(-0.0845 * p.time_step / p.bead_mass)
        for _ in range(5000):
            sim.advance(1)
            sim.beads.v *= factor
        sim.advance(5000)
    sim.advance(5000)
    sim.wall_time_s = 0.0
    s0 = sim.step
    sim.advance(n_timed)
    return sim.n * (sim.step - s0) / sim.wall_time_s


def liggghts_run(case: str, folder: Path) -> float:
    args = ["-var", "E", "25e6" if case == "a" else "25e9", "-var", "dtfrac", "0.2",
            "-var", "nrelax", "5000", "-var", "nfree", "5000", "-var", "nrun", "50000"]
    if case == "b":
        args += ["-var", "gamma", "0.0845"]
    out = subprocess.run(["liggghts", "-echo", "none", "-log", "none", "-in", "in.speed", *args],
                         cwd=folder, capture_output=True, text=True, timeout=600).stdout
    loops = re.findall(r"Loop time of ([0-9.eE+-]+) on 1 procs for (\d+) steps with (\d+) atoms", out)
    t, steps, atoms = loops[-1]
    return int(atoms) * int(steps) / float(t)


def compile_times() -> dict:
    """Seconds from a fresh interpreter to the first step: cold (empty cache) and cached."""
    code = ("import time; t=time.perf_counter(); "
            "from dem.params import MechParams; from dem.effects import Effects; "
            "from dem.fill import place; from dem.simulate import Simulation; "
            "p=MechParams(bead_radius=2.5e-3, dry_mass=84.5e-6, stiffness_scaling=1e-3, drum_speed=0.6); "
            "s=Simulation(p, Effects(), place(p, [[0, -0.05, 0]])); s.advance(1); "
            "print(time.perf_counter()-t)")
    with tempfile.TemporaryDirectory() as d:
        env = {**os.environ, "NUMBA_CACHE_DIR": d}
        cold = float(subprocess.run([sys.executable, "-c", code], env=env, capture_output=True,
                                    text=True, check=True).stdout.split()[-1])
        cached = float(subprocess.run([sys.executable, "-c", code], env=env, capture_output=True,
                                      text=True, check=True).stdout.split()[-1])
    return {"cold_s": cold, "cached_s": cached}


def scaled_bed(n: int) -> tuple[MechParams, dict, float]:
    """The rotating bed of n beads in the scaled drum (cached): (params, state, seconds to
    make it, 0 when cached)."""
    s = (n / 500) ** (1 / 3)
    p = params("a", drum_radius=0.06 * s, drum_length=0.04 * s)
    cache = Path(tempfile.gettempdir()) / f"lyodrum_bench_bed_{n}.npz"
    if cache.exists():
        return p, dict(np.load(cache)), 0.0
    t = time.perf_counter()
    state = rotating_bed(p, n, 1, 0.3)
    np.savez(cache, **state)
    return p, state, time.perf_counter() - t


def scaling(sizes, repeats=3, threads=None) -> list[dict]:
    """ns per bead-step per bed and way (median of `repeats` interleaved runs of ~4e6
    bead-steps each). `threads` > 1 adds the spatial order on that many threads (on a loaded
    machine threads wait for each other at every loop's end: measure them alone)."""
    ways = {"insertion_order_1_thread": (False, 1), "spatial_order_1_thread": (True, 1)}
    if threads and threads > 1:
        ways[f"spatial_order_{threads}_threads"] = (True, threads)
    rows = []
    for n in sizes:
        p, state, prep = scaled_bed(n)
        steps = max(400, 4_000_000 // n)
        runs: dict[str, list[float]] = {k: [] for k in ways}
        for rep in range(repeats + 1):  # the first round compiles / loads the caches
            for name, (sort, nt) in ways.items():
                numba.set_num_threads(nt)
                sim = Simulation.from_state(p, Effects(), {k: v for k, v in state.items()
                                                            if k != "order"},
                                            sort=sort, parallel=nt > 1)
                sim.advance(20)
                sim.wall_time_s, s0 = 0.0, sim.step
                sim.advance(steps)
                if rep:
                    runs[name].append(1e9 * sim.wall_time_s / (n * (sim.step - s0)))
        med = {k: statistics.median(v) for k, v in runs.items()}
        multi = [k for k in ways if ways[k][1] > 1]
        row = {"beads": n, "drum_diameter_m": 2 * p.drum_radius,
               "drum_length_m": p.drum_length, "pairs_listed": int(len(sim.contacts.pair_i)),
               "steps_per_run": steps, "prepare_s": prep, "load": os.getloadavg()[0],
               "ns_per_bead_step": med, "runs_ns": runs,
               "particle_steps_per_s": {k: 1e9 / v for k, v in med.items()},
               "sort_gain": med["insertion_order_1_thread"] / med["spatial_order_1_thread"],
               "thread_speedup": (med["spatial_order_1_thread"] / med[multi[0]]
                                  if multi else None)}
        rows.append(row)
        print(f"scaling {n}: " + ", ".join(f"{k} {v:.0f} ns" for k, v in med.items())
              + f"; sort x{row['sort_gain']:.2f}, threads x{row['thread_speedup'] or 1:.2f}",
              flush=True)
    numba.set_num_threads(1)
    return rows


def main() -> int:
    ap = argparse.ArgumentParser()
    ap.add_argument("--repeats", type=int, default=3)
    ap.add_argument("--liggghts", type=Path, default=Path("/tmp/lig"))
    ap.add_argument("--no-liggghts", action="store_true")
    ap.add_argument("--scaling", default="500,2000,5000,20000,100000")
    ap.add_argument("--only-scaling", action="store_true", help="skip the LIGGGHTS comparison")
    ap.add_argument("--threads", type=int, default=numba.config.NUMBA_NUM_THREADS,
                    help="thread count of the threaded way in the bead-count table (1: none)")
    ap.add_argument("--json", type=Path, default=None, help="default benchmarks/results/dem_speed.json")
    a = ap.parse_args()

    out: dict = {"machine": f"{os.cpu_count()} cores, shared with other jobs (load average "
                            f"at start {os.getloadavg()[0]:.1f})", "runs": []}
    numba.set_num_threads(1)  # the comparison with LIGGGHTS is one core each
    if a.only_scaling:
        out["scaling"] = scaling([int(s) for s in a.scaling.split(",") if s], a.repeats, a.threads)
        bench_record.write("dem_speed_scaling", out, a.json)
        return 0
    state = soft_bed()
    lyodrum_run("a", state, n_timed=1000)  # warm-up: compile / load cache
    use_lig = not a.no_liggghts and (a.liggghts / "post" / "rot_E25e6_cf0.5.data").exists()
    for rep in range(a.repeats):
        for case in ("a", "b"):
            row = {"repeat": rep, "case": case, "load_before": os.getloadavg()[0],
                   "lyodrum": lyodrum_run(case, state)}
            if use_lig:
                row["liggghts"] = liggghts_run(case, a.liggghts)
                row["ratio"] = row["lyodrum"] / row["liggghts"]
            out["runs"].append(row)
            print(json.dumps(row), flush=True)
    summary = {}
    for case in ("a", "b"):
        rows = [r for r in out["runs"] if r["case"] == case]
        summary[case] = {k: statistics.median(r[k] for r in rows)
                         for k in ("lyodrum", "liggghts", "ratio") if k in rows[0]}
    out["median"] = summary
    out["rolling_friction_cost"] = {
        "with": statistics.median(lyodrum_run("a", state, Effects(), 20000) for _ in range(3)),
        "without": statistics.median(lyodrum_run("a", state, Effects(rolling_friction=False), 20000)
                                     for _ in range(3))}
    out["compile"] = compile_times()
    sizes = [int(s) for s in a.scaling.split(",") if s]
    out["scaling"] = scaling(sizes, a.repeats, a.threads) if sizes else []
    out["load_at_end"] = os.getloadavg()[0]
    print(json.dumps({k: out[k] for k in ("median", "rolling_friction_cost", "compile")}, indent=1))
    bench_record.write("dem_speed", out, a.json)
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
