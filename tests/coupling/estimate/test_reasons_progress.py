"""What the tool says is true (issue 18, item 8): each reason string against a case that
produces it, the energy closure where no heat moved, the progress bars ending at the run's
actual stop with one rate, and a copied scene's statistics file."""
import re
import shutil
import subprocess
import sys
from dataclasses import replace
from pathlib import Path
from types import SimpleNamespace

import pytest

from coupling.errors import InputError
from coupling.estimate.reduced_run import estimate_fields, run_reduced
from coupling.scene.load import SHIPPED_SCENES, load, require_statistics
from coupling.output.summary_text import estimate_summary
from tests.common import cli_env

ROOT = Path(__file__).resolve().parents[3]
PAPER = ROOT / "scenes" / "paper_drum.toml"


def estimate(*sets, replicates=2):
    sc = load(PAPER, list(sets))
    sc = replace(sc, reduced=replace(sc.reduced, replicates=replicates))
    out = run_reduced(sc)
    return out.summary, estimate_summary(estimate_fields(sc, out.summary))


def test_a_limit_above_the_ice_free_content_says_why_the_primary_end_is_missing():
    """water_content_limit = 0.20 > X_des = 0.105: every bead is dry (at ~35 h) while beads
    still hold ice; the run stopped because they were dry, not at the 400 h cap."""
    s, text = estimate("process.water_content_limit=0.2")
    assert s["drying_end_s"] is not None and s["drying_end_s"] < 50 * 3600
    assert s["stopped_by"] == "dry" and s["primary_drying_end_s"] is None
    assert "above the ice-free water content" in s["primary_drying_end_reason"]
    assert "not reached within" not in text
    assert "every bead dry" in text


def test_the_cap_is_named_with_the_beads_still_wet_and_still_icy():
    s, text = estimate("process.duration=50 h")
    assert s["stopped_by"] == "duration" and s["drying_end_s"] is None
    assert s["reason"].startswith("not reached within process.duration = 50 h:")
    assert f"{s['wet_beads']} beads still above the limit" in s["reason"] and s["wet_beads"] > 0
    # primary drying takes ~72 h: at 50 h beads still hold ice, and the reason says so
    assert s["primary_drying_end_reason"].startswith("not reached within process.duration")
    assert "beads still held ice" in s["primary_drying_end_reason"]
    assert "the cap process.duration" in text


@pytest.mark.parametrize("sets, words", [
    (["drum.wall_temperature=-30 degC"], "not above the sublimation temperature"),
    (["effects.drying=false"], "effects.drying is off"),
    (["effects.wall_conduction=false"], "effects.wall_conduction is off"),
])
def test_scenes_that_cannot_dry_say_why_for_both_ends(sets, words):
    s, text = estimate(*sets, "process.duration=2 h", "reduced.allow_other_mechanics=true")
    assert words in s["reason"] and words in s["primary_drying_end_reason"]
    assert text.count(words) == 2


def test_no_heat_moved_no_energy_closure_is_claimed():
    s, text = estimate("effects.wall_conduction=false", "process.duration=2 h")
    assert s["heat_delivered_J"] == 0.0
    assert "energy closure 0.00e+00" not in text
    assert "no heat reached the beads" in text


def test_the_estimate_bar_ends_at_the_stop_with_one_rate(capsys):
    from coupling.commands.estimate import _ProcessBar

    bar = _ProcessBar(400 * 3600.0)
    bar.bar.start_t -= 10.0  # as if the run had been going for 10 s: the bar shows
    bar.update(100 * 3600.0, 400 * 3600.0)
    bar.finish(128.5 * 3600.0, "every bead dry")
    bar.close()
    last = capsys.readouterr().err.replace("\r", "\n").strip().splitlines()[-1]
    assert "128.5/128.5 h process time" in last and "100%" in last and "every bead dry" in last
    assert len(re.findall(r"h/s|s/h", last)) == 1


def test_an_interrupted_estimate_bar_keeps_its_cap_and_ends_its_line(capsys):
    from coupling.commands.estimate import _ProcessBar

    bar = _ProcessBar(400 * 3600.0)
    bar.bar.start_t -= 10.0
    bar.finish(116.6 * 3600.0, "interrupted", complete=False)
    bar.close()
    err = capsys.readouterr().err
    assert err.endswith("\n")  # what follows starts on its own line
    last = err.replace("\r", "\n").strip().splitlines()[-1]
    assert "116.6/400.0 h process time" in last and "interrupted" in last


def test_the_dem_bar_ends_at_the_stop_with_one_rate(capsys):
    from coupling.dem_run.setup import Progress

    bar = Progress(1000, 0, 1e-5, 500, "validate")
    for step in (100, 400, 600):
        bar(SimpleNamespace(step=step, time=step * 1e-5))
    bar.close(SimpleNamespace(step=600, time=6e-3), "every bead dry")
    last = capsys.readouterr().err.replace("\r", "\n").strip().splitlines()[-1]
    assert "100%" in last and "600/600 steps" in last and "every bead dry" in last
    assert len(re.findall(r"/s\b", last)) == 1  # one rate: steps/s without the compilation


def test_a_copied_scene_is_pointed_at_the_shipped_statistics(tmp_path):
    copy = tmp_path / "my_drum.toml"
    shutil.copy(PAPER, copy)
    with pytest.raises(InputError) as err:
        require_statistics(load(copy))
    text = str(err.value)
    assert str(SHIPPED_SCENES / "paper_drum.stats.json") in text
    assert "calibrate" not in text
    # beside the scene it is found there first
    shutil.copy(SHIPPED_SCENES / "paper_drum.stats.json", tmp_path / "paper_drum.stats.json")
    assert require_statistics(load(copy)) == tmp_path / "paper_drum.stats.json"
    # a name nobody ships: make one
    other = tmp_path / "other.toml"
    other.write_text(copy.read_text().replace('"paper_drum.stats.json"', '"mine.stats.json"'))
    with pytest.raises(InputError, match="lyodrum calibrate"):
        require_statistics(load(other))


def test_without_json_the_summary_is_on_stdout(tmp_path):
    p = subprocess.run([sys.executable, "-m", "cli", "estimate", str(PAPER), "--set",
                        "reduced.replicates=2", "--set", "process.water_content_limit=0.2"],
                       capture_output=True, text=True, cwd=ROOT, env=cli_env(), timeout=600)
    assert p.returncode == 0, p.stderr
    assert p.stdout.startswith("lyodrum estimate: paper-drum")
    assert "drying end (every bead X <= 0.2)" in p.stdout
    assert "drying end" not in p.stderr
