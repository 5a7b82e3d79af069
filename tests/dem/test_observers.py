"""Flow statistics of dem/observers.py on synthetic beds of known geometry."""
import numpy as np
import pytest

from dem.observers import repose_angle_deg

R = 2.5e-3


def tilted_bed(theta_deg, seed=0, n=3000, R_drum=0.06):
    """Points filling the part of the drum below a line through the centre-ish at angle theta."""
    rng = np.random.default_rng(seed)
    x = rng.uniform(-R_drum, R_drum, 6 * n)
    y = rng.uniform(-R_drum, R_drum, 6 * n)
    surface = np.tan(np.radians(theta_deg)) * x - 0.03
    keep = (x**2 + y**2 < (R_drum - R) ** 2) & (y < surface)
    return x[keep][:n], y[keep][:n]


@pytest.mark.parametrize("theta", [0.0, 15.0, 24.8, 35.0])
def test_repose_angle_of_synthetic_tilted_bed(theta):
    x, y = tilted_bed(theta)
    assert repose_angle_deg(x, y, R) == pytest.approx(theta, abs=1.0)


def test_repose_angle_sign_free_and_nan_when_too_few_columns():
    x, y = tilted_bed(20.0, seed=2)
    # the mirrored bed (surface falling the other way) has the same angle (bins shift: 1 deg)
    assert repose_angle_deg(-x, y, R) == pytest.approx(20.0, abs=1.5)
    assert np.isnan(repose_angle_deg(np.array([0.0, 1e-3, 2e-3]), np.zeros(3), R))
