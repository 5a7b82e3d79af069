"""Verlet neighbour list with a skin, built from a cell list: linear in the bead count.

A pair (i, j), i < j, is listed when |x_i - x_j| < R_i + R_j + skin at build time. The list
is valid while no bead has moved more than skin/2 since the build (then no unlisted pair can
touch). Pairs are sorted by (i, j), so a rebuild carries the tangential-spring histories over
by one linear merge of the old and the new sorted lists (`transfer_history`), deterministically.

Cells: the drum's bounding box [-R_drum, R_drum]^2 x [-L/2, L/2] cut into cells of at least
2 R_max + skin; a bead outside the box is binned in the nearest edge cell.
"""
from __future__ import annotations

import math

import numpy as np
from numba import njit, prange

from reduced.compiled import compiled_variant


@njit(cache=True, error_model="numpy")
def _cell_grid(lo, hi, cell_min):
    dims = np.empty(3, np.int64)
    width = np.empty(3)
    for d in range(3):
        nd = int(math.floor((hi[d] - lo[d]) / cell_min))
        if nd < 1:
            nd = 1
        dims[d] = nd
        width[d] = (hi[d] - lo[d]) / nd
    return dims, width


@njit(cache=True, error_model="numpy")
def _cell_of(x, lo, width, dims):
    c = np.empty(3, np.int64)
    for d in range(3):
        k = int(math.floor((x[d] - lo[d]) / width[d]))
        if k < 0:
            k = 0
        elif k >= dims[d]:
            k = dims[d] - 1
        c[d] = k
    return c


@njit(cache=True, error_model="numpy")
def bucket_by_cell(cell, n_cells):
    """Bead indices grouped by cell (a counting sort): cell c's beads are
    ``items[start[c]:start[c + 1]]``, in increasing index."""
    counts = np.zeros(n_cells + 1, np.int64)
    for i in range(cell.shape[0]):
        counts[cell[i] + 1] += 1
    start = np.cumsum(counts)
    fill = start[:-1].copy()
    items = np.empty(cell.shape[0], np.int64)
    for i in range(cell.shape[0]):
        items[fill[cell[i]]] = i
        fill[cell[i]] += 1
    return start, items


@njit(cache=True, error_model="numpy")
def _scan_bead(i, x, radius, skin, cells, sweep, offs, pair_i, pair_j):
    """The listed partners j > i of bead i: their number (sweep 0), or (sweep 1) written to
    ``pair_i/pair_j[offs[i]:]`` and sorted by j (an insertion sort: a few partners each)."""
    cx, dims, start, items = cells
    m = 0
    for a in range(max(cx[i, 0] - 1, 0), min(cx[i, 0] + 2, dims[0])):
        for b in range(max(cx[i, 1] - 1, 0), min(cx[i, 1] + 2, dims[1])):
            for c in range(max(cx[i, 2] - 1, 0), min(cx[i, 2] + 2, dims[2])):
                k = (a * dims[1] + b) * dims[2] + c
                for q in range(start[k], start[k + 1]):
                    j = items[q]
                    if j <= i:
                        continue
                    cut = radius[i] + radius[j] + skin
                    d0 = x[i, 0] - x[j, 0]
                    d1 = x[i, 1] - x[j, 1]
                    d2 = x[i, 2] - x[j, 2]
                    if d0 * d0 + d1 * d1 + d2 * d2 < cut * cut:
                        if sweep == 1:
                            s = offs[i] + m
                            pair_i[s] = i
                            pair_j[s] = j
                        m += 1
    if sweep == 1:
        lo_s = offs[i]
        for s in range(lo_s + 1, lo_s + m):
            val = pair_j[s]
            t = s - 1
            while t >= lo_s and pair_j[t] > val:
                pair_j[t + 1] = pair_j[t]
                t -= 1
            pair_j[t + 1] = val
    return m


