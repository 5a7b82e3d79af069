"""Monitoring indicators of the end of primary drying (docs/model.md §4, docs/outputs.md §2).

A process engineer cannot see the last bead lose its ice; she sees bed averages. Four signals
that a plant can measure are tested here as markers of the end of primary drying, and each is
reported with its lag behind the true end (the last bead of the batch losing its ice):

``temperature_rise``
    ``T_mean`` first exceeds ``T_sub + dT`` (``dT`` = threshold, default 1 K) after the plateau.
``heating_rate_rise``
    ``heating_rate_K_per_s`` (``dT_mean/dt``), after the plateau, first exceeds ``f`` (default
    0.1) times its peak during the initial heating.
``drying_rate_fall``
    ``drying_rate_per_s`` (``-dX_mean/dt``) first falls below ``f`` (default 0.5) times its
    maximum, after the maximum.
``wall_heat_flow_fall``
    ``wall_heat_flow_W`` first falls below ``f`` (default 0.5) times its plateau value, after
    the start of the sublimation period.

Definitions that the contract leaves open, fixed here:

* **Start of the plateau** ``t_p``: the first output time at which the bed-mean temperature is
  within ``PLATEAU_BAND_K`` (1 K) of ``T_sub`` (``T_mean >= T_sub - 1 K``) or, if that comes
  earlier (a dispersed bed whose mean creeps up to ``T_sub``), the first time the heating rate
  falls below the ``heating_rate_rise`` fraction of its running peak. The *initial heating* is
  ``t <= t_p``; its peak heating rate is the maximum over those rows.
* **After the plateau** for the heating rate: the rate must first drop below the level (the
  plateau proper) at or after ``t_p``; the indicator is the next upward crossing.
* **Sublimation period**: the rows where ``frac_sublimating`` is at least half its maximum over
  the run. The **plateau wall heat flow** is the median of ``wall_heat_flow_W`` over those rows
  (a median, so that the start-up transient and the tail do not bias it).
* **Crossing times** are interpolated linearly between the two rows that bracket the crossing.
  An indicator that is never reached within the run is ``None`` (JSON ``null``), as is its lag,
  and so is every lag when the primary drying end itself is ``None``.

Rates come from :func:`add_rates`.
"""
from __future__ import annotations

from collections.abc import Mapping
from dataclasses import asdict, is_dataclass

import numpy as np
import pandas as pd

KELVIN_OFFSET = 273.15
PLATEAU_BAND_K = 1.0  # [K] the bed mean "has reached the plateau" within this of T_sub

INDICATOR_NAMES = ("temperature_rise", "heating_rate_rise", "drying_rate_fall", "wall_heat_flow_fall")
DEFAULT_THRESHOLDS = {
    "temperature_rise": 1.0,  # [K] above T_sub
    "heating_rate_rise": 0.1,  # fraction of the initial heating-rate peak
    "drying_rate_fall": 0.5,  # fraction of the maximum drying rate
    "wall_heat_flow_fall": 0.5,  # fraction of the plateau wall heat flow
}
#: SI unit of each indicator's `level` and `threshold` (the JSON's `level_unit`, `threshold_unit`)
LEVEL_UNITS = {"temperature_rise": "K", "heating_rate_rise": "K/s", "drying_rate_fall": "1/s",
               "wall_heat_flow_fall": "W"}
THRESHOLD_UNITS = {"temperature_rise": "K", "heating_rate_rise": "1 (fraction of the peak)",
                   "drying_rate_fall": "1 (fraction of the maximum)",
                   "wall_heat_flow_fall": "1 (fraction of the plateau)"}
# Short human-readable definitions (summary text, plot legends).
DEFINITIONS = {
    "temperature_rise": "T_mean > T_sub + {thr:g} K",
    "heating_rate_rise": "dT_mean/dt > {thr:g} x initial peak",
    "drying_rate_fall": "drying rate < {thr:g} x max",
    "wall_heat_flow_fall": "wall heat flow < {thr:g} x plateau",
}


