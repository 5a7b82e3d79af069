"""The beads in spatial order for the compiled step: why a large bed runs faster sorted.

The step reads both beads of every listed pair and gathers every bead's pairs; with the beads in
insertion order a mixed bed of 20,000 beads sends those reads all over memory (the bead arrays
no longer sit in the faster caches), and a bead-step cost 1.7x what it costs with the beads
numbered cell by cell (measured: benchmarks/dem_speed.py). LAMMPS sorts its atoms by spatial
bin for the same reason (`atom_modify sort`).

`Simulation` keeps every array a reader sees in the user's bead order; only the compiled call
works on a copy numbered by `spatial_order`, gathered before and scattered after it
(`to_order` / `from_order`, and `renumber_pairs` for the Verlet list, which stays sorted by
(i, j) with i < j in either numbering). A renumbering is exact (no arithmetic), so the physics is
the same; the bits are not, because each bead sums its pair forces in another order. The order
is recomputed only at steps that are multiples of a fixed period and is part of the state, so a
run is reproducible bit for bit whatever its chunks, callbacks or checkpoints.
"""
from __future__ import annotations

import numpy as np
from numba import njit

#: beds below this size run in the user's order (bit for bit as before sorting existed): at
#: 500-5,000 beads the arrays fit the caches and sorting gains < 10 %
SORT_MIN_BEADS = 4000
#: steps between two re-sorts: the bed mixes over a revolution (~10^5 steps), so an order stays
#: useful for thousands of steps, and a sort (O(N log N)) costs about one list rebuild
SORT_PERIOD_STEPS = 2000


def spatial_order(x: np.ndarray, cell: float) -> np.ndarray:
    """Bead indices ordered by the cell (edge `cell` [m]) they sit in, lexicographic in
    (x, y, z) cells as the neighbour grid's; ties keep the index order (stable)."""
    c = np.floor((x - x.min(axis=0)) / cell).astype(np.int64)
    dims = c.max(axis=0) + 1
    key = (c[:, 0] * dims[1] + c[:, 1]) * dims[2] + c[:, 2]
    return np.argsort(key, kind="stable").astype(np.int64)


def inverse(order: np.ndarray) -> np.ndarray:
    """`rank` with rank[order[k]] = k: the new index of each old bead."""
    rank = np.empty_like(order)
    rank[order] = np.arange(order.shape[0], dtype=order.dtype)
    return rank


@njit(cache=True, error_model="numpy")
def renumber_pairs(pair_i, pair_j, pair_xi, pair_F_n, pair_delta, rank):
    """The Verlet list with bead b renamed rank[b], again sorted by (i, j), i < j.

    A pair whose members swap places keeps its tangential history with the sign flipped: the
    history is the spring of the first member relative to the second. Counting sort by i, then
    insertion sort of each bead's few j: O(P). Returns (pair_i, pair_j, pair_xi, pair_F_n,
    pair_delta) as new arrays."""
    P = pair_i.shape[0]
    n = rank.shape[0]
    a = np.empty(P, np.int64)
    b = np.empty(P, np.int64)
    sign = np.empty(P)
    count = np.zeros(n + 1, np.int64)
    for k in range(P):
        ri = rank[pair_i[k]]
        rj = rank[pair_j[k]]
        if ri < rj:
            a[k] = ri
            b[k] = rj
            sign[k] = 1.0
        else:
            a[k] = rj
            b[k] = ri
            sign[k] = -1.0
        count[a[k] + 1] += 1
    for m in range(n):
        count[m + 1] += count[m]
    fill = count[:-1].copy()
    slot = np.empty(P, np.int64)  # slot[s] = old index of the pair at new position s
    for k in range(P):
        slot[fill[a[k]]] = k
        fill[a[k]] += 1
    for m in range(n):
        lo = count[m]
        for s in range(lo + 1, count[m + 1]):
            k = slot[s]
            t = s - 1
            while t >= lo and b[slot[t]] > b[k]:
                slot[t + 1] = slot[t]
                t -= 1
            slot[t + 1] = k
    new_i = np.empty(P, np.int64)
    new_j = np.empty(P, np.int64)
    new_xi = np.empty((P, 3))
    new_F_n = np.empty(P)
    new_delta = np.empty(P)
    for s in range(P):
        k = slot[s]
        new_i[s] = a[k]
        new_j[s] = b[k]
        for d in range(3):
            new_xi[s, d] = sign[k] * pair_xi[k, d]
        new_F_n[s] = pair_F_n[k]
        new_delta[s] = pair_delta[k]
    return new_i, new_j, new_xi, new_F_n, new_delta
