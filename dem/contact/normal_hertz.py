"""Hertz normal force with restitution-based viscous damping (LIGGGHTS `model hertz`, EDEM).

For a contact of overlap delta > 0, normal relative velocity v_n (< 0 approaching), effective
radius R*, effective used modulus Y* and effective mass m* (docs/model.md §2):

    S_n     = 2 Y* sqrt(R* delta)
    k_n     = 4/3 Y* sqrt(R* delta)
    gamma_n = -2 sqrt(5/6) beta sqrt(S_n m*),   beta = ln e / sqrt(ln^2 e + pi^2)
    F_el    = k_n delta = 4/3 Y* sqrt(R*) delta^(3/2)
    F_n     = F_el - gamma_n v_n                 (not clipped: the restitution comes out as e)

F_n acts along the unit normal that points from the other body to this bead. The elastic part
F_el (>= 0) is what observers and conduction use.
"""
from __future__ import annotations

import math

import numpy as np

from numba import njit

SQRT_5_6 = math.sqrt(5.0 / 6.0)


@njit(cache=True, error_model="numpy")
def hertz_normal(delta, v_n, Y_eff, R_eff, m_eff, beta):
    """Damped Hertz normal force.

    Parameters
    ----------
    delta : overlap [m] (> 0)
    v_n : normal relative velocity [m/s], (v_i - v_j) . n_ij, negative while approaching
    Y_eff, R_eff, m_eff : Y* [Pa], R* [m], m* [kg]
    beta : ln e / sqrt(ln^2 e + pi^2)

    Returns
    -------
    F_n : total normal force [N] (elastic + damping), F_el : elastic part [N],
    sqrt_Rd : sqrt(R* delta) [m] (re-used by the tangential model), gamma_n : damping [kg/s]
    """
    sqrt_Rd = math.sqrt(R_eff * delta)
    F_el = 4.0 / 3.0 * Y_eff * sqrt_Rd * delta
    gamma_n = -2.0 * SQRT_5_6 * beta * math.sqrt(2.0 * Y_eff * sqrt_Rd * m_eff)
    return F_el - gamma_n * v_n, F_el, sqrt_Rd, gamma_n


def hertz_max_overlap(m_eff: float, R_eff: float, Y_eff: float, v: float) -> float:
    """delta_max = (15 m* v^2 / (16 Y* sqrt(R*)))^(2/5) of an undamped impact at speed v [m]."""
    return (15.0 * m_eff * v * v / (16.0 * Y_eff * math.sqrt(R_eff))) ** 0.4


@njit(cache=True, error_model="numpy")
def hertz_contact_time(m_eff, R_eff, Y_eff, v):
    """Undamped Hertz collision duration t_c = 2.868 (m*^2 / (R* Y*^2 v))^(1/5) [s].

    Prefactor 2 (15/16)^(2/5) sqrt(pi) Gamma(7/5) / Gamma(9/10) = 2.8683 (Johnson, Contact
    Mechanics §11.4; Chung & Ooi 2011 test 1 quote 2.87). Compiled: the time step and the
    impacts' heat (`dem.thermal.collisional`) take it alike.
    """
    return HERTZ_TC_PREFACTOR * (m_eff * m_eff / (R_eff * Y_eff * Y_eff * v)) ** 0.2


def hertz_elastic_energy(delta: float, Y_eff: float, R_eff: float) -> float:
    """Elastic energy stored in a Hertz contact, U = 8/15 Y* sqrt(R*) delta^(5/2) [J]."""
    return 8.0 / 15.0 * Y_eff * np.sqrt(R_eff) * np.asarray(delta) ** 2.5


def _hertz_tc_prefactor() -> float:
    # t_c = 2 (delta_max / v) * int_0^1 dx / sqrt(1 - x^(5/2)); the integral is
    # sqrt(pi) Gamma(7/5) / Gamma(9/10) = 1.4716; delta_max/v = (15/16)^(2/5) (m*^2/(R* Y*^2 v))^(1/5)
    integral = math.sqrt(math.pi) * math.gamma(1.4) / math.gamma(0.9)
    return 2.0 * integral * (15.0 / 16.0) ** 0.4


HERTZ_TC_PREFACTOR = _hertz_tc_prefactor()
