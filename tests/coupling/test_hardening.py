"""Hardening (issue 21): no code from a file, no unit misread, every bad input exit 2 with one
line, no output over an input, outputs checked up front, runs sized before they allocate,
terminal escapes escaped, physical guardrails (issue 18 item 3).

In-process (the loader, the readers, the size checks), except the few end-to-end cases marked
so; the signal tests are in tests/cli/test_signals.py.
"""
from __future__ import annotations

import base64
import io
import json
import math
import os
import subprocess
import sys
import zipfile
from pathlib import Path

import numpy as np
import pytest

from coupling.errors import InputError
from coupling.scene.load import load
from coupling.scene.schema import BAD_CATEGORIES, SCHEMA, TableArray

ROOT = Path(__file__).resolve().parents[2]
PAPER = ROOT / "scenes" / "paper_drum.toml"
STATS = ROOT / "scenes" / "paper_drum.stats.json"
SMALL_STATS = ROOT / "scenes" / "validate_small.stats.json"


def lyodrum(*args, timeout=300):
    p = subprocess.run([sys.executable, "-m", "cli", *map(str, args)], capture_output=True,
                       text=True, timeout=timeout, cwd=ROOT)
    return p.returncode, p.stdout, p.stderr


def refused(overrides, *words, path=PAPER) -> InputError:
    with pytest.raises(InputError) as e:
        load(path, overrides)
    text = str(e.value)
    assert "\n" not in text
    for w in words:
        assert w in text, text
    return e.value


# ------------------------------------------------------------------ the schema battery
def _leaves(schema=SCHEMA, prefix=""):
    for name, node in schema.items():
        if isinstance(node, dict):
            yield from _leaves(node, prefix + name + ".")
        elif isinstance(node, TableArray):
            yield from _leaves(node.schema, prefix + name + ".")
        else:
            yield prefix + name, node


def _battery():
    """(key, category, --set items, the key the error must name) for every key of the schema
    and every category of bad value its reader names (`Key.bad_values`)."""
    out = []
    for key, node in _leaves():
        for category, text in node.bad_values().items():
            if key.startswith("beads.at."):  # one placed bead; the bad field in its table
                field = key.rsplit(".", 1)[1]
                entry = (f"position = {text}" if field == "position"
                         else f'position = ["0 mm", "-40 mm", "0 mm"], {field} = {text}')
                out.append((key, category, ["beads.count=1", f"beads.at=[{{{entry}}}]"],
                            f"beads.at[0].{field}"))
            elif key.startswith("process.recipe."):  # one recipe row; the bad field in it
                field = key.rsplit(".", 1)[1]
                row = {"time": '"0 h"', "wall_temperature": '"20 degC"',
                       "pressure": '"0.5 mbar"', field: text}
                entry = ", ".join(f"{k} = {v}" for k, v in row.items())
                # (the row's bad value is refused as it is read, before the recipe is set
                # against the scene's own wall temperature and pressure)
                out.append((key, category, [f"process.recipe=[{{{entry}}}]"],
                            f"process.recipe[0].{field}"))
            else:
                out.append((key, category, [f"{key}={text}"], key))
    return out


BATTERY = _battery()


def test_every_schema_key_names_a_bad_value_of_each_category():
    """A key added to the schema is covered by the battery without a test of its own; a reader
    that names no bad values fails here."""
    for key, node in _leaves():
        assert set(node.bad_values()) == set(BAD_CATEGORIES), key
    assert len(BATTERY) == 3 * len(list(_leaves()))


def test_the_battery_refuses_every_bad_value_in_one_line_naming_the_key():
    failures = []
    for key, category, overrides, name in BATTERY:
        try:
            load(PAPER, overrides)
        except InputError as exc:
            text = str(exc)
            if name not in exc.keys or "\n" in text or not text.startswith(str(PAPER)):
                failures.append(f"{key} [{category}]: {text}")
        else:
            failures.append(f"{key} [{category}]: accepted {overrides}")
    assert not failures, "\n".join(failures)


