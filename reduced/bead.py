"""The bead law of docs/model.md §1-2, compiled with numba: one implementation for the reduced model
and the DEM.

A bead's state is `(T, X)`; its stored heat per kg of dry matter is the state function
`stored_heat(p, T, X)`. Heat moves a bead along the path the stage rules allow:

- gaining heat (`absorb`): sensible up to the next boundary (T_sub while ice is present, the
  isobar temperature once it is gone), then latent on the plateau at T_sub until X = X_des, then
  along the desorption isobar `X_eq(T) = X_des - C_des (T - T_sub)`;
- losing heat (`release`): sensible cooling with the current capacity; vapour never re-freezes
  and water is never re-adsorbed, so X stays.

Each piece is in closed form (a quadratic on the isobar), so a step of any size can neither
overshoot a stage switch nor break the energy ledger. Exchange with a fixed-temperature source
(`exchange_fixed`) follows the same path in time, piece by piece, each with its exact solution,
so a bead never passes the temperature of what heats it, whatever the conductance.

`p` is the packed parameter array of `reduced.law`. Heats are per kg of dry matter [J/kg]
unless a name says per bead [J].
"""
from __future__ import annotations

import math

import numpy as np
from numba import njit

from reduced.law import (
    C_DES, C_DRY, C_ICE, C_W, DH_SUB, DH_TOT, EPS_DRY, LAM_DRY, LAM_ICE, M_D, RHO_ICE, SCALING,
    T_SUB, V_BEAD, VAPOUR, X_DES, X_INI,
)

HEATING = 1  # ice present, below T_sub (the stage codes of docs/model.md §1)
SUBLIMATION = 2
DESORPTION = 3
SENSIBLE = 4

_INF = math.inf
_ON_BOUNDARY = 1e-9  # [K] a bead this close below the isobar is on it (rounding of s_eq)


@njit(cache=True)
def x_eq(p, T):
    """Desorption isobar X_eq(T) = X_des - C_des (T - T_sub) [kg/kg]."""
    return p[X_DES] - p[C_DES] * (T - p[T_SUB])


@njit(cache=True)
def isobar_excess(p, X):
    """s_eq(X) = (X_des - X)/C_des: the isobar temperature of X above T_sub [K].

    With C_des = 0 the isobar is vertical at X_des: 0 on it, +inf below it."""
    if p[C_DES] > 0.0:
        return (p[X_DES] - X) / p[C_DES]
    if X >= p[X_DES]:
        return 0.0
    return _INF


@njit(cache=True)
def sensible_capacity(p, X):
    """c_dry + X c_ice with ice, c_dry + X c_w without [J/(kg K)] (per kg dry)."""
    if X > p[X_DES]:
        return p[C_DRY] + X * p[C_ICE]
    return p[C_DRY] + X * p[C_W]


@njit(cache=True)
def _isobar_A(p):
    return p[C_DRY] + p[X_DES] * p[C_W] + p[C_DES] * p[DH_TOT]


@njit(cache=True)
def _isobar_B(p):
    return p[C_DES] * p[C_W]


@njit(cache=True)
def apparent_capacity(p, X):
    """c_app = c_dry + X c_w + C_des dh_tot on the isobar [J/(kg K)]."""
    return p[C_DRY] + X * p[C_W] + p[C_DES] * p[DH_TOT]


@njit(cache=True)
def stored_heat(p, T, X):
    """Stored heat h(T, X) per kg of dry matter [J/kg], relative to (T_sub, X_des) (docs/model.md §1).

    ice present:  h = dh_sub (X_des - X) + (c_dry + X c_ice) s
    no ice:       h = A s_eq - B s_eq^2/2 + (c_dry + X c_w)(s - s_eq),   s = T - T_sub
    """
    s = T - p[T_SUB]
    if X > p[X_DES]:
        return p[DH_SUB] * (p[X_DES] - X) + (p[C_DRY] + X * p[C_ICE]) * s
    if p[C_DES] > 0.0:
        s_eq = (p[X_DES] - X) / p[C_DES]
    else:
        s_eq = 0.0
    A = _isobar_A(p)
    B = _isobar_B(p)
    return A * s_eq - 0.5 * B * s_eq * s_eq + (p[C_DRY] + X * p[C_W]) * (s - s_eq)


