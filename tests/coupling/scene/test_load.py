"""Scene loading: SI values of the paper scene, defaults, overrides, immutability, digest, the
residual-limit rule (docs/model.md §1) and T_sub from IAPWS R14-08 (docs/sources.md §7)."""
from __future__ import annotations

import dataclasses
import math
from pathlib import Path

import pytest

from coupling.scene import load as scene_module
from coupling.scene import settings as S
from coupling.errors import InputError
from coupling.scene.load import load, parse_duration, require_statistics
from tests.common import PAPER

PAPER_TEXT = PAPER.read_text()

MINIMAL = """
[drum]
diameter = "120 mm"
length = "40 mm"
speed = "6 rpm"
wall_temperature = "20 degC"
[beads]
count = 500
diameter = "5 mm"
dry_mass = "63.5 mg"
initial_temperature = "-40 degC"
initial_water_content = 0.33
[material]
porosity = 0.34
dry_conductivity = "0.24 W/m/K"
dry_heat_capacity = "1674 J/kg/K"
desorption_threshold = 0.105
desorption_slope = "0.001 1/K"
[process]
pressure = "0.5 mbar"
duration = "400 h"
water_content_limit = 0.07
"""


def write(tmp_path: Path, text: str, name: str = "scene.toml") -> Path:
    path = tmp_path / name
    path.write_text(text)
    return path


def test_paper_scene_si_values():
    sc = load(PAPER)
    assert sc.name == "paper-drum"
    assert sc.drum.diameter == pytest.approx(0.120, rel=1e-15)
    assert sc.drum.length == pytest.approx(0.040, rel=1e-15)
    assert sc.drum.speed == pytest.approx(6 * 2 * math.pi / 60, rel=1e-12)  # 0.6283 rad/s
    assert sc.drum.wall_temperature == pytest.approx(293.15, abs=1e-9)
    assert sc.drum.end_caps == "adiabatic"
    assert sc.beads.count == 500
    assert sc.beads.diameter == pytest.approx(5e-3, rel=1e-15)
    assert sc.beads.dry_mass == pytest.approx(63.5e-6, rel=1e-12)
    assert sc.beads.initial_temperature == pytest.approx(233.15, abs=1e-9)
    assert sc.beads.youngs_modulus == pytest.approx(25e9)
    assert sc.material.desorption_slope == pytest.approx(1e-3)
    assert sc.material.sublimation_enthalpy == pytest.approx(2.83e6)
    assert sc.process.pressure == pytest.approx(50.0, rel=1e-12)
    assert sc.process.sublimation_temperature == pytest.approx(246.45, abs=1e-9)
    assert sc.process.sublimation_temperature_source == "scene"
    assert sc.process.duration == pytest.approx(400 * 3600.0)
    assert sc.reduced.beads == 500 and sc.reduced.replicates == 8
    assert sc.reduced.statistics == PAPER.parent / "paper_drum.stats.json"
    assert sc.dem.time_step is None and sc.reduced.time_step is None
    assert sc.effects.on() == ("gravity", "rolling_friction", "wall_conduction", "bead_conduction", "drying")
    assert len(sc.digest) == 64


def test_minimal_scene_takes_documented_defaults(tmp_path):
    sc = load(write(tmp_path, MINIMAL, "mini.toml"))
    assert sc.name == "mini" and sc.description == ""
    assert sc.drum == S.Drum(diameter=sc.drum.diameter, length=sc.drum.length, speed=sc.drum.speed,
                             wall_temperature=sc.drum.wall_temperature)
    # the paper's effects: contact conduction and drying on, the paths beyond the paper off
    assert sc.effects == S.SCENE_EFFECTS
    assert sc.effects.on() == ("gravity", "rolling_friction", "wall_conduction",
                               "bead_conduction", "drying")
    assert sc.dem == S.Dem() and sc.indicators == S.Indicators()
    assert sc.reduced.beads == sc.beads.count  # default: one batch
    assert sc.reduced.statistics is None and sc.reduced.contacts.model == "statistics"
    assert sc.material.desorption_enthalpy == 0.0 and sc.material.ice_density == 917.0
    # T_sub from IAPWS R14-08 at 50 Pa: -27.34 degC (docs/sources.md §7)
    assert sc.process.sublimation_temperature == pytest.approx(245.81, abs=0.01)
    assert sc.process.sublimation_temperature_source == "IAPWS R14-08 at 50 Pa"
    with pytest.raises(InputError, match="no statistics file given"):
        require_statistics(sc)


