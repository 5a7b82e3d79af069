"""The keys a scene file may hold, what each one must be, and which are required.

docs/scene-reference.md, generated from this schema (`coupling.scene.reference`), documents
every key; the defaults of optional keys live in the dataclasses of `coupling.scene.settings` (one place), except the few the loader derives
(`name`, `reduced.beads`, `process.sublimation_temperature`). Each key's reader takes the raw
TOML value and returns its SI value or raises `BadValue` with the reason.

Every reader also carries `bad` (`bad_values`): for each of the categories `BAD_CATEGORIES` a
value it refuses, as TOML text for ``--set KEY=VALUE`` (a non-finite number, a value out of
range, a value with the wrong unit or of the wrong kind), so that the test suite's bad-input
battery covers every key of `SCHEMA`, also one added later, without a test of its own.
"""
from __future__ import annotations

import json
import math
from dataclasses import dataclass
from typing import Callable

from coupling.scene import units as U
from coupling.scene.size_distribution import read_distribution
from coupling.scene.units import BadValue
from reduced.sublimation import TRIPLE_POINT_TEMPERATURE


#: the kinds of bad value every reader names one of (`bad_values`)
BAD_CATEGORIES = ("non-finite", "out-of-range", "wrong-unit")
#: the longest value shown in a message
SHOW_MAX = 80


@dataclass(frozen=True)
class Key:
    read: Callable[[object], object]
    required: bool = False
    example: str = ""  # shown when a required key is missing

    def bad_values(self) -> dict[str, str]:
        """``{category: TOML text}`` of values this key refuses (`BAD_CATEGORIES`)."""
        return dict(getattr(self.read, "bad", {}))


def _with_bad(read, non_finite: str, out_of_range: str, wrong_unit: str):
    read.bad = dict(zip(BAD_CATEGORIES, (non_finite, out_of_range, wrong_unit)))
    return read


def _show(value) -> str:
    """A raw TOML value as the user wrote it (strings quoted, arrays as arrays), at most
    `SHOW_MAX` characters (a value may be a huge or deeply nested array)."""
    text = None
    if isinstance(value, (str, list, dict, bool)):
        try:
            text = json.dumps(value, ensure_ascii=False)
        except (TypeError, ValueError, RecursionError):  # TOML dates; nesting too deep
            text = None
    if text is None:
        try:
            text = f'"{value}"' if isinstance(value, str) else repr(value)
        except RecursionError:
            text = f"a {type(value).__name__} nested too deep to show"
    return text if len(text) <= SHOW_MAX else text[:SHOW_MAX - 3] + "..."


def _number(value) -> float:
    if isinstance(value, bool) or not isinstance(value, (int, float)):
        raise BadValue(f"expected a plain number (no unit, not quoted), got {_show(value)}")
    if not math.isfinite(value):
        raise BadValue(f"expected a finite number, got {_show(value)}")
    return float(value)


def number(lo: float = -math.inf, hi: float = math.inf, lo_open: bool = False, hi_open: bool = False):
    """A plain number in the interval ``lo .. hi`` (closed unless ``*_open``)."""

    def read(value):
        x = _number(value)
        if x < lo or (lo_open and x == lo) or x > hi or (hi_open and x == hi):
            raise BadValue(f"must be {_interval(lo, hi, lo_open, hi_open)}, got {_show(value)}")
        return x

    outside = repr(float(lo - 1.0)) if math.isfinite(lo) else repr(float(hi + 1.0))
    read.kind, read.range = None, (lo, hi, lo_open, hi_open)
    return _with_bad(read, "nan", outside, '"0.5 mm"')


def _interval(lo, hi, lo_open, hi_open) -> str:
    if hi == math.inf:
        if lo == 0:
            return "positive" if lo_open else "at least 0"
        return f"{'above' if lo_open else 'at least'} {lo:g}"
    return f"in {'(' if lo_open else '['}{lo:g}, {hi:g}{')' if hi_open else ']'}"


