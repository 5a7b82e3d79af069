"""Per-pair reductions done a range of beads at a time, so that their sorting temporaries
(keys, orders, sorted copies: ~50 bytes a sample) hold one block of a large bed's samples, not
all of them (a calibration's peak memory, issue 19 item 5).

A pair's samples all fall in the block of its lower bead index, and the blocks are contiguous
ranges of it, so the pair keys `min(i, j) * n_beads + max(i, j)` of one block all precede
those of the next: results sorted by key, computed block by block and concatenated, are the
whole set's, bit for bit (each pair's own samples are taken in the same order)."""
from __future__ import annotations

import math

import numpy as np

#: samples per block: ~200 MB of temporaries at ~50 bytes a sample
MAX_BLOCK_SAMPLES = 4_000_000


def block_edges(first_bead: np.ndarray, n_beads: int, max_samples: int) -> np.ndarray:
    """Bead indices cutting 0..n_beads into ranges of ~`max_samples` samples each (a bead's
    samples are never split: a block exceeds the limit by at most one bead's samples)."""
    total = first_bead.size
    n_blocks = max(1, int(math.ceil(total / max_samples)))
    if n_blocks == 1:
        return np.array([0, n_beads])
    cum = np.cumsum(np.bincount(first_bead, minlength=n_beads))
    cuts = np.searchsorted(cum, np.arange(1, n_blocks) * (total / n_blocks), side="right")
    return np.unique(np.concatenate(([0], cuts, [n_beads])))


def by_bead_blocks(fn, i, j, *columns, n_beads: int):
    """`fn(i, j, *columns)` over each block of at most ~`MAX_BLOCK_SAMPLES` samples (module
    docstring), its results joined: arrays concatenated, numbers summed. `fn` must return a
    tuple sorted by pair key."""
    i, j = np.asarray(i), np.asarray(j)
    if i.size <= MAX_BLOCK_SAMPLES:
        return fn(i, j, *columns)
    first = np.minimum(i, j)
    edges = block_edges(first, n_beads, MAX_BLOCK_SAMPLES)
    parts = []
    for lo, hi in zip(edges[:-1], edges[1:]):
        sel = np.flatnonzero((first >= lo) & (first < hi))
        parts.append(fn(i[sel], j[sel], *(np.asarray(c)[sel] for c in columns)))
    return tuple(np.concatenate([p[k] for p in parts]) if isinstance(parts[0][k], np.ndarray)
                 else sum(p[k] for p in parts) for k in range(len(parts[0])))
