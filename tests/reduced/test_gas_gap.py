"""Gas-gap conduction (reduced.gas_gap): Schlünder's coefficient by hand, its continuum and
free-molecular limits, and the gap-lens quadrature against closed forms and its own refinement."""
import math

import pytest

import numpy as np

from reduced.gas_gap import (lens_conductance, lens_table, modified_mean_free_path,
                             pair_gap_conductance, schlunder_coefficient)

# docs/sources.md §4.1 example: water vapour at 250 K and 50 Pa, gamma 0.7, d 5 mm, smooth
LAM, CP, M, GAMMA, D = 0.016, 1860.0, 0.018015, 0.7, 5e-3
R_GAS = 8.314462618


def alpha(p, T=250.0, delta=0.0):
    l = modified_mean_free_path(LAM, CP, M, p, T, GAMMA)
    return schlunder_coefficient(LAM, D, l, delta)


def test_value_computed_by_hand_for_the_physics_notes_case():
    # l = 2 (2 - g)/g sqrt(2 pi R T/M) lam / (p (2 c_p - R/M)), written out here independently
    l_hand = 2 * (2 - 0.7) / 0.7 * (2 * math.pi * R_GAS * 250.0 / 0.018015) ** 0.5 \
        * 0.016 / (50.0 * (2 * 1860.0 - R_GAS / 0.018015))
    a_hand = 4 * 0.016 / 0.005 * ((1 + 2 * l_hand / 0.005) * math.log(1 + 0.005 / (2 * l_hand)) - 1)
    assert modified_mean_free_path(LAM, CP, M, 50.0, 250.0, GAMMA) == pytest.approx(l_hand, rel=1e-12)
    assert alpha(50.0) == pytest.approx(a_hand, rel=1e-12)
    # the notes round these to "l ~ 0.31 mm, alpha ~ 19 W/(m2 K)"
    assert 0.305e-3 < l_hand < 0.315e-3
    assert 18.5 < a_hand < 19.5


def test_continuum_limit_is_independent_of_pressure():
    delta = 10e-6  # the roughness bounds the gap when the free path vanishes
    continuum = schlunder_coefficient(LAM, D, 0.0, delta)
    assert alpha(1e7, delta=delta) == pytest.approx(continuum, rel=1e-3)
    assert alpha(1e8, delta=delta) == pytest.approx(alpha(1e7, delta=delta), rel=2e-4)
    # still far from it at the drum's 50 Pa
    assert alpha(50.0, delta=delta) < 0.4 * continuum


def test_free_molecular_limit_is_proportional_to_pressure():
    # at 1e-5 Pa, l ~ 1.6 km: the first correction, -1/(3x) with x = 2 l/d, is ~5e-7
    a1, a2 = alpha(1e-5), alpha(2e-5)
    assert a2 / a1 == pytest.approx(2.0, rel=1e-5)
    # and tends to lam/l: the gas conductance per area of the free-molecular regime
    l = modified_mean_free_path(LAM, CP, M, 1e-5, 250.0, GAMMA)
    assert a1 == pytest.approx(LAM / l, rel=1e-5)
    # the series branch used for very large l joins the direct formula
    l_join = 2e4 * D / 2
    direct = 4 * LAM / D * ((1 + 2 * l_join / D) * math.log1p(D / (2 * l_join)) - 1)
    assert schlunder_coefficient(LAM, D, l_join * 1.0001) == pytest.approx(direct / 1.0001, rel=1e-6)


def test_sphere_plane_lens_is_schlunders_coefficient_times_the_disc():
    R = D / 2
    for l, delta in ((3.1e-4, 0.0), (1e-6, 0.0), (1e-9, 5e-6), (1e-2, 1e-6)):
        G = lens_conductance(LAM, l, R, 0.0, 0.0, delta)
        assert G == pytest.approx(schlunder_coefficient(LAM, D, l, delta) * math.pi * R * R, rel=1e-10)