@njit(cache=True)
def stage(p, T, X):
    """Stage code of docs/model.md §1 from the state: 1 heating, 2 sublimation, 3 desorption,
    4 ice-free sensible. A bead exactly on a boundary is counted on it."""
    if X > p[X_DES]:
        if T >= p[T_SUB]:
            return SUBLIMATION
        return HEATING
    s = T - p[T_SUB]
    if X > 0.0 and s >= isobar_excess(p, X) - _ON_BOUNDARY:
        return DESORPTION
    return SENSIBLE


@njit(cache=True)
def conductivity(p, X):
    """Bead conductivity lam = (1 - eps) lam_dry + phi lam_ice, phi = min(eps, X m_d/(rho_ice V))
    [W/(m K)] (docs/model.md §2; bound water keeps the ice conductivity)."""
    phi = X * p[M_D] / (p[RHO_ICE] * p[V_BEAD])
    if phi > p[EPS_DRY]:
        phi = p[EPS_DRY]
    return (1.0 - p[EPS_DRY]) * p[LAM_DRY] + phi * p[LAM_ICE]


@njit(cache=True)
def size_factor(p, X):
    """Contact-size factor of a lighter bead ((1 + X)/(1 + X_ini))^(1/3) (docs/model.md §6)."""
    return np.cbrt((1.0 + X) / (1.0 + p[X_INI]))


@njit(cache=True)
def harmonic_mean(a, b):
    """2ab/(a + b), the pair conductivity of docs/model.md §2."""
    return 2.0 * a * b / (a + b)


@njit(cache=True)
def _isobar_s_after(p, s, q):
    """Isobar point s' with h_iso(s') = h_iso(s) + q, h_iso(s) = A s - B s^2/2."""
    A = _isobar_A(p)
    B = _isobar_B(p)
    h = A * s - 0.5 * B * s * s + q
    disc = A * A - 2.0 * B * h
    if disc < 0.0:  # beyond the isobar's maximum: unreachable with physical walls
        disc = 0.0
    return 2.0 * h / (A + math.sqrt(disc))


@njit(cache=True)
def absorb(p, T, X, q):
    """Move a bead by the heat q >= 0 [J/kg dry] along its heating path; returns (T, X).

    The path is sensible -> plateau at T_sub -> isobar (docs/model.md §1), each piece in closed form.
    """
    T_sub = p[T_SUB]
    if X > p[X_DES]:
        if T < T_sub:
            c1 = p[C_DRY] + X * p[C_ICE]
            need = c1 * (T_sub - T)
            if q <= need:
                return T + q / c1, X
            q -= need
            T = T_sub
        latent = p[DH_SUB] * (X - p[X_DES])
        if q <= latent:
            return T, X - q / p[DH_SUB]
        q -= latent
        X = p[X_DES]
    if X <= 0.0:  # bone dry: past the isobar's end, sensible with the dry capacity
        return T + q / p[C_DRY], 0.0
    s = T - T_sub
    s_eq = isobar_excess(p, X)
    if s < s_eq:  # below the isobar, however little: the heat to reach it is paid exactly
        c4 = p[C_DRY] + X * p[C_W]
        need = c4 * (s_eq - s)
        if q <= need:
            return T + q / c4, X
        q -= need
        s = s_eq
    if p[C_DES] > 0.0:
        s_dry = p[X_DES] / p[C_DES]  # the isobar ends where X = 0
        A = _isobar_A(p)
        B = _isobar_B(p)
        room = A * (s_dry - s) - 0.5 * B * (s_dry * s_dry - s * s)
        if q > room:
            return T_sub + s_dry + (q - room) / p[C_DRY], 0.0
    s_new = _isobar_s_after(p, s, q)
    return T_sub + s_new, max(p[X_DES] - p[C_DES] * s_new, 0.0)


