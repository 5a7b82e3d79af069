"""The ice/vapour equilibrium: IAPWS R14-08 sublimation pressure of ice Ih and its inverse.

Used by the scene loader to compute `T_sub` from the drum pressure when a scene does not state
it (docs/model.md §1, §3; docs/sources.md §7).

Wagner, Riethmann, Feistel, Harvey, "New equations for the sublimation pressure and melting
pressure of H2O ice Ih", J. Phys. Chem. Ref. Data 40 (2011) 043103 (IAPWS R14-08(2011)):

    ln(p_sub / p_t) = θ⁻¹ Σ_{i=1}^{3} a_i θ^{b_i},   θ = T / T_t,

valid for 50 K <= T <= T_t = 273.16 K, p_t = 611.657 Pa.
"""
from __future__ import annotations

import math

import numpy as np

TRIPLE_POINT_TEMPERATURE = 273.16  # [K]
MELTING = 273.15  # [K] an icy bead above it melts back, whatever the product
TRIPLE_POINT_PRESSURE = 611.657  # [Pa]
LOWEST_TEMPERATURE = 50.0  # [K], lower end of the correlation's range
_A = (-21.2144006, 27.3203819, -6.10598130)
_B = (0.00333333333, 1.20666667, 1.70333333)


def sublimation_pressure(temperature: float) -> float:
    """Sublimation pressure of ice Ih [Pa] at ``temperature`` [K] (IAPWS R14-08)."""
    theta = temperature / TRIPLE_POINT_TEMPERATURE
    s = sum(a * theta**b for a, b in zip(_A, _B))
    return TRIPLE_POINT_PRESSURE * math.exp(s / theta)


LOWEST_PRESSURE = sublimation_pressure(LOWEST_TEMPERATURE)  # [Pa], about 1.9e-40 Pa


def sublimation_temperature(pressure: float) -> float:
    """The temperature [K] at which ice Ih is in equilibrium with its vapour at ``pressure`` [Pa].

    Inverts `sublimation_pressure` by bisection on ``ln p`` (monotonic in T over the range) to
    within 1e-10 K. Raises `ValueError` outside ``[LOWEST_PRESSURE, TRIPLE_POINT_PRESSURE]``.
    """
    if not LOWEST_PRESSURE <= pressure <= TRIPLE_POINT_PRESSURE:
        raise ValueError(
            f"{pressure:g} Pa is outside the range of the IAPWS R14-08 sublimation curve "
            f"({LOWEST_PRESSURE:.2g} Pa to the triple point, {TRIPLE_POINT_PRESSURE} Pa)"
        )
    target = math.log(pressure)
    lo, hi = LOWEST_TEMPERATURE, TRIPLE_POINT_TEMPERATURE
    while hi - lo > 1e-10:
        mid = 0.5 * (lo + hi)
        if math.log(sublimation_pressure(mid)) < target:
            lo = mid
        else:
            hi = mid
    return 0.5 * (lo + hi)


def sublimation_temperatures(pressures) -> np.ndarray:
    """`sublimation_temperature` of every pressure of an array [K] (the same bisection, all at
    once: a recipe's pressure at each of thousands of steps)."""
    p = np.asarray(pressures, dtype=float)
    if p.size and not (np.all(p >= LOWEST_PRESSURE) and np.all(p <= TRIPLE_POINT_PRESSURE)):
        bad = float(p[(p < LOWEST_PRESSURE) | (p > TRIPLE_POINT_PRESSURE)].ravel()[0])
        sublimation_temperature(bad)  # raises its ValueError
    target = np.log(p)
    lo = np.full(p.shape, LOWEST_TEMPERATURE)
    hi = np.full(p.shape, TRIPLE_POINT_TEMPERATURE)
    a = np.array(_A)[:, None]
    b = np.array(_B)[:, None]
    while float(np.max(hi - lo, initial=0.0)) > 1e-10:
        mid = 0.5 * (lo + hi)
        theta = mid.ravel() / TRIPLE_POINT_TEMPERATURE
        ln_p = (math.log(TRIPLE_POINT_PRESSURE)
                + (a * theta[None, :] ** b).sum(axis=0) / theta).reshape(mid.shape)
        below = ln_p < target
        lo = np.where(below, mid, lo)
        hi = np.where(below, hi, mid)
    return 0.5 * (lo + hi)