@pytest.mark.parametrize("h", [0.0, 1e-5, 3e-4, 2e-3])
@pytest.mark.parametrize("l", [3.1e-4, 1e-7])
def test_equal_spheres_lens_against_its_closed_form(h, l):
    # G = 2 pi lam int_0^R (R - rho)/(h + L + 2 rho) d rho = pi lam [(c/2) ln(c/(h + L)) - R],
    # c = h + L + 2R, L = l + delta
    R, delta = D / 2, 2e-6
    L = l + delta
    c = h + L + 2 * R
    closed = math.pi * LAM * (0.5 * c * math.log(c / (h + L)) - R)
    assert lens_conductance(LAM, l, R, 1.0 / R, h, delta) == pytest.approx(closed, rel=1e-10)


@pytest.mark.parametrize("k2", [-1 / 0.06, 0.0, 1 / 4e-3, 1 / 2.5e-3])
@pytest.mark.parametrize("h", [0.0, 1e-4, 1e-3])
@pytest.mark.parametrize("l", [3.1e-4, 1e-7])
def test_quadrature_converges(k2, h, l):
    R = 2.5e-3
    for n in (32, 64):
        a = lens_conductance(LAM, l, R, k2, h, 0.0, 0.8 * R if k2 > 0 else None, n)
        b = lens_conductance(LAM, l, R, k2, h, 0.0, 0.8 * R if k2 > 0 else None, 2 * n)
        assert abs(a / b - 1.0) < 1e-6


def test_concave_wall_conducts_more_than_a_plane_and_gap_decays():
    R, l = 2.5e-3, 3.1e-4
    plane = lens_conductance(LAM, l, R, 0.0)
    assert lens_conductance(LAM, l, R, -1 / 0.06) > plane > lens_conductance(LAM, l, R, 1 / R)
    G = [lens_conductance(LAM, l, R, 0.0, h) for h in (0.0, 1e-4, 5e-4, 2e-3)]
    assert all(a > b for a, b in zip(G, G[1:]))


def test_cutoff_and_overlap():
    R, l, cut = 2.5e-3, 3.1e-4, 0.5e-3
    G0 = lens_conductance(LAM, l, R, 0.0, 0.0)
    assert pair_gap_conductance(LAM, l, R, 0.0, -1e-6, cut) == G0  # overlap counts as touching
    assert pair_gap_conductance(LAM, l, R, 0.0, cut, cut) == lens_conductance(LAM, l, R, 0.0, cut)
    assert pair_gap_conductance(LAM, l, R, 0.0, cut * 1.001, cut) == 0.0


def test_bad_inputs_are_refused():
    with pytest.raises(ValueError):
        schlunder_coefficient(LAM, D, 0.0, 0.0)  # smooth continuum gap diverges
    with pytest.raises(ValueError):
        lens_conductance(LAM, 0.0, D / 2)
    with pytest.raises(ValueError):
        modified_mean_free_path(LAM, CP, M, 50.0, 250.0, 0.0)
    with pytest.raises(ValueError):
        modified_mean_free_path(LAM, 200.0, M, 50.0, 250.0, 0.7)  # c_p below R/(2M)
    with pytest.raises(ValueError):
        lens_conductance(LAM, 1e-4, D / 2, 2.0 / (D / 2))  # the other sphere smaller: order them


def test_lens_table_interpolates_within_a_permille():
    R, l, delta, cut = 2.5e-3, 3.1e-4, 1e-6, 2.5e-3
    h, G = lens_table(LAM, l, R, -1 / 0.06, cut, delta)
    assert h[0] == 0.0 and h[-1] == pytest.approx(cut) and np.all(np.diff(G) < 0)
    u = np.log(h + l + delta)
    mid = np.exp(0.5 * (u[1:] + u[:-1])) - l - delta
    exact = np.array([lens_conductance(LAM, l, R, -1 / 0.06, x, delta) for x in mid])
    assert np.max(np.abs(np.interp(np.log(mid + l + delta), u, G) / exact - 1)) < 1e-3
