"""Automatic time step against the LIGGGHTS anchor; random filling."""
import numpy as np
import pytest

from dem.fill import random_positions
from dem.params import MechParams
from dem.timestep import auto_time_step_parts, rayleigh_time


def anchor_params(E):
    # the anchor's bead: 84.5 mg, 5 mm, nu = 0.4 (in.common prints the Rayleigh time)
    return MechParams(bead_radius=2.5e-3, dry_mass=84.5e-6, youngs_modulus=E, poisson_ratio=0.4,
                      drum_speed=0.6283185307179586)


@pytest.mark.parametrize("E, dt_R", [(25e6, 1.00276e-4), (25e9, 3.17100e-6)])
def test_rayleigh_time_is_the_anchors(E, dt_R):
    p = anchor_params(E)
    assert rayleigh_time(p.bead_radius, p.bead_density, E, 0.4) == pytest.approx(dt_R, rel=2e-5)


def test_auto_step_uses_the_used_modulus_and_the_smaller_limit():
    soft = auto_time_step_parts(anchor_params(25e9).with_(stiffness_scaling=1e-3))
    assert soft["rayleigh"] == pytest.approx(1.00276e-4, rel=2e-5)
    assert soft["dt"] == min(0.2 * soft["rayleigh"], 0.1 * soft["hertz"])
    hard = auto_time_step_parts(anchor_params(25e9))
    assert hard["dt"] == pytest.approx(0.2 * 3.17100e-6, rel=2e-5)  # Rayleigh-limited
    # the impact speed is the stated one: 6 rpm wall + free fall over the 120 mm diameter
    assert hard["impact_speed"] == pytest.approx(0.6283185 * 0.06 + np.sqrt(4 * 9.81 * 0.06))


def test_random_positions_do_not_overlap_and_stay_inside():
    p = anchor_params(25e6)
    x = random_positions(p, 500, seed=1)
    d = np.linalg.norm(x[:, None] - x[None], axis=2) + np.eye(500)
    R = p.bead_radius
    assert d.min() >= 2 * R
    assert np.hypot(x[:, 0], x[:, 1]).max() <= p.drum_radius - R
    assert np.abs(x[:, 2]).max() <= p.drum_length / 2 - R
    assert np.array_equal(x, random_positions(p, 500, seed=1))
    assert not np.array_equal(x, random_positions(p, 500, seed=2))


def test_random_positions_refuse_an_impossible_fill():
    # 5000 beads are 72 % of the drum's volume, beyond random sequential packing (~38 %)
    with pytest.raises(ValueError, match="fit"):
        random_positions(anchor_params(25e6), 5000, seed=1, max_attempts=300_000)


def test_a_polydisperse_bed_takes_the_smallest_beads_step():
    """Beads of 3-5 mm at one density: the automatic step is that of a bed of 3 mm beads
    (Rayleigh and Hertz times both grow with R at equal density), 3/5 of the 5 mm bed's."""
    E, rho = 25e6, 970 * 1.33
    mass = lambda R: rho * 4 / 3 * np.pi * R ** 3  # noqa: E731
    poly = MechParams(bead_radius=2e-3, dry_mass=mass(2e-3), youngs_modulus=E,
                      size_range=(1.5e-3, 2.5e-3))
    small = MechParams(bead_radius=1.5e-3, dry_mass=mass(1.5e-3), youngs_modulus=E)
    large = MechParams(bead_radius=2.5e-3, dry_mass=mass(2.5e-3), youngs_modulus=E)
    assert auto_time_step_parts(poly) == pytest.approx(auto_time_step_parts(small), rel=1e-12)
    assert poly.dt == pytest.approx(0.6 * large.dt, rel=1e-9)
    # the drum must take the largest bead
    with pytest.raises(ValueError, match="wider"):
        MechParams(bead_radius=2e-3, dry_mass=mass(2e-3), size_range=(1e-3, 0.021),
                   drum_length=0.04)