#: the largest whole number a key holds (the kernels' 64-bit integers)
INT_MAX = 2**63 - 1


def integer(minimum: int, maximum: int = INT_MAX):
    """A whole number in ``minimum .. maximum`` (an integral float such as 1e3 is accepted)."""

    def read(value):
        if isinstance(value, float) and math.isfinite(value) and value.is_integer():
            value = int(value)
        if isinstance(value, bool) or not isinstance(value, int):
            raise BadValue(f"expected a whole number, got {_show(value)}")
        if value < minimum:
            raise BadValue(f"must be at least {minimum}, got {value}")
        if value > maximum:
            raise BadValue(f"must be at most {maximum}, got {_show(value)}")
        return value

    return _with_bad(read, "inf", str(minimum - 1), '"5 mm"')


def _boolean(value) -> bool:
    if not isinstance(value, bool):
        raise BadValue(f"expected true or false, got {_show(value)}")
    return value


boolean = _with_bad(_boolean, "nan", "2", '"true K"')


def text(max_length: int):
    """A string of at most ``max_length`` characters (printed escaped, `coupling.errors`)."""

    def read(value) -> str:
        if not isinstance(value, str):
            raise BadValue(f"expected a string, got {_show(value)}")
        if len(value) > max_length:
            raise BadValue(f"at most {max_length} characters, got {len(value)}")
        return value

    return _with_bad(read, "nan", '"' + "x" * (max_length + 1) + '"', "5")


def choice(*options: str):
    def read(value):
        if not isinstance(value, str) or value not in options:
            listed = ", ".join(f'"{o}"' for o in options)
            raise BadValue(f"expected one of {listed}, got {_show(value)}")
        return value

    return _with_bad(read, "nan", '"none of these"', f'"{options[0]} mm"')


def _unit_of(kind: U.Kind) -> str:
    """The unit of a kind's example ('"5 mm"' -> "mm")."""
    return kind.example.strip('"').split(None, 1)[1]


def _other_unit(kind: U.Kind) -> str:
    """A unit of another dimension than ``kind``'s, for a wrong-unit value."""
    return "kg" if kind.si == "m" else "m"


def quantity(kind: U.Kind, positive: bool = False, nonnegative: bool = False,
             max_abs: float | None = None, max_text: str = ""):
    """A string with its unit, converted to SI; optionally > 0 or >= 0, and at most
    ``max_abs`` in magnitude (SI; ``max_text`` says it in the message, e.g. "1000 rpm")."""

    def read(value):
        x = U.quantity(value, kind)
        if positive and not x > 0:
            raise BadValue(f"must be positive, got {_show(value)}")
        if nonnegative and not x >= 0:
            raise BadValue(f"must not be negative, got {_show(value)}")
        if max_abs is not None and abs(x) > max_abs:
            raise BadValue(f"must be at most {max_text} in magnitude, got {_show(value)}")
        return x

    unit = _unit_of(kind)
    bound = math.inf if max_abs is None else max_abs
    read.kind = kind
    read.range = (0.0, bound, positive, False) if positive or nonnegative else (-bound, bound, False, False)
    outside = f'"-1 {unit}"' if positive or nonnegative else _beyond(max_text)
    return _with_bad(read, f'"1e999 {unit}"', outside, f'"1 {_other_unit(kind)}"')


def _beyond(max_text: str) -> str:
    """Ten times a bound such as "1000 rpm", as TOML text ("" when there is no bound)."""
    if not max_text:
        return ""
    number, unit = max_text.split(None, 1)
    return f'"{10 * float(number):g} {unit}"'


def _temperature(value) -> float:
    """An absolute temperature in K; at or below absolute zero is refused."""
    t = U.quantity(value, U.TEMPERATURE)
    if not t > 0:
        raise BadValue(f"{_show(value)} is at or below absolute zero ({t:.6g} K)")
    return t


temperature = _with_bad(_temperature, '"1e999 degC"', '"-300 degC"', '"20 mm"')
temperature.kind, temperature.range = U.TEMPERATURE, (0.0, math.inf, True, False)


