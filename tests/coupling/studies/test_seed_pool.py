"""DEM seeds side by side (coupling.studies.seed_pool)."""
import numpy as np
import pandas as pd
import pytest

from coupling.errors import InputError
from coupling.studies import seed_pool
from coupling.studies.validate import thermal_dem
from tests.common import small_scene


#: a command whose main module loads numba, as `python -m cli` does: spawn imports it again in
#: every worker (with NUMBA_NUM_THREADS of the environment), before the worker's initializer
MAIN = """import numba
import pickle
import sys

if __name__ == "__main__":
    from coupling.studies import seed_pool
    from tests.common import small_scene

    done = []
    from coupling.studies.validate import thermal_dem

    runs = seed_pool.run_seeds(thermal_dem, small_scene(), [11, 12], 2e5, None,
                               lambda s, r: done.append(s))
    pickle.dump((done, runs), open(sys.argv[1], "wb"))
"""


def test_seeds_side_by_side_are_the_seeds_one_after_the_other(tmp_path):
    """Two seeds of the small bed in two worker processes (one numba thread each), started by
    a command that runs on two threads: each run is the run this process makes of that seed,
    bit for bit, and each is handed over as it ends."""
    import os
    import pickle
    import subprocess
    import sys

    from tests.common import ROOT

    if seed_pool.cores() < 2:
        pytest.skip("one core")
    script = tmp_path / "main.py"
    script.write_text(MAIN)
    env = {**os.environ, "NUMBA_NUM_THREADS": "2", "PYTHONPATH": str(ROOT)}
    p = subprocess.run([sys.executable, str(script), str(tmp_path / "runs.pkl")], cwd=ROOT,
                       env=env, capture_output=True, text=True, timeout=600)
    assert p.returncode == 0, p.stderr[-2000:]
    finished, runs = pickle.loads((tmp_path / "runs.pkl").read_bytes())
    assert sorted(finished) == [11, 12] and sorted(runs) == [11, 12]
    alone = thermal_dem(small_scene(), 12, 2e5, progress=False)
    pd.testing.assert_frame_equal(runs[12].beads, alone.beads)
    pd.testing.assert_frame_equal(runs[12].ts, alone.ts)
    assert runs[12].summary["wall_heat_J"] == alone.summary["wall_heat_J"]
    # two seeds, two beds: not the same run twice
    assert not np.array_equal(runs[11].beads["X"], runs[12].beads["X"])


def test_a_worker_bad_input_error_reaches_the_caller_as_itself():
    """A seed whose bed blows up (a time step far above the stable one) is exit 2 with its one
    line in a worker: the caller gets that InputError, not a broken pool."""
    if seed_pool.cores() < 2:
        pytest.skip("one core")
    scene = small_scene("dem.time_step=2e-3 s")
    with pytest.raises(InputError):
        seed_pool.run_seeds(thermal_dem, scene, [11, 12], 2e5, None, lambda s, r: None)


def fake_run(scene, seed, max_process, every=None):
    return seed * 2


def test_one_core_runs_the_seeds_here(monkeypatch):
    monkeypatch.setattr(seed_pool, "cores", lambda: 1)
    done = []
    assert seed_pool.run_seeds(fake_run, None, [1, 2], 1.0, None,
                               lambda s, r: done.append((s, r))) == {1: 2, 2: 4}
    assert done == [(1, 2), (2, 4)]


def stoppable_run(scene, seed, max_process, every=None, checkpoint=None):
    """Seed 1 ends at once; seed 2 runs until its stop request, then 'saves its checkpoint' (a
    marker file) and returns interrupted, as `thermal_dem` does between two chunks."""
    import time

    from coupling import interrupts

    if seed == 1:
        return "done"
    with interrupts.deferred():
        while not interrupts.requested():
            time.sleep(0.01)
    checkpoint.mkdir(parents=True, exist_ok=True)
    (checkpoint / "saved").write_text("saved at the stop request")
    raise KeyboardInterrupt


def test_ctrl_c_lets_the_running_seeds_save_their_checkpoints(tmp_path):
    """Ctrl-C in the parent (here: while it stores the first finished seed) stops the seed still
    running through the shared stop event: it saves and returns, and the parent goes on with
    KeyboardInterrupt well before the grace period's kill."""
    import time

    if seed_pool.cores() < 2:
        pytest.skip("one core")

    def on_done(seed, result):
        raise KeyboardInterrupt

    t = time.monotonic()
    with pytest.raises(KeyboardInterrupt):
        seed_pool.run_seeds(stoppable_run, None, [1, 2], 1.0, None, on_done,
                            checkpoint_of=lambda seed: tmp_path / f"seed{seed}")
    assert (tmp_path / "seed2" / "saved").exists()
    assert time.monotonic() - t < seed_pool.STOP_GRACE_S


def slot_run(scene, seed, max_process, every=None):
    import os
    import time

    time.sleep(1.0)  # long enough that both workers take a seed
    return os.getpid(), seed_pool.worker_slot()


def test_each_worker_has_its_own_progress_line():
    """Each worker's index (its bar's tqdm position) is its own: two workers, two lines."""
    if seed_pool.cores() < 2:
        pytest.skip("one core")
    assert seed_pool.worker_slot() is None  # outside a pool: tqdm's default line
    runs = seed_pool.run_seeds(slot_run, None, [1, 2], 1.0, None, lambda s, r: None)
    by_pid = {pid: slot for pid, slot in runs.values()}
    assert set(by_pid.values()) <= {0, 1}
    assert len(set(by_pid.values())) == len(by_pid)  # another process, another line