@pytest.mark.parametrize("key", ["drum.speed", "material.porosity", "reduced.replicates"])
def test_the_battery_end_to_end_exits_2_with_one_line(key):
    for k, category, overrides, name in BATTERY:
        if k != key:
            continue
        args = [a for o in overrides for a in ("--set", o)]
        rc, out, err = lyodrum("estimate", PAPER, *args)
        assert (rc, out) == (2, ""), (category, err)
        assert len(err.strip().splitlines()) == 1 and name in err and "Traceback" not in err


# ------------------------------------------------------------------ units (item 2)
def test_a_temperature_in_a_compound_unit_is_a_step_kelvin_and_celsius_alike():
    a = load(PAPER, ["drum.conductivity=16 W/m/degC", "material.dry_conductivity=0.24 W/m/degC",
                     "material.dry_heat_capacity=1674 J/kg/degC",
                     "material.desorption_slope=0.001 1/degC"])
    b = load(PAPER)
    assert a.drum.conductivity == b.drum.conductivity == 16.0
    assert a.material.dry_conductivity == b.material.dry_conductivity == 0.24
    assert a.material.dry_heat_capacity == b.material.dry_heat_capacity == 1674.0
    assert a.material.desorption_slope == b.material.desorption_slope == 0.001
    assert load(PAPER, ["material.dry_heat_capacity=1674 J/(kg*degC)"]).material.dry_heat_capacity == 1674.0


def test_a_difference_where_a_temperature_is_meant_is_refused():
    refused(["drum.wall_temperature=20 delta_degC"], "drum.wall_temperature",
            "a temperature difference, not a temperature")
    refused(["beads.initial_temperature=-40 delta_degC"], "beads.initial_temperature")
    # and the other way round, as before
    refused(["indicators.temperature_rise=1 degC"], "a temperature, not a difference")
    assert load(PAPER, ["indicators.temperature_rise=1 delta_degC"]).indicators.temperature_rise == 1.0


@pytest.mark.parametrize("text", ["9**9**9 mm", "9**9**7 mm", "1 mm**9**9**9", "2^3^4 mm",
                                  "1 mm^99", "(9**9)**9 mm"])
def test_exponent_expressions_are_refused_before_pint_evaluates_them(text):
    refused([f"drum.diameter={text}"], "drum.diameter")


def test_every_unit_path_reads_the_same_rules():
    from coupling.scene.units import parse_duration

    assert parse_duration("10s", "--every") == 10.0
    with pytest.raises(InputError, match="--every.*exponent"):
        parse_duration("9**9**9 s", "--every")
    with pytest.raises(InputError, match="--duration.*finite"):
        parse_duration("1e400 s", "--duration")
    # sweep values are --set values of their points
    from coupling.scene.load import sweep_axes

    (key, values), = sweep_axes(PAPER, ["material.dry_conductivity=0.24 W/m/degC,0.3 W/m/degC"])
    assert load(PAPER, [f"{key}={values[0]}"]).material.dry_conductivity == 0.24


# ------------------------------------------------------------------ TOML and text (item 5, 8)
@pytest.mark.parametrize("text", ["x = " + "[" * 3000 + "]" * 3000,
                                  "x = " + "{a = " * 2000 + "1" + "}" * 2000])
def test_deeply_nested_toml_is_one_line_not_a_recursion_error(tmp_path, text):
    from coupling.scene.load import loads

    p = tmp_path / "deep.toml"
    p.write_text(text)
    with pytest.raises(InputError, match="nested too deep"):
        load(p)
    with pytest.raises(InputError, match="nested too deep"):
        loads(text, p)
    with pytest.raises(InputError, match="nested too deep"):
        load(PAPER, ["name=" + "[" * 3000 + "]" * 3000])


def test_a_nested_value_is_shown_short():
    e = refused(["name=" + "[" * 200 + "]" * 200], "name", "expected a string")
    assert len(str(e)) < 300


