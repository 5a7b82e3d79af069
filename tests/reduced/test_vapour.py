"""Vapour transport through the dried shell (reduced/vapour.py, docs/model.md §9): the bead law's
step against an independent stiff solution of the same equations, its limit of wide pores (the
heat-limited law), and its invariants for any pore size, conductance and step."""
import math

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st
from scipy.integrate import solve_ivp

from reduced import bead
from reduced import vapour as V
from reduced.law import C_DRY, C_ICE, DH_SUB, M_D, T_SUB, VAPOUR, make_law
from reduced.sublimation import sublimation_temperature

R = 2.5e-3
X_INI, X_DES = 0.33, 0.105
T_SUB_50PA = sublimation_temperature(50.0)  # -27.33 degC
T0, T_WALL = 233.15, 293.15


def vlaw(d_pore=1e-6, tau=2.0, S=1.0, vapour=True):
    return make_law(T_sub=T_SUB_50PA, X_des=X_DES, C_des=0.001, c_dry=1674.0, c_ice=1950.0,
                    c_w=4180.0, dh_sub=2.83e6, dh_vap=2.45e6, m_d=63.5e-6, lam_dry=0.24,
                    lam_ice=2.4, eps_dry=0.34, V_bead=4.0 / 3.0 * math.pi * R ** 3, X_ini=X_INI,
                    S=S, vapour_transport=vapour, pore_diameter=d_pore, tortuosity=tau)


def march(p, K, dt, t_end, T=T0, X=X_INI):
    """A bead on a wall at T_WALL through K, stepped by the law; primary end interpolated in X
    as the kernels do (`bead.first_crossings`); the peak temperature while it held ice."""
    t, primary, T_max, Q = 0.0, math.nan, -math.inf, 0.0
    h0 = bead.stored_heat(p, T, X)
    Ts, Xs = [T], [X]
    while t < t_end - 1e-9:
        X0 = X
        T, X, q = V.exchange_with_wall(p, T, X, K, T_WALL, dt, True, p[VAPOUR] > 0.0)
        Q += q
        if math.isnan(primary) and X <= X_DES:
            primary = t + dt * (X0 - X_DES) / (X0 - X)
        if X > X_DES:
            T_max = max(T_max, T)
        t += dt
        Ts.append(T)
        Xs.append(X)
    closure = abs(p[M_D] * (bead.stored_heat(p, T, X) - h0) - Q)
    return primary, T_max, np.array(Ts), np.array(Xs), closure


def radau(p, K, t_end):
    """The equations of docs/model.md §9 for the icy bead, integrated by scipy's Radau (an
    implicit Runge-Kutta of order 5 with its own error control), independent of the law's step."""
    m, Tsub = p[M_D], p[T_SUB]

    def rhs(t, y):
        T, X = y
        mdot = V.sublimation_rate(p, T, X) if X > X_DES else 0.0
        dh = p[DH_SUB] - p[C_ICE] * (T - Tsub)  # the law's latent heat of ice warmed to T
        return [(K * (T_WALL - T) - mdot * dh) / (m * (p[C_DRY] + X * p[C_ICE])), -mdot / m]

    def ice_out(t, y):
        return y[1] - X_DES - 1e-9 * (X_INI - X_DES)
    ice_out.terminal = True
    # start a hair below X_ini: with no dried shell yet the flow is unbounded
    sol = solve_ivp(rhs, [0.0, t_end], [T0, X_INI - 1e-12], method="Radau", rtol=1e-9,
                    atol=[1e-9, 1e-13], events=ice_out, dense_output=True)
    assert sol.status == 1, sol.message
    # the peak is at the ice's end, where the bead heats fastest: a stepper that samples it at
    # the ends of steps dt can miss it by up to dt times that rate
    return sol.t[-1], sol.y[0].max(), rhs(sol.t[-1], sol.y[:, -1])[0]


