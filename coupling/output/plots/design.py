"""`design --plot F`: the drying end over wall temperature x pressure (one panel per drum speed),
as filled contours with each point's value written on it, the infeasible points hatched (a bead
over the product limit while icy, the vapour flow over `process.max_vapour_flow`, not dry or
failed) and the fastest feasible point starred (`coupling.studies.design`)."""
from __future__ import annotations

import os

import numpy as np
import pandas as pd
from matplotlib.backends.backend_agg import FigureCanvasAgg
from matplotlib.figure import Figure
from matplotlib.patches import Rectangle

from coupling.output.figures import save_figure
from coupling.output.plots.sweep import numeric_axis

WALL, PRESSURE, SPEED = "drum.wall_temperature", "process.pressure", "drum.speed"


def _axis(df, key):
    values = list(dict.fromkeys(str(v) for v in df[key]))
    mags, unit = numeric_axis(values)
    if mags is None:
        mags, unit = np.arange(len(values), dtype=float), ""
    return values, mags, unit


def _edges(pos: np.ndarray, log: bool) -> np.ndarray:
    """Cell edges around the grid values (midpoints; geometric ones on a log axis)."""
    p = np.log(pos) if log else pos.astype(float)
    if p.size == 1:
        e = np.array([p[0] - 0.5, p[0] + 0.5])
    else:
        mid = 0.5 * (p[1:] + p[:-1])
        e = np.concatenate([[p[0] - (mid[0] - p[0])], mid, [p[-1] + (p[-1] - mid[-1])]])
    return np.exp(e) if log else e


def build_design_figure(table: pd.DataFrame, best: dict | None, title: str = "") -> Figure:
    speeds = list(dict.fromkeys(str(v) for v in table[SPEED])) if SPEED in table else [None]
    fig = Figure(figsize=(5.2 * len(speeds) + 0.8, 4.8), layout="constrained")
    FigureCanvasAgg(fig)
    axes = fig.subplots(1, len(speeds), squeeze=False)[0]
    walls, x, xu = _axis(table, WALL)
    pressures, y, yu = _axis(table, PRESSURE)
    finite = table["drying_end_h"].to_numpy(float)
    finite = finite[np.isfinite(finite)]
    levels = (np.linspace(finite.min(), finite.max(), 12) if finite.size > 1
              and finite.max() > finite.min() else None)
    mappable = None
    log_y = bool(yu) and np.all(y > 0) and y.max() / y.min() > 5
    xe, ye = _edges(x, False), _edges(y, log_y)
    vmin = finite.min() if finite.size else 0.0
    vmax = finite.max() if finite.size else 1.0
    for ax, speed in zip(axes, speeds):
        sub = table if speed is None else table[table[SPEED].astype(str) == speed]
        Z = np.full((len(pressures), len(walls)), np.nan)
        bad = np.zeros(Z.shape, dtype=bool)
        for _, r in sub.iterrows():
            i, j = pressures.index(str(r[PRESSURE])), walls.index(str(r[WALL]))
            Z[i, j] = r["drying_end_h"]
            bad[i, j] = not bool(r["feasible"])
        mappable = ax.pcolormesh(xe, ye, np.ma.masked_invalid(Z), cmap="viridis", vmin=vmin,
                                 vmax=vmax, shading="flat")
        if min(Z.shape) >= 3 and np.isfinite(Z).all() and levels is not None:
            cs = ax.contour(x, y, Z, levels=levels[1:-1:2], colors="white", linewidths=0.7)
            ax.clabel(cs, fmt="%.2g h", fontsize=6)
        for i in range(len(pressures)):
            for j in range(len(walls)):
                if bad[i, j]:
                    ax.add_patch(Rectangle((xe[j], ye[i]), xe[j + 1] - xe[j], ye[i + 1] - ye[i],
                                           fill=False, hatch="///", edgecolor="crimson", lw=0.0))
                text = "-" if not np.isfinite(Z[i, j]) else f"{Z[i, j]:.2f} h"
                ax.annotate(text, (x[j], y[i]), xytext=(0, 9), textcoords="offset points",
                            ha="center", va="bottom", fontsize=7,
                            color="crimson" if bad[i, j] else "black",
                            bbox={"boxstyle": "round,pad=0.15", "fc": "white", "alpha": 0.75,
                                  "lw": 0})
        if best is not None and (speed is None or str(best.get(SPEED)) == speed):
            ax.plot(x[walls.index(str(best[WALL]))], y[pressures.index(str(best[PRESSURE]))],
                    marker="*", ms=18, mfc="gold", mec="black", ls="none", alpha=0.8,
                    label=f"fastest feasible: {best['drying_end_h']:.2f} h")
            ax.legend(loc="upper center", bbox_to_anchor=(0.5, -0.16), fontsize=8)
        if log_y:
            ax.set_yscale("log")
        ax.set_xlim(xe[0], xe[-1])
        ax.set_ylim(ye[0], ye[-1])
        ax.set_xticks(x)
        ax.set_yticks(y)
        ax.set_yticklabels([f"{v:g}" for v in y])
        ax.set_xlabel(f"wall temperature [{xu}]" if xu else WALL)
        ax.set_ylabel(f"pressure [{yu}]" if yu else PRESSURE)
        ax.set_title((f"{SPEED} = {speed}; " if speed is not None else "")
                     + "hatched: infeasible", fontsize=9)
    if mappable is not None:
        fig.colorbar(mappable, ax=list(axes), label="drying end (every bead dry) [h]")
    if title:
        fig.suptitle(title, fontsize=10)
    return fig


def plot_design(path: str | os.PathLike, table: pd.DataFrame, best: dict | None,
                title: str = "") -> None:
    save_figure(build_design_figure(table, best, title), path)
