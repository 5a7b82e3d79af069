"""`sweep --plot F.png`: the drying end over one swept key (a line with the confidence interval
as error bars) or two (a heat map on the swept values, its colours on a log scale when the range
is wide), from the sweep's table (`coupling.studies.sweep.SweepTable.frame`).

Values of a swept key are placed on a numeric axis when they are all numbers with one and the
same unit (``"3 rpm"``, ``"6 rpm"``), else as categories in grid order. A point that failed or
did not dry within the duration has no drying end: it is marked, not dropped.
"""
from __future__ import annotations

import math
import os
import re

import numpy as np
import pandas as pd
from matplotlib.backends.backend_agg import FigureCanvasAgg
from matplotlib.figure import Figure

from coupling.output.plots.estimate import time_unit
from coupling.output.figures import save_figure

_NUMBER = re.compile(r"^\s*([-+]?(?:\d+\.?\d*|\.\d+)(?:[eE][-+]?\d+)?)\s*(.*?)\s*$")


def numeric_axis(values) -> tuple[np.ndarray | None, str]:
    """(magnitudes, unit) when every value is a number with the same unit text, else (None, "")."""
    mags, units = [], set()
    for v in values:
        m = _NUMBER.match(str(v))
        if m is None:
            return None, ""
        mags.append(float(m.group(1)))
        units.add(m.group(2))
    if len(units) != 1:
        return None, ""
    return np.array(mags), units.pop()


def _ordered_unique(series) -> list[str]:
    return list(dict.fromkeys(str(v) for v in series))


def _seconds(df: pd.DataFrame, column: str) -> np.ndarray:
    if column not in df.columns:
        return np.full(len(df), np.nan)
    return pd.to_numeric(df[column], errors="coerce").to_numpy(dtype=float)


def build_sweep_figure(df: pd.DataFrame, keys, title: str = "") -> Figure:
    """The figure of a sweep table over its one or two swept ``keys``."""
    keys = list(keys)
    if len(keys) not in (1, 2):
        raise ValueError(f"a sweep plot takes one or two keys, got {len(keys)}")
    fig = Figure(figsize=(7.0, 4.8), layout="constrained")
    FigureCanvasAgg(fig)
    ax = fig.add_subplot()
    end = _seconds(df, "drying_end_s")
    finite = end[np.isfinite(end)]
    unit, scale = time_unit(float(finite.max()) if finite.size else 0.0)
    ok = (df["status"] == "ok").to_numpy() if "status" in df.columns else np.ones(len(df), bool)
    if len(keys) == 1:
        _line(ax, df, keys[0], end / scale, _seconds(df, "drying_end_ci_s.low") / scale,
              _seconds(df, "drying_end_ci_s.high") / scale, ok, unit)
    else:
        _heat_map(fig, ax, df, keys, end / scale, ok, unit)
    ax.set_title(title or "sweep: drying end")
    return fig


def _line(ax, df, key, end, low, high, ok, unit) -> None:
    labels = _ordered_unique(df[key])
    mags, x_unit = numeric_axis(labels)
    pos = {lab: (mags[i] if mags is not None else float(i)) for i, lab in enumerate(labels)}
    x = np.array([pos[str(v)] for v in df[key]], dtype=float)
    order = np.argsort(x, kind="stable")
    x, end, low, high, ok = x[order], end[order], low[order], high[order], ok[order]
    good = np.isfinite(end)
    err = np.vstack([np.where(np.isfinite(low), end - low, 0.0),
                     np.where(np.isfinite(high), high - end, 0.0)])
    ax.errorbar(x[good], end[good], yerr=err[:, good], fmt="o-", capsize=4,
                label="drying end (CI as error bars)")
    y_mark = np.nanmin(end[good]) if good.any() else 0.0
    for xi, fine in zip(x[~good], ok[~good]):
        ax.plot([xi], [y_mark], marker="x", color="tab:red", linestyle="none")
        ax.annotate("failed" if not fine else "not dry", (xi, y_mark), textcoords="offset points",
                    xytext=(0, 8), ha="center", color="tab:red", fontsize=8)
    if mags is None:
        ax.set_xticks(range(len(labels)), labels, rotation=30 if len(labels) > 6 else 0)
        ax.set_xlabel(key)
    else:
        ax.set_xlabel(f"{key} [{x_unit}]" if x_unit else key)
    finite = end[np.isfinite(end) & (end > 0)]
    if finite.size and finite.max() / finite.min() > LOG_COLOUR_RATIO:
        ax.set_yscale("log")
        ax.set_ylabel(f"drying end [{unit}] (log scale)")
    else:
        ax.set_ylabel(f"drying end [{unit}]")
    ax.grid(alpha=0.3, which="both")
    ax.legend(loc="best", fontsize=8)


