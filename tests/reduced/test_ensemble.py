"""The fast ensemble integrator: ledger, invariants, closed form, determinism, modes, history."""
import math
from dataclasses import replace

import numpy as np
import pytest

from reduced import bead
from reduced import law as L
from reduced.contacts import constant_environment
from reduced.ensemble import EnsembleSettings, run_ensemble
from reduced.kernel import O_X_MAX, O_X_SUM

from .conftest import M_D, T_SUB, T_W, paper_law

HOUR = 3600.0


def settings(**kw):
    base = dict(replicates=2, beads=60, batch=60, duration=30 * HOUR, every=0.25 * HOUR,
                limit=0.07, T_wall=T_W, lam_wall=16.0, T0=233.15, X0=0.33, seed=5)
    base.update(kw)
    return EnsembleSettings(**base)


def test_energy_ledger_closes_with_pair_exchange(law, env):
    res = run_ensemble(law, env, settings())
    assert res.energy_closure < 1e-10
    # stored heat per replicate equals that replicate's wall heat: pair flows cancel within it
    for r in range(2):
        stored = sum(M_D * (bead.stored_heat(law, res.T[r, i], res.X[r, i])
                            - bead.stored_heat(law, 233.15, 0.33)) for i in range(60))
        assert stored == pytest.approx(res.wall_heat[r].sum(), rel=1e-10)


def test_invariants_water_never_returns_and_temperatures_stay_in_range(law, env):
    res = run_ensemble(law, env, settings(stop_when_dry=False, duration=12 * HOUR))
    assert np.all(res.T >= 233.15 - 1e-9) and np.all(res.T <= T_W + 1e-9)
    assert np.all(res.X >= 0.105 - 0.001 * (T_W - T_SUB) - 1e-12)
    x_max = res.rows[:, :, O_X_MAX]
    assert np.all(np.diff(x_max, axis=1) <= 1e-15)
    ice = res.X > 0.105
    assert np.all(res.T[ice] <= T_SUB + 1e-12)  # no bead above T_sub while ice remains


def test_same_seed_same_output_other_seed_other_realisation(law, env):
    a = run_ensemble(law, env, settings(duration=6 * HOUR))
    b = run_ensemble(law, env, settings(duration=6 * HOUR))
    c = run_ensemble(law, env, settings(duration=6 * HOUR, seed=6))
    assert np.array_equal(a.X, b.X) and np.array_equal(a.T, b.T)
    assert np.array_equal(a.rows, b.rows)
    assert not np.array_equal(a.X, c.X)
    assert not np.array_equal(a.X[0], a.X[1])  # replicates have their own streams


def closed_form_drying_time(law, K, limit=0.07):
    c1 = law[L.C_DRY] + 0.33 * law[L.C_ICE]
    t1 = M_D * c1 / K * math.log((T_W - 233.15) / (T_W - T_SUB))
    t2 = M_D * law[L.DH_SUB] * (0.33 - 0.105) / (K * (T_W - T_SUB))
    A = law[L.C_DRY] + 0.105 * law[L.C_W] + 0.001 * law[L.DH_TOT]
    B = 0.001 * law[L.C_W]
    D = T_W - T_SUB
    s = (0.105 - limit) / 0.001
    t3 = M_D / K * (B * s - (A - B * D) * math.log((D - s) / D))
    return t1, t2, t3


def test_constant_model_matches_the_closed_form_drying_time(law):
    K, f = 4e-4, 0.5
    env = constant_environment(K, f)
    t1, t2, t3 = closed_form_drying_time(law, K * f)
    errors = []
    for dt in (60.0, 10.0):
        res = run_ensemble(law, env, settings(replicates=1, beads=3, batch=3, every=dt,
                                              duration=10 * HOUR))
        assert np.ptp(res.X) == 0.0  # identical beads stay identical
        # the path map is exact at step ends; a crossing is interpolated linearly in X within
        # its step, so each end time is off by less than one step, and less for a finer step
        e_primary = abs(res.primary_time[0, 0] - (t1 + t2))
        e_dry = abs(res.drying_time[0, 0] - (t1 + t2 + t3))
        assert e_primary < dt and e_dry < dt
        errors.append(e_primary)
    assert errors[1] < errors[0]


