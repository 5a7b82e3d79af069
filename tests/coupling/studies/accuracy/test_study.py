"""The accuracy study's ladder machinery on tiny scenes: errors shrink as a setting is
refined, the rows have their columns and run from the cheapest setting to the finest, the
budget is honoured and `--json` gives one object through the real CLI.

Two scenes from the paper scene (40 beads, 2 replicates):
- `constant`: the constant contact model (K = 1e-3 W/K, 2 h): deterministic, so the macro-step
  ladder's error is the fast solver's in-step interpolation of the drying time alone, and more
  beads or replicates change nothing at all;
- `stochastic`: the shipped statistics (150 h): the step ladder is first order in the step on
  top of the sampling scatter, and the fast solver agrees with CVODE on its own history.
The DEM knobs are too slow for a unit test: here they must be omitted, with an estimate.
"""
from __future__ import annotations

import json
import subprocess
import sys

import pandas as pd
import pytest

from coupling.studies.accuracy.ledger import ROW_KEYS
from coupling.studies.accuracy.reduced_knobs import REPLICATES, STEP_FRACTIONS
from coupling.studies.accuracy.study import study
from coupling.scene.load import load
from tests.common import ROOT, cli_env

SCENE = ROOT / "scenes" / "paper_drum.toml"
TINY = ["beads.count=40", "reduced.replicates=2"]
STOCHASTIC = TINY + ["process.duration=150 h", "reduced.allow_other_mechanics=true"]
CONSTANT = TINY + ["process.duration=2 h", "reduced.contacts.model=constant"]


def knob_rows(out, knob):
    return [r for r in out["rows"] if r["knob"] == knob]


@pytest.fixture(scope="module")
def constant():
    # numba's cache warm first: with a cold one the kernels' compilation ate the 60 s budget
    # and the bead-count ladder had no row (which test ran first in its worker decided); an
    # estimate of the same scene compiles the same kernels
    from coupling.estimate.reduced_run import run_reduced
    run_reduced(load(SCENE, CONSTANT))
    return study(load(SCENE, CONSTANT), 60.0, log=lambda m: None, dem=False)


@pytest.fixture(scope="module")
def stochastic():
    # every reduced knob, the CVODE reference included: the budget is not what these tests are
    # about, so it is far above need (idle the study takes ~25 s whatever the budget above
    # that; 240 s left the reference out on a machine loaded 2.3x, estimated 106 s). The bead
    # and replicate ladders with their two cheapest rungs: of them these tests read the columns
    # and the order only (the four-rung ladders run in `constant`, whose tests count them)
    from coupling.studies.accuracy import reduced_knobs

    with pytest.MonkeyPatch.context() as mp:
        mp.setattr(reduced_knobs, "BEAD_FACTORS", reduced_knobs.BEAD_FACTORS[:2])
        mp.setattr(reduced_knobs, "REPLICATES", reduced_knobs.REPLICATES[:2])
        return study(load(SCENE, STOCHASTIC), 3600.0, log=lambda m: None, dem=False)


def test_step_ladder_error_shrinks_monotonically_in_the_constant_model(constant):
    rows = knob_rows(constant, "reduced.step_fraction")
    assert [r["setting"] for r in rows] == [f"{f:g}" for f in STEP_FRACTIONS]
    err = [abs(r["drying_end_rel_error"]) for r in rows]
    assert err[-1] == 0.0  # the reference: the finest step
    assert all(a > b for a, b in zip(err, err[1:])), err
    # the path map is piecewise exact for a fixed conductance: the curves agree to round-off
    # at every step, only the in-step interpolation of the crossing time errs
    assert max(r["max_abs_dX_mean"] for r in rows) < 1e-12


def test_constant_model_has_nothing_to_sample(constant):
    for knob in ("reduced.beads", "reduced.replicates"):
        rows = knob_rows(constant, knob)
        assert len(rows) == 4
        ends = {r["drying_end_s"] for r in rows}
        assert len(ends) == 1 and max(abs(r["drying_end_rel_error"]) for r in rows) == 0.0
    assert [r["setting"] for r in knob_rows(constant, "reduced.replicates")] == \
        [str(r) for r in REPLICATES]
    # and no mean-field knob: the scene's model is already the mean field
    assert any(o["knob"] == "reduced.contacts" and "already" in o["reason"]
               for o in constant["omitted"])


def test_fast_solver_agrees_with_cvode_to_its_tolerance_in_the_constant_model(constant):
    fast, ref = knob_rows(constant, "reduced.solver")
    assert ref["setting"].startswith("CVODE") and ref["drying_end_rel_error"] == 0.0
    assert fast["max_abs_dX_mean"] < 100 * 1e-8 * 0.33  # test_fast_vs_reference's bound
    assert abs(fast["drying_end_rel_error"]) < 1e-5