def _auto_or_duration(value):
    """``"auto"`` (None) or a positive duration in s."""
    if value == "auto":
        return None
    if isinstance(value, str) and not U.starts_with_number(value):
        raise BadValue(f'expected "auto" or a duration such as "1e-5 s", got {_show(value)}')
    return quantity(U.DURATION, positive=True)(value)


auto_or_duration = _with_bad(_auto_or_duration, '"inf s"', '"-1 s"', '"1 m"')

def _sublimation_temperature(value):
    """A temperature below water's triple point, or ``"auto"`` (None): computed from the
    pressure."""
    if value == "auto":
        return None
    t = temperature(value)
    if t > TRIPLE_POINT_TEMPERATURE:
        raise BadValue(f"{_show(value)} is above water's triple point (0.01 degC): ice does not "
                       "sublimate there, it melts")
    return t


sublimation_temperature = _with_bad(_sublimation_temperature, '"nan degC"', '"20 degC"',
                                    '"0.5 mbar"')


_bead_length = quantity(U.LENGTH, positive=True)


def _diameter(value):
    """A length, or a size distribution table (`coupling.scene.size_distribution`)."""
    if isinstance(value, dict):
        return read_distribution(value)
    return _bead_length(value)


diameter = _with_bad(_diameter, *_bead_length.bad.values())
diameter.kind, diameter.range = U.LENGTH, _bead_length.range


def vector(kind: U.Kind, max_abs: float | None = None, max_text: str = ""):
    """Three components [x, y, z] of ``kind``, each at most ``max_abs`` in magnitude."""
    component = quantity(kind, max_abs=max_abs, max_text=max_text)

    def read(value):
        if not isinstance(value, list) or len(value) != 3:
            raise BadValue(f"expected three components [x, y, z] such as [{kind.example}, "
                           f"{kind.example}, {kind.example}], got {_show(value)}")
        return tuple(component(v) for v in value)

    unit, zero = _unit_of(kind), f'"0 {_unit_of(kind)}"'
    # without a bound, a component out of range puts the bead outside the drum (the loader's
    # placement check refuses it)
    far = _beyond(max_text) if max_abs else f'"1e3 {unit}"'
    return _with_bad(read, f'["nan {unit}", {zero}, {zero}]', f"[{far}, {zero}, {zero}]",
                     f'["1 {_other_unit(kind)}", {zero}, {zero}]')


def array_of(item, name: str, bad_item: tuple[str, str, str]):
    """A TOML array whose entries each pass ``item`` (a reader); `bad_item` are one bad entry
    per category, as TOML text."""

    def read(value):
        if not isinstance(value, list):
            raise BadValue(f"expected an array of {name}, got {_show(value)}")
        out = []
        for i, v in enumerate(value):
            try:
                out.append(item(v))
            except BadValue as exc:
                raise BadValue(f"entry {i}: {exc}") from None
        return tuple(out)

    return _with_bad(read, *(f"[{b}]" for b in bad_item))


NUMBERS = array_of(_number, "numbers", ("nan", '"1 mm"', '"1 mm"'))
MATRIX = array_of(NUMBERS, "arrays of numbers", ("[nan]", "[true]", '["1 mm"]'))


MOLAR_MASS = U.Kind("a molar mass", "kg/mol", '"18.015 g/mol"')
FRACTION = number(0.0, 1.0)
POSITIVE_FRACTION = number(0.0, 1.0, lo_open=True)
POISSON = number(0.0, 0.5, hi_open=True)
NONNEGATIVE = number(0.0)

# [[beads.at]] entries: the loader checks them one by one with this schema.
PLACEMENT = {
    "position": Key(vector(U.LENGTH), True, '["0 mm", "-40 mm", "0 mm"]'),
    "velocity": Key(vector(U.VELOCITY, 100.0, "100 m/s")),
}


