"""Static Hertz contact conductance, always with the real modulus (docs/model.md §2).

Batchelor and O'Brien: a static solid-solid contact of radius a between bodies of conductivities
lam_i, lam_j carries

    K = 2 lam_ij a,        lam_ij = 2 lam_i lam_j / (lam_i + lam_j)   (harmonic mean, every pair)
    a = (3 F_n R* / (4 E*))^(1/3)

with F_n the *elastic* (Hertz) normal force of the contact clipped at zero (the damping force
carries no area) and E* = Y* the effective modulus of the REAL materials (beads at their real
modulus, walls at theirs), whatever softened modulus the mechanics used. The softened run's
force is used as it is: a lasting contact's force is set by the load (weight, the bed above),
not by the stiffness, so only the radius formula needs the real modulus. With the softened
modulus the same force would give a radius larger by (E*_real/E*_soft)^(1/3) (~10x at 1000x
softening): the inflation docs/model.md §2 and §5 warn about.

Effective radii R*:
- bead-bead: R_i R_j / (R_i + R_j) (R/2 for equal beads);
- bead on the concave cylinder: sqrt(R R'), R' = (1/R - 1/R_drum)^-1 (`dem.drum`);
- bead on a flat end cap: R.
"""
from __future__ import annotations

import math

import numpy as np
from numba import njit

from dem.contact.geometry import cylinder_radius, pair_radius  # noqa: F401 (the radii of §2)


@njit(cache=True)
def contact_radius(F_n, R_eff, Y_real):
    """Hertz contact radius a = (3 F_n R* / (4 Y*))^(1/3) [m] of the elastic force F_n [N]
    (clipped at zero), effective radius R* [m] and real effective modulus Y* [Pa]."""
    if F_n <= 0.0:
        return 0.0
    return np.cbrt(0.75 * F_n * R_eff / Y_real)


@njit(cache=True)
def hertz_conductance(lam_ij, F_n, R_eff, Y_real):
    """K = 2 lam_ij a(F_n) [W/K] (docs/model.md §2); lam_ij is the pair's harmonic-mean conductivity."""
    return 2.0 * lam_ij * contact_radius(F_n, R_eff, Y_real)


def cap_radius(R: float) -> float:
    """R* = R of a bead on a flat end cap [m]."""
    return R


def static_wall_force(mass: float, g: float) -> float:
    """Normal force of a bead resting alone at the bottom of the cylinder, F = m g [N]: at the
    lowest point of the concave wall the normal is vertical and carries the whole weight."""
    return mass * g


def conductance_ratio_softened(Y_real: float, Y_soft: float) -> float:
    """K(soft modulus in the radius) / K(real modulus) at equal force: (Y_real/Y_soft)^(1/3)."""
    return (Y_real / Y_soft) ** (1.0 / 3.0)


def geometric_area_factor() -> float:
    """LIGGGHTS' `contact_area overlap` conductance over 2 lam a_Hertz at equal overlap: sqrt(2 pi).

    LIGGGHTS takes h = 2 lam sqrt(A) with the geometric overlap area A, which for small overlaps
    is twice the Hertz area pi a^2 (sphere-wall: A = 2 pi R delta against pi R delta; sphere-
    sphere: pi R delta against pi R delta / 2), so h = 2 lam sqrt(2 pi) a_Hertz.
    """
    return math.sqrt(2.0 * math.pi)