@njit(cache=True)
def release(p, T, X, q):
    """A bead losing the heat q >= 0 [J/kg dry] only cools, with its sensible capacity."""
    return T - q / sensible_capacity(p, X), X


@njit(cache=True)
def absorb_sensible(p, T, X, q):
    """Drying off: heat q (either sign) [J/kg dry] changes T only, with the current capacity."""
    return T + q / sensible_capacity(p, X), X


@njit(cache=True)
def flash(p, T, X):
    """Move an off-equilibrium initial state adiabatically onto its boundary (docs/model.md §1).

    Ice above T_sub: the sensible heat above T_sub goes into sublimation (and on along the isobar
    if it exhausts the ice); ice-free above the isobar: onto the isobar. Stored heat conserved.
    Returns (T, X, flashed)."""
    T_sub = p[T_SUB]
    if X > p[X_DES]:
        if T <= T_sub or p[VAPOUR] > 0.0:  # with vapour transport an icy bead may be warmer
            return T, X, False
        excess = (p[C_DRY] + X * p[C_ICE]) * (T - T_sub)
        T2, X2 = absorb(p, T_sub, X, excess)
        return T2, X2, True
    s = T - T_sub
    s_eq = isobar_excess(p, X)
    if s <= s_eq or p[C_DES] <= 0.0 or X <= 0.0:
        return T, X, False
    # h > 0 here: move from the isobar's start by h (absorb also handles the isobar's end at X = 0)
    T2, X2 = absorb(p, T_sub, p[X_DES], stored_heat(p, T, X))
    return T2, X2, True


@njit(cache=True)
def _isobar_exchange(p, s, D, tau):
    """Isobar piece with a source at T_sub + D: m_d (A - B s) ds/dt = K (D - s), tau = K dt/m_d.

    Exact solution: B (s' - s) - (A - B D) ln((D - s')/(D - s)) = tau; solved for
    u = ln((D - s')/(D - s)) <= 0 by safeguarded Newton (g(u) is concave and decreasing)."""
    A = _isobar_A(p)
    B = _isobar_B(p)
    w = D - s
    c = A - B * D
    lo = -(tau + B * w) / c - 1.0  # g(lo) > 0
    hi = 0.0  # g(0) = -tau <= 0
    u = -tau / (A - B * s)
    if u < lo:
        u = lo
    for _ in range(60):
        eu = math.exp(u)
        g = B * w * (1.0 - eu) - c * u - tau
        if g > 0.0:
            lo = u
        else:
            hi = u
        dg = -B * w * eu - c
        u_new = u - g / dg
        if not (lo < u_new < hi):
            u_new = 0.5 * (lo + hi)
        if abs(u_new - u) <= 1e-15 * (1.0 + abs(u)):
            u = u_new
            break
        u = u_new
    return D - w * math.exp(u)


