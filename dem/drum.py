"""The drum: an analytic rotating cylinder of inner radius R_drum about the z axis, closed by
two flat end caps at z = -L/2 and z = +L/2 that turn with it (docs/scene-reference.md, frame).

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
equivalent radius is R* = sqrt(R R') (docs/model.md §2). The mechanics use it by default
(`MechParams.cylinder_radius = "concave"`), so that force, overlap and contact radius of a
wall contact come from one geometry, the same one conduction uses; `"bead"` gives R* = R as
LIGGGHTS uses for any wall (2 % smaller R* for 5 mm beads in the 120 mm drum, i.e. 1 % less
force at a given overlap). On a flat end cap R* = R.

The compiled step (dem.step) evaluates this geometry per bead, next to the forces, with the
radii of `dem.contact.geometry`.
`MechParams.cylinder_facets = n` replaces the cylinder by a regular n-gon prism turning with
the drum (an experiment that mimics the anchor's triangle mesh; see dem.params).
"""
from __future__ import annotations

from dem.contact.geometry import cylinder_radius



def concave_equivalent_radius(R: float, R_drum: float) -> float:
    """R* = sqrt(R R'), R' = (1/R - 1/R_drum)^-1, of a bead on the inside of the cylinder [m]."""
    if not R_drum > R > 0.0:
        raise ValueError("need R_drum > R > 0")
    return cylinder_radius(R, R_drum)


def wall_radius(kind: int, R: float, R_drum: float, concave: bool = True) -> float:
    """Effective radius of a wall contact: kind 0 cylinder (concave or bead radius), 1 cap (R)."""
    if kind == 0 and concave:
        return concave_equivalent_radius(R, R_drum)
    return R
