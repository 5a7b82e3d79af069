"""Tests of the scikit-sundae reference solver (`reduced.reference`) against closed forms of the
bead law (docs/model.md §1), its energy ledger, and its switching rules and invariants."""
from __future__ import annotations

import numpy as np
import pytest
from scipy.optimize import brentq

from reduced.history import FIXED, ContactHistory
from reduced.law import (
    C_DES, C_DRY, C_ICE, C_W, DH_SUB, DH_TOT, M_D, T_SUB, X_DES, make_law,
)
from reduced.reference import solve_reference
from reduced.reference_law import flash_to_equilibrium, isobar_constants, stored_heat
from reduced.reference_synthetic import constant_wall_history, paper_law_kwargs, random_history

T_WALL = 293.15
T_COLD = 233.15
RTOL = 1e-8


def law_of(**over):
    kw = paper_law_kwargs()
    kw.update(over)
    return make_law(**kw)


def one_bead_closed_form(law, K, T0, X0, T_w):
    """Times and states of one bead on a wall of constant conductance K (docs/model.md §1 stages).

    heating:     T = T_w - (T_w - T0) exp(-K t / (m c1)),  t1 = (m c1/K) ln((T_w-T0)/(T_w-T_sub))
    sublimation: X = X0 - K (T_w - T_sub) (t - t1) / (m Δh_sub),  t2 = m Δh_sub (X0-X_des)/(K D)
    desorption:  m (A - B s) ds/dt = K (D - s)  =>  B s - (A - B D) ln((D - s)/D) = K t'/m
    """
    m = law[M_D]
    c1 = law[C_DRY] + X0 * law[C_ICE]
    D = T_w - law[T_SUB]
    A, B = isobar_constants(law)
    t1 = m * c1 / K * np.log((T_w - T0) / D)
    t2 = m * law[DH_SUB] * (X0 - law[X_DES]) / (K * D)

    def desorption_time(s):
        return m / K * (B * s - (A - B * D) * np.log((D - s) / D))

    def state(t):
        if t <= t1:
            return T_w - (T_w - T0) * np.exp(-K * t / (m * c1)), X0, 1
        if t <= t1 + t2:
            return law[T_SUB], X0 - K * D * (t - t1) / (m * law[DH_SUB]), 2
        tp = t - t1 - t2
        s = brentq(lambda s: desorption_time(s) - tp, 0.0, D * (1 - 1e-15), xtol=1e-14)
        return law[T_SUB] + s, law[X_DES] - law[C_DES] * s, 3

    return t1, t2, desorption_time, state


def run_one_bead(law, K, T0, X0, T_w, t_out, **kw):
    t_out = np.asarray(t_out, dtype=float)
    return solve_reference(law, constant_wall_history(1, t_out[-1], 1, K), T0, X0, T_w, t_out,
                           **kw)


# Tolerance on states: a BDF integration at relative tolerance rtol keeps its global error
# within ~100 rtol of the state's scale over a few thermal time constants (measured: 1.8e-6 K
# and 1.8e-9 in X on the one-bead runs, i.e. ~6 rtol).
def T_TOL(scale=T_WALL):
    return 100 * RTOL * scale


X_TOL = 100 * RTOL * 0.33


