"""Rerun recording of an estimate (docs/outputs.md §10).

Entities, all on the ``process_time`` timeline (seconds of process time):

``timeseries/temperature/{mean, min, max, mean_minus_sigma, mean_plus_sigma}``
    bed temperature [°C] (min/max: coldest/hottest bead, averaged over batches), and the static
    reference line ``timeseries/temperature/T_sub`` when ``T_sub_K`` is given;
``timeseries/water_content/{mean, min, max, mean_minus_sigma, mean_plus_sigma}``
    water content [kg/kg dry], and ``timeseries/water_content/limit``;
``timeseries/heating_rate`` [K/s], ``timeseries/drying_rate`` [1/s],
``timeseries/wall_heat_flow`` [W per batch],
``timeseries/stage_fraction/{heating, sublimating, desorbing}``;
``histogram/water_content``
    a ``BarChart`` per histogram time: bead counts per water-content bin over all simulated
    beads (the bin centres and widths are logged with the first row and hold for the rest);
``events``
    a ``TextLog`` line at the primary drying end, the drying end and each indicator reached;
``bed/{beads, drum, about}``
    with ``bed``: the 3-D bed view, beads coloured by water content (illustrative positions,
    `coupling.output.recording.bed_view` says what is shown).

A default blueprint arranges them in plots. Scalars go in with ``send_columns`` (one chunk per
curve); rerun 0.41 has no batched tensors, so the histogram is one ``log`` per time (~0.7 ms).
"""
from __future__ import annotations

import os
from pathlib import Path

import numpy as np
import pandas as pd
import rerun as rr
import rerun.blueprint as rrb

from coupling.estimate.indicators import DEFINITIONS, INDICATOR_NAMES, add_rates
from coupling.output.recording import PROCESS_TIME, close_stream, new_stream
from coupling.output.tables import atomic_output

BANDS = {  # curve -> (shade of the colour: 1 full, towards 0 white; line width)
    "mean": (1.0, 2.5),
    "min": (0.45, 1.0),
    "max": (0.45, 1.0),
    "mean_minus_sigma": (0.7, 1.0),
    "mean_plus_sigma": (0.7, 1.0),
}
T_RGB, X_RGB, GREY = (178, 24, 43), (33, 102, 172), (90, 90, 90)


def water_content_histograms(X: np.ndarray, edges: np.ndarray) -> np.ndarray:
    """Counts per bin for each row of ``X`` (``(n_times, n_beads)`` -> ``(n_times, n_bins)``).

    Bins are ``[e_k, e_{k+1})``, the last one closed; values outside the edges are counted in
    the first or last bin, so each row sums to ``n_beads``.
    """
    X = np.atleast_2d(np.asarray(X, dtype=float))
    edges = np.asarray(edges, dtype=float)
    n_bins = edges.size - 1
    k = np.clip(np.searchsorted(edges, X, side="right") - 1, 0, n_bins - 1)
    rows = np.repeat(np.arange(X.shape[0]), X.shape[1])
    return np.bincount(rows * n_bins + k.ravel(), minlength=X.shape[0] * n_bins).reshape(X.shape[0], n_bins)


def _shade(rgb, f):
    """Blend ``rgb`` towards white: ``f = 1`` the colour itself, ``f -> 0`` white."""
    return [int(round(255 - f * (255 - c))) for c in rgb]


def _series(rec, path, t, values, name, rgb, width):
    rec.log(path, rr.SeriesLines(colors=[rgb], names=[name], widths=[width]), static=True)
    rec.send_columns(path, indexes=[rr.TimeColumn(PROCESS_TIME, duration=t)],
                     columns=rr.Scalars.columns(scalars=np.asarray(values, dtype=float)))


def _band_series(rec, root, t, mean, lo, hi, std, rgb, unit):
    curves = {"mean": mean, "min": lo, "max": hi, "mean_minus_sigma": mean - std,
              "mean_plus_sigma": mean + std}
    for key, values in curves.items():
        f, width = BANDS[key]
        _series(rec, f"{root}/{key}", t, values, f"{key.replace('_', ' ')} [{unit}]", _shade(rgb, f), width)


def _constant(rec, path, t, value, name):
    _series(rec, path, t[[0, -1]], [value, value], name, (0, 0, 0), 1.0)


def _log_histogram(rec, times, counts, edges):
    centres = 0.5 * (edges[1:] + edges[:-1])
    widths = np.diff(edges)
    for i, t in enumerate(times):
        rec.set_time(PROCESS_TIME, duration=float(t))
        values = np.asarray(counts[i], dtype=np.float64)
        if i == 0:
            rec.log("histogram/water_content", rr.BarChart(values, abscissa=centres, widths=widths,
                                                           color=list(X_RGB)))
        else:
            rec.log("histogram/water_content", rr.BarChart.from_fields(values=values))


def _log_events(rec, indicators, primary_drying_end_s, drying_end_s):
    events = []
    if primary_drying_end_s is not None:
        events.append((primary_drying_end_s, "primary drying end: the last bead lost its ice", "INFO"))
    if drying_end_s is not None:
        events.append((drying_end_s, "drying end: every bead of the batch at or below the limit", "INFO"))
    for name in INDICATOR_NAMES:
        entry = (indicators or {}).get(name) or {}
        if entry.get("time_s") is not None:
            lag = "" if entry.get("lag_s") is None else f" (lag {entry['lag_s']:+.0f} s)"
            text = DEFINITIONS[name].format(thr=entry.get("threshold", float("nan")))
            events.append((entry["time_s"], f"indicator {name}: {text}{lag}", "DEBUG"))
    for t, text, level in sorted(events):
        rec.set_time(PROCESS_TIME, duration=float(t))
        rec.log("events", rr.TextLog(text, level=level))
    return len(events)


