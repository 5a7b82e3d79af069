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


def _hline_label(ax, y):
    """The text written on the horizontal line of ``ax`` at ``y`` (None when there is no such
    line or no text at its height)."""
    ys = [float(ln.get_ydata()[0]) for ln in ax.get_lines()
          if tuple(np.asarray(ln.get_xdata(), float)) == (0.0, 1.0)]
    if not any(v == pytest.approx(y, rel=1e-12) for v in ys):
        return None
    found = [t.get_text() for t in ax.texts if t.xy[1] == pytest.approx(y, rel=1e-12)]
    return found[0] if len(found) == 1 else found or None


def test_figure_content_in_hours():
    t_end = 100 * 3600.0
    ts = _ts(t_end)
    fig = build_estimate_figure(ts, _inds(t_end), T_SUB_K, 0.07, "title", primary_drying_end_s=60 * 3600.0,
                                drying_end_s=90 * 3600.0, drying_end_ci_s=[85 * 3600.0, 95 * 3600.0])
    ax_T, ax_X, ax_W, rate_T, rate_X = fig.axes[:5]
    assert ax_W.get_xlabel() == "process time [h]"
    mean_T = [ln for ln in ax_T.get_lines() if ln.get_label() == "bed mean"][0]
    np.testing.assert_allclose(mean_T.get_xdata(), ts.time_s / 3600.0)
    np.testing.assert_allclose(mean_T.get_ydata(), ts.T_mean_C)
    mean_X = [ln for ln in ax_X.get_lines() if ln.get_label() == "bed mean"][0]
    np.testing.assert_allclose(mean_X.get_ydata(), ts.X_mean)
    # horizontal reference lines, labelled on the line: T_sub in degC, T_sub + 1 K, the limit
    assert _hline_label(ax_T, T_SUB_K - KELVIN_OFFSET) == "T_sub = -26.7 °C"
    assert _hline_label(ax_T, 247.45 - KELVIN_OFFSET) == "T_sub + 1 K"
    assert _hline_label(ax_X, 0.07) == "limit X = 0.07"
    assert _hline_label(rate_X, 1e-6 * 3600) == "0.5 x max drying rate"
    assert _hline_label(ax_W, 0.5) == "0.5 x plateau"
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
    assert fig.axes[2].get_xlabel() == "process time [s]"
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
    assert (width, height) == (500, 550)  # 10 x 11 in at 50 dpi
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
    lo, hi = ax_T.get_xlim()
    assert lo == 0.0 and hi == pytest.approx(10.0 * 1.04)  # the longest run and 4 % margin
    assert _hline_label(ax_X, 0.07) == "limit X = 0.07"
    path = tmp_path / "validate.png"
    plot_comparison(path, runs, T_SUB_K, 0.07, "validate", ends=ends, dpi=40)
    assert path.read_bytes()[:4] == b"\x89PNG" and os.listdir(tmp_path) == ["validate.png"]


# ------------------------------------------------------------------ issue 18 item 5
MAGIC = {".png": b"\x89PNG\r\n\x1a\n", ".pdf": b"%PDF-", ".svg": b"<?xml"}


@pytest.mark.parametrize("suffix", [".png", ".pdf", ".svg", ".PDF"])
def test_the_file_type_follows_the_suffix(tmp_path, suffix):
    t_end = 5 * 3600.0
    path = tmp_path / f"estimate{suffix}"
    plot_estimate(path, _ts(t_end), _inds(t_end), T_SUB_K, 0.07, "t", dpi=40,
                  wall_area_m2=0.004)
    data = path.read_bytes()
    assert data.startswith(MAGIC[suffix.lower()]), data[:20]
    if suffix.lower() == ".svg":
        assert b"<svg" in data[:2000]


def test_an_unknown_figure_suffix_is_refused(tmp_path):
    from coupling.errors import InputError
    from coupling.output.figures import check_figure_path

    for name in ("f.jpg", "f.xlsx", "f"):
        with pytest.raises(InputError, match=r"unknown figure format.*\.png, \.pdf or \.svg"):
            check_figure_path(tmp_path / name, "--plot")
        with pytest.raises(InputError):
            plot_estimate(tmp_path / name, _ts(100.0), None, T_SUB_K, 0.07, "t")
    assert os.listdir(tmp_path) == []


