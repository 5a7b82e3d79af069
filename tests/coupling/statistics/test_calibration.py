"""Episode extraction, bridging, censoring and the Hertz geometry of coupling/statistics/calibration.py."""
import math

import numpy as np
import pytest

from coupling.statistics.calibration import (contact_statistics, cylinder_effective_radius,
                                             effective_modulus, hertz_radius)
from coupling.statistics.episodes import bridge, extract_episodes, pair_lifetimes
from dem.observers import ContactSamples


def series(*chunks):
    """Build a 0/1 series from (value, length) chunks."""
    return np.concatenate([np.full(n, v, float) for v, n in chunks])


def test_bridge_closes_only_short_inner_gaps():
    f = series((0, 2), (1, 3), (0, 2), (1, 1), (0, 3), (1, 2), (0, 2)).astype(bool)
    np.testing.assert_array_equal(bridge(f, 2), series((0, 2), (1, 6), (0, 3), (1, 2), (0, 2)) > 0)
    np.testing.assert_array_equal(bridge(f, 3), series((0, 2), (1, 11), (0, 2)) > 0)
    np.testing.assert_array_equal(bridge(f, 0), f)


def test_episodes_known_answer_with_censoring():
    dt = 0.02
    # bead 0: censored run at the start, complete runs of 3 and 1 samples, censored at the end
    b0 = series((1, 2), (0, 4), (1, 3), (0, 2), (1, 1), (0, 5), (1, 3))
    b1 = series((0, 20))  # never touches
    a = np.stack([b0 * 1e-5, b1], axis=1)
    ep = extract_episodes(a, dt, nbridge=0)
    np.testing.assert_allclose(ep["episode_s"], [3 * dt, 1 * dt])
    np.testing.assert_allclose(ep["gap_s"], [4 * dt, 2 * dt, 5 * dt])
    assert ep["censored"] == 2
    np.testing.assert_array_equal(ep["episode_start"], [6, 11])


def test_bridged_episode_radius_keeps_phi_times_mean_radius():
    dt = 0.02
    rng = np.random.default_rng(0)
    T, N = 400, 30
    raw = (rng.random((T, N)) < 0.4) * rng.uniform(1e-5, 3e-5, (T, N))
    raw[0] = raw[-1] = 0.0  # no censoring: every run is complete
    touch = raw > 0
    raw_integral = raw.sum() * dt  # integral of a dt on the raw signal
    for nb in (0, 1, 5):
        ep = extract_episodes(raw, dt, nb)
        assert np.sum(ep["episode_s"] * ep["episode_a_m"]) == pytest.approx(raw_integral, rel=1e-12)
        if nb:  # bridging lengthens episodes and lowers their mean radius
            assert ep["episode_s"].sum() > touch.sum() * dt
    # a single bridged episode: a = 1,0,2 over 3 samples -> mean 1
    a = series((0, 1), (1, 1), (0, 1), (2, 1), (0, 1))[:, None]
    ep = extract_episodes(a, 1.0, 1)
    np.testing.assert_allclose(ep["episode_s"], [3.0])
    np.testing.assert_allclose(ep["episode_a_m"], [1.0])


def test_contact_statistics_raw_fraction_and_radius_from_forces():
    """phi_w and <a> of the record are those of the raw signal, a from F with the real moduli."""
    dt, T, N = 0.02, 200, 10
    R, R_drum = 2.5e-3, 60e-3
    F = np.zeros((T, N))
    F[10:20, 0] = 2e-3  # one complete episode of bead 0, constant force
    F[30:31, 0] = 2e-3  # and a one-sample episode after a 10-sample gap
    F[50:60:2, 1] = 1e-3  # flickering bead 1: on every other sample
    s = ContactSamples(dt=dt, t0=0.0, wall_F=F, cap_F=np.zeros_like(F),
                       pair_frame=np.zeros(0, np.int64), pair_i=np.zeros(0, np.int64),
                       pair_j=np.zeros(0, np.int64), pair_F=np.zeros(0))
    E, nu, Ew, nuw = 25e9, 0.4, 200e9, 0.3
    st = contact_statistics(s, R=R, R_drum=R_drum, E_bead=E, nu_bead=nu, E_wall=Ew, nu_wall=nuw,
                            caps=False, bridging_s=0.02)
    assert st.wall.contact_fraction == pytest.approx((10 + 1 + 5) / (T * N))
    Es = 1 / ((1 - nu**2) / E + (1 - nuw**2) / Ew)
    Rs = math.sqrt(R * 1 / (1 / R - 1 / R_drum))
    a2, a1 = (3 * 2e-3 * Rs / (4 * Es)) ** (1 / 3), (3 * 1e-3 * Rs / (4 * Es)) ** (1 / 3)
    assert st.wall.mean_a_m == pytest.approx((11 * a2 + 5 * a1) / 16)
    # bead 1's five contacts bridge into one episode of 9 samples with mean radius 5 a1 / 9
    order = np.argsort(st.wall.episode_s)
    np.testing.assert_allclose(st.wall.episode_s[order], [dt, 9 * dt, 10 * dt])
    np.testing.assert_allclose(st.wall.episode_a_m[order], [a2, 5 * a1 / 9, a2])
    np.testing.assert_allclose(st.wall.gap_s, [10 * dt])
    assert st.bridging_s == pytest.approx(0.02)
    assert st.wall.force_percentiles_N["mean"] == pytest.approx((11 * 2e-3 + 5 * 1e-3) / 16)