@pytest.mark.parametrize("K", [1e-9, 1e-3, 10.0])
def test_one_bead_each_stage_matches_closed_form(K):
    """Heating, sublimation and desorption of one bead on a constant-conductance wall, over nine
    decades of conductance (time constants from ~1e8 s down to ~0.01 s)."""
    law = law_of()
    X0, X_lim = 0.33, 0.07
    t1, t2, desorption_time, state = one_bead_closed_form(law, K, T_COLD, X0, T_WALL)
    s_lim = (law[X_DES] - X_lim) / law[C_DES]
    t_lim = t1 + t2 + desorption_time(s_lim)
    t = np.sort(np.append(np.linspace(0.0, 1.2 * t_lim, 97), t_lim))
    r = run_one_bead(law, K, T_COLD, X0, T_WALL, t, rtol=RTOL, limit=X_lim)
    exact = np.array([state(tt) for tt in t])
    np.testing.assert_allclose(r.T[:, 0], exact[:, 0], rtol=0, atol=T_TOL())
    np.testing.assert_allclose(r.X[:, 0], exact[:, 1], rtol=0, atol=X_TOL)
    np.testing.assert_array_equal(r.stage[:, 0], exact[:, 2].astype(int))
    assert {1, 2, 3} <= set(r.stage[:, 0].tolist())
    # the drying time to X_lim: the solver's X at the closed-form time, turned into a time error
    i = int(np.flatnonzero(t == t_lim)[0])
    A, B = isobar_constants(law)
    D = T_WALL - law[T_SUB]
    dXdt = -law[C_DES] * K * (D - s_lim) / (law[M_D] * (A - B * s_lim))
    assert abs((r.X[i, 0] - X_lim) / dXdt) < 1e-6 * t_lim
    # the same times located as roots: end of sublimation (t1 + t2) and the limit crossing
    assert r.primary_time_s[0] == pytest.approx(t1 + t2, rel=1e-6)
    assert r.drying_time_s[0] == pytest.approx(t_lim, rel=1e-6)
    assert r.n_events >= 2


def test_energy_ledger_closes_with_pairs():
    """Multi-bead run with bead-bead conduction (GEOMETRY mode): stored heat from the state
    function equals the integrated wall heat. At rtol 1e-10 the integration error of both sides
    is ~1e-9 of the heat moved; 1e-8 leaves a tenfold margin."""
    law = make_law(**paper_law_kwargs(S=10.0))
    h = random_history(12, 1800.0, 10.0, seed=3)
    r = solve_reference(law, h, T_COLD, 0.33, T_WALL, np.linspace(0, 1800.0, 19), rtol=1e-10)
    assert r.wall_heat_J[-1] > 0.0
    assert {1, 2, 3} <= set(np.unique(r.stage).tolist())  # the run crossed every stage
    assert r.energy_closure < 1e-8
    np.testing.assert_allclose(r.stored_heat_J, r.wall_heat_J, rtol=0,
                               atol=1e-8 * r.wall_heat_J[-1])


def test_pairwise_exchange_cancels_without_wall():
    """No wall contact at all: the beads only exchange heat, so their stored heat sums to zero
    (and the wall delivered nothing), while individual beads do change."""
    law = make_law(**paper_law_kwargs(S=10.0))
    base = random_history(8, 600.0, 10.0, seed=4)
    h = ContactHistory(base.t_edges, np.zeros_like(base.g_wall), base.pair_ptr, base.pair_i,
                       base.pair_j, base.pair_g, base.wall_mode, base.wall_conductivity)
    T0 = np.linspace(T_COLD, 300.0, 8)
    X0 = np.where(T0 > 250, 0.09, 0.33)
    r = solve_reference(law, h, T0, X0, T_WALL, np.linspace(0, 600.0, 7), rtol=1e-10)
    np.testing.assert_array_equal(r.wall_heat_J, 0.0)
    moved = law[M_D] * np.abs(stored_heat(law, r.T[-1], r.X[-1])
                              - stored_heat(law, r.T_start, r.X_start)).sum()
    assert moved > 1.0  # scaled J: real exchange happened
    assert abs(r.stored_heat_J[-1]) < 1e-8 * moved
    assert r.energy_closure < 1e-8


def two_bead_history(t_end, n_steps, K_wall, g_pair):
    """Bead 0 on the wall (K_wall [W/K], FIXED wall mode) and in contact with bead 1 through the
    pair geometry `g_pair` [m]: K = λ_01 s g, with the beads' current conductivities (~1 W/(m K)),
    so g = 2e-3 m gives a strong contact of ~2e-3 W/K."""
    g = np.zeros((n_steps, 2))
    g[:, 0] = K_wall
    return ContactHistory(
        t_edges=np.linspace(0, t_end, n_steps + 1), g_wall=g,
        pair_ptr=np.arange(n_steps + 1, dtype=np.int64),
        pair_i=np.zeros(n_steps, dtype=np.int64), pair_j=np.ones(n_steps, dtype=np.int64),
        pair_g=np.full(n_steps, g_pair), wall_mode=FIXED)


