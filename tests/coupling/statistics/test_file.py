"""Round trip and error handling of the contact statistics file (coupling/statistics/file.py)."""
import dataclasses
import json
from pathlib import Path

import numpy as np
import pytest

from coupling.errors import InputError
from coupling.scene.settings import (Beads, Dem, Drum, Effects, Indicators, Material, Process, Reduced,
                               Scene)
from coupling.statistics.file import (MECHANICS_KEYS, check_mechanics, mechanics_of,
                                      read_statistics, write_statistics)
from reduced.statistics_record import (READABLE_VERSIONS, SCHEMA_VERSION, ContactStatistics, EpisodeStatistics,
                                       PairStatistics)


def paper_scene(**beads):
    return Scene(
        path=Path("paper.toml"), name="p", description="",
        drum=Drum(diameter=0.12, length=0.04, speed=0.6283185307179586, wall_temperature=293.15),
        beads=Beads(count=500, diameter=0.005, dry_mass=63.5e-6, initial_temperature=233.15,
                    initial_water_content=0.33, **beads),
        material=Material(porosity=0.34, dry_conductivity=0.24, dry_heat_capacity=1674.0,
                          desorption_threshold=0.105, desorption_slope=0.001),
        process=Process(pressure=50.0, duration=1.8e6, water_content_limit=0.07,
                        sublimation_temperature=246.45),
        effects=Effects(), dem=Dem(), reduced=Reduced(beads=500), indicators=Indicators())


def sample_stats(scene, caps=True):
    rng = np.random.default_rng(3)
    ep = EpisodeStatistics(episode_s=rng.exponential(1.0, 7), episode_a_m=rng.uniform(1e-5, 3e-5, 7),
                           gap_s=rng.exponential(0.5, 6), contact_fraction=0.26, mean_a_m=2.1e-5,
                           force_percentiles_N={"p10": 4e-4, "p50": 2e-3, "p90": 6.8e-3, "mean": 3e-3})
    return ContactStatistics(
        wall=ep, caps=ep if caps else None,
        pairs=PairStatistics(coordination_number=2.95, mean_a_m=1.5e-5, a_m=rng.uniform(1e-5, 2e-5, 5),
                             lifetime_s=np.array([0.1, 0.3]), force_percentiles_N={"mean": 2.85e-3}),
        bridging_s=0.1, sampling_interval_s=0.02, window_s=10.0, warmup_s=20.5,
        mechanics=mechanics_of(scene), provenance={"scene": "paper.toml", "provisional": False},
        sampling_errors={"wall.contact_fraction": 0.01, "undefined": float("nan")})


@pytest.mark.parametrize("caps", [True, False])
def test_round_trip_keeps_every_field(tmp_path, caps):
    s = sample_stats(paper_scene(), caps)
    p = write_statistics(s, tmp_path / "x.stats.json")
    back = read_statistics(p)
    assert back.schema_version == SCHEMA_VERSION
    for f in dataclasses.fields(ContactStatistics):
        a, b = getattr(s, f.name), getattr(back, f.name)
        if dataclasses.is_dataclass(a):
            for g in dataclasses.fields(a):
                np.testing.assert_array_equal(getattr(a, g.name), getattr(b, g.name))
        elif f.name == "sampling_errors":
            assert b["wall.contact_fraction"] == 0.01 and np.isnan(b["undefined"])
        else:
            assert a == b, f.name
    assert json.loads(p.read_text())["schema_version"] == SCHEMA_VERSION


def test_missing_file_is_input_error(tmp_path):
    with pytest.raises(InputError, match="no such"):
        read_statistics(tmp_path / "none.json")


def test_wrong_schema_version_names_the_key(tmp_path):
    p = write_statistics(sample_stats(paper_scene()), tmp_path / "x.json")
    obj = json.loads(p.read_text())
    obj["schema_version"] = max(READABLE_VERSIONS) + 1  # the first version this reader lacks
    p.write_text(json.dumps(obj))
    with pytest.raises(InputError) as e:
        read_statistics(p)
    assert e.value.keys == ("schema_version",)


@pytest.mark.parametrize("edit, key", [
    (lambda o: o["wall"].pop("gap_s"), "wall.gap_s"),
    (lambda o: o["pairs"].__setitem__("coordination_number", "three"), "pairs.coordination_number"),
    (lambda o: o["wall"]["episode_a_m"].pop(), "wall.episode_s"),
])
def test_malformed_content_names_the_key(tmp_path, edit, key):
    p = write_statistics(sample_stats(paper_scene()), tmp_path / "x.json")
    obj = json.loads(p.read_text())
    edit(obj)
    p.write_text(json.dumps(obj))
    with pytest.raises(InputError) as e:
        read_statistics(p)
    assert key in e.value.keys


