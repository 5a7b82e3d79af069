"""Monitoring indicators on synthetic time series with known crossing times.

The signals are piecewise linear with their kinks on the (non-uniform) output grid, so the
linear interpolation between rows must return the crossing time exactly (to rounding).
"""
import numpy as np
import pandas as pd
import pytest

from coupling.estimate.indicators import (
    INDICATOR_NAMES,
    KELVIN_OFFSET,
    add_rates,
    indicators,
    plateau_start_index,
)
from coupling.scene.settings import Indicators

T_SUB_K = 246.45  # -26.7 degC
T_SUB_C = T_SUB_K - KELVIN_OFFSET
KINKS = [0.0, 500.0, 600.0, 1000.0, 3000.0, 4000.0, 5000.0, 7000.0, 10000.0]


def _grid():
    # Non-uniform: a geometric spacing plus the kinks, so no crossing falls on a row.
    t = np.concatenate([np.geomspace(1.0, 10000.0, 97), KINKS])
    return np.unique(np.round(t, 6))


def _pw(t, knots_t, knots_y):
    return np.interp(t, knots_t, knots_y)


def _series():
    t = _grid()
    # T: heating from -40 degC to T_sub by 1000 s, plateau to 5000 s, then +0.01 K/s.
    T_C = np.where(t <= 5000.0, _pw(t, [0, 1000, 5000], [-40.0, T_SUB_C, T_SUB_C]),
                   T_SUB_C + 0.01 * (t - 5000.0))
    # heating rate as the model would see it: peak 0.0133 K/s at start, 0 on plateau,
    # then a ramp reaching 10 % of the peak (1.33e-3) at t = 6000 s.
    peak = (T_SUB_C + 40.0) / 1000.0
    heating = _pw(t, [0, 1000, 1000.001, 5000, 7000], [peak, peak, 0.0, 0.0, 0.2 * peak])
    # drying rate: a dip before the maximum (must be ignored), max 1e-4 on [1000, 3000],
    # linear fall to 0 at 5000: half the maximum at 4000 s.
    drying = _pw(t, [0, 500, 600, 1000, 3000, 5000, 10000], [0, 0.8e-4, 0.2e-4, 1e-4, 1e-4, 0, 0])
    # wall heat flow: 3 W falling to 1 W at 1000 s, plateau to 3000 s, then linear to 0 at
    # 7000 s: half of the plateau value (1 W) is crossed at 5000 s.
    wall = _pw(t, [0, 1000, 3000, 7000, 10000], [3.0, 1.0, 1.0, 0.0, 0.0])
    subl = _pw(t, [0, 999, 1000, 3000, 5000, 10000], [0, 0, 1.0, 1.0, 0.0, 0.0])
    X = 0.33 - np.cumsum(np.r_[0, np.diff(t)] * drying)
    return pd.DataFrame({
        "time_s": t, "T_mean_C": T_C, "T_min_C": T_C, "T_max_C": T_C, "T_std_K": 0.0 * t,
        "X_mean": X, "X_min": X, "X_max": X, "X_std": 0.0 * t,
        "frac_heating": 1 - subl, "frac_sublimating": subl, "frac_desorbing": 0.0 * t,
        "wall_heat_J": np.cumsum(wall), "wall_heat_flow_W": wall,
        "heating_rate_K_per_s": heating, "drying_rate_per_s": drying,
    })


def test_known_crossings_and_lags():
    ts = _series()
    res = indicators(ts, T_SUB_K, 4500.0, None)
    assert tuple(res) == INDICATOR_NAMES
    assert res["temperature_rise"]["time_s"] == pytest.approx(5100.0, abs=1e-6)
    assert res["temperature_rise"]["lag_s"] == pytest.approx(600.0, abs=1e-6)
    assert res["temperature_rise"]["level"] == pytest.approx(T_SUB_K + 1.0)
    assert res["heating_rate_rise"]["time_s"] == pytest.approx(6000.0, abs=1e-6)
    assert res["drying_rate_fall"]["time_s"] == pytest.approx(4000.0, abs=1e-6)
    assert res["drying_rate_fall"]["level"] == pytest.approx(0.5e-4)
    # Plateau value: median over frac_sublimating >= 0.5, i.e. t in [1000, 4000]; more rows
    # lie on the flat part (1 W) than on the tail, so the median is 1 W and the crossing of
    # 0.5 W is at 5000 s.
    assert res["wall_heat_flow_fall"]["level"] == pytest.approx(0.5)
    assert res["wall_heat_flow_fall"]["time_s"] == pytest.approx(5000.0, abs=1e-6)
    assert res["wall_heat_flow_fall"]["lag_s"] == pytest.approx(500.0, abs=1e-6)
    for name in INDICATOR_NAMES:
        assert res[name]["threshold"] == getattr(Indicators(), name)


