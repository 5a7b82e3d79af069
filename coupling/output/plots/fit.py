"""`fit --plot F`: the measurements against the fitted model, one panel per column: the data
(with their error bars where `_sd` was given), the model at the fitted values, its 95 % band
from the parameters' covariance, and the model at the start values for comparison."""
from __future__ import annotations

import os

import numpy as np
from matplotlib.backends.backend_agg import FigureCanvasAgg
from matplotlib.figure import Figure

from coupling.output.figures import save_figure

LABELS = {"T_mean_C": "mean bead temperature [degC]", "X_mean": "mean water content [kg/kg]",
          "drying_rate_per_s": "drying rate [1/s]", "wall_heat_flow_W": "wall heat flow [W]"}


def build_fit_figure(data, result, start_table=None, title: str = "") -> Figure:
    cols = data.columns
    fig = Figure(figsize=(6.0, 2.6 * len(cols) + 0.6), layout="constrained")
    FigureCanvasAgg(fig)
    axes = fig.subplots(len(cols), 1, squeeze=False, sharex=True)[:, 0]
    t_h = data.time_s / 3600.0
    for ax, c in zip(axes, cols):
        y = data.values[c]
        ok = np.isfinite(y)
        if data.sd[c] is not None:
            ax.errorbar(t_h[ok], y[ok], yerr=data.sd[c][ok], fmt=".", ms=3, lw=0.6,
                        color="0.3", label="data (+- sd)")
        else:
            ax.plot(t_h[ok], y[ok], ".", ms=3, color="0.3", label="data")
        model = result.model_at_data[c]
        band = result.band_at_data[c]
        if result.table is not None:
            tt = result.table["time_s"].to_numpy(float) / 3600.0
            keep = tt <= t_h[-1] * 1.0001
            ax.plot(tt[keep], result.table[c].to_numpy(float)[keep], color="C0", lw=1.4, label="fit")
        else:
            ax.plot(t_h, model, color="C0", lw=1.4, label="fit")
        if np.isfinite(band).any():
            ax.fill_between(t_h, model - band, model + band, color="C0", alpha=0.25, lw=0,
                            label="95 % band (parameters)")
        if start_table is not None:
            ts = start_table["time_s"].to_numpy(float) / 3600.0
            keep = ts <= t_h[-1] * 1.0001
            ax.plot(ts[keep], start_table[c].to_numpy(float)[keep], color="C3", lw=0.9, ls="--",
                    label="start values")
        ax.set_ylabel(LABELS.get(c, c))
        ax.grid(alpha=0.3)
        ax.set_title(f"{c}: residual rms {result.residual_rms[c]:.3g}", fontsize=9)
    axes[0].legend(fontsize=7, loc="best")
    axes[-1].set_xlabel("process time [h]")
    if title:
        import textwrap

        fig.suptitle("\n".join(textwrap.wrap(title, 80)), fontsize=10)
    return fig


def plot_fit(path: str | os.PathLike, data, result, start_table=None, title: str = "") -> None:
    save_figure(build_fit_figure(data, result, start_table, title), path)