def test_stochastic_ladders(stochastic):
    rows = knob_rows(stochastic, "reduced.step_fraction")
    err = [abs(r["drying_end_rel_error"]) for r in rows]
    dX = [r["max_abs_dX_mean"] for r in rows]
    assert len(rows) == len(STEP_FRACTIONS)
    assert err[-2] < err[0] and dX[-2] < dX[0]
    # first order: halving the coarsest step halves the X_mean error, within the scatter
    assert 0.35 < dX[1] / dX[0] < 0.65
    fast, ref = knob_rows(stochastic, "reduced.solver")
    assert abs(fast["drying_end_rel_error"]) < 0.01 and fast["max_abs_dX_mean"] < 0.002
    mf, st = knob_rows(stochastic, "reduced.contacts")
    assert (mf["setting"], st["setting"]) == ("mean-field", "stochastic")
    assert st["drying_end_rel_error"] == 0.0
    # the mean field dries every bead as the mean one: its batch ends earlier than the
    # stochastic batch, whose slowest bead sets the end
    assert mf["drying_end_s"] < st["drying_end_s"]


def test_rows_have_their_columns_and_numbers(stochastic):
    assert stochastic["rows"]
    for r in stochastic["rows"]:
        assert set(ROW_KEYS) <= set(r)
        for k in ROW_KEYS[2:]:
            assert isinstance(r[k], float), (r, k)
    for knob in {r["knob"] for r in stochastic["rows"]}:
        assert knob in stochastic["reference"]
    beads = [int(r["setting"]) for r in knob_rows(stochastic, "reduced.beads")]
    assert beads == [40, 80]  # from the cheapest: beads.count, then twice it


def cli(*args, timeout=120):
    return subprocess.run([sys.executable, "-m", "cli", "accuracy", str(SCENE), *args],
                          capture_output=True, text=True, cwd=ROOT, env=cli_env(),
                          timeout=timeout)


@pytest.fixture(scope="module")
def pilot_only(tmp_path_factory):
    """A study with no budget (only the pilot) asked for a plot: shared by the plot test and,
    as its first probe, the budget test (one subprocess fewer)."""
    png = tmp_path_factory.mktemp("pilot") / "a.png"
    sets = [a for s in STOCHASTIC for a in ("--set", s)]
    return cli(*sets, "--budget", "0.01 s", "--json", "--plot", str(png), timeout=600), png


def test_cli_budget_json_plot_and_table(tmp_path, pilot_only):
    sets = [a for s in STOCHASTIC for a in ("--set", s)]
    # A study with no budget runs only the pilot; run twice, the first (`pilot_only`) warms
    # numba's disk cache (its compilation, ~8 s, would eat the budget; an `estimate` of the
    # scene does not compile every kernel the pilot uses, and a pilot measured cold made the
    # budget 25 x 7 s) and the second measures this machine's speed now. The budget is then a
    # number of pilots, not seconds: each row of these knobs costs about one pilot, so on a
    # loaded machine (2 cores shared with the rest of the suite) a budget in seconds can fit no
    # row of any knob (seen in CI with 20 s).
    warm = pilot_only[0]
    assert warm.returncode == 0, warm.stderr
    probe = cli(*sets, "--budget", "0.01 s", "--json", timeout=600)
    assert probe.returncode == 0, probe.stderr
    pilot_s = json.loads(probe.stdout)["pilot"]["wall_time_s"]
    # 8 knobs share what the pilot leaves; the first knob's two cheapest rows cost ~2.1
    # pilots, its share of 25 is 3 (room for the load to change between probe and study)
    budget = max(15.0, 25.0 * pilot_s)
    png, csv = tmp_path / "a.png", tmp_path / "a.csv"
    p = cli(*sets, "--budget", f"{budget} s", "--json", "--plot", str(png), "--out", str(csv),
            timeout=budget + 120)
    assert p.returncode == 0, p.stderr
    out = json.loads(p.stdout)  # exactly one object on stdout
    assert {"rows", "reference", "omitted"} <= set(out)
    # the stated slack: the pilot plus one row's estimation error (a row costs ~one pilot)
    assert out["wall_time_s"] <= budget + out["pilot"]["wall_time_s"] + max(1.0, pilot_s)
    omitted = {o["knob"] for o in out["omitted"]}
    assert {"dem.thermal_time_scaling", "dem.stiffness_scaling", "hybrid_vs_dem"} <= omitted
    assert all(o["reason"] for o in out["omitted"])
    assert any("estimated" in o["reason"] for o in out["omitted"]
               if o["knob"] == "dem.thermal_time_scaling")
    table = pd.read_csv(csv)
    assert list(table.columns[:6]) == list(ROW_KEYS) and len(table) == len(out["rows"])
    assert png.stat().st_size > 1000 and png.read_bytes()[:4] == b"\x89PNG"
    assert "knob" in p.stderr and "omitted:" in p.stderr


def test_a_plot_asked_for_but_with_no_row_says_so(pilot_only):
    p, png = pilot_only
    assert p.returncode == 0, p.stderr
    assert "0 rows" in p.stderr and not png.exists()
    assert f"no plot written to {png}" in p.stderr and "raise --budget" in p.stderr


def test_cli_rejects_a_non_positive_budget():
    p = cli("--budget", "0 s")
    assert p.returncode == 2 and "budget" in p.stderr


