"""`validate --scaling S1,S2,... --plot F`: the drying ends against the thermal time scaling S.

Two panels (drying end, primary drying end) on a log S axis: the DEM's seed mean with 2 SE
bars, each reduced mode at each S, the DEM's fitted limits S -> 1 (in S and in sqrt S: lines
over the fitted range, extended to S = 1, with their 2 SE bars at S = 1), the DEM carried to
S = 1 by the replay and the replay at S = 1 (open markers) and the S = 1 estimate that users get
(star).
"""
from __future__ import annotations

import os
from pathlib import Path

import numpy as np
from matplotlib.backends.backend_agg import FigureCanvasAgg
from matplotlib.figure import Figure

from coupling.output.tables import atomic_output

MODE_STYLE = {"auto": ("#009E73", "s"), "replay": ("#0072B2", "o"), "renewal": ("#E69F00", "D")}
FORMATS = {".png": "png", ".pdf": "pdf", ".svg": "svg"}


def build_ladder_figure(out: dict, title: str = "") -> Figure:
    fig = Figure(figsize=(10.0, 4.5), constrained_layout=True)
    FigureCanvasAgg(fig)
    panels = (("drying_end_s", "drying_end_dem_rel_se", "every bead dry"),
              ("primary_drying_end_s", "primary_drying_end_dem_rel_se", "primary drying end"))
    rows = out["ladder"]
    for k, (key, rse_key, label) in enumerate(panels):
        ax = fig.add_subplot(1, 2, k + 1)
        dem = {}
        for r in rows:
            dem.setdefault(r["thermal_time_scaling"], (r[key]["dem"], r[rse_key]))
        S = np.array(sorted(dem))
        y = np.array([dem[s][0] if dem[s][0] is not None else np.nan for s in S]) / 3600
        se = np.array([(dem[s][1] or 0.0) for s in S]) * y
        ax.errorbar(S, y, yerr=2 * se, fmt="k^", ms=7, capsize=3, label="thermal DEM (±2 SE)")
        for mode in dict.fromkeys(r["reduced_mode"] for r in rows):
            rs = sorted((r for r in rows if r["reduced_mode"] == mode),
                        key=lambda r: r["thermal_time_scaling"])
            color, marker = MODE_STYLE.get(mode, ("0.4", "x"))
            ax.plot([r["thermal_time_scaling"] for r in rs],
                    [(r[key]["reduced"] or np.nan) / 3600 for r in rs], marker=marker, ls="-",
                    lw=1.0, color=color, ms=6, label=f"reduced, {mode}")
        for fit_key, ls, shape in (("dem_limit", "--", "S"), ("dem_limit_sqrt", ":", "sqrt S")):
            fit = (out.get(fit_key) or {}).get(key)
            if fit is None:
                continue
            xs = np.geomspace(1.0, max(fit["points_S"]), 50)
            ax.plot(xs, (fit["a_s"] + fit["b_s"] * xs ** fit.get("power", 1.0)) / 3600,
                    color="k", lw=0.8, ls=ls,
                    label=f"DEM fit in {shape} of S = "
                          f"{', '.join(f'{v:g}' for v in fit['points_S'])}, to S = 1")
            ax.errorbar([1.0], [fit["at_S1_s"] / 3600],
                        yerr=[2 * (fit["at_S1_se_s"] or 0) / 3600], fmt="none", ecolor="k",
                        capsize=4)
        carried = (out.get("dem_limit_carried") or {}).get(key)
        if carried is not None:
            ax.errorbar([1.0], [carried["at_S1_s"] / 3600],
                        yerr=[2 * (carried["at_S1_se_s"] or 0) / 3600], fmt="kv", ms=7,
                        capsize=3, mfc="none",
                        label=f"DEM at S = {carried['from_S']:g} carried to S = 1 by the replay")
        rep1 = (out.get("replay_S1") or {}).get(key)
        if rep1 is not None:
            color, marker = MODE_STYLE["replay"]
            ax.plot([1.0], [rep1 / 3600], marker=marker, color=color, ms=6, ls="none",
                    mfc="none", label="reduced, replay at S = 1")
        est = (out.get("estimate_S1") or {}).get(key)
        if est is not None:
            ax.plot([1.0], [est / 3600], marker="*", color="#D55E00", ms=13, ls="none",
                    label="estimate at S = 1")
        ax.set_xscale("log")
        ax.set_xlabel("thermal time scaling S")
        ax.set_ylabel(f"{label} [h of process time]")
        ax.grid(True, which="both", alpha=0.25)
        if k == 0:
            ax.legend(fontsize=8, loc="best")
    fig.suptitle(title or "validation ladder", fontsize=10)
    return fig


def plot_ladder(path: str | os.PathLike, out: dict, title: str = "", dpi: int = 120) -> None:
    fmt = FORMATS.get(Path(path).suffix.lower(), "png")
    fig = build_ladder_figure(out, title)
    with atomic_output(path) as tmp:
        fig.savefig(tmp, format=fmt, dpi=dpi)