def test_overrides_are_applied_and_recorded():
    sc = load(PAPER, ["beads.count=1", "drum.speed=3 rpm", "effects.drying=false",
                      "process.sublimation_temperature=auto", 'name="renamed"'])
    assert sc.beads.count == 1 and sc.reduced.beads == 1
    assert sc.drum.speed == pytest.approx(math.pi / 10)
    assert sc.effects.drying is False
    assert sc.process.sublimation_temperature == pytest.approx(245.815, abs=1e-3)
    assert sc.name == "renamed"
    assert sc.overrides == ("beads.count=1", "drum.speed=3 rpm", "effects.drying=false",
                            "process.sublimation_temperature=auto", 'name="renamed"')
    # the later override wins; a nested key is created where the file has none
    assert load(PAPER, ["beads.count=3", "beads.count=4"]).beads.count == 4
    assert load(PAPER, ["reduced.contacts.wall_conductance=2e-3 W/K"]).reduced.contacts.wall_conductance == 2e-3


def test_override_values_read_as_toml():
    assert scene_module.parse_override("beads.count=12") == ("beads.count", 12)
    assert scene_module.parse_override("a.b = 0.5") == ("a.b", 0.5)
    assert scene_module.parse_override("a=true") == ("a", True)
    assert scene_module.parse_override("drum.speed=3 rpm") == ("drum.speed", "3 rpm")
    assert scene_module.parse_override('a="x=y"') == ("a", "x=y")
    with pytest.raises(InputError) as err:
        scene_module.parse_override("beads.count")
    assert err.value.file == "--set"


def test_scene_is_immutable():
    sc = load(PAPER)
    with pytest.raises(dataclasses.FrozenInstanceError):
        sc.beads.count = 3
    with pytest.raises(dataclasses.FrozenInstanceError):
        sc.drum = None
    assert isinstance(sc.beads.at, tuple) and isinstance(sc.overrides, tuple)


def test_digest_is_stable_and_follows_the_physics(tmp_path):
    base = load(PAPER)
    assert load(PAPER).digest == base.digest
    assert load(PAPER, ["drum.speed=6 rpm"]).digest == base.digest  # same resolved value
    assert load(PAPER, ["drum.speed=7 rpm"]).digest != base.digest
    assert load(PAPER, ["beads.seed=2"]).digest != base.digest
    assert load(PAPER, ['description="other words"']).digest == base.digest  # labels only
    # the same scene in another directory: same digest (statistics path taken as written)
    assert load(write(tmp_path, PAPER_TEXT, "paper_drum.toml")).digest == base.digest


def test_statistics_path_is_relative_to_the_scene(tmp_path):
    sc = load(write(tmp_path, PAPER_TEXT))
    assert sc.reduced.statistics == tmp_path / "paper_drum.stats.json"
    with pytest.raises(InputError, match="does not exist") as err:
        require_statistics(sc)
    assert err.value.keys == ("reduced.statistics",)
    (tmp_path / "paper_drum.stats.json").write_text("{}")
    assert require_statistics(sc) == tmp_path / "paper_drum.stats.json"


def test_placements(tmp_path):
    text = PAPER_TEXT.replace("count = 500", "count = 2") + """
[[beads.at]]
position = ["0 mm", "-50 mm", "0 mm"]
velocity = ["0 m/s", "-1 m/s", "0 m/s"]
[[beads.at]]
position = ["5 mm", "-50 mm", "0 mm"]
"""
    sc = load(write(tmp_path, text))
    assert sc.beads.at[0] == S.Placement(position=(0.0, -0.05, 0.0), velocity=(0.0, -1.0, 0.0))
    assert sc.beads.at[1].position == pytest.approx((0.005, -0.05, 0.0)) and sc.beads.at[1].velocity == (0, 0, 0)
    # touching (centres one diameter apart) is allowed, 1 um closer is an overlap
    with pytest.raises(InputError, match="overlap"):
        load(write(tmp_path, text.replace('"5 mm", "-50 mm"', '"4.999 mm", "-50 mm"')))
    # touching the wall is inside; 1 um further is outside
    load(write(tmp_path, text.replace('"0 mm", "-50 mm"', '"0 mm", "-57.5 mm"')))
    with pytest.raises(InputError, match="not inside the drum"):
        load(write(tmp_path, text.replace('"0 mm", "-50 mm"', '"0 mm", "-57.501 mm"')))


@pytest.mark.parametrize("limit, ok", [(0.0584, True), (0.0583, False), (0.02, False)])
def test_residual_limit_with_desorption(limit, ok):
    # residual 0.105 - 0.001 (293.15 - 246.45) = 0.0583 (docs/model.md §3)
    call = lambda: load(PAPER, [f"process.water_content_limit={limit}"])  # noqa: E731
    if ok:
        assert call().process.water_content_limit == limit
    else:
        with pytest.raises(InputError, match="residual") as err:
            call()
        assert "process.water_content_limit" in err.value.keys
        assert "process.sublimation_temperature" in err.value.keys


