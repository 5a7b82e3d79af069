"""The validation ladder: the DEM's limit S -> 1, the store of finished DEM runs, the options."""
import json
import math
from pathlib import Path

import numpy as np
import pandas as pd
import pytest

from coupling.scene.load import load
from coupling.studies import validate as validate_mod
from coupling.studies.dem_store import load_run, save_run, settings_record
from coupling.studies.ladder import limit_fit, stored_interval
from coupling.studies.validate import DemRun

ROOT = Path(__file__).resolve().parents[3]
SMALL = ROOT / "scenes" / "validate_small.toml"


def test_limit_fit_recovers_a_straight_line_and_its_weighted_least_squares_error():
    a, b = 7000.0, 3.5
    pts = [(S, a + b * S, 50.0 + S) for S in (10.0, 30.0, 100.0)]
    fit = limit_fit(pts + [(300.0, 1e9, 1.0)])  # S > 100 stays out of the fit
    assert fit["points_S"] == [10.0, 30.0, 100.0]
    assert fit["at_S1_s"] == pytest.approx(a + b, rel=1e-12)
    assert max(abs(r) for r in fit["residuals_s"]) < 1e-6
    # the same standard error as numpy's weighted polyfit (unscaled covariance: exact points)
    S = np.array([10.0, 30.0, 100.0])
    w = 1.0 / (50.0 + S) ** 2
    A = np.stack([np.ones(3), S], axis=1)
    cov = np.linalg.inv(A.T @ (A * w[:, None]))
    assert fit["at_S1_se_s"] == pytest.approx(math.sqrt(cov.sum()), rel=1e-12)


def test_limit_fit_inflates_its_error_by_the_scatter_about_the_line():
    pts = [(10.0, 100.0, 1.0), (30.0, 130.0, 1.0), (100.0, 180.0, 1.0)]
    fit = limit_fit(pts)
    exact = limit_fit([(S, fit["a_s"] + fit["b_s"] * S, 1.0) for S, _, _ in pts])
    chi2 = sum(r * r for r in fit["residuals_s"])
    assert chi2 > 1.0
    assert fit["at_S1_se_s"] == pytest.approx(exact["at_S1_se_s"] * math.sqrt(chi2 / 1), rel=1e-9)


def test_a_seed_count_per_S_sets_the_seeds_and_the_cost_there():
    from coupling.commands.validate import _seed_counts
    from coupling.studies.ladder import ladder_cost_s, seeds_at
    from coupling.studies.seed_pool import rounds

    assert _seed_counts("3", [300.0, 10.0]) == 3
    per_S = _seed_counts("3,1", [300.0, 10.0])
    assert per_S == {300.0: 3, 10.0: 1} and seeds_at(per_S, 10.0) == 1 and seeds_at(2, 10.0) == 2
    scene = load(SMALL)
    one = {S: ladder_cost_s(scene, [S], 1, 3600.0, 1e6, 1e-5) for S in (300.0, 10.0)}
    assert ladder_cost_s(scene, [300.0, 10.0], per_S, 3600.0, 1e6, 1e-5) == pytest.approx(
        rounds(3) * one[300.0] + rounds(1) * one[10.0])


def test_limit_fit_needs_two_points():
    assert limit_fit([(10.0, 1.0, 0.1)]) is None
    assert limit_fit([(10.0, None, None), (30.0, 2.0, 0.1)]) is None


def _fake_run(t_end: float) -> DemRun:
    ts = pd.DataFrame({"time_s": [0.0, 60.0], "X_mean": [0.33, 0.2]})
    beads = pd.DataFrame({"drying_time_s": [t_end, t_end - 1.0],
                          "primary_time_s": [t_end / 2, t_end / 3]})
    return DemRun(ts, beads, {"drying_end_s": t_end, "primary_drying_end_s": t_end / 2,
                              "energy_closure": 1e-13}, 12.0, 1e6)


