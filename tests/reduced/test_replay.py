"""The recorded contact network and its replay: exposure kept exactly, closed forms, ledger,
invariants, role shuffling, blocks, file round trip."""
import math
from dataclasses import replace

import numpy as np
import pytest

from reduced import bead
from reduced import law as L
from reduced.contacts import Environment
from reduced.ensemble import EnsembleSettings, run_ensemble
from reduced.network import (ContactNetwork, PairRuns, WallRuns, check_network, network_from_radii,
                             network_from_text, network_to_text)

from .conftest import M_D, T_SUB, T_W, V, paper_law, small_environment

HOUR = 3600.0


def random_radii(n_frames=400, n_beads=30, seed=3):
    """Sampled radii with flicker: wall contacts of runs of random length, random pairs."""
    rng = np.random.default_rng(seed)
    a_wall = np.where(rng.random((n_frames, n_beads)) < 0.3,
                      rng.uniform(2e-6, 8e-6, (n_frames, n_beads)), 0.0)
    a_cap = np.where(rng.random((n_frames, n_beads)) < 0.05, 3e-6, 0.0)
    frame, i, j, a = [], [], [], []
    for f in range(n_frames):
        for _ in range(20):
            p, q = rng.choice(n_beads, 2, replace=False)
            if (f // 7 + p + q) % 3 == 0:  # pairs persisting over several frames
                frame.append(f), i.append(min(p, q)), j.append(max(p, q))
                a.append(rng.uniform(1e-6, 5e-6))
    # unique (frame, pair)
    key = np.unique(np.array([frame, i, j]).T, axis=0, return_index=True)[1]
    frame, i, j, a = (np.asarray(x)[key] for x in (frame, i, j, a))
    return a_wall, a_cap, frame.astype(np.int64), i.astype(np.int64), j.astype(np.int64), a


def test_runs_keep_every_bead_s_exposure_and_every_pair_s_frames():
    a_wall, a_cap, frame, i, j, a = random_radii()
    net = network_from_radii(a_wall, a_cap, frame, i, j, a, 0.02)
    check_network(net)
    g = net.wall_frames(caps=False)
    # per frame and bead: runs hold the run's mean, so the exposure per bead is exact
    assert np.allclose(g.sum(axis=0), 2.0 * a_wall.sum(axis=0), rtol=1e-6)
    assert np.array_equal(g > 0, a_wall > 0)
    both = net.wall_frames(caps=True)
    assert np.allclose(both.sum(axis=0), 2.0 * (a_wall + a_cap).sum(axis=0), rtol=1e-6)
    ptr, pi, pj, pg = net.pair_frames()
    assert ptr[-1] == frame.size
    got = {(f, x, y) for f in range(net.n_frames) for x, y in
           zip(pi[ptr[f]:ptr[f + 1]], pj[ptr[f]:ptr[f + 1]])}
    assert got == set(zip(frame.tolist(), i.tolist(), j.tolist()))
    assert pg.sum() == pytest.approx(2.0 * a.sum(), rel=1e-6)


def test_bridging_merges_flicker_and_keeps_every_integral():
    a_wall, a_cap, frame, i, j, a = random_radii()
    raw = network_from_radii(a_wall, a_cap, frame, i, j, a, 0.02)
    net = network_from_radii(a_wall, a_cap, frame, i, j, a, 0.02, nbridge=5)
    check_network(net)
    assert net.wall.bead.size < 0.5 * raw.wall.bead.size
    assert net.pairs.i.size < raw.pairs.i.size
    g = net.wall_frames(caps=False)
    assert np.allclose(g.sum(axis=0), 2.0 * a_wall.sum(axis=0), rtol=1e-6)
    # per pair: the integral of 2a over the window is kept
    raw_sum = {}
    for f_, x, y, aa in zip(frame, i, j, a):
        raw_sum[(x, y)] = raw_sum.get((x, y), 0.0) + 2.0 * aa
    got = {}
    for x, y, f0, f1, gg in zip(net.pairs.i, net.pairs.j, net.pairs.f0, net.pairs.f1, net.pairs.g):
        got[(x, y)] = got.get((x, y), 0.0) + float(gg) * (f1 - f0)
    assert got.keys() == raw_sum.keys()
    assert all(got[k] == pytest.approx(raw_sum[k], rel=1e-6) for k in got)
    # runs of one pair never overlap
    r = net.pairs
    order = np.lexsort((r.f0, r.j, r.i))
    same = (np.diff(r.i[order]) == 0) & (np.diff(r.j[order]) == 0)
    assert np.all(r.f0[order][1:][same] >= r.f1[order][:-1][same])


def test_text_round_trip_is_exact_and_malformed_networks_are_refused():
    net = network_from_radii(*random_radii(), 0.02)
    back = network_from_text(network_to_text(net))
    for rec, k in (("wall", "bead"), ("wall", "f0"), ("wall", "f1"), ("wall", "g"),
                   ("pairs", "i"), ("pairs", "j"), ("pairs", "g")):
        assert np.array_equal(getattr(getattr(net, rec), k), getattr(getattr(back, rec), k))
    assert (back.frame_dt, back.n_frames, back.n_beads) == (0.02, 400, 30)
    bad = replace(net, pairs=replace(net.pairs, j=net.pairs.j + 30))
    with pytest.raises(ValueError, match="pair bead index"):
        check_network(bad)
    text = network_to_text(net)
    text["arrays"] = text["arrays"][:40]
    with pytest.raises(ValueError, match="cannot decode"):
        network_from_text(text)


def constant_network(n_beads, n_frames, g_wall, pairs=()):
    """Every bead on the wall in every frame with geometry g_wall (or the given per-bead array);
    `pairs` a list of (i, j, g) present in every frame."""
    g_wall = np.broadcast_to(np.asarray(g_wall, float), (n_beads,))
    keep = g_wall > 0
    b = np.flatnonzero(keep).astype(np.int32)
    z = np.zeros(0, np.int32)
    pi = np.array([p[0] for p in pairs], np.int32)
    pj = np.array([p[1] for p in pairs], np.int32)
    pg = np.array([p[2] for p in pairs], np.float32)
    full0 = lambda n: np.zeros(n, np.int32)  # noqa: E731
    full1 = lambda n: np.full(n, n_frames, np.int32)  # noqa: E731
    return ContactNetwork(0.02, n_frames, n_beads,
                          WallRuns(b, full0(b.size), full1(b.size),
                                   g_wall[keep].astype(np.float32)),
                          WallRuns(z, z, z, np.zeros(0, np.float32)),
                          PairRuns(pi, pj, full0(pi.size), full1(pi.size), pg))


def settings(**kw):
    base = dict(replicates=2, beads=20, batch=20, duration=2000.0, every=20.0, limit=0.07,
                T_wall=T_W, lam_wall=16.0, T0=233.15, X0=0.33, seed=5, force_mode="replay")
    base.update(kw)
    return EnsembleSettings(**base)


def replay_env(net):
    base = small_environment()
    return Environment(base.walls, base.pairs, network=net)


def test_constant_contact_matches_one_exact_exchange_over_the_whole_run(law):
    """Composition of exact path maps is exact: N frames of one constant contact equal a single
    exchange over N dt (sensible stage: the conductivity stays the same)."""
    g = float(np.float32(6e-6))  # the network stores float32
    net = constant_network(20, 50, g)
    st = settings(drying=False, duration=37.0, every=1.0, stop_when_dry=False)
    res = run_ensemble(law, replay_env(net), st)
    assert res.mode == "replay"
    K = bead.harmonic_mean(bead.conductivity(law, 0.33), 16.0) * bead.size_factor(law, 0.33) * g
    T1, X1, _ = bead.exchange_fixed_sensible(law, 233.15, 0.33, K, T_W, res.n_steps * res.dt)
    assert res.n_steps * res.dt == pytest.approx(37.0)
    assert np.allclose(res.T, T1, rtol=0, atol=1e-9)
    assert np.all(res.X == 0.33)


def test_constant_contact_dries_as_one_exact_exchange_per_frame(law):
    """One bead always on the wall: the kernel's drying time is that of the bead law's exact
    exchange applied frame by frame (conductivity and contact size following X), interpolated."""
    g = float(np.float32(1e-3))  # a large contact: dry within ~2000 s (1e5 frames)
    net = constant_network(1, 10, g)
    st = settings(beads=1, batch=1, replicates=1, duration=4000.0, every=0.2, drying=True)
    res = run_ensemble(law, replay_env(net), st)
    # the conductivity and size follow the water content: integrate the wall alone, one exact
    # exchange per frame, outside the kernel
    T, X, t = 233.15, 0.33, 0.0
    while X > 0.07:
        K = bead.harmonic_mean(bead.conductivity(law, X), 16.0) * bead.size_factor(law, X) * g
        x0 = X
        T, X, _ = bead.exchange_fixed(law, T, X, K, T_W, 0.02)
        t += 0.02
    t_cross = t - 0.02 + 0.02 * (x0 - 0.07) / (x0 - X)
    assert res.drying_time[0, 0] == pytest.approx(t_cross, rel=1e-12)


def test_pairs_conserve_heat_and_equalise_beads_off_the_wall(law):
    """Bead 0 on the wall, beads 0-1-2 a chain: the ledger closes, heat reaches bead 2 only
    through bead 1, and temperatures stay between the initial one and the wall's."""
    g = np.zeros(3)
    g[0] = 6e-6
    net = constant_network(3, 100, g, pairs=[(0, 1, 5e-6), (1, 2, 5e-6)])
    st = settings(beads=3, batch=3, replicates=1, drying=False, duration=300.0, every=1.0,
                  stop_when_dry=False)
    res = run_ensemble(law, replay_env(net), st)
    assert res.energy_closure < 1e-12
    T = res.T[0, np.argsort(res.T[0])[::-1]]
    assert T[0] > T[1] > T[2] > 233.15 and T[0] < T_W  # bead on the wall warmest, chain order


def random_net(n_beads=30, n_frames=400, seed=3):
    a_wall, a_cap, frame, i, j, a = random_radii(n_frames, n_beads, seed)
    return network_from_radii(a_wall * 3, a_cap, frame, i, j, a * 3, 0.02)


@pytest.mark.parametrize("beads", [30, 75, 7])  # whole blocks, a partial block, fewer than one
def test_ledger_invariants_and_determinism_with_blocks(law, beads):
    net = random_net()
    st = settings(beads=beads, batch=beads, duration=200.0, every=2.0, stop_when_dry=False)
    env = replay_env(net)
    res = run_ensemble(law, env, st)
    assert res.mode == "replay"
    assert res.energy_closure < 1e-10
    assert np.all(res.T >= 233.15 - 1e-9) and np.all(res.T <= T_W + 1e-9)
    assert np.all(res.X <= 0.33) and np.all(res.X >= 0.105 - 0.001 * (T_W - T_SUB) - 1e-12)
    assert np.all(np.diff(res.rows[:, :, 7], axis=1) <= 1e-15)  # X_max never rises
    again = run_ensemble(law, env, st)
    assert np.array_equal(res.T, again.T) and np.array_equal(res.X, again.X)
    other = run_ensemble(law, env, replace(st, seed=6))
    assert not np.array_equal(res.T, other.T)


def test_a_block_plays_every_role_of_every_frame_once_per_window(law):
    """Over one window each block visits every frame once, and in each frame every role is
    played by one bead, so the block's summed exposure is the window's, whatever the offsets
    and the reshuffle at the wrap. Wall only, sensible stage: ln((T_w - T)/(T_w - T0)) is
    -K/(m c) times the bead's exposure, exactly."""
    net = random_net()
    st = settings(beads=60, batch=60, replicates=3, drying=False, pairs=False,
                  duration=net.window_s, every=0.4, stop_when_dry=False)
    res = run_ensemble(law, replay_env(net), st)
    assert res.n_steps == net.n_frames
    K_per_g = bead.harmonic_mean(bead.conductivity(law, 0.33), 16.0) * bead.size_factor(law, 0.33)
    c = law[L.C_DRY] + 0.33 * law[L.C_ICE]
    exposure = -np.log((T_W - res.T) / (T_W - 233.15)) * M_D * c / K_per_g  # (R, M) [m s]
    window = net.wall_frames(False).sum() * net.frame_dt
    for r in range(3):
        for block in (exposure[r, :30], exposure[r, 30:]):
            assert block.sum() == pytest.approx(window, rel=1e-8)
    # each bead plays at most two roles over a window: its exposure keeps most of the recorded
    # beads' spread (an averaged environment would leave ~none)
    recorded = net.wall_frames(False).sum(axis=0) * net.frame_dt
    assert exposure.std() > 0.5 * recorded.std()


def test_replay_is_chosen_only_for_steps_shorter_than_a_wall_cycle(law):
    """Scaled (thermal step below a few wall cycles): replay; unscaled: the renewal process,
    also when a short output interval caps the step (a bead still makes ~1e5 passes)."""
    net = random_net()
    env = replay_env(net)
    scaled = paper_law(m_d=M_D * 1e-4, V_bead=V * 1e-4)  # heat capacity / 1e4, as S = 1e4
    slow = run_ensemble(scaled, env, settings(force_mode=None, duration=200.0, every=2.0,
                                              beads=60, batch=30))
    assert slow.mode == "replay"
    capped = run_ensemble(law, env, settings(force_mode=None, duration=200.0, every=2.0,
                                             beads=60, batch=30))
    assert capped.mode == "exact"  # unscaled: the output interval caps the step, no replay
    fast = run_ensemble(law, env, settings(force_mode=None, duration=30 * HOUR,
                                           every=0.25 * HOUR, time_step=600.0))
    assert fast.mode == "coarse"
    other_bed = run_ensemble(scaled, env, settings(force_mode=None, duration=200.0, every=2.0,
                                                   beads=20, batch=20))  # the network has 30
    assert other_bed.mode == "exact" and "renewal process was walked" in other_bed.notes[0]
    rec = run_ensemble(law, env, settings(force_mode=None, duration=200.0, every=2.0,
                                          replicates=1, record=True))
    assert rec.mode == "exact" and rec.history is not None  # the reference takes the renewal
    assert math.isfinite(rec.energy_closure)