def test_residual_limit_without_desorption():
    flat = "material.desorption_slope=0 1/K"
    assert load(PAPER, [flat, "process.water_content_limit=0.105"]).process.water_content_limit == 0.105
    with pytest.raises(InputError, match="X_des = 0.105"):
        load(PAPER, [flat, "process.water_content_limit=0.1049"])


def test_cold_wall_is_not_an_error():
    # nothing sublimates; the run reports "not dry" later (docs/outputs.md §1)
    sc = load(PAPER, ["drum.wall_temperature=-30 degC", "process.water_content_limit=0.01"])
    assert sc.drum.wall_temperature < sc.process.sublimation_temperature


def test_unit_forms_and_temperature_difference():
    sc = load(PAPER, ["indicators.temperature_rise=1 delta_degC", "drum.wall_temperature=68 degF",
                      "reduced.time_step=2 min", "dem.time_step=1e-5 s", "process.duration=1.5 d"])
    assert sc.indicators.temperature_rise == pytest.approx(1.0)
    assert sc.drum.wall_temperature == pytest.approx(293.15)
    assert sc.reduced.time_step == 120.0 and sc.dem.time_step == 1e-5
    assert sc.process.duration == pytest.approx(1.5 * 86400)
    with pytest.raises(InputError, match="not a difference"):
        load(PAPER, ["indicators.temperature_rise=1 degC"])


def test_parse_duration():
    assert parse_duration("10 s", "--every") == 10.0
    assert parse_duration("10s", "--every") == 10.0
    assert parse_duration("2 h", "--every") == 7200.0
    for bad in ("10", "10 kg", "-1 s", "soon"):
        with pytest.raises(InputError) as err:
            parse_duration(bad, "--every")
        assert str(err.value).startswith("--every: ")


def test_syntax_error_names_the_line(tmp_path):
    path = write(tmp_path, PAPER_TEXT.replace("count = 500", "count = = 500"))
    with pytest.raises(InputError, match=r"line 21") as err:
        load(path)
    assert err.value.file == str(path)


def test_input_error_message_is_one_line():
    e = InputError("scenes/x.toml", ("drum.diameter", "beads.diameter"), "too\nbig")
    assert str(e) == "scenes/x.toml: drum.diameter, beads.diameter: too big"
    assert str(InputError("f.toml", "", "no such scene file")) == "f.toml: no such scene file"


# --- robustness: whatever a --set puts into whatever key, the loader answers with a Scene or an
# InputError, never another exception (no traceback on any input).
from hypothesis import HealthCheck, given, settings  # noqa: E402
from hypothesis import strategies as st  # noqa: E402

from coupling.scene.schema import all_keys  # noqa: E402

_VALUES = st.one_of(
    st.booleans(), st.integers(-10**6, 10**20), st.floats(allow_nan=True, allow_infinity=True),
    st.sampled_from(["", "auto", "0", "-1 mm", "1e400 K", "3 rpm", "20 degC", "-300 degC", "1 delta_degC",
                     "5 mm", "mm", "1 Hz", "2 * mm", "[1, 2]", "{}", "(", "1 mm mm", "0.5 mbar", "NaN mm",
                     '["0 mm", "0 mm", "0 mm"]', "[{position = [\"0 mm\", \"0 mm\", \"0 mm\"]}]"]),
    st.text(max_size=12),
)


def _as_override_text(value) -> str:
    if isinstance(value, bool):
        return "true" if value else "false"
    return repr(value) if isinstance(value, (int, float)) else value


