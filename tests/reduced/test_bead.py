"""The bead law (reduced/bead.py) against closed forms, the state function and its invariants."""
import math

import numpy as np
import pytest

from reduced import bead as b
from reduced.law import make_law

T_SUB = 246.45
T_W = 293.15
M_D = 63.5e-6
V = math.pi / 6 * 0.005**3


def law(C_des=0.001, drying=True, **kw):
    args = dict(T_sub=T_SUB, X_des=0.105, C_des=C_des, c_dry=1674.0, c_ice=1950.0, c_w=4180.0,
                dh_sub=2.83e6, dh_vap=2.45e6, m_d=M_D, lam_dry=0.24, lam_ice=2.4, eps_dry=0.34,
                V_bead=V, X_ini=0.33, drying=drying)
    args.update(kw)
    return make_law(**args)


def stage_times(p, K, T0=233.15, X0=0.33, T_w=T_W):
    """Closed-form durations of heating and sublimation for one bead on a wall (docs/model.md §1)."""
    c1 = p[3] + X0 * p[4]
    t1 = M_D * c1 / K * math.log((T_w - T0) / (T_w - T_SUB))
    t2 = M_D * p[6] * (X0 - p[1]) / (K * (T_w - T_SUB))
    return t1, t2


def desorption_state(p, K, t, T_w=T_W):
    """Closed form on the isobar: B s - (A - B D) ln((D - s)/D) = K t / m_d, solved by bisection."""
    A = p[3] + p[1] * p[5] + p[2] * p[7]
    B = p[2] * p[5]
    D = T_w - T_SUB
    lo, hi = 0.0, D
    for _ in range(200):
        s = 0.5 * (lo + hi)
        f = B * s - (A - B * D) * math.log((D - s) / D) - K * t / M_D
        lo, hi = (s, hi) if f < 0 else (lo, s)
    return s, p[1] - p[2] * s


@pytest.mark.parametrize("dt", [0.5, 7.0, 60.0, 600.0])
def test_one_bead_on_wall_matches_closed_form_in_every_stage(dt):
    p = law()
    K = 2e-4
    t1, t2 = stage_times(p, K)
    T, X, t = 233.15, 0.33, 0.0
    seen = []
    end = t1 + t2 + 3000.0
    while t < end - 1e-9:
        h = min(dt, end - t)
        T, X, _ = b.exchange_fixed(p, T, X, K, T_W, h)
        t += h
        seen.append((t, T, X))
    for t, T, X in seen:
        if t <= t1:
            T_exact = T_W - (T_W - 233.15) * math.exp(-K * t / (M_D * (p[3] + 0.33 * p[4])))
            assert T == pytest.approx(T_exact, abs=1e-9)
            assert X == 0.33
        elif t <= t1 + t2:
            assert T == T_SUB
            X_exact = 0.33 - K * (T_W - T_SUB) * (t - t1) / (M_D * p[6])
            assert X == pytest.approx(X_exact, abs=1e-12)
        else:
            s, X_exact = desorption_state(p, K, t - t1 - t2)
            assert T == pytest.approx(T_SUB + s, abs=1e-8)
            assert X == pytest.approx(X_exact, abs=1e-11)


def test_total_time_to_limit_matches_closed_form():
    """Time to X = 0.07: heating + sublimation + the isobar from X_des down to 0.07."""
    p = law()
    K = 5e-5
    t1, t2 = stage_times(p, K)
    A = p[3] + p[1] * p[5] + p[2] * p[7]
    B = p[2] * p[5]
    D = T_W - T_SUB
    s_lim = (0.105 - 0.07) / 0.001
    t3 = M_D / K * (B * s_lim - (A - B * D) * math.log((D - s_lim) / D))
    t_exact = t1 + t2 + t3
    # bracket the crossing with two big steps of the path map
    T, X, _ = b.exchange_fixed(p, 233.15, 0.33, K, T_W, t_exact * (1 - 1e-9))
    assert X > 0.07
    T, X, _ = b.exchange_fixed(p, 233.15, 0.33, K, T_W, t_exact * (1 + 1e-9))
    assert X < 0.07


@pytest.mark.parametrize("K", [1e-9, 1e-6, 1e-3, 1.0, 10.0])
@pytest.mark.parametrize("dt", [1e-3, 10.0, 1e4, 1e7])
def test_no_overshoot_and_ledger_for_any_conductance_and_step(K, dt):
    p = law()
    T, X = 233.15, 0.33
    h0 = b.stored_heat(p, T, X)
    heat = 0.0
    for _ in range(50):
        T_old, X_old = T, X
        T, X, q = b.exchange_fixed(p, T, X, K, T_W, dt)
        heat += q
        assert np.isfinite(T) and np.isfinite(X)
        assert 233.15 - 1e-9 <= T <= T_W + 1e-9
        assert X <= X_old
        if X > 0.105:
            assert T <= T_SUB  # no T above T_sub while ice remains
        assert X >= 0.105 - 0.001 * (T_W - T_SUB) - 1e-12  # never below the residual
    assert M_D * (b.stored_heat(p, T, X) - h0) == pytest.approx(heat, rel=1e-12, abs=1e-15)


