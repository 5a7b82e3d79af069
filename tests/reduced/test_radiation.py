"""Radiation (reduced.radiation): closed-form net flows against a radiosity solution of the
enclosure, energy closure, and the linearised coefficient."""
import math

import numpy as np
import pytest

from reduced.radiation import (SIGMA, bed_radiative_conductivity, enclosure_net_flows,
                               exchange_coefficient, free_surface_areas, free_surface_emissivity,
                               linearised_coefficient, net_flow, parallel_plate_emissivity,
                               wall_bead_flow)

T_W, T_B = 293.15, 246.45  # wall at 20 degC, bead at the paper's T_sub


def test_wall_and_one_bead_on_it_against_sigma_eps_eff_A():
    r, eps_w, eps_b, cov = 2.5e-3, 0.85, 0.9, 0.8
    A = math.pi * r * r / cov
    eps_eff = 1.0 / (1.0 / eps_w + 1.0 / eps_b - 1.0)
    Q = wall_bead_flow(T_W, T_B, r, eps_w, eps_b, cov)
    assert Q == pytest.approx(SIGMA * eps_eff * A * (T_W**4 - T_B**4), rel=1e-12)
    # the same from the radiosities of two facing patches (F = 1 both ways); energy closes
    q = enclosure_net_flows([A, A], [eps_w, eps_b], [[0.0, 1.0], [1.0, 0.0]], [T_W, T_B])
    assert q[0] == pytest.approx(Q, rel=1e-12)
    assert q.sum() == pytest.approx(0.0, abs=1e-15 * abs(Q) * 10)
    # equal temperatures: no net flow
    assert wall_bead_flow(T_W, T_W, r, eps_w, eps_b, cov) == 0.0


def test_one_bead_enclosed_by_the_wall_against_the_two_surface_formula():
    r, eps_b, eps_w = 2.5e-3, 0.9, 0.6
    A1 = 4 * math.pi * r * r
    for A2 in (2 * A1, 50 * A1, 1e6 * A1):
        F = [[0.0, 1.0], [A1 / A2, 1.0 - A1 / A2]]
        q = enclosure_net_flows([A1, A2], [eps_b, eps_w], F, [T_B, T_W])
        closed = SIGMA * A1 * (T_W**4 - T_B**4) / (1 / eps_b + (1 - eps_w) / eps_w * A1 / A2)
        assert -q[0] == pytest.approx(closed, rel=1e-10)
        # the flows cancel to the rounding of A_2 J_2 (~1e-16 A_2 sigma T_w^4)
        assert q.sum() == pytest.approx(0.0, abs=1e-14 * A2 * SIGMA * T_W**4)
    # a small bead in a large cavity: sigma eps_bead A (T_w^4 - T^4)
    assert -q[0] == pytest.approx(net_flow(eps_b, A1, T_W, T_B), rel=1e-5)


def test_free_surface_emissivity_against_the_enclosure():
    R, L = 0.06, 0.04
    for eps in (0.4, 0.87, 1.4):
        A_s, A_o = free_surface_areas(R, L, eps)
        assert A_s == pytest.approx(2 * R * math.sin(eps) * L)
        assert A_o + 2 * eps * R * L == pytest.approx(2 * math.pi * R * L)
        F = [[0.0, 1.0], [A_s / A_o, 1.0 - A_s / A_o]]  # flat surface sees only the arc
        q = enclosure_net_flows([A_s, A_o], [0.9, 0.3], F, [T_B, T_W])
        eps_s = free_surface_emissivity(0.3, 0.9, A_s, A_o)
        assert -q[0] == pytest.approx(net_flow(eps_s, A_s, T_W, T_B), rel=1e-10)
        assert 0.3 < eps_s < 0.9


def test_linearised_coefficient():
    eps_w, eps_b = 0.85, 0.9
    C = exchange_coefficient(eps_w, eps_b)
    assert C == pytest.approx(SIGMA * parallel_plate_emissivity(eps_w, eps_b))
    a_lin = linearised_coefficient(T_W, T_B, eps_w, eps_b)
    a_exact = net_flow(parallel_plate_emissivity(eps_w, eps_b), 1.0, T_W, T_B) / (T_W - T_B)
    assert a_lin == pytest.approx(4 * C * (0.5 * (T_W + T_B)) ** 3, rel=1e-14)
    assert abs(a_lin / a_exact - 1) < 0.01
    assert 3.0 < a_lin < 4.0  # docs/sources.md §4.1: "3-4 W/(m2 K)"


def test_bed_radiative_conductivity_and_checks():
    assert bed_radiative_conductivity(250.0, 5e-3, 1.0) == pytest.approx(4 * SIGMA * 250.0**3 * 5e-3)
    with pytest.raises(ValueError):
        parallel_plate_emissivity(0.0, 0.9)
    with pytest.raises(ValueError):
        enclosure_net_flows([1.0, 1.0], [0.5, 0.5], [[0.0, 0.9], [1.0, 0.0]], [300.0, 250.0])
    with pytest.raises(ValueError):
        enclosure_net_flows([1.0, 2.0], [0.5, 0.5], [[0.0, 1.0], [1.0, 0.0]], [300.0, 250.0])
    assert np.all(np.isfinite(enclosure_net_flows([1.0], [1.0], [[1.0]], [300.0])))