def test_terminal_escapes_in_names_and_keys_are_printed_escaped(tmp_path):
    from coupling.errors import printable
    from coupling.output.summary_text import estimate_summary

    text = PAPER.read_text().replace('name = "paper-drum"', 'name = "a\\u001b[2Jb\\u009bc\\u202ed"')
    text = text.replace("[drum]", '[drum]\n"x\\u001b]0;pwned\\u0007" = 1', 1)
    p = tmp_path / "esc.toml"
    p.write_text(text)
    e = refused([], path=p)
    assert "\x1b" not in str(e) and "\x07" not in str(e) and "\\x1b]0;pwned\\x07" in str(e)
    line = estimate_summary({"name": "a\x1b[2Jb\x9bc\u202ed", "notes": ["x\x1b[31m"]})
    assert not any(ch in line for ch in "\x1b\x9b\u202e")
    assert "a\\x1b[2Jb\\x9bc\\u202ed" in line
    assert printable("°C é µm") == "°C é µm"
    rc, out, err = lyodrum("estimate", p, "--json")  # end to end: the unknown key, escaped
    assert rc == 2 and "\x1b" not in err and "\\x1b" in err


# ------------------------------------------------------------------ statistics files (item 3)
def _edited_stats(tmp_path, edit, source=SMALL_STATS):
    obj = json.loads(source.read_text())
    edit(obj)
    p = tmp_path / "edited.stats.json"
    p.write_text(json.dumps(obj))
    return p


def _npz_b64(**arrays) -> str:
    buf = io.BytesIO()
    np.savez_compressed(buf, **arrays)
    return base64.b64encode(buf.getvalue()).decode("ascii")


def _network_members(obj) -> dict:
    raw = base64.b64decode(obj["network"]["arrays"])
    with np.load(io.BytesIO(raw)) as z:
        return {k: z[k] for k in z.files}


def _corrupt_deflate(obj):
    raw = bytearray(base64.b64decode(obj["network"]["arrays"]))
    with zipfile.ZipFile(io.BytesIO(bytes(raw))) as z:
        info = z.getinfo("wall_g.npy")
    start = info.header_offset + 30 + len(info.filename) + len(info.extra)
    for k in range(start + 10, start + 60):
        raw[k] ^= 0x5A
    obj["network"]["arrays"] = base64.b64encode(bytes(raw)).decode("ascii")


def _member(obj, name, value):
    members = _network_members(obj)
    members[name] = value
    obj["network"]["arrays"] = _npz_b64(**members)


STATISTICS_CASES = [
    ("negative-episode", lambda o: o["wall"]["episode_s"].__setitem__(0, -1.0), "wall.episode_s"),
    ("negative-gap", lambda o: o["wall"].__setitem__("gap_s", [-v for v in o["wall"]["gap_s"]]),
     "wall.gap_s"),
    ("null-contact-fraction", lambda o: o["wall"].__setitem__("contact_fraction", None),
     "wall.contact_fraction"),
    ("contact-fraction-above-1", lambda o: o["caps"].__setitem__("contact_fraction", 1.5),
     "caps.contact_fraction"),
    ("huge-coordination", lambda o: o["pairs"].__setitem__("coordination_number", 1e308),
     "pairs.coordination_number"),
    ("radius-beyond-the-bead", lambda o: o["pairs"]["a_m"].__setitem__(3, 1.0), "pairs.a_m"),
    ("negative-mean-radius", lambda o: o["wall"].__setitem__("mean_a_m", -1e-6), "wall.mean_a_m"),
    ("null-in-an-array", lambda o: o["pairs"]["lifetime_s"].__setitem__(0, None), "pairs.lifetime_s"),
    ("string-in-an-array", lambda o: o["wall"]["episode_a_m"].__setitem__(0, "x"),
     "wall.episode_a_m"),
    ("negative-sampling-interval", lambda o: o.__setitem__("sampling_interval_s", -0.02),
     "sampling_interval_s"),
    ("negative-variance-rate", lambda o: o["wall"].__setitem__("exposure_variance_rate", -1.0),
     "wall.exposure_variance_rate"),
    ("mechanics-not-a-number", lambda o: o["mechanics"].__setitem__("drum.speed", "fast"),
     "mechanics.drum.speed"),
    ("mechanics-bool-not-bool", lambda o: o["mechanics"].__setitem__("effects.gravity", 1),
     "mechanics.effects.gravity"),
    ("provenance-rate", lambda o: o["provenance"]["dem"].__setitem__("particle_steps_per_s", -5),
     "provenance.dem.particle_steps_per_s"),
    ("network-corrupt-deflate", _corrupt_deflate, "network.wall_g"),
    ("network-member-not-an-array", lambda o: _member(o, "wall_f0", np.array(["a", "b"])),
     "network.wall_f0"),
    ("network-member-2d", lambda o: _member(o, "pair_i", np.zeros((2, 2), np.int32)),
     "network.pair_i"),
    ("network-float-indices", lambda o: _member(o, "wall_bead", np.zeros(3)), "network.wall_bead"),
    ("network-huge", lambda o: o["network"].__setitem__("n_frames", 10**12), "network.n_frames"),
    ("network-other-bead-count", lambda o: o["mechanics"].__setitem__("beads.count", 99),
     "network.n_beads"),
    ("network-other-interval", lambda o: o["network"].__setitem__("frame_dt_s", 0.04),
     "network.frame_dt_s"),
]


