"""Where each bead is with respect to the heat paths beyond the paper, from positions alone:
the geometry `dem.thermal.paths` acts on, for samplers (e.g. a calibration that hands the
reduced model near-wall and free-surface residence statistics; MODEL.md §6 "geometry, not
conductance").

Definitions (the same as the update's, `dem.thermal.paths` and `dem.thermal.radiation_view`):

* surface gaps to the smooth cylinder ``h_cyl = R_drum - |x_xy| - R`` and to the nearer end cap
  ``h_cap = L/2 - |z| - R`` (negative when overlapping: the gas lens takes max(h, 0));
* path state: ``WALL_LAYER`` when the gap to a heated wall (the cylinder; the caps when heated)
  is below one radius (the centre within one diameter of it), else ``FREE_SURFACE`` when the
  ray from the centre along the free-surface normal meets no other bead, else ``INTERIOR``;
* near pairs: pairs whose surfaces are less than ``cutoff`` apart, with their gap.
"""
from __future__ import annotations

import math

import numpy as np
from numba import njit

from dem.neighbors import build_pairs
from dem.thermal.radiation_view import free_surface_beads

INTERIOR, WALL_LAYER, FREE_SURFACE = 0, 1, 2


@njit(cache=True)
def surface_gaps(x, i, R, R_drum, half_L):
    """(h_cyl, h_cap) [m]: bead i's surface gaps to the cylinder and to the nearer end cap."""
    h_cyl = R_drum - math.sqrt(x[i, 0] * x[i, 0] + x[i, 1] * x[i, 1]) - R
    h_cap = half_L - abs(x[i, 2]) - R
    return h_cyl, h_cap


@njit(cache=True)
def path_states(x, radius, R_drum, half_L, heated_caps, wall_gap, state):
    """Fill `wall_gap` [m] (the gap to the nearest heated wall, >= 0) and `state` (int8:
    `INTERIOR`, `WALL_LAYER`, `FREE_SURFACE`) for every bead (module docstring)."""
    n = x.shape[0]
    surface = np.zeros(n, np.int64)
    free_surface_beads(x, radius, R_drum, half_L, surface)
    for i in range(n):
        h_cyl, h_cap = surface_gaps(x, i, radius[i], R_drum, half_L)
        h = h_cyl
        if heated_caps and h_cap < h:
            h = h_cap
        wall_gap[i] = max(h, 0.0)
        if h < radius[i]:
            state[i] = WALL_LAYER
        elif surface[i] == 1:
            state[i] = FREE_SURFACE
        else:
            state[i] = INTERIOR


@njit(cache=True)
def near_pair_gaps(x, radius, cutoff, R_drum, half_L):
    """(i, j, h): the pairs i < j whose surfaces are less than `cutoff` apart, sorted by (i, j),
    and their gaps h [m] (0 when touching)."""
    lo = np.array([-R_drum, -R_drum, -half_L])
    hi = np.array([R_drum, R_drum, half_L])
    ci, cj = build_pairs(x, radius, cutoff, lo, hi)
    h = np.empty(ci.shape[0])
    for k in range(ci.shape[0]):
        i = ci[k]
        j = cj[k]
        d0 = x[i, 0] - x[j, 0]
        d1 = x[i, 1] - x[j, 1]
        d2 = x[i, 2] - x[j, 2]
        h[k] = max(math.sqrt(d0 * d0 + d1 * d1 + d2 * d2) - radius[i] - radius[j], 0.0)
    return ci, cj, h