@njit(cache=True)
def exchange_fixed(p, T, X, K, T_s, dt):
    """Exchange with a source at fixed temperature T_s through conductance K [W/K] for dt [s].

    Piecewise exact (docs/model.md §1): exponential approach in a sensible piece, constant power
    K (T_s - T_sub) on the plateau, the isobar's own ODE after it; the step is split where a
    piece ends. Returns (T, X, heat) with heat [J per bead] = m_d (h_new - h_old)."""
    if K <= 0.0 or dt <= 0.0 or T_s == T:
        return T, X, 0.0
    m = p[M_D]
    h0 = stored_heat(p, T, X)
    if T_s < T:
        C = m * sensible_capacity(p, X)
        T = T_s + (T - T_s) * math.exp(-K * dt / C)
        return T, X, m * (stored_heat(p, T, X) - h0)
    T_sub = p[T_SUB]
    t_left = dt
    on_isobar = False  # set once a sensible piece ends on the isobar (no rounding re-test)
    for _ in range(4):  # at most: sensible, plateau, sensible below isobar, isobar
        if X > p[X_DES] and T < T_sub:
            boundary = T_sub
            C = m * (p[C_DRY] + X * p[C_ICE])
        elif X > p[X_DES]:
            P = K * (T_s - T_sub)
            if P <= 0.0:
                break
            latent = m * p[DH_SUB] * (X - p[X_DES])
            t_lat = latent / P
            if t_lat >= t_left:
                X = X - P * t_left / (m * p[DH_SUB])
                t_left = 0.0
                break
            X = p[X_DES]
            t_left -= t_lat
            continue
        elif X <= 0.0:  # bone dry: sensible with the dry capacity, no boundary above
            boundary = _INF
            C = m * p[C_DRY]
        else:
            s_eq = isobar_excess(p, X)
            if not on_isobar and T - T_sub < s_eq - _ON_BOUNDARY:
                boundary = T_sub + s_eq
                C = m * (p[C_DRY] + X * p[C_W])
            else:
                D = T_s - T_sub
                s = T - T_sub
                s_new = _isobar_exchange(p, s, D, K * t_left / m)
                X_new = p[X_DES] - p[C_DES] * s_new
                if X_new >= 0.0:
                    T = T_sub + s_new
                    X = X_new
                    t_left = 0.0
                    break
                # the isobar ends at X = 0 (only with a wall hotter than T_sub + X_des/C_des):
                # the time to get there, then sensible with the dry capacity
                s_dry = p[X_DES] / p[C_DES]
                B = _isobar_B(p)
                c = _isobar_A(p) - B * D
                t_dry = m / K * (B * (s_dry - s) - c * math.log((D - s_dry) / (D - s)))
                T = T_sub + s_dry
                X = 0.0
                t_left = max(t_left - t_dry, 0.0)
                C = m * p[C_DRY]
                T = T_s - (T_s - T) * math.exp(-K * t_left / C)
                t_left = 0.0
                break
        # sensible piece towards `boundary` with capacity C
        if T_s <= boundary:
            T = T_s - (T_s - T) * math.exp(-K * t_left / C)
            t_left = 0.0
            break
        t_b = (C / K) * math.log((T_s - T) / (T_s - boundary))
        if t_b >= t_left:
            T = T_s - (T_s - T) * math.exp(-K * t_left / C)
            t_left = 0.0
            break
        T = boundary
        t_left -= t_b
        if X <= p[X_DES]:
            on_isobar = True
    return T, X, m * (stored_heat(p, T, X) - h0)


@njit(cache=True)
def exchange_fixed_sensible(p, T, X, K, T_s, dt):
    """Drying off: exact sensible exchange with a fixed-temperature source; X stays."""
    if K <= 0.0 or dt <= 0.0:
        return T, X, 0.0
    C = p[M_D] * sensible_capacity(p, X)
    T_new = T_s + (T - T_s) * math.exp(-K * dt / C)
    return T_new, X, C * (T_new - T)


@njit(cache=True)
def _absorb_piece(p, T, X, T_max):
    """The piece of the heating path a bead is on: (room, C) with room [J/kg dry] the heat until
    the piece ends (inf on the isobar) and C [J/(kg K)] its capacity (inf on the plateau; on
    the isobar the smallest one up to T_max, see `absorption_capacity`)."""
    if X > p[X_DES]:
        if T < p[T_SUB]:
            c1 = p[C_DRY] + X * p[C_ICE]
            return c1 * (p[T_SUB] - T), c1
        return p[DH_SUB] * (X - p[X_DES]), _INF
    if X <= 0.0:
        return _INF, p[C_DRY]
    s = T - p[T_SUB]
    s_eq = isobar_excess(p, X)
    if s < s_eq - _ON_BOUNDARY:
        c4 = p[C_DRY] + X * p[C_W]
        return c4 * (s_eq - s), c4
    A = _isobar_A(p)
    B = _isobar_B(p)
    if p[C_DES] <= 0.0:
        return _INF, A
    # the isobar ends where X = 0; its capacity falls along it, so take it at the end reached
    s_dry = p[X_DES] / p[C_DES]
    s_top = min(T_max - p[T_SUB], s_dry)
    room = A * (s_dry - s) - 0.5 * B * (s_dry * s_dry - s * s)
    return max(room, 0.0), A - B * s_top


