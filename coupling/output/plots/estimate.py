"""The paper's two figures for an estimate (docs/model.md §4; ``--plot F.png|F.pdf|F.svg``), and the
wall heat flow below them.

(a) Bed temperature: mean, the coldest/hottest-bead envelope, mean ± one standard deviation and
the ``T_sub`` line, with the heating rate ``dT_mean/dt`` on a twin axis. (b) Water content (dry
basis): the same bands and the limit line, with the drying rate ``-dX_mean/dt`` on a twin axis.
Both panels carry vertical markers for the primary drying end (last bead ice-free), the drying
end (with its confidence band) and the four monitoring indicators; the levels the indicators
cross are labelled horizontal lines. (c) The wall heat flow of one batch [W], its flux over the
wetted wall [W/m²] on the right axis. The x-range holds the drying end and its interval with a
margin, so no marker sits on the frame. Temperatures are drawn in °C
(an edge of the program); the x axis is in s, min or h, and the rates per that unit.

Drawn with matplotlib's object API on an Agg canvas (no pyplot state, safe in threads and
workers) and written atomically.
"""
from __future__ import annotations

import os
import textwrap

import numpy as np
import pandas as pd
from matplotlib.backends.backend_agg import FigureCanvasAgg
from matplotlib.figure import Figure
from matplotlib.lines import Line2D

from coupling.estimate.indicators import DEFINITIONS, INDICATOR_NAMES, KELVIN_OFFSET, add_rates
from coupling.output.summary_text import interval_decimals
from coupling.output.figures import save_figure

INDICATOR_STYLE = {  # colour-blind-safe (Okabe-Ito), one dash pattern each
    "temperature_rise": ("#E69F00", (0, (5, 2))),
    "heating_rate_rise": ("#56B4E9", (0, (1, 1.5))),
    "drying_rate_fall": ("#009E73", (0, (6, 2, 1, 2))),
    "wall_heat_flow_fall": ("#CC79A7", (0, (3, 3))),
}
T_COLOR, X_COLOR, RATE_COLOR, WALL_COLOR = "#B2182B", "#2166AC", "#555555", "#D55E00"


def time_unit(t_end_s: float) -> tuple[str, float]:
    """The x-axis unit for a run ending at ``t_end_s``: h from 3 h on, min from 10 min on."""
    if t_end_s >= 3 * 3600.0:
        return "h", 3600.0
    if t_end_s >= 600.0:
        return "min", 60.0
    return "s", 1.0


def _bands(ax, t, mean, lo, hi, std, color, label):
    # a bed-average model has no spread: no empty bands in the legend
    if np.nanmax(np.abs(hi - lo), initial=0.0) > 0.0:
        ax.fill_between(t, lo, hi, color=color, alpha=0.15, lw=0, label="min–max bead")
    if np.nanmax(np.abs(std), initial=0.0) > 0.0:
        ax.fill_between(t, mean - std, mean + std, color=color, alpha=0.35, lw=0, label="mean ± σ")
    ax.plot(t, mean, color=color, lw=1.8, label=label)


def _markers(axes, scale, primary_end, drying_end, drying_ci, inds, unit):
    """Vertical lines on every panel; returns legend handles for them."""
    handles = []
    if primary_end is not None:
        for ax in axes:
            ax.axvline(primary_end / scale, color="black", lw=1.3)
        handles.append(Line2D([], [], color="black", lw=1.3,
                              label=f"primary drying end {primary_end / scale:.3g} {unit}"))
    if drying_end is not None:
        for ax in axes:
            ax.axvline(drying_end / scale, color="#762A83", lw=1.8)
            if drying_ci is not None:
                ax.axvspan(drying_ci[0] / scale, drying_ci[1] / scale, color="#762A83", alpha=0.12, lw=0)
        d = interval_decimals(drying_ci, scale)
        ci = "" if drying_ci is None else f" (95 % CI {drying_ci[0] / scale:.{d}f}–{drying_ci[1] / scale:.{d}f})"
        handles.append(Line2D([], [], color="#762A83", lw=1.8,
                              label=f"drying end {drying_end / scale:.{d}f} {unit}{ci}"))
    else:
        handles.append(Line2D([], [], color="#762A83", lw=1.8, alpha=0.3,
                              label="drying end: not reached within the run"))
    for name in INDICATOR_NAMES:
        entry = (inds or {}).get(name) or {}
        if entry.get("time_s") is None:
            continue
        color, dash = INDICATOR_STYLE[name]
        for ax in axes:
            ax.axvline(entry["time_s"] / scale, color=color, ls=dash, lw=1.5)
        lag = "" if entry.get("lag_s") is None else f", lag {entry['lag_s'] / scale:+.3g} {unit}"
        text = DEFINITIONS[name].format(thr=entry.get("threshold", float("nan")))
        handles.append(Line2D([], [], color=color, ls=dash, lw=1.5, label=f"{text}{lag}"))
    return handles