def test_hertz_geometry_closed_forms():
    R = 2.5e-3
    assert cylinder_effective_radius(R, 1e12) == pytest.approx(R)  # flat wall limit
    assert cylinder_effective_radius(R, 60e-3) == pytest.approx(R * math.sqrt(24 / 23))
    Es = effective_modulus(25e9, 0.4, 25e9, 0.4)
    assert Es == pytest.approx(25e9 / (2 * 0.84))
    # a^3 = 3 F R*/(4 E*); negative forces carry no area
    np.testing.assert_allclose(hertz_radius(np.array([1e-3, -1.0]), R, Es) ** 3,
                               [3e-3 * R / (4 * Es), 0.0])


def test_pair_lifetimes_bridging_and_censoring():
    # pair (0,1): frames 2-4 and 6 -> one lifetime of 5 frames with bridging 1, two without;
    # pair (2,3): frames 0-3, censored; pair (1,2) given as (2,1): frames 5-5
    frame = np.array([2, 3, 4, 6, 0, 1, 2, 3, 5])
    i = np.array([0, 0, 0, 1, 2, 2, 2, 2, 2])
    j = np.array([1, 1, 1, 0, 3, 3, 3, 3, 1])
    life, start, cens = pair_lifetimes(frame, i, j, 4, 10, 0.1, nbridge=1)
    assert sorted(np.round(life, 12)) == [0.1, 0.5] and cens == 1
    life, start, cens = pair_lifetimes(frame, i, j, 4, 10, 0.1, nbridge=0)
    assert sorted(np.round(life, 12)) == [0.1, 0.1, 0.3] and cens == 1


def test_sampling_error_of_fraction_matches_binomial_for_independent_samples():
    """Batch means of an uncorrelated signal give the binomial standard error."""
    rng = np.random.default_rng(1)
    T, N, p = 4000, 50, 0.26
    F = (rng.random((T, N)) < p) * 1e-3
    s = ContactSamples(dt=0.02, t0=0.0, wall_F=F, cap_F=np.zeros_like(F),
                       pair_frame=np.zeros(0, np.int64), pair_i=np.zeros(0, np.int64),
                       pair_j=np.zeros(0, np.int64), pair_F=np.zeros(0))
    ses = [contact_statistics(s, R=2.5e-3, R_drum=0.06, E_bead=25e9, nu_bead=0.4, E_wall=2e11,
                              nu_wall=0.3, caps=False, n_batches=nb).sampling_errors[
                                  "wall.contact_fraction"] for nb in (8, 16, 32)]
    expected = math.sqrt(p * (1 - p) / (T * N))
    # the batch-means SE from B batches has relative spread ~ 1/sqrt(2(B-1))
    assert np.mean(ses) == pytest.approx(expected, rel=0.35)


def test_steady_state_start_finds_the_end_of_a_transient():
    from coupling.statistics.calibration import steady_state_start
    rng = np.random.default_rng(4)
    t = np.arange(3000) * 0.02
    # relaxation with time constant 2 s towards 0.26, plus noise of sd 0.02
    frac = 0.26 - 0.2 * np.exp(-t / 2.0) + rng.normal(0, 0.02, t.size)
    coord = 2.95 + 1.0 * np.exp(-t / 1.0) + rng.normal(0, 0.2, t.size)
    start = steady_state_start(np.stack([frac, coord], 1), block=50)
    assert start is not None
    # the transient is below the noise's block error (0.02/sqrt(50) ~ 0.003) after ~ 2 ln(0.2/0.006) = 7 s
    assert 4.0 <= t[start] <= 12.0
    # a steady series is steady from its first block (false alarms: ~5 % start one block
    # later); a drifting one not before its last blocks, where too few remain to judge it
    starts = [steady_state_start(np.random.default_rng(s).normal(0.26, 0.02, (1000, 2)), block=50)
              for s in range(40)]
    assert np.mean(np.array(starts) == 0) >= 0.85 and max(starts) <= 150
    for s in range(10):
        drift = np.linspace(0, 1, 1000) + np.random.default_rng(s).normal(0, 0.01, 1000)
        start = steady_state_start(drift, block=50)
        assert start is None or start >= 750


