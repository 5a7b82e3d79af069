"""Paths and small scenes shared by the test modules (the fixtures are in tests/conftest.py)."""
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
PAPER = ROOT / "scenes" / "paper_drum.toml"
VALIDATE_SMALL = ROOT / "scenes" / "validate_small.toml"

#: the paper scene cut to 40 beads in a 50 x 15 mm drum at 30 rpm: a tumbling bed whose DEM
#: costs seconds per simulated second (the statistics' mechanics differ: the reduced model on
#: it needs `reduced.allow_other_mechanics=true`)
SMALL_BED = ("beads.count=40", "drum.diameter=50 mm", "drum.length=15 mm", "drum.speed=30 rpm")


def cli_env() -> dict[str, str]:
    """The environment of a `lyodrum` subprocess started by a test: under pytest-xdist one numba
    thread, as the workers themselves run (tests/conftest.py), so that its parallel kernels do
    not wait on the other workers' cores (each prange chunk waits for the slowest thread); else
    the test's own environment. Tests of the threaded paths set the count themselves."""
    import os

    env = dict(os.environ)
    if os.environ.get("PYTEST_XDIST_WORKER"):
        env["NUMBA_NUM_THREADS"] = "1"
    return env


def set_options(items) -> list[str]:
    """`--set` options of the command line for scene overrides KEY=VALUE."""
    return [a for s in items for a in ("--set", s)]


def small_scene(*extra, S=3e5):
    """The small bed at thermal time scaling S (its 40 beads dry within seconds simulated)."""
    from coupling.scene.load import load

    return load(PAPER, [*SMALL_BED, f"dem.thermal_time_scaling={S:g}",
                        "process.duration=120000 s", *extra])


def continued_thermal_run(scene, settled, sim_s: float, cut_s: float):
    """A thermal run of the settled bed to `sim_s` simulated seconds, stopped 7 steps after
    `cut_s` (off any thermal update or output step), its simulation and sampler pickled, both
    rebuilt from the pickles and run on to the end: the (simulation, run) at the end, to compare
    with the uninterrupted run bit for bit."""
    import pickle

    from coupling.dem_run.thermal import setup_thermal
    from dem.observers import run_observed
    from dem.simulate import Simulation

    _, p, eff, st0 = settled
    sim = Simulation.from_state(p, eff, st0)
    run = setup_thermal(scene, sim, p, sim_s)
    run_observed(sim, int(round(cut_s / sim.dt)) + 7, [run.sampler])
    saved = pickle.dumps(sim.get_state()), pickle.dumps(run.sampler.get_state())
    sim2 = Simulation.from_state(p, eff, pickle.loads(saved[0]))
    run2 = setup_thermal(scene, sim2, p, sim_s)
    run2.sampler.set_state(pickle.loads(saved[1]))
    run_observed(sim2, int(round(sim_s / sim2.dt)), [run2.sampler])
    run2.sampler.finish(sim2)
    return sim2, run2
