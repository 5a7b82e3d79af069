"""The estimate figure: what is drawn where (data, units, markers), and the PNG it writes."""
import os
import struct

import numpy as np
import pandas as pd
import pytest

from coupling.estimate.indicators import KELVIN_OFFSET
from coupling.output.plots.estimate import build_estimate_figure, plot_estimate, time_unit

T_SUB_K = 246.45


def _ts(t_end_s: float, n: int = 200) -> pd.DataFrame:
    t = np.linspace(0.0, t_end_s, n)
    u = t / t_end_s
    T = -40.0 + 60.0 * u**2
    X = 0.33 - 0.27 * u
    return pd.DataFrame({
        "time_s": t, "T_mean_C": T, "T_min_C": T - 3, "T_max_C": T + 3, "T_std_K": 1.0 + u,
        "X_mean": X, "X_min": X - 0.02, "X_max": X + 0.02, "X_std": 0.01 + 0 * u,
        "frac_heating": 1 - u, "frac_sublimating": u, "frac_desorbing": 0 * u,
        "wall_heat_J": t, "wall_heat_flow_W": 1 + 0 * u})


def _inds(t_end_s):
    return {
        "temperature_rise": {"time_s": 0.5 * t_end_s, "lag_s": -0.1 * t_end_s, "threshold": 1.0, "level": 247.45},
        "heating_rate_rise": {"time_s": None, "lag_s": None, "threshold": 0.1, "level": None},
        "drying_rate_fall": {"time_s": 0.7 * t_end_s, "lag_s": 0.1 * t_end_s, "threshold": 0.5, "level": 1e-6},
        "wall_heat_flow_fall": {"time_s": 0.8 * t_end_s, "lag_s": None, "threshold": 0.5, "level": 0.5},
    }


def test_time_units():
    assert time_unit(100.0) == ("s", 1.0)
    assert time_unit(3600.0) == ("min", 60.0)
    assert time_unit(200 * 3600.0) == ("h", 3600.0)


def _vlines(ax):
    """x positions of vertical lines (axvline: constant x over the axes fraction [0, 1])."""
    xs = []
    for line in ax.get_lines():
        x, y = np.asarray(line.get_xdata(), float), np.asarray(line.get_ydata(), float)
        if x.size == 2 and x[0] == x[1] and tuple(y) == (0.0, 1.0):
            xs.append(float(x[0]))
    return sorted(xs)


def test_figure_content_in_hours():
    t_end = 100 * 3600.0
    ts = _ts(t_end)
    fig = build_estimate_figure(ts, _inds(t_end), T_SUB_K, 0.07, "title", primary_drying_end_s=60 * 3600.0,
                                drying_end_s=90 * 3600.0, drying_end_ci_s=[85 * 3600.0, 95 * 3600.0])
    ax_T, ax_X, rate_T, rate_X = fig.axes
    assert ax_X.get_xlabel() == "process time [h]"
    mean_T = [ln for ln in ax_T.get_lines() if ln.get_label() == "bed mean"][0]
    np.testing.assert_allclose(mean_T.get_xdata(), ts.time_s / 3600.0)
    np.testing.assert_allclose(mean_T.get_ydata(), ts.T_mean_C)
    mean_X = [ln for ln in ax_X.get_lines() if ln.get_label() == "bed mean"][0]
    np.testing.assert_allclose(mean_X.get_ydata(), ts.X_mean)
    # horizontal reference lines: T_sub in degC and the limit
    t_sub = [ln for ln in ax_T.get_lines() if ln.get_label().startswith("T_sub")][0]
    assert t_sub.get_ydata()[0] == pytest.approx(T_SUB_K - KELVIN_OFFSET)
    limit = [ln for ln in ax_X.get_lines() if ln.get_label().startswith("limit")][0]
    assert limit.get_ydata()[0] == 0.07
    # heating rate in K/h: d(-40 + 60 u^2)/dt = 120 u / t_end [K/s] -> * 3600
    rate = rate_T.get_lines()[0].get_ydata()
    u = ts.time_s.to_numpy() / t_end
    np.testing.assert_allclose(rate[1:-1], (120 * u / t_end * 3600)[1:-1], rtol=1e-9)
    np.testing.assert_allclose(rate_X.get_lines()[0].get_ydata(), 0.27 / t_end * 3600, rtol=1e-9)
    # markers: primary end, drying end, and the three indicators that were reached
    expected = sorted([60.0, 90.0, 50.0, 70.0, 80.0])
    assert _vlines(ax_T) == pytest.approx(expected) and _vlines(ax_X) == pytest.approx(expected)
    labels = [t.get_text() for t in fig.legends[0].get_texts()]
    assert "primary drying end 60 h" in labels
    assert "drying end 90.0 h (95 % CI 85.0–95.0)" in labels
    assert "T_mean > T_sub + 1 K, lag -10 h" in labels
    assert "wall heat flow < 0.5 x plateau" in labels  # no lag known
    assert not any(lbl.startswith("dT_mean/dt") for lbl in labels)  # not reached: not drawn
    assert len(labels) == 5


