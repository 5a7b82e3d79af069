"""The fast ensemble integrator against the scikit-sundae reference on the same contact history.

The fast solver records the contact history it drew (`EnsembleSettings.record`); the reference
integrates exactly that history as a coupled ODE system with located stage switches. The fast
solver is first order in its macro step (wall and pair exchanges are applied one after the other,
conductances frozen over a step), so the test checks two things: at its default step the
differences are within the issue's tolerances (X_mean and X_max curves within 0.002, the batch's
drying end within 1 %), and halving the step shrinks them as a first-order error should — which
shows that what remains is the fast solver's step error, not a difference of model (that would
not shrink). The X_mean discrepancy halves cleanly (ratio 0.55-0.56 over seeds 1-5; bound 0.7).
The per-bead drying times' mean error shrinks less cleanly (ratio 0.53-0.64 over seeds 1-5),
because each step size draws its own history, so their bound is 0.8. Measured at the default
step: X_mean within 4e-4, X_max within 6e-4, per-bead drying times -0.2 % on average.
"""
from __future__ import annotations

import math

import numpy as np
import pytest

from reduced.contacts import Environment, PairProcess, renewal_from_episodes
from reduced.ensemble import EnsembleSettings, run_ensemble
from reduced.kernel import O_X_MAX, O_X_SUM
from reduced.law import make_law
from reduced.reference import solve_reference
from reduced.reference_synthetic import paper_law_kwargs
from reduced.statistics_record import EpisodeStatistics

M = 12
LIMIT = 0.07
EVERY = 60.0
T_WALL, T0, X0 = 293.15, 233.15, 0.33


def environment(seed: int) -> Environment:
    """Renewal wall (episodes ~1.5 s, gaps ~3 s, phi 0.3, a ~ 30 µm) and three pair slots."""
    rng = np.random.default_rng(seed)
    ep = rng.lognormal(np.log(1.5), 0.6, 300)
    a = 3e-5 * rng.uniform(0.5, 1.5, 300)
    gap = rng.lognormal(np.log(3.0), 0.9, 300)
    wall = renewal_from_episodes(EpisodeStatistics(ep, a, gap, 0.3, 3e-5))
    Z = 3.0
    n_slots = int(math.ceil(Z))
    g = 2.0 * 2e-5 * rng.uniform(0.7, 1.3, 200) * Z / n_slots
    return Environment((wall,), PairProcess(Z, n_slots, g, 1.0))


def drying_times(t, X, limit):
    """First crossing of `limit` per bead, linear within the output interval (as the fast solver
    interpolates within its step)."""
    out = np.full(X.shape[1], np.nan)
    for i in range(X.shape[1]):
        k = np.flatnonzero(X[:, i] <= limit)
        if k.size:
            k = k[0]
            out[i] = t[k - 1] + (t[k] - t[k - 1]) * (X[k - 1, i] - limit) / (X[k - 1, i] - X[k, i])
    return out


def compare(law, step_fraction, seed):
    st = EnsembleSettings(replicates=1, beads=M, batch=M, duration=24000.0, every=EVERY,
                          limit=LIMIT, T_wall=T_WALL, lam_wall=16.0, T0=T0, X0=X0, seed=seed,
                          record=True, stop_when_dry=False, step_fraction=step_fraction)
    fast = run_ensemble(law, environment(seed), st)
    h = fast.history
    assert h is not None and h.n_beads == M and h.pair_i.size > 0
    ref = solve_reference(law, h, T0, X0, T_WALL, h.t_edges, limit=LIMIT)
    stride = int(round(EVERY / fast.dt))
    n_rows = fast.rows.shape[1]
    X_ref = ref.X[::stride][:n_rows]
    d_mean = np.abs(fast.rows[0, :, O_X_SUM] / M - X_ref.mean(axis=1)).max()
    d_max = np.abs(fast.rows[0, :, O_X_MAX] - X_ref.max(axis=1)).max()
    t_fast = fast.drying_time[0]
    t_ref = ref.drying_time_s  # located as roots
    # the output-interpolated crossing agrees with the roots far below the tolerances here
    np.testing.assert_allclose(drying_times(h.t_edges, ref.X, LIMIT), t_ref, rtol=1e-4)
    assert not np.isnan(t_fast).any() and not np.isnan(t_ref).any()  # every bead dried in both
    rel = t_fast / t_ref - 1.0
    end_rel = t_fast.max() / t_ref.max() - 1.0
    return dict(d_mean=d_mean, d_max=d_max, rms=float(np.sqrt(np.mean(rel**2))),
                bias=float(np.mean(rel)), end_rel=end_rel, closure=ref.energy_closure)


@pytest.mark.parametrize("seed", [1, 2, 3])
def test_fast_solver_converges_onto_the_reference(seed):
    law = make_law(**paper_law_kwargs(S=4.0))
    coarse = compare(law, 0.05, seed)  # the fast solver's default step fraction
    fine = compare(law, 0.025, seed)
    assert coarse["closure"] < 1e-6 and fine["closure"] < 1e-6
    # the tolerances at the default step
    assert coarse["d_mean"] < 0.002 and coarse["d_max"] < 0.002
    assert abs(coarse["end_rel"]) < 0.01
    assert coarse["rms"] < 0.01
    # first order in the step: halving it shrinks the discrepancy (module docstring)
    assert fine["d_mean"] <= 0.7 * coarse["d_mean"]
    assert abs(fine["bias"]) <= 0.8 * abs(coarse["bias"])


def test_constant_model_fast_solver_matches_the_reference_to_its_tolerance():
    """The constant contact model (fixed wall conductance, no pairs): nothing is split or frozen
    over a step, and the fast solver's path map is piecewise exact, so the two solvers must
    agree to the reference's own tolerance (100 rtol of the state, as in test_reference), not
    just the issue's 0.002. Crossing times are the exception the fast solver states: it
    interpolates them linearly in its step — within a hundredth of a step for the limit (on the
    smooth isobar), within one step for the end of sublimation (where the path bends)."""
    law = make_law(**paper_law_kwargs())
    st = EnsembleSettings(replicates=1, beads=3, batch=3, duration=3000.0, every=30.0,
                          limit=LIMIT, T_wall=T_WALL, lam_wall=16.0, T0=T0, X0=X0, seed=1,
                          record=True, stop_when_dry=False)
    fast = run_ensemble(law, Environment((), None, fixed_K=1e-3), st)
    h = fast.history
    assert h.wall_mode == 1 and h.pair_i.size == 0
    ref = solve_reference(law, h, T0, X0, T_WALL, h.t_edges, limit=LIMIT)
    stride = int(round(st.every / fast.dt))
    Xr = ref.X[::stride][: fast.rows.shape[1]]
    np.testing.assert_allclose(fast.rows[0, :, O_X_SUM] / 3, Xr.mean(axis=1), rtol=0,
                               atol=100 * 1e-8 * X0)
    np.testing.assert_allclose(fast.drying_time[0], ref.drying_time_s, rtol=0,
                               atol=0.01 * fast.dt)
    np.testing.assert_allclose(fast.primary_time[0], ref.primary_time_s, rtol=0, atol=fast.dt)
