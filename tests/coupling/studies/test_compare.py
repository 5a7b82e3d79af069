"""Curve differences and relative errors between a reference run and a candidate."""
import numpy as np
import pandas as pd
import pytest

from coupling.studies.compare import curve_differences, relative_error, relative_standard_error


def _ts(t, dX=0.0, dT=0.0):
    X = 0.33 - 0.002 * t + dX
    return pd.DataFrame({"time_s": t, "T_mean_C": -40 + 0.5 * t + dT, "X_mean": X,
                         "X_min": X - 0.01, "X_max": X + 0.01})


def test_differences_on_the_common_span():
    ref = _ts(np.linspace(0.0, 100.0, 51))
    t_can = np.array([0.0, 7.0, 33.0, 61.0, 80.0])  # ends earlier, coarser, non-uniform
    can = _ts(t_can, dX=2e-5 * t_can, dT=0.25)  # linear in t: interpolation is exact
    d = curve_differences(ref, can)
    assert d["compared_span_s"] == [0.0, 80.0]
    assert d["max_abs_dX_mean"] == pytest.approx(2e-5 * 80.0, rel=1e-9)
    assert d["max_abs_dX_min"] == pytest.approx(2e-5 * 80.0, rel=1e-9)
    assert d["max_abs_dX_max"] == pytest.approx(2e-5 * 80.0, rel=1e-9)
    assert d["max_abs_dT_mean_K"] == pytest.approx(0.25, rel=1e-9)
    assert curve_differences(ref, ref)["max_abs_dX_mean"] == 0.0


def test_disjoint_runs_give_none():
    d = curve_differences(_ts(np.array([0.0, 1.0])), _ts(np.array([5.0, 6.0])))
    assert d["max_abs_dX_mean"] is None and d["compared_span_s"] is None


def test_relative_errors():
    assert relative_error(110.0, 100.0) == pytest.approx(0.1)
    assert relative_error(None, 100.0) is None and relative_error(1.0, 0.0) is None
    assert relative_standard_error({"estimate_s": 200.0, "sem_s": 5.0}) == pytest.approx(0.025)
    assert relative_standard_error({"estimate_s": 200.0, "sem_s": None}) is None
