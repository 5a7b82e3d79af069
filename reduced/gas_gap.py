"""Heat conduction through the rarefied vapour in the gap between a bead and the wall or another
bead (docs/model.md §5, docs/sources.md §4.1): pure functions of SI floats.

The gas between two smooth surfaces a local distance `s` apart conducts, per unit area,

    q = lam_g (T_1 - T_2) / (s + l + delta)

with `l` the *modified mean free path* (the two Smoluchowski temperature-jump distances, the
free-molecular limit included) and `delta` the surface roughness (Schlünder 1984, Chem. Eng.
Process. 18:31; docs/sources.md §4.1 [M]):

    l = 2 (2 - gamma)/gamma * sqrt(2 pi R T / M) * lam_g / (p (2 c_p - R/M))

Integrating this flux over the projected disc of a sphere that touches a plane gives
Schlünder's wall-to-particle coefficient in closed form (`schlunder_coefficient`):

    alpha_WP* = (4 lam_g/d) [(1 + 2 (l + delta)/d) ln(1 + d/(2 (l + delta))) - 1]

Limits: at high pressure `l -> 0` and `alpha_WP*` tends to the continuum value of a gap bounded
by the roughness, independent of p; at low pressure `l >> d` and `alpha_WP* -> lam_g / l`, which
is proportional to p (free-molecular).

`lens_conductance` is the same integral for any pair (sphere-plane, sphere-sphere, a sphere on the
concave drum wall) at any surface separation `h >= 0`, by Gauss-Legendre quadrature in a
logarithmic variable that resolves the narrow neck at the contact (module notes at the function).
`pair_gap_conductance` adds the stated cut-off: pairs farther apart than `cutoff` carry none.
`lens_table` tabulates G(h) up to the cut-off, uniform in ln(h + l + delta), for kernels that
interpolate instead of integrating per pair.
"""
from __future__ import annotations

import math
from dataclasses import dataclass
from functools import lru_cache

import numpy as np


@dataclass(frozen=True)
class GasInputs:
    """[process.gas] and the drum pressure, SI: the gas gap's inputs for the DEM, the reduced
    model and the penetration model alike."""

    conductivity: float  # [W/(m K)] of the vapour
    heat_capacity: float  # [J/(kg K)]
    molar_mass: float  # [kg/mol]
    pressure: float  # [Pa]
    accommodation: float
    roughness: float  # [m]
    cutoff: float  # [m] surface gap beyond which the gas path is not counted
    coverage: float  # phi_A: a bead's wall cell is pi R^2 / phi_A


R_GAS = 8.314462618  # [J/(mol K)] molar gas constant (CODATA 2018)


def modified_mean_free_path(conductivity: float, heat_capacity: float, molar_mass: float,
                            pressure: float, temperature: float, accommodation: float) -> float:
    """Modified mean free path ``l`` of the gas [m] (Schlünder 1984; docs/sources.md §4.1).

    ``l = 2 (2 - gamma)/gamma * sqrt(2 pi R T / M) * lam_g / (p (2 c_p - R/M))``

    Parameters
    ----------
    conductivity : lam_g [W/(m K)]
    heat_capacity : c_p of the gas [J/(kg K)]; must exceed R/(2 M)
    molar_mass : M [kg/mol]
    pressure : p [Pa]
    temperature : T [K], of the gas in the gap
    accommodation : gamma in (0, 1], thermal accommodation coefficient
    """
    if not 0.0 < accommodation <= 1.0:
        raise ValueError(f"accommodation coefficient must be in (0, 1], got {accommodation}")
    denom = 2.0 * heat_capacity - R_GAS / molar_mass
    if not denom > 0.0:
        raise ValueError(f"the gas heat capacity {heat_capacity:g} J/(kg K) must exceed R/(2M) = "
                         f"{R_GAS / (2.0 * molar_mass):.4g} J/(kg K)")
    if not (pressure > 0.0 and temperature > 0.0):
        raise ValueError("pressure and temperature must be positive")
    return (2.0 * (2.0 - accommodation) / accommodation
            * math.sqrt(2.0 * math.pi * R_GAS * temperature / molar_mass)
            * conductivity / (pressure * denom))


def schlunder_coefficient(conductivity: float, diameter: float, mean_free_path: float,
                          roughness: float = 0.0) -> float:
    """Schlünder's wall-to-particle coefficient alpha_WP* [W/(m^2 K)] (docs/sources.md §4.1).

    ``alpha_WP* = (4 lam_g/d) [(1 + 2 L/d) ln(1 + d/(2 L)) - 1]``, ``L = l + delta``: the gap flux
    ``lam_g / (s + L)`` integrated over the projected disc ``pi d^2/4`` of a sphere touching a
    plane, divided by that disc. ``L = 0`` (continuum, smooth) diverges logarithmically.
    """
    L = mean_free_path + roughness
    if not L > 0.0:
        raise ValueError("l + roughness must be positive (the smooth continuum gap diverges)")
    x = 2.0 * L / diameter
    # (1 + x) ln(1 + 1/x) - 1 loses digits for x >> 1: its series is 1/(2x) - 1/(6x^2) + ...
    if x > 1e4:
        bracket = 1.0 / (2.0 * x) - 1.0 / (6.0 * x * x) + 1.0 / (12.0 * x**3)
    else:
        bracket = (1.0 + x) * math.log1p(1.0 / x) - 1.0
    return 4.0 * conductivity / diameter * bracket


