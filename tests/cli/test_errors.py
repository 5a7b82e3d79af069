"""Bad-input battery (docs/scene-reference.md: malformed scenes and command
lines through the real command line. Each must exit 2 with exactly one line on stderr that names
the file (or option), the key(s) and the reason; nothing on stdout; no traceback anywhere.

Scenes are the shipped paper scene with one edit each. The processes run a few at a time (each
is ~0.4 s of interpreter and pint start-up); every case is then checked on its own.
"""
from __future__ import annotations

import re
import subprocess
import sys
from concurrent.futures import ThreadPoolExecutor
from pathlib import Path

import pytest
from tests.common import ROOT

PAPER_TEXT = (ROOT / "scenes" / "paper_drum.toml").read_text()
SCENE = "{scene}"  # placeholder for the case's scene path in argv and in the expected file
ESTIMATE = ("estimate", SCENE)


def case(name, edits=(), argv=ESTIMATE, file=SCENE, keys=(), reason=""):
    """One bad input: ``edits`` are (old, new) replacements of the paper scene's text (first
    occurrence; each must apply), ``file`` what the line starts with, ``reason`` a regex."""
    return pytest.param(dict(edits=edits, argv=argv, file=file, keys=keys, reason=reason), id=name)


CASES = [
    # --- the file itself
    case("toml-syntax", [("count = 500", "count = = 500")], reason=r"TOML syntax error.*line 21"),
    case("toml-unclosed-string", [('length = "40 mm"', 'length = "40 mm')], reason=r"TOML syntax error.*line \d+"),
    case("missing-scene-file", argv=("estimate", "{dir}/nowhere.toml"), file="{dir}/nowhere.toml",
         reason="no such scene file"),
    case("scene-is-directory", argv=("estimate", "{dir}"), file="{dir}", reason="is a directory"),
    # --- keys and sections
    case("unknown-key-suggests", [('diameter = "120 mm"', 'diamter = "120 mm"')], keys=["drum.diamter"],
         reason='unknown key .did you mean "drum.diameter"'),
    case("unknown-section", [("[effects]", "[efects]")], keys=["efects"],
         reason='unknown section .did you mean "effects"'),
    case("unknown-top-level-key", [('name = "paper-drum"', 'nmae = "paper-drum"')], keys=["nmae"],
         reason='did you mean "name"'),
    case("unknown-nested-key", [('model = "statistics"', 'modle = "statistics"')], keys=["reduced.contacts.modle"],
         reason='did you mean "reduced.contacts.model"'),
    case("missing-required-key", [('dry_mass = "63.5 mg"', "")], keys=["beads.dry_mass"],
         reason="missing required key"),
    case("missing-required-keys", [('pressure = "0.5 mbar"', ""), ("water_content_limit = 0.07", "")],
         keys=["process.pressure", "process.water_content_limit"], reason="missing required keys"),
    case("section-not-a-table", [('name = "paper-drum"', 'dem = 3\nname = "paper-drum"'), ("[dem]\n", "")],
         keys=["dem"], reason="expected a table"),
    # --- units
    case("missing-unit-number", [('diameter = "5 mm"', "diameter = 5")], keys=["beads.diameter"],
         reason="missing unit.*length"),
    case("missing-unit-string", [('length = "40 mm"', 'length = "40"')], keys=["drum.length"], reason="missing unit"),
    case("unknown-unit", [('"63.5 mg"', '"63.5 mgg"')], keys=["beads.dry_mass"], reason='unknown unit "mgg"'),
    case("wrong-dimension-mass-for-length", [('"120 mm"', '"120 kg"')], keys=["drum.diameter"],
         reason=r'expected a length.*"120 kg" \(a mass\)'),
    case("wrong-dimension-temperature", [('"20 degC"', '"20 m"')], keys=["drum.wall_temperature"],
         reason="expected a temperature"),
    case("speed-without-angle", [('"6 rpm"', '"0.1 Hz"')], keys=["drum.speed"], reason="no angle"),
    case("number-given-as-string", [("porosity = 0.34", 'porosity = "0.34"')], keys=["material.porosity"],
         reason="plain number"),
    case("temperature-difference-in-degC", [('"1 K"', '"1 degC"')], keys=["indicators.temperature_rise"],
         reason="not a difference"),
    # --- values out of range
    case("negative-mass", [('"63.5 mg"', '"-63.5 mg"')], keys=["beads.dry_mass"], reason="must be positive"),
    case("zero-diameter", [('diameter = "5 mm"', 'diameter = "0 mm"')], keys=["beads.diameter"],
         reason="must be positive"),
    case("zero-count", [("count = 500", "count = 0")], keys=["beads.count"], reason="at least 1"),
    case("fractional-count", [("count = 500", "count = 500.5")], keys=["beads.count"], reason="whole number"),
    case("negative-duration", [('duration = "400 h"', 'duration = "-4 h"')], keys=["process.duration"],
         reason="must be positive"),
    case("porosity-above-one", [("porosity = 0.34", "porosity = 1.3")], keys=["material.porosity"],
         reason=r"in \[0, 1\)"),
    case("porosity-negative", [("porosity = 0.34", "porosity = -0.1")], keys=["material.porosity"],
         reason=r"in \[0, 1\)"),
    case("restitution-above-one", [("restitution = 0.5", "restitution = 1.5")], keys=["beads.restitution"],
         reason=r"in \(0, 1\]"),
    case("friction-negative", [("friction = 0.5", "friction = -0.2")], keys=["beads.friction"], reason=r"in \[0, 1\]"),
    case("poisson-half", [("poisson_ratio = 0.4", "poisson_ratio = 0.5")], keys=["beads.poisson_ratio"],
         reason=r"in \[0, 0.5\)"),
    case("below-absolute-zero-celsius", [('"-40 degC"', '"-300 degC"')], keys=["beads.initial_temperature"],
         reason="absolute zero"),
    case("below-absolute-zero-kelvin", [('"20 degC"', '"-5 K"')], keys=["drum.wall_temperature"],
         reason="absolute zero"),
    case("not-a-bool", [("gravity = true", 'gravity = "yes"')], keys=["effects.gravity"], reason="true or false"),
    case("bad-end-caps", [('end_caps = "adiabatic"', 'end_caps = "heatd"')], keys=["drum.end_caps"],
         reason='one of "adiabatic", "heated"'),
    case("bad-contact-model", [('model = "statistics"', 'model = "statistic"')], keys=["reduced.contacts.model"],
         reason='one of "statistics", "constant"'),
    case("thermal-scaling-below-one", [("thermal_time_scaling = 1", "thermal_time_scaling = 0.5")],
         keys=["dem.thermal_time_scaling"], reason="at least 1"),
    case("stiffness-scaling-zero", [("stiffness_scaling = 0.001", "stiffness_scaling = 0")],
         keys=["dem.stiffness_scaling"], reason=r"in \(0, 1\]"),
    case("time-step-word", [('time_step = "auto" ', 'time_step = "fast" ')], keys=["dem.time_step"],
         reason='"auto" or a duration'),
    case("replicates-zero", [("replicates = 8", "replicates = 0")], keys=["reduced.replicates"], reason="at least 1"),
    # --- inconsistent values
    case("beads-cannot-fit-volume", [("count = 500", "count = 5000")],
         keys=["beads.count", "beads.diameter", "drum.diameter", "drum.length"], reason="cannot fit the drum"),
    case("bead-larger-than-drum", [('diameter = "5 mm"', 'diameter = "50 mm"')],
         keys=["beads.diameter", "drum.length"], reason="cannot fit"),
    case("unreachable-limit-desorbing", [("water_content_limit = 0.07", "water_content_limit = 0.05")],
         keys=["process.water_content_limit", "material.desorption_slope", "drum.wall_temperature"],
         reason="residual .* = 0.0583"),
    case("unreachable-limit-no-desorption", [('"0.001 1/K"', '"0 1/K"')],
         keys=["process.water_content_limit", "material.desorption_threshold"], reason="X_des = 0.105"),
    case("pressure-above-triple-point", [('sublimation_temperature = "-26.7 degC"', ""),
                                         ('"0.5 mbar"', '"10 mbar"')], keys=["process.pressure"],
         reason="IAPWS R14-08"),
    case("placements-count-mismatch", [("[effects]", '[[beads.at]]\nposition = ["0 mm", "-50 mm", "0 mm"]\n[effects]')],
         keys=["beads.at", "beads.count"], reason="one per bead"),
    case("placements-overlap", [("count = 500", "count = 2"),
                                ("[effects]", '[[beads.at]]\nposition = ["0 mm", "-50 mm", "0 mm"]\n'
                                              '[[beads.at]]\nposition = ["3 mm", "-50 mm", "0 mm"]\n[effects]')],
         keys=["beads.at[0].position", "beads.at[1].position"], reason="overlap"),
    case("placement-outside-drum", [("count = 500", "count = 1"),
                                    ("[effects]", '[[beads.at]]\nposition = ["0 mm", "-70 mm", "0 mm"]\n[effects]')],
         keys=["beads.at[0].position"], reason="not inside the drum"),
    case("placement-two-components", [("count = 500", "count = 1"),
                                      ("[effects]", '[[beads.at]]\nposition = ["0 mm", "-7 mm"]\n[effects]')],
         keys=["beads.at[0].position"], reason="three components"),
    case("placement-unknown-key", [("count = 500", "count = 1"),
                                   ("[effects]", '[[beads.at]]\nposition = ["0 mm", "0 mm", "0 mm"]\n'
                                                 'velocty = ["0 m/s", "0 m/s", "0 m/s"]\n[effects]')],
         keys=["beads.at[0].velocty"], reason='did you mean "beads.at\\[0\\].velocity"'),
    case("missing-statistics-file", keys=["reduced.statistics"], reason="does not exist"),
    case("no-statistics-given", [('statistics = "paper_drum.stats.json"', "")], keys=["reduced.statistics"],
         reason="no statistics file given"),
    # --- --set
    case("set-without-equals", argv=ESTIMATE + ("--set", "beads.count"), file="--set", reason="expected KEY=VALUE"),
    case("set-empty-value", argv=ESTIMATE + ("--set", "beads.count="), file="--set", keys=["beads.count"],
         reason="no value"),
    case("set-unknown-key", argv=ESTIMATE + ("--set", "drum.diamter=1 mm"), keys=["drum.diamter"],
         reason='unknown key in --set .did you mean "drum.diameter"'),
    case("set-bad-value", argv=ESTIMATE + ("--set", "drum.speed=fast"), keys=["drum.speed"],
         reason=r"angular speed.*\(from --set\)"),
    case("set-whole-section", argv=ESTIMATE + ("--set", "drum=3"), keys=["drum"], reason="whole section"),
    case("sweep-set-unknown-key", argv=("sweep", SCENE, "--out", "{dir}/s.csv", "--set", "drum.diamter=1 mm,2 mm"),
         keys=["drum.diamter"], reason="unknown key in --set"),
    # --- durations and other options
    case("duration-wrong-unit", argv=("dem", SCENE, "--out", "{dir}/o", "--duration", "10 kg"), file="--duration",
         reason=r"expected a duration.*\(a mass\)"),
    case("duration-missing-unit", argv=("calibrate", SCENE, "--out", "{dir}/x.stats.json", "--duration", "10"),
         file="--duration", reason="missing unit"),
    case("every-not-positive", argv=ESTIMATE + ("--every", "0 s"), file="--every", reason="must be positive"),
    case("budget-word", argv=("validate", SCENE, "--budget", "soon"), file="--budget", reason="expected a duration"),
    case("bad-model-choice", argv=ESTIMATE + ("--model", "exact"), file="lyodrum estimate",
         reason="argument --model: invalid choice"),
    case("unknown-option", argv=ESTIMATE + ("--frobnicate",), file="lyodrum", reason="unrecognized arguments: --frobnicate"),
    case("missing-required-option", argv=("dem", SCENE), file="lyodrum dem", reason="required: --out"),
    case("workers-zero", argv=("sweep", SCENE, "--out", "{dir}/s.csv", "--workers", "0"), file="lyodrum sweep",
         reason="argument --workers"),
    case("unknown-command", argv=("estmate", SCENE), file="lyodrum", reason="invalid choice: 'estmate'"),
    case("missing-recording", argv=("replay", "{dir}/none.rrd"), file="{dir}/none.rrd", reason="no such recording"),
]