def test_stored_heat_is_continuous_at_the_ice_boundary():
    p = law()
    eps = 1e-9
    h_ice = b.stored_heat(p, T_SUB, 0.105 + eps)
    h_dry = b.stored_heat(p, T_SUB, 0.105 - eps * 0)  # on the isobar at s = 0
    assert h_ice == pytest.approx(h_dry, abs=1e-2)
    assert b.stored_heat(p, T_SUB, 0.105) == pytest.approx(0.0, abs=1e-9)


def test_absorb_moves_stored_heat_by_exactly_q():
    p = law()
    rng = np.random.default_rng(3)
    for _ in range(500):
        X = rng.uniform(0.0, 0.35)
        T = rng.uniform(230.0, 290.0)
        T, X, _ = b.flash(p, T, X)
        q = rng.uniform(0.0, 3e5)
        T2, X2 = b.absorb(p, T, X, q)
        assert b.stored_heat(p, T2, X2) - b.stored_heat(p, T, X) == pytest.approx(q, rel=1e-9, abs=1e-6)
        assert X2 <= X


def test_bead_at_tsub_with_ice_losing_heat_cools_below_tsub_and_keeps_water():
    p = law()
    T, X = b.release(p, T_SUB, 0.2, 1000.0)
    assert T < T_SUB and X == 0.2
    assert b.stage(p, T, X) == b.HEATING
    # a colder neighbour draws heat from it: it leaves the plateau, keeps its water
    Ti, Xi, Tj, Xj, q = b.pair_exchange(p, 240.0, 0.2, T_SUB, 0.2, 1e-3, 100.0)
    assert q > 0.0 and Tj < T_SUB and Xj == 0.2 and Xi == 0.2


def test_bead_starting_with_ice_above_tsub_flashes_conserving_heat():
    p = law()
    T0, X0 = 255.0, 0.2
    T, X, flashed = b.flash(p, T0, X0)
    assert flashed and T == T_SUB and X < X0
    assert b.stored_heat(p, T, X) == pytest.approx(b.stored_heat(p, T0, X0), rel=1e-12)


def test_ice_free_bead_above_isobar_flashes_onto_it():
    p = law()
    T0, X0 = 280.0, 0.09  # isobar temperature of 0.09 is T_sub + 15 K
    T, X, flashed = b.flash(p, T0, X0)
    assert flashed and X < X0
    assert X == pytest.approx(b.x_eq(p, T), abs=1e-12)
    assert b.stored_heat(p, T, X) == pytest.approx(b.stored_heat(p, T0, X0), rel=1e-12)


def test_partly_dry_bead_below_isobar_heats_sensibly_then_desorbs():
    p = law()
    T, X = 240.0, 0.06  # isobar temperature of 0.06 is T_sub + 45 K: far above
    assert b.stage(p, T, X) == b.SENSIBLE
    T2, X2, _ = b.exchange_fixed(p, T, X, 1e-3, T_W, 50.0)
    assert X2 == X and T2 > T
    T3, X3, _ = b.exchange_fixed(p, T, X, 1e-3, T_W, 1e5)
    assert X3 < X  # reached the isobar (46.7 K) and desorbed a little
    assert b.stage(p, T3, X3) == b.DESORPTION


def test_no_desorption_slope_residual_is_xdes():
    p = law(C_des=0.0)
    T, X, _ = b.exchange_fixed(p, 233.15, 0.33, 1e-3, T_W, 1e6)
    assert X == pytest.approx(0.105, abs=1e-15)
    assert T == pytest.approx(T_W, abs=1e-6)


def test_wall_colder_than_tsub_never_sublimates():
    p = law()
    T, X, _ = b.exchange_fixed(p, 233.15, 0.33, 1.0, 240.0, 1e6)
    assert X == 0.33 and T == pytest.approx(240.0)


def test_sensible_variant_keeps_water():
    p = law(drying=False)
    T, X, q = b.exchange_fixed_sensible(p, 233.15, 0.33, 1e-3, T_W, 1e4)
    assert X == 0.33 and T > T_SUB  # no plateau at T_sub
    assert q == pytest.approx(M_D * (b.stored_heat(p, T, X) - b.stored_heat(p, 233.15, 0.33)))