def test_bead_at_T_sub_with_ice_cools_when_it_loses_heat():
    """A bead at T_sub with ice and a much colder neighbour (and a weak wall) loses heat: it drops
    below T_sub with X unchanged (stage 1), never re-freezes vapour; as the neighbour warms it
    comes back to T_sub and sublimates."""
    law = law_of()
    h = two_bead_history(3000.0, 1, K_wall=2e-4, g_pair=2e-3)
    t = np.linspace(0, 3000.0, 301)
    r = solve_reference(law, h, [law[T_SUB], T_COLD], [0.30, 0.33], T_WALL, t, rtol=RTOL)
    assert r.stage[1, 0] == 1 and r.T[1, 0] < law[T_SUB] - 0.1
    early = t < t[np.argmax(r.stage[:, 0] == 2)]
    np.testing.assert_array_equal(r.X[early, 0], 0.30)  # no re-freezing, no sublimation
    assert np.any(r.stage[:, 0] == 2) and r.X[-1, 0] < 0.30  # heats back and sublimates
    ice = r.X > law[X_DES]
    assert np.all(r.T[ice] <= law[T_SUB] + 1e-9)
    assert np.all(np.diff(r.X, axis=0) <= 1e-14)
    assert r.energy_closure < 1e-6


def test_initial_ice_above_T_sub_flashes():
    """Ice above T_sub: the sensible excess sublimates adiabatically (h conserved); with enough
    excess the ice goes and the rest climbs the isobar; an ice-free bead above its isobar drops
    onto it."""
    law = law_of()
    T0 = np.array([260.0, 330.0, 290.0, 250.0])
    X0 = np.array([0.33, 0.11, 0.08, 0.08])
    T, X, flashed = flash_to_equilibrium(law, T0, X0)
    np.testing.assert_array_equal(flashed, [True, True, True, False])
    np.testing.assert_allclose(stored_heat(law, T, X), stored_heat(law, T0, X0), rtol=1e-12,
                               atol=1e-9)
    c1 = law[C_DRY] + 0.33 * law[C_ICE]
    assert T[0] == law[T_SUB]
    assert X[0] == pytest.approx(0.33 - c1 * (260.0 - law[T_SUB]) / law[DH_SUB], rel=1e-12)
    for k in (1, 2):  # on the isobar, above T_sub, below its starting temperature
        assert X[k] == pytest.approx(law[X_DES] - law[C_DES] * (T[k] - law[T_SUB]), abs=1e-15)
        assert law[T_SUB] < T[k] < T0[k]
    # the solver starts from the flashed state and says so
    r = run_one_bead(law, 1e-3, 260.0, 0.33, T_WALL, [0.0, 10.0])
    assert r.flashed[0] and r.T[0, 0] == law[T_SUB] and r.X[0, 0] == pytest.approx(X[0])
    assert r.stage[0, 0] == 2
    assert len(r.notes) == 1 and "flashed" in r.notes[0]


def test_partly_dry_bead_heats_sensibly_to_its_isobar_then_desorbs():
    """X0 = 0.08 < X_des, cold: stage 4 with c_dry + X c_w until T_iso(X0) = T_sub + 25 K,
    reached at t* = (m c4/K) ln((T_w - T0)/(T_w - T_iso)); then desorption."""
    law = law_of()
    K, X0 = 1e-3, 0.08
    c4 = law[C_DRY] + X0 * law[C_W]
    T_iso = law[T_SUB] + (law[X_DES] - X0) / law[C_DES]
    t_star = law[M_D] * c4 / K * np.log((T_WALL - T_COLD) / (T_WALL - T_iso))
    t = np.linspace(0, 3 * t_star, 151)
    r = run_one_bead(law, K, T_COLD, X0, T_WALL, t, rtol=RTOL)
    before = t < t_star
    exact = T_WALL - (T_WALL - T_COLD) * np.exp(-K * t[before] / (law[M_D] * c4))
    np.testing.assert_allclose(r.T[before, 0], exact, rtol=0, atol=T_TOL())
    np.testing.assert_array_equal(r.X[before, 0], X0)
    np.testing.assert_array_equal(r.stage[before, 0], 4)
    after = t > t_star * 1.01
    assert np.all(r.stage[after, 0] == 3) and np.all(r.X[after, 0] < X0)
    # on the isobar afterwards
    np.testing.assert_allclose(r.X[after, 0],
                               law[X_DES] - law[C_DES] * (r.T[after, 0] - law[T_SUB]),
                               rtol=0, atol=X_TOL)


