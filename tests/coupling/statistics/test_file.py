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
from reduced.statistics_record import (SCHEMA_VERSION, ContactStatistics, EpisodeStatistics,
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
    obj["schema_version"] = SCHEMA_VERSION + 1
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

