"""Quantities with units at the edge of the program: text such as ``"120 mm"`` -> SI floats.

The only module (with `coupling.scene.load`, which uses it) that knows pint. Every
function here raises `BadValue` with a one-line reason; the scene loader turns it into an
`InputError` that names the file and the key, the command line into one that names the option.
"""
from __future__ import annotations

import math
import re
from dataclasses import dataclass

import sys

from coupling.errors import InputError


def _import_pint():
    """Import pint without its optional numpy and dask integrations when those are not loaded
    yet: lyodrum reads scalars only, and the two imports would cost ~0.2-0.4 s at every
    command-line start-up, also on a bad scene that exits at once. pint decides with
    ``find_spec``/``import``; a None entry in sys.modules hides a package for the duration of
    this import only. Already loaded packages are seen as usual."""
    hidden = [name for name in ("numpy", "dask") if name not in sys.modules]
    for name in hidden:
        sys.modules[name] = None
    try:
        import pint
    finally:
        for name in hidden:
            del sys.modules[name]
    return pint


pint = _import_pint()



def _registry() -> pint.UnitRegistry:
    """One registry for the process. Offset units ("20 degC") are converted to kelvin on
    parsing, so that "-40 degC" reads as a temperature; temperature *differences* refuse offset
    units (see `quantity`). pint's definition cache (~/.cache/pint) saves ~0.13 s per start-up;
    without a usable cache the definitions are parsed afresh."""
    try:
        return pint.UnitRegistry(autoconvert_offset_to_baseunit=True, cache_folder=":auto:")
    except Exception:
        return pint.UnitRegistry(autoconvert_offset_to_baseunit=True)


UREG = _registry()

# A quantity must start with its number: pint would read a bare "mm" as 1 mm.
_NUMBER_FIRST = re.compile(r"^\s*[-+]?(\d+\.?\d*|\.\d+)([eE][-+]?\d+)?")
# A value is one number literal and a unit expression, read separately: the number by Python's
# float (no arithmetic), the unit by pint's unit parser only after `_check_unit_text` has
# allowed its tokens. pint evaluates a whole expression exactly, so "9**9**9 mm" would hang it.
_VALUE = re.compile(r"^\s*(?P<number>[-+]?(?:\d+\.?\d*|\.\d+)(?:[eE][-+]?\d+)?)\s*(?P<unit>.*?)\s*$",
                    re.DOTALL)
_UNIT_TOKEN = re.compile(r"\s+|\*\*|\^|\*|/|\(|\)|[^\W\d][\w]*|°[^\W\d]*|[-+]?\d+|.", re.UNICODE)
#: the longest value text read (a quantity is a number and a unit, not a document)
MAX_TEXT = 200
#: the largest power a unit may carry ("m^3", "s**-2"): powers are small whole numbers
MAX_POWER = 12
_NUMBER_EXAMPLE = 'write the number as one literal (e.g. "1e6 mm")'


class BadValue(ValueError):
    """A value that cannot be read as what its key needs; the message is the reason."""


@dataclass(frozen=True)
class Kind:
    """What a dimensioned key holds: its name in messages, SI unit and an example."""

    name: str  # "a length"
    si: str  # unit the value is converted to
    example: str  # shown when the unit is missing


