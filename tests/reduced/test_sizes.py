"""A polydisperse batch in the reduced model (reduced.contacts.BeadSizes, the kernels' `sized`
variants): the energy ledger, the exact mass scaling of the path map, each class's walls."""
import dataclasses

import numpy as np
import pytest

from reduced.contacts import BeadSizes, empty_renewal
from reduced.ensemble import EnsembleSettings, run_ensemble, thermal_time_constant
from tests.reduced.conftest import T_W, paper_law, small_environment

M = 40


def _settings(**kw):
    args = dict(replicates=2, beads=M, batch=M, duration=4e5, every=2000.0, limit=0.07,
                T_wall=T_W, lam_wall=16.0, T0=233.15, X0=0.33, seed=5, min_rows=0)
    args.update(kw)
    return EnsembleSettings(**args)


def _sized(mass, walls_of_class, cls):
    env = small_environment()
    return dataclasses.replace(env, sizes=BeadSizes(np.asarray(mass, float),
                                                    np.asarray(cls, np.int64),
                                                    tuple((w,) for w in walls_of_class)))


def test_energy_closes_and_heavier_beads_dry_later():
    """Two classes on one wall: beads of twice the dry mass take twice as long with the wall
    alone (each piece of the path map depends on K / m only; pairs made negligible), and the
    ledger closes with each bead's own mass."""
    env0 = small_environment(a_pair=1e-12)
    cls = np.arange(M) % 2
    mass = np.where(cls == 1, 2.0, 1.0)
    env = dataclasses.replace(_sized(mass, [env0.walls[0], env0.walls[0]], cls),
                              pairs=env0.pairs)
    res = run_ensemble(paper_law(), env, _settings(force_mode="coarse"))
    assert res.energy_closure < 1e-10
    t = res.drying_time
    assert np.isfinite(t).all()
    ratio = t[:, cls == 1].mean() / t[:, cls == 0].mean()
    assert ratio == pytest.approx(2.0, rel=0.03)
    # with real pairs the heat they carry cancels: the ledger still closes
    res = run_ensemble(paper_law(), _sized(mass, [env0.walls[0]] * 2, cls),
                       _settings(force_mode="coarse"))
    assert res.energy_closure < 1e-10


def test_a_class_off_the_wall_gets_no_wall_heat():
    env0 = small_environment(a_pair=1e-12)  # pairs negligible (the same compiled variant)
    cls = (np.arange(M) >= M // 2).astype(np.int64)
    env = dataclasses.replace(_sized(np.ones(M), [env0.walls[0], empty_renewal()], cls),
                              pairs=env0.pairs)
    res = run_ensemble(paper_law(), env, _settings(duration=2e4, force_mode="coarse"))
    assert (res.wall_heat[:, cls == 1] == 0.0).all()
    assert (res.wall_heat[:, cls == 0] > 0.0).all()
    assert (res.X[:, cls == 1] == pytest.approx(0.33))


def test_unit_masses_one_class_match_one_size_in_the_mean():
    """Every bead of mass 1 in one class of the bed's own wall: the batch dries as the one-size
    batch does (other random draws: within the replicates' scatter)."""
    env0 = small_environment()
    env = _sized(np.ones(M), [env0.walls[0]], np.zeros(M))
    st = _settings(replicates=4, force_mode="coarse")
    one = run_ensemble(paper_law(), env0, st).drying_time.max(axis=1).mean()
    sized = run_ensemble(paper_law(), env, st).drying_time.max(axis=1).mean()
    assert sized == pytest.approx(one, rel=0.03)


def test_time_constant_is_the_lightest_beads():
    env0 = small_environment()
    cls = np.arange(M) % 2
    env = _sized(np.where(cls == 1, 0.25, 1.0), [env0.walls[0], env0.walls[0]], cls)
    law = paper_law()
    assert thermal_time_constant(law, env, 1.0) == pytest.approx(
        0.25 * thermal_time_constant(law, env0, 1.0), rel=1e-12)


def test_replayed_roles_stay_in_their_class():
    """A polydisperse replay: every bead plays recorded beads of its own size class only, at
    the start and after every wrap, and each role is played once per block."""
    from reduced.kernel_replay import assign_roles_by_class, class_members, initial_roles
    from reduced.rng import spawn_states

    cls = np.array([0, 1, 1, 0, 2, 1, 0, 2, 1, 1], np.int64)
    n_rec, M, R = cls.size, 25, 3  # two full blocks and a partial one
    ptr, members = class_members(cls, 3)
    rng = spawn_states(4, R)
    frame, role, actor = initial_roles(n_rec, 50, R, M, rng, (ptr, members))
    own = cls[np.arange(M) % n_rec]
    scratch = np.empty(n_rec, np.int64)
    for wrap in range(4):
        assert (cls[role] == own).all()
        for r in range(R):
            for k in range(frame.shape[1]):
                played = actor[r, k][actor[r, k] >= 0]
                assert np.unique(played).size == played.size
                assert (role[r, played] == np.flatnonzero(actor[r, k] >= 0)).all()
        for r in range(R):
            for k in range(frame.shape[1]):
                assign_roles_by_class(rng[r], r, k, n_rec, M, role, actor, scratch, ptr,
                                      members)
