"""A counter-free, per-stream random generator for numba kernels (xoshiro256**).

numba's own `np.random` keeps one hidden state per thread, so results under `prange` would depend
on the thread schedule. Each replicate here owns an explicit 4-word state spawned from the scene
seed by numpy's SeedSequence, so the same seed gives the same outputs at any thread count, and
the draws of one replicate never depend on its thermal state (common random numbers).
"""
from __future__ import annotations

import math

import numpy as np
from numba import njit, uint64


def spawn_states(seed: int, n: int, key: int = 0) -> np.ndarray:
    """(n, 4) uint64 xoshiro states for n independent streams from `seed` (and a purpose key)."""
    children = np.random.SeedSequence([seed, key]).spawn(n)
    out = np.empty((n, 4), dtype=np.uint64)
    for k, c in enumerate(children):
        s = c.generate_state(4, dtype=np.uint64)
        if not s.any():
            s[0] = 1
        out[k] = s
    return out


@njit(cache=True, inline="always")
def _rotl(x, k):
    return (x << uint64(k)) | (x >> uint64(64 - k))


@njit(cache=True)
def next_u64(s):
    """Advance state `s` (4 uint64, in place) and return 64 random bits."""
    result = _rotl(s[1] * uint64(5), 7) * uint64(9)
    t = s[1] << uint64(17)
    s[2] ^= s[0]
    s[3] ^= s[1]
    s[1] ^= s[2]
    s[0] ^= s[3]
    s[2] ^= t
    s[3] = _rotl(s[3], 45)
    return result


@njit(cache=True)
def uniform(s):
    """Uniform on (0, 1): 53 random bits, never exactly 0."""
    return ((next_u64(s) >> uint64(11)) + 0.5) * (1.0 / 9007199254740992.0)


@njit(cache=True)
def randint(s, n):
    """Uniform integer in [0, n)."""
    return int(uniform(s) * n) % n


@njit(cache=True)
def normal(s):
    """Standard normal (Box-Muller; one of the pair is discarded to keep the state simple)."""
    u1 = uniform(s)
    u2 = uniform(s)
    return math.sqrt(-2.0 * math.log(u1)) * math.cos(2.0 * math.pi * u2)


@njit(cache=True)
def gamma(s, shape, scale):
    """Gamma(shape, scale) by Marsaglia & Tsang (2000); shape < 1 by the u^(1/shape) boost."""
    if shape <= 0.0:
        return 0.0
    boost = 1.0
    if shape < 1.0:
        boost = uniform(s) ** (1.0 / shape)
        shape += 1.0
    d = shape - 1.0 / 3.0
    c = 1.0 / math.sqrt(9.0 * d)
    while True:
        x = normal(s)
        v = 1.0 + c * x
        if v <= 0.0:
            continue
        v = v * v * v
        u = uniform(s)
        if u < 1.0 - 0.0331 * x * x * x * x:
            return d * v * scale * boost
        if math.log(u) < 0.5 * x * x + d * (1.0 - v + math.log(v)):
            return d * v * scale * boost
