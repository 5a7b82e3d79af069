"""Calibration that says what it costs, and the cache of calibrations keyed by the mechanics
(issue 18 item 4). The cache folder is a tmp dir of each test (tests/conftest.py)."""
import dataclasses
import json
import os
import shutil
import subprocess
import sys
from pathlib import Path

import pytest

from coupling.statistics import cache as cc
from coupling.errors import InputError
from coupling.scene.load import load
from coupling.statistics.file import MECHANICS_KEYS, read_statistics

ROOT = Path(__file__).resolve().parents[3]
SMALL = ROOT / "scenes" / "validate_small.toml"
SMALL_STATS = ROOT / "scenes" / "validate_small.stats.json"
PAPER = ROOT / "scenes" / "paper_drum.toml"
QUICK = ["reduced.replicates=2", "process.duration=2 h"]


def lyodrum(*argv, cwd=None):
    p = subprocess.run([sys.executable, "-m", "cli", *map(str, argv)], capture_output=True,
                       text=True, cwd=cwd, env=os.environ.copy())
    return p.returncode, p.stdout, p.stderr


# --------------------------------------------------------------------------- the key
MECHANICAL_CHANGE = {
    "beads.count": "101", "beads.diameter": "5.1 mm", "beads.dry_mass": "60 mg",
    "beads.initial_water_content": "0.3", "beads.friction": "0.4",
    "beads.rolling_friction": "0.02", "beads.restitution": "0.6",
    "beads.youngs_modulus": "20 GPa", "beads.poisson_ratio": "0.35",
    "drum.diameter": "81 mm", "drum.length": "21 mm", "drum.speed": "11 rpm",
    "drum.youngs_modulus": "190 GPa", "drum.poisson_ratio": "0.31",
    "dem.stiffness_scaling": "0.002", "effects.rolling_friction": "false",
    "effects.gravity": "false",
}


def test_digest_ignores_thermal_keys_and_follows_every_mechanical_one():
    base = cc.mechanics_digest(load(SMALL))
    for thermal in ("drum.wall_temperature=30 degC", "process.pressure=0.3 mbar",
                    "effects.gas_conduction=true", "indicators.temperature_rise=2 K",
                    "process.water_content_limit=0.08", "reduced.replicates=3"):
        assert cc.mechanics_digest(load(SMALL, [thermal])) == base, thermal
    assert set(MECHANICAL_CHANGE) == set(MECHANICS_KEYS)  # every key check_mechanics compares
    digests = {base}
    for key, value in MECHANICAL_CHANGE.items():
        d = cc.mechanics_digest(load(SMALL, [f"{key}={value}"]))
        assert d not in digests, key
        digests.add(d)
    # the near pairs and gaps are recorded up to the gas cut-off: another cut-off, another key
    assert cc.mechanics_digest(load(SMALL, ["process.gas.cutoff=0.4 mm"])) != base


def test_cache_folder_from_the_environment(monkeypatch, tmp_path):
    monkeypatch.setenv(cc.ENV_VAR, str(tmp_path / "here"))
    assert cc.cache_dir() == tmp_path / "here"
    monkeypatch.delenv(cc.ENV_VAR)
    monkeypatch.setenv("XDG_CACHE_HOME", str(tmp_path / "xdg"))
    assert cc.cache_dir() == tmp_path / "xdg" / "lyodrum" / "calibrations"


# --------------------------------------------------------------------------- store / lookup
def test_store_and_lookup_keep_the_longer_calibration():
    scene = load(SMALL)
    stats = read_statistics(SMALL_STATS)
    assert cc.lookup(scene) is None
    path = cc.store(stats, scene)
    assert path == cc.path_for(scene) and path.parent == cc.cache_dir()
    hit = cc.lookup(load(SMALL, ["drum.wall_temperature=35 degC"]))
    assert hit is not None and hit[0] == path
    sim = cc.simulated_s(stats)
    assert cc.lookup(scene, sim) is not None  # 54.9999997 s counts as the 55 s asked for
    assert cc.lookup(scene, 1.01 * sim) is None
    assert cc.lookup(load(SMALL, ["drum.speed=11 rpm"])) is None
    shorter = dataclasses.replace(stats, provenance={
        **stats.provenance, "dem": {**stats.provenance["dem"], "simulated_s": 10.0}})
    before = path.stat().st_mtime_ns
    assert cc.store(shorter, scene) == path and path.stat().st_mtime_ns == before
    assert cc.simulated_s(read_statistics(path)) == pytest.approx(sim)
    # a provisional record or one of other mechanics is never cached
    assert cc.store(dataclasses.replace(stats, provenance={**stats.provenance,
                                                           "provisional": True}), scene) is None
    assert cc.store(stats, load(SMALL, ["beads.count=90"])) is None