def _label_line(ax, y, text, color, left=False):
    """A horizontal line's label written on it, at the frame's right (or left) end."""
    ax.annotate(text, xy=(0.0 if left else 1.0, y), xycoords=("axes fraction", "data"),
                xytext=(4 if left else -4, 2), textcoords="offset points",
                ha="left" if left else "right", va="bottom", fontsize=7.5, color=color)


def _rate_levels(rate_T, rate_X, inds, scale):
    """Thin horizontal lines, labelled, at the levels the rate indicators cross (rate axes)."""
    for name, ax, what in (("heating_rate_rise", rate_T, "x initial peak heating rate"),
                           ("drying_rate_fall", rate_X, "x max drying rate")):
        entry = (inds or {}).get(name) or {}
        level = entry.get("level")
        if level is not None:
            color = INDICATOR_STYLE[name][0]
            ax.axhline(level * scale, color=color, ls=":", lw=1.0)
            _label_line(ax, level * scale, f"{entry.get('threshold', float('nan')):g} {what}",
                        color, left=True)


def x_range(t_s: np.ndarray, *ends) -> tuple[float, float]:
    """[s] the x-range: the run and every marked end (the drying end, its interval) with a
    margin of 4 % of the span on the right, so that no marker sits on the frame."""
    lo = float(t_s[0]) if t_s.size else 0.0
    hi = max([float(t_s[-1]) if t_s.size else 1.0] + [float(e) for e in ends if e is not None])
    return lo, hi + 0.04 * max(hi - lo, 1e-9)


