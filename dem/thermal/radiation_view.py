"""Which beads the hot wall radiates to in the thermal DEM, and with what exchange factor
(docs/model.md §5; the grey-body formulas are `reduced.radiation`'s).

View-factor model (stated; two kinds of bead receive radiation, every other bead none):

* **Wall layer.** A bead whose centre lies within one diameter of the heated wall (surface gap
  to the cylinder, or to a heated end cap, below one radius: the first layer of a packing
  against the wall, a bead resting on it or rolling just off it) faces the wall as Schlünder's
  first particle layer does: two parallel grey plates over the bead's wall cell
  ``A_cell = pi R^2 / phi_A`` (``phi_A`` the coverage factor), so it receives
  ``Q = sigma eps_WS A_cell (T_w^4 - T^4)``, ``eps_WS = 1/(1/eps_W + 1/eps_bed - 1)``
  (`reduced.radiation.wall_bead_flow`).
* **Free bed surface.** A bead that is not in a wall layer and whose view of the open drum is
  unobstructed: the ray from its centre along the free-surface normal ``n_s`` meets no other
  bead. ``n_s`` points from the bed's centroid (in the cross-section) to the drum axis, which
  is perpendicular to the chord of a bed segment at any inclination. Such a bead takes its
  cell ``A_cell`` of the free surface in the two-surface enclosure of `reduced.radiation`
  (free surface and uncovered wall, adiabatic end caps re-radiating, ``F_so = 1``):
  ``Q = sigma eps_s A_cell (T_w^4 - T^4)``,
  ``1/eps_s = 1/eps_bed + (1 - eps_W)/eps_W A_s/A_o`` with the bed's segment areas.
  Beads in flight (cataracting, bouncing down the surface) count as surface beads too.

Beads deeper in the bed exchange no radiation (the bed's own radiative conductivity between
beads, ~1e-3 W/(m K) at 250 K, is left out). The kernel linearises each interval exactly at its
start: ``K_rad = sigma eps A (T_w^2 + T^2)(T_w + T)``, so ``K_rad (T_w - T)`` is the grey-body
flow at the bead's temperature then; a bead on the sublimation plateau receives exactly
``sigma eps A (T_w^4 - T_sub^4)``.
"""
from __future__ import annotations

import math

import numpy as np
from numba import njit

from dem.neighbors import bucket_by_cell


@njit(cache=True)
def radiative_conductance(coefficient, T_wall, T):
    """K_rad = c (T_w^2 + T^2)(T_w + T) [W/K], c = sigma eps A [W/K^4]: K_rad (T_w - T) is
    c (T_w^4 - T^4)."""
    return coefficient * (T_wall * T_wall + T * T) * (T_wall + T)


@njit(cache=True)
def free_surface_normal(x):
    """Unit vector (x, y) from the bed's centroid in the cross-section to the drum axis
    ((0, 1) when the centroid is on the axis, e.g. a centrifuged bed)."""
    n = x.shape[0]
    cx = 0.0
    cy = 0.0
    for i in range(n):
        cx += x[i, 0]
        cy += x[i, 1]
    norm = math.sqrt(cx * cx + cy * cy)
    if norm == 0.0:
        return 0.0, 1.0
    return -cx / norm, -cy / norm


@njit(cache=True)
def free_surface_beads(x, radius, R_drum, half_L, out):
    """out[i] = 1 when the ray from bead i's centre along the free-surface normal meets no
    other bead (module docstring), else 0.

    Bead j blocks i when it lies ahead along n_s (s_j > s_i) and its centre is within R_j of
    the ray. Beads are binned on the plane normal to n_s (coordinates u across the drum and z
    along its axis) in square cells of at least R_max, so a blocker is in the 3 x 3 cells
    around i: linear in the bead count."""
    n = x.shape[0]
    if n == 0:
        return
    nx, ny = free_surface_normal(x)
    r_max = radius.max()
    nu = max(1, int(math.floor(2.0 * R_drum / r_max)))
    nz = max(1, int(math.floor(2.0 * half_L / r_max)))
    wu = 2.0 * R_drum / nu
    wz = 2.0 * half_L / nz
    cell = np.empty(n, np.int64)
    cu = np.empty(n, np.int64)
    cz = np.empty(n, np.int64)
    s = np.empty(n)
    u = np.empty(n)
    for i in range(n):
        s[i] = x[i, 0] * nx + x[i, 1] * ny
        u[i] = -x[i, 0] * ny + x[i, 1] * nx
        a = int(math.floor((u[i] + R_drum) / wu))
        b = int(math.floor((x[i, 2] + half_L) / wz))
        a = min(max(a, 0), nu - 1)
        b = min(max(b, 0), nz - 1)
        cu[i] = a
        cz[i] = b
        cell[i] = a * nz + b
    start, items = bucket_by_cell(cell, nu * nz)
    for i in range(n):
        free = 1
        for a in range(max(cu[i] - 1, 0), min(cu[i] + 2, nu)):
            for b in range(max(cz[i] - 1, 0), min(cz[i] + 2, nz)):
                c = a * nz + b
                for q in range(start[c], start[c + 1]):
                    j = items[q]
                    if j == i or s[j] <= s[i]:
                        continue
                    du = u[j] - u[i]
                    dz = x[j, 2] - x[i, 2]
                    if du * du + dz * dz < radius[j] * radius[j]:
                        free = 0
                        break
                if free == 0:
                    break
            if free == 0:
                break
        out[i] = free
