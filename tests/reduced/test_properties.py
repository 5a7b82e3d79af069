"""Property-based tests of the bead law: random materials, conductances over 12
orders of magnitude, steps from tiny to far beyond the thermal time constant, initial states on
every side of every stage boundary. Invariants: finite; T within the range of what touches the
bead; X never increases and never falls below the residual; no stage overshoot; ledger closed."""
import math

import numpy as np
from hypothesis import given, settings
from hypothesis import strategies as st

from reduced import bead
from reduced import law as L
from reduced.law import make_law

V = math.pi / 6 * 0.005**3


@st.composite
def laws(draw):
    C_des = draw(st.sampled_from([0.0, 1e-4, 1e-3, 3e-3]))
    return make_law(
        T_sub=draw(st.floats(230.0, 265.0)), X_des=draw(st.floats(0.02, 0.2)), C_des=C_des,
        c_dry=draw(st.floats(500.0, 3000.0)), c_ice=draw(st.floats(1500.0, 2200.0)),
        c_w=4180.0, dh_sub=draw(st.floats(2.6e6, 2.9e6)), dh_vap=2.45e6,
        m_d=draw(st.floats(1e-7, 1e-3)), lam_dry=draw(st.floats(0.05, 2.0)), lam_ice=2.4,
        eps_dry=draw(st.floats(0.1, 0.7)), V_bead=V, X_ini=0.33,
        S=draw(st.sampled_from([1.0, 10.0, 1e3])))


@st.composite
def states(draw, p):
    """A bead state on some side of some boundary (after the flash the law applies)."""
    T_sub, X_des = p[0], p[1]
    kind = draw(st.sampled_from(["ice_below", "plateau", "isobar", "below_isobar", "any"]))
    if kind == "ice_below":
        return draw(st.floats(T_sub - 40, T_sub - 1e-9)), draw(st.floats(X_des + 1e-9, 0.5))
    if kind == "plateau":
        return T_sub, draw(st.floats(X_des + 1e-12, 0.5))
    if kind == "isobar":
        s = draw(st.floats(0.0, 40.0))
        X = X_des - p[2] * s
        return T_sub + s, max(X, 0.0)
    if kind == "below_isobar":
        X = draw(st.floats(0.0, X_des))
        return draw(st.floats(T_sub - 40, T_sub + 10)), X
    return draw(st.floats(T_sub - 40, T_sub + 40)), draw(st.floats(0.0, 0.5))


def residual(p, T_hot):
    return p[1] - p[2] * max(T_hot - p[0], 0.0)


@settings(max_examples=300, deadline=None)
@given(data=st.data())
def test_wall_exchange_invariants(data):
    p = data.draw(laws())
    T, X = data.draw(states(p))
    T, X, _ = bead.flash(p, T, X)
    T_w = data.draw(st.floats(p[0] - 30.0, p[0] + 80.0))
    K = 10.0 ** data.draw(st.floats(-9.0, 3.0))
    h0 = bead.stored_heat(p, T, X)
    lo, hi = min(T, T_w), max(T, T_w)
    heat = 0.0
    for _ in range(data.draw(st.integers(1, 6))):
        dt = 10.0 ** data.draw(st.floats(-6.0, 7.0))
        X_old = X
        T, X, q = bead.exchange_fixed(p, T, X, K, T_w, dt)
        heat += q
        assert math.isfinite(T) and math.isfinite(X) and math.isfinite(q)
        assert lo - 1e-7 <= T <= hi + 1e-7
        assert X <= X_old
        assert X >= min(residual(p, hi), X_old) - 1e-12
        if X > p[1]:
            assert T <= p[0] + 1e-12
    ref = max(abs(heat), p[8] * abs(h0), 1e-30)
    assert abs(p[8] * (bead.stored_heat(p, T, X) - h0) - heat) <= 1e-9 * ref