def test_pair_exchange_never_crosses_over_and_conserves_heat():
    p = law()
    rng = np.random.default_rng(7)
    for _ in range(5000):
        Xi, Xj = rng.uniform(0.0, 0.33, 2)
        Ti, Tj = rng.uniform(233.0, 293.0, 2)
        Ti, Xi, _ = b.flash(p, Ti, Xi)
        Tj, Xj, _ = b.flash(p, Tj, Xj)
        K = 10.0 ** rng.uniform(-9, 1)
        dt = 10.0 ** rng.uniform(-3, 6)
        Ti2, Xi2, Tj2, Xj2, q = b.pair_exchange(p, Ti, Xi, Tj, Xj, K, dt)
        if Tj > Ti:
            assert q >= 0.0 and Ti2 <= Tj2 + 1e-9
        else:
            assert q <= 0.0 and Tj2 <= Ti2 + 1e-9
        assert Xi2 <= Xi and Xj2 <= Xj
        assert min(Ti, Tj) - 1e-9 <= Ti2 <= max(Ti, Tj) + 1e-9
        e0 = b.stored_heat(p, Ti, Xi) + b.stored_heat(p, Tj, Xj)
        e1 = b.stored_heat(p, Ti2, Xi2) + b.stored_heat(p, Tj2, Xj2)
        assert e1 == pytest.approx(e0, rel=1e-9, abs=1e-6)
        assert M_D * (b.stored_heat(p, Ti2, Xi2) - b.stored_heat(p, Ti, Xi)) == pytest.approx(q, rel=1e-8, abs=1e-12)


def test_pair_exchange_relaxes_to_the_mean_like_the_two_body_closed_form():
    p = law(drying=False)
    K, dt = 1e-4, 50.0
    Ti, Xi, Tj, Xj, q = b.pair_exchange_sensible(p, 240.0, 0.33, 260.0, 0.33, K, dt)
    C = M_D * (1674.0 + 0.33 * 1950.0)
    gap = 20.0 * math.exp(-2.0 * K * dt / C)
    assert Tj - Ti == pytest.approx(gap, rel=1e-12)
    assert Ti + Tj == pytest.approx(500.0, rel=1e-14)
    # the drying variant gives the same while both stay sensible below T_sub
    Ti2, _, Tj2, _, _ = b.pair_exchange(law(), 230.0, 0.33, 240.0, 0.33, K, dt)
    assert Tj2 - Ti2 == pytest.approx(10.0 * math.exp(-2.0 * K * dt / C), rel=1e-12)


def test_conductivity_follows_ice_volume():
    p = law()
    full = b.conductivity(p, 0.33)
    assert full == pytest.approx(0.66 * 0.24 + 0.34 * 2.4)  # phi capped at eps_dry
    half = b.conductivity(p, 0.1)
    phi = 0.1 * M_D / (917.0 * V)
    assert half == pytest.approx(0.66 * 0.24 + phi * 2.4)
    assert b.size_factor(p, 0.33) == 1.0
    assert b.size_factor(p, 0.0) == pytest.approx((1 / 1.33) ** (1 / 3))


def test_pair_exchange_of_two_masses_is_the_one_mass_map_for_equal_ones_and_keeps_the_heat():
    """`pair_exchange_masses` with m_i = m_j = m_d is `pair_exchange` bit for bit (the one-size
    kernels' results stay); with unequal masses the heat one bead gains, m_i dh_i by its own
    stored heat per kg, is what the other loses."""
    p = law()
    m = M_D  # this module's dry mass, the law's
    rng = np.random.default_rng(3)
    valid = lambda T, X: (T <= T_SUB if X > 0.105  # noqa: E731 (states docs/model.md §1 allows)
                          else X <= 0.105 - 0.001 * max(T - T_SUB, 0.0))
    done = 0
    while done < 200:
        Ti, Tj = rng.uniform(230.0, 290.0, 2)
        Xi, Xj = rng.uniform(0.0, 0.33, 2)
        if not (valid(Ti, Xi) and valid(Tj, Xj)):
            continue
        done += 1
        K, dt = 10 ** rng.uniform(-5, -2), 10 ** rng.uniform(-1, 3)
        assert b.pair_exchange(p, Ti, Xi, Tj, Xj, K, dt) == \
            b.pair_exchange_masses(p, m, m, Ti, Xi, Tj, Xj, K, dt)
        assert b.pair_exchange_sensible(p, Ti, Xi, Tj, Xj, K, dt) == \
            b.pair_exchange_sensible_masses(p, m, m, Ti, Xi, Tj, Xj, K, dt)
        mi, mj = m * rng.uniform(0.1, 3.0, 2)
        out = b.pair_exchange_masses(p, mi, mj, Ti, Xi, Tj, Xj, K, dt)
        gained = mi * (b.stored_heat(p, out[0], out[1]) - b.stored_heat(p, Ti, Xi))
        lost = mj * (b.stored_heat(p, Tj, Xj) - b.stored_heat(p, out[2], out[3]))
        assert gained == pytest.approx(lost, rel=1e-9, abs=1e-12 * m * 1e5)
        assert gained == pytest.approx(out[4], rel=1e-9, abs=1e-12 * m * 1e5)
