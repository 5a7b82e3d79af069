"""Property-based tests of the scikit-sundae reference solver (`reduced.reference`):
random bead laws (those of tests/reduced/test_properties.py), conductances over 12
decades (1e-9 .. 1e3 W/K), output spans from 1e-6 s to 1e7 s (far beyond the thermal time
constant), initial states on every side of every stage boundary.

Invariants: finite; T within the range of the (flashed) initial states and the wall; X never
increases and never falls below the residual at the hottest temperature present; no stage
overshoot (ice only at or below T_sub, an ice-free bead never above its isobar); the energy
ledger closed; the same input gives the same output. Agreement with the fast solver where it
is exact: one bead on a fixed-conductance wall (`reduced.bead.exchange_fixed`, piecewise
exact) and the constant contact model through `reduced.ensemble.run_ensemble`.

Tolerances: CVODE at rtol 1e-8 keeps its global error within ~100 rtol of the state's scale
(tests/reduced/test_reference.py, measured ~6 rtol on one-bead runs): 3e-4 K and 3.3e-7 in X.
Few examples each (CVODE is slow next to the path map); the suite derandomizes them.
"""
from __future__ import annotations

import math

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from reduced import bead
from reduced.history import FIXED, ContactHistory
from reduced.law import C_DRY, C_ICE, C_W, DH_SUB, M_D, N_PARAMS, R_BEAD, T_SUB, V_BEAD, X_DES
from reduced.reference import solve_reference
from reduced.reference_cvode import default_atol
from reduced.reference_switching import INSIDE_ATOL
from reduced.reference_synthetic import constant_wall_history, paper_law_kwargs
from tests.reduced.test_properties import laws, residual, states

RTOL = 1e-8
T_TOL = 100 * RTOL * 300.0  # [K]
X_TOL = 100 * RTOL * 0.33


def printed_law(head: np.ndarray) -> np.ndarray:
    """A law printed when it had 17 entries (before vapour transport), as the law of today: the
    entries added since are those of the heat-limited law (reduced.law.BeadLaw.packed)."""
    law = np.zeros(N_PARAMS)
    law[:head.size] = head
    law[R_BEAD] = (3.0 * law[V_BEAD] / (4.0 * np.pi)) ** (1.0 / 3.0)
    return law


def wall_temperatures(law):
    """T_sub - 30 K .. T_sub + 80 K, and T_sub itself (a wall on the plateau's boundary)."""
    T_sub = float(law[T_SUB])
    return st.one_of(st.just(T_sub), st.floats(T_sub - 30.0, T_sub + 80.0))


def assert_invariants(law, r, T_w):
    """The invariants of the module docstring on a ReferenceResult with wall temperature T_w."""
    T, X = r.T, r.X
    assert np.all(np.isfinite(T)) and np.all(np.isfinite(X))
    assert np.isfinite(r.wall_heat_J).all() and math.isfinite(r.energy_closure)
    lo = min(float(r.T_start.min()), T_w)
    hi = max(float(r.T_start.max()), T_w)
    assert np.all(T >= lo - T_TOL) and np.all(T <= hi + T_TOL)
    assert np.all(np.diff(X, axis=0) <= 1e-12)  # water never comes back
    floor = np.minimum(max(residual(law, hi), 0.0), r.X_start)
    assert np.all(X >= floor - X_TOL) and np.all(X >= 0.0)
    ice = X > law[X_DES]
    assert np.all(T[ice] <= law[T_SUB] + 1e-9)  # no bead with ice above the plateau
    wet = ~ice & (X > X_TOL)  # ice-free, not past the isobar's dry end
    assert np.all(X[wet] <= bead.x_eq(law, T[wet]) + X_TOL)  # never above its isobar
    assert set(np.unique(r.stage).tolist()) <= {1, 2, 3, 4}
    # ledger: closed to 1e-6 of the heat moved, plus per CVODE (re)start the solver's absolute
    # allowances, which dominate when little heat moves: the documented nudge (a bead that
    # starts to cool on its boundary is moved INSIDE_ATOL atol = 1e-7 K into its cooling stage,
    # m_d c 1e-7 K each, at most one per bead) and 100 atol of the wall heat W (its global
    # error, as for the states above). Found by this test: 2 beads on the plateau with
    # 1.6e-9 W/K to a cold wall (the nudge), a bead 0.02 K above a wall at T_sub (atol of W)
    err = float(np.max(np.abs(r.stored_heat_J - r.wall_heat_J)))
    scale = err / r.energy_closure if r.energy_closure > 0.0 else 0.0  # the solver's own scale
    n = T.shape[1]
    c_max = law[C_DRY] + float(r.X_start.max()) * max(law[C_ICE], law[C_W])
    nudge = law[M_D] * c_max * INSIDE_ATOL * RTOL * 1.0
    atol_W = default_atol(law, n, RTOL)[-1]
    allowance = r.n_restarts * (n * nudge + 100.0 * atol_W)
    assert err <= 1e-6 * scale + allowance, (r.energy_closure, err, allowance)