def test_vertical_isobar_C_des_zero():
    """C_des = 0: sublimation ends exactly at X_des (the residual), then the bead heats sensibly
    with c_dry + X_des c_w, reported as stage 3 while it gains heat."""
    law = law_of(C_des=0.0)
    K = 1e-3
    t1, t2, _, _ = one_bead_closed_form(law, K, T_COLD, 0.33, T_WALL)
    c = law[C_DRY] + law[X_DES] * law[C_W]
    t = np.linspace(0, t1 + t2 + 3 * law[M_D] * c / K, 121)
    r = run_one_bead(law, K, T_COLD, 0.33, T_WALL, t, rtol=RTOL)
    after = t > t1 + t2
    exact = T_WALL - (T_WALL - law[T_SUB]) * np.exp(-K * (t[after] - t1 - t2) / (law[M_D] * c))
    np.testing.assert_allclose(r.T[after, 0], exact, rtol=0, atol=T_TOL())
    np.testing.assert_array_equal(r.X[after, 0], law[X_DES])
    np.testing.assert_array_equal(r.stage[after, 0], 3)


def test_drying_off_is_sensible_only():
    """Drying off: X stays, the bead heats with c_dry + X c_ice through T_sub without a plateau."""
    law = law_of(drying=False)
    K = 1e-3
    c1 = law[C_DRY] + 0.33 * law[C_ICE]
    t = np.linspace(0, 5 * law[M_D] * c1 / K, 51)
    r = run_one_bead(law, K, T_COLD, 0.33, T_WALL, t, rtol=RTOL)
    exact = T_WALL - (T_WALL - T_COLD) * np.exp(-K * t / (law[M_D] * c1))
    np.testing.assert_allclose(r.T[:, 0], exact, rtol=0, atol=T_TOL())
    np.testing.assert_array_equal(r.X[:, 0], 0.33)
    assert r.T[-1, 0] > law[T_SUB] + 30.0
    assert r.n_events == 0


def test_wall_colder_than_T_sub_never_sublimates():
    law = law_of()
    T_w = law[T_SUB] - 5.0
    t = np.linspace(0, 2e4, 41)
    r = run_one_bead(law, 1e-3, T_COLD, 0.33, T_w, t, rtol=RTOL)
    np.testing.assert_array_equal(r.X[:, 0], 0.33)
    np.testing.assert_array_equal(r.stage[:, 0], 1)
    assert r.T[-1, 0] == pytest.approx(T_w, abs=1e-6)
    assert np.all(r.T <= T_w + T_TOL())


def test_invariants_on_a_random_history():
    """X never increases; T stays within [min(T0, T_wall), max(T0, T_wall)]; no bead is above
    T_sub while ice remains; stages are valid codes and consistent with the state."""
    law = make_law(**paper_law_kwargs(S=10.0))
    n = 16
    rng = np.random.default_rng(5)
    T0 = rng.uniform(T_COLD, 250.0, n)  # some start with ice above T_sub: flashed
    X0 = rng.uniform(0.06, 0.33, n)
    h = random_history(n, 3600.0, 10.0, seed=6)
    r = solve_reference(law, h, T0, X0, T_WALL, np.linspace(0, 3600.0, 73), rtol=RTOL)
    assert np.all(np.diff(r.X, axis=0) <= 1e-12)
    lo = min(r.T_start.min(), T_WALL)
    assert np.all(r.T >= lo - T_TOL()) and np.all(r.T <= T_WALL + T_TOL())
    ice = r.X > law[X_DES]
    assert np.all(r.T[ice] <= law[T_SUB] + 1e-9)
    assert set(np.unique(r.stage).tolist()) <= {1, 2, 3, 4}
    assert np.all((r.stage <= 2) == ice)
    assert r.energy_closure < 1e-6


