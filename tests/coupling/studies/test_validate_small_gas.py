"""The validation in CI on validate_small with the gas gap and radiation at S = 100 (its own file
so that pytest-xdist's --dist loadfile can run it beside `test_validate_small.py`, the suite's
two longest tests: ~3 min each)."""

import pytest

from coupling.commands.validate import end_tolerance, verdict
from coupling.statistics.file import read_statistics
from coupling.scene.load import load
from coupling.studies.validate import validate
from tests.common import ROOT


@pytest.mark.slow
def test_reduced_model_matches_thermal_dem_at_low_S_with_every_heat_path_of_the_gas():
    """The small scene at 0.5 mbar with the gas gap and radiation on (a batch dries in ~1.3 h)
    at S = 100, where `validate` holds the drying ends to 3 % (docs/validation.md §5). Measured
    2026-12-21 (load ~4, 224 s of DEM for 3 seeds): drying end DEM 1.316 h vs reduced +0.5 %,
    primary +0.8 %, max |dX_mean| 0.0009, max |dT_mean| 0.30 K, envelopes 0.002 / 0.009."""
    scene = load(ROOT / "scenes" / "validate_small.toml",
                 ["effects.gas_conduction=true", "effects.radiation=true"])
    stats = read_statistics(ROOT / "scenes" / "validate_small.stats.json")
    out = validate(scene, S=100.0, stats=stats, n_seeds=3, log=lambda msg: None, mode="replay")
    ok = verdict(out)
    summary = {k: out[k] for k in ("drying_end_rel_error", "primary_drying_end_rel_error",
                                   "max_abs_dX_mean", "max_abs_dT_mean_K", "max_abs_dX_min",
                                   "max_abs_dX_max", "drying_end_dem_rel_se")}
    assert end_tolerance(100.0) == 0.03
    assert all(ok.values()), (ok, summary)
    assert out["dem_energy_closure"] < 1e-6
