"""Gas-gap conductances for the thermal DEM and the reduced model, tabulated from
`reduced.gas_gap` (docs/model.md §5, docs/sources.md §4.1).

The gap-lens integral of `reduced.gas_gap.lens_conductance`,

    G = 2 pi lam_g int_0^R r dr / (s(r) + l + delta),   s(r) = h + sag(1/R, r) + sag(k_2, r),

depends on the surface separation h, the modified mean free path l and the roughness delta only
through their sum L = h + l + delta. So one table G(L) per geometry covers every pair of a run
at every temperature: the kernel looks up L with the pair's own h and l(T). Three geometries
(rows of the table): a bead on the concave cylinder (k_2 = -1/R_drum), on a flat end cap
(k_2 = 0) and two equal beads (k_2 = 1/R). Nodes are equally spaced in ln L (G is close to
linear in ln L near a contact), and linear interpolation in ln L between `NODES` nodes is
within `GasGapTable.error` (the largest relative error at the mid-points, measured when the
table is built; ~2e-7 for the paper's beads) of the integral itself.

With constant gas properties (the scene's `[process.gas]`) the modified mean free path is
proportional to sqrt(T) (`reduced.gas_gap.modified_mean_free_path`), so the kernel takes
l(T) = l_ref sqrt(T / T_ref) with l_ref computed by `reduced.gas_gap` at T_ref; the gas in a gap
is at the mean of its two surfaces' temperatures (as the penetration model's T_m).
"""
from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
from numba import njit

from reduced import gas_gap

ROW_CYLINDER = 0
ROW_CAP = 1
ROW_PAIR = 2
NODES = 513


@dataclass(frozen=True)
class GasGapTable:
    """G(L) [W/K] on nodes ``ln L = ln_L0 + k d_ln_L``, rows `ROW_*`; `error` the measured
    relative interpolation error (mid-points); `l_ref` [m] the mean free path at `T_ref` [K]."""

    G: np.ndarray  # (3, NODES)
    ln_L0: float
    d_ln_L: float
    l_ref: float
    T_ref: float
    roughness: float
    cutoff: float
    error: float


def build_table(*, conductivity: float, heat_capacity: float, molar_mass: float,
                pressure: float, accommodation: float, roughness: float, cutoff: float,
                bead_radius: float, drum_radius: float, T_low: float, T_high: float,
                nodes: int = NODES, pressure_range: tuple[float, float] | None = None
                ) -> GasGapTable:
    """The table for one run: every gap up to ``cutoff`` at every gas temperature in
    ``[T_low, T_high]`` (a bead's temperature stays between the starting and the wall
    temperatures, docs/model.md §1; the range is padded by 1 % either side). `l_ref` is at
    `pressure`; with a `pressure_range` (lowest, highest) [Pa] of a run whose pressure changes
    the table spans every mean free path of it (l ~ 1/p)."""
    if not (0.0 < T_low <= T_high):
        raise ValueError("need 0 < T_low <= T_high")
    T_ref = T_high
    l_ref = gas_gap.modified_mean_free_path(conductivity, heat_capacity, molar_mass, pressure,
                                            T_ref, accommodation)
    lo, hi = pressure_range if pressure_range is not None else (pressure, pressure)
    L_lo = (l_ref * (pressure / max(hi, pressure)) * math.sqrt(T_low / T_ref) + roughness) * 0.99
    L_hi = (cutoff + l_ref * (pressure / min(lo, pressure)) + roughness) * 1.01
    u = np.linspace(math.log(L_lo), math.log(L_hi), nodes)
    um = 0.5 * (u[1:] + u[:-1])
    R = bead_radius
    curvatures = {ROW_CYLINDER: -1.0 / drum_radius, ROW_CAP: 0.0, ROW_PAIR: 1.0 / R}
    G = np.empty((3, nodes))
    err = 0.0
    for row, k2 in curvatures.items():
        # L enters lens_conductance only as h + l + delta: pass it whole as the mean free path
        G[row] = [gas_gap.lens_conductance(conductivity, math.exp(v), R, k2) for v in u]
        mid = np.array([gas_gap.lens_conductance(conductivity, math.exp(v), R, k2) for v in um])
        err = max(err, float(np.max(np.abs(0.5 * (G[row, 1:] + G[row, :-1]) / mid - 1.0))))
    return GasGapTable(G=G, ln_L0=float(u[0]), d_ln_L=float(u[1] - u[0]), l_ref=l_ref,
                       T_ref=T_ref, roughness=roughness, cutoff=cutoff, error=err)


@njit(cache=True)
def mean_free_path(l_ref, T_ref, T):
    """l(T) = l_ref sqrt(T / T_ref) [m] (constant gas properties; module docstring)."""
    return l_ref * math.sqrt(T / T_ref)


@njit(cache=True)
def table_conductance(G, row, ln_L0, d_ln_L, L):
    """G(L) [W/K] by linear interpolation in ln L (linear extrapolation past the ends)."""
    u = (math.log(L) - ln_L0) / d_ln_L
    n = G.shape[1]
    k = int(math.floor(u))
    if k < 0:
        k = 0
    elif k > n - 2:
        k = n - 2
    f = u - k
    return G[row, k] * (1.0 - f) + G[row, k + 1] * f
