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

from coupling.output.tables import atomic_output

MARKERS = "osD^vP*Xh<>"
COLORS = ("#0072B2", "#E69F00", "#009E73", "#CC79A7", "#56B4E9", "#D55E00", "#882255",
          "#000000", "#999999")


def build_accuracy_figure(rows: list[dict], title: str = "") -> Figure:
    fig = Figure(figsize=(8.0, 5.5), constrained_layout=True)
    FigureCanvasAgg(fig)
    ax = fig.add_subplot(1, 1, 1)
    errs = [abs(r["drying_end_rel_error"]) for r in rows if r["drying_end_rel_error"]]
    floor = 0.3 * min(errs) if errs else 1e-4
    knobs = list(dict.fromkeys(r["knob"] for r in rows))
    for k, knob in enumerate(knobs):
        rs = [r for r in rows if r["knob"] == knob]
        x = np.array([r["wall_time_s"] for r in rs])
        y = np.array([max(abs(r["drying_end_rel_error"] or 0.0), floor) for r in rs])
        ax.plot(x, 100 * y, marker=MARKERS[k % len(MARKERS)], color=COLORS[k % len(COLORS)],
                lw=1.2, ms=6, label=knob)
        for r, xi, yi in zip(rs, x, y):
            ax.annotate(str(r["setting"]), (xi, 100 * yi), textcoords="offset points",
                        xytext=(4, 3), fontsize=7, color=COLORS[k % len(COLORS)])
    ax.axhline(100 * floor, color="0.6", lw=0.8, ls=":")
    ax.set_xscale("log")
    ax.set_yscale("log")
    ax.text(0.01, 100 * floor, "reference (0 %)", fontsize=7, va="bottom", color="0.4",
            transform=ax.get_yaxis_transform())
    ax.set_xlabel("wall time [s]")
    ax.set_ylabel("|drying end error| against the knob's reference [%]")
    ax.set_title(title or "accuracy against cost", fontsize=10)
    ax.grid(True, which="both", alpha=0.25)
    ax.legend(fontsize=8, loc="best")
    return fig


def plot_accuracy(path: str | os.PathLike, rows: list[dict], title: str = "",
                  dpi: int = 120) -> None:
    fig = build_accuracy_figure(rows, title)
    with atomic_output(path) as tmp:
        fig.savefig(tmp, format="png", dpi=dpi)