def add_rates(ts: pd.DataFrame) -> pd.DataFrame:
    """Return a copy of ``ts`` with ``heating_rate_K_per_s`` and ``drying_rate_per_s``.

    ``heating_rate = dT_mean/dt`` [K/s] and ``drying_rate = -dX_mean/dt`` [1/s] (positive while
    drying), by second-order central differences on the non-uniform time grid (the three-point
    formula of ``numpy.gradient`` with coordinates: for ``h1 = t_i - t_{i-1}``,
    ``h2 = t_{i+1} - t_i``, ``f'_i = [h1² f_{i+1} - h2² f_{i-1} + (h2² - h1²) f_i] /
    (h1 h2 (h1 + h2))``, exact for quadratics), and first-order one-sided differences at the
    two ends. With fewer than two rows the rates are NaN.

    Raises
    ------
    ValueError
        If ``time_s`` is not strictly increasing (a repeated output time has no rate).
    """
    out = ts.copy()
    t = np.asarray(ts["time_s"], dtype=float)
    if len(t) >= 2 and not np.all(np.diff(t) > 0.0):
        raise ValueError("time_s must be strictly increasing to form rates")
    T = np.asarray(ts["T_mean_C"], dtype=float)
    X = np.asarray(ts["X_mean"], dtype=float)
    if len(t) < 2:
        heating = np.full(len(t), np.nan)
        drying = np.full(len(t), np.nan)
    else:
        heating = np.gradient(T, t, edge_order=1)
        drying = -np.gradient(X, t, edge_order=1)
    out["heating_rate_K_per_s"] = heating
    out["drying_rate_per_s"] = drying
    return out


def _threshold_values(thresholds) -> dict[str, float]:
    """Accept a dataclass record (``settings.Indicators``), a mapping, or ``None`` (defaults)."""
    if thresholds is None:
        source: Mapping = {}
    elif is_dataclass(thresholds):
        source = asdict(thresholds)
    elif isinstance(thresholds, Mapping):
        source = thresholds
    else:
        source = {k: getattr(thresholds, k) for k in INDICATOR_NAMES if hasattr(thresholds, k)}
    return {k: float(source.get(k, DEFAULT_THRESHOLDS[k])) for k in INDICATOR_NAMES}


def _crossing(t: np.ndarray, y: np.ndarray, level: float, start: int, rising: bool) -> float | None:
    """First time at or after row ``start`` where ``y`` crosses ``level``, interpolated.

    Rising: the first pair ``(i-1, i)`` with ``i-1 >= start``, ``y[i-1] <= level < y[i]``.
    Falling: ``y[i-1] >= level > y[i]``. The time is linear between the two rows.
    """
    s = max(start, 0)
    a, b = y[s:-1], y[s + 1:]
    hit = (a <= level) & (level < b) if rising else (a >= level) & (level > b)
    idx = np.flatnonzero(hit)
    if not idx.size:
        return None
    i = s + int(idx[0])  # the pair (i, i + 1)
    return float(t[i] + (level - y[i]) / (y[i + 1] - y[i]) * (t[i + 1] - t[i]))


def _first_index(mask: np.ndarray, start: int = 0) -> int | None:
    idx = np.flatnonzero(mask[start:])
    return int(idx[0]) + start if idx.size else None


def plateau_start_index(T_mean_K: np.ndarray, heating_rate: np.ndarray, T_sub_K: float,
                        fraction: float) -> int | None:
    """Row at which the temperature plateau starts (see the module docstring), or ``None``.

    The earlier of: the first row with ``T_mean >= T_sub - PLATEAU_BAND_K``; the first row whose
    heating rate is below ``fraction`` times the running peak of the heating rate (a positive
    peak only).
    """
    band = _first_index(T_mean_K >= T_sub_K - PLATEAU_BAND_K)
    peak = np.maximum.accumulate(np.where(np.isfinite(heating_rate), heating_rate, -np.inf))
    by_rate = _first_index((peak > 0.0) & (heating_rate < fraction * peak))
    found = [i for i in (band, by_rate) if i is not None]
    return min(found) if found else None


def _entry(time_s: float | None, primary_end_s: float | None, threshold: float,
           level: float | None) -> dict:
    lag = None if (time_s is None or primary_end_s is None) else float(time_s - primary_end_s)
    return {"time_s": time_s, "lag_s": lag, "threshold": threshold, "level": level}


