"""The short human-readable summary of an estimate, printed to stderr.

It reads the estimate's result dictionary (the ``estimate --json`` object, docs/outputs.md §2) and
nothing else. Keys used: ``drying_end_s``, ``drying_end_ci_s``, ``primary_drying_end_s``,
``water_content_limit``, ``beads``, ``batch_beads``, ``replicates``, ``model``,
``drying_time_quantiles_s``, ``indicators``, ``energy_closure``, ``wall_time_s``, ``reason``,
``note``; and, when present, ``name`` (scene name), ``method`` (how the batch end was
estimated), ``primary_drying_end_ci_s``, ``primary_drying_end_reason``, ``wet_beads``,
``contact_statistics`` (``{"provisional": bool, "method": str, "file": str}``), ``notes``
(a list of further one-line notes), ``error_budget`` (`coupling.estimate.error_budget`), ``stopped_by``
with ``process_time_simulated_s``, and ``heat_delivered_J``. ASCII only, so any terminal encoding prints it.
"""
from __future__ import annotations

import math

from coupling.errors import printable
from coupling.estimate.indicators import DEFINITIONS, INDICATOR_NAMES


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


def significant_decimals(u: float, scale: float) -> int:
    """Decimals in a unit of `scale` that show the first significant digit of `u` (0..4)."""
    if not _finite(u) or u <= 0:
        return 1
    return int(min(4, max(0, -math.floor(math.log10(u / scale)))))


def _rounded_end(t_s, ci, replicates, total_s) -> str:
    """The value to the digits its numerical error leaves meaningful, its error, and the
    stochastic interval resolved as far as it is narrow."""
    unit = _unit(t_s)
    d = significant_decimals(total_s, unit[1])
    text = f"{_short(t_s, d, unit)} +/- {_short(total_s, d, unit)} numerical"
    if ci and all(_finite(v) for v in ci):
        dc = max(d, interval_decimals(ci, unit[1]))
        text += f", stochastic 95 % CI {_short(ci[0], dc, unit)} .. {_short(ci[1], dc, unit)}"
    elif replicates == 1:
        text += ", no stochastic interval (one replicate)"
    return text


def _budget_lines(b: dict, t_s: float) -> list[str]:
    covers = b.get("covers") or {}
    unit = _unit(t_s)
    lines = [f"  stochastic 95 % CI: {covers.get('stochastic', '')}"]
    for key, name in (("time_step", "time step"), ("calibration_window", "calibration window")):
        e = b.get(key) or {}
        if _finite(e.get("s")) and e["s"] > 0:
            d = significant_decimals(e["s"], unit[1])
            caveat = "; a lower bound (the bed's memory outlasts a sub-window)" if (
                "lower bound" in (e.get("source") or "")) else ""
            lines.append(f"  {name}: +/- {_short(e['s'], d, unit)}, {covers.get(key, '')}"
                         + caveat)
        else:
            lines.append(f"  {name}: {e.get('source') or 'not estimated'}")
    return lines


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


def _lag_words(lag_s: float) -> str:
    """A lag in words: a negative lag is a signal that comes before the true end."""
    side = "before" if lag_s < 0 else "after"
    words = f"{_short(abs(lag_s))} {side} the true end"
    return words if _unit(lag_s)[0] == "s" else f"{words} (lag {_signed_s(lag_s)})"


def _signed_s(t_s: float) -> str:
    return f"{'+' if t_s >= 0 else '-'}{abs(t_s):,.0f} s"


def _indicator_lines(inds: dict) -> list[str]:
    lines = ["indicators of the end of primary drying (when each signal crosses its level, "
             "against the true end: the last bead ice-free):"]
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
                tail += ", " + _lag_words(e["lag_s"])
            if _finite(e.get("level")) and e.get("level_unit"):
                tail += f"; level {e['level']:.4g} {e['level_unit']}"
        lines.append(f"  {name:<20} {what:<38} {tail}")
    return lines