@pytest.mark.parametrize("edit, key", [pytest.param(e, k, id=n) for n, e, k in STATISTICS_CASES])
def test_a_malformed_statistics_file_names_the_file_and_the_field(tmp_path, edit, key):
    from coupling.statistics.file import read_statistics

    p = _edited_stats(tmp_path, edit)
    with pytest.raises(InputError) as e:
        read_statistics(p)
    assert str(e.value).startswith(str(p)) and "\n" not in str(e.value)
    assert key in e.value.keys, str(e.value)


def _listed(value) -> list:
    """A file's array as a list of numbers (version 2 packs the long ones)."""
    from reduced.packing import unpack_floats

    return unpack_floats(value).tolist() if isinstance(value, dict) else value


def test_negative_episode_lengths_exit_2_end_to_end(tmp_path):
    """Issue 21 item 3: these gave exit 0 and a drying end half the true one."""
    p = _edited_stats(tmp_path, lambda o: o["wall"].__setitem__(
        "episode_s", [-v for v in _listed(o["wall"]["episode_s"])]), source=STATS)
    scene = tmp_path / "s.toml"
    scene.write_text(PAPER.read_text().replace('"paper_drum.stats.json"', f'"{p.name}"'))
    rc, out, err = lyodrum("estimate", scene)
    first = _listed(json.loads(STATS.read_text())["wall"]["episode_s"])[0]
    assert rc == 2 and err.strip() == (f"{p}: wall.episode_s: entry 0 = {-first:g} "
                                       "is out of range: must be above 0")


def _flip(text: str, at: int) -> str:
    return text[:at] + ("0" if text[at] != "0" else "1") + text[at + 1:]


PACKED_CASES = [  # version 2 (the paper file): packed arrays and the network's streams
    ("packed-array-truncated", lambda o: o["pairs"]["lifetime_s"].__setitem__(
        "data", o["pairs"]["lifetime_s"]["data"][:-50]), "pairs.lifetime_s"),
    ("packed-array-corrupt", lambda o: o["wall"]["gap_s"].__setitem__(
        "data", _flip(o["wall"]["gap_s"]["data"], 100)), "wall.gap_s"),
    ("packed-array-length", lambda o: o["caps"]["episode_s"].__setitem__("n", 3), "caps.episode_s"),
    ("packed-array-negative", lambda o: o["wall"].__setitem__("episode_s", __import__(
        "reduced.packing").packing.pack_floats(-np.ones(100))), "wall.episode_s"),
    ("network-stream-missing", lambda o: o["network"].__setitem__(
        "members", [m for m in o["network"]["members"] if m[0] != "pair_gap"]), "network.arrays"),
    ("network-stream-corrupt", lambda o: o["network"].__setitem__(
        "arrays", _flip(o["network"]["arrays"], 5000)), "network.arrays"),
    ("network-stream-type", lambda o: o["network"]["members"][0].__setitem__(1, "<f8"),
     "network.arrays"),
]