@settings(max_examples=300, deadline=None)
@given(data=st.data())
def test_pair_exchange_invariants(data):
    p = data.draw(laws())
    Ti, Xi = bead.flash(p, *data.draw(states(p)))[:2]
    Tj, Xj = bead.flash(p, *data.draw(states(p)))[:2]
    K = 10.0 ** data.draw(st.floats(-9.0, 3.0))
    dt = 10.0 ** data.draw(st.floats(-6.0, 7.0))
    e0 = bead.stored_heat(p, Ti, Xi) + bead.stored_heat(p, Tj, Xj)
    Ti2, Xi2, Tj2, Xj2, q = bead.pair_exchange(p, Ti, Xi, Tj, Xj, K, dt)
    for v in (Ti2, Xi2, Tj2, Xj2, q):
        assert math.isfinite(v)
    lo, hi = min(Ti, Tj), max(Ti, Tj)
    assert lo - 1e-7 <= Ti2 <= hi + 1e-7 and lo - 1e-7 <= Tj2 <= hi + 1e-7
    assert (Ti2 - Tj2) * math.copysign(1.0, Ti - Tj) >= -1e-9  # never crosses over (rounding)
    assert Xi2 <= Xi and Xj2 <= Xj
    for T, X in ((Ti2, Xi2), (Tj2, Xj2)):
        if X > p[1]:
            assert T <= p[0] + 1e-12
    e1 = bead.stored_heat(p, Ti2, Xi2) + bead.stored_heat(p, Tj2, Xj2)
    assert abs(e1 - e0) <= 1e-9 * max(abs(e0), abs(q) / p[8], 1.0)


@settings(max_examples=200, deadline=None)
@given(data=st.data())
def test_flash_lands_on_a_boundary_and_keeps_the_stored_heat(data):
    p = data.draw(laws())
    T0, X0 = data.draw(states(p))
    T, X, flashed = bead.flash(p, T0, X0)
    assert bead.stored_heat(p, T, X) == np.float64(bead.stored_heat(p, T, X)) and math.isfinite(T)
    assert abs(bead.stored_heat(p, T, X) - bead.stored_heat(p, T0, X0)) <= 1e-9 * max(
        1.0, abs(bead.stored_heat(p, T0, X0)))
    assert X <= X0
    if X > p[1]:
        assert T <= p[0] + 1e-12
    elif p[2] > 0 and X > 0.0:
        assert X <= bead.x_eq(p, T) + 1e-12  # not above the isobar (a dry bead is past its end)
    if not flashed:
        assert (T, X) == (T0, X0)


@settings(max_examples=25, deadline=None)
@given(log_a=st.floats(-8.0, -3.0), log_dt=st.floats(-2.0, 5.0), T0=st.floats(220.0, 300.0),
       X0=st.floats(0.0, 0.4), T_w=st.floats(230.0, 320.0), pairs=st.booleans(),
       mode=st.sampled_from(["exact", "coarse"]), seed=st.integers(0, 2**31))
def test_fast_solver_invariants(log_a, log_dt, T0, X0, T_w, pairs, mode, seed):
    """The ensemble integrator over 5 decades of contact size (K ~ 1e-8 .. 1e-2 W/K per contact)
    and 7 of macro step: finite, in range, water never returns, ledger closed, reproducible."""
    from dataclasses import replace

    from reduced.ensemble import EnsembleSettings, run_ensemble
    from tests.reduced.conftest import paper_law, small_environment

    law = paper_law()
    env = small_environment(a_wall=10.0**log_a, a_pair=10.0**log_a)
    dt = 10.0**log_dt
    stg = EnsembleSettings(replicates=2, beads=16, batch=16, duration=40 * dt, every=4 * dt,
                           limit=0.07, T_wall=T_w, lam_wall=16.0, T0=T0, X0=X0, seed=seed,
                           pairs=pairs, time_step=dt, force_mode=mode, stop_when_dry=False)
    res = run_ensemble(law, env, stg)
    T_start, X_start, _ = bead.flash(law, T0, X0)
    assert np.all(np.isfinite(res.T)) and np.all(np.isfinite(res.X))
    lo, hi = min(T_start, T_w), max(T_start, T_w)
    assert np.all(res.T >= lo - 1e-7) and np.all(res.T <= hi + 1e-7)
    assert np.all(res.X <= X_start + 1e-15)
    assert np.all(res.X >= min(residual(law, hi), X_start) - 1e-12)
    ice = res.X > law[L.X_DES]
    assert np.all(res.T[ice] <= law[L.T_SUB] + 1e-12)
    x_max = res.rows[:, :, 7]  # kernel.O_X_MAX per replicate
    assert np.all(np.diff(x_max, axis=1) <= 1e-15)
    delivered = float(res.wall_heat.sum())
    stored = sum(law[L.M_D] * (bead.stored_heat(law, t, x) - bead.stored_heat(law, T0, X0))
                 for t, x in zip(res.T.ravel(), res.X.ravel()))
    rounding = 1e-12 * law[L.M_D] * res.T.size * max(abs(bead.stored_heat(law, T0, X0)), 1e4)
    assert abs(stored - delivered) <= 1e-9 * abs(delivered) + rounding
    again = run_ensemble(law, env, stg)
    assert np.array_equal(again.T, res.T) and np.array_equal(again.X, res.X)
    assert replace(stg) == stg