@pytest.mark.parametrize("d_pore", [0.5e-6, 1e-6, 10e-6])
def test_a_bead_on_the_wall_matches_an_independent_stiff_solution(d_pore):
    p = vlaw(d_pore)
    K = 2e-3  # [W/K] gas gap + radiation + contact of a bead on the wall (paper scene's order)
    t_ref, T_ref, rate_end = radau(p, K, 10 * 3600.0)
    # backward Euler is first order: 0.2 % at 1 s steps, 2 % at 30 s (the reduced model's steps
    # on the gas + radiation scene are ~10-20 s); the peak within 0.05 K plus its sampling
    for dt, tol_t in ((1.0, 0.002), (30.0, 0.02)):
        primary, T_max, _, _, closure = march(p, K, dt, 1.5 * t_ref)
        assert primary == pytest.approx(t_ref, rel=tol_t), dt
        assert T_max == pytest.approx(T_ref, abs=0.05 + dt * rate_end), dt
        assert closure < 1e-12


def test_wide_pores_tend_to_the_heat_limited_law():
    K, dt = 2e-3, 5.0
    heat_limited, _, _, _, _ = march(vlaw(vapour=False), K, dt, 3600.0)
    errors = []
    for d in (1e-6, 1e-5, 1e-4, 1e-3, 1e-2, 1e-1):
        primary, T_max, _, _, _ = march(vlaw(d), K, dt, 3 * 3600.0)
        errors.append(primary / heat_limited - 1.0)
    assert all(e > 0.0 for e in errors)  # a shell only ever slows the bead
    assert all(b < a for a, b in zip(errors, errors[1:]))  # monotonically towards the limit
    # 1 um: +320 %; 10 cm (a limit, not a bead): +0.07 % (measured at 5 s steps)
    assert errors[0] > 1.0 and errors[-1] < 0.002
    # and the icy bead's peak falls onto the plateau's T_sub as the pores widen (measured:
    # 12.8, 3.4, 0.50, 0.057 K for 0.1, 1, 10, 100 mm)
    rise = [march(vlaw(d), K, 1.0, 3600.0)[1] - T_SUB_50PA for d in (1e-4, 1e-3, 1e-2, 1e-1)]
    assert all(b < a for a, b in zip(rise, rise[1:])) and 0.0 < rise[-1] < 0.1


def test_the_transport_coefficient_is_the_issue_formula():
    p = vlaw(2e-6, 1.5)
    T, X = 250.0, 0.2
    M, Rg = 0.018015, 8.314462618
    D_eff = (0.34 / 1.5) * (2e-6 / 3.0) * math.sqrt(8 * Rg * T / (math.pi * M))
    r_f = R * ((X - X_DES) / (X_INI - X_DES)) ** (1 / 3)
    mdot = (M * 4 * math.pi * D_eff / (Rg * T) * (V.p_sat(T) - V.p_sat(T_SUB_50PA))
            / (1 / r_f - 1 / R))
    assert V.sublimation_rate(p, T, X) == pytest.approx(mdot, rel=1e-12)
    assert V.p_sat(T_SUB_50PA) == pytest.approx(50.0, rel=1e-9)
    # the thermal time scaling S speeds the flow as it divides the enthalpy: same heat share
    assert V.sublimation_rate(vlaw(2e-6, 1.5, S=300.0), T, X) == pytest.approx(300 * mdot,
                                                                                rel=1e-12)
    assert V.sublimation_rate(p, T_SUB_50PA - 1.0, X) == 0.0  # vapour never condenses back


@settings(max_examples=150, deadline=None)
@given(d_exp=st.floats(-7.0, -1.0), K_exp=st.floats(-5.0, 0.0), dt_exp=st.floats(-3.0, 3.5),
       S=st.sampled_from([1.0, 300.0]), T_start=st.floats(225.0, 270.0),
       y=st.floats(1e-6, 1.0))
def test_any_pore_conductance_and_step_keeps_the_invariants(d_exp, K_exp, dt_exp, S, T_start,
                                                            y):
    """Ledger exact, water never returns, the bead stays between T_sub (or where it started)
    and the wall, and an icy bead never ends above the sensible step's end."""
    p = vlaw(10.0 ** d_exp, S=S)
    K, dt = 10.0 ** K_exp, 10.0 ** dt_exp
    X = X_DES + y * (X_INI - X_DES)
    h0 = bead.stored_heat(p, T_start, X)
    T1, X1, q = V.exchange_fixed_vapour(p, T_start, X, K, T_WALL, dt)
    assert math.isfinite(T1) and math.isfinite(X1)
    assert X1 <= X + 1e-15
    assert q == pytest.approx(p[M_D] * (bead.stored_heat(p, T1, X1) - h0), abs=1e-12)
    assert q >= -1e-12  # the wall is the hotter side
    assert min(T_start, p[T_SUB]) - 1e-9 <= T1 <= T_WALL + 1e-9
    T_sens, _, _ = bead.exchange_fixed_sensible(p, T_start, X, K, T_WALL, dt)
    if X1 > X_DES:
        assert T1 <= T_sens + 1e-9


