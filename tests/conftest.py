"""Suite-wide settings and fixtures.

Hypothesis runs derandomized (a fixed seed per test), so CI sees the same examples as the last
local run; `HYPOTHESIS_PROFILE=explore` draws fresh random examples to hunt for new cases."""
import os

import pytest
from hypothesis import settings

from tests.common import small_scene

# Under pytest-xdist the workers already fill the cores: one numba thread each, else each
# worker's threads wait on the others' (dem.threads). Tests of the threaded step raise the count
# themselves (numba.config.NUMBA_NUM_THREADS stays the cores; setting it in the environment
# once numba is loaded is refused at its next compile).
if os.environ.get("PYTEST_XDIST_WORKER"):
    import numba

    numba.set_num_threads(1)

settings.register_profile("ci", derandomize=True, print_blob=True)
settings.register_profile("explore", derandomize=False, print_blob=True)
settings.load_profile(os.environ.get("HYPOTHESIS_PROFILE", "ci"))


@pytest.fixture(scope="module")
def settled_bed():
    """The small bed filled and settled (mechanics only): (scene, params, effects, state) to
    start thermal runs from with `Simulation.from_state`."""
    from coupling.dem_run.setup import initial_simulation, mechanics

    scene = small_scene()
    p, eff = mechanics(scene)
    sim, _ = initial_simulation(scene, p, eff)
    return scene, p, eff, sim.get_state()
# The calibration cache (coupling.statistics.cache) must never be the user's: a folder of the
# session for processes started once (Dask workers of module fixtures), one per test otherwise.
import tempfile  # noqa: E402

import pytest  # noqa: E402

os.environ["LYODRUM_CACHE_DIR"] = tempfile.mkdtemp(prefix="lyodrum-test-cache-")


@pytest.fixture(autouse=True)
def _calibration_cache(tmp_path_factory, monkeypatch):
    monkeypatch.setenv("LYODRUM_CACHE_DIR", str(tmp_path_factory.mktemp("calibration-cache")))
