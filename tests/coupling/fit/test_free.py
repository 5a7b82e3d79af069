"""coupling.fit.free: which scene keys a fit may move, their bounds LO:HI in the key's units,
the scale the optimiser moves them on, and the round trip to scene text."""
from __future__ import annotations

import math

import pytest

from coupling.errors import InputError
from coupling.fit.free import override, parse_all, parse_free
from coupling.scene.load import load
from tests.common import PAPER

EFFECTS = ["effects.gas_conduction=true", "effects.radiation=true"]
CONSTANT = ['reduced.contacts.model="constant"', 'reduced.contacts.wall_conductance="2 mW/K"',
            "reduced.contacts.wall_contact_fraction=0.3"]


@pytest.fixture(scope="module")
def scene():
    return load(PAPER, EFFECTS)


def refused(scene, spec, *words, option="--free") -> str:
    with pytest.raises(InputError) as e:
        parse_free(scene, spec, option)
    text = str(e.value)
    key = spec.partition("=")[0]
    assert "\n" not in text
    assert text.startswith(f"{option}: {key}: "), text
    for w in words:
        assert w in text, text
    return text


@pytest.mark.parametrize("spec, words", [
    ("process.gas.acommodation", ("cannot be fitted: unknown key", '"process.gas.accommodation"')),
    ("drum", ("a section, not a key",)),
    ("process.gas", ("a section, not a key",)),
    ("drum.speed", ("mechanical", "calibration")),
    ("beads.diameter", ("mechanical", "calibration")),
    ("beads.diameter=4 mm:6 mm", ("mechanical", "calibration")),
    ("process.gas.cutoff", ("cannot be fitted", "calibration")),
    ("dem.time_step", ("cannot be fitted",)),
    ("reduced.replicates", ("cannot be fitted",)),
    ("dem.thermal_time_scaling", ("a setting of the model or its numerics",)),
    ("indicators.temperature_rise", ("a setting of the model or its numerics",)),
    ("process.duration", ("cannot be fitted", "a cap of the run")),
    ("process.water_content_limit", ("cannot be fitted", "drying criterion")),
    ("beads.seed", ("cannot be fitted", "random seed")),
    ("effects.radiation", ("not a numeric key",)),
    ("drum.end_caps", ("not a numeric key",)),
])
def test_refused_keys(scene, spec, words):
    refused(scene, spec, *words)


@pytest.mark.parametrize("spec, words", [
    ("material.dry_conductivity=1:0.3", ("the bounds are reversed or empty: 1 is not below 0.3",)),
    ("material.dry_conductivity=0.3:0.3", ("reversed or empty",)),
    ("drum.emissivity=0.1:0.5", ("the bounds 0.1:0.5 exclude the scene's value 0.85",)),
    ("drum.wall_temperature=30 degC:40 degC", ("exclude the scene's value 20 degC",)),
    ("material.dry_conductivity=0.1 m:1 W/m/K", ("bound '0.1 m'", "a thermal conductivity", "(a length)")),
    ("drum.emissivity=0.1 m:1", ("a bound of a dimensionless key is a plain number, got '0.1 m'",)),
    ("drum.emissivity=0.1", ("bounds are LO:HI",)),
    ("drum.emissivity=0.1:", ("bounds are LO:HI",)),
    ("drum.emissivity=0.1:0.5:1", ("bounds are LO:HI",)),
    ("drum.emissivity=0.1:2", ("bound '2'",)),  # outside the key's own range [0, 1]
])
def test_refused_bounds(scene, spec, words):
    refused(scene, spec, *words)


def test_parse_all_refuses_a_key_twice_and_none(scene):
    with pytest.raises(InputError, match=r"^--free: drum\.emissivity: given twice$"):
        parse_all(scene, ["drum.emissivity", "drum.emissivity=0.1:1"])
    with pytest.raises(InputError, match="name at least one key"):
        parse_all(scene, [])
    with pytest.raises(InputError, match=r"^fit\.keys: drum\.speed: cannot be fitted"):
        parse_all(scene, ["drum.speed"], "fit.keys")