def test_an_unwritable_cache_warns_and_returns_none(monkeypatch, tmp_path):
    blocker = tmp_path / "file"
    blocker.write_text("not a folder")
    monkeypatch.setenv(cc.ENV_VAR, str(blocker / "sub"))
    said = []
    assert cc.store(read_statistics(SMALL_STATS), load(SMALL), warn=said.append) is None
    assert len(said) == 1 and cc.ENV_VAR in said[0]


# --------------------------------------------------------------------------- reuse
def copied_scene(tmp_path, statistics_line):
    text = SMALL.read_text().replace('statistics = "validate_small.stats.json"', statistics_line)
    assert text != SMALL.read_text()
    scene = tmp_path / "copy.toml"
    scene.write_text(text)
    return scene


def test_estimate_finds_the_cached_calibration_of_a_scene_without_its_file(tmp_path):
    scene = copied_scene(tmp_path, 'statistics = "missing.stats.json"')
    rc, out, err = lyodrum("estimate", scene, "--json", *sum((["--set", q] for q in QUICK), []))
    assert rc == 2 and "missing.stats.json" in err  # nothing cached yet: as before
    cc.store(read_statistics(SMALL_STATS), load(SMALL))
    rc, out, err = lyodrum("estimate", scene, "--json", *sum((["--set", q] for q in QUICK), []))
    assert rc == 0, err
    js = json.loads(out)
    assert js["statistics"] == str(cc.path_for(load(SMALL)))
    note = [n for n in js["notes"] if "calibration cache" in n]
    assert len(note) == 1 and "missing.stats.json does not exist" in note[0]


def test_estimate_prefers_the_cache_to_a_file_of_other_mechanics(tmp_path):
    """A scene at 11 rpm whose file is the 12 rpm one: with a cached 11 rpm calibration it runs
    on that, not on the other mechanics (not even with allow_other_mechanics)."""
    from coupling.estimate.reduced_run import run_reduced

    shutil.copy(SMALL_STATS, tmp_path / "validate_small.stats.json")
    scene_path = copied_scene(tmp_path, 'statistics = "validate_small.stats.json"\n'
                                        'allow_other_mechanics = true')
    at11 = load(scene_path, ["drum.speed=11 rpm", *QUICK])
    stats = read_statistics(SMALL_STATS)
    fake11 = dataclasses.replace(stats, mechanics={**stats.mechanics,
                                                   "drum.speed": at11.drum.speed})
    cc.store(fake11, at11)
    out = run_reduced(at11)
    assert out.summary["statistics"] == str(cc.path_for(at11))
    assert any("other mechanics (drum.speed)" in n and "calibration cache" in n
               for n in out.summary["notes"])


def test_validate_reuses_the_scene_file_or_the_cache_when_long_enough():
    from coupling.studies.validate import reusable_statistics

    scene = load(SMALL)
    sim = cc.simulated_s(read_statistics(SMALL_STATS))
    found = reusable_statistics(scene, sim)
    assert found is not None and found[0] == scene.reduced.statistics
    assert reusable_statistics(scene, 2 * sim) is None
    other = load(SMALL, ["reduced.statistics=nowhere.stats.json"])
    assert reusable_statistics(other, sim) is None
    cc.store(read_statistics(SMALL_STATS), scene)
    found = reusable_statistics(other, sim)
    assert found is not None and found[0] == cc.path_for(scene)


def test_sweep_point_of_other_mechanics_points_to_calibrate():
    from coupling.studies.sweep import run_point

    row = run_point(SMALL.read_text(), str(SMALL), (("beads.count", "90"),), QUICK)
    assert row["status"] == "failed"
    assert "beads.count" in row["error"] and "--calibrate" in row["error"]
    # with a calibration of its own the hint is not given (it failed for another reason)
    row = run_point(SMALL.read_text(), str(SMALL), (("beads.count", "90"),), QUICK,
                    {"status": "failed", "error": "boom"})
    assert "--calibrate" not in row["error"]


