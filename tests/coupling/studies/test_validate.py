"""Validation machinery: the choice of S from the budget, seed averaging, the acceptance rule."""
import math

import numpy as np
import pandas as pd
import pytest

from coupling.commands.validate import TOLERANCES, verdict
from coupling.estimate.reduced_run import TS_COLUMNS
from coupling.studies.validate import DRY_MARGIN, BUDGET_SHARE_DEM, choose_scaling, mean_curves


def test_choose_scaling_fits_the_budget_exactly():
    kw = dict(budget_s=1800.0, spent_s=100.0, seed_rounds=3, n_beads=500, dt=2e-5, rate=2e6,
              warmup_s=20.0, drying_end_s=3.6e5)
    S = choose_scaling(**kw)
    per_step = 500 / 2e6
    wall = 3 * (20.0 + DRY_MARGIN * 3.6e5 / S) / 2e-5 * per_step
    assert wall == pytest.approx(BUDGET_SHARE_DEM * (1800.0 - 100.0), rel=1e-12)
    # a budget smaller than the warm-ups cannot be met; a generous one needs no scaling
    assert choose_scaling(**{**kw, "budget_s": 150.0}) == math.inf
    assert choose_scaling(**{**kw, "budget_s": 1e12}) == 1.0
    # 3 seeds side by side on 2 cores take two seeds' run times: S falls by 2/3
    assert choose_scaling(**{**kw, "seed_rounds": 2, "budget_s": 1e4}) == pytest.approx(
        (2 / 3) * choose_scaling(**{**kw, "budget_s": 1e4}) * (
            (BUDGET_SHARE_DEM * 9900 - 3 * 20 / 2e-5 * 500 / 2e6)
            / (BUDGET_SHARE_DEM * 9900 - 2 * 20 / 2e-5 * 500 / 2e6)), rel=1e-12)


@pytest.mark.parametrize("cores, seeds, rounds", [(1, 3, 3), (2, 3, 2), (2, 4, 2), (2, 1, 1),
                                                  (4, 3, 1), (3, 7, 3)])
def test_seeds_side_by_side_take_ceil_seeds_over_cores_run_times(monkeypatch, cores, seeds,
                                                                 rounds):
    from coupling.studies import seed_pool

    monkeypatch.setattr(seed_pool, "cores", lambda: cores)
    assert seed_pool.rounds(seeds) == rounds


def test_mean_curves_average_seeds_on_their_common_rows():
    a = pd.DataFrame(np.ones((5, len(TS_COLUMNS))), columns=list(TS_COLUMNS))
    b = pd.DataFrame(3 * np.ones((4, len(TS_COLUMNS))), columns=list(TS_COLUMNS))
    m = mean_curves([a, b])
    assert len(m) == 4 and np.all(m.to_numpy() == 2.0)


def result(err=0.01, rse=0.01, dX=0.005, dT=1.0, env=0.01, S=1e4):
    return {"thermal_time_scaling": S, "drying_end_rel_error": err, "drying_end_dem_rel_se": rse,
            "primary_drying_end_rel_error": err, "primary_drying_end_dem_rel_se": rse,
            "max_abs_dX_mean": dX, "max_abs_dT_mean_K": dT, "max_abs_dX_min": env,
            "max_abs_dX_max": env}


def test_acceptance_rule_of_issue_5():
    assert all(verdict(result()).values())
    assert verdict(result(err=0.06))["drying_end"] is False
    # a batch end is an extreme value: twice the DEM's relative standard error when larger
    assert verdict(result(err=0.06, rse=0.04))["drying_end"] is True
    assert verdict(result(dX=0.011))["X_mean"] is False
    assert verdict(result(dT=2.1))["T_mean"] is False
    assert verdict(result(env=TOLERANCES["envelope_dX"] + 1e-3))["X_envelopes"] is False
    assert verdict(result(err=None))["drying_end"] is None


def test_acceptance_at_low_S_holds_the_drying_ends_to_3_percent():
    assert verdict(result(err=0.04, S=1e4))["drying_end"] is True
    assert verdict(result(err=0.04, S=100.0))["drying_end"] is False
    assert verdict(result(err=0.029, S=10.0))["primary_drying_end"] is True
    assert verdict(result(err=0.04, rse=0.025, S=30.0))["drying_end"] is True  # 2 SE = 5 %
