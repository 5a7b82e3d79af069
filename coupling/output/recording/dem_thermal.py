"""Thermal additions to a DEM recording (`coupling.output.recording.dem.DemRecording`).

- bead colours by temperature or water content (`--color T|X`): `bead_values` gives the values
  and a fixed colour range (T: from the beads' start to the wall temperature [°C]; X: 0 to the
  starting water content), so colours compare across frames;
- the time series (docs/outputs.md §8) beside the 3D view, on the ``process_time`` timeline, with the
  curves of `coupling.output.recording.estimate` (temperature and water-content bands, rates, wall heat
  flow, stage fractions) and a blueprint that puts the 3D view and the plots side by side.
"""
from __future__ import annotations

import numpy as np
import rerun.blueprint as rrb

from coupling.output.recording.estimate import T_RGB, X_RGB, GREY, _band_series, _constant, _series


def bead_values(coupling, color: str, T_wall_K: float):
    """(values, (lo, hi)) for `DemRecording.log_frame` from the current thermal state."""
    st = coupling.state
    if color == "X":
        return st.X.copy(), (0.0, float(st.X0.max()) if st.n else 1.0)
    lo = float(min(st.T0.min(), T_wall_K)) - 273.15
    hi = float(max(st.T0.max(), T_wall_K)) - 273.15
    return st.T - 273.15, (lo, hi)


def blueprint():
    plots = rrb.Vertical(
        rrb.TimeSeriesView(origin="/timeseries/temperature", name="temperature [°C]"),
        rrb.TimeSeriesView(origin="/timeseries/water_content", name="water content [kg/kg]"),
        rrb.Horizontal(
            rrb.TimeSeriesView(origin="/timeseries/wall_heat_flow", name="wall heat flow [W]"),
            rrb.TimeSeriesView(origin="/timeseries/stage_fraction", name="stage fractions")),
        rrb.Horizontal(
            rrb.TimeSeriesView(origin="/timeseries/heating_rate", name="heating rate [K/s]"),
            rrb.TimeSeriesView(origin="/timeseries/drying_rate", name="drying rate [1/s]")),
    )
    return rrb.Blueprint(rrb.Horizontal(rrb.Spatial3DView(origin="/world", name="drum"), plots,
                                        column_shares=[1, 1]), collapse_panels=True)


def log_thermal_series(recording, ts, *, T_sub_K: float | None = None,
                       limit: float | None = None) -> None:
    """Log the time series `ts` (columns of docs/outputs.md §8, process time) into the recording."""
    rec = recording.rec
    t = ts["time_s"].to_numpy(float)
    col = lambda name: ts[name].to_numpy(float)  # noqa: E731
    _band_series(rec, "timeseries/temperature", t, col("T_mean_C"), col("T_min_C"),
                 col("T_max_C"), col("T_std_K"), T_RGB, "°C")
    if T_sub_K is not None and t.size >= 2:
        _constant(rec, "timeseries/temperature/T_sub", t, T_sub_K - 273.15, "T_sub [°C]")
    _band_series(rec, "timeseries/water_content", t, col("X_mean"), col("X_min"), col("X_max"),
                 col("X_std"), X_RGB, "kg/kg")
    if limit is not None and t.size >= 2:
        _constant(rec, "timeseries/water_content/limit", t, limit, "limit")
    _series(rec, "timeseries/heating_rate", t, np.nan_to_num(col("heating_rate_K_per_s")),
            "dT_mean/dt [K/s]", T_RGB, 1.5)
    _series(rec, "timeseries/drying_rate", t, np.nan_to_num(col("drying_rate_per_s")),
            "-dX_mean/dt [1/s]", X_RGB, 1.5)
    _series(rec, "timeseries/wall_heat_flow", t, col("wall_heat_flow_W"), "wall heat flow [W]",
            GREY, 1.5)
    for stage, rgb in (("heating", (230, 159, 0)), ("sublimating", (86, 180, 233)),
                       ("desorbing", (0, 158, 115))):
        _series(rec, f"timeseries/stage_fraction/{stage}", t, col(f"frac_{stage}"), stage, rgb,
                1.5)
    rec.send_blueprint(blueprint())


def thermal_sink(recording, coupling, color: str, T_wall_K: float, S: float, process_timeline):
    """A `ThermalSnapshotSampler` sink that logs a frame coloured by T [°C] or X."""
    _, value_range = bead_values(coupling, color, T_wall_K)

    def sink(t, x, v, T, X):
        values = (T - 273.15) if color == "T" else X
        recording.log_frame(t, x, v, values=values, value_range=value_range,
                            extra_times={process_timeline: t * S})

    return sink