def test_the_drying_end_is_inside_the_frame():
    """A run that stops at its drying end (the default: every bead dry): the drying end and the
    upper end of its interval lie inside the x-range, with a margin to the right border."""
    t_end = 100 * 3600.0
    fig = build_estimate_figure(_ts(t_end), _inds(t_end), T_SUB_K, 0.07, "t",
                                drying_end_s=t_end, drying_end_ci_s=[99 * 3600.0, 101 * 3600.0])
    for ax in fig.axes[:3]:
        lo, hi = ax.get_xlim()
        assert lo == 0.0 and 101.0 < hi and hi - 101.0 >= 0.03 * 101.0


def test_the_wall_heat_flow_panel_in_W_and_W_per_m2():
    t_end = 10 * 3600.0
    ts = _ts(t_end)
    fig = build_estimate_figure(ts, _inds(t_end), T_SUB_K, 0.07, "t", wall_area_m2=0.004)
    ax_W = fig.axes[2]
    assert ax_W.get_ylabel() == "wall heat flow [W]"
    line = [ln for ln in ax_W.get_lines() if ln.get_label().startswith("wall heat flow, one batch")]
    assert len(line) == 1 and "40 cm²" in line[0].get_label()
    np.testing.assert_allclose(line[0].get_ydata(), ts.wall_heat_flow_W)
    flux = [c for c in ax_W.child_axes if c.get_ylabel() == "wall heat flux [W/m²]"]
    assert len(flux) == 1
    # the secondary axis is the heat flow over the area: 1 W on 0.004 m2 -> 250 W/m2
    fig.canvas.draw()  # a secondary axis takes its limits when drawn
    lo, hi = ax_W.get_ylim()
    flo, fhi = flux[0].get_ylim()
    assert (flo, fhi) == pytest.approx((lo / 0.004, hi / 0.004))


def test_the_estimate_title_names_the_batch_not_the_replicate_total(tmp_path):
    """`estimate --plot`: 8 replicates of a 100-bead batch: the title says the batch of 100."""
    import json
    import subprocess
    import sys
    from pathlib import Path

    root = Path(__file__).resolve().parents[4]
    path = tmp_path / "f.svg"
    p = subprocess.run([sys.executable, "-m", "cli", "estimate",
                        str(root / "scenes" / "validate_small.toml"), "--plot", str(path),
                        "--json", "--set", "process.duration=3 h"],
                       capture_output=True, text=True)
    assert p.returncode == 0, p.stderr
    assert json.loads(p.stdout)["beads"] == 800
    text = path.read_text()
    assert "reduced model, batch of 100 beads" in text and "reduced model, 800" not in text
    assert "mean over 8 replicates" in text
    p = subprocess.run([sys.executable, "-m", "cli", "estimate",
                        str(root / "scenes" / "validate_small.toml"), "--plot",
                        str(tmp_path / "f.jpg")], capture_output=True, text=True)
    assert p.returncode == 2 and "unknown figure format" in p.stderr
    assert p.stderr.count("\n") == 1