def test_wall_plateau_is_a_median_not_a_mean():
    ts = _series()
    on_plateau = (ts.time_s > 1500) & (ts.time_s < 2500)
    ts.loc[on_plateau.idxmax(), "wall_heat_flow_W"] = 200.0  # one glitch row
    res = indicators(ts, T_SUB_K, 4500.0, None)
    assert res["wall_heat_flow_fall"]["time_s"] == pytest.approx(5000.0, abs=1e-6)


def test_thresholds_from_record_and_mapping():
    ts = _series()
    rec = indicators(ts, T_SUB_K, None, Indicators(temperature_rise=2.0, drying_rate_fall=0.25))
    assert rec["temperature_rise"]["time_s"] == pytest.approx(5200.0, abs=1e-6)
    assert rec["drying_rate_fall"]["time_s"] == pytest.approx(4500.0, abs=1e-6)
    assert all(rec[n]["lag_s"] is None for n in INDICATOR_NAMES)  # no primary end: no lag
    mapped = indicators(ts, T_SUB_K, 0.0, {"wall_heat_flow_fall": 0.25})
    assert mapped["wall_heat_flow_fall"]["time_s"] == pytest.approx(6000.0, abs=1e-6)
    assert mapped["temperature_rise"]["threshold"] == 1.0  # default kept


def test_not_reached_is_none():
    ts = _series()
    # The bed never leaves the plateau and keeps drying at its maximum rate.
    ts["T_mean_C"] = np.minimum(ts["T_mean_C"], T_SUB_C)
    ts["heating_rate_K_per_s"] = np.where(ts.time_s <= 1000, ts.heating_rate_K_per_s, 0.0)
    ts["drying_rate_per_s"] = np.where(ts.time_s >= 1000, 1e-4, ts.drying_rate_per_s)
    ts["wall_heat_flow_W"] = np.where(ts.time_s >= 1000, 1.0, ts.wall_heat_flow_W)
    res = indicators(ts, T_SUB_K, 4500.0, None)
    for name in INDICATOR_NAMES:
        assert res[name]["time_s"] is None and res[name]["lag_s"] is None


def test_no_sublimation_and_no_drying():
    ts = _series()
    ts["frac_sublimating"] = 0.0
    ts["drying_rate_per_s"] = 0.0
    res = indicators(ts, T_SUB_K, None, None)
    assert res["wall_heat_flow_fall"]["time_s"] is None
    assert res["wall_heat_flow_fall"]["level"] is None
    assert res["drying_rate_fall"]["time_s"] is None


def test_plateau_start_by_band_or_by_rate():
    rate = np.array([1.0, 0.9, 0.5, 0.05, 0.0, 0.0])
    T_low = np.full(6, T_SUB_K - 5.0)  # never within the band: the rate decides
    assert plateau_start_index(T_low, rate, T_SUB_K, 0.1) == 3
    T_band = np.array([230.0, 240.0, T_SUB_K - 0.5, T_SUB_K, T_SUB_K, T_SUB_K])
    assert plateau_start_index(T_band, rate, T_SUB_K, 0.1) == 2
    assert plateau_start_index(T_low, np.zeros(6), T_SUB_K, 0.1) is None


