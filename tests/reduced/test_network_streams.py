"""The network's streams (reduced/network_streams.py): exact round trips in every layout the
encoder may choose, the rounding of a calibration, and the packed size of a recorded network."""
from dataclasses import fields, is_dataclass, replace
from pathlib import Path
from types import SimpleNamespace

import numpy as np
import pytest

from reduced import network_streams as ns
from reduced.network import (ENCODING, _FIELDS, _IMPACT_FIELDS, _PATH_FIELDS, _array,
                             network_from_radii, network_from_text, network_to_text, rounded)
from reduced.packing import mantissa_bound

from .test_replay import random_radii

ROOT = Path(__file__).resolve().parents[2]


def recorded(n_frames=300, n_beads=25, seed=4, impacts_in_runs=True):
    """A network as a calibration records it: runs, wall codes, near pairs, impacts (the pair
    impacts a subset of the sampled contacts, or random pairs)."""
    a_wall, a_cap, frame, i, j, a = random_radii(n_frames, n_beads, seed)
    rng = np.random.default_rng(seed)
    near_pick = rng.random(frame.size) < 0.6
    if impacts_in_runs:
        pick = rng.random(frame.size) < 0.3
        pf, pi, pj = frame[pick], i[pick], j[pick]
    else:
        pf = np.sort(rng.integers(0, n_frames, 200))
        pi = rng.integers(0, n_beads - 1, 200)
        pj = pi + 1 + rng.integers(0, n_beads - 1 - pi)
        order = np.lexsort((pj, pi, pf))  # in frame order, as recorded
        pf, pi, pj = pf[order], pi[order], pj[order]
    wf = np.sort(rng.integers(0, n_frames, 150))
    paths = SimpleNamespace(
        cutoff=5e-4, cyl_code=rng.integers(0, 256, (n_frames, n_beads)).astype(np.uint8),
        cap_code=np.full((n_frames, n_beads), 255, np.uint8),
        flags=rng.integers(0, 8, (n_frames, n_beads)).astype(np.uint8),
        near_frame=frame[near_pick], near_i=i[near_pick], near_j=j[near_pick],
        near_h=rng.uniform(0, 5e-4, near_pick.sum()),
        wall_impacts=(wf, rng.integers(0, n_beads, wf.size), rng.integers(0, 2, wf.size),
                      rng.lognormal(-25, 2, wf.size)),
        pair_impacts=(pf, pi, pj, rng.lognormal(-25, 2, pf.size)))
    return network_from_radii(a_wall, a_cap, frame, i, j, a, 0.02, nbridge=3, paths=paths)


def assert_same(a, b, path=""):
    for f in fields(a):
        x, y = getattr(a, f.name), getattr(b, f.name)
        if is_dataclass(x):
            assert_same(x, y, f"{path}{f.name}.")
        elif isinstance(x, np.ndarray):
            assert x.dtype == y.dtype and x.shape == y.shape, path + f.name
            assert x.tobytes() == y.tobytes(), path + f.name
        else:
            assert x == y, path + f.name


def streams_of(net):
    return ns.encode({k: _array(net, k) for k in _FIELDS + _PATH_FIELDS + _IMPACT_FIELDS})


@pytest.mark.parametrize("impacts_in_runs", [True, False])
def test_a_recorded_network_round_trips_bit_for_bit(impacts_in_runs):
    net = recorded(impacts_in_runs=impacts_in_runs)
    s, meta = streams_of(net)
    # the layout the encoder chose: impacts by pair run when they lie in runs
    assert ("pimp_count" in s) == impacts_in_runs and meta["pair_impacts_by_pair"]
    assert "near_out" in s  # the duty is a ratio of frame counts, stored as the count
    back = network_from_text(network_to_text(net))
    assert_same(net, back)


def test_impacts_out_of_frame_order_and_any_duty_round_trip_too():
    net = recorded()
    rng = np.random.default_rng(5)
    p = net.pair_impacts
    shuffle = rng.permutation(p.frame.size)
    near = net.paths.near
    net = replace(net, pair_impacts=replace(p, frame=p.frame[shuffle], i=p.i[shuffle],
                                            j=p.j[shuffle], g=p.g[shuffle]),
                  paths=replace(net.paths, near=replace(near, w=rng.uniform(
                      0.01, 1.0, near.w.size).astype(np.float32))))
    s, meta = streams_of(net)
    assert not meta["pair_impacts_by_pair"] and "near_w" in s and "pimp_count" not in s
    assert_same(net, network_from_text(network_to_text(net)))


def test_a_calibration_s_network_holds_the_rounded_geometry_and_says_so():
    net = recorded()
    for name, x in (("near_h", net.paths.near.h), ("imp_g", net.wall_impacts.g),
                    ("pimp_g", net.pair_impacts.g)):
        assert ns.MANTISSA_BITS[name] == 7
        kept = np.frombuffer(x.tobytes(), np.uint32) & ((1 << (23 - 7)) - 1)
        assert not kept.any(), name  # the dropped bits are zeros
    text = network_to_text(net)
    assert text["encoding"] == ENCODING and text["mantissa_bits"] == ns.MANTISSA_BITS
    assert_same(rounded(net), net)  # rounding again changes nothing
    # an unrounded network is kept as it is, and the file does not claim rounding
    raw = replace(net, pair_impacts=replace(net.pair_impacts,
                                            g=net.pair_impacts.g * np.float32(1.0 + 2 ** -20)))
    t = network_to_text(raw)
    assert "pimp_g" not in t["mantissa_bits"]
    assert_same(raw, network_from_text(t))
    r = rounded(raw).pair_impacts.g.astype(float)
    rel = np.abs(r / raw.pair_impacts.g - 1.0)
    assert rel.max() <= mantissa_bound(7)


def test_the_recorded_network_of_the_small_scene_packs_below_its_information_layout():
    """The bound: every stream laid out bit for bit with no compression (indices in their
    smallest whole type, lossless floats 4 bytes, rounded ones their 1 + 8 + 7 bits), times
    base85's 5/4: the byte shuffle and xz can only do better (measured: 0.34 of it). And it
    is less than the version-1 text of the same network (the npz of the shipped file)."""
    import json

    from coupling.statistics.file import read_statistics

    path = ROOT / "scenes" / "validate_small.stats.json"
    net = rounded(read_statistics(path).network)
    s, _ = streams_of(net)
    layout = sum(v.size * (1 + 8 + ns.MANTISSA_BITS[k]) / 8 if k in ns.MANTISSA_BITS
                 else v.nbytes for k, v in s.items())
    text = network_to_text(net)["arrays"]
    assert len(text) <= 1.25 * layout
    old = json.loads(path.read_text())["network"]
    if old["encoding"] == "npz+base64":
        assert len(text) < len(old["arrays"])
    assert_same(net, network_from_text(network_to_text(net)))


def test_the_paper_bed_s_statistics_file_is_under_8_mb():
    """Issue 19 item 5: the shipped paper file (was 20.7 MB in version 1)."""
    import json

    path = ROOT / "scenes" / "paper_drum.stats.json"
    assert path.stat().st_size < 8e6
    assert json.loads(path.read_text())["schema_version"] == 2
