"""The batch end as an extreme value: the two routes of docs/model.md §6 against closed forms."""
import itertools
import math

import numpy as np
import pandas as pd
import pytest
from scipy import integrate, stats

from coupling.estimate.batch import (
    METHOD_EXPECTED_MAX,
    METHOD_MAX,
    batch_end,
    drying_time_quantiles,
    expected_maximum,
    mean_confidence_interval,
)


def _beads(times: np.ndarray) -> pd.DataFrame:
    """times: (R, M) per-bead times -> the per-bead table."""
    R, M = times.shape
    return pd.DataFrame({"replicate": np.repeat(np.arange(R), M), "bead": np.tile(np.arange(M), R),
                         "drying_time_s": times.ravel()})


def test_expected_maximum_is_exact_on_a_discrete_distribution():
    t = np.array([4.0, 1.0, 3.0, 3.0, 7.0])  # ties and unsorted on purpose
    for n in (1, 2, 3):
        brute = np.mean([max(c) for c in itertools.product(t, repeat=n)])
        assert expected_maximum(t, n) == pytest.approx(brute, rel=1e-14)
    # by hand: {1,2,3,4}, n = 2: (1*1 + 2*3 + 3*5 + 4*7)/16
    assert expected_maximum(np.array([1.0, 2.0, 3.0, 4.0]), 2) == pytest.approx(50.0 / 16.0)
    assert math.isnan(expected_maximum(np.array([1.0, np.nan]), 2))


def test_t_interval_matches_the_table_value():
    mean, sem, (lo, hi) = mean_confidence_interval(np.array([1.0, 2.0, 3.0]))
    # t_{0.975, 2} = 4.303 (standard tables); s = 1
    assert mean == 2.0 and sem == pytest.approx(1 / math.sqrt(3))
    assert hi - mean == pytest.approx(4.3027 / math.sqrt(3), rel=1e-4)
    assert mean - lo == pytest.approx(hi - mean)
    assert mean_confidence_interval(np.array([5.0]))[1:] == (None, None)


@pytest.mark.parametrize("dist", ["exponential", "lognormal"])
def test_the_two_routes_agree_with_the_closed_form(dist):
    N, lam = 20, 1.0 / 3600.0
    rng = np.random.default_rng(7)
    if dist == "exponential":
        draw = lambda size: rng.exponential(1.0 / lam, size)  # noqa: E731
        exact = sum(1.0 / k for k in range(1, N + 1)) / lam  # H_N / lambda
    else:
        mu, sig = math.log(3600.0), 0.5
        draw = lambda size: rng.lognormal(mu, sig, size)  # noqa: E731
        F = stats.lognorm(s=sig, scale=math.exp(mu)).cdf
        # E[max] = int_0^inf (1 - F(t)^N) dt for a positive variable
        exact = integrate.quad(lambda t: 1.0 - F(t) ** N, 0.0, np.inf, limit=200)[0]
    a = batch_end(_beads(draw((400, N))), N)  # route A: 400 simulated batches
    b = batch_end(_beads(draw((8, 20000))), N)  # route B: 8 big ensembles
    assert a["method"] == METHOD_MAX and b["method"] == METHOD_EXPECTED_MAX
    for r in (a, b):
        lo, hi = r["ci_s"]
        assert lo < exact < hi
        assert (hi - lo) < 0.15 * exact  # the intervals are informative, not just wide
    # and with each other: the difference within the combined half-widths
    half = math.hypot(a["ci_s"][1] - a["estimate_s"], b["ci_s"][1] - b["estimate_s"])
    assert abs(a["estimate_s"] - b["estimate_s"]) < half


def test_max_route_per_replicate():
    times = np.array([[1.0, 5.0, 2.0], [4.0, 3.0, 6.0]])
    r = batch_end(_beads(times), 3)
    assert r["per_replicate_s"] == [5.0, 6.0]
    assert r["estimate_s"] == 5.5
    half = 12.7062 * 0.5 / 1.0  # t_{0.975, 1} * s / sqrt(2), s = 0.7071
    assert r["ci_s"][1] - 5.5 == pytest.approx(half, rel=1e-4)
    assert r["wet_beads"] == 0 and r["note"] is None


def test_wet_beads_leave_the_end_unreached():
    times = np.array([[1.0, np.nan, 2.0], [4.0, 3.0, 6.0], [np.nan, np.nan, 1.0]])
    r = batch_end(_beads(times), 3, "drying_time_s")
    assert r["estimate_s"] is None and r["ci_s"] is None
    assert r["per_replicate_s"] == [None, 6.0, None]
    assert r["wet_beads"] == 3 and r["wet_replicates"] == 2
    assert "3 of 9 beads" in r["note"]
    big = batch_end(_beads(np.array([[1.0, 2.0, 3.0, np.nan]])), 2)
    assert big["estimate_s"] is None and big["method"] == METHOD_EXPECTED_MAX


def test_one_replicate_without_replicate_column_and_other_column():
    df = pd.DataFrame({"bead": [0, 1, 2, 3], "primary_time_s": [1.0, 2.0, 3.0, 4.0]})
    r = batch_end(df, 2, column="primary_time_s")
    assert r["estimate_s"] == pytest.approx(50.0 / 16.0)
    assert r["ci_s"] is None and r["sem_s"] is None and "one replicate" in r["note"]


def test_bad_sizes_are_refused():
    with pytest.raises(ValueError):
        batch_end(_beads(np.ones((2, 3))), 4)
    uneven = pd.DataFrame({"replicate": [0, 0, 1], "drying_time_s": [1.0, 2.0, 3.0]})
    with pytest.raises(ValueError):
        batch_end(uneven, 1)


def test_quantiles_count_wet_beads_as_infinite():
    t = np.arange(1.0, 101.0)  # 1..100
    q = drying_time_quantiles(pd.DataFrame({"drying_time_s": t}))
    assert q == {"p50": pytest.approx(50.5), "p90": pytest.approx(90.1),
                 "p99": pytest.approx(99.01), "max": 100.0}
    np.testing.assert_allclose([q["p50"], q["p90"], q["p99"]], np.quantile(t, [0.5, 0.9, 0.99]))
    t[-2:] = np.nan  # two wet beads: the top 2 % is unknown
    q = drying_time_quantiles(pd.DataFrame({"drying_time_s": t}))
    assert q["p50"] == pytest.approx(50.5) and q["p90"] == pytest.approx(90.1)
    assert q["p99"] is None and q["max"] is None
