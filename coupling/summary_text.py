"""The short human-readable summary of an estimate, printed to stderr (issue 2, item 6).

It reads the estimate's result dictionary (the ``estimate --json`` object, INTERFACE.md) and
nothing else. Keys used: ``drying_end_s``, ``drying_end_ci_s``, ``primary_drying_end_s``,
``water_content_limit``, ``beads``, ``batch_beads``, ``replicates``, ``model``,
``drying_time_quantiles_s``, ``indicators``, ``energy_closure``, ``wall_time_s``, ``reason``,
``note``; and, when present, ``name`` (scene name), ``method`` (how the batch end was
estimated), ``primary_drying_end_ci_s``, ``primary_drying_end_reason``, ``wet_beads``,
``contact_statistics`` (``{"provisional": bool, "method": str, "file": str}``) and ``notes``
(a list of further one-line notes). ASCII only, so any terminal encoding prints it.
"""
from __future__ import annotations

import math

from coupling.errors import printable
from coupling.indicators import DEFINITIONS, INDICATOR_NAMES


def _finite(x) -> bool:
    return x is not None and isinstance(x, (int, float)) and math.isfinite(x)


def _unit(t_s: float) -> tuple[str, float]:
    a = abs(t_s)
    if a >= 3 * 3600.0:
        return "h", 3600.0
    if a >= 600.0:
        return "min", 60.0
    return "s", 1.0


def interval_decimals(ci, scale: float) -> int:
    """Decimals that resolve an interval's width in its unit: 1, or more (up to 4) for a
    narrow one, so that ``83.2 .. 83.2 h`` reads ``83.152 .. 83.180 h``."""
    if not ci or not all(_finite(v) for v in ci) or ci[1] <= ci[0]:
        return 1
    return int(min(4, max(1, math.ceil(-math.log10((ci[1] - ci[0]) / scale)) + 1)))


def format_duration(t_s: float | None, signed: bool = False, decimals: int = 1) -> str:
    """``"155.9 h (561,322 s)"``; minutes below 3 h, seconds below 10 min; ``"-"`` for None."""
    if not _finite(t_s):
        return "-"
    sign = "+" if signed and t_s >= 0 else ""
    unit, scale = _unit(t_s)
    if unit == "s":
        return f"{sign}{t_s:.{decimals}f} s"
    return f"{sign}{t_s / scale:.{decimals}f} {unit} ({sign}{t_s:,.0f} s)"


def _short(t_s: float, decimals: int = 1, unit: tuple[str, float] | None = None) -> str:
    """The value alone in the unit :func:`format_duration` would pick (for ranges)."""
    name, scale = unit or _unit(t_s)
    return f"{t_s / scale:.{decimals}f} {name}"


def _ci(ci, replicates=None, t_s=None) -> str:
    if not ci or not all(_finite(v) for v in ci):
        return ", no confidence interval (one replicate)" if replicates == 1 else ""
    unit = _unit(t_s if _finite(t_s) else ci[1])
    d = interval_decimals(ci, unit[1])
    return (f", 95 % CI {_short(ci[0], d, unit)} .. {_short(ci[1], d, unit)} "
            f"({ci[0]:,.0f} .. {ci[1]:,.0f} s)")


def _end(t_s, ci, replicates) -> str:
    d = interval_decimals(ci, _unit(t_s)[1])
    return format_duration(t_s, decimals=d) + _ci(ci, replicates, t_s)


def _header(r: dict) -> str:
    name = r.get("name")
    model = r.get("model", "reduced")
    reps, beads, batch = r.get("replicates"), r.get("beads"), r.get("batch_beads")
    size = ""
    if reps and beads:
        size = f"; {reps} replicate{'s' if reps != 1 else ''} x {beads // reps} beads"
    if batch:
        size += f"; batch of {batch}"
    return f"lyodrum estimate{': ' + name if name else ''} ({model} model{size})"


def _indicator_lines(inds: dict) -> list[str]:
    lines = ["indicators of the end of primary drying (lag behind the true end):"]
    for name in INDICATOR_NAMES:
        e = inds.get(name)
        if e is None:
            continue
        what = DEFINITIONS[name].format(thr=e.get("threshold", float("nan")))
        if e.get("time_s") is None:
            tail = "not reached"
        else:
            tail = f"at {_short(e['time_s'])}"
            if e.get("lag_s") is not None:
                tail += f", lag {format_duration(e['lag_s'], signed=True)}"
        lines.append(f"  {name:<20} {what:<38} {tail}")
    return lines


def estimate_summary(result: dict) -> str:
    """A few lines for stderr: the drying end with its interval, the primary drying end, the
    per-bead quantiles, each indicator and its lag, energy closure, wall time, and notes."""
    r = result
    limit = r.get("water_content_limit")
    lines = [_header(r)]
    what = f"drying end (every bead X <= {limit:g})" if _finite(limit) else "drying end"
    if _finite(r.get("drying_end_s")):
        lines.append(f"{what}: {_end(r['drying_end_s'], r.get('drying_end_ci_s'), r.get('replicates'))}")
        if r.get("method"):
            lines.append(f"  method: {r['method']}")
    else:
        reason = r.get("reason") or "not reached within the duration"
        wet = f" ({r['wet_beads']} beads still wet)" if r.get("wet_beads") else ""
        lines.append(f"{what}: NOT REACHED{wet}: {reason}")
    if _finite(r.get("primary_drying_end_s")):
        lines.append("primary drying end (last bead ice-free): "
                     + _end(r["primary_drying_end_s"], r.get("primary_drying_end_ci_s"), r.get("replicates")))
    else:
        why = r.get("primary_drying_end_reason") or (
            "interrupted before every bead was ice-free" if r.get("interrupted")
            else "not reached within the duration")
        lines.append(f"primary drying end (last bead ice-free): NOT REACHED: {why}")
    q = r.get("drying_time_quantiles_s") or {}
    if q:
        parts = [f"{k} {_short(q[k]) if _finite(q.get(k)) else 'not dry'}" for k in ("p50", "p90", "p99", "max")]
        lines.append("per-bead drying time: " + ", ".join(parts))
    if r.get("indicators"):
        lines += _indicator_lines(r["indicators"])
    tail = []
    if _finite(r.get("energy_closure")):
        tail.append(f"energy closure {r['energy_closure']:.2e} (relative)")
    if _finite(r.get("wall_time_s")):
        tail.append(f"wall time {r['wall_time_s']:.1f} s")
    if tail:
        lines.append(", ".join(tail))
    stats = r.get("contact_statistics") or {}
    if stats.get("provisional"):
        how = stats.get("method") or "not measured by the DEM"
        src = f" ({stats['file']})" if stats.get("file") else ""
        lines.append(f"note: contact statistics are PROVISIONAL{src}: {how}")
    for note in ([r["note"]] if r.get("note") else []) + list(r.get("notes") or []):
        lines.append(f"note: {note}")
    # the scene's name, file names and notes are the user's text: no terminal control reaches
    # the terminal (coupling.errors.printable)
    return "\n".join(printable(line) for line in lines)
