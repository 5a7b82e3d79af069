"""Suite-wide settings.

Hypothesis runs derandomized (a fixed seed per test), so CI sees the same examples as the last
local run; `HYPOTHESIS_PROFILE=explore` draws fresh random examples to hunt for new cases."""
import os

from hypothesis import settings

settings.register_profile("ci", derandomize=True, print_blob=True)
settings.register_profile("explore", derandomize=False, print_blob=True)
settings.load_profile(os.environ.get("HYPOTHESIS_PROFILE", "ci"))


# The calibration cache (coupling.calibration_cache) must never be the user's: a folder of the
# session for processes started once (Dask workers of module fixtures), one per test otherwise.
import tempfile  # noqa: E402

import pytest  # noqa: E402

os.environ["LYODRUM_CACHE_DIR"] = tempfile.mkdtemp(prefix="lyodrum-test-cache-")


@pytest.fixture(autouse=True)
def _calibration_cache(tmp_path_factory, monkeypatch):
    monkeypatch.setenv("LYODRUM_CACHE_DIR", str(tmp_path_factory.mktemp("calibration-cache")))