@pytest.mark.parametrize("edit, key", [pytest.param(e, k, id=n) for n, e, k in PACKED_CASES])
def test_a_malformed_packed_statistics_file_names_the_file_and_the_field(tmp_path, edit, key):
    from coupling.statistics.file import read_statistics

    p = _edited_stats(tmp_path, edit, source=STATS)
    with pytest.raises(InputError) as e:
        read_statistics(p)
    assert str(e.value).startswith(str(p)) and "\n" not in str(e.value)
    assert key in e.value.keys, str(e.value)


def test_the_shipped_statistics_files_and_the_geometric_estimate_read(tmp_path):
    from coupling.statistics.provisional import provisional_statistics
    from coupling.statistics.file import read_statistics, write_statistics

    for name in ("paper_drum", "validate_small", "validate_soft"):
        s = read_statistics(ROOT / "scenes" / f"{name}.stats.json")
        assert s.network is not None and s.network.n_beads == s.mechanics["beads.count"]
    geo = read_statistics(write_statistics(provisional_statistics(load(PAPER)),
                                           tmp_path / "geo.stats.json"))
    assert geo.provisional and geo.sampling_interval_s == 0.0  # not sampled


# ------------------------------------------------------------------ checkpoints (item 1)
def test_a_planted_pickle_is_never_unpickled(tmp_path):
    """A checkpoint.pkl planted in --out ran code as the user who resumed (issue 21 item 1)."""
    import pickle

    marker = tmp_path / "pwned"

    class Payload:
        def __reduce__(self):
            return (os.system, (f"touch {marker}",))

    out = tmp_path / "run"
    out.mkdir()
    (out / "checkpoint.pkl").write_bytes(pickle.dumps(Payload()))
    rc, stdout, err = lyodrum("dem", PAPER, "--out", out, "--resume", "--duration", "0.1 s",
                              "--set", "beads.count=20", "--set", "drum.diameter=40 mm",
                              "--set", "drum.length=20 mm")
    assert not marker.exists()
    assert rc == 2 and len(err.strip().splitlines()) == 1, err
    assert err.startswith(str(out / "checkpoint.pkl")) and "is not read" in err


def _checkpoint(tmp_path):
    from dem.checkpoint import save_checkpoint

    state = {"beads.x": np.arange(6.0).reshape(2, 3), "step": 7, "t0": 0.0, "f": 1e-5,
             "nan": float("nan"), "s": np.float32(2.5), "t": (1, None, [np.int64(3)]),
             "big": 2**70}
    save_checkpoint(tmp_path, key={"scene_digest": "d", "duration_s": 0.1, "overrides": ["a=1"]},
                    step=7, state=state, observers={"flow": {"rows": [(0.1, 2.0)]}},
                    extra={"fill": {"settled": True}})
    return tmp_path / "checkpoint.npz", state


def test_a_checkpoint_round_trips_every_type_exactly(tmp_path):
    from dem.checkpoint import load_checkpoint

    path, state = _checkpoint(tmp_path)
    p = load_checkpoint(tmp_path, {"scene_digest": "d", "duration_s": 0.1, "overrides": ["a=1"]})
    s = p["state"]
    assert np.array_equal(s["beads.x"], state["beads.x"]) and s["beads.x"].dtype == np.float64
    assert s["step"] == 7 and s["f"] == 1e-5 and math.isnan(s["nan"]) and s["big"] == 2**70
    assert type(s["s"]) is np.float32 and s["s"] == np.float32(2.5)
    assert s["t"][0] == 1 and s["t"][1] is None and type(s["t"][2][0]) is np.int64
    assert p["observers"]["flow"]["rows"] == [(0.1, 2.0)] and p["extra"]["fill"]["settled"] is True
    with np.load(path, allow_pickle=False) as z:  # nothing in it needs pickle
        assert all(z[k].dtype.kind in "biuf" for k in z.files)


