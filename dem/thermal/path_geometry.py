"""Where each bead is with respect to the heat paths beyond the paper, from positions alone:
the geometry `dem.thermal.paths` acts on, for samplers (e.g. a calibration that hands the
reduced model near-wall and free-surface residence statistics; docs/model.md §6 "geometry, not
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
def pair_surface_gap(x, radius, i, j):
    """The surface gap of beads i and j [m] (negative when they overlap)."""
    d0 = x[i, 0] - x[j, 0]
    d1 = x[i, 1] - x[j, 1]
    d2 = x[i, 2] - x[j, 2]
    return math.sqrt(d0 * d0 + d1 * d1 + d2 * d2) - radius[i] - radius[j]


@njit(cache=True)
def near_pair_gaps(x, radius, cutoff, R_drum, half_L):
    """(i, j, h): the pairs i < j whose surfaces are less than `cutoff` apart, sorted by (i, j),
    and their gaps h [m] (0 when touching)."""
    lo = np.array([-R_drum, -R_drum, -half_L])
    hi = np.array([R_drum, R_drum, half_L])
    ci, cj = build_pairs(x, radius, cutoff, lo, hi)
    h = np.empty(ci.shape[0])
    for k in range(ci.shape[0]):
        h[k] = max(pair_surface_gap(x, radius, ci[k], cj[k]), 0.0)
    return ci, cj, h


#: bits of a bead's layer flags (`layer_flags`)
LAYER_CYLINDER, LAYER_CAP, LAYER_FREE = 1, 2, 4
#: a surface gap's code: 0 .. GAP_CODE_MAX across [0, cutoff); `GAP_CODE_BEYOND` at or past it
GAP_CODE_MAX, GAP_CODE_BEYOND = 254, 255


@njit(cache=True)
def gap_code(h, cutoff):
    """A surface gap [m] as one byte: 0 (touching) .. 254 across [0, cutoff), 255 beyond it
    (resolution cutoff/254: 2 um at the default 0.5 mm, against a mean free path of 0.3 mm)."""
    if not h < cutoff:
        return GAP_CODE_BEYOND
    if h <= 0.0:
        return 0
    return min(GAP_CODE_MAX, int(h / cutoff * GAP_CODE_MAX + 0.5))


@njit(cache=True)
def gap_from_code(code, cutoff):
    """Inverse of `gap_code` within the cut-off [m]."""
    return code * cutoff / GAP_CODE_MAX


@njit(cache=True)
def wall_frame(x, radius, R_drum, half_L, cutoff, cyl_code, cap_code, flags):
    """One frame's wall geometry of every bead: the gap codes to the cylinder and to the nearer
    end cap (`gap_code`) and the layer flags (`LAYER_CYLINDER` / `LAYER_CAP`: the centre within
    one diameter of that wall, `LAYER_FREE`: unshadowed along the free-surface normal; the
    definitions of `path_states` with the caps kept apart, since whether they are heated is the
    thermal scene's choice)."""
    n = x.shape[0]
    surface = np.zeros(n, np.int64)
    free_surface_beads(x, radius, R_drum, half_L, surface)
    for i in range(n):
        h_cyl, h_cap = surface_gaps(x, i, radius[i], R_drum, half_L)
        cyl_code[i] = gap_code(h_cyl, cutoff)
        cap_code[i] = gap_code(h_cap, cutoff)
        f = 0
        if h_cyl < radius[i]:
            f |= LAYER_CYLINDER
        if h_cap < radius[i]:
            f |= LAYER_CAP
        if surface[i] == 1:
            f |= LAYER_FREE
        flags[i] = f
