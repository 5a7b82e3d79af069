"""What does one thermal DEM update cost, before and after the two kernels became one?

    .venv/bin/python benchmarks/thermal_update_cost.py [--before REV] [--updates 400]
        [--repeats 7] [--json benchmarks/results/thermal_update_cost.json]

The paper scene's bed (500 beads, fill and settle of `scenes/paper_drum.toml`, ~1-2 min), its
thermal coupling as `lyodrum dem` builds it, and the contacts held: the same updates are timed
with today's kernel (`dem.thermal.conduction.make_thermal_update`, called through
`ThermalCoupling.update` as a run calls it) and with the kernels of commit `--before` (the paper's
`dem/thermal/conduction.py` and the paths' `dem/thermal/paths.py`, read with `git show` and
called with their positional arguments as that commit's coupling called them), interleaved, on
copies of one thermal state. Variants: the paper's effects, and the paper's plus the gas gap.
Cost per update includes the Python call (the dispatch of the arguments); per mechanical step is
that over the `n_th` steps between updates; wall time and CPU time of the process (the latter
less sensitive to a loaded machine), the order of the two alternating between repeats. Both
kernels must leave the state bit for bit equal (`identical`). Runs ~3-5 min on 2 cores.
"""
from __future__ import annotations

import argparse
import importlib.util
import json
import statistics
import subprocess
import sys
import tempfile
import time
from pathlib import Path

import numpy as np
from bench_record import write

from coupling.dem_run.setup import initial_simulation, mechanics
from coupling.dem_run.thermal import setup_thermal
from coupling.scene.load import load

ROOT = Path(__file__).resolve().parents[1]
BEFORE = "674eb5c"  # the last commit with two thermal kernels


def _git(*args) -> str:
    return subprocess.run(["git", *args], cwd=ROOT, check=True, capture_output=True,
                          text=True).stdout


def _module_at(rev: str, path: str, name: str, tmp: Path, imports=()):
    """The module `path` as it was at commit `rev`, imported under `name`; its imports resolve
    against today's tree, except the `(old, new)` text replacements `imports` (the modules of
    that commit that today's tree no longer has in that form)."""
    text = _git("show", f"{rev}:{path}")
    for old, new in imports:
        text = text.replace(old, new)
    f = tmp / f"{name}.py"
    f.write_text(text)
    spec = importlib.util.spec_from_file_location(name, f)
    mod = importlib.util.module_from_spec(spec)
    sys.modules[name] = mod
    spec.loader.exec_module(mod)
    return mod


def _old_call(kernel, gas: bool, coupling, sim):
    """The call of commit BEFORE's coupling (`dem/thermal/run.py` there)."""
    c, b = sim.contacts, sim.beads
    if not gas:
        def call(t, dt):
            st = coupling.state
            kernel(coupling.law, coupling.tp, st.T, st.X, st.wall_heat, st.drying_time,
                   st.primary_time, c.pair_i, c.pair_j, c.pair_F_n, c.wall_F_n, b.radius, t, dt)
        return call
    pa = coupling.paths

    def call(t, dt):  # the gas list kept on the coupling, as today's call keeps it
        st = coupling.state
        coupling.near_i, coupling.near_j, st.touch_keys = kernel(
            coupling.law, coupling.tp, pa.pp, pa.table, st.T, st.X, st.wall_heat, st.path_heat,
            st.drying_time, st.primary_time, c.pair_i, c.pair_j, c.pair_F_n, c.wall_F_n,
            b.radius, b.x, b.v, b.mass, coupling.near_i, coupling.near_j, coupling.near_ref,
            st.touch_keys, st.touch_wall, t, dt)
    return call