@lru_cache(maxsize=16)
def _gauss_legendre(n: int) -> tuple[np.ndarray, np.ndarray]:
    x, w = np.polynomial.legendre.leggauss(n)
    return x, w


def _sag(k: float, r2: np.ndarray) -> np.ndarray:
    """Height of a sphere cap of signed curvature k above its tangent plane at r^2:
    ``k r^2 / (1 + sqrt(1 - k^2 r^2))`` (0 for a plane, negative for a concave surface)."""
    return k * r2 / (1.0 + np.sqrt(np.maximum(1.0 - k * k * r2, 0.0)))


def lens_conductance(conductivity: float, mean_free_path: float, radius: float,
                     other_curvature: float = 0.0, separation: float = 0.0,
                     roughness: float = 0.0, cut_radius: float | None = None,
                     points: int = 32) -> float:
    """Gas-gap conductance G [W/K] between a sphere and a second surface (gap-lens integral).

    ``G = 2 pi lam_g int_0^{r_c} r dr / (s(r) + l + delta)``, with the local gap
    ``s(r) = h + sag(1/R, r) + sag(k_2, r)`` between a sphere of radius R and a surface of signed
    curvature ``k_2`` (0: plane; 1/R_2: another sphere; -1/R_drum: the concave drum wall), whose
    closest points are ``h`` apart (a contact's overlap counts as ``h = 0``).

    Cut-off of the lens: ``r_c = cut_radius`` (default R, the whole projected disc, as in
    Schlünder's ``alpha_WP*``; for sphere-plane G = alpha_WP* pi R^2 exactly).

    Quadrature: with ``rho = R - sqrt(R^2 - r^2)`` (so ``r dr = (R - rho) d rho``, smooth up to
    ``r = R``) and ``rho = rho_0 (e^tau - 1)``, ``rho_0 = (h + l + delta) R*/R`` the width of the
    neck (``1/R* = 1/R + k_2``), the integrand is smooth in ``tau``; ``points``-point
    Gauss-Legendre on ``[0, ln(1 + rho_c/rho_0)]``.

    Parameters
    ----------
    conductivity : lam_g [W/(m K)]
    mean_free_path : l [m] (`modified_mean_free_path`)
    radius : R of the (smaller, convex) sphere [m]
    other_curvature : k_2 [1/m], with ``-1/R < k_2 <= 1/R``
    separation : h [m]; negative values (overlap) are taken as 0
    roughness : delta [m]
    cut_radius : r_c [m], 0 < r_c <= R
    points : Gauss-Legendre points
    """
    R = radius
    k2 = other_curvature
    if not (R > 0.0 and -1.0 / R < k2 <= 1.0 / R * (1.0 + 1e-12)):
        raise ValueError("need R > 0 and -1/R < k_2 <= 1/R (the smaller convex sphere first)")
    h = max(separation, 0.0)
    L = h + mean_free_path + roughness
    if not L > 0.0:
        raise ValueError("h + l + roughness must be positive (the smooth continuum gap diverges)")
    rc = R if cut_radius is None else cut_radius
    if not 0.0 < rc <= R * (1.0 + 1e-12):
        raise ValueError("cut_radius must be in (0, R]")
    rc = min(rc, R)
    rho_c = R - math.sqrt(max(R * R - rc * rc, 0.0))
    R_star = 1.0 / (1.0 / R + k2)
    rho0 = L * R_star / R
    tau_c = math.log1p(rho_c / rho0)
    x, w = _gauss_legendre(points)
    tau = 0.5 * tau_c * (x + 1.0)
    rho = rho0 * np.expm1(tau)
    r2 = rho * (2.0 * R - rho)
    s_plus_L = L + rho + _sag(k2, r2)
    f = (R - rho) * (rho + rho0) / s_plus_L
    return 2.0 * math.pi * conductivity * 0.5 * tau_c * float(np.dot(w, f))


def pair_gap_conductance(conductivity: float, mean_free_path: float, radius: float,
                         other_curvature: float, separation: float, cutoff: float,
                         roughness: float = 0.0, points: int = 32) -> float:
    """`lens_conductance` for a pair whose surfaces are ``separation`` apart, and 0 beyond the
    stated cut-off distance ``cutoff`` (the pair is then not a near neighbour) [W/K]."""
    if separation > cutoff:
        return 0.0
    return lens_conductance(conductivity, mean_free_path, radius, other_curvature, separation,
                            roughness, None, points)


def lens_table(conductivity: float, mean_free_path: float, radius: float, other_curvature: float,
               cutoff: float, roughness: float = 0.0, n: int = 65) -> tuple[np.ndarray, np.ndarray]:
    """``(h, G)``: `lens_conductance` at ``n`` separations from 0 to ``cutoff``, equally spaced in
    ``ln(h + l + delta)`` (G varies about logarithmically in it), for linear interpolation in
    that variable. Beyond ``cutoff`` the conductance is 0 (`pair_gap_conductance`)."""
    L = mean_free_path + roughness
    if not L > 0.0:
        raise ValueError("l + roughness must be positive")
    u = np.linspace(math.log(L), math.log(cutoff + L), n)
    h = np.exp(u) - L
    h[0] = 0.0
    G = np.array([lens_conductance(conductivity, mean_free_path, radius, other_curvature, hk, roughness)
                  for hk in h])
    return h, G