def _run(spec: dict, directory: Path, name: str):
    text = PAPER_TEXT
    for old, new in spec["edits"]:
        assert old in text, f"edit {old!r} does not apply to the paper scene"
        text = text.replace(old, new, 1)
    scene = directory / f"{name}.toml"
    scene.write_text(text)
    fill = lambda s: s.replace(SCENE, str(scene)).replace("{dir}", str(directory))  # noqa: E731
    argv = [fill(a) for a in spec["argv"]]
    proc = subprocess.run([sys.executable, "-m", "cli", *argv], capture_output=True, text=True, timeout=120,
                          cwd=ROOT)
    return proc, fill(spec["file"]), [fill(k) for k in spec["keys"]]


@pytest.fixture(scope="module")
def outcomes(tmp_path_factory):
    directory = tmp_path_factory.mktemp("bad_inputs")
    specs = {p.id: p.values[0] for p in CASES}
    with ThreadPoolExecutor(max_workers=3) as pool:
        futures = {name: pool.submit(_run, spec, directory, name) for name, spec in specs.items()}
        return {name: f.result() for name, f in futures.items()}


def test_battery_is_large_enough():
    assert len(CASES) >= 30


@pytest.mark.parametrize("spec", CASES)
def test_bad_input_exits_2_with_one_line(spec, outcomes, request):
    name = request.node.callspec.id
    proc, file, keys = outcomes[name]
    assert "Traceback" not in proc.stderr + proc.stdout
    assert proc.returncode == 2, proc.stderr
    assert proc.stdout == ""
    lines = proc.stderr.strip().splitlines()
    assert len(lines) == 1, proc.stderr
    line = lines[0]
    assert line.startswith(file + ": "), line
    for key in keys:
        assert key in line, (key, line)
    assert re.search(spec["reason"], line), line