def test_not_json_is_input_error(tmp_path):
    p = tmp_path / "x.json"
    p.write_text("{not json")
    with pytest.raises(InputError, match="JSON"):
        read_statistics(p)


def test_check_mechanics_names_differing_keys():
    base = paper_scene()
    s = sample_stats(base)
    assert check_mechanics(s, base) == []
    other = paper_scene(friction=0.3, restitution=0.5 * (1 + 1e-9))  # 1e-9: within tolerance
    other = dataclasses.replace(other, drum=dataclasses.replace(other.drum, speed=0.0),
                                dem=dataclasses.replace(other.dem, stiffness_scaling=1.0))
    assert check_mechanics(s, other) == ["beads.friction", "drum.speed", "dem.stiffness_scaling"]
    # not mechanics: temperatures, seed
    hot = dataclasses.replace(paper_scene(seed=7), drum=dataclasses.replace(base.drum, wall_temperature=300.0))
    assert check_mechanics(s, hot) == []


def test_check_mechanics_counts_unrecorded_keys_as_differing():
    base = paper_scene()
    mech = mechanics_of(base)
    del mech["beads.count"]
    s = dataclasses.replace(sample_stats(base), mechanics=mech)
    assert check_mechanics(s, base) == ["beads.count"]
    assert set(mechanics_of(base)) == set(MECHANICS_KEYS)


def _with_network(scene):
    from reduced.network import network_from_radii

    rng = np.random.default_rng(1)
    a_wall = np.where(rng.random((50, 500)) < 0.25, 5e-6, 0.0)
    net = network_from_radii(a_wall, np.zeros_like(a_wall), np.array([0, 1, 1]),
                             np.array([3, 3, 4]), np.array([9, 9, 7]), np.array([2e-6] * 3), 0.02)
    return dataclasses.replace(sample_stats(scene), network=net)


def test_the_contact_network_round_trips_and_older_files_read_without_it(tmp_path):
    s = _with_network(paper_scene())
    back = read_statistics(write_statistics(s, tmp_path / "n.json"))
    _assert_same_records(s.network, back.network)
    p = tmp_path / "old.json"
    obj = json.loads((tmp_path / "n.json").read_text())
    obj.pop("network")
    p.write_text(json.dumps(obj))
    assert read_statistics(p).network is None


@pytest.mark.parametrize("edit", [
    lambda n: n.__setitem__("arrays", n["arrays"][:30]),
    lambda n: n.__setitem__("n_beads", 5),  # bead indices beyond the stated count
    lambda n: n.__setitem__("encoding", "zip"),
])
def test_a_malformed_network_names_the_key(tmp_path, edit):
    p = write_statistics(_with_network(paper_scene()), tmp_path / "n.json")
    obj = json.loads(p.read_text())
    edit(obj["network"])
    p.write_text(json.dumps(obj))
    with pytest.raises(InputError) as e:
        read_statistics(p)
    assert len(e.value.keys) == 1 and e.value.keys[0].startswith("network")


def _assert_same_records(a, b) -> None:
    """Field by field, into the run records (`reduced.network`'s nested dataclasses)."""
    for f in dataclasses.fields(a):
        x, y = getattr(a, f.name), getattr(b, f.name)
        if dataclasses.is_dataclass(x):
            _assert_same_records(x, y)
        else:
            np.testing.assert_array_equal(x, y)



def _long_stats(scene):
    """A record with arrays long enough to be packed, and a network with paths and impacts."""
    from tests.reduced.test_network_streams import recorded

    rng = np.random.default_rng(7)
    s = sample_stats(scene)
    net = recorded(n_frames=120, n_beads=500)
    pairs = dataclasses.replace(s.pairs, a_m=rng.uniform(1e-6, 2e-5, 3000),
                                lifetime_s=rng.integers(1, 400, 20_000) * 0.02)
    wall = dataclasses.replace(s.wall, episode_s=rng.integers(1, 90, 500) * 0.02,
                               episode_a_m=rng.uniform(1e-6, 2e-5, 500),
                               gap_s=rng.integers(1, 300, 499) * 0.02)
    return dataclasses.replace(s, pairs=pairs, wall=wall, network=net)