@njit(cache=True, inline="always")  # a thin front: the call stays one deep
def pair_exchange(p, T_i, X_i, T_j, X_j, K, dt):
    """Two beads exchange heat through K [W/K] for dt [s]; returns (T_i, X_i, T_j, X_j, q) with
    q [J per bead] the heat that went from j to i.

    Piecewise exact two-body solution: the hotter bead cools sensibly (constant capacity C_h),
    the colder one follows its heating path; on each piece of that path the temperature gap
    decays as exp(-K kappa t), kappa = 1/C_h + 1/C_c, and the step is split where the piece ends
    (the plateau's ice is gone, the boundary is reached). The pair can never cross over and the
    heat one bead gains is exactly what the other loses. Both beads of the law's dry mass
    (`pair_exchange_masses` for two)."""
    return pair_exchange_masses(p, p[M_D], p[M_D], T_i, X_i, T_j, X_j, K, dt)


@njit(cache=True)
def pair_exchange_masses(p, m_i, m_j, T_i, X_i, T_j, X_j, K, dt):
    """`pair_exchange` of two beads of dry masses m_i and m_j [kg] (a polydisperse bed; the
    same law per kg of dry matter): each bead's capacities and latent heat scale with its own."""
    if T_i == T_j or K <= 0.0 or dt <= 0.0:
        return T_i, X_i, T_j, X_j, 0.0
    cold_is_i = T_i < T_j
    if cold_is_i:
        Tc, Xc, Th, Xh = T_i, X_i, T_j, X_j
        m, m_h = m_i, m_j
    else:
        Tc, Xc, Th, Xh = T_j, X_j, T_i, X_i
        m, m_h = m_j, m_i
    C_h = m_h * sensible_capacity(p, Xh)
    q_total = 0.0
    t_left = dt
    for _ in range(4):  # pieces of the colder bead's path
        dT = Th - Tc
        if dT <= 0.0 or t_left <= 0.0:
            break
        room, c = _absorb_piece(p, Tc, Xc, Th)
        kappa = 1.0 / C_h
        if c < _INF:
            kappa += 1.0 / (m * c)
        q_eq = dT / kappa
        q = q_eq * (-math.expm1(-K * t_left * kappa))
        if q <= m * room:
            Tc, Xc = absorb(p, Tc, Xc, q / m)
            Th = Th - q / C_h
            q_total += q
            break
        q = m * room
        t_piece = -math.log1p(-q / q_eq) / (K * kappa)
        Tc, Xc = absorb(p, Tc, Xc, room)
        Th = Th - q / C_h
        q_total += q
        t_left -= t_piece
    if cold_is_i:
        return Tc, Xc, Th, Xh, q_total
    return Th, Xh, Tc, Xc, -q_total


@njit(cache=True, inline="always")  # a thin front: the call stays one deep
def pair_exchange_sensible(p, T_i, X_i, T_j, X_j, K, dt):
    """Drying off: exact two-body sensible exchange; returns (T_i, X_i, T_j, X_j, q j->i [J])."""
    return pair_exchange_sensible_masses(p, p[M_D], p[M_D], T_i, X_i, T_j, X_j, K, dt)