def _blueprint(with_histogram: bool, with_bed: bool = False):
    plots = [
        rrb.TimeSeriesView(origin="/timeseries/temperature", name="temperature [°C]"),
        rrb.TimeSeriesView(origin="/timeseries/water_content", name="water content [kg/kg]"),
        rrb.Horizontal(
            rrb.TimeSeriesView(origin="/timeseries/heating_rate", name="heating rate [K/s]"),
            rrb.TimeSeriesView(origin="/timeseries/drying_rate", name="drying rate [1/s]"),
        ),
        rrb.Horizontal(
            rrb.TimeSeriesView(origin="/timeseries/wall_heat_flow", name="wall heat flow [W]"),
            rrb.TimeSeriesView(origin="/timeseries/stage_fraction", name="stage fractions"),
        ),
    ]
    side = [rrb.TextLogView(origin="/events", name="events")]
    if with_histogram:
        side.insert(0, rrb.BarChartView(origin="/histogram/water_content", name="bead water content"))
    if with_bed:
        side.insert(0, rrb.Spatial3DView(origin="/bed", name="bed, coloured by water content "
                                         "(illustrative positions: see bed/about)"))
    return rrb.Blueprint(rrb.Horizontal(rrb.Vertical(*plots), rrb.Vertical(*side), column_shares=[3, 2]),
                         collapse_panels=True)


def record_estimate(path: str | os.PathLike, ts: pd.DataFrame, X_hist_counts: np.ndarray | None = None,
                    X_bin_edges: np.ndarray | None = None, *, hist_times_s: np.ndarray | None = None,
                    T_sub_K: float | None = None, limit: float | None = None,
                    indicators: dict | None = None, primary_drying_end_s: float | None = None,
                    drying_end_s: float | None = None, recording_id: str | None = None,
                    bed: dict | None = None) -> Path:
    """Write the estimate's rerun recording to ``path`` (atomically) and return the path.

    Parameters
    ----------
    ts
        Time series with the columns of docs/outputs.md §8 (rates added when absent).
    X_hist_counts, X_bin_edges
        Bead counts per water-content bin, ``(n_times, n_bins)``, and the ``n_bins + 1`` edges
        (see :func:`water_content_histograms`); ``None`` for no histogram.
    hist_times_s
        Process times of the histogram rows [s]; default ``ts.time_s`` (then ``n_times`` must
        equal its length).
    T_sub_K, limit
        Reference lines (sublimation temperature [K], water-content limit), drawn when given.
    indicators, primary_drying_end_s, drying_end_s
        Marker times for the ``events`` log.
    bed
        ``{"n", "r", "R", "L", "X0"}`` (batch size, bead and drum radius, drum length [m],
        initial water content) for the 3-D bed view coloured by the histograms
        (`coupling.output.recording.bed_view`); needs the histogram.
    """
    if "heating_rate_K_per_s" not in ts or "drying_rate_per_s" not in ts:
        ts = add_rates(ts)
    t = ts["time_s"].to_numpy(float)
    counts = None
    if X_hist_counts is not None:
        counts = np.asarray(X_hist_counts)
        edges = np.asarray(X_bin_edges, dtype=float)
        times = t if hist_times_s is None else np.asarray(hist_times_s, dtype=float)
        if counts.ndim != 2 or counts.shape != (times.size, edges.size - 1):
            raise ValueError(f"histogram counts of shape {counts.shape} do not match "
                             f"{times.size} times and {edges.size - 1} bins")
    rec = new_stream(recording_id)
    with atomic_output(path) as tmp:
        try:
            rec.save(tmp, default_blueprint=_blueprint(counts is not None,
                                                       bed is not None and counts is not None))
            col = lambda name: ts[name].to_numpy(float)  # noqa: E731
            _band_series(rec, "timeseries/temperature", t, col("T_mean_C"), col("T_min_C"),
                         col("T_max_C"), col("T_std_K"), T_RGB, "°C")
            if T_sub_K is not None:
                _constant(rec, "timeseries/temperature/T_sub", t, T_sub_K - 273.15, "T_sub [°C]")
            _band_series(rec, "timeseries/water_content", t, col("X_mean"), col("X_min"),
                         col("X_max"), col("X_std"), X_RGB, "kg/kg")
            if limit is not None:
                _constant(rec, "timeseries/water_content/limit", t, limit, "limit")
            _series(rec, "timeseries/heating_rate", t, col("heating_rate_K_per_s"), "dT_mean/dt [K/s]", T_RGB, 1.5)
            _series(rec, "timeseries/drying_rate", t, col("drying_rate_per_s"), "-dX_mean/dt [1/s]", X_RGB, 1.5)
            _series(rec, "timeseries/wall_heat_flow", t, col("wall_heat_flow_W"), "wall heat flow [W]", GREY, 1.5)
            for stage, rgb in (("heating", (230, 159, 0)), ("sublimating", (86, 180, 233)),
                               ("desorbing", (0, 158, 115))):
                _series(rec, f"timeseries/stage_fraction/{stage}", t, col(f"frac_{stage}"), stage, rgb, 1.5)
            if counts is not None:
                _log_histogram(rec, times, counts, edges)
                if bed is not None:
                    from coupling.output.recording.bed_view import log_bed

                    log_bed(rec, times, counts, edges, **bed)
            _log_events(rec, indicators, primary_drying_end_s, drying_end_s)
        finally:
            close_stream(rec)
    return Path(path)
