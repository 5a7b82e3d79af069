"""Vapour transport out of the bead (`effects.vapour_transport`, docs/model.md §9), compiled with
numba for the reduced model and the DEM alike.

With the effect on, an icy bead is no longer pinned at `T_sub`: it sublimates at the rate its
dried porous shell lets the vapour through (quasi-steady Knudsen flow through a spherical shell
from the ice front r_f to the surface R),

    mdot = M 4 pi D_eff(T) / (R_g T) (p_sat(T) - p_c) / (1/r_f - 1/R),
    D_eff(T) = (eps / tau) (d_pore / 3) sqrt(8 R_g T / (pi M)),
    r_f = R ((X - X_des) / (X_ini - X_des))^(1/3),

and heats above `T_sub` while the shell holds the vapour back. `p_c = p_sat(T_sub)`, so no
vapour leaves at `T_sub` and the heat-limited law is the limit of wide pores. The bead stays one
temperature (docs/model.md §9 gives the Biot number that allows it).

The step. A bead exchanging heat with a fixed-temperature source through K over dt while it holds
ice (`exchange_fixed_vapour`; K = 0 is sublimation alone) is advanced by one backward-Euler step
of the coupled heat and mass balance: the end temperature T' is the root of

    F(T') = m_d (X - X'(T')) rho(X'(T')) - A(T') dt = 0,   rho = (1/r_f - 1/R),  A = mdot rho,

with X'(T') the water content that the stored heat `h0 + K (T_s - T') dt / m_d` leaves at T'. F
grows monotonically as T' falls from the sensible end temperature (no vapour) to `T_sub` (no
driving pressure), so the root is bracketed and found by safeguarded regula falsi: the step is
stable for any K and dt, never leaves [T_sub, T_sens], and as the pores widen it tends to the
plateau's `K (T_s - T_sub) dt`. Stored heat is the law's state function (`reduced.bead`), which
takes the sublimation enthalpy of ice warmed to T as `dh_sub - c_ice (T - T_sub)` (1-2 % below
`dh_sub` at the temperatures reached), so the heat a bead gains is exactly `m_d dh` and the energy
ledger closes. Below `T_sub` the exchange is the law's exact sensible exponential. When the ice is
all but gone (the front within `ICE_OUT` of the centre) the bead moves adiabatically onto the
desorption isobar, which is then unchanged.
"""
from __future__ import annotations

import math

import numpy as np
from numba import njit

from reduced import bead
from reduced.law import C_DRY, C_ICE, DH_SUB, M_D, P_C, R_BEAD, T_SUB, VT_COEF, X_DES, X_INI

T_TRIPLE = 273.16  # [K] the IAPWS correlation ends here (the ice melts above it)
P_TRIPLE = 611.657  # [Pa]
ICE_OUT = 1e-9  # remaining ice fraction (X - X_des)/(X_ini - X_des) counted as none
SUB_DT = 1.0  # [K] largest temperature change of one implicit sub-step
SUB_DX = 0.05  # largest fraction of the remaining ice one implicit sub-step sublimates
SUB_MAX = 256  # most sub-steps of one exchange
_A1, _A2, _A3 = -21.2144006, 27.3203819, -6.10598130
_B1, _B2, _B3 = 0.00333333333, 1.20666667, 1.70333333


@njit(cache=True)
def p_sat(T):
    """IAPWS R14-08 sublimation pressure of ice [Pa] (`reduced.sublimation`), held at the triple
    point above it."""
    th = min(T, T_TRIPLE) / T_TRIPLE
    return P_TRIPLE * math.exp((_A1 * th ** _B1 + _A2 * th ** _B2 + _A3 * th ** _B3) / th)


@njit(cache=True)
def ice_fraction(p, X):
    """y = (X - X_des)/(X_ini - X_des) in [0, 1]: the ice left, (r_f / R)^3."""
    span = p[X_INI] - p[X_DES]
    if span <= 0.0:
        return 0.0
    y = (X - p[X_DES]) / span
    return min(max(y, 0.0), 1.0)


@njit(cache=True)
def shell_resistance(p, X):
    """rho = 1/r_f - 1/R [1/m] of the dried shell; 0 with no shell, inf with no ice."""
    y = ice_fraction(p, X)
    if y <= 0.0:
        return math.inf
    return (1.0 / np.cbrt(y) - 1.0) / p[R_BEAD]


@njit(cache=True)
def drive(p, T):
    """A(T) = M 4 pi D_eff(T) (p_sat(T) - p_c) / (R_g T) [kg m/s], so that mdot = A / rho;
    zero at or below T_sub (vapour never condenses back)."""
    if T <= p[T_SUB]:
        return 0.0
    return p[VT_COEF] * (p_sat(T) - p[P_C]) / math.sqrt(T)


@njit(cache=True)
def sublimation_rate(p, T, X):
    """mdot [kg/s per bead] (divided into simulated time with the thermal time scaling)."""
    if X <= p[X_DES]:
        return 0.0
    rho = shell_resistance(p, X)
    if rho == 0.0:
        return math.inf if drive(p, T) > 0.0 else 0.0
    return drive(p, T) / rho


@njit(cache=True)
def _x_after(p, h, s):
    """The water content whose icy stored heat at T_sub + s is h [J/kg dry]."""
    return (p[DH_SUB] * p[X_DES] + p[C_DRY] * s - h) / (p[DH_SUB] - p[C_ICE] * s)


@njit(cache=True)
def _residual(p, X, h0, K_dt_m, T_s, T1, dt):
    """F(T') of the module docstring, and X'(T'); +inf where X'(T') leaves no ice."""
    s = T1 - p[T_SUB]
    X1 = _x_after(p, h0 + K_dt_m * (T_s - T1), s)
    if X1 > X:
        X1 = X
    if ice_fraction(p, X1) <= 0.0:
        return math.inf, X1
    return p[M_D] * (X - X1) * shell_resistance(p, X1) - drive(p, T1) * dt, X1