def _rewrite_member(path, name, value):
    with np.load(path, allow_pickle=True) as z:
        members = {k: z[k] for k in z.files}
    members[name] = value
    with open(path, "wb") as f:
        np.savez(f, **members)


@pytest.mark.parametrize("tamper, words", [
    (lambda p: p.write_bytes(p.read_bytes()[:200]), "not a checkpoint of lyodrum"),
    (lambda p: _rewrite_member(p, "a0", np.array([{"x": 1}], dtype=object)), "not a checkpoint"),
    (lambda p: _rewrite_member(p, "a0", np.zeros((3, 3))), "is not what its meta records"),
    (lambda p: _rewrite_member(p, "a9", np.zeros(3)), "members are not the ones"),
    (lambda p: _rewrite_member(p, "meta", np.frombuffer(b'{"format": 1}', np.uint8)), "format 1"),
    (lambda p: p.write_bytes(b"\x80\x04K\x01."), "not a checkpoint"),  # a pickle named .npz
])
def test_a_corrupt_or_planted_checkpoint_is_refused_naming_the_file(tmp_path, tamper, words):
    from dem.checkpoint import CheckpointInvalid, load_checkpoint

    path, _ = _checkpoint(tmp_path)
    tamper(path)
    with pytest.raises(CheckpointInvalid) as e:
        load_checkpoint(tmp_path, {"scene_digest": "d"})
    assert e.value.path == path and words in e.value.reason


def test_a_state_of_another_bead_count_or_dtype_is_refused_before_the_kernels_see_it():
    """The compiled kernels do not check bounds: a resumed state's shapes and dtypes are
    checked against the scene first."""
    from dem.state import BeadState, ContactState, as_dict, check_dict

    d = as_dict(BeadState.create(np.zeros((3, 3)), radius=0.0025, mass=1e-4),
                ContactState.empty(3))
    d.update(step=0, t0=0.0, dt=1e-5, version=1)
    check_dict(d, 3)
    with pytest.raises(ValueError, match="beads.x is float64 of shape"):
        check_dict(d, 4)
    with pytest.raises(ValueError, match="beads.mass is float32"):
        check_dict({**d, "beads.mass": d["beads.mass"].astype(np.float32)}, 3)
    with pytest.raises(ValueError, match="lacks contacts.wall_xi"):
        check_dict({k: v for k, v in d.items() if k != "contacts.wall_xi"}, 3)


# ------------------------------------------------------------------ outputs (items 6, 7)
def test_an_output_over_an_input_or_another_output_is_refused(tmp_path, capsys):
    from cli.main import main

    link = tmp_path / "link.toml"
    link.symlink_to(PAPER)
    for argv, words in [
        (["estimate", str(PAPER), "--plot", str(link)], "--plot: is the scene"),
        (["estimate", str(PAPER), "--timeseries", str(tmp_path / "t.csv"), "--beads-out",
          str(tmp_path / "t.csv")], "--timeseries, --beads-out: the same file"),
        (["estimate", str(PAPER), "--record", str(STATS)], "--record: is the statistics file"),
        (["dem", str(PAPER), "--out", str(tmp_path / "d"), "--record",
          str(tmp_path / "d" / "summary.json")], "the same file for two outputs"),
        (["accuracy", str(PAPER), "--plot", str(tmp_path / "a.csv"), "--out",
          str(tmp_path / "a.csv")], "the same file"),
        (["sweep", str(PAPER), "--set", "drum.speed=3 rpm", "--out", str(link)], "is the scene"),
        (["calibrate", str(PAPER), "--out", str(link)], "--out: is the scene"),
    ]:
        assert main(argv) == 2, argv
        err = capsys.readouterr().err
        assert words in err and len(err.strip().splitlines()) == 1, err
    assert PAPER.read_text().startswith("#")  # not overwritten


