"""The parameter sets an estimate on a fitted scene re-estimates over (coupling.fit.propagate):
drawn from the fit's covariance, over the bounds for a key the data did not determine, held
where that cannot be done honestly."""
import numpy as np
import pytest

from coupling.fit.propagate import draw_sets, held_keys
from coupling.scene.load import loads
from tests.common import PAPER

FIT = """
[fit]
keys = ["process.gas.accommodation", "drum.emissivity", "material.emissivity", "material.pore_diameter"]
values = [0.7, 0.85, 0.9, 1e-6]
lower = [0.0, 0.05, 0.1, 0.0]
upper = [1.0, 1.0, 1.0, 1e300]
scales = ["log", "linear", "linear", "log"]
identifiable = [true, true, false, false]
covariance = [[4.9e-3, -1e-3, 0, 0], [-1e-3, 1e-3, 0, 0], [0, 0, 0, 0], [0, 0, 0, 0]]
draws = 4000
"""


def _scene(*sets):
    return loads(PAPER.read_text() + FIT, PAPER, ["effects.gas_conduction=true",
                                                   "effects.radiation=true", *sets])


def test_identifiable_keys_follow_the_covariance_the_others_their_bounds():
    keys, values, notes = draw_sets(_scene(), 4000)
    assert [k.key for k in keys] == ["process.gas.accommodation", "drum.emissivity",
                                     "material.emissivity", "material.pore_diameter"]
    acc, eps = values[:, 0], values[:, 1]
    # accommodation is drawn in ln: ln-variance 4.9e-3 / 0.7^2 = 0.01 (sd 10 %)
    assert np.std(np.log(acc)) == pytest.approx(0.1, rel=0.05)
    assert np.exp(np.mean(np.log(acc))) == pytest.approx(0.7, rel=0.01)
    assert np.std(eps) == pytest.approx(np.sqrt(1e-3), rel=0.05)
    # the covariance's sign and size: corr = -1e-3 / (0.7 * 0.1 * 0.0316) ~ -0.45
    assert np.corrcoef(np.log(acc), eps)[0, 1] == pytest.approx(-1e-3 / 0.7 / 0.1 / np.sqrt(1e-3), abs=0.05)
    assert (acc <= 1.0).all() and (eps >= 0.05).all() and (eps <= 1.0).all()
    # not identifiable, finite bounds: uniform over them
    bead = values[:, 2]
    assert bead.min() >= 0.1 and bead.max() <= 1.0
    assert np.mean(bead) == pytest.approx(0.55, abs=0.02)
    assert any("material.emissivity" in n and "uniformly" in n for n in notes)
    # not identifiable, open bounds: held, and said so
    assert (values[:, 3] == 1e-6).all()
    assert any("material.pore_diameter" in n and "NOT propagated" in n for n in notes)


def test_a_fitted_key_changed_afterwards_is_held_at_its_new_value_not_drawn():
    scene = _scene("process.gas.accommodation=0.5")
    assert held_keys(scene) == ["process.gas.accommodation"]
    keys, values, notes = draw_sets(scene, 10)
    assert "process.gas.accommodation" not in [k.key for k in keys]
    assert values.shape == (10, 3)
    assert any("held at the scene's value" in n for n in notes)