@dataclass(frozen=True, eq=False)
class TableArray:
    """An array of tables ``[[KEY]]``, each entry read with its own `schema`."""

    schema: dict
    example: str  # how an entry looks, for messages


PLACEMENTS = TableArray(PLACEMENT, "[[beads.at]] with position = [x, y, z]")

# [[process.recipe]] rows: the wall temperature and pressure over time (coupling.scene.recipe)
RECIPE_ROW = {
    "time": Key(quantity(U.DURATION, nonnegative=True), True, '"0 h"'),
    "wall_temperature": Key(temperature, True, '"20 degC"'),
    "pressure": Key(quantity(U.PRESSURE, positive=True), True, '"0.5 mbar"'),
}
RECIPE = TableArray(RECIPE_ROW, '[[process.recipe]] with time, wall_temperature, pressure')

SCHEMA: dict = {
    "name": Key(text(200)),
    "description": Key(text(10000)),
    "drum": {
        "diameter": Key(quantity(U.LENGTH, positive=True), True, '"120 mm"'),
        "length": Key(quantity(U.LENGTH, positive=True), True, '"40 mm"'),
        "speed": Key(quantity(U.ANGULAR_SPEED, max_abs=1000 * math.pi / 30, max_text="1000 rpm"),
                     True, '"6 rpm"'),
        "wall_temperature": Key(temperature, True, '"20 degC"'),
        "end_caps": Key(choice("adiabatic", "heated")),
        "youngs_modulus": Key(quantity(U.MODULUS, positive=True)),
        "poisson_ratio": Key(POISSON),
        "conductivity": Key(quantity(U.CONDUCTIVITY, positive=True)),
        "emissivity": Key(POSITIVE_FRACTION),
    },
    "beads": {
        "count": Key(integer(1), True, "500"),
        "diameter": Key(diameter, True, '"5 mm"'),
        # required unless beads.diameter is a distribution, then refused (the loader checks)
        "dry_mass": Key(quantity(U.MASS, positive=True), False, '"63.5 mg"'),
        "dry_density": Key(quantity(U.DENSITY, positive=True)),
        "initial_temperature": Key(temperature, True, '"-40 degC"'),
        "initial_water_content": Key(NONNEGATIVE, True, "0.33"),
        "youngs_modulus": Key(quantity(U.MODULUS, positive=True)),
        "poisson_ratio": Key(POISSON),
        "restitution": Key(POSITIVE_FRACTION),  # 0 would need infinite damping
        "friction": Key(FRACTION),
        "rolling_friction": Key(FRACTION),
        "seed": Key(integer(0)),
        "at": PLACEMENTS,
    },
    "material": {
        "porosity": Key(number(0.0, 1.0, hi_open=True), True, "0.34"),
        "dry_conductivity": Key(quantity(U.CONDUCTIVITY, positive=True), True, '"0.24 W/m/K"'),
        "dry_heat_capacity": Key(quantity(U.SPECIFIC_HEAT, positive=True), True, '"1674 J/kg/K"'),
        "desorption_threshold": Key(NONNEGATIVE, True, "0.105"),
        "desorption_slope": Key(quantity(U.PER_KELVIN, nonnegative=True), True, '"0.001 1/K"'),
        "ice_conductivity": Key(quantity(U.CONDUCTIVITY, positive=True)),
        "ice_heat_capacity": Key(quantity(U.SPECIFIC_HEAT, positive=True)),
        "water_heat_capacity": Key(quantity(U.SPECIFIC_HEAT, positive=True)),
        "sublimation_enthalpy": Key(quantity(U.SPECIFIC_ENTHALPY, positive=True)),
        "vaporization_enthalpy": Key(quantity(U.SPECIFIC_ENTHALPY, positive=True)),
        "desorption_enthalpy": Key(quantity(U.SPECIFIC_ENTHALPY, nonnegative=True)),
        "ice_density": Key(quantity(U.DENSITY, positive=True)),
        "emissivity": Key(POSITIVE_FRACTION),
        "pore_diameter": Key(quantity(U.LENGTH, positive=True)),
        "tortuosity": Key(number(1.0)),
        "collapse_temperature": Key(temperature),
    },
    "process": {
        "pressure": Key(quantity(U.PRESSURE, positive=True), True, '"0.5 mbar"'),
        "sublimation_temperature": Key(sublimation_temperature),
        "duration": Key(quantity(U.DURATION, positive=True), True, '"400 h"'),
        "water_content_limit": Key(NONNEGATIVE, True, "0.07"),
        "max_vapour_flow": Key(quantity(U.MASS_FLOW, positive=True)),
        "recipe": RECIPE,
        "gas": {  # effects.gas_conduction (reduced/gas_gap.py; scenes/README.md for sources)
            "accommodation": Key(POSITIVE_FRACTION),
            "roughness": Key(quantity(U.LENGTH, nonnegative=True)),
            "conductivity": Key(quantity(U.CONDUCTIVITY, positive=True)),
            "heat_capacity": Key(quantity(U.SPECIFIC_HEAT, positive=True)),
            "molar_mass": Key(quantity(MOLAR_MASS, positive=True)),
            "coverage": Key(POSITIVE_FRACTION),
            "cutoff": Key(quantity(U.LENGTH, nonnegative=True)),
        },
    },
    "effects": {
        name: Key(boolean)
        for name in ("gravity", "rolling_friction", "wall_conduction", "bead_conduction", "drying",
                     "gas_conduction", "radiation", "collisional_conduction", "vapour_transport")
    },
    "dem": {
        "time_step": Key(auto_or_duration),
        "stiffness_scaling": Key(number(0.0, 1.0, lo_open=True)),
        "thermal_time_scaling": Key(number(1.0)),
    },
    "reduced": {
        "beads": Key(integer(1)),
        "replicates": Key(integer(1)),
        "statistics": Key(text(4096)),
        "allow_other_mechanics": Key(boolean),
        "time_step": Key(auto_or_duration),
        "contacts": {
            "model": Key(choice("statistics", "constant")),
            "wall_conductance": Key(quantity(U.CONDUCTANCE, nonnegative=True)),
            "wall_contact_fraction": Key(FRACTION),
        },
    },
    "indicators": {
        "temperature_rise": Key(quantity(U.TEMPERATURE_DIFFERENCE, positive=True)),
        "heating_rate_rise": Key(POSITIVE_FRACTION),
        "drying_rate_fall": Key(POSITIVE_FRACTION),
        "wall_heat_flow_fall": Key(POSITIVE_FRACTION),
    },
    # written by `lyodrum fit` (coupling.fit.scene_out): what the fitted values rest on, and
    # their covariance, for the estimate's parameter interval (coupling.fit.propagate)
    "fit": {
        "data": Key(text(4096)),
        "model": Key(choice("reduced", "penetration")),
        "method": Key(text(400)),
        "keys": Key(array_of(text(200), "key names", ("nan", "5", "5"))),
        "values": Key(NUMBERS),
        "lower": Key(NUMBERS),
        "upper": Key(NUMBERS),
        "scales": Key(array_of(choice("log", "linear"), '"log" or "linear"',
                               ("nan", '"none"', "5"))),
        "identifiable": Key(array_of(boolean, "true or false", ("nan", "2", '"yes"'))),
        "covariance": Key(MATRIX),
        "chi2_per_dof": Key(NONNEGATIVE),
        "draws": Key(integer(0, 10_000)),
    },
}


def all_keys(schema: dict = SCHEMA, prefix: str = "") -> list[str]:
    """Every valid key path and section name, e.g. ``"drum"``, ``"drum.diameter"``."""
    out = []
    for name, node in schema.items():
        path = prefix + name
        out.append(path)
        if isinstance(node, dict):
            out.extend(all_keys(node, path + "."))
        elif isinstance(node, TableArray):
            out.extend(all_keys(node.schema, path + "."))
    return out
