"""The recorded contact network (`reduced.network`) as small-number streams for `reduced.packing`.

Why: as plain arrays (the `npz+base64` encoding of files before 2026-12-24) the paper bed's
network is 12.3 MB of compressed npz; most of its numbers are predictable from their
neighbours. Runs are sorted by their key (bead, or bead pair) and then by their first frame,
so each run is stored as the step of its key from the previous run's, the gap from the
previous run of the same key (or its first frame) and its length: numbers of one or two
bytes. The same holds for the bead-bead impacts, which all fall inside a contact run of their
pair (an impact is the start of a contact, or its return after a flicker): stored per run,
as their count and their gaps. The wall-code tables are stored bead by bead (a bead's codes
change slowly from frame to frame). Every step here is exact: `decode(encode(a)) == a` bit
for bit, in the original order.

Lossy is only `MANTISSA_BITS`, and not here: the geometries of the effects beyond the paper
(the near pairs' mean gap, the impacts' Sun & Chen geometry) are rounded to that many mantissa
bits when a calibration makes the network (`reduced.network.network_from_radii`, or
`reduced.network.rounded` for a file of before), so that the network in memory and on disk are
the same; rounded, their low bytes are zeros, which cost almost nothing packed. Relative error
at most `reduced.packing.mantissa_bound` (2**-8 = 0.39 % at 7 bits) per value; the paper's own
physics (wall and bead-bead contacts, their runs and geometry) is kept exactly. A file states
the members it holds rounded (`mantissa_bits`).
"""
from __future__ import annotations

import numpy as np

from reduced.packing import round_mantissa, smallest_int

#: mantissa bits kept of each rounded member (of float32's 23)
MANTISSA_BITS = {"near_h": 7, "imp_g": 7, "pimp_g": 7}

_CODES = ("cyl_code", "cap_code", "layer")


def _same_as_previous(*keys) -> np.ndarray:
    same = np.zeros(keys[0].size, bool)
    if keys[0].size:
        same[1:] = np.logical_and.reduce([k[1:] == k[:-1] for k in keys])
    return same


def _segment_cumsum(x: np.ndarray, same: np.ndarray) -> np.ndarray:
    """Cumulative sums of `x` restarting wherever `same` is False."""
    c = np.cumsum(x, dtype=np.int64)
    start = np.flatnonzero(~same)
    seg = np.cumsum(~same) - 1
    return c - (c[start] - x[start])[seg]


def _key_streams(pre: str, keys: tuple) -> dict:
    """The first key as steps from the previous entry's; the second (j of a pair) as its step
    from the previous j under the same i, else from i."""
    k0 = keys[0].astype(np.int64)
    out = {f"{pre}_d0": smallest_int(np.diff(k0, prepend=0))}
    if len(keys) == 2:
        k1 = keys[1].astype(np.int64)
        same0 = _same_as_previous(k0)
        prev = np.concatenate(([0], k1[:-1]))
        out[f"{pre}_d1"] = smallest_int(k1 - np.where(same0, prev, k0))
    return out


def _keys(s: dict, pre: str, two: bool) -> list[np.ndarray]:
    k0 = np.cumsum(s[f"{pre}_d0"], dtype=np.int64)
    if not two:
        return [k0]
    same0 = _same_as_previous(k0)
    d1 = s[f"{pre}_d1"].astype(np.int64)
    return [k0, _segment_cumsum(np.where(same0, d1, k0 + d1), same0)]


def _run_streams(pre: str, keys: tuple, f0, f1) -> dict:
    f0, f1 = f0.astype(np.int64), f1.astype(np.int64)
    same = _same_as_previous(*[k.astype(np.int64) for k in keys])
    prev_f1 = np.concatenate(([0], f1[:-1]))
    return {**_key_streams(pre, keys),
            f"{pre}_gap": smallest_int(f0 - np.where(same, prev_f1, 0)),
            f"{pre}_len": smallest_int(f1 - f0)}