def _timed(call, coupling, start, n_updates, dt):
    """(wall, CPU) seconds per update and the state reached."""
    coupling.state = start.copy()
    t0, c0 = time.perf_counter(), time.process_time()
    for m in range(n_updates):
        call(m * dt, dt)
    return ((time.perf_counter() - t0) / n_updates, (time.process_time() - c0) / n_updates,
            coupling.state)


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--before", default=BEFORE)
    ap.add_argument("--updates", type=int, default=400)
    ap.add_argument("--repeats", type=int, default=7)
    ap.add_argument("--json", default=None, help="result file (default results/thermal_update_cost.json)")
    args = ap.parse_args()
    base = load(ROOT / "scenes/paper_drum.toml")
    params, eff = mechanics(base)
    t_fill = time.perf_counter()
    sim, _ = initial_simulation(base, params, eff)
    t_fill = time.perf_counter() - t_fill
    out = {"before": args.before, "updates": args.updates, "repeats": args.repeats,
           "beads": sim.n, "touching_pairs": int(np.count_nonzero(sim.contacts.pair_F_n > 0)),
           "wall_contacts": int(np.count_nonzero(sim.contacts.wall_F_n[:, 0] > 0)),
           "fill_wall_s": t_fill, "variants": {}}
    with tempfile.TemporaryDirectory() as tmp:
        old_conduction = _module_at(args.before, "dem/thermal/conduction.py",
                                    "before_conduction", Path(tmp))
        old_collisional = _module_at(  # (its effusivity moved to the bead law)
            args.before, "dem/thermal/collisional.py", "before_collisional", Path(tmp),
            [("from reduced.heat_paths import", "from reduced.bead import")])
        old_paths = _module_at(
            args.before, "dem/thermal/paths.py", "before_paths", Path(tmp),
            [("from dem.thermal.collisional import", f"from {old_collisional.__name__} import")])
        for variant, sets in (("paper", []), ("paper+gas", ["effects.gas_conduction=true"])):
            scene = load(ROOT / "scenes/paper_drum.toml", sets)
            run = setup_thermal(scene, sim, params, 10.0)
            coupling = run.coupling
            gas = bool(sets)
            sw = coupling.switches
            old_kernel = (old_paths.make_paths_update(*sw, True, False, False) if gas
                          else old_conduction.make_thermal_update(*sw))
            old = _old_call(old_kernel, gas, coupling, sim)
            start = coupling.state.copy()
            dt = coupling.n_th * sim.dt

            def new(t, dt_, c=coupling):
                c.update(sim, t, dt_)

            for call in (old, new):  # compile (or load) and warm up
                _timed(call, coupling, start, 3, dt)
            times = {"before": [], "after": []}
            cpu = {"before": [], "after": []}
            for r in range(args.repeats):
                order = (("before", old), ("after", new))
                for key, call in order if r % 2 == 0 else order[::-1]:
                    coupling.near_i = np.zeros(0, np.int64)  # the gas list: built anew
                    coupling.near_j = np.zeros(0, np.int64)
                    coupling.near_ref = np.full((sim.n, 3), np.nan)
                    s, c_s, state = _timed(call, coupling, start, args.updates, dt)
                    times[key].append(s)
                    cpu[key].append(c_s)
                    if key == "before":
                        ref = state
                    else:
                        now = state
            same = all(np.array_equal(getattr(ref, k), getattr(now, k), equal_nan=True)
                       for k in ("T", "X", "wall_heat", "path_heat", "drying_time",
                                 "primary_time"))
            med = {k: statistics.median(v) for k, v in times.items()}
            med_cpu = {k: statistics.median(v) for k, v in cpu.items()}
            out["variants"][variant] = {
                "kernel_before": old_kernel.py_func.__name__,
                "kernel_after": coupling.kernel.py_func.__name__, "n_th": coupling.n_th,
                "update_us_median": {k: 1e6 * v for k, v in med.items()},
                "update_us_runs": {k: [round(1e6 * x, 2) for x in v] for k, v in times.items()},
                "per_mechanical_step_us_median": {k: 1e6 * v / coupling.n_th
                                                  for k, v in med.items()},
                "update_cpu_us_median": {k: 1e6 * v for k, v in med_cpu.items()},
                "update_cpu_us_runs": {k: [round(1e6 * x, 2) for x in v] for k, v in cpu.items()},
                "ratio_after_over_before": med["after"] / med["before"],
                "cpu_ratio_after_over_before": med_cpu["after"] / med_cpu["before"],
                "identical": bool(same)}
            print(variant, json.dumps(out["variants"][variant]), flush=True)
    write("thermal_update_cost", out, args.json)


if __name__ == "__main__":
    main()