def test_dem_knobs_and_hybrid_on_a_tiny_bed(monkeypatch):
    """Ten beads at 30 rpm (short warm-up), two S and two time steps: the DEM ladders run from
    the cheapest setting (largest S, automatic step) to the finest, the shared automatic-step
    run is reused, and the reduced model beats the DEM's wall time at the reference S."""
    from coupling.studies.accuracy import dem_knobs as accuracy_dem
    from coupling.studies.accuracy.ledger import Run, Study

    monkeypatch.setattr(accuracy_dem, "S_LADDER", (1e5, 3e4))
    monkeypatch.setattr(accuracy_dem, "DT_FACTORS", (1.0, 0.5))
    scene = load(SCENE, ["beads.count=10", "reduced.replicates=2", "drum.speed=30 rpm",
                         "process.duration=300 h", "reduced.allow_other_mechanics=true"])
    st = Study(300.0, log=lambda m: None)
    from coupling.studies.accuracy.reduced_knobs import reduced_run

    with st.notes_once():
        pilot = reduced_run(scene)
    assert isinstance(pilot, Run) and pilot.drying_end_s is not None
    accuracy_dem.dem_knobs(scene, st, pilot, 3)
    s_rows = knob_rows(st.result(), "dem.thermal_time_scaling")
    assert [r["setting"] for r in s_rows] == ["100000", "30000"]
    assert s_rows[-1]["drying_end_rel_error"] == 0.0
    dt_rows = knob_rows(st.result(), "dem.time_step")
    assert len(dt_rows) == 2 and dt_rows[0]["wall_time_s"] == s_rows[0]["wall_time_s"]
    assert dt_rows[1]["drying_end_rel_error"] == 0.0
    h = st.result()["hybrid"]
    assert h["thermal_time_scaling"] == 3e4  # the reference S (the smallest that ran)
    # the speed-up is a ratio of the two rows' wall times (its size is a benchmark's business:
    # a cold numba cache can make a 10-bead reduced run slower than its DEM)
    assert h["speedup"] == pytest.approx(h["dem_wall_time_s"] / h["reduced_wall_time_s"])
    assert any(o["knob"] == "dem.stiffness_scaling" for o in st.omitted)


def test_single_dem_setting_is_no_comparison_but_still_gives_the_hybrid(monkeypatch):
    """One S that fits: the S knob has nothing to compare (omitted, no row), the hybrid row
    pair is still made against that DEM run."""
    from coupling.studies.accuracy import dem_knobs as accuracy_dem
    from coupling.studies.accuracy.ledger import Study
    from coupling.studies.accuracy.reduced_knobs import reduced_run

    monkeypatch.setattr(accuracy_dem, "S_LADDER", (3e4,))
    monkeypatch.setattr(accuracy_dem, "DT_FACTORS", (1.0,))
    scene = load(SCENE, ["beads.count=10", "reduced.replicates=2", "drum.speed=30 rpm",
                         "process.duration=300 h", "reduced.allow_other_mechanics=true"])
    st = Study(300.0, log=lambda m: None)
    with st.notes_once():
        pilot = reduced_run(scene)
    accuracy_dem.dem_knobs(scene, st, pilot, 3)
    out = st.result()
    assert not knob_rows(out, "dem.thermal_time_scaling")
    assert any(o["knob"] == "dem.thermal_time_scaling" and "nothing to compare" in o["reason"]
               for o in out["omitted"])
    red, dem = knob_rows(out, "hybrid_vs_dem")
    assert dem["drying_end_rel_error"] == 0.0
    assert out["hybrid"]["speedup_at_equal_accuracy"] == pytest.approx(out["hybrid"]["speedup"])


def test_the_unscaled_cost_extrapolates_the_dem_s_rate_over_the_pilot_s_drying_time():
    """At S = 1 the DEM would simulate the whole drying time at the wall time per simulated
    second its scaled run took (warm-up included); the hybrid pays the calibration once."""
    import math

    from coupling.studies.accuracy.ledger import Run, Study
    from coupling.studies.accuracy.dem_knobs import unscaled_cost
    from coupling.studies.validate import warmup_seconds

    scene = load(SCENE)
    st = Study(300.0, log=lambda m: None)
    st.extra["pilot"] = {"wall_time_s": 2.0, "drying_end_s": 4.6e5}
    dem = Run(ts=None, drying_end_s=7.6e5, wall_time_s=600.0)
    out = unscaled_cost(scene, st, 1e4, dem)
    per_s = 600.0 / (76.0 + warmup_seconds(scene))
    assert out["dem_wall_time_s_extrapolated"] == pytest.approx(per_s * 4.6e5)
    assert out["speedup"] == pytest.approx(per_s * 4.6e5 / 2.0)
    cal = out["calibration_wall_time_s"]  # the shipped statistics' calibration run
    assert cal is not None and cal > 0
    assert out["speedup_with_calibration"] == pytest.approx(per_s * 4.6e5 / (2.0 + cal))
    assert math.isfinite(out["speedup"])
    st.extra["pilot"] = {"wall_time_s": 2.0, "drying_end_s": None}
    assert unscaled_cost(scene, st, 1e4, dem) is None