def test_sweep_axes_are_numeric_and_a_wide_range_is_on_a_log_scale():
    from coupling.output.plots.sweep import build_sweep_figure

    T = ["10 degC", "20 degC", "40 degC"]
    rows = [{"drum.wall_temperature": t, "drum.speed": w, "status": "ok",
             "drying_end_s": 3600.0 * e * f}
            for t, e in zip(T, (100.0, 25.0, 2.5)) for w, f in (("3 rpm", 1.0), ("12 rpm", 0.8))]
    df = pd.DataFrame(rows)
    fig = build_sweep_figure(df, ["drum.wall_temperature", "drum.speed"])
    ax = fig.axes[0]
    # numeric: the cells centred on 10, 20, 40 (not 0, 1, 2), so 10 -> 20 is half of 20 -> 40
    assert [float(t) for t in ax.get_yticks()] == [10.0, 20.0, 40.0]
    assert ax.get_ylabel() == "drum.wall_temperature [degC]"
    assert [float(t) for t in ax.get_xticks()] == [3.0, 12.0]
    mesh = ax.collections[0]
    assert type(mesh.norm).__name__ == "LogNorm"  # 100 h / 2 h: a 50x range
    assert "log scale" in fig.axes[1].get_ylabel()
    # a narrow range stays linear
    narrow = df.assign(**{"drying_end_s": 3600.0 * (100 + np.arange(len(df)))})
    mesh = build_sweep_figure(narrow, ["drum.wall_temperature", "drum.speed"]).axes[0].collections[0]
    assert type(mesh.norm).__name__ == "Normalize"
    # one key: a numeric x axis, log y for the wide range
    one = df[df["drum.speed"] == "3 rpm"]
    ax = build_sweep_figure(one, ["drum.wall_temperature"]).axes[0]
    assert ax.get_yscale() == "log" and ax.get_xlabel() == "drum.wall_temperature [degC]"
    line = ax.get_lines()[0]
    np.testing.assert_allclose(line.get_xdata(), [10.0, 20.0, 40.0])


def test_accuracy_plot_keeps_every_reference_label_apart():
    """References share the floor line: their labels must not start at the same place, and
    the legend sits outside the axes (it hid points)."""
    from coupling.output.plots.accuracy import build_accuracy_figure

    rows = [{"knob": k, "setting": s, "wall_time_s": w, "drying_end_rel_error": e}
            for k, s, w, e in (("a", "ref a", 10.0, 0.0), ("a", "coarse", 5.0, 0.01),
                               ("b", "ref b", 10.5, 0.0), ("b", "coarse", 3.0, 0.02),
                               ("c", "ref c", 11.0, 0.0), ("c", "x", 2.0, 0.005))]
    fig = build_accuracy_figure(rows, "t")
    fig.canvas.draw()
    ax = fig.axes[0]
    refs = [t for t in ax.texts if t.get_text().startswith("ref ")]
    assert len(refs) == 3
    from matplotlib.text import Text

    boxes = [Text.get_window_extent(t) for t in refs]  # the text alone, not its leader line
    for i in range(3):
        for j in range(i + 1, 3):
            assert not boxes[i].overlaps(boxes[j]), (refs[i].get_text(), refs[j].get_text())
    legend = ax.get_legend().get_window_extent()
    assert legend.x0 >= ax.get_window_extent().x1


def test_a_bed_average_has_no_empty_bands_in_the_legend():
    """The penetration model's min = max = mean and sigma = 0: no band entries for it."""
    ts = _ts(3600.0)
    ts["T_min_C"] = ts["T_max_C"] = ts["T_mean_C"]
    ts["T_std_K"] = 0.0
    fig = build_estimate_figure(ts, None, T_SUB_K, 0.07, "t")
    assert fig.axes[0].get_legend_handles_labels()[1] == ["bed mean"]
    assert fig.axes[1].get_legend_handles_labels()[1] == ["min–max bead", "mean ± σ", "bed mean"]


def test_a_changing_pressure_draws_t_sub_row_by_row():
    """A recipe whose pressure changes: T_sub is a curve over the rows, not one line."""
    t_end = 10 * 3600.0
    ts = _ts(t_end)
    T_sub_C = np.linspace(-27.3, -33.0, len(ts))
    fig = build_estimate_figure(ts, None, T_SUB_K, 0.07, "t", T_sub_C=T_sub_C)
    ax_T = fig.axes[0]
    curve = [ln for ln in ax_T.get_lines() if ln.get_label() == "T_sub (recipe's pressure)"]
    assert len(curve) == 1
    np.testing.assert_allclose(curve[0].get_xdata(), ts.time_s / 3600.0)
    np.testing.assert_allclose(curve[0].get_ydata(), T_sub_C)
    assert _hline_label(ax_T, T_SUB_K - KELVIN_OFFSET) is None