LENGTH = Kind("a length", "m", '"5 mm"')
MASS = Kind("a mass", "kg", '"63.5 mg"')
DURATION = Kind("a duration", "s", '"10 s"')
TEMPERATURE = Kind("a temperature", "K", '"20 degC"')
TEMPERATURE_DIFFERENCE = Kind("a temperature difference", "K", '"1 K"')
PRESSURE = Kind("a pressure", "Pa", '"0.5 mbar"')
MODULUS = Kind("a modulus (a pressure unit)", "Pa", '"25 GPa"')
ANGULAR_SPEED = Kind("an angular speed", "rad/s", '"6 rpm"')
VELOCITY = Kind("a velocity", "m/s", '"1 m/s"')
CONDUCTIVITY = Kind("a thermal conductivity", "W/m/K", '"16 W/m/K"')
CONDUCTANCE = Kind("a thermal conductance", "W/K", '"1e-3 W/K"')
SPECIFIC_HEAT = Kind("a specific heat capacity", "J/kg/K", '"1674 J/kg/K"')
SPECIFIC_ENTHALPY = Kind("a specific enthalpy", "J/kg", '"2.83 MJ/kg"')
PER_KELVIN = Kind("a slope per kelvin", "1/K", '"0.001 1/K"')
DENSITY = Kind("a density", "kg/m^3", '"917 kg/m^3"')
MASS_FLOW = Kind("a mass flow", "kg/s", '"0.05 kg/h"')
_KINDS = (LENGTH, MASS, DURATION, TEMPERATURE, PRESSURE, ANGULAR_SPEED, VELOCITY, CONDUCTIVITY,
          CONDUCTANCE, SPECIFIC_HEAT, SPECIFIC_ENTHALPY, PER_KELVIN, DENSITY, MASS_FLOW)


def _quoted(value) -> str:
    return f'"{value}"' if isinstance(value, str) else repr(value)


def quantity(value, kind: Kind) -> float:
    """Read ``value`` (a string with its unit) as ``kind``, in SI units.

    The number is one literal (no arithmetic: ``"9**9**9 mm"`` is refused, not evaluated) and
    the unit an expression of unit names, ``*``, ``/`` and small whole-number powers.
    Temperatures with offset units (degC, degF) become kelvin; inside a compound unit an offset
    unit is a temperature *step* (``"16 W/m/degC"`` is 16 W/(m K): kelvin and Celsius steps are
    equal); a temperature difference accepts only multiplicative units (K, delta_degC), and an
    absolute temperature refuses a difference (``"-40 delta_degC"``). An angular speed needs an
    angle in its unit (rpm, rad/s, turn/min): "1 Hz" is refused as ambiguous between rad/s and
    turns per second.
    """
    if isinstance(value, bool) or not isinstance(value, (str, int, float)):
        raise BadValue(f"expected {kind.name} as a string with its unit (e.g. {kind.example}), "
                       f"got {_quoted(value)}")
    if not isinstance(value, str):
        raise BadValue(f"missing unit: expected {kind.name} such as {kind.example}, got {_quoted(value)}")
    if len(value) > MAX_TEXT:
        raise BadValue(f"expected {kind.name} such as {kind.example}, got a text of {len(value)} "
                       f"characters")
    if not starts_with_number(value):
        raise BadValue(f"expected {kind.name}: a number and its unit such as {kind.example}, "
                       f"got {_quoted(value)}")
    match = _VALUE.match(value)
    number, unit_text = match.group("number"), match.group("unit")
    if not unit_text:
        raise BadValue(f"missing unit: expected {kind.name} such as {kind.example}, got {_quoted(value)}")
    _check_unit_text(unit_text, value, kind)
    try:
        units = UREG.parse_units("1" + unit_text if unit_text.startswith("/") else unit_text)
    except pint.errors.UndefinedUnitError as exc:
        names = ", ".join(f'"{n}"' for n in getattr(exc, "unit_names", ()) or ())
        raise BadValue(f"unknown unit {names} in {_quoted(value)}: expected {kind.name} "
                       f"such as {kind.example}") from None
    except Exception:  # pint raises several kinds on malformed expressions
        raise BadValue(f"cannot read {_quoted(value)} as {kind.name} such as {kind.example}") from None
    q = UREG.Quantity(float(number), units)
    if q.unitless:
        raise BadValue(f"missing unit: expected {kind.name} such as {kind.example}, got {_quoted(value)}")
    if not q.is_compatible_with(kind.si):
        raise BadValue(f"expected {kind.name} such as {kind.example}, got {_quoted(value)} "
                       f"({_dimension_text(q)})")
    if kind is TEMPERATURE_DIFFERENCE and _has_offset(q):
        raise BadValue(f"{_quoted(value)} is a temperature, not a difference: write it in K or "
                       f'delta_degC (e.g. "1 K")')
    if kind is TEMPERATURE and _is_difference(units):
        raise BadValue(f"{_quoted(value)} is a temperature difference, not a temperature: write "
                       f'it in degC or K (e.g. {kind.example})')
    if kind is ANGULAR_SPEED and "radian" not in dict(q.to_base_units().unit_items()):
        raise BadValue(f'{_quoted(value)} has no angle in its unit: write it as "6 rpm", "0.63 rad/s" '
                       f'or "0.1 turn/s"')
    try:
        si = float(q.to(kind.si).magnitude)
    except (OverflowError, ArithmeticError):
        si = math.inf
    if not math.isfinite(si):
        raise BadValue(f"expected a finite value, got {_quoted(value)}")
    return si


