"""Set-up of the heat paths beyond the paper (`dem.thermal.paths`) from SI numbers: the gas-gap
table and the radiation coefficients, both from `reduced` (one implementation of each formula).
"""
from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from reduced.gas_gap import GasInputs
from reduced.gas_gap_table import GasGapTable, build_table
from dem.thermal.paths import path_params
from dem.thermal.run import ThermalPaths
from reduced import radiation as rad
from reduced.radiation import RadiationInputs

#: skin of the gas path's near list in bead radii (benchmarks/README.md, "What do the heat
#: paths beyond the paper cost and carry in the thermal DEM?": a wider skin rebuilds less often but checks more pairs per update)
GAS_SKIN_RADII = 1.0


@dataclass(frozen=True)
class PathsInfo:
    """What the set-up computed, for the run's summary."""

    table: GasGapTable | None
    eps_wall_layer: float | None  # eps_WS
    eps_free_surface: float | None  # eps_s
    cell_area: float | None  # pi R^2 / phi_A [m^2]
    wall_layer_gap: float | None  # [m]


def radiation_coefficients(r: RadiationInputs, bead_radius: float) -> tuple[float, float, float]:
    """(sigma eps_WS A_cell, sigma eps_s A_cell, A_cell): the per-bead grey-body coefficients
    [W/K^4] of a wall-layer and a free-surface bead (`dem.thermal.radiation_view`)."""
    if not 0.0 < r.coverage <= 1.0:
        raise ValueError(f"the coverage factor must be in (0, 1], got {r.coverage}")
    cell = math.pi * bead_radius ** 2 / r.coverage
    eps_ws = rad.parallel_plate_emissivity(r.eps_wall, r.eps_bed)
    eps_s = rad.free_surface_emissivity(r.eps_wall, r.eps_bed, r.free_surface_area,
                                        r.open_wall_area)
    return rad.SIGMA * eps_ws * cell, rad.SIGMA * eps_s * cell, cell


def gas_table(gas: GasInputs, bead_radius: float, drum_radius: float, T_low: float,
              T_high: float, pressure_range: tuple[float, float] | None = None) -> GasGapTable:
    """The gas-gap table of a run (`reduced.gas_gap_table.build_table`) from its inputs; a
    `pressure_range` [Pa] when the pressure changes during the run (its mean free paths)."""
    return build_table(conductivity=gas.conductivity, heat_capacity=gas.heat_capacity,
                       molar_mass=gas.molar_mass, pressure=gas.pressure,
                       accommodation=gas.accommodation, roughness=gas.roughness,
                       cutoff=gas.cutoff, bead_radius=bead_radius, drum_radius=drum_radius,
                       T_low=T_low, T_high=T_high, pressure_range=pressure_range)


def build_paths(*, bead_radius: float, drum_radius: float, drum_length: float, T_low: float,
                T_high: float, gas: GasInputs | None = None,
                radiation: RadiationInputs | None = None,
                collisional: tuple[float, float] | None = None,
                pressure_range: tuple[float, float] | None = None
                ) -> tuple[ThermalPaths, PathsInfo]:
    """The `ThermalPaths` of a run of equal beads of `bead_radius` whose temperatures stay in
    [T_low, T_high] (the starting and wall temperatures); None for a path that is off.
    `collisional`: the effective moduli the mechanics use (bead-bead, bead-wall) [Pa]. The gas
    list's skin is `GAS_SKIN_RADII` bead radii."""
    kw = dict(half_length=0.5 * drum_length, skin=GAS_SKIN_RADII * bead_radius)
    table = None
    G = np.zeros((3, 2))
    if gas is not None:
        table = gas_table(gas, bead_radius, drum_radius, T_low, T_high, pressure_range)
        G = table.G
        kw.update(cutoff=gas.cutoff, l_ref=table.l_ref, T_ref=table.T_ref,
                  roughness=gas.roughness, ln_L0=table.ln_L0, d_ln_L=table.d_ln_L)
    eps_ws = eps_s = cell = near = None
    if radiation is not None:
        c_wall, c_free, cell = radiation_coefficients(radiation, bead_radius)
        near = bead_radius  # centre within one diameter of the wall
        kw.update(rad_wall=c_wall, rad_free=c_free, rad_near=near)
        eps_ws = c_wall / (rad.SIGMA * cell)
        eps_s = c_free / (rad.SIGMA * cell)
    if collisional is not None:
        kw.update(Y_soft_bead_bead=collisional[0], Y_soft_bead_wall=collisional[1])
    paths = ThermalPaths(gas=gas is not None, radiation=radiation is not None,
                         pp=path_params(**kw), table=np.ascontiguousarray(G),
                         collisional=collisional is not None)
    return paths, PathsInfo(table, eps_ws, eps_s, cell, near)