def _pair_builder(parallel: bool):
    """`build_pairs`, its loops over beads on numba's threads when `parallel`: every bead's
    partners are counted, then written to its own slots, so the list is the serial one on any
    thread count."""
    def build(x, radius, skin, lo, hi):
        n = x.shape[0]
        if n == 0:
            return np.zeros(0, np.int64), np.zeros(0, np.int64)
        r_max = radius.max()
        dims, width = _cell_grid(lo, hi, 2.0 * r_max + skin)
        n_cells = dims[0] * dims[1] * dims[2]
        cell = np.empty(n, np.int64)
        cx = np.empty((n, 3), np.int64)
        for i in prange(n):
            c = _cell_of(x[i], lo, width, dims)
            cx[i, 0] = c[0]
            cx[i, 1] = c[1]
            cx[i, 2] = c[2]
            cell[i] = (c[0] * dims[1] + c[1]) * dims[2] + c[2]
        start, items = bucket_by_cell(cell, n_cells)
        cells = (cx, dims, start, items)
        none = np.zeros(0, np.int64)
        n_per = np.zeros(n, np.int64)
        for i in prange(n):
            n_per[i] = _scan_bead(i, x, radius, skin, cells, 0, none, none, none)
        offs = np.zeros(n + 1, np.int64)
        for i in range(n):
            offs[i + 1] = offs[i] + n_per[i]
        pair_i = np.empty(offs[n], np.int64)
        pair_j = np.empty(offs[n], np.int64)
        for i in prange(n):
            _scan_bead(i, x, radius, skin, cells, 1, offs, pair_i, pair_j)
        return pair_i, pair_j

    build.__doc__ = """Pairs i < j with |x_i - x_j| < R_i + R_j + skin, sorted by (i, j).

    Parameters: x (N, 3) [m], radius (N,) [m], skin [m], lo/hi (3,) box corners [m].
    Returns (pair_i, pair_j) int64 arrays."""
    return compiled_variant(build, "build_pairs", (("p", parallel),), error_model="numpy",
                            parallel=parallel)


build_pairs = _pair_builder(False)
#: `build_pairs` on numba's threads (the threaded DEM step's rebuilds; the same list)
build_pairs_threaded = _pair_builder(True)


@njit(cache=True, error_model="numpy")
def transfer_history(old_i, old_j, old_xi, new_i, new_j):
    """Tangential histories of the new list: copied from the same (i, j) in the old list,
    zero for new pairs. Both lists sorted by (i, j). Returns new_xi (P_new, 3)."""
    new_xi = np.zeros((new_i.shape[0], 3))
    a = 0
    n_old = old_i.shape[0]
    for b in range(new_i.shape[0]):
        while a < n_old and (old_i[a] < new_i[b] or (old_i[a] == new_i[b] and old_j[a] < new_j[b])):
            a += 1
        if a < n_old and old_i[a] == new_i[b] and old_j[a] == new_j[b]:
            new_xi[b, 0] = old_xi[a, 0]
            new_xi[b, 1] = old_xi[a, 1]
            new_xi[b, 2] = old_xi[a, 2]
    return new_xi


@njit(cache=True, error_model="numpy")
def index_pairs(pair_i, pair_j, n):
    """CSR indices for the per-bead gather: pairs of bead b as first member are
    istart[b]:istart[b+1] (the list is sorted by i); as second member jlist[jstart[b]:jstart[b+1]]
    (ascending pair index). Returns (istart, jstart, jlist)."""
    P = pair_i.shape[0]
    istart = np.zeros(n + 1, np.int64)
    jstart = np.zeros(n + 1, np.int64)
    for k in range(P):
        istart[pair_i[k] + 1] += 1
        jstart[pair_j[k] + 1] += 1
    for b in range(n):
        istart[b + 1] += istart[b]
        jstart[b + 1] += jstart[b]
    fill = jstart[:-1].copy()
    jlist = np.empty(P, np.int64)
    for k in range(P):
        jlist[fill[pair_j[k]]] = k
        fill[pair_j[k]] += 1
    return istart, jstart, jlist


def brute_force_pairs(x: np.ndarray, radius: np.ndarray, skin: float) -> tuple[np.ndarray, np.ndarray]:
    """O(N^2) reference for `build_pairs` (tests)."""
    n = len(x)
    ii, jj = np.triu_indices(n, 1)
    d = np.linalg.norm(x[ii] - x[jj], axis=1)
    keep = d < radius[ii] + radius[jj] + skin
    return ii[keep].astype(np.int64), jj[keep].astype(np.int64)
