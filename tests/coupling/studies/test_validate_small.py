"""The validation in CI: the reduced model, parameterised only by the contact statistics of a
mechanics-only DEM run (`scenes/validate_small.stats.json`, written by `lyodrum calibrate`
through `validate`'s calibration of `scenes/validate_small.toml`), against full thermal DEM of
the same scene at the same thermal time scaling S, three DEM seeds, with the tolerances of
`validate`. S = 6400 is what `validate --budget 10min` chose for this scene on this machine
(2 cores): the DEM's 5 mm beads then see only ~13 drum revolutions of contacts before they are
dry, the hard regime for a reduced model (docs/model.md §6), which the reduced model meets by replaying
the calibration window's recorded contacts (`reduced.network`). Measured 2026-12-15 with the
shipped statistics (55 s calibration): drying end -2.5 %, primary +2.8 %, max |dX_mean| 0.0010,
max |dT_mean| 0.44 K, X_min/X_max envelopes 0.010/0.027 (the DEM seeds' own SE of X_max 0.014).
Wall times are not asserted here (a cold numba cache is part of the reduced run's wall time in
CI); they are in docs/validation.md and benchmarks/README.md."""

import pytest

from coupling.commands.validate import TOLERANCES, end_tolerance, verdict
from coupling.scene.load import load
from coupling.statistics.file import read_statistics
from coupling.studies.validate import validate
from tests.common import ROOT



@pytest.mark.slow
def test_reduced_model_matches_thermal_dem_on_the_small_scene():
    scene = load(ROOT / "scenes" / "validate_small.toml")
    stats = read_statistics(ROOT / "scenes" / "validate_small.stats.json")
    out = validate(scene, S=6400.0, stats=stats, n_seeds=3, log=lambda msg: None)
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
