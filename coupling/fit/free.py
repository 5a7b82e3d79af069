"""The free parameters of a fit: which scene keys may be fitted, their bounds, their units as
the scene writes them, and the internal variable the optimiser moves (docs/commands.md "Fitting
to pilot data").

A free key is a numeric scene key that leaves the mechanics alone: a key that the contact
statistics depend on (`coupling.statistics.file.MECHANICS_KEYS`, the gas-gap cut-off the
calibration sampled with) would need a new calibration at every trial value and is refused, as
are the numerical settings and the criteria of a run (they are no physical property a pilot
batch could measure).

Scales. A positive key whose bounds span more than a decade (or are open above) is fitted in
ln(value): a pore diameter between 0.1 and 100 um is as uncertain in its first decade as in its
last, and its interval is then asymmetric as it should be. Every other key is fitted linearly,
scaled by its bound range (or its value) so that the optimiser's steps are O(1).
"""
from __future__ import annotations

import math
import tomllib
from dataclasses import dataclass

from coupling.errors import InputError
from coupling.scene import schema as SC
from coupling.scene import units as U
from coupling.statistics.file import MECHANICS_KEYS

#: keys a fit refuses although they are numeric, and why
NOT_FREE = {
    "process.gas.cutoff": "the calibration samples near pairs and wall gaps up to it "
                          "(a new value needs a new calibration)",
    "process.duration": "a cap of the run, not a property of the product",
    "process.water_content_limit": "the drying criterion, not a property of the product",
    "process.max_vapour_flow": "a limit of the plant for `design`, not of the product",
    "beads.seed": "the random seed, not a physical property",
}
NUMERICAL_SECTIONS = ("dem.", "reduced.", "indicators.", "fit.")
#: physical parameters that live in a numerical section: the constant contact model's
PHYSICAL_IN_NUMERICAL = ("reduced.contacts.wall_conductance", "reduced.contacts.wall_contact_fraction")
#: a positive key whose bounds span more than this ratio is fitted in ln(value)
LOG_SPAN = 10.0


@dataclass(frozen=True)
class FreeKey:
    key: str
    value: float  # [SI] the scene's value: the fit's start
    lower: float  # [SI]
    upper: float  # [SI]
    kind: U.Kind | None  # None: dimensionless
    unit: str  # as the scene writes it ("" for dimensionless)
    scale: str  # "log" or "linear"

    # --- the optimiser's variable u ---------------------------------------------------------
    @property
    def _span(self) -> float:
        if math.isfinite(self.lower) and math.isfinite(self.upper) and self.upper > self.lower:
            return self.upper - self.lower
        if self.kind is U.TEMPERATURE:
            return 10.0  # [K]: a temperature's scale is its differences, not its kelvins
        return abs(self.value) or 1.0

    def to_internal(self, x: float) -> float:
        if self.scale == "log":
            return math.log(x / self.value)
        return (x - self.value) / self._span

    def from_internal(self, u: float) -> float:
        if self.scale == "log":
            return self.value * math.exp(u)
        return self.value + u * self._span

    def dx_du(self, u: float) -> float:
        """d value / d u at u (for the covariance in SI units)."""
        return self.from_internal(u) if self.scale == "log" else self._span

    def internal_bounds(self) -> tuple[float, float]:
        if self.scale == "log":
            lo = self.to_internal(self.lower) if self.lower > 0 else -math.inf
        else:
            lo = self.to_internal(self.lower) if math.isfinite(self.lower) else -math.inf
        hi = self.to_internal(self.upper) if math.isfinite(self.upper) else math.inf
        return lo, hi

    # --- units ------------------------------------------------------------------------------
    def in_unit(self, x: float) -> float:
        """An SI value in the key's unit as the scene writes it."""
        if self.kind is None:
            return x
        return float(U.UREG.Quantity(x, self.kind.si).to(self.unit).magnitude)

    def toml_value(self, x: float):
        """The SI value as scene text: a number, or a string with the scene's unit."""
        if self.kind is None:
            return float(f"{x:.8g}")
        return f"{self.in_unit(x):.8g} {self.unit}"


def reader_of(key: str):
    node = SC.SCHEMA
    for part in key.split("."):
        if not isinstance(node, dict) or part not in node:
            return None
        node = node[part]
    return node.read if isinstance(node, SC.Key) else None


def why_not_free(key: str) -> str | None:
    """Why `key` cannot be fitted, or None when it can."""
    read = reader_of(key)
    if read is None:
        return "a section, not a key" if key in SC.all_keys() else "unknown key"
    if key in MECHANICS_KEYS:
        return ("a mechanical key: the contact statistics depend on it (each trial value would "
                "need a new calibration; calibrate at the value you want)")
    if key in NOT_FREE:
        return NOT_FREE[key]
    if key.startswith(NUMERICAL_SECTIONS) and key not in PHYSICAL_IN_NUMERICAL:
        return "a setting of the model or its numerics, not a physical parameter"
    if getattr(read, "range", None) is None:
        return "not a numeric key"
    return None