def test_an_output_that_cannot_be_created_is_refused_up_front(tmp_path, monkeypatch, capsys):
    """A directory that passes the permission check (root passes every one) but takes no file:
    refused before the run, not after it."""
    import tempfile

    from cli.main import main
    from coupling.output import tables

    real = tempfile.mkstemp

    def read_only(*a, dir=None, **k):
        if dir is not None and Path(dir) == tmp_path / "ro":
            raise OSError(30, "Read-only file system")
        return real(*a, dir=dir, **k)

    (tmp_path / "ro").mkdir()
    monkeypatch.setattr(tables.tempfile, "mkstemp", read_only)
    assert main(["estimate", str(PAPER), "--plot", str(tmp_path / "ro" / "p.png")]) == 2
    err = capsys.readouterr().err
    assert "--plot: cannot be written" in err and "Read-only file system" in err


def test_validate_refuses_a_budget_below_its_calibration_before_calibrating(capsys):
    from cli.main import main

    assert main(["validate", str(PAPER), "--budget", "1 ms"]) == 2
    err = capsys.readouterr().err
    assert err.startswith("--budget: 0.001 s is less than the ~") and "calibration" in err
    assert len(err.strip().splitlines()) == 1


# ------------------------------------------------------------------ sizes (item 5)
@pytest.mark.parametrize("argv, words", [
    (["--set", "process.duration=1e300 s"], "process.duration: steps of"),
    (["--set", "reduced.time_step=1e-300 s"], "reduced.time_step, process.duration"),
    (["--set", "reduced.replicates=1e9"], "reduced.replicates, reduced.beads"),
    (["--set", "reduced.contacts.model=constant", "--set", "reduced.time_step=1e-6 s"],
     "bead-steps"),
])
def test_a_run_that_cannot_fit_is_refused_with_its_numbers_before_it_allocates(argv, words,
                                                                               capsys):
    from cli.main import main

    assert main(["estimate", str(PAPER), *argv]) == 2
    err = capsys.readouterr().err
    assert words in err and len(err.strip().splitlines()) == 1, err
    assert "memory" in err or "bead-steps" in err


def test_the_bed_average_model_refuses_a_table_of_too_many_rows(capsys):
    from cli.main import main

    assert main(["estimate", str(PAPER), "--model", "penetration", "--every", "1 ns"]) == 2
    err = capsys.readouterr().err
    assert err.startswith("--every: one row every 1e-09 s over 1.44e+06 s is 1.44e+15 rows")


def test_a_huge_drum_or_step_count_in_the_dem_is_refused_with_its_numbers(tmp_path, capsys):
    from cli.main import main

    out = tmp_path / "d"
    assert main(["dem", str(PAPER), "--out", str(out), "--set", "drum.diameter=1e308 m"]) == 2
    assert "cells of the DEM's neighbour grid" in capsys.readouterr().err
    assert main(["dem", str(PAPER), "--out", str(out), "--duration", "1e300 s"]) == 2
    assert "--duration: " in capsys.readouterr().err
    assert main(["dem", str(PAPER), "--out", str(out), "--set", "dem.time_step=1e-300 s",
                 "--duration", "1 s"]) == 2
    assert "dem.time_step: " in capsys.readouterr().err
    assert main(["dem", str(PAPER), "--out", str(out), "--duration", "1 s",
                 "--trajectory-every", "1 ns"]) == 2
    assert "--trajectory-every" in capsys.readouterr().err
    assert main(["calibrate", str(PAPER), "--out", str(tmp_path / "s.json"), "--duration",
                 "1e9 s"]) == 2
    assert "--duration" in capsys.readouterr().err
    assert not out.exists() and not (tmp_path / "s.json").exists()