@settings(max_examples=300, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(key=st.sampled_from(all_keys() + ["drum.nope", "nope", "beads.at.position"]), value=_VALUES)
def test_any_override_gives_a_scene_or_an_input_error(key, value):
    item = f"{key}={_as_override_text(value)}"
    try:
        sc = load(PAPER, [item])
    except InputError as exc:
        assert "\n" not in str(exc) and str(exc)
    else:
        assert isinstance(sc, S.Scene) and sc.overrides == (item,)


def test_loads_matches_load(tmp_path):
    from coupling.scene.load import loads

    assert loads(PAPER_TEXT, PAPER).digest == load(PAPER).digest
    assert loads(PAPER_TEXT, PAPER) == load(PAPER)
    with pytest.raises(InputError, match="line 21"):
        loads(PAPER_TEXT.replace("count = 500", "count = = 500"), "x.toml")


def test_sweep_axes_split_values_at_top_level_commas():
    from coupling.scene.load import sweep_axes

    axes = sweep_axes(PAPER, ["drum.speed=3 rpm, 6 rpm", 'beads.at=[{position = ["0 mm", "0 mm", "0 mm"]}],[]',
                              'name="a,b",c'])
    assert axes == [("drum.speed", ("3 rpm", "6 rpm")),
                    ("beads.at", ('[{position = ["0 mm", "0 mm", "0 mm"]}]', "[]")),
                    ("name", ('"a,b"', "c"))]
    # each value is a plain override of its point
    assert load(PAPER, [f"drum.speed={axes[0][1][0]}"]).drum.speed == pytest.approx(math.pi / 10)
    for bad, match in [(["drum.speed=3 rpm,,6 rpm"], "empty value"), (["drum.speed"], "KEY=V1"),
                       (["beads.count=1", "beads.count=2"], "swept twice"), (["drum.sped=1 rpm"], "unknown key")]:
        with pytest.raises(InputError, match=match):
            sweep_axes(PAPER, bad)


# ------------------------------------------------- the [fit] table (coupling.scene.load._fit_table)
FIT_TABLE = {
    "keys": '["drum.emissivity", "material.dry_conductivity"]',
    "values": "[0.85, 0.24]",
    "lower": "[0.1, 0.1]",
    "upper": "[1.0, 1.0]",
    "scales": '["linear", "log"]',
    "identifiable": "[true, true]",
    "covariance": "[[1e-4, 1e-6], [1e-6, 4e-4]]",
}


def _with_fit(**changes) -> str:
    table = {**FIT_TABLE, **changes}
    return PAPER_TEXT + '\n[fit]\ndata = "data.csv"\n' + "".join(f"{k} = {v}\n" for k, v in table.items())


def test_fit_table_is_read():
    fit = scene_module.loads(_with_fit(), PAPER).fit
    assert fit.keys == ("drum.emissivity", "material.dry_conductivity")
    assert fit.values == (0.85, 0.24) and fit.scales == ("linear", "log")
    assert fit.covariance == ((1e-4, 1e-6), (1e-6, 4e-4)) and fit.draws == 16
    assert load(PAPER).fit is None


@pytest.mark.parametrize("changes, words", [
    ({"values": "[0.85]"}, ("fit.keys, fit.values", "fit.values has 1 entries for 2 keys")),
    ({"upper": "[1.0, 1.0, 1.0]"}, ("fit.upper has 3 entries for 2 keys",)),
    ({"identifiable": "[true]"}, ("fit.identifiable has 1 entries",)),
    ({"covariance": "[[1e-4, 0.0]]"}, ("fit.covariance", "expected 2 rows of 2 numbers")),
    ({"covariance": "[[1e-4, 0.0], [0.0]]"}, ("fit.covariance", "expected 2 rows of 2 numbers")),
    ({"covariance": "[[1e-4, 1e-6], [2e-6, 4e-4]]"}, ("fit.covariance", "not symmetric: [1][0] = 2e-06")),
    ({"covariance": "[[1e-4, 0.0], [0.0, -4e-4]]"}, ("fit.covariance", "entry [1][1] (a variance) is negative")),
    ({"values": "[0.05, 0.24]"}, ("fit.values", "entry 0 (drum.emissivity)", "outside its bounds [0.1, 1]")),
    ({"values": "[0.85, 2.0]"}, ("fit.values", "entry 1 (material.dry_conductivity)", "outside")),
    ({"keys": '["drum.emisivity", "material.dry_conductivity"]'},
     ("fit.keys", "entry 0: unknown key 'drum.emisivity'", '"drum.emissivity"')),
    ({"keys": '["drum.emissivity", "drum.emissivity"]'}, ("fit.keys", "drum.emissivity is given twice")),
    ({"values": "[0.85, 0.0]", "lower": "[0.1, 0.0]"}, ("fit.scales", "a log scale needs a positive value")),
])
def test_inconsistent_fit_table_is_refused(changes, words):
    with pytest.raises(InputError) as e:
        scene_module.loads(_with_fit(**changes), PAPER)
    text = str(e.value)
    assert text.startswith(f"{PAPER}: fit."), text
    for w in words:
        assert w in text, text


def test_inconsistent_fit_table_exits_2(tmp_path, capsys):
    from cli.main import main

    scene = tmp_path / "fitted.toml"
    scene.write_text(_with_fit(values="[0.05, 0.24]").replace(
        '"paper_drum.stats.json"', repr(str(PAPER.with_name("paper_drum.stats.json")))))
    assert main(["estimate", str(scene), "--json"]) == 2
    out, err = capsys.readouterr()
    assert out == "" and err.count("\n") == 1 and "fit.values" in err and str(scene) in err
