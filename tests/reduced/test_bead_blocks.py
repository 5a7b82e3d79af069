"""The per-pair reductions taken a block of beads at a time are those of all samples at once,
bit for bit (reduced.bead_blocks): the blocks cut the pair keys in order."""
import numpy as np
import pytest

import reduced.bead_blocks as bead_blocks
from coupling.statistics.episodes import pair_lifetimes
from reduced.bead_blocks import block_edges
from reduced.network import near_runs, pair_runs


def random_pair_samples(rng, n_beads=40, n_frames=300, n=6000):
    """Sampled contacts of random pairs (i < j, one sample per pair and frame, with gaps so
    that bridging and several runs per pair occur), int32/float32 as a sampler keeps them."""
    i = rng.integers(0, n_beads - 1, n)
    j = i + 1 + rng.integers(0, 5, n) % (n_beads - 1 - i)
    f = rng.integers(0, n_frames, n)
    key = np.unique(np.stack([i, j, f]), axis=1)  # one sample per pair and frame
    i, j, f = key
    order = rng.permutation(i.size)  # a sampler's order is by frame, not by pair
    return (f[order].astype(np.int32), i[order].astype(np.int32), j[order].astype(np.int32),
            rng.uniform(1e-5, 1e-4, i.size).astype(np.float32))


def same(a, b):
    assert len(a) == len(b)
    for x, y in zip(a, b):
        if isinstance(x, np.ndarray):
            assert x.dtype == y.dtype and x.shape == y.shape
            assert np.array_equal(x, y)
        else:
            assert x == y


@pytest.mark.parametrize("nbridge", [0, 3])
def test_blocked_runs_and_lifetimes_are_the_unblocked_ones(monkeypatch, nbridge):
    rng = np.random.default_rng(7)
    f, i, j, a = random_pair_samples(rng)
    whole = (pair_runs(f, i, j, a, 40, nbridge), near_runs(f, i, j, a, 40, nbridge),
             pair_lifetimes(f, i, j, 40, 300, 0.02, nbridge))
    monkeypatch.setattr(bead_blocks, "MAX_BLOCK_SAMPLES", 500)  # ~12 blocks
    assert block_edges(np.minimum(i, j), 40, 500).size > 8
    blocked = (pair_runs(f, i, j, a, 40, nbridge), near_runs(f, i, j, a, 40, nbridge),
               pair_lifetimes(f, i, j, 40, 300, 0.02, nbridge))
    for w, b in zip(whole, blocked):
        same(w, b)
    assert whole[2][2] > 0  # censored contacts are counted across the blocks
    assert whole[0][0].size > 100


def test_block_edges_cover_every_bead_within_the_limit():
    rng = np.random.default_rng(3)
    first = np.sort(rng.integers(0, 1000, 20000))
    edges = block_edges(first, 1000, 1500)
    assert edges[0] == 0 and edges[-1] == 1000 and np.all(np.diff(edges) > 0)
    counts = np.bincount(first, minlength=1000)
    per_block = [counts[lo:hi].sum() for lo, hi in zip(edges[:-1], edges[1:])]
    # a block holds at most the limit plus the one bead whose samples cross it
    assert max(per_block) <= 1500 + counts.max()
    assert sum(per_block) == first.size
    # a bead with more samples than the limit cannot be cut: its block holds it whole
    lone = np.concatenate([np.zeros(5000, np.int64), [2, 2]])
    edges = block_edges(lone, 3, 1000)
    assert edges[0] == 0 and edges[-1] == 3 and 1 not in edges[1:-1].tolist()
