"""Verlet list against brute force; history transfer; CSR gather indices."""
import numpy as np

from dem.neighbors import brute_force_pairs, build_pairs, index_pairs, transfer_history


def random_bed(n, seed, box=0.03):
    rng = np.random.default_rng(seed)
    return rng.uniform(-box, box, (n, 3)), rng.uniform(2e-3, 3e-3, n)


def test_build_pairs_equals_brute_force_sorted():
    for seed in range(3):
        x, r = random_bed(400, seed)
        x[:5] += 0.05  # some outside the box: binned in edge cells, still found
        lo, hi = np.array([-0.03, -0.03, -0.02]), np.array([0.03, 0.03, 0.02])
        i, j = build_pairs(x, r, 1e-3, lo, hi)
        bi, bj = brute_force_pairs(x, r, 1e-3)
        assert len(i) > 100
        assert np.array_equal(i, bi) and np.array_equal(j, bj)  # same pairs, both sorted by (i, j)


def test_transfer_history_keeps_surviving_pairs_and_zeroes_new_ones():
    old_i, old_j = np.array([0, 0, 1, 3]), np.array([1, 4, 2, 5])
    old_xi = np.arange(12, dtype=float).reshape(4, 3) + 1
    new_i, new_j = np.array([0, 1, 2, 3]), np.array([4, 2, 3, 5])
    new_xi = transfer_history(old_i, old_j, old_xi, new_i, new_j)
    assert np.array_equal(new_xi[0], old_xi[1]) and np.array_equal(new_xi[1], old_xi[2])
    assert np.array_equal(new_xi[2], np.zeros(3)) and np.array_equal(new_xi[3], old_xi[3])


def test_index_pairs_lists_every_pair_of_every_bead():
    x, r = random_bed(200, 5)
    i, j = brute_force_pairs(x, r, 1e-3)
    istart, jstart, jlist = index_pairs(i, j, 200)
    for b in range(200):
        mine = set(range(istart[b], istart[b + 1])) | set(jlist[jstart[b]:jstart[b + 1]])
        assert mine == set(np.nonzero((i == b) | (j == b))[0])


def test_bucket_by_cell_groups_every_bead_once_in_index_order():
    from dem.neighbors import bucket_by_cell

    cell = np.array([3, 0, 3, 1, 0, 3], np.int64)
    start, items = bucket_by_cell(cell, 5)
    assert start.tolist() == [0, 2, 3, 3, 6, 6]
    assert items.tolist() == [1, 4, 3, 0, 2, 5]  # cell 0: 1, 4; cell 1: 3; cell 3: 0, 2, 5