@settings(max_examples=40, deadline=None)
@given(d_exp=st.floats(-4.0, -1.0), K_exp=st.floats(-3.0, 0.0), dt=st.floats(1.0, 600.0))
def test_a_stiff_nearly_heat_limited_bead_neither_chatters_nor_overshoots(d_exp, K_exp, dt):
    """Wide pores and a strong wall make the sublimation stiff: over many steps the icy bead's
    temperature rises monotonically (no oscillation about the slow manifold) and stays below
    the wall, and its water content falls monotonically."""
    p = vlaw(10.0 ** d_exp)
    K = 10.0 ** K_exp
    _, _, Ts, Xs, closure = march(p, K, dt, 200 * dt)
    icy = Xs > X_DES
    assert np.all(np.diff(Xs) <= 1e-15)
    T_icy = Ts[icy]
    assert np.all(np.diff(T_icy) >= -1e-9)
    assert np.all(Ts <= T_WALL + 1e-9)
    assert closure < 1e-9 * p[M_D] * 3e6


def test_pairs_with_a_colder_icy_bead_exchange_sensibly_and_conserve_heat():
    p = vlaw()
    # icy bead at T_sub + 2 K (colder) against a dry one at 10 degC
    Ti, Xi, Tj, Xj = T_SUB_50PA + 2.0, 0.3, 283.15, 0.06
    hi, hj = bead.stored_heat(p, Ti, Xi), bead.stored_heat(p, Tj, Xj)
    out = V.exchange_between(p, Ti, Xi, Tj, Xj, 1e-3, 50.0, True, True)
    Ti2, Xi2, Tj2, Xj2, q = out
    assert Xi2 == Xi and Xj2 == Xj  # the icy bead's sublimation is its own step's
    assert Ti2 > Ti and Tj2 < Tj
    m = p[M_D]
    assert m * (bead.stored_heat(p, Ti2, Xi2) - hi) == pytest.approx(q, rel=1e-12)
    assert m * (bead.stored_heat(p, Tj2, Xj2) - hj) == pytest.approx(-q, rel=1e-12)
    # with the effect off the same call is the paper's two-body path map
    assert V.exchange_between(p, Ti, Xi, Tj, Xj, 1e-3, 50.0, True, False) == \
        bead.exchange_between(p, Ti, Xi, Tj, Xj, 1e-3, 50.0, True)


def test_sublimation_without_heat_cools_an_icy_bead_towards_t_sub_only():
    """K = 0 (a bead away from the wall): the shell still lets vapour out while the bead is
    warmer than T_sub; it cools towards T_sub, never below, and loses water."""
    p = vlaw(1e-6)
    T, X = T_SUB_50PA + 5.0, 0.2
    for _ in range(2000):
        T2, X2, q = V.exchange_fixed_vapour(p, T, X, 0.0, T_WALL, 10.0)
        assert q == pytest.approx(0.0, abs=1e-13)
        assert T_SUB_50PA - 1e-9 <= T2 <= T + 1e-12 and X2 <= X
        T, X = T2, X2
    assert T - T_SUB_50PA < 0.05 and X < 0.2
    # a bead below T_sub sublimates nothing
    assert V.exchange_fixed_vapour(p, T_SUB_50PA - 3.0, 0.2, 0.0, T_WALL, 10.0)[:2] == \
        (T_SUB_50PA - 3.0, 0.2)


def test_the_ice_going_out_moves_the_bead_onto_the_isobar_with_its_heat():
    p = vlaw(1e-6)
    X = X_DES + 2e-10 * (X_INI - X_DES)
    T = T_SUB_50PA + 30.0
    h0 = bead.stored_heat(p, T, X)
    T1, X1, q = V.exchange_fixed_vapour(p, T, X, 1e-3, T_WALL, 1.0)
    assert X1 <= X_DES
    assert bead.stage(p, T1, X1) == bead.DESORPTION
    assert q == pytest.approx(p[M_D] * (bead.stored_heat(p, T1, X1) - h0), abs=1e-12)