def test_stored_heat_is_continuous_and_matches_the_stage_balances():
    law = law_of()
    T_sub, X_des = law[T_SUB], law[X_DES]
    eps = 1e-9
    h = stored_heat(law, [T_sub, T_sub, T_sub + eps], [X_des + eps, X_des - eps, X_des])
    # h -> 0 at the corner from every side, linearly (largest slope Δh_sub per unit X): no jump
    assert np.all(np.abs(h) <= 1.01 * law[DH_SUB] * eps)
    # sublimation: dh = -Δh_sub dX at T_sub; on the isobar: dh = c_app dT
    assert stored_heat(law, T_sub, 0.2) == pytest.approx(law[DH_SUB] * (X_des - 0.2))
    s, ds = 20.0, 1e-4
    X_iso = X_des - law[C_DES] * np.array([s, s + ds])
    dh = np.diff(stored_heat(law, T_sub + np.array([s, s + ds]), X_iso))[0]
    c_app = law[C_DRY] + X_iso[0] * law[C_W] + law[C_DES] * law[DH_TOT]
    assert dh / ds == pytest.approx(c_app, rel=1e-6)


def test_rejects_outputs_outside_the_history():
    law = law_of()
    with pytest.raises(ValueError):
        solve_reference(law, constant_wall_history(1, 10.0, 1, 1e-3), T_COLD, 0.33, T_WALL,
                        [0.0, 20.0])
    with pytest.raises(ValueError):
        solve_reference(law, constant_wall_history(1, 10.0, 1, 1e-3), T_COLD, 0.33, T_WALL,
                        [5.0, 1.0])


def test_gmres_path_matches_the_dense_path():
    """Many beads take GMRES with a block preconditioner instead of the dense direct solver:
    the same run both ways agrees to the integration tolerance (the preconditioner changes
    only how the Newton systems are solved, not what is solved)."""
    law = make_law(**paper_law_kwargs(S=10.0))
    h = random_history(10, 1200.0, 10.0, seed=8)
    t = np.linspace(0, 1200.0, 13)
    dense = solve_reference(law, h, T_COLD, 0.33, T_WALL, t, rtol=RTOL, dense_max_beads=100)
    krylov = solve_reference(law, h, T_COLD, 0.33, T_WALL, t, rtol=RTOL, dense_max_beads=0)
    np.testing.assert_allclose(krylov.T, dense.T, rtol=0, atol=T_TOL())
    np.testing.assert_allclose(krylov.X, dense.X, rtol=0, atol=X_TOL)
    assert krylov.energy_closure < 1e-6


