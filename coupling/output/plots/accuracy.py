"""`accuracy --plot F.png`: the error/cost Pareto plot of the accuracy study.

Wall time (log) against the absolute relative error of the drying end, one series per knob, its
settings joined from the cheapest to the finest and labelled. A knob's reference has zero error
by construction; on the log error axis it sits on a floor line marked "reference" (so it stays
visible). Drawn with matplotlib's object API on an Agg canvas and written atomically.
"""
from __future__ import annotations

import os

import numpy as np
from matplotlib.backends.backend_agg import FigureCanvasAgg
from matplotlib.figure import Figure

from coupling.output.figures import save_figure

MARKERS = "osD^vP*Xh<>"
COLORS = ("#0072B2", "#E69F00", "#009E73", "#CC79A7", "#56B4E9", "#D55E00", "#882255",
          "#000000", "#999999")


def build_accuracy_figure(rows: list[dict], title: str = "") -> Figure:
    fig = Figure(figsize=(10.0, 6.0), constrained_layout=True)
    FigureCanvasAgg(fig)
    ax = fig.add_subplot(1, 1, 1)
    errs = [abs(r["drying_end_rel_error"]) for r in rows if r["drying_end_rel_error"]]
    floor = 0.3 * min(errs) if errs else 1e-4
    knobs = list(dict.fromkeys(r["knob"] for r in rows))
    on_floor = []
    x_max = max(r["wall_time_s"] for r in rows)
    for k, knob in enumerate(knobs):
        rs = [r for r in rows if r["knob"] == knob]
        x = np.array([r["wall_time_s"] for r in rs])
        y = np.array([max(abs(r["drying_end_rel_error"] or 0.0), floor) for r in rs])
        ax.plot(x, 100 * y, marker=MARKERS[k % len(MARKERS)], color=COLORS[k % len(COLORS)],
                lw=1.2, ms=6, label=knob)
        for r, xi, yi in zip(rs, x, y):
            if yi > floor:  # labels of the right-most points go left: the legend is there
                right = xi > 0.3 * x_max
                ax.annotate(str(r["setting"]), (xi, 100 * yi), textcoords="offset points",
                            xytext=(-4 if right else 4, 3), ha="right" if right else "left",
                            fontsize=7, color=COLORS[k % len(COLORS)])
            else:
                on_floor.append((xi, str(r["setting"]), COLORS[k % len(COLORS)]))
    # the references share the floor line: their labels stand upright above it, spread apart
    # where their wall times nearly coincide, so that none hides another
    last_x, lift = None, 0
    for xi, text, color in sorted(on_floor):
        lift = lift + 1 if last_x is not None and xi < 1.6 * last_x else 0
        ax.annotate(text, (xi, 100 * floor), textcoords="offset points",
                    xytext=(3 + 9 * lift, 6), fontsize=7, color=color, rotation=90,
                    ha="left", va="bottom", arrowprops=None if not lift else dict(
                        arrowstyle="-", color=color, lw=0.5, shrinkA=0, shrinkB=2))
        last_x = xi
    ax.axhline(100 * floor, color="0.6", lw=0.8, ls=":")
    ax.set_xscale("log")
    ax.set_yscale("log")
    ax.text(0.01, 100 * floor, "reference (0 %)", fontsize=7, va="bottom", color="0.4",
            transform=ax.get_yaxis_transform())
    ax.set_xlabel("wall time [s]")
    ax.set_ylabel("|drying end error| against the knob's reference [%]")
    ax.set_title(title or "accuracy against cost", fontsize=10)
    ax.grid(True, which="both", alpha=0.25)
    # beside the axes: inside, the legend hid points and labels
    ax.legend(fontsize=8, loc="upper left", bbox_to_anchor=(1.01, 1.0), borderaxespad=0.0)
    return fig


def plot_accuracy(path: str | os.PathLike, rows: list[dict], title: str = "",
                  dpi: int = 120) -> None:
    fig = build_accuracy_figure(rows, title)
    save_figure(fig, path, dpi)