@settings(max_examples=40, deadline=None)
@given(data=st.data())
def test_one_bead_on_a_fixed_wall_matches_the_piecewise_exact_path_map(data):
    """One bead, constant K: the reference (located switches, BDF) and the fast solver's
    piecewise-exact exchange (`bead.exchange_fixed` from the start to each output time) are the
    same function of time; every invariant holds on the way."""
    law = data.draw(laws())
    T0, X0 = data.draw(states(law))
    T_w = data.draw(wall_temperatures(law))
    K = 10.0 ** data.draw(st.floats(-9.0, 3.0))
    t_end = 10.0 ** data.draw(st.floats(-6.0, 7.0))
    t = t_end * np.array([0.0, 1e-3, 0.01, 0.1, 0.3, 1.0])
    Ts, Xs, _ = bead.flash(law, T0, X0)
    r = solve_reference(law, constant_wall_history(1, t_end, 1, K), T0, X0, T_w, t, rtol=RTOL)
    assert_invariants(law, r, T_w)
    # both flash an off-equilibrium start alike (two implementations: to rounding; a state
    # within an ulp of its isobar may count as flashed in one and not in the other)
    assert abs(r.T_start[0] - Ts) <= 1e-9 and abs(r.X_start[0] - Xs) <= 1e-12
    for k, tk in enumerate(t):
        Tf, Xf, q = bead.exchange_fixed(law, Ts, Xs, K, T_w, tk)
        assert abs(r.T[k, 0] - Tf) <= T_TOL, (k, r.T[k, 0], Tf)
        assert abs(r.X[k, 0] - Xf) <= X_TOL, (k, r.X[k, 0], Xf)
        # the wall heat both ways, relative to the heat a bead can take in this span
        scale = max(abs(q), law[M_D] * (law[DH_SUB] * 0.5 + 2.0 * law[C_DRY] * abs(T_w - Ts)))
        assert abs(r.wall_heat_J[k] - q) <= 1e-5 * scale


