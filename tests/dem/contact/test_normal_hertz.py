"""Hertz normal contact against its closed forms (Johnson, Contact Mechanics §4.2 and §11.4).

F_el = 4/3 E* sqrt(R*) delta^(3/2); the damping term is linear in v_n with the coefficient
2 sqrt(5/6) beta sqrt(2 E* sqrt(R* delta) m*); the undamped impact's peak overlap and duration
follow from energy conservation, U = 8/15 E* sqrt(R*) delta^(5/2) = m* v^2 / 2."""
import math

import numpy as np
import pytest
from scipy.integrate import quad, solve_ivp

from dem.contact.normal_hertz import (HERTZ_TC_PREFACTOR, hertz_contact_time, hertz_elastic_energy,
                                      hertz_max_overlap, hertz_normal)

# two 5 mm beads at the paper's 25 GPa, nu 0.4: E* = E / (2 (1 - nu^2)), R* = R / 2
E, NU, R = 25e9, 0.4, 2.5e-3
Y_EFF = E / (2.0 * (1.0 - NU * NU))
R_EFF = R / 2.0
M_EFF = 63.5e-6 * 1.33 / 2.0
E_REST = 0.5
BETA = math.log(E_REST) / math.sqrt(math.log(E_REST) ** 2 + math.pi ** 2)


@pytest.mark.parametrize("delta", [1e-9, 1e-7, 3e-6])
def test_elastic_force_is_hertz(delta):
    F, F_el, sqrt_Rd, _ = hertz_normal(delta, 0.0, Y_EFF, R_EFF, M_EFF, BETA)
    assert F_el == pytest.approx(4.0 / 3.0 * Y_EFF * math.sqrt(R_EFF) * delta ** 1.5, rel=1e-14)
    assert F == F_el  # at rest no damping
    assert sqrt_Rd == pytest.approx(math.sqrt(R_EFF * delta), rel=1e-15)


def test_force_is_the_derivative_of_the_stored_energy():
    delta, h = 2e-6, 1e-10
    dU = (hertz_elastic_energy(delta + h, Y_EFF, R_EFF)
          - hertz_elastic_energy(delta - h, Y_EFF, R_EFF)) / (2 * h)
    F_el = hertz_normal(delta, 0.0, Y_EFF, R_EFF, M_EFF, BETA)[1]
    assert dU == pytest.approx(F_el, rel=1e-7)  # central difference, error O(h^2/delta^2)


def test_damping_is_linear_in_the_normal_velocity_and_opposes_it():
    delta = 1e-6
    F0, F_el, _, gamma = hertz_normal(delta, 0.0, Y_EFF, R_EFF, M_EFF, BETA)
    S_n = 2.0 * Y_EFF * math.sqrt(R_EFF * delta)
    assert gamma == pytest.approx(-2.0 * math.sqrt(5.0 / 6.0) * BETA * math.sqrt(S_n * M_EFF),
                                  rel=1e-14)
    assert gamma > 0  # beta < 0 for e < 1
    F_in = hertz_normal(delta, -0.1, Y_EFF, R_EFF, M_EFF, BETA)[0]  # approaching: pushed apart
    F_out = hertz_normal(delta, 0.1, Y_EFF, R_EFF, M_EFF, BETA)[0]
    assert F_in - F_el == pytest.approx(F_el - F_out, rel=1e-12)
    assert F_in - F_el == pytest.approx(0.1 * gamma, rel=1e-12)
    # e = 1: no damping at all
    assert hertz_normal(delta, -0.1, Y_EFF, R_EFF, M_EFF, 0.0)[0] == F_el


def test_peak_overlap_stores_the_kinetic_energy():
    v = 0.3
    d = hertz_max_overlap(M_EFF, R_EFF, Y_EFF, v)
    assert hertz_elastic_energy(d, Y_EFF, R_EFF) == pytest.approx(0.5 * M_EFF * v * v, rel=1e-13)


def test_contact_time_prefactor_is_the_integral_of_the_undamped_impact():
    integral = quad(lambda x: 1.0 / math.sqrt(1.0 - x ** 2.5), 0.0, 1.0)[0]
    assert HERTZ_TC_PREFACTOR == pytest.approx(2.0 * integral * (15.0 / 16.0) ** 0.4, rel=1e-8)
    assert HERTZ_TC_PREFACTOR == pytest.approx(2.8683, abs=5e-5)


def test_contact_time_and_restitution_of_an_integrated_impact():
    """Integrate m* x'' = -F_n(x, x') from first touch to separation: undamped, the duration is
    t_c and the rebound speed the impact speed; damped, the rebound speed is e v (the force
    is not clipped, so the linear-viscous Hertz model gives e exactly)."""
    v = 0.3

    def rebound(beta):
        def rhs(t, y):
            delta, v_n = y[0], -y[1]  # y[1] = d delta / dt = -v_n
            F = hertz_normal(max(delta, 0.0), v_n, Y_EFF, R_EFF, M_EFF, beta)[0]
            return [y[1], -F / M_EFF]

        out = lambda t, y: y[0]  # noqa: E731
        out.terminal, out.direction = True, -1
        tc = hertz_contact_time(M_EFF, R_EFF, Y_EFF, v)
        sol = solve_ivp(rhs, (0.0, 3 * tc), [1e-30, v], events=out, rtol=1e-10, atol=1e-22,
                        max_step=tc / 2000)
        return sol.t_events[0][0], -sol.y_events[0][0][1], tc

    t_end, v_out, tc = rebound(0.0)
    assert t_end == pytest.approx(tc, rel=1e-4)
    assert v_out == pytest.approx(v, rel=1e-6)
    _, v_out, _ = rebound(BETA)
    assert v_out / v == pytest.approx(E_REST, rel=2e-3)


def test_elastic_energy_accepts_arrays():
    d = np.array([1e-7, 1e-6])
    U = hertz_elastic_energy(d, Y_EFF, R_EFF)
    assert U.shape == (2,) and U[1] / U[0] == pytest.approx(10 ** 2.5, rel=1e-12)
