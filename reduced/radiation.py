"""Thermal radiation from the hot drum wall to the beads (docs/model.md §5, docs/sources.md §4.1 and
§9): grey, diffuse surfaces; pure functions of SI floats (temperatures in K).

View-factor model (stated):

* **Beads on the wall.** The first layer of beads faces the covered wall as a grey surface
  parallel to it (Schlünder's picture): the net flow over a covered wall area ``A`` is
  ``sigma eps_WS A (T_w^4 - T^4)``, ``eps_WS = 1/(1/eps_W + 1/eps_bed - 1)`` (two parallel
  plates); linearised, ``alpha_rad = 4 C_WS T_m^3`` with ``C_WS = sigma eps_WS`` and
  ``T_m = (T_w + T)/2``. One bead on the wall takes the wall cell ``pi r^2 / phi_A`` (``phi_A``
  the coverage factor: the fraction of the covered wall under the beads' projected discs), so
  ``N_wall`` beads on a covered area ``A_W = N_wall pi r^2 / phi_A`` receive the same as the layer.
* **Free bed surface.** The flat free surface (the chord of the bed segment, ``A_s = 2 R sin(eps)
  L``) sees only the uncovered wall arc (``A_o = (2 pi - 2 eps) R L``) and the end caps, which
  (adiabatic, in vacuum) re-radiate what they receive: a two-surface enclosure with ``F_so = 1``
  (exact for a long drum), ``Q = sigma eps_s A_s (T_w^4 - T^4)``,
  ``1/eps_s = 1/eps_bed + (1 - eps_W)/eps_W * A_s/A_o``. A bead on the free surface takes
  ``pi r^2 / phi_A`` of it.
* **Inside the bed** (for the penetration model's bed conductivity): the radiative conductivity
  of a packed bed, ``lam_rad = 4 sigma T^3 d / (2/eps_bed - 1)`` (Zehner-Bauer-Schlünder form,
  VDI Heat Atlas [M]).
"""
from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np


@dataclass(frozen=True)
class RadiationInputs:
    """Emissivities and the bed's segment areas (`free_surface_areas`), SI: the radiation's
    inputs for the DEM, the reduced model and the penetration model alike."""

    eps_wall: float
    eps_bed: float
    coverage: float  # phi_A: a bead's wall (or free-surface) cell is pi R^2 / phi_A
    free_surface_area: float  # A_s [m^2]
    open_wall_area: float  # A_o [m^2]


SIGMA = 5.670374419e-8  # [W/(m^2 K^4)] Stefan-Boltzmann constant (CODATA 2018)


def _check_emissivity(*eps: float) -> None:
    for e in eps:
        if not 0.0 < e <= 1.0:
            raise ValueError(f"an emissivity must be in (0, 1], got {e}")


def parallel_plate_emissivity(eps_wall: float, eps_bed: float) -> float:
    """``eps_WS = 1/(1/eps_W + 1/eps_bed - 1)``: exchange factor of two parallel grey plates."""
    _check_emissivity(eps_wall, eps_bed)
    return 1.0 / (1.0 / eps_wall + 1.0 / eps_bed - 1.0)


def exchange_coefficient(eps_wall: float, eps_bed: float) -> float:
    """``C_WS = sigma / (1/eps_W + 1/eps_bed - 1)`` [W/(m^2 K^4)] (docs/sources.md §4.1)."""
    return SIGMA * parallel_plate_emissivity(eps_wall, eps_bed)


def linearised_coefficient(T_wall: float, T: float, eps_wall: float, eps_bed: float) -> float:
    """``alpha_rad = 4 C_WS T_m^3``, ``T_m = (T_w + T)/2`` [W/(m^2 K)] (Schlünder's linearisation;
    exact would be ``C_WS (T_w^2 + T^2)(T_w + T)``, within 1 % for 250 K against 293 K)."""
    T_m = 0.5 * (T_wall + T)
    return 4.0 * exchange_coefficient(eps_wall, eps_bed) * T_m**3


def net_flow(eps_eff: float, area: float, T_wall: float, T: float) -> float:
    """``Q = sigma eps_eff A (T_w^4 - T^4)`` [W], positive into the colder surface."""
    return SIGMA * eps_eff * area * (T_wall**4 - T**4)


def wall_bead_flow(T_wall: float, T: float, radius: float, eps_wall: float, eps_bed: float,
                   coverage: float) -> float:
    """Net radiation [W] from the wall to one bead on it (its wall cell ``pi r^2 / phi_A``)."""
    if not 0.0 < coverage <= 1.0:
        raise ValueError(f"the coverage factor must be in (0, 1], got {coverage}")
    return net_flow(parallel_plate_emissivity(eps_wall, eps_bed), math.pi * radius**2 / coverage,
                    T_wall, T)


def free_surface_areas(drum_radius: float, length: float, half_angle: float) -> tuple[float, float]:
    """(free bed surface ``2 R sin(eps) L``, uncovered wall ``(2 pi - 2 eps) R L``) [m^2] of a
    bed segment of half central angle ``eps`` [rad]."""
    return (2.0 * drum_radius * math.sin(half_angle) * length,
            (2.0 * math.pi - 2.0 * half_angle) * drum_radius * length)


def free_surface_emissivity(eps_wall: float, eps_bed: float, surface_area: float,
                            open_wall_area: float) -> float:
    """``eps_s = 1 / (1/eps_bed + (1 - eps_W)/eps_W * A_s/A_o)``: the free surface in a
    two-surface enclosure with the uncovered wall, ``F_so = 1`` (module docstring)."""
    _check_emissivity(eps_wall, eps_bed)
    return 1.0 / (1.0 / eps_bed + (1.0 - eps_wall) / eps_wall * surface_area / open_wall_area)


def bed_radiative_conductivity(T: float, diameter: float, eps_bed: float) -> float:
    """``lam_rad = 4 sigma T^3 d / (2/eps_bed - 1)`` [W/(m K)] of a packed bed of beads."""
    _check_emissivity(eps_bed)
    return 4.0 * SIGMA * T**3 * diameter / (2.0 / eps_bed - 1.0)


def enclosure_net_flows(areas, emissivities, view_factors, temperatures) -> np.ndarray:
    """Net radiative flow leaving each grey diffuse surface of a closed enclosure [W].

    Radiosities ``J_i = eps_i sigma T_i^4 + (1 - eps_i) sum_j F_ij J_j``; net flow leaving
    ``q_i = A_i (J_i - sum_j F_ij J_j)``. The flows sum to zero (energy). View factors must close
    (rows sum to 1) and be reciprocal (``A_i F_ij = A_j F_ji``).
    """
    A = np.asarray(areas, dtype=float)
    eps = np.asarray(emissivities, dtype=float)
    F = np.asarray(view_factors, dtype=float)
    T = np.asarray(temperatures, dtype=float)
    _check_emissivity(*eps)
    if not np.allclose(F.sum(axis=1), 1.0, rtol=0, atol=1e-12):
        raise ValueError("view factors of a closed enclosure: each row must sum to 1")
    AF = A[:, None] * F
    if not np.allclose(AF, AF.T, rtol=1e-12, atol=0):
        raise ValueError("view factors must be reciprocal: A_i F_ij = A_j F_ji")
    n = A.size
    M = np.eye(n) - (1.0 - eps)[:, None] * F
    J = np.linalg.solve(M, eps * SIGMA * T**4)
    return A * (J - F @ J)
