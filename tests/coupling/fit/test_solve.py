"""The fit against data the reduced model made with known parameters (coupling.fit.solve):
the known value lies in the reported 95 % interval about as often as it should, the standard
errors match the actual scatter of the estimates, and a parameter the columns cannot determine
is reported so, with no interval. benchmarks/fit_coverage.py runs the larger coverage study
(docs/commands.md "Fitting to pilot data")."""
import math

import numpy as np
import pytest

from coupling.fit.data import Measurements
from coupling.fit.free import parse_all
from coupling.fit.model import ModelCurves
from coupling.fit.solve import fit
from coupling.scene.load import load
from tests.common import PAPER

# the constant contact model needs no statistics: a 40-bead ensemble costs ~0.1 s per run
CHEAP = ("beads.count=40", "reduced.beads=40", "reduced.replicates=2",
         'reduced.contacts.model="constant"', "reduced.contacts.wall_contact_fraction=0.3")
K_TRUE = 2e-3
TIMES = np.linspace(0.0, 3 * 3600.0, 60)
SD_T, SD_X = 0.5, 0.005


def _scene(K, *extra):
    return load(PAPER, [*CHEAP, f'reduced.contacts.wall_conductance="{K} W/K"', *extra])


def _blank(columns=("T_mean_C", "X_mean")):
    return Measurements("synthetic", TIMES, {c: np.zeros(TIMES.size) for c in columns},
                        {c: None for c in columns})


@pytest.fixture(scope="module")
def truth_curves():
    sc = _scene(K_TRUE)
    return ModelCurves(sc, parse_all(sc, ["reduced.contacts.wall_conductance"]), _blank()).curves([K_TRUE])


def _noisy(curves, seed, with_sd=True):
    rng = np.random.default_rng(seed)
    values = {"T_mean_C": curves["T_mean_C"] + rng.normal(0, SD_T, TIMES.size),
              "X_mean": curves["X_mean"] + rng.normal(0, SD_X, TIMES.size)}
    sd = ({"T_mean_C": np.full(TIMES.size, SD_T), "X_mean": np.full(TIMES.size, SD_X)}
          if with_sd else {"T_mean_C": None, "X_mean": None})
    return Measurements("synthetic", TIMES, values, sd)


def test_known_value_lies_in_the_interval_as_often_as_a_95_percent_interval_should(truth_curves):
    start = _scene(1.3e-3)
    covered, z = 0, []
    for seed in range(8):
        data = _noisy(truth_curves, seed)
        r = fit(ModelCurves(start, parse_all(start, ["reduced.contacts.wall_conductance"]), data))
        assert r.identifiable == [True]
        lo, hi = r.ci_x[0]
        covered += lo <= K_TRUE <= hi
        z.append((r.x[0] - K_TRUE) / r.stderr_x[0])
        assert r.chi2_per_dof == pytest.approx(1.0, abs=0.35)  # given sds: chi2 tests the fit
    # 8 draws of a 95 % interval: P(6 or more covered) = 0.994
    assert covered >= 6
    # the standard error is the estimates' scatter: rms of the standardised errors ~ 1
    # (8 samples: its sd is ~0.25; the band is +-2.5 of them)
    assert 0.45 < math.sqrt(np.mean(np.square(z))) < 1.6


def test_weights_from_the_residuals_when_no_sd_is_given(truth_curves):
    start = _scene(1.3e-3)
    data = _noisy(truth_curves, 11, with_sd=False)
    r = fit(ModelCurves(start, parse_all(start, ["reduced.contacts.wall_conductance"]), data))
    assert r.sd_source == {"T_mean_C": "residuals", "X_mean": "residuals"}
    # the residual rms is the noise put in
    assert r.residual_rms["T_mean_C"] == pytest.approx(SD_T, rel=0.3)
    assert r.residual_rms["X_mean"] == pytest.approx(SD_X, rel=0.3)
    lo, hi = r.ci_x[0]
    assert lo <= K_TRUE <= hi and hi / lo < 1.2


def test_a_product_of_two_keys_is_not_identifiable_and_gets_no_interval(truth_curves):
    # the constant model's wall heat flow is f K (T_wall - T): the data fix f K, not f and K
    start = _scene(1.3e-3)
    free = parse_all(start, ["reduced.contacts.wall_conductance",
                             "reduced.contacts.wall_contact_fraction"])
    r = fit(ModelCurves(start, free, _noisy(truth_curves, 3)))
    assert r.identifiable == [False, False]
    assert r.ci_x == [None, None]
    assert all("combination" in why for why in r.reasons)
    # the product is what the data determine
    assert r.x[0] * r.x[1] == pytest.approx(K_TRUE * 0.3, rel=0.03)


def test_a_key_the_columns_do_not_respond_to_is_not_identifiable(truth_curves):
    # pore diameter acts only through effects.vapour_transport, which is off here
    start = _scene(1.3e-3)
    free = parse_all(start, ["reduced.contacts.wall_conductance", "material.pore_diameter"])
    r = fit(ModelCurves(start, free, _noisy(truth_curves, 4)))
    assert r.identifiable == [True, False]
    assert "do not respond" in r.reasons[1]
    assert r.ci_x[1] is None and r.ci_x[0][0] <= K_TRUE <= r.ci_x[0][1]
