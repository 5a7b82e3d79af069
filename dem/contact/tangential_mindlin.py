"""Mindlin tangential spring with history and Coulomb limit (LIGGGHTS `tangential history`).

Per contact the spring displacement xi is kept across steps (dem.state). Each step, with the
tangential relative velocity of the contact points v_t, the unit normal n, the total normal
force F_n and (LIGGGHTS/EDEM)

    k_t     = 8 G* sqrt(R* delta)
    gamma_t = -2 sqrt(5/6) beta sqrt(k_t m*)

the update is

    xi  <- xi + v_t dt,   then projected on the tangent plane: xi <- xi - (xi . n) n
    F_t  = -k_t xi                                     (spring)
    if |F_t| > mu |F_n|:   F_t <- F_t mu |F_n| / |F_t|,  xi <- -F_t / k_t   (sliding: the
                           history is rescaled so that the spring sits at the Coulomb limit)
    else:                  F_t <- F_t - gamma_t v_t                          (sticking: damped)

exactly as LIGGGHTS 3.8 `tangential_model_history.h` (damping only while sticking; the limit
uses the total, damped normal force).
"""
from __future__ import annotations

import math

from numba import njit


@njit(cache=True, error_model="numpy")
def mindlin_tangential(xi1, xi2, xi3, vt1, vt2, vt3, n1, n2, n3, k_t, gamma_t, mu, F_n, dt):
    """One step of the tangential model.

    Parameters
    ----------
    xi1..3 : spring displacement before the step [m]
    vt1..3 : tangential relative velocity of the contact points (this bead minus the other) [m/s]
    n1..3 : unit normal, pointing from the other body to this bead
    k_t : tangential stiffness [N/m]; gamma_t : tangential damping [kg/s] (>= 0)
    mu : Coulomb coefficient; F_n : total normal force [N]; dt : time step [s]

    Returns
    -------
    (Ft1, Ft2, Ft3, xi1, xi2, xi3) : force on this bead [N] and the updated history [m]
    """
    xi1 += vt1 * dt
    xi2 += vt2 * dt
    xi3 += vt3 * dt
    xn = xi1 * n1 + xi2 * n2 + xi3 * n3
    xi1 -= xn * n1
    xi2 -= xn * n2
    xi3 -= xn * n3
    Ft1 = -k_t * xi1
    Ft2 = -k_t * xi2
    Ft3 = -k_t * xi3
    Ft_sq = Ft1 * Ft1 + Ft2 * Ft2 + Ft3 * Ft3
    F_lim = mu * abs(F_n)
    if Ft_sq > F_lim * F_lim:
        ratio = F_lim / math.sqrt(Ft_sq)
        Ft1 *= ratio
        Ft2 *= ratio
        Ft3 *= ratio
        xi1 = -Ft1 / k_t
        xi2 = -Ft2 / k_t
        xi3 = -Ft3 / k_t
    else:
        Ft1 -= gamma_t * vt1
        Ft2 -= gamma_t * vt2
        Ft3 -= gamma_t * vt3
    return Ft1, Ft2, Ft3, xi1, xi2, xi3