def indicators(ts: pd.DataFrame, T_sub_K: float, primary_drying_end_s: float | None,
               thresholds=None) -> dict:
    """The four monitoring indicators and their lag behind the primary drying end.

    Parameters
    ----------
    ts
        Time series with the columns of docs/outputs.md §8 (``time_s, T_mean_C, X_mean, frac_sublimating,
        wall_heat_flow_W``; the rates are added by :func:`add_rates` when absent).
    T_sub_K
        Sublimation temperature [K]; one per row of ``ts`` when the pressure changes during
        the run (a recipe's): the temperature rise is then ``T_mean - T_sub(t)`` crossing the
        threshold, and its ``level`` the ``T_sub + threshold`` at that time (at the first row
        when not reached).
    primary_drying_end_s
        The batch's primary drying end [s] (the last bead loses its ice), or ``None``.
    thresholds
        ``settings.Indicators``, a mapping with the keys of ``INDICATOR_NAMES``, or ``None``
        for the defaults.

    Returns
    -------
    dict
        ``{name: {"time_s", "lag_s", "threshold", "level"}}`` for the four names in
        ``INDICATOR_NAMES``; ``lag_s = time_s - primary_drying_end_s``; ``level`` is the
        absolute level crossed in the signal's SI unit (K, K/s, 1/s, W), named by
        ``level_unit`` (``threshold_unit`` likewise). ``None`` where not reached.
    """
    thr = _threshold_values(thresholds)
    if "heating_rate_K_per_s" not in ts or "drying_rate_per_s" not in ts:
        ts = add_rates(ts)
    t = np.asarray(ts["time_s"], dtype=float)
    T = np.asarray(ts["T_mean_C"], dtype=float) + KELVIN_OFFSET
    heating = np.asarray(ts["heating_rate_K_per_s"], dtype=float)
    drying = np.asarray(ts["drying_rate_per_s"], dtype=float)
    wall = np.asarray(ts["wall_heat_flow_W"], dtype=float)
    subl = np.asarray(ts["frac_sublimating"], dtype=float)
    end = None if primary_drying_end_s is None else float(primary_drying_end_s)
    out: dict = {}

    # Temperature rise and heating-rate rise: both need the start of the plateau.
    i_p = plateau_start_index(T, heating, T_sub_K, thr["heating_rate_rise"]) if len(t) >= 2 else None
    if np.ndim(T_sub_K) == 0:
        level_T = T_sub_K + thr["temperature_rise"]
        t_T = None if i_p is None else _crossing(t, T, level_T, i_p, rising=True)
    else:  # T_sub follows a changing pressure
        T_sub_rows = np.asarray(T_sub_K, dtype=float)
        t_T = None if i_p is None else _crossing(t, T - T_sub_rows, thr["temperature_rise"],
                                                 i_p, rising=True)
        level_T = float(np.interp(t[0] if t_T is None else t_T, t, T_sub_rows)
                        + thr["temperature_rise"])
    out["temperature_rise"] = _entry(t_T, end, thr["temperature_rise"], level_T)

    t_h, level_h = None, None
    if i_p is not None:
        peak = float(np.nanmax(heating[: i_p + 1]))
        if peak > 0.0:
            level_h = thr["heating_rate_rise"] * peak
            i_flat = _first_index(heating < level_h, i_p)  # the plateau proper
            if i_flat is not None:
                t_h = _crossing(t, heating, level_h, i_flat, rising=True)
    out["heating_rate_rise"] = _entry(t_h, end, thr["heating_rate_rise"], level_h)

    # Drying-rate fall: below a fraction of the maximum, after the maximum.
    t_d, level_d = None, None
    if len(t) >= 2 and np.any(np.isfinite(drying)):
        i_max = int(np.nanargmax(drying))
        if drying[i_max] > 0.0:
            level_d = thr["drying_rate_fall"] * float(drying[i_max])
            t_d = _crossing(t, drying, level_d, i_max, rising=False)
    out["drying_rate_fall"] = _entry(t_d, end, thr["drying_rate_fall"], level_d)

    # Wall-heat-flow fall: below a fraction of the median over the sublimation period.
    t_w, level_w = None, None
    if len(t) >= 2 and np.nanmax(subl) > 0.0:
        period = subl >= 0.5 * np.nanmax(subl)
        plateau = float(np.median(wall[period]))
        if plateau > 0.0:
            level_w = thr["wall_heat_flow_fall"] * plateau
            t_w = _crossing(t, wall, level_w, _first_index(period), rising=False)
    out["wall_heat_flow_fall"] = _entry(t_w, end, thr["wall_heat_flow_fall"], level_w)
    for name, entry in out.items():
        entry["level_unit"] = LEVEL_UNITS[name]
        entry["threshold_unit"] = THRESHOLD_UNITS[name]
    return out