def build_estimate_figure(ts: pd.DataFrame, indicators: dict | None, T_sub_K: float, limit: float,
                          title: str, primary_drying_end_s: float | None = None,
                          drying_end_s: float | None = None,
                          drying_end_ci_s: list | None = None, note: str | None = None,
                          wall_area_m2: float | None = None, wall_C=None,
                          product_limit_C: float | None = None, T_sub_C=None) -> Figure:
    """The figure (see the module docstring): (a) temperature, (b) water content, (c) the wall
    heat flow of one batch in W, with the flux in W/m² over ``wall_area_m2`` (the wetted wall,
    `coupling.estimate.engineering.wetted_wall_area`) on its right axis. ``ts`` with the columns of docs/outputs.md §8, rates
    added when absent; ``note`` (e.g. why the batch did not dry, provisional statistics) is
    printed under the title. Returns the matplotlib ``Figure``."""
    if "heating_rate_K_per_s" not in ts or "drying_rate_per_s" not in ts:
        ts = add_rates(ts)
    t_s = ts["time_s"].to_numpy(float)
    ci_hi = drying_end_ci_s[1] if drying_end_ci_s else None
    lo_s, hi_s = x_range(t_s, drying_end_s, ci_hi, primary_drying_end_s)
    unit, scale = time_unit(hi_s)
    t = t_s / scale
    fig = Figure(figsize=(10.0, 11.0), layout="constrained")
    FigureCanvasAgg(fig)
    ax_T, ax_X, ax_W = fig.subplots(3, 1, sharex=True, height_ratios=(1.0, 1.0, 0.7))
    inds = indicators or {}

    _bands(ax_T, t, ts["T_mean_C"].to_numpy(float), ts["T_min_C"].to_numpy(float),
           ts["T_max_C"].to_numpy(float), ts["T_std_K"].to_numpy(float), T_COLOR, "bed mean")
    if T_sub_C is None:
        T_sub_C = T_sub_K - KELVIN_OFFSET
        ax_T.axhline(T_sub_C, color="black", ls="--", lw=1.0)
        _label_line(ax_T, T_sub_C, f"T_sub = {T_sub_C:.1f} °C", "black")
    else:  # a recipe whose pressure changes: T_sub follows it row by row
        ax_T.plot(t, np.asarray(T_sub_C, dtype=float), color="black", ls="--", lw=1.0,
                  label="T_sub (recipe's pressure)")
    rise = (inds.get("temperature_rise") or {}).get("level")
    if rise is not None:
        color = INDICATOR_STYLE["temperature_rise"][0]
        ax_T.axhline(rise - KELVIN_OFFSET, color=color, ls=":", lw=1.0)
        _label_line(ax_T, rise - KELVIN_OFFSET, f"T_sub + {inds['temperature_rise']['threshold']:g} K",
                    color, left=True)
    if wall_C is not None:  # a recipe's wall temperature
        ax_T.plot(t, np.asarray(wall_C, dtype=float), color="firebrick", lw=1.2,
                  label="wall (recipe)")
    if product_limit_C is not None:
        ax_T.axhline(product_limit_C, color="crimson", ls="-.", lw=1.0)
        _label_line(ax_T, product_limit_C, f"product limit {product_limit_C:.1f} °C (icy beads)",
                    "crimson")
    ax_T.set_ylabel("bead temperature [°C]")
    ax_T.set_title("(a) temperature", loc="left", fontsize=10)
    rate_T = ax_T.twinx()
    rate_T.plot(t, ts["heating_rate_K_per_s"].to_numpy(float) * scale, color=RATE_COLOR, lw=1.0,
                alpha=0.9, label="heating rate (right)")
    rate_T.set_ylabel(f"heating rate dT_mean/dt [K/{unit}]", color=RATE_COLOR)

    _bands(ax_X, t, ts["X_mean"].to_numpy(float), ts["X_min"].to_numpy(float),
           ts["X_max"].to_numpy(float), ts["X_std"].to_numpy(float), X_COLOR, "bed mean")
    ax_X.axhline(limit, color="black", ls="--", lw=1.0)
    _label_line(ax_X, limit, f"limit X = {limit:g}", "black")
    ax_X.set_ylabel("water content X [kg/kg dry]")
    ax_X.set_title("(b) water content", loc="left", fontsize=10)
    ax_X.set_ylim(bottom=0.0)
    rate_X = ax_X.twinx()
    drying = ts["drying_rate_per_s"].to_numpy(float) * scale
    rate_X.plot(t, drying, color=RATE_COLOR, lw=1.0, alpha=0.9, label="drying rate (right)")
    rate_X.set_ylabel(f"drying rate −dX_mean/dt [1/{unit}]", color=RATE_COLOR)
    if np.isfinite(drying).any():
        rate_X.set_ylim(bottom=min(0.0, float(np.nanmin(drying))))

    wall = ts["wall_heat_flow_W"].to_numpy(float)
    area = f" (wetted wall {wall_area_m2 * 1e4:.3g} cm²)" if wall_area_m2 else ""
    ax_W.plot(t, wall, color=WALL_COLOR, lw=1.5, label=f"wall heat flow, one batch{area}")
    wentry = inds.get("wall_heat_flow_fall") or {}
    if wentry.get("level") is not None:
        color = INDICATOR_STYLE["wall_heat_flow_fall"][0]
        ax_W.axhline(wentry["level"], color=color, ls=":", lw=1.0)
        _label_line(ax_W, wentry["level"], f"{wentry['threshold']:g} x plateau", color)
    ax_W.set_ylabel("wall heat flow [W]")
    ax_W.set_title("(c) wall heat flow", loc="left", fontsize=10)
    if np.isfinite(wall).any():
        ax_W.set_ylim(bottom=min(0.0, float(np.nanmin(wall))))
    if wall_area_m2:
        flux = ax_W.secondary_yaxis("right", functions=(lambda w: w / wall_area_m2,
                                                        lambda q: q * wall_area_m2))
        flux.set_ylabel("wall heat flux [W/m²]")
    ax_W.set_xlabel(f"process time [{unit}]")

    for ax in (ax_T, ax_X, ax_W):
        ax.set_xlim(lo_s / scale, hi_s / scale)
        ax.grid(alpha=0.25)
    for ax in (ax_T, ax_X):
        ax.set_zorder(rate_T.get_zorder() + 1)  # bands above the rate curve
        ax.patch.set_visible(False)

    _rate_levels(rate_T, rate_X, indicators, scale)
    markers = _markers((ax_T, ax_X, ax_W), scale, primary_drying_end_s, drying_end_s,
                       drying_end_ci_s, indicators, unit)
    # where each panel's curves leave room: the heating's start (a), the dried end (b, c)
    for ax, twin, loc in ((ax_T, rate_T, "upper left"), (ax_X, rate_X, "upper right"),
                          (ax_W, None, "upper right")):
        h1, l1 = ax.get_legend_handles_labels()
        h2, l2 = twin.get_legend_handles_labels() if twin is not None else ([], [])
        ax.legend(h1 + h2, l1 + l2, loc=loc, fontsize=8, framealpha=0.85)
    if markers:
        fig.legend(handles=markers, loc="outside lower center", ncol=2, fontsize=8, frameon=False)
    if note:
        title = title + "\n" + "\n".join(textwrap.wrap(note, 120))
    fig.suptitle(title, fontsize=12 if not note else 10.5)
    return fig


