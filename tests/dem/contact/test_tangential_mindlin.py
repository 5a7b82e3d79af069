"""Mindlin tangential spring against its closed forms: the spring force -k_t xi on the tangent
plane with k_t = 8 G* sqrt(R* delta), viscous damping only while sticking, and the Coulomb cap
|F_t| = mu |F_n| with the history rescaled to sit on it (LIGGGHTS `tangential history`)."""
import math

import numpy as np
import pytest

from dem.contact.tangential_mindlin import mindlin_tangential

# two 5 mm beads, E 25 GPa, nu 0.4: G* = G / (2 (2 - nu)), G = E / (2 (1 + nu))
E, NU, R, DELTA = 25e9, 0.4, 2.5e-3, 1e-6
G_EFF = E / (2.0 * (1.0 + NU)) / (2.0 * (2.0 - NU))
R_EFF = R / 2.0
K_T = 8.0 * G_EFF * math.sqrt(R_EFF * DELTA)
MU, DT = 0.5, 1e-7
N = (0.0, 0.0, 1.0)


def step(xi, vt, F_n, gamma_t=0.0, n=N, mu=MU):
    out = mindlin_tangential(*xi, *vt, *n, K_T, gamma_t, mu, F_n, DT)
    return np.array(out[:3]), np.array(out[3:])


def test_sticking_spring_force_is_minus_k_t_times_the_accumulated_displacement():
    xi = np.zeros(3)
    vt = (1e-4, -2e-4, 0.0)
    for _ in range(5):
        F, xi = step(xi, vt, F_n=10.0)
    expected_xi = 5 * DT * np.array(vt)
    np.testing.assert_allclose(xi, expected_xi, rtol=1e-14)
    np.testing.assert_allclose(F, -K_T * expected_xi, rtol=1e-14)
    assert K_T == pytest.approx(8.0 * G_EFF * math.sqrt(R_EFF * DELTA), rel=0)


def test_history_is_projected_on_the_tangent_plane():
    n = np.array([1.0, 2.0, 2.0]) / 3.0
    F, xi = step((1e-9, 1e-9, 1e-9), (0.0, 0.0, 0.0), F_n=10.0, n=tuple(n))
    assert abs(xi @ n) < 1e-24 and abs(F @ n) < 1e-24 * K_T
    x0 = np.full(3, 1e-9)
    np.testing.assert_allclose(xi, x0 - (x0 @ n) * n, rtol=1e-12)


def test_damping_acts_only_while_sticking():
    vt = (1e-3, 0.0, 0.0)
    gamma = 0.7
    F_damped, xi_d = step(np.zeros(3), vt, F_n=10.0, gamma_t=gamma)
    F_free, xi_f = step(np.zeros(3), vt, F_n=10.0)
    np.testing.assert_array_equal(xi_d, xi_f)
    np.testing.assert_allclose(F_damped - F_free, -gamma * np.array(vt), rtol=1e-14)
    # sliding: the capped force carries no damping term
    big = (1.0, 0.0, 0.0)
    F_slide, _ = step(np.zeros(3), big, F_n=1e-3, gamma_t=gamma)
    assert np.linalg.norm(F_slide) == pytest.approx(MU * 1e-3, rel=1e-14)


@pytest.mark.parametrize("F_n", [1e-3, -2e-3])
def test_coulomb_cap_and_rescaled_history(F_n):
    xi0 = np.array([3e-6, -4e-6, 0.0])  # |k_t xi| far above mu |F_n|
    F, xi = step(xi0, (0.0, 0.0, 0.0), F_n=F_n)
    assert np.linalg.norm(F) == pytest.approx(MU * abs(F_n), rel=1e-14)
    np.testing.assert_allclose(F / np.linalg.norm(F), -xi0 / np.linalg.norm(xi0), rtol=1e-14)
    # the spring sits on the limit: the next step without slip gives the same force
    np.testing.assert_allclose(xi, -F / K_T, rtol=1e-14)
    F2, _ = step(xi, (0.0, 0.0, 0.0), F_n=F_n)
    np.testing.assert_allclose(F2, F, rtol=1e-12)


def test_exactly_at_the_limit_sticks():
    F_n = 1.0
    xi0 = np.array([MU * F_n / K_T, 0.0, 0.0])
    F, xi = step(xi0, (0.0, 0.0, 0.0), F_n=F_n)
    assert np.linalg.norm(F) <= MU * F_n * (1 + 1e-15)
    np.testing.assert_array_equal(xi, xi0)