def test_a_stored_run_is_reused_and_never_rerun(tmp_path, monkeypatch):
    scene = load(SMALL)
    seed = scene.beads.seed + 1000
    save_run(tmp_path, scene, 300.0, seed, _fake_run(5000.0), 60.0)
    monkeypatch.setattr(validate_mod, "thermal_dem",
                        lambda *a, **k: pytest.fail("a stored run was run again"))
    runs, notes = validate_mod.dem_runs(scene, 300.0, 1, 1e5, 60.0, tmp_path)
    assert runs[0].summary["drying_end_s"] == 5000.0 and notes == []
    assert stored_interval(tmp_path) == 60.0
    # a second seed is not stored: it runs, and is stored for next time
    monkeypatch.setattr(validate_mod, "thermal_dem", lambda *a, **k: _fake_run(6000.0))
    runs, _ = validate_mod.dem_runs(scene, 300.0, 2, 1e5, 60.0, tmp_path)
    assert [r.summary["drying_end_s"] for r in runs] == [5000.0, 6000.0]
    assert load_run(tmp_path, scene, 300.0, seed + 1000).summary["drying_end_s"] == 6000.0


def test_a_run_under_way_keeps_its_checkpoint_in_its_store_folder(tmp_path, monkeypatch):
    """validate --resume hands each DEM run its store folder for its checkpoint (the run and its
    continuation: tests/coupling/studies/test_seed_checkpoint.py)."""
    from coupling.studies import seed_pool
    from coupling.studies.dem_store import run_dir

    scene = load(SMALL)
    given = []
    monkeypatch.setattr(seed_pool, "cores", lambda: 1)
    monkeypatch.setattr(validate_mod, "thermal_dem",
                        lambda scene, seed, cap, **k: given.append(k) or _fake_run(5000.0))
    validate_mod.dem_runs(scene, 300.0, 2, 1e5, 60.0, tmp_path)
    seeds = [scene.beads.seed + 1000, scene.beads.seed + 2000]
    assert [k["checkpoint"] for k in given] == [run_dir(tmp_path, 300.0, s) for s in seeds]
    validate_mod.dem_runs(scene, 30.0, 1, 1e5, 60.0, None)
    assert "checkpoint" not in given[-1]  # no store, no checkpoint


def test_an_unfinished_run_has_no_summary_and_is_redone(tmp_path):
    scene = load(SMALL)
    d = tmp_path / "S300" / "seed1001"
    d.mkdir(parents=True)
    (d / "timeseries.csv.tmp").write_text("half written")
    assert load_run(tmp_path, scene, 300.0, 1001) is None


def test_a_stored_run_of_other_mechanics_is_refused_naming_the_key(tmp_path):
    from coupling.errors import InputError

    scene = load(SMALL)
    save_run(tmp_path, scene, 300.0, 1001, _fake_run(5000.0), 60.0)
    other = load(SMALL, ["drum.speed=6 rpm"])
    with pytest.raises(InputError) as e:
        load_run(tmp_path, other, 300.0, 1001)
    assert "drum.speed" in str(e.value)
    # settings the DEM does not read may differ
    assert load_run(tmp_path, load(SMALL, ["reduced.replicates=3"]), 300.0, 1001) is not None


def test_a_setting_unknown_to_a_stored_run_is_a_note_not_a_refusal(tmp_path):
    scene = load(SMALL)
    save_run(tmp_path, scene, 300.0, 1001, _fake_run(5000.0), 60.0)
    path = tmp_path / "S300" / "seed1001" / "summary.json"
    summary = json.loads(path.read_text())
    del summary["settings"]["drum.emissivity"]
    path.write_text(json.dumps(summary))
    run = load_run(tmp_path, scene, 300.0, 1001)
    assert "drum.emissivity" in run.notes[0]
    assert set(settings_record(scene)) >= {"drum.speed", "beads.count"}