def _runs(s: dict, pre: str, two: bool):
    keys = _keys(s, pre, two)
    same = _same_as_previous(*keys)
    length = s[f"{pre}_len"].astype(np.int64)
    f1 = _segment_cumsum(s[f"{pre}_gap"].astype(np.int64) + length, same)
    return keys, f1 - length, f1


def _near_outside(f0, f1, w):
    """Frames of each near run outside the cut-off, when `w` is exactly inside / length as
    float32 (as `reduced.network.near_runs` makes it), else None."""
    length = (f1.astype(np.int64) - f0)
    inside = np.rint(w.astype(np.float64) * length).astype(np.int64)
    if np.array_equal((inside / length).astype(np.float32), w):
        return smallest_int(length - inside)
    return None


def _impact_runs(a: dict):
    """Per pair run (sorted by pair, then frame), the count of the impacts in it and the run of
    each impact, when every impact (sorted by pair, then frame) falls inside a run of its pair
    (as the calibration records them); else None."""
    i, j, f0, f1 = (a[f"pair_{k}"].astype(np.int64) for k in ("i", "j", "f0", "f1"))
    if np.any(np.lexsort((f0, j, i)) != np.arange(i.size)):
        return None
    n = max(int(max(i.max(initial=0), j.max(initial=0))) + 1, 1)
    top = int(max(f1.max(initial=0), a["pimp_frame"].max(initial=0))) + 1
    run_key = (i * n + j) * top + f0
    pi, pj, pf = (a[f"pimp_{k}"].astype(np.int64) for k in ("i", "j", "frame"))
    run = np.searchsorted(run_key, (pi * n + pj) * top + pf, side="right") - 1
    ok = run >= 0
    r = np.maximum(run, 0)
    ok &= (i[r] == pi) & (j[r] == pj) & (pf < f1[r])
    return (np.bincount(run, minlength=i.size), run) if ok.all() else None


def encode(a: dict) -> tuple[dict, dict]:
    """Streams and meta data (JSON-ready) of a network's arrays `a` (by their file names)."""
    s: dict[str, np.ndarray] = {}
    for pre in ("wall", "cap"):
        s.update(_run_streams(pre, (a[f"{pre}_bead"],), a[f"{pre}_f0"], a[f"{pre}_f1"]))
        s[f"{pre}_g"] = a[f"{pre}_g"].astype(np.float32)
    s.update(_run_streams("pair", (a["pair_i"], a["pair_j"]), a["pair_f0"], a["pair_f1"]))
    s["pair_g"] = a["pair_g"].astype(np.float32)
    meta = {}
    if "cyl_code" in a:
        for k in _CODES:
            s[k] = np.ascontiguousarray(a[k].astype(np.uint8).T)  # bead by bead
        n = a
        s.update(_run_streams("near", (n["near_i"], n["near_j"]), n["near_f0"], n["near_f1"]))
        out = _near_outside(n["near_f0"], n["near_f1"], n["near_w"])
        if out is not None:
            s["near_out"] = out
        else:
            s["near_w"] = n["near_w"].astype(np.float32)
        s["near_h"] = n["near_h"].astype(np.float32)
    if "imp_frame" in a:
        s["imp_dframe"] = smallest_int(np.diff(a["imp_frame"].astype(np.int64), prepend=0))
        s["imp_bead"] = smallest_int(a["imp_bead"])
        s["imp_kind"] = a["imp_kind"].astype(np.uint8)
        s["imp_g"] = a["imp_g"].astype(np.float32)
        pf, pi, pj = (a[f"pimp_{k}"].astype(np.int64) for k in ("frame", "i", "j"))
        # stored by pair (then frame); restored to frame order on reading when it was in
        # frame order (then pair), as recorded: a stable sort both ways keeps ties' order
        by_pair = bool(np.all(np.lexsort((pj, pi, pf)) == np.arange(pf.size)))
        order = np.lexsort((pf, pj, pi)) if by_pair else np.arange(pf.size)
        pf, pi, pj = pf[order], pi[order], pj[order]
        sub = {"pimp_i": pi, "pimp_j": pj, "pimp_frame": pf, **{k: a[k] for k in (
            "pair_i", "pair_j", "pair_f0", "pair_f1")}}
        per_run = _impact_runs(sub) if by_pair else None
        if per_run is not None:
            count, run = per_run
            first = ~_same_as_previous(run)
            s["pimp_count"] = smallest_int(count)
            s["pimp_gap"] = smallest_int(pf - np.where(
                first, a["pair_f0"].astype(np.int64)[run], np.concatenate(([0], pf[:-1]))))
        else:
            s.update(_key_streams("pimp", (pi, pj)))
            same = _same_as_previous(pi, pj)
            s["pimp_gap"] = smallest_int(pf - np.where(same, np.concatenate(([0], pf[:-1])), 0))
        s["pimp_g"] = a["pimp_g"][order].astype(np.float32)
        meta["pair_impacts_by_pair"] = by_pair
    meta["mantissa_bits"] = {k: v for k, v in MANTISSA_BITS.items()
                             if k in s and np.array_equal(round_mantissa(s[k], v), s[k])}
    return s, meta


