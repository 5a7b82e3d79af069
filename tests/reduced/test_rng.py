"""The kernels' random streams (`reduced.rng`): xoshiro256** bit for bit against an independent
pure-Python transcription of Blackman & Vigna's reference code, the streams' spawning, and the
distributions drawn from it (fixed seeds: the Kolmogorov-Smirnov and moment checks are
deterministic, their bounds are 5 standard errors or p > 1e-3)."""
import math

import numpy as np
import pytest
from scipy import stats

from reduced.rng import gamma, next_u64, normal, randint, spawn_states, uniform

MASK = (1 << 64) - 1


def reference_xoshiro(s):
    """xoshiro256** 1.0 (prng.di.unimi.it/xoshiro256starstar.c) on Python integers."""
    s = [int(v) for v in s]

    def rotl(x, k):
        return ((x << k) | (x >> (64 - k))) & MASK

    while True:
        result = (rotl((s[1] * 5) & MASK, 7) * 9) & MASK
        t = (s[1] << 17) & MASK
        s[2] ^= s[0]
        s[3] ^= s[1]
        s[1] ^= s[2]
        s[0] ^= s[3]
        s[2] ^= t
        s[3] = rotl(s[3], 45)
        yield result


def test_next_u64_is_xoshiro256_starstar():
    s = spawn_states(12345, 1)[0].copy()
    ref = reference_xoshiro(s.copy())  # the generator reads its state at the first draw
    got = [int(next_u64(s)) for _ in range(1000)]
    assert got == [next(ref) for _ in range(1000)]


def test_spawned_streams_are_reproducible_distinct_and_keyed():
    a, b = spawn_states(7, 4), spawn_states(7, 4)
    np.testing.assert_array_equal(a, b)
    assert len({tuple(r) for r in a}) == 4 and a.dtype == np.uint64 and a.shape == (4, 4)
    assert not np.array_equal(spawn_states(7, 4, key=1), a)
    assert not np.array_equal(spawn_states(8, 4), a)
    # the first streams do not depend on how many are spawned
    np.testing.assert_array_equal(spawn_states(7, 2), a[:2])


def draws(fn, n, *args, seed=3):
    s = spawn_states(seed, 1)[0].copy()
    return np.array([fn(s, *args) for _ in range(n)])


def test_uniform_is_on_the_open_unit_interval_and_uniform():
    u = draws(uniform, 20000)
    assert u.min() > 0.0 and u.max() < 1.0
    assert stats.kstest(u, "uniform").pvalue > 1e-3


def test_randint_covers_its_range_evenly():
    k = draws(randint, 30000, 6)
    assert k.min() == 0 and k.max() == 5
    counts = np.bincount(k, minlength=6)
    assert stats.chisquare(counts).pvalue > 1e-3


def test_normal_is_standard_normal():
    x = draws(normal, 20000)
    assert abs(x.mean()) < 5 / math.sqrt(x.size)
    assert stats.kstest(x, "norm").pvalue > 1e-3


@pytest.mark.parametrize("shape, scale", [(0.3, 2.0), (1.0, 1.0), (2.0, 0.5), (9.0, 1e-3)])
def test_gamma_has_its_distribution(shape, scale):
    g = draws(gamma, 20000, shape, scale)
    assert g.min() > 0.0
    se = math.sqrt(shape) * scale / math.sqrt(g.size)
    assert abs(g.mean() - shape * scale) < 5 * se
    assert stats.kstest(g, "gamma", args=(shape, 0.0, scale)).pvalue > 1e-3


def test_gamma_of_no_shape_is_zero():
    assert draws(gamma, 3, 0.0, 1.0).tolist() == [0.0, 0.0, 0.0]
