"""The validation in CI: the reduced model, parameterised only by the contact statistics of a
mechanics-only DEM run (`scenes/validate_small.stats.json`, written by `lyodrum calibrate`
through `validate`'s calibration of `scenes/validate_small.toml`), against full thermal DEM of
the same scene at the same thermal time scaling S, three DEM seeds, with the tolerances of
`validate`. At S = 12800 (twice what `validate --budget 10min` chose for this scene on this
machine, to halve the suite's longest test) the DEM's 5 mm beads see only ~6.5 drum
revolutions of contacts before they are dry, the hard regime for a reduced model (docs/model.md
§6), which the reduced model meets by replaying the calibration window's recorded contacts
(`reduced.network`). Measured 2026-12-25 with the shipped statistics (55 s calibration):
drying end +1.6 %, primary +1.5 %, max |dX_mean| 0.0010, max |dT_mean| 0.43 K, X_min/X_max
envelopes 0.012/0.031 (the DEM seeds' own SE of X_max 0.021); at S = 6400 (2026-12-15) -2.5 %,
+2.8 %, 0.0010, 0.44 K, 0.010/0.027 (SE 0.014).
Wall times are not asserted here (a cold numba cache is part of the reduced run's wall time in
CI); they are in docs/validation.md and benchmarks/README.md."""

import pytest

from coupling.commands.validate import TOLERANCES, verdict
from coupling.scene.load import load
from coupling.statistics.file import read_statistics
from coupling.studies.validate import validate
from tests.common import ROOT



@pytest.mark.slow
def test_reduced_model_matches_thermal_dem_on_the_small_scene():
    scene = load(ROOT / "scenes" / "validate_small.toml")
    stats = read_statistics(ROOT / "scenes" / "validate_small.stats.json")
    out = validate(scene, S=12800.0, stats=stats, n_seeds=3, log=lambda msg: None)
    ok = verdict(out)
    summary = {k: out[k] for k in ("drying_end_rel_error", "primary_drying_end_rel_error",
                                   "max_abs_dX_mean", "max_abs_dT_mean_K", "max_abs_dX_min",
                                   "max_abs_dX_max", "drying_end_dem_rel_se", "dem_X_max_se")}
    assert ok["drying_end"] and ok["primary_drying_end"], summary
    assert ok["X_mean"] and ok["T_mean"], summary
    assert ok["X_envelopes_within_dem_scatter"], summary
    assert out["dem_energy_closure"] < 1e-6
    assert out["reduced_solver_mode"] == "replay"  # a scaled run replays the recorded contacts
    assert TOLERANCES["max_abs_dX_mean"] == 0.01