def test_wall_colder_than_tsub_never_dries_and_runs_to_its_duration(law, env):
    res = run_ensemble(law, env, settings(T_wall=240.0, duration=5 * HOUR))
    assert res.t_rows[-1] == pytest.approx(5 * HOUR)
    assert np.all(np.isnan(res.drying_time))
    assert np.all(res.X == 0.33)
    assert np.all(res.T <= 240.0 + 1e-9)


def test_exact_and_coarse_wall_draws_agree(law, env):
    st = settings(replicates=2, beads=200, batch=200, every=0.5 * HOUR, time_step=120.0)
    ex = run_ensemble(law, env, replace(st, force_mode="exact"))
    co = run_ensemble(law, env, replace(st, force_mode="coarse"))
    assert ex.mode == "exact" and co.mode == "coarse"
    n = min(ex.rows.shape[1], co.rows.shape[1])
    X_ex = ex.rows[:, :n, O_X_SUM].sum(0) / 400
    X_co = co.rows[:, :n, O_X_SUM].sum(0) / 400
    assert np.max(np.abs(X_ex - X_co)) < 0.003
    end_ex = np.nanmax(ex.drying_time)
    end_co = np.nanmax(co.drying_time)
    assert end_co == pytest.approx(end_ex, rel=0.02)


def test_macro_step_convergence(law, env):
    ends = []
    for dt in (240.0, 120.0, 60.0):
        res = run_ensemble(law, env, settings(replicates=2, beads=200, batch=200,
                                              every=0.5 * HOUR, time_step=dt,
                                              force_mode="exact"))
        ends.append(np.nanmean(res.drying_time))
    # the mean drying time converges as the step is refined (first-order splitting)
    assert abs(ends[1] - ends[2]) < abs(ends[0] - ends[1]) + 1e-9 or abs(ends[1] - ends[2]) < 5.0
    assert ends[2] == pytest.approx(ends[0], rel=0.01)


def test_drying_off_keeps_water_and_passes_tsub():
    law = paper_law(drying=False)
    res = run_ensemble(law, constant_environment(1e-3, 1.0),
                       settings(drying=False, duration=3 * HOUR, replicates=1, beads=4, batch=4))
    assert np.all(res.X == 0.33)
    assert np.all(res.T > T_SUB + 5.0)
    assert res.energy_closure < 1e-12


def test_bead_conduction_homogenises_temperatures_once_beads_leave_the_plateau(law, env):
    """On the plateau every bead sits at T_sub and pairs move no heat; during desorption the
    pairs pull the bead temperatures together."""
    kw = dict(duration=16 * HOUR, stop_when_dry=False, every=HOUR)
    on = run_ensemble(law, env, settings(**kw))
    off = run_ensemble(law, env, settings(pairs=False, **kw))
    assert np.all(on.X <= 0.105) and np.all(off.X <= 0.105)
    assert np.std(off.T) > 2.0 * np.std(on.T)


def test_thermal_effects_leave_the_contact_history_unchanged(law, env):
    """Common random numbers: the drawn contacts do not depend on the thermal physics."""
    st = settings(replicates=1, beads=20, batch=20, duration=1 * HOUR, every=600.0, record=True,
                  time_step=60.0)
    a = run_ensemble(law, env, st).history
    b = run_ensemble(paper_law(drying=False), env, replace(st, drying=False)).history
    c = run_ensemble(law, env, replace(st, pairs=False)).history
    for h in (b, c):
        assert np.array_equal(a.g_wall, h.g_wall)
        assert np.array_equal(a.pair_ptr, h.pair_ptr)
        assert np.array_equal(a.pair_i, h.pair_i) and np.array_equal(a.pair_g, h.pair_g)
    assert a.n_steps == 60 and a.n_beads == 20
    k = 10
    i, j, g = a.pairs(k)
    assert np.all(i < j) and np.all(g > 0)
    assert len(np.unique(np.concatenate([i, j]))) <= 20