def _as_version_1(obj: dict) -> dict:
    """The JSON object the writer of version 1 made of the same record: lists of numbers, and
    the network as an npz (indices as uint16, as it compacted them) in base64."""
    import base64
    import io

    from reduced.network import (_FIELDS, _IMPACT_FIELDS, _PATH_FIELDS, _array,
                                 network_from_text)
    from reduced.packing import FLOATS_ENCODING, unpack_floats

    def lists(x):
        if isinstance(x, dict) and x.get("encoding") == FLOATS_ENCODING:
            return unpack_floats(x).tolist()
        return {k: lists(v) for k, v in x.items()} if isinstance(x, dict) else x

    out = {k: lists(v) for k, v in obj.items() if k != "network"}
    out["schema_version"] = 1
    net = network_from_text(obj["network"])
    arrays = {}
    for k in _FIELDS + _PATH_FIELDS + _IMPACT_FIELDS:
        a = _array(net, k)
        small = a.dtype.kind == "i" and k not in ("imp_kind",)
        arrays[k] = a.astype(np.uint16) if small else a
    buf = io.BytesIO()
    np.savez_compressed(buf, **arrays)
    out["network"] = {k: v for k, v in obj["network"].items()
                      if k in ("frame_dt_s", "n_frames", "n_beads", "gas_cutoff_m", "impacts")}
    out["network"].update(encoding="npz+base64",
                          arrays=base64.b64encode(buf.getvalue()).decode("ascii"))
    return out


def test_long_arrays_are_packed_and_read_back_bit_for_bit(tmp_path):
    s = _long_stats(paper_scene())
    p = write_statistics(s, tmp_path / "v2.json")
    obj = json.loads(p.read_text())
    assert obj["schema_version"] == 2
    assert obj["pairs"]["lifetime_s"]["encoding"] == "f8+xz+base85"
    assert isinstance(obj["caps"]["episode_s"], list)  # short: stays readable
    back = read_statistics(p)
    for a, b in ((s.pairs.lifetime_s, back.pairs.lifetime_s), (s.pairs.a_m, back.pairs.a_m),
                 (s.wall.episode_s, back.wall.episode_s), (s.wall.gap_s, back.wall.gap_s),
                 (s.wall.episode_a_m, back.wall.episode_a_m)):
        assert a.tobytes() == b.tobytes()
    _assert_same_records(s.network, back.network)
    # 20,000 lifetimes of 400 distinct values: under 1.5 bytes each (as JSON text: ~5)
    assert len(json.dumps(obj["pairs"]["lifetime_s"])) < 1.5 * 20_000


def test_a_version_1_file_reads_as_it_did(tmp_path):
    s = _long_stats(paper_scene())
    new = json.loads(write_statistics(s, tmp_path / "v2.json").read_text())
    old = tmp_path / "v1.json"
    old.write_text(json.dumps(_as_version_1(new)))
    a, b = read_statistics(old), read_statistics(tmp_path / "v2.json")
    for x, y in ((a.pairs, b.pairs), (a.wall, b.wall), (a.caps, b.caps)):
        for f in dataclasses.fields(x):
            np.testing.assert_array_equal(getattr(x, f.name), getattr(y, f.name))
    _assert_same_records(a.network, b.network)
    assert a.mechanics == b.mechanics and a.provenance == b.provenance


def test_rewriting_a_file_keeps_the_record_and_refuses_a_broken_one(tmp_path, capsys):
    from coupling.statistics.file import main

    s = _long_stats(paper_scene())
    new = json.loads(write_statistics(s, tmp_path / "v2.json").read_text())
    old = tmp_path / "v1.json"
    old.write_text(json.dumps(_as_version_1(new)))
    assert main([str(old), str(tmp_path / "again.json")]) == 0
    back = read_statistics(tmp_path / "again.json")
    _assert_same_records(s.network, back.network)  # already rounded: unchanged
    np.testing.assert_array_equal(back.pairs.lifetime_s, s.pairs.lifetime_s)
    assert "rewritten in schema version 2" in back.provenance["recoded"]
    broken = tmp_path / "broken.json"
    broken.write_text(old.read_text()[:1000])
    capsys.readouterr()
    assert main([str(broken), str(tmp_path / "x.json")]) == 2
    err = capsys.readouterr().err
    assert err.startswith(str(broken)) and err.count("\n") == 1
    assert not (tmp_path / "x.json").exists()
