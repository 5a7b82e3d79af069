"""Which beads the hot wall radiates to (`dem.thermal.radiation_view`): the linearised
conductance gives the grey-body flow exactly, the free-surface normal points from the bed's
centroid to the axis, and the binned ray test agrees with a brute-force one on random beds."""
import math

import numpy as np
import pytest

from dem.thermal.radiation_view import (free_surface_beads, free_surface_normal,
                                        radiative_conductance)

SIGMA_EPS_A = 5.670374419e-8 * 0.9 * 2e-5  # sigma eps A [W/K^4] of a 5 mm bead's wall cell


@pytest.mark.parametrize("T", [200.0, 246.45, 293.15, 400.0])
def test_linearised_conductance_gives_the_grey_body_flow(T):
    T_w = 293.15
    K = radiative_conductance(SIGMA_EPS_A, T_w, T)
    assert K * (T_w - T) == pytest.approx(SIGMA_EPS_A * (T_w ** 4 - T ** 4), rel=1e-13,
                                          abs=1e-30)
    assert K > 0


def test_free_surface_normal_points_from_the_centroid_to_the_axis():
    x = np.array([[0.02, -0.05, 0.0], [0.04, -0.03, 0.01]])  # centroid (0.03, -0.04)
    nx, ny = free_surface_normal(x)
    assert (nx, ny) == pytest.approx((-0.6, 0.8), rel=1e-14)
    assert free_surface_normal(np.array([[0.01, 0.0, 0.0], [-0.01, 0.0, 0.0]])) == (0.0, 1.0)


def brute_force(x, radius):
    nx, ny = free_surface_normal(x)
    s = x[:, 0] * nx + x[:, 1] * ny
    u = -x[:, 0] * ny + x[:, 1] * nx
    out = np.ones(len(x), np.int8)
    for i in range(len(x)):
        for j in range(len(x)):
            if j != i and s[j] > s[i] and (u[j] - u[i]) ** 2 + (x[j, 2] - x[i, 2]) ** 2 \
                    < radius[j] ** 2:
                out[i] = 0
                break
    return out


def test_a_column_along_the_normal_shows_only_its_top_bead():
    R = 2.5e-3
    # the bed below the axis: the normal is +y; a column of 4 beads and one bead beside it
    x = np.array([[0.0, -0.05 + 2 * R * k, 0.0] for k in range(4)] + [[3 * R, -0.05, 0.0]])
    radius = np.full(len(x), R)
    out = np.zeros(len(x), np.int8)
    free_surface_beads(x, radius, 0.06, 0.02, out)
    # the centroid is slightly off x = 0, so compare with the brute force on the same normal
    np.testing.assert_array_equal(out, brute_force(x, radius))
    assert out[3] == 1 and out[:3].tolist() == [0, 0, 0] and out[4] == 1


@pytest.mark.parametrize("seed", range(5))
def test_binned_ray_test_is_the_brute_force_one(seed):
    rng = np.random.default_rng(seed)
    n, R_drum, half_L = 300, 0.06, 0.02
    r = R_drum * np.sqrt(rng.uniform(0.3, 0.95, n))
    phi = rng.uniform(-math.pi * 0.9, -math.pi * 0.1, n)  # a bed in the lower half
    x = np.column_stack([r * np.cos(phi), r * np.sin(phi), rng.uniform(-half_L, half_L, n)])
    radius = rng.uniform(2e-3, 3e-3, n)
    out = np.zeros(n, np.int8)
    free_surface_beads(x, radius, R_drum, half_L, out)
    expected = brute_force(x, radius)
    np.testing.assert_array_equal(out, expected)
    assert 0 < expected.sum() < n  # both kinds occur: the comparison means something