def test_flow_statistics_known_answers():
    from coupling.dem_run.flow_statistics import flow_statistics
    T, N = 100, 10
    F = np.zeros((T, N))
    F[:, :3] = 2e-3  # three beads on the wall throughout (censored episodes)
    F[10:15, 5] = 1e-3  # one complete 5-sample episode
    frames = np.repeat(np.arange(T), 4)  # four pairs in contact in every frame
    s = ContactSamples(dt=0.02, t0=20.0, wall_F=F, cap_F=np.zeros_like(F),
                       pair_frame=frames, pair_i=np.tile([0, 1, 2, 3], T),
                       pair_j=np.tile([1, 2, 3, 4], T), pair_F=np.full(4 * T, 3e-3))
    flow = {"repose_deg": np.r_[np.full(60, 24.0), np.full(40, 30.0)],
            "mean_speed_m_per_s": np.full(T, 0.027), "wall_angles": np.array([-10.0, 70.0]),
            "high_on_wall": np.full(T, 2.0)}
    st = flow_statistics(s, flow)
    assert st["coordination_number"] == pytest.approx(2 * 4 / N)
    assert st["wall_contact_fraction"] == pytest.approx((3 * T + 5) / (T * N))
    assert st["angle_of_repose_deg"] == 24.0  # the median over frames
    assert st["wall_episodes_s"]["raw"]["n"] == 1
    assert st["wall_episodes_s"]["raw"]["mean"] == pytest.approx(0.1)
    assert st["wall_episodes_censored"]["raw"] == 3
    assert st["wall_force_N"]["mean"] == pytest.approx((3 * T * 2e-3 + 5e-3) / (3 * T + 5))
    assert st["pair_force_N"]["p50"] == pytest.approx(3e-3)
    assert st["wall_contact_angle_deg"]["share_above_60"] == 0.5
    assert st["beads_high_on_rising_wall"]["mean"] == 2.0
    assert st["sampling_errors"]["coordination_number"] == 0.0  # constant in every batch


def test_a_bed_beyond_the_network_cap_keeps_the_last_frames_and_every_other_statistic(
        monkeypatch):
    """MAX_NETWORK_BEAD_FRAMES: the network of the window's last frames, exactly the network of
    those frames alone; the episodes and lifetimes of the whole window, as without the cap."""
    from coupling.statistics import calibration

    rng = np.random.default_rng(8)
    dt, T, N = 0.02, 300, 12
    F = np.where(rng.random((T, N)) < 0.3, rng.uniform(1e-4, 3e-3, (T, N)), 0.0)
    frame = np.repeat(np.arange(T), 4)
    i = rng.integers(0, N - 1, frame.size)
    j = i + 1 + rng.integers(0, N - 1 - i)
    key = np.unique(np.array([frame, i, j]).T, axis=0)
    s = ContactSamples(dt=dt, t0=0.0, wall_F=F, cap_F=np.zeros_like(F),
                       pair_frame=key[:, 0], pair_i=key[:, 1], pair_j=key[:, 2],
                       pair_F=rng.uniform(1e-4, 3e-3, key.shape[0]))
    kw = dict(R=2.5e-3, R_drum=60e-3, E_bead=25e9, nu_bead=0.4, E_wall=200e9, nu_wall=0.3,
              caps=False)
    whole = contact_statistics(s, **kw)
    monkeypatch.setattr(calibration, "MAX_NETWORK_BEAD_FRAMES", 100 * N)
    capped = contact_statistics(s, **kw)
    assert whole.network.n_frames == T and capped.network.n_frames == 100
    assert capped.provenance["network_frames"]["kept"] == 100
    assert "network_frames" not in whole.provenance
    for a, b in ((whole.wall.episode_s, capped.wall.episode_s),
                 (whole.pairs.lifetime_s, capped.pairs.lifetime_s)):
        np.testing.assert_array_equal(a, b)
    last = s.frames(T - 100, T)
    alone = contact_statistics(last, **kw).network
    for rec in ("wall", "pairs"):
        for k in ("f0", "f1", "g"):
            np.testing.assert_array_equal(getattr(getattr(capped.network, rec), k),
                                          getattr(getattr(alone, rec), k))
