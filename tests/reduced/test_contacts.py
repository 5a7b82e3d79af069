"""The contact environment built from ContactStatistics: the DEM's exposure rate phi <2a> is
kept exactly, its long-lag exposure variance rate is matched, and the compiled renewal walk
reproduces both (Monte Carlo against the renewal-reward formulas)."""
import dataclasses

import numpy as np
import pytest

from reduced.contacts import renewal_from_episodes
from reduced.kernel import wall_exposure_coarse, wall_exposure_exact
from reduced.rng import spawn_states
from reduced.statistics_record import EpisodeStatistics


def episodes(seed=0, bridged=True):
    rng = np.random.default_rng(seed)
    tau = rng.lognormal(np.log(0.4), 1.0, 400)
    # bridged episodes hold flicker gaps: their time-mean radius is below the raw on-contact one
    a = 5e-6 * rng.uniform(0.6, 1.0, 400) * (0.8 if bridged else 1.0)
    gap = rng.lognormal(np.log(0.3), 1.2, 400)
    return EpisodeStatistics(tau, a, gap, contact_fraction=0.36, mean_a_m=5e-6)


def test_exposure_rate_is_the_dem_phi_times_mean_radius():
    for bridged in (True, False):
        w = renewal_from_episodes(episodes(bridged=bridged))
        assert w.rate_g == pytest.approx(2.0 * 0.36 * 5e-6, rel=1e-12)
        assert w.shrink == 1.0


def test_variance_rate_is_matched_when_the_dem_bed_is_more_regular():
    ep = episodes()
    free = renewal_from_episodes(ep)
    target = 0.3 * free.var_g / 4.0  # of int a dt
    w = renewal_from_episodes(dataclasses.replace(ep, exposure_variance_rate=target,
                                                  exposure_lag_s=10.0))
    assert 0.0 < w.shrink < 1.0
    assert w.var_g == pytest.approx(4.0 * target, rel=1e-6)
    assert w.rate_g == pytest.approx(free.rate_g, rel=1e-12)
    assert np.all(w.episode_s > 0) and np.all(w.gap_s > 0)
    # a DEM more variable than independent cycles leaves the samples as they are
    loose = renewal_from_episodes(dataclasses.replace(ep, exposure_variance_rate=free.var_g))
    assert loose.shrink == 1.0


def test_compiled_walk_reproduces_rate_and_variance():
    w = renewal_from_episodes(dataclasses.replace(episodes(), exposure_variance_rate=2e-12))
    n_beads, span = 4000, 200.0 * w.cycle_s
    rng = spawn_states(3, 1)[0]
    phase = np.zeros((1, n_beads), dtype=np.int8)
    remain = np.random.default_rng(1).uniform(0, 1, (1, n_beads)) * w.gap_s.mean()
    gcur = np.zeros((1, n_beads))
    ptr_e = np.array([0, w.episode_s.size])
    ptr_g = np.array([0, w.gap_s.size])
    # burn in one span, then measure one
    for _ in range(2):
        G = np.array([wall_exposure_exact(rng, 0, i, span, phase, remain, gcur, w.episode_s,
                                          w.episode_g, ptr_e, w.gap_s, ptr_g)
                      for i in range(n_beads)])
    assert G.mean() / span == pytest.approx(w.rate_g, rel=0.02)
    assert G.var() / span == pytest.approx(w.var_g, rel=0.1)
    coarse = np.array([wall_exposure_coarse(rng, 0, span, np.array([w.rate_g]),
                                            np.array([w.var_g])) for _ in range(n_beads)])
    assert coarse.mean() / span == pytest.approx(w.rate_g, rel=0.02)
    assert coarse.var() / span == pytest.approx(w.var_g, rel=0.1)