@pytest.mark.parametrize("argv, key", [
    (["--scaling", "0.5"], "--scaling"),
    (["--scaling", "100,abc"], "--scaling"),
    (["--scaling", "100,100"], "--scaling"),
    (["--scaling", "nan"], "--scaling"),
    (["--scaling", "100", "--reduced-mode", "fast"], "--reduced-mode"),
    (["--reduced-mode", "replay,renewal"], "--reduced-mode"),
    (["--scaling", "100,30", "--seeds", "3,1,1"], "--seeds"),
    (["--seeds", "3,1"], "--seeds"),
    (["--seeds", "0"], "--seeds"),
    (["--seeds", "three"], "--seeds"),
])
def test_bad_ladder_options_exit_2_naming_the_option(argv, key, capsys):
    from cli.main import main

    rc = main(["validate", str(SMALL), *argv])
    err = capsys.readouterr().err.strip().splitlines()
    assert rc == 2 and len(err) == 1 and key in err[0], err


def test_statistics_of_other_mechanics_are_refused_before_any_run(capsys):
    from cli.main import main

    rc = main(["validate", str(SMALL), "--scaling", "100",
               "--statistics", str(ROOT / "scenes" / "paper_drum.stats.json")])
    err = capsys.readouterr().err.strip().splitlines()
    assert rc == 2 and len(err) == 1 and "paper_drum.stats.json" in err[0], err
    assert "drum." in err[0] and "calibrate" in err[0]


def test_renewal_mode_never_replays_where_auto_does():
    from coupling.estimate.reduced_run import run_reduced
    from coupling.statistics.file import read_statistics
    from coupling.studies.validate import with_scaling

    scene = load(SMALL, ["reduced.replicates=2"])
    stats = read_statistics(ROOT / "scenes" / "validate_small.stats.json")
    S = 6400.0
    auto = run_reduced(with_scaling(scene, S), S=S, stats=stats, force_mode=None)
    renewal = run_reduced(with_scaling(scene, S), S=S, stats=stats, force_mode="renewal")
    assert auto.summary["solver_mode"] == "replay"
    assert renewal.summary["solver_mode"] in ("exact", "coarse")


def test_limit_fit_of_two_points_without_their_scatter_states_no_error():
    fit = limit_fit([(10.0, 100.0, None), (30.0, 120.0, None)])
    assert fit["at_S1_s"] == pytest.approx(91.0)
    assert fit["at_S1_se_s"] is None
    three = limit_fit([(10.0, 100.0, None), (30.0, 120.0, None), (100.0, 185.0, None)])
    assert three["at_S1_se_s"] > 0  # from the residuals about the line


def test_limit_fit_in_sqrt_S_recovers_its_curve_where_the_linear_fit_overshoots():
    a, b = 6800.0, 120.0
    pts = [(S, a + b * math.sqrt(S), 20.0) for S in (10.0, 30.0, 100.0)]
    fit = limit_fit(pts, power=0.5)
    assert fit["at_S1_s"] == pytest.approx(a + b, rel=1e-12)
    assert fit["power"] == 0.5 and "S^0.5" in fit["model"]
    assert limit_fit(pts)["at_S1_s"] > a + b + 100.0  # a straight line through a concave curve


def _row(S, dem, reduced, rse=0.01):
    return {"thermal_time_scaling": S, "reduced_mode": "replay",
            "drying_end_s": {"dem": dem, "reduced": reduced}, "drying_end_dem_rel_se": rse,
            "primary_drying_end_s": {"dem": dem / 2, "reduced": reduced / 2},
            "primary_drying_end_dem_rel_se": rse}


def test_the_carried_limit_scales_the_lowest_S_point_by_the_replays_own_change():
    from coupling.studies.ladder import agreement_with, carried_limit

    rows = [_row(300.0, 9400.0, 9400.0), _row(30.0, 7500.0, 7400.0), _row(10.0, 7200.0, 7100.0),
            {**_row(10.0, 7200.0, 6000.0), "reduced_mode": "renewal"}]  # not the replay: ignored
    carried = carried_limit(rows, {"drying_end_s": 6900.0, "primary_drying_end_s": 3450.0})
    lim = carried["drying_end_s"]
    assert lim["from_S"] == 10.0 and [p["S"] for p in lim["points"]] == [10.0, 30.0, 300.0]
    assert lim["at_S1_s"] == pytest.approx(7200.0 * 6900.0 / 7100.0, rel=1e-12)
    assert lim["at_S1_se_s"] == pytest.approx(0.01 * 7200.0 * 6900.0 / 7100.0, rel=1e-12)
    agree = agreement_with({"drying_end_s": 6900.0, "primary_drying_end_s": None}, carried)
    assert agree["primary_drying_end_s"] is None
    assert agree["drying_end_s"]["rel_error"] == pytest.approx(7100.0 / 7200.0 - 1.0)
    assert agree["drying_end_s"]["within"] and agree["drying_end_s"]["tolerance"] == 0.03


