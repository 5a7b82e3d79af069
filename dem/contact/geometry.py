"""Hertz contact geometry, one source for the mechanics, the thermal update, the impacts and
the samplers (docs/model.md §2): effective radii R* and the effective modulus Y*.

- bead-bead: ``R* = R_i R_j / (R_i + R_j)``;
- bead on the inside of the drum cylinder: the contact is slightly elliptical, radius R along
  the axis and ``R' = (1/R - 1/R_drum)^-1`` around it; its equivalent radius is
  ``R* = sqrt(R R') = R sqrt(R_drum / (R_drum - R))``;
- bead on a flat end cap: ``R* = R``;
- ``1/Y* = (1 - nu_1^2)/E_1 + (1 - nu_2^2)/E_2``.

The radii are compiled (the kernels call them per contact) and callable from Python alike. The
Hertz contact time and its prefactor are `dem.contact.normal_hertz.hertz_contact_time`.
"""
from __future__ import annotations

import math

from numba import njit


@njit(cache=True)
def pair_radius(R_i, R_j):
    """R* = R_i R_j / (R_i + R_j) of a bead-bead contact [m]."""
    return R_i * R_j / (R_i + R_j)


@njit(cache=True)
def cylinder_radius(R, R_drum):
    """R* = sqrt(R R') of a bead of radius R on the inside of a cylinder of radius R_drum [m]."""
    return R * math.sqrt(R_drum / (R_drum - R))


def effective_modulus(E1: float, nu1: float, E2: float, nu2: float) -> float:
    """Hertz effective modulus Y* [Pa]: 1/Y* = (1-nu1^2)/E1 + (1-nu2^2)/E2."""
    return 1.0 / ((1.0 - nu1 * nu1) / E1 + (1.0 - nu2 * nu2) / E2)
