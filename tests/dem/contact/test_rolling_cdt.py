"""Constant directional torque rolling resistance: |T_r| = mu_r F_el R_r whatever the rolling
speed, opposite to the relative angular velocity, with no component along the normal."""
import math

import numpy as np
import pytest

from dem.contact.rolling_cdt import cdt_rolling_torque

MU_R, F_EL = 0.01, 0.02
R_EFF = 2.5e-3 * 2.5e-3 / (2.5e-3 + 2.5e-3)


def torque(w, n=(0.0, 0.0, 1.0), mu_r=MU_R, F=F_EL, R=R_EFF):
    return np.array(cdt_rolling_torque(*w, *n, mu_r, F, R))


@pytest.mark.parametrize("speed", [1e-9, 1.0, 1e3])
def test_cap_is_mu_r_R_F_for_any_rolling_speed(speed):
    w = speed * np.array([0.6, -0.8, 0.0])  # perpendicular to the normal
    T = torque(w)
    assert np.linalg.norm(T) == pytest.approx(MU_R * R_EFF * F_EL, rel=1e-14)
    np.testing.assert_allclose(T / np.linalg.norm(T), -w / np.linalg.norm(w), rtol=1e-14)


def test_no_torsion_the_normal_component_is_removed():
    n = np.array([0.0, 0.6, 0.8])
    w = np.array([1.0, 0.0, 0.0]) + 5.0 * n
    T = torque(w, tuple(n))
    assert abs(T @ n) < 1e-15 * MU_R * F_EL * R_EFF
    # what is left is the part of -mu_r F R w/|w| in the tangent plane
    full = -MU_R * F_EL * R_EFF * w / np.linalg.norm(w)
    np.testing.assert_allclose(T, full - (full @ n) * n, rtol=1e-13)
    # spin about the normal alone: nothing left but the round-off of the projection
    cap = MU_R * F_EL * R_EFF
    assert np.linalg.norm(torque(3.0 * n, tuple(n))) < 1e-15 * cap


def test_zero_rolling_velocity_or_zero_load_gives_no_torque():
    assert torque((0.0, 0.0, 0.0)).tolist() == [0.0, 0.0, 0.0]
    assert np.all(torque((1.0, 0.0, 0.0), F=0.0) == 0.0)


def test_torque_is_linear_in_load_coefficient_and_radius():
    base = torque((0.0, 1.0, 0.0))
    np.testing.assert_allclose(torque((0.0, 1.0, 0.0), F=3 * F_EL), 3 * base, rtol=1e-15)
    np.testing.assert_allclose(torque((0.0, 1.0, 0.0), mu_r=2 * MU_R, R=0.5 * R_EFF), base,
                               rtol=1e-15)
    assert base[1] == pytest.approx(-MU_R * F_EL * R_EFF, rel=1e-15) and not math.isnan(base[0])