def plot_estimate(path: str | os.PathLike, ts: pd.DataFrame, indicators: dict | None,
                  T_sub_K: float, limit: float, title: str, *,
                  primary_drying_end_s: float | None = None, drying_end_s: float | None = None,
                  drying_end_ci_s: list | None = None, note: str | None = None,
                  wall_area_m2: float | None = None, dpi: int = 120, wall_C=None,
                  product_limit_C: float | None = None, T_sub_C=None) -> None:
    """Draw :func:`build_estimate_figure` and write it to ``path`` (PNG, PDF or SVG by its suffix), atomically."""
    fig = build_estimate_figure(ts, indicators, T_sub_K, limit, title, primary_drying_end_s,
                                drying_end_s, drying_end_ci_s, note, wall_area_m2, wall_C,
                                product_limit_C, T_sub_C)
    save_figure(fig, path, dpi)


def build_comparison_figure(runs: dict, T_sub_K: float, limit: float, title: str,
                            ends: dict | None = None) -> Figure:
    """Two panels (temperature, water content) overlaying several runs of one scene, e.g.
    ``{"DEM": ts_dem, "reduced": ts_reduced}`` for ``validate --plot``: each run's mean (thick)
    and batch min/max (thin), in its own colour and dash. ``ends`` maps a run's label to its
    ``{"primary_drying_end_s", "drying_end_s"}`` for vertical markers (dotted, dashed)."""
    t_last = max(float(ts["time_s"].iloc[-1]) for ts in runs.values())
    unit, scale = time_unit(t_last)
    fig = Figure(figsize=(10.0, 8.0), layout="constrained")
    FigureCanvasAgg(fig)
    ax_T, ax_X = fig.subplots(2, 1, sharex=True)
    colors = ("#000000", "#D55E00", "#0072B2", "#009E73")
    dashes = ("-", "--", "-.", ":")
    for k, (label, ts) in enumerate(runs.items()):
        t = ts["time_s"].to_numpy(float) / scale
        c, ls = colors[k % len(colors)], dashes[k % len(dashes)]
        for ax, mean, lo, hi in ((ax_T, "T_mean_C", "T_min_C", "T_max_C"), (ax_X, "X_mean", "X_min", "X_max")):
            ax.plot(t, ts[mean].to_numpy(float), color=c, ls=ls, lw=2.0, label=f"{label}: mean")
            ax.plot(t, ts[lo].to_numpy(float), color=c, ls=ls, lw=0.8, alpha=0.8, label=f"{label}: min / max")
            ax.plot(t, ts[hi].to_numpy(float), color=c, ls=ls, lw=0.8, alpha=0.8)
        for key, mark in (("primary_drying_end_s", ":"), ("drying_end_s", "--")):
            value = ((ends or {}).get(label) or {}).get(key)
            if value is not None:
                for ax in (ax_T, ax_X):
                    ax.axvline(value / scale, color=c, ls=mark, lw=1.2)
    T_sub_C = T_sub_K - KELVIN_OFFSET
    ax_T.axhline(T_sub_C, color="grey", lw=0.8)
    _label_line(ax_T, T_sub_C, f"T_sub = {T_sub_C:.1f} °C", "0.3", left=True)
    ax_X.axhline(limit, color="grey", lw=0.8)
    _label_line(ax_X, limit, f"limit X = {limit:g}", "0.3", left=True)
    ax_T.set_ylabel("bead temperature [°C]")
    ax_X.set_ylabel("water content X [kg/kg dry]")
    ax_X.set_xlabel(f"process time [{unit}]  (vertical: dotted primary drying end, dashed drying end)")
    marked = [v for e in (ends or {}).values() for v in (e or {}).values() if v is not None]
    lo_s, hi_s = x_range(np.array([0.0, t_last * 1.0]), *marked)
    for ax in (ax_T, ax_X):
        ax.grid(alpha=0.25)
        ax.set_xlim(lo_s / scale, hi_s / scale)
    # one legend for both panels, under them: inside, it hid the envelopes
    fig.legend(*ax_T.get_legend_handles_labels(), loc="outside lower center", ncol=4, fontsize=8,
               frameon=False)
    fig.suptitle(title, fontsize=12)
    return fig


def plot_comparison(path: str | os.PathLike, runs: dict, T_sub_K: float, limit: float, title: str,
                    *, ends: dict | None = None, dpi: int = 120) -> None:
    """Draw :func:`build_comparison_figure` and write it to ``path`` (PNG, PDF or SVG by its suffix), atomically."""
    fig = build_comparison_figure(runs, T_sub_K, limit, title, ends)
    save_figure(fig, path, dpi)
