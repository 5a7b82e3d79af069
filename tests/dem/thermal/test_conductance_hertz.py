"""Static Hertz contact conductance with the real modulus (docs/model.md §2), against hand formulas."""
import math

import numpy as np
import pytest

from dem.params import MechParams, effective_modulus
from dem.thermal.conductance_hertz import (cap_radius, conductance_ratio_softened, contact_radius,
                                           cylinder_radius, geometric_area_factor,
                                           hertz_conductance, pair_radius, static_wall_force)

R = 2.5e-3
R_DRUM = 0.06


def test_contact_radius_is_the_hertz_formula_and_zero_for_a_nonpositive_force():
    Y = effective_modulus(25e9, 0.4, 200e9, 0.3)
    F = 8.29e-4
    a = contact_radius(F, R, Y)
    assert a == pytest.approx((3.0 * F * R / (4.0 * Y)) ** (1.0 / 3.0), rel=1e-14)
    # inverse: the Hertz force of the overlap a^2/R* is F again
    delta = a * a / R
    assert 4.0 / 3.0 * Y * math.sqrt(R) * delta ** 1.5 == pytest.approx(F, rel=1e-12)
    assert contact_radius(0.0, R, Y) == 0.0
    assert contact_radius(-1e-3, R, Y) == 0.0  # a pulling (damped) contact carries no area


def test_conductance_is_two_lambda_a():
    Y = effective_modulus(25e9, 0.4, 25e9, 0.4)
    lam = 2 * 0.97 * 16.0 / (0.97 + 16.0)
    F = 3e-3
    assert hertz_conductance(lam, F, R / 2, Y) == pytest.approx(2 * lam * contact_radius(F, R / 2, Y),
                                                                rel=1e-15)


def test_effective_radii():
    assert pair_radius(R, R) == pytest.approx(R / 2)
    R_prime = 1.0 / (1.0 / R - 1.0 / R_DRUM)
    assert cylinder_radius(R, R_DRUM) == pytest.approx(math.sqrt(R * R_prime), rel=1e-14)
    assert cap_radius(R) == R
    # concave: larger than the bead radius, by ~2 % for 5 mm beads in the 120 mm drum
    assert 1.02 < cylinder_radius(R, R_DRUM) / R < 1.022


def test_softening_the_modulus_in_the_radius_would_inflate_k_by_the_cube_root():
    """What the DEM must avoid: the same force with the softened Y* gives a (Y/Y_soft)^(1/3)
    larger conductance (10x at 1000x softening)."""
    p = MechParams(bead_radius=R, dry_mass=63.5e-6, stiffness_scaling=1e-3)
    F = 2e-3
    Rc = cylinder_radius(R, R_DRUM)
    soft = hertz_conductance(1.0, F, Rc, p.Y_eff_bead_wall)
    real = hertz_conductance(1.0, F, Rc, p.Y_eff_real_bead_wall)
    assert soft / real == pytest.approx(conductance_ratio_softened(p.Y_eff_real_bead_wall,
                                                                   p.Y_eff_bead_wall), rel=1e-12)
    # the LIGGGHTS reference case's figure (benchmarks/README.md): (Y*_soft / Y*_orig)^(1/3) = 0.1043
    assert real / soft == pytest.approx(0.1043, abs=5e-4)


def test_geometric_area_factor_matches_the_overlap_area_of_small_overlaps():
    """LIGGGHTS' sphere-wall area pi (R^2 - (R - delta)^2) -> 2 pi R delta; sqrt(A) / a_Hertz."""
    delta = 1e-7
    A = math.pi * (R * R - (R - delta) ** 2)
    a_hertz = math.sqrt(R * delta)
    assert math.sqrt(A) / a_hertz == pytest.approx(geometric_area_factor(), rel=1e-4)


def test_static_wall_force_is_the_weight():
    assert static_wall_force(84.5e-6, 9.81) == pytest.approx(84.5e-6 * 9.81)


def test_numba_and_numpy_cbrt_agree_over_many_decades():
    Y = 2.6e10
    for F in np.logspace(-9, 1, 41):
        assert contact_radius(F, R, Y) == pytest.approx((0.75 * F * R / Y) ** (1 / 3), rel=1e-13)