@pytest.mark.parametrize("dense_max_beads", [100, 0])
def test_stiff_pair_on_a_long_step_matches_the_matrix_exponential(dense_max_beads):
    """Drying off (sensible heat only: a linear system), two 1e-7 kg beads in contact through
    g = 6 m (K = λ g ~ 1 W/K, exchange time ~1e-4 s), bead 0 on a 1e-3 W/K wall, one 3000 s
    history step: C dT/dt = K_p (T_j - T_i) + K_w (T_w - T_i), solved exactly by the matrix
    exponential. Both linear-solver paths follow it, close the ledger and need few rhs calls.
    Measured before the GMRES preconditioner held the pair coupling (each bead's own block
    only): 359 503 rhs calls, 6 s, ledger closure 3.7e-4; now 832 rhs calls, closure 5e-13
    (dense path: 459 calls, 6e-8)."""
    from reduced.law import EPS_DRY, LAM_DRY, LAM_ICE, RHO_ICE, V_BEAD
    from scipy.linalg import expm

    law = make_law(**{**paper_law_kwargs(), "m_d": 1e-7}, drying=False)
    X0, K_w, g, t_end = 0.33, 1e-3, 6.0, 3e3
    phi = min(law[EPS_DRY], X0 * law[M_D] / (law[RHO_ICE] * law[V_BEAD]))
    K_p = ((1.0 - law[EPS_DRY]) * law[LAM_DRY] + phi * law[LAM_ICE]) * g  # size factor 1 at X_ini
    C = law[M_D] * (law[C_DRY] + X0 * law[C_ICE])
    T0 = np.array([T_COLD, 260.0])
    A = np.array([[-(K_p + K_w), K_p], [K_p, -K_p]]) / C
    b = np.array([K_w * T_WALL, 0.0]) / C
    t = np.array([0.0, 1e-5, 1e-4, 1e-3, 1.0, 100.0, t_end])
    M = np.zeros((3, 3))
    M[:2, :2], M[:2, 2] = A, b
    exact = np.array([(expm(M * tk) @ np.append(T0, 1.0))[:2] for tk in t])
    r = solve_reference(law, two_bead_history(t_end, 1, K_w, g), T0, X0, T_WALL, t, rtol=RTOL,
                        dense_max_beads=dense_max_beads)
    np.testing.assert_allclose(r.T, exact, rtol=0, atol=T_TOL())
    assert r.energy_closure < 1e-6
    assert r.n_rhs < 10_000


def test_stiff_pairs_drying_to_the_residual_on_long_steps_both_linear_solvers():
    """Six 1e-7 kg beads, re-paired every 3000 s step through g = 6 m (~0.9 W/K, exchange time
    ~2e-4 s), half of them on a 1e-3 W/K wall each step: they dry within ~20 s and then sit at
    the wall temperature on their isobar, at the residual, for hours, stiffly coupled. Both
    linear-solver paths agree, close the ledger, never return water, and do not chatter.
    Measured before: the switching chattered at t = 0.83 s (both paths; a bead's stage decided
    on heat flows from before the projections); then, with that fixed, the GMRES path chattered
    at t = 19 s (the pair at the wall temperature on its isobar, re-entering it by the solves'
    ~1e-10 K wobble: 1e-12 K hysteresis; and at 612 s with the coupled preconditioner)."""
    law = make_law(**{**paper_law_kwargs(), "m_d": 1e-7})
    n, steps, dt = 6, 4, 3e3
    rng = np.random.default_rng(0)
    g = np.where(rng.random((steps, n)) < 0.5, 1e-3, 0.0)
    pi, pj, ptr = [], [], [0]
    for _ in range(steps):
        a = rng.permutation(n)
        pi += list(a[0::2])
        pj += list(a[1::2])
        ptr.append(len(pi))
    h = ContactHistory(np.linspace(0, steps * dt, steps + 1), g, np.array(ptr), np.array(pi),
                       np.array(pj), np.full(len(pi), 6.0), wall_mode=FIXED)
    T0 = np.linspace(T_COLD, 260.0, n)
    t = np.concatenate([[0.0, 1.0, 3.0, 10.0, 30.0], h.t_edges[1:]])
    runs = [solve_reference(law, h, T0, 0.33, T_WALL, t, rtol=RTOL, dense_max_beads=dm)
            for dm in (100, 0)]
    X_res = law[X_DES] - law[C_DES] * (T_WALL - law[T_SUB])
    for r in runs:
        assert r.energy_closure < 1e-6
        assert np.all(np.diff(r.X, axis=0) <= 1e-12)
        assert r.n_events < 100  # a few switches per bead (each bead: 1 -> 2 -> 3 and so on)
        np.testing.assert_allclose(r.X[-1], X_res, rtol=0, atol=X_TOL)
        np.testing.assert_allclose(r.T[-1], T_WALL, rtol=0, atol=T_TOL())
    np.testing.assert_allclose(runs[1].T, runs[0].T, rtol=0, atol=T_TOL())
    np.testing.assert_allclose(runs[1].X, runs[0].X, rtol=0, atol=X_TOL)