def test_the_ladder_carries_the_dem_to_S1_with_the_replay_at_S1(monkeypatch):
    """validate_ladder's wiring, the DEM, the comparison and the reduced runs replaced by their
    results: the replay at S = 1 runs over 1.5 x the estimate's end, and every limit is stated."""
    from types import SimpleNamespace

    from coupling.errors import InputError
    from coupling.studies import ladder

    scene = load(SMALL)
    est_end, replay_end = {1.0: 6900.0}, {300.0: 9400.0, 100.0: 8000.0, 30.0: 7400.0, 1.0: 6950.0}
    dem_end = {300.0: 9400.0, 100.0: 8100.0, 30.0: 7500.0}
    durations = []

    def reduced_at(sc, S, stats, every, mode):
        if S == 1.0:
            durations.append(sc.process.duration)
        t = replay_end[S] if mode == "replay" else 0.9 * replay_end[S]
        return SimpleNamespace(summary={"drying_end_s": t, "primary_drying_end_s": t / 2}), 1.0

    def compare(sc, S, stats, dem, every, mode, reduced):
        r = reduced[0].summary
        return {"thermal_time_scaling": S, "reduced_mode": mode, "tables": None,
                "drying_end_s": {"dem": dem_end[S], "reduced": r["drying_end_s"]},
                "primary_drying_end_s": {"dem": dem_end[S] / 2,
                                         "reduced": r["primary_drying_end_s"]},
                "drying_end_rel_error": r["drying_end_s"] / dem_end[S] - 1.0,
                "drying_end_dem_rel_se": 0.01, "primary_drying_end_dem_rel_se": 0.01}

    monkeypatch.setattr(ladder, "calibrated", lambda sc, st, c, log: SimpleNamespace(provenance={}))
    monkeypatch.setattr(ladder, "run_reduced", lambda sc, S, stats: SimpleNamespace(summary={
        "drying_end_s": est_end[S], "primary_drying_end_s": est_end[S] / 2,
        "solver_mode": "exact"}))
    monkeypatch.setattr(ladder, "reduced_at", reduced_at)
    monkeypatch.setattr(ladder, "dem_runs", lambda *a, **k: ([], []))
    monkeypatch.setattr(ladder, "compare", compare)
    out = ladder.validate_ladder(scene, [300.0, 100.0, 30.0], modes=("replay", "renewal"),
                                 store="stored", log=lambda m: None)
    assert durations == [pytest.approx(1.5 * 6900.0)]
    assert out["replay_S1"]["drying_end_s"] == 6950.0
    carried = out["dem_limit_carried"]["drying_end_s"]
    assert carried["from_S"] == 30.0
    assert carried["at_S1_s"] == pytest.approx(7500.0 * 6950.0 / 7400.0)
    assert out["estimate_vs_dem_limit_carried"]["drying_end_s"]["rel_error"] == pytest.approx(
        6900.0 / carried["at_S1_s"] - 1.0)
    assert out["dem_limit"]["drying_end_s"]["points_S"] == [30.0, 100.0]
    assert out["dem_limit_sqrt"]["drying_end_s"]["power"] == 0.5
    # a replay at S = 1 too large to run: the ladder goes on without the carried limit
    def too_large(sc, S, stats, every, mode):
        if S == 1.0:
            raise InputError(sc.path, "process.duration", "too many bead-steps")
        return reduced_at(sc, S, stats, every, mode)

    monkeypatch.setattr(ladder, "reduced_at", too_large)
    out = ladder.validate_ladder(scene, [300.0, 30.0], modes=("replay",), store="stored",
                                 log=lambda m: None)
    assert "dem_limit_carried" not in out and "replay_S1" not in out