def decode(s: dict, meta: dict) -> dict:
    """Inverse of `encode`: the network's arrays by their file names (int32 indices, float32
    geometry, uint8 codes). KeyError names a missing stream; ValueError a stream that does not
    fit the others."""
    a: dict[str, np.ndarray] = {}
    i32 = lambda x: x.astype(np.int32)  # noqa: E731
    for pre in ("wall", "cap"):
        (bead,), f0, f1 = _runs(s, pre, False)
        a.update({f"{pre}_bead": i32(bead), f"{pre}_f0": i32(f0), f"{pre}_f1": i32(f1),
                  f"{pre}_g": s[f"{pre}_g"]})
    (i, j), f0, f1 = _runs(s, "pair", True)
    a.update(pair_i=i32(i), pair_j=i32(j), pair_f0=i32(f0), pair_f1=i32(f1), pair_g=s["pair_g"])
    if "cyl_code" in s:
        for k in _CODES:
            a[k] = np.ascontiguousarray(s[k].T)
        (i, j), f0, f1 = _runs(s, "near", True)
        a.update(near_i=i32(i), near_j=i32(j), near_f0=i32(f0), near_f1=i32(f1))
        if "near_out" in s:
            length = f1 - f0
            a["near_w"] = ((length - s["near_out"]) / length).astype(np.float32)
        else:
            a["near_w"] = s["near_w"]
        a["near_h"] = s["near_h"]
    if "imp_dframe" in s:
        a.update(imp_frame=i32(np.cumsum(s["imp_dframe"], dtype=np.int64)),
                 imp_bead=i32(s["imp_bead"]), imp_kind=s["imp_kind"], imp_g=s["imp_g"])
        gap = s["pimp_gap"].astype(np.int64)
        if "pimp_count" in s:
            count = s["pimp_count"].astype(np.int64)
            if count.size != a["pair_i"].size or count.sum() != gap.size or count.min(
                    initial=0) < 0:
                raise ValueError("pimp_count does not fit the pair runs and the impacts")
            run = np.repeat(np.arange(count.size), count)
            first = ~_same_as_previous(run)
            pi, pj = a["pair_i"][run].astype(np.int64), a["pair_j"][run].astype(np.int64)
            pf = _segment_cumsum(np.where(first, a["pair_f0"][run] + gap, gap), ~first)
        else:
            pi, pj = _keys(s, "pimp", True)
            pf = _segment_cumsum(gap, _same_as_previous(pi, pj))
        g = s["pimp_g"]
        if meta.get("pair_impacts_by_pair"):
            back = np.lexsort((pj, pi, pf))
            pf, pi, pj, g = pf[back], pi[back], pj[back], g[back]
        a.update(pimp_frame=i32(pf), pimp_i=i32(pi), pimp_j=i32(pj), pimp_g=g)
    return a