def test_desorbing_bead_that_loses_heat_leaves_its_isobar_and_returns():
    """An ice-free bead on its isobar touching a cold bead with ice loses heat: it leaves the
    isobar (stage 4) with X unchanged — no re-adsorption — while its neighbour sublimates; once
    the neighbour's ice is gone both warm, and the bead desorbs again from its own isobar."""
    law = law_of()
    X_a = 0.09
    T_iso = law[T_SUB] + (law[X_DES] - X_a) / law[C_DES]
    h = two_bead_history(4e4, 1, K_wall=2e-4, g_pair=2e-3)
    t = np.linspace(0, 4e4, 401)
    r = solve_reference(law, h, [T_iso, T_COLD], [X_a, 0.12], T_WALL, t, rtol=RTOL)
    assert not r.flashed.any()
    off = r.stage[:, 0] == 4
    assert off[1] and np.all(r.X[off, 0] == X_a) and np.all(r.T[off, 0] <= T_iso)
    assert r.T[1, 0] < T_iso - 1.0
    back = np.flatnonzero(r.stage[:, 0] == 3)
    assert back.size and back[0] > np.flatnonzero(off)[0]
    assert r.X[-1, 0] < X_a - 1e-3  # desorbed after its return
    iso = r.stage[:, 0] == 3
    np.testing.assert_allclose(r.X[iso, 0], law[X_DES] - law[C_DES] * (r.T[iso, 0] - law[T_SUB]),
                               rtol=0, atol=X_TOL)
    assert np.all(np.diff(r.X, axis=0) <= 1e-14)


def test_no_refreezing_when_the_plateau_is_reached_as_the_heat_flow_turns():
    """A bead reaching T_sub just as its heat flow turns negative must not keep sublimating
    with Q < 0 (re-freezing vapour would raise X, here by ~4e-8 over seconds). Watched second
    by second over a stretch where this history does it."""
    law = make_law(**paper_law_kwargs(S=10.0))
    h = random_history(10, 320.0, 10.0, seed=8)
    t = np.concatenate([[0.0], np.arange(200.0, 320.0, 1.0)])
    r = solve_reference(law, h, T_COLD, 0.33, T_WALL, t, rtol=RTOL)
    assert np.all(np.diff(r.X[1:], axis=0) <= 1e-13)
    sub = r.stage == 2
    assert np.all(np.abs(r.T[sub] - law[T_SUB]) == 0.0)


def test_drying_times_start_at_zero_below_the_limit_and_stay_nan_when_never_met():
    law = law_of()
    h = constant_wall_history(3, 2e4, 4, 1e-3)
    r = solve_reference(law, h, [T_COLD, T_COLD, T_COLD], [0.33, 0.06, 0.10], T_WALL,
                        [0.0, 2e4], limit=0.065)
    assert r.drying_time_s[1] == 0.0 and r.primary_time_s[1] == 0.0
    assert r.primary_time_s[2] == 0.0
    # the limit is above the residual X_eq(T_wall) = 0.0583: the partly dry bead meets it
    assert 0.0 < r.drying_time_s[2] < 2e4
    t1, t2, _, _ = one_bead_closed_form(law, 1e-3, T_COLD, 0.33, T_WALL)
    assert r.drying_time_s[0] > t1 + t2 == pytest.approx(r.primary_time_s[0], rel=1e-6)
    # a limit below the residual is never met (approached only asymptotically)
    below = solve_reference(law, h, T_COLD, [0.33, 0.06, 0.10], T_WALL, [0.0, 2e4], limit=0.05)
    assert np.all(np.isnan(below.drying_time_s))
    cold = solve_reference(law, h, T_COLD, 0.33, law[T_SUB] - 1.0, [0.0, 2e4], limit=0.065)
    assert np.all(np.isnan(cold.drying_time_s)) and np.all(np.isnan(cold.primary_time_s))


