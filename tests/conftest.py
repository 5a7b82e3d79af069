"""Suite-wide settings.

Hypothesis runs derandomized (a fixed seed per test), so CI sees the same examples as the last
local run; `HYPOTHESIS_PROFILE=explore` draws fresh random examples to hunt for new cases."""
import os

from hypothesis import settings

settings.register_profile("ci", derandomize=True, print_blob=True)
settings.register_profile("explore", derandomize=False, print_blob=True)
settings.load_profile(os.environ.get("HYPOTHESIS_PROFILE", "ci"))
