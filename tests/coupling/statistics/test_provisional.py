"""Provisional contact statistics (`coupling.statistics.provisional`): the geometric estimate of
the module docstring recomputed by hand for the paper scene, its ergodic cycle, the Hertz radii
of its loads, and the file round trip with the provisional flag."""
import math

import numpy as np
import pytest
from scipy import stats as sps

from coupling.scene.bed import PACKING, bed_half_angle
from coupling.scene.load import load
from coupling.statistics.calibration import hertz_radius
from coupling.statistics.file import check_mechanics, read_statistics, write_statistics
from coupling.statistics.provisional import (G, N_SAMPLES, _lognormal_quantiles,
                                             provisional_statistics)
from tests.common import PAPER


@pytest.fixture(scope="module")
def scene():
    return load(PAPER)


@pytest.fixture(scope="module")
def stats(scene):
    return provisional_statistics(scene)


def test_filling_half_angle_and_wall_fraction_by_hand(scene, stats):
    d, b = scene.drum, scene.beads
    f = b.count * math.pi / 6 * b.diameter ** 3 / (PACKING * math.pi * d.radius ** 2 * d.length)
    eps = bed_half_angle(f)
    assert (eps - math.sin(eps) * math.cos(eps)) / math.pi == pytest.approx(f, rel=1e-12)
    phi = 2 * eps * d.radius * d.length / (2 * math.sqrt(3) * b.radius ** 2) / b.count
    assert stats.wall.contact_fraction == pytest.approx(min(0.9, phi), rel=1e-14)
    assert stats.caps.contact_fraction == pytest.approx(0.5 * stats.wall.contact_fraction,
                                                        rel=1e-14)
    assert stats.pairs.coordination_number == 3.0


def test_episodes_and_gaps_are_lognormal_quantiles_with_the_ergodic_cycle(scene, stats):
    eps_t = stats.wall.episode_s
    t_pass = 2.0 * bed_half_angle(_filling(scene)) / abs(scene.drum.speed)
    phi = stats.wall.contact_fraction
    q = (np.arange(N_SAMPLES) + 0.5) / N_SAMPLES
    s2 = math.log(1.0 + 0.6 ** 2)
    ppf = sps.lognorm.ppf(q, math.sqrt(s2), scale=t_pass * math.exp(-0.5 * s2))
    np.testing.assert_allclose(np.sort(eps_t), ppf, rtol=1e-12)
    gap_mean = t_pass * (1 - phi) / phi
    np.testing.assert_allclose(np.sort(stats.wall.gap_s), _lognormal_quantiles(gap_mean, 1.0,
                                                                               N_SAMPLES),
                               rtol=1e-12)
    # the cycle a bead spends on the wall: t_pass / (t_pass + mean gap) = phi
    assert t_pass / (t_pass + gap_mean) == pytest.approx(phi, rel=1e-12)


def test_lognormal_quantiles_have_the_stated_mean_and_cv():
    # the quantile grid cuts the tails beyond 1/2n, so mean and CV fall short, less so the
    # larger n (measured: -7e-4 and -1 % at n = 400, -2.4e-6 and -7.8e-5 at n = 2e5)
    x = _lognormal_quantiles(2.0, 0.6, 200_000)
    assert x.mean() == pytest.approx(2.0, rel=1e-5)
    assert x.std() / x.mean() == pytest.approx(0.6, rel=2e-4)


def test_wall_radii_are_hertz_of_weight_plus_hydrostatic_load(scene, stats):
    b, d = scene.beads, scene.drum
    mass = b.dry_mass * (1 + b.initial_water_content)
    a = stats.wall.episode_a_m
    from coupling.statistics.calibration import cylinder_effective_radius, effective_modulus

    E_w = effective_modulus(b.youngs_modulus, b.poisson_ratio, d.youngs_modulus, d.poisson_ratio)
    R_w = cylinder_effective_radius(b.radius, d.radius)
    F = 4 * E_w * a ** 3 / (3 * R_w)  # inverted Hertz radius
    eps = bed_half_angle(_filling(scene))
    H = d.radius * (1 - math.cos(eps))  # the bed's depth at its lowest wall point
    rho_bulk = PACKING * mass / (math.pi / 6 * b.diameter ** 3)
    depth = (np.arange(N_SAMPLES) + 0.5) / N_SAMPLES * H
    F_hand = mass * G + rho_bulk * G * depth * 2 * math.sqrt(3) * b.radius ** 2
    np.testing.assert_allclose(np.sort(F), F_hand, rtol=1e-10)
    assert stats.wall.mean_a_m == pytest.approx(np.sum(a * stats.wall.episode_s)
                                                / stats.wall.episode_s.sum(), rel=1e-14)
    assert hertz_radius(-1.0, R_w, E_w) == 0.0


def test_record_is_flagged_provisional_matches_the_scene_and_round_trips(scene, stats, tmp_path):
    assert stats.provenance["provisional"] is True
    assert check_mechanics(stats, scene) == []
    back = read_statistics(write_statistics(stats, tmp_path / "p.stats.json"))
    assert back.provenance["provisional"] is True
    np.testing.assert_array_equal(back.wall.episode_s, stats.wall.episode_s)
    np.testing.assert_array_equal(back.pairs.lifetime_s, stats.pairs.lifetime_s)
    # deterministic: the same scene gives the same record
    again = provisional_statistics(scene)
    np.testing.assert_array_equal(again.pairs.a_m, stats.pairs.a_m)


def _filling(scene):
    d, b = scene.drum, scene.beads
    return b.count * math.pi / 6 * b.diameter ** 3 / (PACKING * math.pi * d.radius ** 2 * d.length)
