"""The design space of a cycle (`lyodrum design`, docs/commands.md): wall temperature x pressure
(x drum speed), one reduced-model estimate per point on the sweep machinery
(`coupling.studies.sweep`), and per point what limits a real cycle: the drying end and primary
end with their intervals, the hottest icy bead against the product's limit, the peak vapour flow
(condenser and pump) and the peak wall heat flux; a point is feasible when no bead of the batch
passes the limit and the vapour flow stays within `process.max_vapour_flow` (when given).

The grids are given as on the command line, ``0,10,20,30 degC`` (one unit for the list) or
``0 degC,10 degC``; one value, or values of different units, are refused: a design space needs
two points on every axis, and a mixed list would be an axis no one can read.
"""
from __future__ import annotations

import math
import re

import numpy as np
import pandas as pd

from coupling.errors import InputError
from coupling.scene import units as U

#: the design's axes: option, scene key, kind of value
AXES = (("--wall-temperature", "drum.wall_temperature", U.TEMPERATURE),
        ("--pressure", "process.pressure", U.PRESSURE),
        ("--speed", "drum.speed", U.ANGULAR_SPEED))

#: the per-point quantities of the design table, from the flattened estimate fields
QUANTITIES = {
    "drying_end_h": ("drying_end_s", 1 / 3600),
    "drying_end_ci_low_h": ("drying_end_ci_s.low", 1 / 3600),
    "drying_end_ci_high_h": ("drying_end_ci_s.high", 1 / 3600),
    "primary_drying_end_h": ("primary_drying_end_s", 1 / 3600),
    "primary_drying_end_ci_low_h": ("primary_drying_end_ci_s.low", 1 / 3600),
    "primary_drying_end_ci_high_h": ("primary_drying_end_ci_s.high", 1 / 3600),
    "max_icy_C": ("product_temperature.max_icy_C", 1.0),
    "limit_C": ("product_temperature.limit_C", 1.0),
    "beads_over_limit": ("product_temperature.beads_over_limit", 1.0),
    "vapour_flow_peak_kg_per_h": ("process_quantities.vapour_flow_peak_kg_per_h", 1.0),
    "wall_heat_flux_peak_W_per_m2": ("process_quantities.wall_heat_flux_peak_W_per_m2", 1.0),
}

#: a design's T_sub follows its pressure axis
AUTO_SUBLIMATION = 'process.sublimation_temperature="auto"'

_NUMBER = re.compile(r"^\s*[-+]?(?:\d+\.?\d*|\.\d+)(?:[eE][-+]?\d+)?\s*$")
_VALUE = re.compile(r"^\s*[-+]?(?:\d+\.?\d*|\.\d+)(?:[eE][-+]?\d+)?\s*(.*?)\s*$")


def parse_grid(option: str, tokens, kind) -> list[str]:
    """The values of one axis as scene values (``"10 degC"``) from the option's tokens."""
    text = " ".join(str(t) for t in tokens).strip()
    parts = [p.strip() for p in text.split(",")]
    if any(not p for p in parts):
        raise InputError(option, (), f'empty value in "{text}"')
    # "0,10,20 degC": the unit of the last value applies to bare numbers before it
    unit = _unit_of(parts[-1])
    values = [p if not _NUMBER.match(p) else f"{p} {unit}".strip() for p in parts]
    units = {_unit_of(v) for v in values}
    if len(units) > 1:
        raise InputError(option, (), f"mixed units in \"{text}\" ({', '.join(sorted(units))}): "
                         "give every value in one unit")
    seen = []
    for v in values:
        try:
            si = U.quantity(v, kind)
        except U.BadValue as exc:
            raise InputError(option, (), f'"{v}": {exc}') from None
        if not math.isfinite(si):
            raise InputError(option, (), f'"{v}" is not finite')
        if si in seen:
            raise InputError(option, (), f'"{v}" is given twice')
        seen.append(si)
    if len(values) < 2:
        raise InputError(option, (), f'one point ("{text}"): a design axis needs at least two '
                         "values (to fix a value, use --set KEY=VALUE)")
    return values


def _unit_of(value: str) -> str:
    """The unit text after a value's number ("" for a bare number)."""
    m = _VALUE.match(value)
    return m.group(1) if m else value


def design_table(rows: pd.DataFrame, keys, max_vapour_flow: float | None) -> pd.DataFrame:
    """The design table: the swept keys, `status`, the quantities of `QUANTITIES`, `feasible`
    and `infeasible_reason`, then every estimate field of the sweep's row."""
    out = rows[list(keys)].copy()
    out["status"] = rows["status"]
    out["error"] = rows["error"] if "error" in rows else None
    for name, (column, scale) in QUANTITIES.items():
        values = (pd.to_numeric(rows[column], errors="coerce") if column in rows
                  else pd.Series(np.nan, index=rows.index))
        out[name] = values * scale
    reasons = []
    for _, r in out.iterrows():
        why = []
        if r["status"] != "ok":
            why.append("failed: " + str(r["error"] or ""))
        else:
            if not np.isfinite(r["drying_end_h"]):
                why.append("not dry within process.duration")
            if r["beads_over_limit"] > 0:
                why.append(f"{int(r['beads_over_limit'])} beads over {r['limit_C']:.1f} degC "
                           "while icy")
            if (max_vapour_flow is not None and np.isfinite(r["vapour_flow_peak_kg_per_h"])
                    and r["vapour_flow_peak_kg_per_h"] > max_vapour_flow * 3600):
                why.append(f"vapour flow {r['vapour_flow_peak_kg_per_h']:.3g} kg/h over "
                           f"process.max_vapour_flow {max_vapour_flow * 3600:.3g} kg/h")
        reasons.append("; ".join(why) if why else None)
    out["feasible"] = [w is None for w in reasons]
    out["infeasible_reason"] = reasons
    rest = [c for c in rows.columns if c not in out.columns]
    return pd.concat([out, rows[rest]], axis=1)


def fastest_feasible(table: pd.DataFrame, keys) -> dict | None:
    """The feasible point with the earliest drying end, as ``{key: value, drying_end_h, ...}``."""
    ok = table[table["feasible"]]
    if ok.empty:
        return None
    best = ok.loc[ok["drying_end_h"].idxmin()]
    out = {k: best[k] for k in keys}
    for name in ("drying_end_h", "drying_end_ci_low_h", "drying_end_ci_high_h",
                 "primary_drying_end_h", "max_icy_C", "limit_C", "vapour_flow_peak_kg_per_h",
                 "wall_heat_flux_peak_W_per_m2"):
        v = best[name]
        out[name] = None if v is None or not np.isfinite(v) else float(v)
    return out


def check_sets(sets) -> None:
    """--set may fix any key but the axes and T_sub (which follows the pressure)."""
    swept = {k for _, k, _ in AXES}
    for item in sets:
        key = item.split("=", 1)[0].strip()
        if key in swept:
            raise InputError("--set", key, "is an axis of the design: give its values with its "
                             "option (--wall-temperature, --pressure, --speed)")
        if key == "process.sublimation_temperature":
            raise InputError("--set", key, "follows process.pressure in a design (a pinned T_sub "
                             "would leave the pressure axis without its main effect)")