def _size_class_lines(result: dict) -> list[str]:
    """The estimate summary's lines of the size classes (none for one size)."""
    rows = result.get("size_classes") or []
    lines = []
    seg = result.get("segregation_index")
    if rows:
        head = "drying end by size class"
        if seg is not None:
            head += f" (calibrated radial segregation index {seg:.3f})"
        lines.append(head + ":")
    for r in rows:
        end = r.get("drying_end_s")
        text = format_duration(end) if end is not None else "not reached"
        prim = r.get("primary_drying_end_s")
        lo, hi = r["diameter_lo_m"] * 1e3, r["diameter_hi_m"] * 1e3
        span = f"{lo:.3g} mm" if f"{lo:.3g}" == f"{hi:.3g}" else f"{lo:.3g}-{hi:.3g} mm"
        lines.append(f"  {span} "
                     f"({r['beads_per_batch']} beads, wall fraction "
                     f"{r['wall_contact_fraction']:.3f}): every bead dry {text}; primary "
                     + (format_duration(prim) if prim is not None else "not reached"))
    return lines


def estimate_summary(result: dict) -> str:
    """A few lines for stderr: the drying end with its interval, the primary drying end, the
    per-bead quantiles, each indicator and its lag, energy closure, wall time, and notes."""
    r = result
    limit = r.get("water_content_limit")
    lines = [_header(r)]
    what = f"drying end (every bead X <= {limit:g})" if _finite(limit) else "drying end"
    budget = r.get("error_budget") or {}
    if _finite(r.get("drying_end_s")) and _finite(budget.get("total_s")) and budget["total_s"] > 0:
        lines.append(f"{what}: " + _rounded_end(r["drying_end_s"], r.get("drying_end_ci_s"),
                                                r.get("replicates"), budget["total_s"]))
        if r.get("method"):
            lines.append(f"  method: {r['method']}")
        lines += _budget_lines(budget, r["drying_end_s"])
    elif _finite(r.get("drying_end_s")):
        lines.append(f"{what}: {_end(r['drying_end_s'], r.get('drying_end_ci_s'), r.get('replicates'))}")
        if r.get("method"):
            lines.append(f"  method: {r['method']}")
        if budget:
            lines += _budget_lines(budget, r["drying_end_s"])
    else:
        reason = r.get("reason") or "not reached within the duration"
        wet = f" ({r['wet_beads']} beads still wet)" if r.get("wet_beads") else ""
        lines.append(f"{what}: NOT REACHED{wet}: {reason}")
    pu = r.get("parameter_uncertainty")
    if pu and r.get("drying_end_total_ci_s"):
        lo, hi = r["drying_end_total_ci_s"]
        lines.append(f"  with the fitted parameters' uncertainty ({pu['draws']} parameter sets of "
                     f"{', '.join(pu['keys'])}): 95 % {_short(lo)} .. {_short(hi)} (the interval "
                     "above is the model's stochastic one alone)")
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
    lines += _size_class_lines(r)
    if r.get("indicators"):
        lines += _indicator_lines(r["indicators"])
    from coupling.estimate.product_temperature import summary_line

    product = summary_line(r.get("product_temperature"))
    if product:
        lines.append(product)
    from coupling.estimate.engineering import summary_lines

    lines += summary_lines(r.get("process_quantities"))
    stop = r.get("process_time_simulated_s")
    if r.get("stopped_by") == "dry" and _finite(stop):
        lines.append(f"run stopped at {_short(stop)}: every bead dry (process.duration is a cap)")
    elif r.get("stopped_by") == "duration" and _finite(stop):
        lines.append(f"run stopped at {_short(stop)}: the cap process.duration")
    tail = []
    if r.get("heat_delivered_J") == 0.0:
        tail.append("energy closure: no heat reached the beads (nothing to close)")
    elif _finite(r.get("energy_closure")):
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
