"""The drum: an analytic rotating cylinder of inner radius R_drum about the z axis, closed by
two flat end caps at z = -L/2 and z = +L/2 that turn with it (INTERFACE.md frame).

Contact geometry of a bead of radius R centred at (x, y, z), rho = sqrt(x^2 + y^2):

    cylinder:  delta = rho + R - R_drum,   n = -(x, y, 0) / rho     (from the wall into the drum)
    lower cap: delta = R - (z + L/2),      n = (0, 0, +1)
    upper cap: delta = z + R - L/2,        n = (0, 0, -1)

The wall moves at u = Omega z x r_c at the contact point r_c = x - (R - delta/2) n (the
middle of the overlap, as the lever arm; Omega > 0: counter-clockwise seen from +z), so a bead
in solid-body rotation with the drum has no slip; u enters the tangential force
(dem.contact.tangential_mindlin).

Effective radius of the cylinder contact. The contact of a sphere with the concave cylinder
is slightly elliptical: radius R along the axis, R' = (1/R - 1/R_drum)^-1 around it; the
equivalent radius is R* = sqrt(R R') (MODEL.md §2). The mechanics use it by default
(`MechParams.cylinder_radius = "concave"`), so that force, overlap and contact radius of a
wall contact come from one geometry, the same one conduction uses; `"bead"` gives R* = R as
LIGGGHTS uses for any wall (2 % smaller R* for 5 mm beads in the 120 mm drum, i.e. 1 % less
force at a given overlap). On a flat end cap R* = R.
"""
from __future__ import annotations

import math

from numba import njit


def concave_equivalent_radius(R: float, R_drum: float) -> float:
    """R* = sqrt(R R'), R' = (1/R - 1/R_drum)^-1, of a bead on the inside of the cylinder [m]."""
    if not R_drum > R > 0.0:
        raise ValueError("need R_drum > R > 0")
    return R * math.sqrt(R_drum / (R_drum - R))


def wall_radius(kind: int, R: float, R_drum: float, concave: bool = True) -> float:
    """Effective radius of a wall contact: kind 0 cylinder (concave or bead radius), 1 cap (R)."""
    if kind == 0 and concave:
        return concave_equivalent_radius(R, R_drum)
    return R


@njit(cache=True)
def cylinder_contact(x, y, R, R_drum):
    """Overlap and unit normal (pointing into the drum) of a bead on the cylinder.

    Returns (delta, n1, n2, rho); delta <= 0 means no contact."""
    rho = math.sqrt(x * x + y * y)
    delta = rho + R - R_drum
    if delta <= 0.0 or rho == 0.0:
        return delta, 0.0, 0.0, rho
    return delta, -x / rho, -y / rho, rho


@njit(cache=True)
def cap_contact(z, R, half_L):
    """Overlap and normal z-component of a bead with the nearer end cap.

    Returns (delta, n3, z_cap); delta <= 0 means no contact."""
    if z < 0.0:
        return R - (z + half_L), 1.0, -half_L
    return z + R - half_L, -1.0, half_L


@njit(cache=True)
def wall_velocity(Omega, xc, yc):
    """Velocity of the drum wall at (xc, yc): Omega z x r = Omega (-yc, xc, 0) [m/s]."""
    return -Omega * yc, Omega * xc