def _raw_value(scene, key: str):
    """The key's value as the scene (its file, then its --set overrides) writes it, or None."""
    from coupling.scene.load import parse_override

    raw = None
    try:
        with open(scene.path, "rb") as fh:
            node = tomllib.load(fh)
        for part in key.split("."):
            node = node[part]
        raw = node
    except (OSError, KeyError, TypeError, tomllib.TOMLDecodeError):
        raw = None
    for item in scene.overrides:
        k, v = parse_override(item)
        if k == key:
            raw = v
    return raw


#: the unit of a key the scene leaves out, where its kind's usual unit would be awkward
PREFERRED_UNITS = {"material.pore_diameter": "um", "process.gas.roughness": "um"}


def _unit_written(key: str, kind: U.Kind, raw) -> str:
    if isinstance(raw, str):
        m = U._VALUE.match(raw)
        if m and m.group("unit"):
            return m.group("unit")
    return PREFERRED_UNITS.get(key, SC._unit_of(kind))


def scene_value(scene, key: str) -> float:
    section, *rest = key.split(".")
    node = getattr(scene, section)
    for part in rest:
        node = getattr(node, part)
    return float(node)


def parse_free(scene, spec: str, option: str = "--free") -> FreeKey:
    """``KEY`` or ``KEY=LO:HI`` (bounds in the key's units, e.g. "0.5 um:20 um") as a FreeKey;
    InputError for a key that cannot be fitted or bounds that are wrong."""
    key, _, bounds = spec.partition("=")
    key = key.strip()
    why = why_not_free(key)
    if why is not None:
        if why == "unknown key":
            from coupling.scene.load import _suggest

            why += _suggest(key)
        raise InputError(option, key, f"cannot be fitted: {why}")
    read = reader_of(key)
    kind = getattr(read, "kind", None)
    lo_r, hi_r, lo_open, hi_open = read.range
    value = scene_value(scene, key)
    raw = _raw_value(scene, key)
    unit = "" if kind is None else _unit_written(key, kind, raw)
    if bounds:
        parts = bounds.split(":")
        if len(parts) != 2 or not all(p.strip() for p in parts):
            raise InputError(option, key, f"bounds are LO:HI, e.g. {key}=0.3:1, got {bounds!r}")
        lo, hi = (_bound(read, kind, unit, p.strip(), key, option) for p in parts)
        if not lo < hi:
            raise InputError(option, key, f"the bounds are reversed or empty: {parts[0].strip()} is "
                             f"not below {parts[1].strip()}")
        if not lo <= value <= hi:
            shown = raw if raw is not None else value
            raise InputError(option, key, f"the bounds {bounds} exclude the scene's value {shown} "
                             "(the fit starts there: change the scene's value or the bounds)")
    else:
        lo, hi = lo_r, hi_r
    given = bool(bounds)
    if kind is U.TEMPERATURE:
        scale = "linear"
    elif lo >= 0 and value > 0 and (lo == 0 or not math.isfinite(hi) or hi / lo > LOG_SPAN):
        scale = "log"  # a ratio scale; ln never reaches a zero bound
    else:
        scale = "linear"
        if lo_open and not given and math.isfinite(hi):
            lo = lo + 1e-3 * (hi - lo)  # an open bound: keep the model off a value it refuses
    return FreeKey(key, value, lo, hi, kind, unit, scale)


def _bound(read, kind, unit, text: str, key: str, option: str) -> float:
    """One bound, read with the key's reader (its unit, or the scene's unit when none is given)."""
    from coupling.scene.units import BadValue

    value: object = text
    if kind is None:
        try:
            value = float(text)
        except ValueError:
            raise InputError(option, key, f"a bound of a dimensionless key is a plain number, "
                             f"got {text!r}") from None
    elif not any(c.isalpha() for c in text.lstrip("+-0123456789.eE ")) and unit:
        value = f"{text} {unit}"
    try:
        return float(read(value))
    except BadValue as exc:
        raise InputError(option, key, f"bound {text!r}: {exc}") from None


def parse_all(scene, specs, option: str = "--free") -> list[FreeKey]:
    if not specs:
        raise InputError(option, (), "name at least one key to fit, e.g. --free process.gas.accommodation")
    out, seen = [], set()
    for spec in specs:
        fk = parse_free(scene, spec, option)
        if fk.key in seen:
            raise InputError(option, fk.key, "given twice")
        seen.add(fk.key)
        out.append(fk)
    return out


def override(fk: FreeKey, x: float) -> str:
    """``KEY=VALUE`` for `coupling.scene.load.load` with the SI value x."""
    v = fk.toml_value(x)
    return f"{fk.key}={v!r}" if isinstance(v, float) else f'{fk.key}="{v}"'

