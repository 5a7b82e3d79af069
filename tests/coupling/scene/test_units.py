"""Text with units -> SI floats (`coupling.scene.units`): conversions against hand values,
offset temperatures, and the one-line refusals."""
import math

import pytest

from coupling.errors import InputError
from coupling.scene.units import (ANGULAR_SPEED, CONDUCTIVITY, DURATION, LENGTH, MASS, MODULUS,
                                  PRESSURE, TEMPERATURE, TEMPERATURE_DIFFERENCE, BadValue,
                                  parse_duration, quantity, starts_with_number)


@pytest.mark.parametrize("text, kind, si", [
    ("120 mm", LENGTH, 0.12),
    ("63.5 mg", MASS, 63.5e-6),
    ("2 h", DURATION, 7200.0),
    ("10s", DURATION, 10.0),
    ("0.5 mbar", PRESSURE, 50.0),
    ("25 GPa", MODULUS, 25e9),
    ("-40 degC", TEMPERATURE, 233.15),
    ("20 degC", TEMPERATURE, 293.15),
    ("1 K", TEMPERATURE_DIFFERENCE, 1.0),
    ("1 delta_degC", TEMPERATURE_DIFFERENCE, 1.0),
    ("6 rpm", ANGULAR_SPEED, 6 * 2 * math.pi / 60),
    ("0.1 turn/s", ANGULAR_SPEED, 0.2 * math.pi),
    ("16 W/m/K", CONDUCTIVITY, 16.0),
    ("1e-3 m", LENGTH, 1e-3),
])
def test_conversions_to_si(text, kind, si):
    assert quantity(text, kind) == pytest.approx(si, rel=1e-12)


@pytest.mark.parametrize("value, kind, words", [
    (5, LENGTH, "missing unit"),
    ("5", LENGTH, "missing unit"),
    (True, LENGTH, "string with its unit"),
    ("mm", LENGTH, "a number and its unit"),
    ("5 furlongz", LENGTH, "unknown unit"),
    ("5 kg", LENGTH, "a mass"),
    ("1 degC", TEMPERATURE_DIFFERENCE, "not a difference"),
    ("1 Hz", ANGULAR_SPEED, "no angle"),
    ("1e999 m", LENGTH, "finite"),
])
def test_refusals_name_the_reason(value, kind, words):
    with pytest.raises(BadValue, match=words):
        quantity(value, kind)


def test_a_number_must_come_first():
    assert starts_with_number("5 mm") and starts_with_number("-.5e3 K")
    assert not starts_with_number("mm") and not starts_with_number("e5 m")


def test_command_line_durations_are_positive_and_name_the_option():
    assert parse_duration("90 min", "--every") == 5400.0
    for text in ("0 s", "-1 s", "5 m"):
        with pytest.raises(InputError) as info:
            parse_duration(text, "--every")
        assert "--every" in str(info.value)