@njit(cache=True)
def pair_exchange_sensible_masses(p, m_i, m_j, T_i, X_i, T_j, X_j, K, dt):
    """`pair_exchange_sensible` of two beads of dry masses m_i and m_j [kg]."""
    if T_i == T_j or K <= 0.0 or dt <= 0.0:
        return T_i, X_i, T_j, X_j, 0.0
    C_i = m_i * sensible_capacity(p, X_i)
    C_j = m_j * sensible_capacity(p, X_j)
    kappa = 1.0 / C_i + 1.0 / C_j
    q = (T_j - T_i) * (-math.expm1(-K * dt * kappa)) / kappa
    return T_i + q / C_i, X_i, T_j - q / C_j, X_j, q


# The two exchange helpers are inlined into each kernel at numba's IR level (a call per bead
# or pair costs ~15 % of the DEM's thermal update), so a kernel's constant `drying` removes
# the other branch as if it were written out in the kernel.
@njit(cache=True, inline="always")
def exchange_with_wall(p, T, X, K, T_wall, dt, drying):
    """A bead (T, X) and a wall held at T_wall through K [W/K] over dt by the path map:
    `exchange_fixed`, or `exchange_fixed_sensible` without drying; returns (T, X, q [J])."""
    if drying:
        return exchange_fixed(p, T, X, K, T_wall, dt)
    return exchange_fixed_sensible(p, T, X, K, T_wall, dt)


@njit(cache=True, inline="always")
def exchange_between(p, T_i, X_i, T_j, X_j, K, dt, drying):
    """Beads i and j through K [W/K] over dt by the two-body path map: `pair_exchange`, or
    `pair_exchange_sensible` without drying; returns (T_i, X_i, T_j, X_j, q j->i [J])."""
    if drying:
        return pair_exchange(p, T_i, X_i, T_j, X_j, K, dt)
    return pair_exchange_sensible(p, T_i, X_i, T_j, X_j, K, dt)


@njit(cache=True, inline="always")
def exchange_between_masses(p, m_i, m_j, T_i, X_i, T_j, X_j, K, dt, drying):
    """`exchange_between` of two beads of dry masses m_i and m_j [kg]."""
    if drying:
        return pair_exchange_masses(p, m_i, m_j, T_i, X_i, T_j, X_j, K, dt)
    return pair_exchange_sensible_masses(p, m_i, m_j, T_i, X_i, T_j, X_j, K, dt)


@njit(cache=True)
def first_crossings(x_start, X, limit, X_des, t_start, dt, drying_time, primary_time):
    """First crossings of the water-content limit and of X_des (ice gone) within a step from
    `t_start` to `t_start + dt`, linearly interpolated in X from `x_start` to `X`; NaN marks a
    bead not yet past (the reduced kernels and the thermal DEM, one rule)."""
    for i in range(X.shape[0]):
        x0 = x_start[i]
        x1 = X[i]
        if math.isnan(drying_time[i]) and x1 <= limit:
            drying_time[i] = t_start + dt * (x0 - limit) / (x0 - x1)
        if math.isnan(primary_time[i]) and x1 <= X_des:
            primary_time[i] = t_start + dt * (x0 - X_des) / (x0 - x1)


@njit(cache=True)
def inverse_effusivity(rho_c, k):
    """1/b = 1/sqrt(rho c k) of a bead [m^2 K s^(1/2) / J]; rho_c its REAL volumetric heat
    capacity (not divided by the thermal time scaling: docs/sources.md §3, condition 3)."""
    return 1.0 / math.sqrt(rho_c * k)


@njit(cache=True)
def bead_inverse_effusivity(law, X, lam):
    """1/b of a bead at water content X with conductivity lam [W/(m K)]: rho c from the bead
    law's sensible capacity times S (the real one) over the bead volume (one implementation for
    the DEM's and the reduced model's collisional conduction)."""
    rho_c = law[SCALING] * law[M_D] * sensible_capacity(law, X) / law[V_BEAD]
    return inverse_effusivity(rho_c, lam)
