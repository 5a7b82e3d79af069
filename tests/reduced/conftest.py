"""Shared fixtures: the bead law of the paper scene and small stochastic environments."""
import math

import numpy as np
import pytest

from reduced.contacts import Environment, PairProcess, RenewalProcess, renewal_from_episodes
from reduced.law import make_law
from reduced.statistics_record import EpisodeStatistics

T_SUB = 246.45
T_W = 293.15
M_D = 63.5e-6
V = math.pi / 6 * 0.005**3


def paper_law(**kw):
    args = dict(T_sub=T_SUB, X_des=0.105, C_des=0.001, c_dry=1674.0, c_ice=1950.0, c_w=4180.0,
                dh_sub=2.83e6, dh_vap=2.45e6, m_d=M_D, lam_dry=0.24, lam_ice=2.4, eps_dry=0.34,
                V_bead=V, X_ini=0.33)
    args.update(kw)
    return make_law(**args)


def small_environment(a_wall=3e-5, a_pair=2e-5, Z=3.0, lifetime=1.0, seed=0) -> Environment:
    """A renewal wall (episodes ~1.5 s, phi 0.3) and pairs; radii large enough that a bead
    dries within a few hours (fast tests)."""
    rng = np.random.default_rng(seed)
    ep = rng.lognormal(np.log(1.5), 0.6, 300)
    a = a_wall * rng.uniform(0.5, 1.5, 300)
    gap = rng.lognormal(np.log(3.0), 0.9, 300)
    wall = renewal_from_episodes(EpisodeStatistics(ep, a, gap, 0.3, a_wall))
    n_slots = int(math.ceil(Z))
    pairs = PairProcess(Z, n_slots, 2.0 * a_pair * rng.uniform(0.7, 1.3, 200) * Z / n_slots,
                        lifetime)
    return Environment((wall,), pairs)


@pytest.fixture
def law():
    return paper_law()


@pytest.fixture
def env():
    return small_environment()