def test_default_bounds_and_scales(scene):
    a = parse_free(scene, "process.gas.accommodation")
    assert (a.value, a.lower, a.upper, a.scale, a.unit, a.kind) == (0.7, 0.0, 1.0, "log", "", None)
    assert a.internal_bounds() == (-math.inf, pytest.approx(math.log(1 / 0.7)))
    e = parse_free(scene, "drum.emissivity=0.1:1")
    assert (e.lower, e.upper, e.scale) == (0.1, 1.0, "linear")  # exactly a decade: linear
    assert e.internal_bounds() == pytest.approx(((0.1 - 0.85) / 0.9, (1 - 0.85) / 0.9))
    d = parse_free(scene, "material.pore_diameter=0.1 um:100 um")
    assert d.scale == "log" and d.unit == "um"
    assert (d.lower, d.upper) == (pytest.approx(1e-7), pytest.approx(1e-4))
    w = parse_free(scene, "drum.wall_temperature")
    assert (w.scale, w.unit, w.value) == ("linear", "degC", 293.15)
    assert w.upper == math.inf
    k = parse_free(scene, "material.dry_conductivity=0.1:1")  # no unit: the scene's W/m/K
    assert (k.lower, k.upper, k.unit, k.scale) == (0.1, 1.0, "W/m/K", "linear")


def test_bounds_without_unit_take_the_scenes_unit():
    sc = load(PAPER, CONSTANT)
    g = parse_free(sc, "reduced.contacts.wall_conductance=1:10")  # the scene writes mW/K
    assert g.unit == "mW/K" and g.value == pytest.approx(2e-3)
    assert (g.lower, g.upper) == (pytest.approx(1e-3), pytest.approx(1e-2))
    assert g.in_unit(g.value) == pytest.approx(2.0)
    sc = load(PAPER, CONSTANT[:1] + ['reduced.contacts.wall_conductance="2e-3 W/K"'])
    g = parse_free(sc, "reduced.contacts.wall_conductance=1e-4:1e-2")
    assert g.unit == "W/K" and (g.lower, g.upper) == (pytest.approx(1e-4), pytest.approx(1e-2))
    assert g.scale == "log"  # two decades
    # a bound with its own unit is read in it
    g = parse_free(sc, "reduced.contacts.wall_conductance=0.1 mW/K:0.01 W/K")
    assert (g.lower, g.upper) == (pytest.approx(1e-4), pytest.approx(1e-2))


def test_the_unit_follows_a_set_override():
    sc = load(PAPER, ['drum.wall_temperature="300 K"'])
    w = parse_free(sc, "drum.wall_temperature=290:310")
    assert (w.unit, w.lower, w.upper) == ("K", 290.0, 310.0)


@pytest.mark.parametrize("spec, x", [
    ("process.gas.accommodation", 0.31),
    ("drum.emissivity=0.1:1", 0.42),
    ("material.pore_diameter=0.1 um:100 um", 3.7e-6),
    ("drum.wall_temperature", 301.4),
    ("drum.wall_temperature=10 degC:30 degC", 288.0),
])
def test_internal_round_trip_and_override(scene, spec, x):
    fk = parse_free(scene, spec)
    u = fk.to_internal(x)
    assert fk.from_internal(u) == pytest.approx(x, rel=1e-12)
    assert fk.to_internal(fk.value) == 0.0  # the optimiser starts at the scene's value
    h = 1e-6
    assert fk.dx_du(u) == pytest.approx((fk.from_internal(u + h) - fk.from_internal(u - h)) / (2 * h),
                                        rel=1e-5)
    sc = load(PAPER, [*EFFECTS, override(fk, x)])
    section, *rest = fk.key.split(".")
    node = getattr(sc, section)
    for part in rest:
        node = getattr(node, part)
    assert node == pytest.approx(x, rel=1e-7)


def test_in_unit_and_scene_text(scene):
    w = parse_free(scene, "drum.wall_temperature")
    assert w.in_unit(293.15) == pytest.approx(20.0)
    assert w.toml_value(303.15) == "30 degC"
    assert override(w, 303.15) == 'drum.wall_temperature="30 degC"'
    d = parse_free(scene, "material.pore_diameter")
    assert d.unit == "um" and d.in_unit(2e-6) == pytest.approx(2.0)
    e = parse_free(scene, "drum.emissivity")
    assert e.in_unit(0.5) == 0.5 and override(e, 0.5) == "drum.emissivity=0.5"