def test_sweep_point_runs_on_a_cached_calibration():
    from coupling.studies.sweep import run_point

    at11 = load(SMALL, ["drum.speed=11 rpm"])
    stats = read_statistics(SMALL_STATS)
    cc.store(dataclasses.replace(stats, mechanics={**stats.mechanics,
                                                   "drum.speed": at11.drum.speed}), at11)
    row = run_point(SMALL.read_text(), str(SMALL), (("drum.speed", "11 rpm"),), QUICK)
    assert row["status"] == "ok", row["error"]
    assert row["statistics"] == str(cc.path_for(at11))


# --------------------------------------------------------------------------- cost, short windows
def test_calibrate_help_shows_the_default_duration_and_expected_wall_time():
    from coupling.statistics.calibrate import NS_PER_BEAD_STEP, expected_cost

    rc, out, err = lyodrum("calibrate", PAPER, "--help")
    assert rc == 0
    c = expected_cost(load(PAPER))
    # paper: 9 revolutions at 6 rpm = 90 s (a window of 8 and the warm-up,
    # coupling.statistics.window_length); 90 s / dt steps x 500 beads x 162 ns
    assert c["duration_s"] == pytest.approx(90.0)
    assert c["wall_s"] == pytest.approx(90.0 / c["time_step_s"] * 500 * NS_PER_BEAD_STEP * 1e-9)
    text = " ".join(out.split())
    assert "default --duration 90 s (9 revolutions)" in text
    assert f"expected wall time ~{c['wall_s']:.0f} s" in text and "AMD EPYC" in text
    rc, out, _ = lyodrum("calibrate", "--help")  # without a scene: the rule, not the figures
    assert rc == 0 and "162 ns" in out and "default 9 drum revolutions" in " ".join(out.split())


def test_a_short_calibration_is_refused_before_any_run(tmp_path):
    out = tmp_path / "s.stats.json"
    rc, _, err = lyodrum("calibrate", PAPER, "--out", out, "--duration", "15 s")
    assert rc == 2 and not out.exists()
    assert err.strip().count("\n") == 0
    assert err.startswith("--duration: 15 s is 1.5 drum revolutions") and "--allow-short" in err
    # the window the estimate's ends need (8 revolutions) and the run that holds it (8.5)
    assert "at least 8 " in err and "a run at least 8.5 (85 s" in err


def test_an_allowed_short_calibration_is_flagged_and_every_estimate_says_so(tmp_path):
    """A 1 s calibration at 30 rpm (0.5 revolutions) with --allow-short: the file says short,
    the calibration cache keeps it, and an estimate on it carries the note."""
    from cli.main import main
    from coupling.estimate.reduced_run import run_reduced

    small = ["beads.count=40", "drum.diameter=50 mm", "drum.length=15 mm", "drum.speed=30 rpm"]
    out = tmp_path / "short.stats.json"
    argv = ["calibrate", str(PAPER), "--out", str(out), "--duration", "1 s"]
    argv += sum((["--set", s] for s in small), [])
    assert main(argv) == 2 and not out.exists()
    assert main(argv + ["--allow-short"]) == 0
    stats = read_statistics(out)
    p = stats.provenance
    assert p["short_window"] is True and p["requested_s"] == pytest.approx(1.0)
    assert p["window_revolutions"] == pytest.approx(stats.window_s * 0.5, rel=1e-9)
    scene = load(PAPER, small + [f"reduced.statistics={json.dumps(str(out))}",
                                 "reduced.replicates=2", "process.duration=1 h"])
    assert cc.lookup(scene) is not None
    notes = run_reduced(scene).summary["notes"]
    assert any(n.startswith("short calibration:") and "< 8" in n and "-2.4 %" in n
               for n in notes), notes
    # a record without the flag (the shipped files) has no such note
    notes = run_reduced(load(SMALL, QUICK)).summary["notes"]
    assert not any("short calibration" in n for n in notes)


def test_check_duration_boundaries():
    with pytest.raises(InputError, match="--allow-short"):
        from coupling.statistics.calibrate import check_duration

        check_duration(load(PAPER), 84.9, False)
    from coupling.statistics.calibrate import check_duration

    check_duration(load(PAPER), 85.0, False)  # exactly 8.5 revolutions: a window of 8 and more
    check_duration(load(PAPER), 1.0, True)
    check_duration(load(PAPER, ["drum.speed=0 rpm"]), 1.0, False)  # a bed at rest