def coupled_history(rng, n, n_steps, dt, g_pair_max=1.0):
    """FIXED-mode history: per step and bead a wall conductance log-uniform over 1e-9 .. 1e3
    W/K or none (half the beads), and random pairs with geometry log-uniform over 1e-9 ..
    `g_pair_max` m (K = lambda s g: up to ~1 W/K), rematched every step."""
    g = np.where(rng.random((n_steps, n)) < 0.5, 10.0 ** rng.uniform(-9, 3, (n_steps, n)), 0.0)
    pi, pj, pg, ptr = [], [], [], [0]
    for _ in range(n_steps):
        a = rng.permutation(n)
        m = 2 * (n // 2)
        pi += list(a[0:m:2])
        pj += list(a[1:m:2])
        pg += list(10.0 ** rng.uniform(-9, math.log10(g_pair_max), m // 2))
        ptr.append(len(pi))
    return ContactHistory(np.linspace(0.0, n_steps * dt, n_steps + 1), g, np.array(ptr),
                          np.array(pi, dtype=np.int64), np.array(pj, dtype=np.int64),
                          np.array(pg), wall_mode=FIXED)


@settings(max_examples=30, deadline=None)
@given(data=st.data())
def test_coupled_beads_keep_every_invariant_and_repeat_exactly(data):
    """Several beads exchanging heat with the wall and with each other, stiff and non-stiff at
    once, from states on every side of every boundary: invariants, ledger closed, and an
    identical second run."""
    law = data.draw(laws())
    n = data.draw(st.integers(2, 6))
    starts = [data.draw(states(law)) for _ in range(n)]
    T0 = np.array([s[0] for s in starts])
    X0 = np.array([s[1] for s in starts])
    T_w = data.draw(wall_temperatures(law))
    n_steps = data.draw(st.integers(1, 6))
    dense = data.draw(st.sampled_from([100, 0]))  # direct and GMRES linear solvers
    h = coupled_history(np.random.default_rng(data.draw(st.integers(0, 2**32 - 1))), n,
                        n_steps, 1.0)
    # the span: from 1e-3 up to 1e3 time constants of the fastest exchange (m_d c_dry / K_max,
    # pairs lambda <= 2.4 W/(m K)), so that beads also come to equilibrium on a boundary, where
    # the heat flows are zero to rounding (the switching chattered there, tests below)
    K_max = max(float(h.g_wall.max()), 2.4 * float(h.pair_g.max(initial=0.0)))
    span = law[M_D] * law[C_DRY] / K_max * 10.0 ** data.draw(st.floats(-3.0, 3.0))
    h = ContactHistory(h.t_edges * span / n_steps, h.g_wall, h.pair_ptr, h.pair_i, h.pair_j,
                       h.pair_g, wall_mode=FIXED)
    t = np.sort(np.concatenate([h.t_edges, 0.5 * (h.t_edges[1:] + h.t_edges[:-1])]))
    r = solve_reference(law, h, T0, X0, T_w, t, rtol=RTOL, dense_max_beads=dense)
    assert_invariants(law, r, T_w)
    again = solve_reference(law, h, T0, X0, T_w, t, rtol=RTOL, dense_max_beads=dense)
    for a, b in ((r.T, again.T), (r.X, again.X), (r.stage, again.stage),
                 (r.wall_heat_J, again.wall_heat_J)):
        assert np.array_equal(a, b)


@settings(max_examples=10, deadline=None)
@given(log_K=st.floats(-6.0, -1.0), T0=st.floats(220.0, 300.0), X0=st.floats(0.0, 0.4),
       T_w=st.floats(230.0, 320.0), C_des=st.sampled_from([0.0, 1e-3, 3e-3]),
       S=st.sampled_from([1.0, 10.0, 1e3]))
def test_constant_model_fast_solver_agrees_with_the_reference(log_K, T0, X0, T_w, C_des, S):
    """The constant contact model (fixed K, no pairs) through the fast ensemble integrator and
    through the reference on the history it recorded: X_mean within the reference's own
    tolerance at every output row, over five decades of K and several laws."""
    from reduced.contacts import Environment
    from reduced.ensemble import EnsembleSettings, run_ensemble
    from reduced.kernel import O_X_SUM
    from reduced.law import make_law

    law = make_law(**{**paper_law_kwargs(S=S), "C_des": C_des})
    K = 10.0 ** log_K
    # 40 wall time constants: a bead 60 K below the wall dries in ~6 (dh_sub 0.2 / (c_dry 60 K))
    tau = law[M_D] * law[C_DRY] / K
    stg = EnsembleSettings(replicates=1, beads=2, batch=2, duration=40 * tau, every=2 * tau,
                           limit=0.07, T_wall=T_w, lam_wall=16.0, T0=T0, X0=X0, seed=1,
                           record=True, stop_when_dry=False)
    fast = run_ensemble(law, Environment((), None, fixed_K=K), stg)
    h = fast.history
    assert h.wall_mode == FIXED and h.pair_i.size == 0
    ref = solve_reference(law, h, T0, X0, T_w, h.t_edges, rtol=RTOL)
    assert_invariants(law, ref, T_w)
    stride = int(round(stg.every / fast.dt))
    Xr = ref.X[::stride][: fast.rows.shape[1]]
    np.testing.assert_allclose(fast.rows[0, :, O_X_SUM] / 2, Xr.mean(axis=1), rtol=0,
                               atol=X_TOL)
    np.testing.assert_allclose(fast.T[0], ref.T[-1], rtol=0, atol=T_TOL)  # the final states
    np.testing.assert_allclose(fast.X[0], ref.X[-1], rtol=0, atol=X_TOL)


@pytest.mark.parametrize("dT_wall", [0.0, -1e-9])
def test_a_wall_at_T_sub_does_not_make_the_switching_chatter(dT_wall):
    """The paper bead on a 0.1 W/K wall exactly at T_sub (or 1e-9 K below): it warms to the
    wall and stays there with X unchanged (the exact path map), with one switch at most and
    the ledger closed. The failure it guards against (reduced/reference_switching.py): a bead
    nudged 1e-7 K below T_sub each time its heat flow reads negative heats back and crosses
    again every ~4 s, "stage switches chatter" at t = 4317 s (4499 s 1e-9 K below); not 1e-6 K
    below or 1e-9 K above."""
    from reduced.law import make_law

    law = make_law(**paper_law_kwargs())
    T_w = law[T_SUB] + dT_wall
    r = solve_reference(law, constant_wall_history(1, 1e5, 1, 0.1), 233.15, 0.33, T_w,
                        np.linspace(0.0, 1e5, 11), rtol=RTOL)
    Tf, Xf, _ = bead.exchange_fixed(law, 233.15, 0.33, 0.1, T_w, 1e5)
    assert abs(r.T[-1, 0] - Tf) <= T_TOL and r.X[-1, 0] == Xf == 0.33
    assert r.n_events <= 1
    assert_invariants(law, r, T_w)


def test_a_bead_equilibrated_on_its_isobar_does_not_make_the_switching_chatter():
    """A bead starting on its isobar 5 K above T_sub, 1 W/K to a wall 43 K above T_sub, with
    the law hypothesis found (S = 1e3: capacities 1e-3 of the paper's, C_des 1e-4): it desorbs
    to the residual at the wall temperature within milliseconds and stays. Measured: chatter
    at t = 10.0 s, the bead nudged 1e-7 K off its isobar at every root where its heat flow read
    negative by rounding (the paper law at S = 1 or 1e3, K 1e-3 .. 1 W/K, passed)."""
    # the law as hypothesis printed it (the chatter depends on the last digits)
    law = np.array([2.30000000e+02, 1.72707722e-01, 1.00000000e-04, 9.91036772e-01,
                    1.87765494e+00, 4.18000000e+00, 2.60000000e+03, 2.45000000e+03,
                    8.91569038e-04, 5.00000000e-02, 2.40000000e+00, 6.18529607e-01,
                    6.54498469e-08, 9.17000000e+02, 3.30000000e-01, 1.00000000e+00,
                    1.00000000e+03])
    law = printed_law(law)
    T0, X0 = 235.0, 0.172207722
    t_end = 10.0 ** 2.4
    r = solve_reference(law, constant_wall_history(1, t_end, 1, 1.0), T0, X0, 273.15,
                        np.linspace(0.0, t_end, 11), rtol=RTOL)
    Tf, Xf, _ = bead.exchange_fixed(law, T0, X0, 1.0, 273.15, t_end)
    assert abs(r.T[-1, 0] - Tf) <= T_TOL and abs(r.X[-1, 0] - Xf) <= X_TOL
    assert r.n_events <= 2  # at most: leaves its isobar at the wall temperature by rounding
    assert_invariants(law, r, 273.15)


def test_a_bead_on_its_isobar_next_to_an_identical_cooling_bead_never_readsorbs():
    """Two identical ice-free beads on their isobar 37.9 K above T_sub, in contact (2e-3 m), the
    second on a 1e-3 W/K wall at T_sub: the first loses heat through the pair, so it must leave
    its isobar with X fixed (stage 4). The failure it guards against: stages decided with the
    heat flows from before the beads are projected onto their isobars keep it in stage 3, and
    X rises by 1.1e-3 in 1e-4 s (S = 1e3 law; the paper law does not show it)."""
    law = np.array([262.5618298697424, 0.17996823269230086, 0.001, 1.7565169138911316,
                    1.543669441966142, 4.18, 2722.539103532352, 2450.0, 1.192092896e-07,
                    1.101540492975922, 2.4, 0.3694088524637147, 6.544984694978737e-08, 917.0,
                    0.33, 1.0, 1000.0])
    law = printed_law(law)
    T0, X0, t_end = 300.42527866259184, 0.1421047838994514, 1.0000510245411431e-04
    h = ContactHistory(np.array([0.0, t_end]), np.array([[0.0, 1e-3]]), np.array([0, 1]),
                       np.array([0]), np.array([1]), np.array([2e-3]), wall_mode=FIXED)
    r = solve_reference(law, h, [T0, T0], [X0, X0], law[T_SUB], np.linspace(0.0, t_end, 5),
                        rtol=RTOL)
    assert np.all(np.diff(r.X, axis=0) <= 1e-12)
    assert np.all(r.stage[1:, 0] == 4)