def test_add_rates_exact_for_quadratics_on_nonuniform_grid():
    t = np.array([0.0, 1.0, 3.0, 3.5, 7.0, 12.0])
    ts = pd.DataFrame({"time_s": t, "T_mean_C": 2.0 * t**2 - t, "X_mean": 0.3 - 0.01 * t**2})
    out = add_rates(ts)
    interior = slice(1, -1)
    np.testing.assert_allclose(out["heating_rate_K_per_s"].to_numpy()[interior],
                               (4.0 * t - 1.0)[interior], rtol=1e-12)
    np.testing.assert_allclose(out["drying_rate_per_s"].to_numpy()[interior],
                               (0.02 * t)[interior], rtol=1e-12)
    # ends: one-sided first differences
    assert out["heating_rate_K_per_s"].iloc[0] == pytest.approx((1.0 - 0.0) / 1.0)
    assert out["drying_rate_per_s"].iloc[-1] == pytest.approx(0.01 * (144 - 49) / 5.0)
    assert "heating_rate_K_per_s" not in ts  # the input is left alone


def test_add_rates_rejects_repeated_times_and_handles_one_row():
    with pytest.raises(ValueError):
        add_rates(pd.DataFrame({"time_s": [0.0, 1.0, 1.0], "T_mean_C": [0, 1, 2], "X_mean": [0, 0, 0]}))
    one = add_rates(pd.DataFrame({"time_s": [0.0], "T_mean_C": [-40.0], "X_mean": [0.33]}))
    assert np.isnan(one["heating_rate_K_per_s"].iloc[0])


def test_rates_computed_when_absent_on_a_smooth_bed():
    # Smooth bed: exponential approach to the plateau, then T_sub + 1e-6 (t - 5000)^2;
    # the crossings are known analytically.
    t = np.linspace(0.0, 10000.0, 2001)
    T_C = np.where(t < 5000, T_SUB_C - 13.3 * np.exp(-t / 300.0), T_SUB_C + 1e-6 * (t - 5000) ** 2)
    ts = _series().iloc[:0].reindex(range(len(t)))
    ts["time_s"], ts["T_mean_C"], ts["X_mean"] = t, T_C, 0.33 - 1e-5 * t
    ts["wall_heat_flow_W"], ts["frac_sublimating"] = 1.0, 0.0
    ts = ts.drop(columns=["heating_rate_K_per_s", "drying_rate_per_s"])
    res = indicators(ts, T_SUB_K, 5000.0, None)
    # T_sub + 1 K reached at 5000 + sqrt(1e6) = 6000 s; quadratic between rows: error < dt^2 term
    assert res["temperature_rise"]["time_s"] == pytest.approx(6000.0, abs=0.01)
    assert res["temperature_rise"]["lag_s"] == pytest.approx(1000.0, abs=0.01)
    # heating rate 2e-6 (t - 5000) (exact for the quadratic) reaches 10 % of the initial peak,
    # which is the first row's one-sided difference 13.3 (1 - exp(-5/300)) / 5 K/s
    peak = 13.3 * (1 - np.exp(-5.0 / 300.0)) / 5.0
    assert res["heating_rate_rise"]["level"] == pytest.approx(0.1 * peak, rel=1e-9)
    assert res["heating_rate_rise"]["time_s"] == pytest.approx(5000 + 0.1 * peak / 2e-6, abs=1e-6)


def test_the_temperature_rise_follows_a_changing_t_sub():
    """A recipe's pressure falls between 3000 and 4000 s and T_sub 5 K with it; the bed follows
    T_sub down. Against T_sub(t) the rise is the constant-pressure series' 5100 s; against the
    T_sub of time 0 it would come 500 s late (5 K more at 0.01 K/s)."""
    ts = _series()
    t = ts["time_s"].to_numpy()
    drop = _pw(t, [0, 3000, 4000, 10000], [0.0, 0.0, 5.0, 5.0])
    ts["T_mean_C"] = ts["T_mean_C"] - drop
    res = indicators(ts, T_SUB_K - drop, 4500.0, None)["temperature_rise"]
    assert res["time_s"] == pytest.approx(5100.0, abs=1e-6)
    assert res["level"] == pytest.approx(T_SUB_K - 5.0 + 1.0, abs=1e-9)
    late = indicators(ts, T_SUB_K, 4500.0, None)["temperature_rise"]
    assert late["time_s"] == pytest.approx(5600.0, abs=1e-6)
    # against the true end at 4500 s
    assert res["lag_s"] == pytest.approx(600.0, abs=1e-6)
