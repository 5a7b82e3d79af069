"""A piecewise-linear schedule and its step means (reduced/recipe.py) against quadrature."""
import numpy as np
import pytest
from scipy.integrate import quad

from reduced.recipe import integral, step_means, value_at

TIMES = np.array([0.0, 10.0, 25.0])
VALUES = np.array([250.0, 270.0, 255.0])


def f(s):
    return float(np.interp(s, TIMES, VALUES))


def test_values_are_linear_between_nodes_and_the_last_is_held():
    assert value_at(TIMES, VALUES, [0.0, 5.0, 10.0, 17.5, 25.0, 1e6]).tolist() == \
        [250.0, 260.0, 270.0, 262.5, 255.0, 255.0]


@pytest.mark.parametrize("t0, dt, n", [(0.0, 5.0, 8), (3.0, 7.0, 6), (24.0, 0.3, 10),
                                       (0.0, 100.0, 1)])
def test_step_means_are_the_exact_means_also_across_a_node(t0, dt, n):
    means = step_means(TIMES, VALUES, t0, dt, n)
    for k, m in enumerate(means):
        a, b = t0 + k * dt, t0 + (k + 1) * dt
        ref = quad(f, a, b, points=[10.0, 25.0], limit=200)[0] / dt
        assert m == pytest.approx(ref, rel=1e-13, abs=1e-10)
    assert integral(TIMES, VALUES, 0.0) == 0.0
