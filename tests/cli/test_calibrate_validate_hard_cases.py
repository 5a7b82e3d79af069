"""DEM hard cases in `lyodrum calibrate` and `lyodrum validate`: a step too
large for the stiffness is refused before the run, and a bed that blows up during the run
stops it with one line naming the bead, the time and the stable step (exit 2), never a
traceback (exit 1) and never statistics or a comparison computed from a broken bed.

Scenes: the paper scene on a 40 x 20 mm drum, runs of a fraction of a revolution
(`--allow-short`: the failures come long before a window would matter); the mid-run failures use three placed beads
(no settling, which has its own check) with the step refusal bypassed, as in
tests/cli/test_dem_hard_cases.py.
"""
import pytest

from tests.cli.test_dem_hard_cases import (PAPER, SMALL, assert_bad_input, lyodrum,
                                           scene_with_placements)
from tests.common import ROOT

THREE = [((0, -10, 0), None), ((6, -10, 0), None), ((-6, -10, 0), None)]
# the shipped statistics are of the paper drum: the reduced model may use them here
OTHER_MECHANICS = ["--set", "reduced.allow_other_mechanics=true"]
SHIPPED_STATS = ROOT / "scenes" / "paper_drum.stats.json"


# ---------------------------------------------------------------- calibrate
def test_calibrate_refuses_a_time_step_above_the_stable_step(tmp_path):
    stats = tmp_path / "s.stats.json"
    rc, out, err = lyodrum("calibrate", PAPER, "--out", stats, *SMALL, "--set", "beads.count=30",
                           "--set", "dem.time_step=2e-4 s", "--duration", "0.3 s", "--allow-short")
    assert_bad_input(rc, err, str(PAPER), "dem.time_step", "0.0002 s",
                     "too large for the contact stiffness", "stable step is ~0.0001 s",
                     "automatic step is 2e-05 s")
    assert len(err.strip().splitlines()) == 1, err  # refused before any work
    assert not stats.exists()


def test_calibrate_warns_of_a_step_between_auto_and_stable_and_records_it(tmp_path):
    from coupling.statistics.file import read_statistics

    stats = tmp_path / "s.stats.json"
    scene = scene_with_placements(tmp_path, THREE)
    rc, out, err = lyodrum("calibrate", scene, "--out", stats, *SMALL,
                           "--set", "dem.time_step=6e-5 s", "--duration", "0.3 s", "--allow-short")
    assert rc == 0, err
    assert "lyodrum calibrate: warning:" in err and "above the automatic step" in err
    p = read_statistics(stats).provenance["dem"]
    assert p["time_step_s"] == 6e-5 and "above the automatic step" in p["time_step_warning"]


def test_calibrate_stops_a_bed_blowing_up_mid_run_naming_bead_time_and_stable_step(
        tmp_path, monkeypatch, capsys):
    import coupling.statistics.calibrate as calibrate_command
    from cli.main import main

    monkeypatch.setattr(calibrate_command, "check_time_step", lambda *a, **k: None)
    scene = scene_with_placements(tmp_path, THREE)
    stats = tmp_path / "s.stats.json"
    rc = main(["calibrate", str(scene), "--out", str(stats), *SMALL,
               "--set", "dem.time_step=3e-4 s", "--duration", "0.5 s", "--allow-short"])
    err = capsys.readouterr().err
    line = assert_bad_input(rc, err, str(scene), "dem.time_step", "bead 0",
                            "non-finite position at t = ", "stable step ~0.0001 s",
                            "no statistics file written")
    assert 0.0 < float(line.split("at t = ")[1].split()[0]) < 0.5
    assert not stats.exists()


def test_a_random_fill_blowing_up_while_it_settles_is_one_line_naming_the_stable_step(
        tmp_path, monkeypatch, capsys):
    """The step refusal bypassed: 30 beads poured at 2e-4 s (twice the stable step) blow up
    while settling, before t = 0 (measured: non-finite by step 200); `coupling.dem_run.setup` turns
    that into exit 2 naming the step, for every DEM command (here calibrate)."""
    import coupling.statistics.calibrate as calibrate_command
    from cli.main import main

    monkeypatch.setattr(calibrate_command, "check_time_step", lambda *a, **k: None)
    stats = tmp_path / "s.stats.json"
    rc = main(["calibrate", str(PAPER), "--out", str(stats), *SMALL, "--set", "beads.count=30",
               "--set", "dem.time_step=2e-4 s", "--duration", "0.3 s", "--allow-short"])
    err = capsys.readouterr().err
    assert_bad_input(rc, err, str(PAPER), "dem.time_step", "dem.stiffness_scaling",
                     "the bed became unstable while settling before t = 0",
                     "stable step ~0.0001 s")
    assert not stats.exists()


# ---------------------------------------------------------------- validate
def test_validate_refuses_a_time_step_above_the_stable_step(tmp_path):
    rc, out, err = lyodrum("validate", PAPER, *SMALL, "--set", "beads.count=30",
                           "--set", "dem.time_step=2e-4 s", "--budget", "60 s")
    assert_bad_input(rc, err, str(PAPER), "dem.time_step", "too large for the contact stiffness",
                     "stable step is ~0.0001 s")
    assert len(err.strip().splitlines()) <= 2, err  # the calibration note, then the refusal


@pytest.fixture
def validate_with_shipped_statistics(monkeypatch):
    """`validate` with its calibration replaced by the shipped statistics file, so that the
    thermal DEM seeds (coupling.studies.validate.thermal_dem) are reached at any time step."""
    import coupling.statistics.calibrate as calibrate_command
    from coupling.statistics.file import read_statistics

    monkeypatch.setattr(calibrate_command, "calibrate",
                        lambda scene, duration=None, **k: read_statistics(SHIPPED_STATS))


def test_validate_dem_seeds_refuse_a_time_step_above_the_stable_step(
        tmp_path, capsys, validate_with_shipped_statistics):
    from cli.main import main

    scene = scene_with_placements(tmp_path, THREE)
    rc = main(["validate", str(scene), *SMALL, *OTHER_MECHANICS, "--set", "dem.time_step=3e-4 s"])
    err = capsys.readouterr().err
    assert_bad_input(rc, err, str(scene), "dem.time_step", "too large for the contact stiffness",
                     "stable step is ~0.0001 s")


def test_validate_stops_a_dem_seed_whose_bed_blows_up_naming_bead_time_and_stable_step(
        tmp_path, monkeypatch, capsys, validate_with_shipped_statistics):
    import coupling.studies.validate as validate_module
    from cli.main import main

    from coupling.studies import seed_pool

    monkeypatch.setattr(validate_module, "check_time_step", lambda *a, **k: None)
    # the seeds in this process, where the patch above holds (side by side, each worker would
    # import the real check and refuse the step before the run)
    monkeypatch.setattr(seed_pool, "cores", lambda: 1)
    scene = scene_with_placements(tmp_path, THREE)
    plot = tmp_path / "v.png"
    rc = main(["validate", str(scene), *SMALL, *OTHER_MECHANICS, "--set", "dem.time_step=3e-4 s",
               "--plot", str(plot)])
    err = capsys.readouterr().err
    line = assert_bad_input(rc, err, str(scene), "dem.time_step", "bead 0",
                            "non-finite position at t = ", "stable step ~0.0001 s",
                            "DEM seed 1001 of validate")
    # in the warm-up before heat (two revolutions, 20 s at 6 rpm)
    assert 0.0 < float(line.split("at t = ")[1].split()[0]) < 20.0
    assert not plot.exists()
