"""DEM seeds side by side (coupling.studies.seed_pool)."""
import numpy as np
import pandas as pd
import pytest

from coupling.errors import InputError
from coupling.studies import seed_pool
from coupling.studies.validate import thermal_dem
from tests.common import small_scene


def test_seeds_side_by_side_are_the_seeds_one_after_the_other():
    """Two seeds of the small bed in two worker processes (one numba thread each): each run is
    the run this process makes of that seed, bit for bit, and each is handed over as it ends."""
    if seed_pool.cores() < 2:
        pytest.skip("one core")
    scene = small_scene()
    seeds = [11, 12]
    finished = []
    runs = seed_pool.run_seeds(scene, seeds, 2e5, None, lambda s, r: finished.append(s))
    assert sorted(finished) == seeds and sorted(runs) == seeds
    alone = thermal_dem(scene, 12, 2e5, progress=False)
    pd.testing.assert_frame_equal(runs[12].beads, alone.beads)
    pd.testing.assert_frame_equal(runs[12].ts, alone.ts)
    assert runs[12].summary["drying_end_s"] == alone.summary["drying_end_s"]
    # two seeds, two beds: not the same run twice
    assert not np.array_equal(runs[11].beads["drying_time_s"], runs[12].beads["drying_time_s"])


def test_a_worker_bad_input_error_reaches_the_caller_as_itself():
    """A seed whose bed blows up (a time step far above the stable one) is exit 2 with its one
    line in a worker: the caller gets that InputError, not a broken pool."""
    if seed_pool.cores() < 2:
        pytest.skip("one core")
    scene = small_scene("dem.time_step=2e-3 s")
    with pytest.raises(InputError):
        seed_pool.run_seeds(scene, [11, 12], 2e5, None, lambda s, r: None)


def test_one_core_runs_the_seeds_here(monkeypatch):
    monkeypatch.setattr(seed_pool, "cores", lambda: 1)
    import coupling.studies.validate as validate_mod

    monkeypatch.setattr(validate_mod, "thermal_dem", lambda scene, seed, *a, **k: seed * 2)
    done = []
    assert seed_pool.run_seeds(None, [1, 2], 1.0, None, lambda s, r: done.append((s, r))) \
        == {1: 2, 2: 4}
    assert done == [(1, 2), (2, 4)]