def test_a_narrow_interval_is_resolved_in_the_legend():
    t_end = 100 * 3600.0
    fig = build_estimate_figure(_ts(t_end), None, T_SUB_K, 0.07, "t", drying_end_s=299397.0,
                                drying_end_ci_s=[299348.0, 299447.0])
    labels = [t.get_text() for t in fig.legends[0].get_texts()]
    assert labels == ["drying end 83.166 h (95 % CI 83.152–83.180)"]


def test_short_run_in_seconds_and_no_markers():
    fig = build_estimate_figure(_ts(300.0), None, T_SUB_K, 0.07, "short", note="not dry: 3 beads wet")
    assert fig.axes[1].get_xlabel() == "process time [s]"
    assert fig._suptitle.get_text() == "short\nnot dry: 3 beads wet"
    assert _vlines(fig.axes[0]) == []
    assert [t.get_text() for t in fig.legends[0].get_texts()] == ["drying end: not reached within the run"]


def test_png_is_written_atomically(tmp_path):
    t_end = 5 * 3600.0
    path = tmp_path / "estimate.png"
    plot_estimate(path, _ts(t_end).drop(columns=[]), _inds(t_end), T_SUB_K, 0.07, "paper-drum",
                  primary_drying_end_s=3 * 3600.0, dpi=50)
    data = path.read_bytes()
    assert data[:8] == b"\x89PNG\r\n\x1a\n"
    width, height = struct.unpack(">II", data[16:24])
    assert (width, height) == (500, 425)  # 10 x 8.5 in at 50 dpi
    assert os.listdir(tmp_path) == ["estimate.png"]


def test_comparison_figure_overlays_each_run(tmp_path):
    from coupling.output.plots.estimate import build_comparison_figure, plot_comparison
    t_end = 10 * 3600.0
    runs = {"DEM": _ts(t_end, 50), "reduced": _ts(0.8 * t_end, 80)}
    ends = {"DEM": {"drying_end_s": 9 * 3600.0, "primary_drying_end_s": 5 * 3600.0},
            "reduced": {"drying_end_s": 7.2 * 3600.0}}
    fig = build_comparison_figure(runs, T_SUB_K, 0.07, "validate", ends)
    ax_T, ax_X = fig.axes
    assert ax_X.get_xlabel().startswith("process time [h]")
    means = {ln.get_label(): ln for ln in ax_X.get_lines() if ln.get_label().endswith(": mean")}
    assert set(means) == {"DEM: mean", "reduced: mean"}
    np.testing.assert_allclose(means["reduced: mean"].get_xdata(), runs["reduced"].time_s / 3600.0)
    np.testing.assert_allclose(means["DEM: mean"].get_ydata(), runs["DEM"].X_mean)
    assert _vlines(ax_T) == pytest.approx([5.0, 7.2, 9.0])
    path = tmp_path / "validate.png"
    plot_comparison(path, runs, T_SUB_K, 0.07, "validate", ends=ends, dpi=40)
    assert path.read_bytes()[:4] == b"\x89PNG" and os.listdir(tmp_path) == ["validate.png"]