@njit(cache=True)
def _ice_out(p, T, X):
    """An icy bead with (almost) no ice left: X -> X_des, then adiabatically onto the isobar."""
    h = bead.stored_heat(p, T, X)
    if h <= 0.0:  # below T_sub: stays a (cold) bead at X_des
        return p[T_SUB] + h / (p[C_DRY] + p[X_DES] * p[C_ICE]), p[X_DES]
    return bead.absorb(p, p[T_SUB], p[X_DES], h)


@njit(cache=True)
def _implicit_step(p, T, X, K, T_s, dt):
    """One backward-Euler step of an icy bead (module docstring); returns (T, X)."""
    m = p[M_D]
    h0 = bead.stored_heat(p, T, X)
    T_e, X_e, _ = bead.exchange_fixed_sensible(p, T, X, K, T_s, dt)
    if T_e <= p[T_SUB]:  # below T_sub nothing sublimates: the exact sensible step
        return T_e, X_e
    K_dt_m = K * dt / m
    c1 = p[C_DRY] + X * p[C_ICE]
    # the bracket: T_sub (F >= 0) and the backward-Euler sensible end (F <= 0), which lies in
    # [min(T, T_s), max(T, T_s)]
    hi = (c1 * T + K_dt_m * T_s) / (c1 + K_dt_m)
    lo = p[T_SUB]
    if hi <= lo:  # only the exact step ends above T_sub, by a hair: sublimation comes next step
        return T_e, X_e
    f_hi, X_hi = _residual(p, X, h0, K_dt_m, T_s, hi, dt)
    if f_hi >= 0.0:  # nothing sublimates (X' = X): the sensible end
        T1, X1 = hi, X_hi
    else:
        f_lo, X_lo = _residual(p, X, h0, K_dt_m, T_s, lo, dt)
        T1, X1 = lo, X_lo
        side = 0
        for _ in range(200):
            if math.isinf(f_lo):
                mid = 0.5 * (lo + hi)  # bisect while the lower end holds no ice
            else:
                mid = hi - f_hi * (hi - lo) / (f_hi - f_lo)
                if not lo < mid < hi:
                    mid = 0.5 * (lo + hi)
            f_mid, X_mid = _residual(p, X, h0, K_dt_m, T_s, mid, dt)
            T1, X1 = mid, X_mid
            if f_mid == 0.0 or hi - lo <= 1e-11 * (1.0 + abs(hi)):
                break
            if f_mid > 0.0:
                lo, f_lo = mid, f_mid
                if side == 1:  # Illinois: halve the stale end's weight
                    f_hi *= 0.5
                side = 1
            else:
                hi, f_hi = mid, f_mid
                if side == -1:
                    if not math.isinf(f_lo):
                        f_lo *= 0.5
                side = -1
    return T1, X1


@njit(cache=True)
def exchange_fixed_vapour(p, T, X, K, T_s, dt):
    """An icy bead (X > X_des) and a source at T_s through K >= 0 [W/K] for dt [s], with
    sublimation through the shell (module docstring). Returns (T, X, heat [J per bead]).

    The step is split into equal implicit sub-steps when one step over dt would move the bead
    by more than `SUB_DT` kelvin or sublimate more than `SUB_DX` of its remaining ice (at most
    `SUB_MAX`): the implicit step is stable for any dt but only first-order accurate, and the
    kernels' steps are set by contact statistics, not by the bead's drying."""
    m = p[M_D]
    h0 = bead.stored_heat(p, T, X)
    T1, X1 = _implicit_step(p, T, X, K, T_s, dt)
    ice = X - p[X_DES]
    n = max(abs(T1 - T) / SUB_DT, (X - X1) / (SUB_DX * ice))
    if n > 1.0:
        n_sub = int(min(math.ceil(n), SUB_MAX))
        h = dt / n_sub
        T1, X1 = T, X
        for k in range(n_sub):
            if X1 <= p[X_DES]:  # the ice went out: the rest of the step on the isobar
                T1, X1, _ = bead.exchange_fixed(p, T1, X1, K, T_s, (n_sub - k) * h)
                break
            T1, X1 = _implicit_step(p, T1, X1, K, T_s, h)
            if ice_fraction(p, X1) <= ICE_OUT:
                T1, X1 = _ice_out(p, T1, X1)
    elif ice_fraction(p, X1) <= ICE_OUT:
        T1, X1 = _ice_out(p, T1, X1)
    return T1, X1, m * (bead.stored_heat(p, T1, X1) - h0)


@njit(cache=True, inline="always")
def exchange_with_wall(p, T, X, K, T_wall, dt, drying, vapour):
    """`bead.exchange_with_wall`, with vapour transport for an icy bead when `vapour`."""
    if drying and vapour and X > p[X_DES]:
        return exchange_fixed_vapour(p, T, X, K, T_wall, dt)
    return bead.exchange_with_wall(p, T, X, K, T_wall, dt, drying)


@njit(cache=True, inline="always")
def exchange_between(p, T_i, X_i, T_j, X_j, K, dt, drying, vapour):
    """`bead.exchange_between`; with vapour transport a colder icy bead has no plateau, so the
    pair exchanges sensibly (its sublimation comes with the bead's own step)."""
    if drying and vapour:
        X_cold = X_i if T_i < T_j else X_j
        if X_cold > p[X_DES]:
            return bead.pair_exchange_sensible(p, T_i, X_i, T_j, X_j, K, dt)
    return bead.exchange_between(p, T_i, X_i, T_j, X_j, K, dt, drying)