#: a colour range wider than this factor is drawn on a log scale (so a 40x range keeps its detail)
LOG_COLOUR_RATIO = 10.0


def _edges(pos: np.ndarray) -> np.ndarray:
    """Cell edges around sorted centres: midpoints, the ends mirrored."""
    if pos.size == 1:
        return np.array([pos[0] - 0.5, pos[0] + 0.5])
    mid = 0.5 * (pos[1:] + pos[:-1])
    return np.concatenate([[2 * pos[0] - mid[0]], mid, [2 * pos[-1] - mid[-1]]])


def _axis_positions(labels):
    """(positions in grid order, sorted order, unit or None for categories) of one key."""
    mags, unit = numeric_axis(labels)
    if mags is None or len(set(mags)) != len(mags):
        return np.arange(len(labels), dtype=float), np.arange(len(labels)), None
    return mags, np.argsort(mags, kind="stable"), unit


def colour_norm(values: np.ndarray):
    """LogNorm when the finite positive range spans more than LOG_COLOUR_RATIO, else linear."""
    from matplotlib.colors import LogNorm, Normalize

    v = values[np.isfinite(values)]
    if v.size and v.min() > 0 and v.max() / v.min() > LOG_COLOUR_RATIO:
        return LogNorm(vmin=v.min(), vmax=v.max())
    return Normalize(vmin=v.min() if v.size else 0.0, vmax=v.max() if v.size else 1.0)


def _heat_map(fig, ax, df, keys, end, ok, unit) -> None:
    """Cells at the swept values on numeric axes (uneven spacing shown as it is), or in grid
    order for values that are not numbers of one unit; a log colour scale over a wide range."""
    rows, cols = _ordered_unique(df[keys[0]]), _ordered_unique(df[keys[1]])
    grid = np.full((len(rows), len(cols)), np.nan)
    state = np.full((len(rows), len(cols)), "", dtype=object)
    for r_val, c_val, e, fine in zip(df[keys[0]], df[keys[1]], end, ok):
        i, j = rows.index(str(r_val)), cols.index(str(c_val))
        grid[i, j] = e
        state[i, j] = "" if math.isfinite(e) else ("failed" if not fine else "not dry")
    y_pos, y_order, y_unit = _axis_positions(rows)
    x_pos, x_order, x_unit = _axis_positions(cols)
    grid, state = grid[np.ix_(y_order, x_order)], state[np.ix_(y_order, x_order)]
    ys, xs = y_pos[y_order], x_pos[x_order]
    norm = colour_norm(grid)
    image = ax.pcolormesh(_edges(xs), _edges(ys), np.ma.masked_invalid(grid), cmap="viridis",
                          norm=norm, shading="flat")
    log = type(norm).__name__ == "LogNorm"
    fig.colorbar(image, ax=ax, label=f"drying end [{unit}]" + (" (log scale)" if log else ""))
    for i in range(len(ys)):
        for j in range(len(xs)):
            v = grid[i, j]
            text = f"{v:.3g}" if math.isfinite(v) else (state[i, j] or "-")
            if math.isfinite(v):  # dark text on the light end of the map, white on the dark
                r, g, b, _ = image.cmap(norm(v))
                color = "black" if 0.299 * r + 0.587 * g + 0.114 * b > 0.55 else "white"
            else:
                color = "tab:red"
            ax.text(xs[j], ys[i], text, ha="center", va="center", fontsize=8, color=color)
    for set_ticks, set_label, pos, labels, order, key, u in (
            (ax.set_xticks, ax.set_xlabel, xs, cols, x_order, keys[1], x_unit),
            (ax.set_yticks, ax.set_ylabel, ys, rows, y_order, keys[0], y_unit)):
        if u is None:
            set_ticks(pos, [labels[k] for k in order])
            set_label(key)
        else:
            set_ticks(pos, [f"{p:g}" for p in pos])
            set_label(f"{key} [{u}]" if u else key)


def plot_sweep(path: str | os.PathLike, df: pd.DataFrame, keys, title: str = "",
               dpi: int = 120) -> None:
    """Draw :func:`build_sweep_figure` and write it to ``path`` (PNG, PDF or SVG by its suffix), atomically."""
    fig = build_sweep_figure(df, keys, title)
    save_figure(fig, path, dpi)