def _check_unit_text(unit_text: str, value: str, kind: Kind) -> None:
    """Allow unit names, ``*``, ``/``, brackets and powers of at most `MAX_POWER` (after ``^``
    or ``**``), and a leading ``1/``; refuse anything else before pint evaluates it."""
    tokens = [t for t in _UNIT_TOKEN.findall(unit_text) if not t.isspace()]
    previous = None
    for k, tok in enumerate(tokens):
        if tok in ("**", "^"):
            # after a name or a bracket only: "m^3", "(m/s)^2", never a power of a power
            if previous is None or previous in ("*", "/", "**", "^", "(") or (
                    previous.lstrip("+-").isdigit()):
                raise BadValue(f"cannot read {_quoted(value)}: exponent expressions are not read, "
                               f"{_NUMBER_EXAMPLE}")
        elif tok.lstrip("+-").isdigit():
            power = previous in ("**", "^")
            if power and len(tok.lstrip("+-")) <= 2 and abs(int(tok)) <= MAX_POWER:
                pass
            elif k == 0 and tok == "1" and len(tokens) > 1 and tokens[1] == "/":
                pass  # "1/K"
            else:
                raise BadValue(f"cannot read {_quoted(value)} as {kind.name}: one number, then a "
                               f"unit of names and whole powers up to {MAX_POWER} (e.g. "
                               f"{kind.example})")
        elif tok not in ("*", "/", "(", ")") and not (tok[0].isalpha() or tok[0] in "°_"):
            raise BadValue(f"cannot read {_quoted(value)} as {kind.name} such as {kind.example}: "
                           f"unexpected {tok!r} in the unit")
        previous = tok


def starts_with_number(text: str) -> bool:
    """True when ``text`` starts with a numeric literal (pint would read a bare "mm" as 1 mm)."""
    return bool(_NUMBER_FIRST.match(text))


def _has_offset(q) -> bool:
    """True for an offset unit such as degC (2 degC is not twice 1 degC in kelvin)."""
    one = UREG.Quantity(1.0, q.units).to("K").magnitude
    two = UREG.Quantity(2.0, q.units).to("K").magnitude
    return not math.isclose(two, 2.0 * one, rel_tol=1e-12)


def _is_difference(units) -> bool:
    """True for a unit holding a temperature difference (delta_degC, delta_degF)."""
    return any(name.startswith("delta_") for name in dict(units._units))


def _dimension_text(q) -> str:
    """Name what a wrongly dimensioned value is, e.g. "a mass", for the message."""
    if q.dimensionless:
        return "dimensionless"
    for kind in _KINDS:
        if q.is_compatible_with(kind.si):
            return kind.name
    return f"dimension {q.dimensionality}"


def parse_duration(text: str, option: str) -> float:
    """A positive duration from the command line (``"10 s"``, ``"10s"``, ``"2 h"``) in seconds.

    Raises `InputError(option, (), reason)`.
    """
    try:
        seconds = quantity(text, DURATION)
    except BadValue as exc:
        raise InputError(option, (), str(exc)) from None
    if not seconds > 0:
        raise InputError(option, (), f'a duration must be positive, got "{text}"')
    return seconds