def test_a_sweep_grid_too_large_is_refused_before_it_is_built(tmp_path, capsys):
    from cli.main import main

    values = ",".join(f"{k} rpm" for k in range(1, 201))
    items = [f"drum.speed={values}", f"beads.seed={','.join(map(str, range(200)))}",
             f"beads.count={','.join(map(str, range(1, 201)))}",
             f"reduced.replicates={','.join(map(str, range(1, 201)))}"]
    argv = ["sweep", str(PAPER), "--out", str(tmp_path / "s.csv")]
    for item in items:
        argv += ["--set", item]
    assert main(argv) == 2
    err = capsys.readouterr().err
    assert "1.6e+09 points" in err and len(err.strip().splitlines()) == 1
    assert main(["sweep", str(PAPER), "--set", "drum.speed=3 rpm", "--out",
                 str(tmp_path / "s.csv"), "--workers", "100000"]) == 2
    assert capsys.readouterr().err.startswith("--workers: 100000 local worker processes")


# ------------------------------------------------------------------ guardrails (issue 18.3)
def test_physically_impossible_beads_are_refused():
    refused(["beads.diameter=2 mm"], "beads.dry_mass, beads.diameter", "dry density of 1.516e+04")
    refused(["beads.dry_mass=500 mg"], "dry density of 7639")
    refused(["beads.dry_mass=1 mg"], "outside 200-3000 kg/m3")
    refused(["beads.initial_water_content=0.6"], "beads.initial_water_content",
            "material.porosity", "does not fit their pores", "at most 0.3504 kg/kg")
    refused(["beads.dry_mass=1e308 kg"], "beads.dry_mass")  # judgement case: refused, no warning


def test_the_shipped_scenes_hold_physical_beads():
    """The paper's 63.5 mg of 5 mm beads with 0.33 kg/kg of ice: 970 kg/m3; the ice fills
    1.03 x the dry pores (ice is 9 % more voluminous than the water that filled them: 0.94 x as
    liquid), which is allowed."""
    for name in ("paper_drum", "validate_small", "validate_soft"):
        sc = load(ROOT / "scenes" / f"{name}.toml")
        v = math.pi / 6 * sc.beads.diameter**3
        assert 200 <= sc.beads.dry_mass / v <= 3000
        ice = sc.beads.dry_mass * sc.beads.initial_water_content / sc.material.ice_density
        assert 1.0 < ice / (sc.material.porosity * v) < 1.09


def test_a_pinned_sublimation_temperature_off_the_pressure_warns_once():
    sc = load(PAPER)
    assert len(sc.notes) == 1 and "pinned 0.63 K from the equilibrium at" in sc.notes[0]
    assert load(PAPER, ["process.sublimation_temperature=auto"]).notes == ()
    assert load(PAPER, ["process.sublimation_temperature=-27.3 degC"]).notes == ()
    assert "pinned 6.4 K" in load(PAPER, ["process.pressure=1 mbar"]).notes[0]
    refused(["process.sublimation_temperature=10 degC"], "above water's triple point")


def test_the_warning_is_in_the_estimate_notes_and_on_stderr_once():
    rc, out, err = lyodrum("estimate", PAPER, "--json", "--set", "beads.count=50",
                           "--set", "reduced.contacts.model=constant",
                           "--set", "reduced.replicates=2")
    assert rc == 0, err
    notes = json.loads(out)["notes"]
    assert any("pinned 0.63 K" in n for n in notes)
    assert err.count("pinned 0.63 K") == 1


# ------------------------------------------------------------------ library warnings (item 9)
def test_a_library_warning_is_one_line_without_source(capsys):
    import warnings

    from cli.main import _one_line_warnings

    with warnings.catch_warnings():
        warnings.simplefilter("always")
        _one_line_warnings()
        np.mean(np.zeros(0))
        np.mean(np.zeros(0))
    err = capsys.readouterr().err
    assert err.splitlines()[0] == "lyodrum: warning (numpy): Mean of empty slice"
    assert err.count("Mean of empty slice") == 1 and "np.mean" not in err