def test_conductances_from_1e_9_to_10_W_per_K_in_a_coupled_run():
    """Six beads, one on a 10 W/K wall (time constant ~0.01 s), one on a 1e-9 W/K wall, pairs
    re-matched every 10 s with conductances log-uniform over 1e-9 .. 10 W/K: stiff and
    non-stiff at once. Both linear-solver paths close the ledger and agree."""
    law = law_of()
    n, steps, t_end = 6, 20, 200.0
    rng = np.random.default_rng(3)
    g = np.zeros((steps, n))
    g[:, 0], g[:, 1] = 10.0, 1e-9
    pi, pj, pg, ptr = [], [], [], [0]
    for _ in range(steps):
        a = rng.permutation(n)
        pi += list(a[0::2])
        pj += list(a[1::2])
        pg += list(10.0 ** rng.uniform(-9, 1, n // 2))  # geometry [m]; K = λ s g, λ ~ 1
        ptr.append(len(pi))
    h = ContactHistory(np.linspace(0, t_end, steps + 1), g, np.array(ptr), np.array(pi),
                       np.array(pj), np.array(pg), wall_mode=FIXED)
    T0 = np.linspace(T_COLD, 260.0, n)
    t = np.linspace(0, t_end, 21)
    runs = [solve_reference(law, h, T0, 0.33, T_WALL, t, rtol=RTOL, dense_max_beads=dm)
            for dm in (100, 0)]
    for r in runs:
        assert r.energy_closure < 1e-6
        assert np.all(np.diff(r.X, axis=0) <= 1e-12)
        assert np.all(r.T <= T_WALL + T_TOL()) and np.all(r.T >= T_COLD - T_TOL())
        ice = r.X > law[X_DES]
        assert np.all(r.T[ice] <= law[T_SUB] + 1e-9)
    assert runs[0].X[-1, 0] == pytest.approx(law[X_DES] - law[C_DES] * (T_WALL - law[T_SUB]),
                                             abs=X_TOL)  # the 10 W/K bead is at its residual
    np.testing.assert_allclose(runs[1].X, runs[0].X, rtol=0, atol=X_TOL)
    np.testing.assert_allclose(runs[1].T, runs[0].T, rtol=0, atol=T_TOL())


def test_the_isobar_ends_where_the_bead_is_dry():
    """A wall hotter than T_sub + X_des/C_des (here +150 K): desorption ends at X = 0, exactly
    at s_dry = X_des/C_des = 105 K and the closed-form time; then the dry bead heats with c_dry
    alone. And a hot ice-free bead beyond the dry end flashes to X = 0 with its heat kept."""
    law = law_of()
    K, T_w = 1e-3, law[T_SUB] + 150.0
    t1, t2, desorption_time, _ = one_bead_closed_form(law, K, T_COLD, 0.33, T_w)
    s_dry = law[X_DES] / law[C_DES]
    t_dry = t1 + t2 + desorption_time(s_dry)
    tau = law[M_D] * law[C_DRY] / K
    t = np.linspace(0, t_dry + 3 * tau, 121)
    r = run_one_bead(law, K, T_COLD, 0.33, T_w, t, rtol=RTOL)
    after = t > t_dry
    np.testing.assert_array_equal(r.X[after, 0], 0.0)
    np.testing.assert_array_equal(r.stage[after, 0], 4)
    exact = T_w - (T_w - law[T_SUB] - s_dry) * np.exp(-(t[after] - t_dry) / tau)
    np.testing.assert_allclose(r.T[after, 0], exact, rtol=0, atol=T_TOL())
    assert np.all(r.X >= 0.0) and r.energy_closure < 1e-6
    T, X, flashed = flash_to_equilibrium(law, [500.0], [0.08])
    assert flashed[0] and X[0] == 0.0 and law[T_SUB] + s_dry < T[0] < 500.0
    assert stored_heat(law, T, X)[0] == pytest.approx(stored_heat(law, [500.0], [0.08])[0],
                                                      rel=1e-12)
