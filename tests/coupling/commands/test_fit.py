"""`lyodrum fit` (coupling.commands.fit) through `cli.main.main`: every bad input exits 2 with
one line naming the file, option or key, before any model runs and without writing a file; one
real fit of a cheap scene (40 beads, 2 replicates, the constant contact model) on synthetic data
writes the JSON, FITTED.toml and the plot, and `estimate` on FITTED.toml carries the parameter
interval."""
from __future__ import annotations

import contextlib
import io
import json
import math
import shutil

import numpy as np
import pandas as pd
import pytest

from cli.main import main
from tests.common import PAPER, set_options

GOOD = "time_s,T_mean_C,T_mean_C_sd,X_mean\n0,-40,0.5,0.33\n600,-30,0.5,0.25\n1200,-20,0.5,\n"
RADIATION = ["effects.radiation=true"]


def run(capsys, *argv):
    rc = main([str(a) for a in argv])
    out, err = capsys.readouterr()
    return rc, out, err


@pytest.fixture
def files(tmp_path, monkeypatch):
    """A good data file; the model cannot run (bad input must be refused before it does)."""
    def no_model(*_a, **_k):
        raise AssertionError("the model ran on bad input")

    monkeypatch.setattr("coupling.fit.model.ModelCurves.__post_init__", no_model)
    monkeypatch.setattr("coupling.fit.model.ModelCurves.table", no_model)
    data = tmp_path / "data.csv"
    data.write_text(GOOD)
    return tmp_path, data


def refused(capsys, tmp_path, argv, *words):
    """Exit 2, one line on stderr with `words`, nothing on stdout, no file written."""
    before = sorted(p.name for p in tmp_path.iterdir())
    rc, out, err = run(capsys, *argv)
    assert rc == 2, err
    assert out == ""
    assert err.endswith("\n") and err.count("\n") == 1, err
    for w in words:
        assert str(w) in err, err
    assert sorted(p.name for p in tmp_path.iterdir()) == before  # no --out, --plot, nor probe
    return err


def fit_argv(data, tmp_path, free=("drum.emissivity=0.1:1",), sets=RADIATION, extra=()):
    return ["fit", PAPER, "--data", data, *[a for f in free for a in ("--free", f)],
            "--out", tmp_path / "F.toml", "--plot", tmp_path / "F.png", *set_options(sets), *extra]


@pytest.mark.parametrize("text, words", [
    ("t,T_mean_C\n0,1\n", ("time_s", "no time_s column")),
    ("time_s,T_bed\n0,1\n", ("T_bed", "unknown column")),
    ("time_s,T_mean_C,X_mean\n0,,0.3\n10,,0.2\n", ("T_mean_C", "holds no value")),
    ("time_s,T_mean_C\n0,1\n10,2\n10,3\n", ("time_s", "row 3", "times must increase")),
    ("time_s,T_mean_C\n0,1\n10,2\n5,3\n", ("time_s", "row 3", "times must increase")),
    ("time_s,T_mean_C\n-5,1\n10,2\n", ("time_s", "negative time")),
    ("time_s,T_mean_C\n0,1\n10,abc\n", ("T_mean_C", "row 2", "'abc' is not a number")),
    ("time_s,T_mean_C,T_mean_C_sd\n0,1,0.5\n10,2,-1\n", ("T_mean_C_sd", "row 2", "not positive")),
    ("time_s,T_mean_C,T_mean_C_sd\n0,1,0\n10,2,1\n", ("T_mean_C_sd", "row 1", "not positive")),
    ("time_s,T_mean_C,T_mean_C_sd\n0,1,0.5\n10,2,\n", ("T_mean_C_sd", "row 2", "missing")),
    ("time_s,T_mean_C,X_mean_sd\n0,1,0.1\n", ("X_mean_sd", "without its column X_mean")),
    ("time_s,X_mean,X_mean\n0,0.3,0.3\n", ("X_mean", "given twice")),
    ("time_s,T_mean_C\n", ("no rows",)),
], ids=["no-time", "unknown", "empty-column", "equal-times", "decreasing", "negative-time", "abc",
        "sd-negative", "sd-zero", "sd-missing", "sd-without-base", "duplicate", "no-rows"])
def test_bad_data(capsys, files, text, words):
    tmp_path, data = files
    data.write_text(text)
    refused(capsys, tmp_path, fit_argv(data, tmp_path), data, *words)


def test_bad_data_files(capsys, files):
    tmp_path, data = files
    other = tmp_path / "data.txt"
    other.write_text(GOOD)
    refused(capsys, tmp_path, fit_argv(other, tmp_path), other, "expected a .csv or .parquet")
    missing = tmp_path / "nope.csv"
    refused(capsys, tmp_path, fit_argv(missing, tmp_path), missing, "no such data file")


@pytest.mark.parametrize("free, words", [
    (["process.gas.acommodation"], ('"process.gas.accommodation"',)),
    (["drum"], ("a section, not a key",)),
    (["drum.speed"], ("mechanical", "calibration")),
    (["beads.diameter"], ("mechanical", "calibration")),
    (["process.gas.cutoff"], ("calibration",)),
    (["dem.time_step"], ("cannot be fitted",)),
    (["reduced.replicates"], ("cannot be fitted",)),
    (["effects.radiation"], ("not a numeric key",)),
    (["drum.emissivity", "drum.emissivity=0.2:1"], ("given twice",)),
    (["drum.emissivity=1:0.3"], ("reversed",)),
    (["drum.emissivity=0.1:0.5"], ("exclude the scene's value 0.85",)),
    (["material.dry_conductivity=0.1 m:1 W/m/K"], ("bound '0.1 m'", "(a length)")),
    (["drum.emissivity=0.1 m:1"], ("plain number",)),
])
def test_bad_free(capsys, files, free, words):
    tmp_path, data = files
    key = free[-1].partition("=")[0]
    refused(capsys, tmp_path, fit_argv(data, tmp_path, free), f"--free: {key}: ", *words)


def test_bad_outputs_and_options(capsys, files):
    tmp_path, data = files
    argv = fit_argv(data, tmp_path)
    i = argv.index("--out") + 1
    refused(capsys, tmp_path, [*argv[:i], tmp_path / "F.json", *argv[i + 1:]],
            "--out", "the fitted scene is a .toml file")
    refused(capsys, tmp_path, [*argv[:i], tmp_path / "no" / "F.toml", *argv[i + 1:]],
            "--out", "does not exist")
    j = argv.index("--plot") + 1
    refused(capsys, tmp_path, [*argv[:j], tmp_path / "F.jpgx", *argv[j + 1:]],
            "--plot", 'unknown figure format (".jpgx")')
    refused(capsys, tmp_path, [*argv, "--draws", "-1"], "--draws", "must be 0 or more")
    refused(capsys, tmp_path, [*argv, "--set", "drum.nope=1"], "drum.nope")
    vapour = ["effects.vapour_transport=true", 'process.sublimation_temperature="auto"']
    refused(capsys, tmp_path, fit_argv(data, tmp_path, sets=vapour, extra=["--model", "penetration"]),
            "--model", "no vapour transport")
    # argparse: a required option missing
    refused(capsys, tmp_path, ["fit", PAPER, "--data", data, "--out", tmp_path / "F.toml"], "--free")


def test_out_over_an_input_is_refused(capsys, files):
    tmp_path, data = files
    scene = tmp_path / "scene.toml"
    shutil.copy(PAPER, scene)
    text = scene.read_text()
    sets = [*RADIATION, 'reduced.contacts.model="constant"']
    argv = ["fit", scene, "--data", data, "--free", "drum.emissivity=0.1:1", "--out", scene,
            *set_options(sets)]
    refused(capsys, tmp_path, argv, f"{scene}: --out: is the scene")
    assert scene.read_text() == text


# ---------------------------------------------------------------- one real fit, end to end
CHEAP = ["beads.count=40", "reduced.beads=40", "reduced.replicates=2",
         'reduced.contacts.model="constant"', 'reduced.contacts.wall_conductance="2e-3 W/K"',
         "reduced.contacts.wall_contact_fraction=0.3"]
KEY = "reduced.contacts.wall_conductance"
TRUE_G = 2e-3


def captured(argv):
    out, err = io.StringIO(), io.StringIO()
    with contextlib.redirect_stdout(out), contextlib.redirect_stderr(err):
        rc = main([str(a) for a in argv])
    return rc, out.getvalue(), err.getvalue()


@pytest.fixture(scope="module")
def one_thread():
    """The kernels on one thread: a 40-bead run makes thousands of short kernel calls, and each
    parallel call waits for its worker threads; on a loaded machine (the suite's xdist workers
    beside two numba threads each) that wait makes the estimate below ~10x slower."""
    import numba

    n = numba.get_num_threads()
    numba.set_num_threads(1)
    yield
    numba.set_num_threads(n)


@pytest.fixture(scope="module")
def fitted(tmp_path_factory, one_thread):
    """Synthetic data of the cheap scene at G = 2e-3 W/K (noise 0.5 K, 0.005), fitted from 1e-3."""
    from coupling.fit.data import Measurements
    from coupling.fit.free import parse_all
    from coupling.fit.model import ModelCurves
    from coupling.scene.load import load

    folder = tmp_path_factory.mktemp("fit")
    scene = load(PAPER, CHEAP)
    t = np.linspace(0, 4 * 3600, 60)
    zero = Measurements("synthetic", t, {"T_mean_C": np.zeros(t.size), "X_mean": np.zeros(t.size)},
                        {"T_mean_C": None, "X_mean": None})
    c = ModelCurves(scene, parse_all(scene, [KEY]), zero).curves([TRUE_G])
    rng = np.random.default_rng(0)
    data = folder / "data.csv"
    pd.DataFrame({"time_s": t, "T_mean_C": c["T_mean_C"] + rng.normal(0, 0.5, t.size),
                  "T_mean_C_sd": 0.5,
                  "X_mean": c["X_mean"] + rng.normal(0, 0.005, t.size)}).to_csv(data, index=False)
    out, plot = folder / "F.toml", folder / "F.png"
    rc, stdout, stderr = captured(["fit", PAPER, *set_options(CHEAP), "--set", f'{KEY}="1e-3 W/K"',
                                   "--data", data, "--free", KEY, "--out", out, "--plot", plot,
                                   "--json"])
    return rc, stdout, stderr, out, plot


def test_fit_json(fitted):
    rc, stdout, stderr, out, plot = fitted
    assert rc == 0, stderr
    s = json.loads(stdout)  # stdout is exactly one JSON object
    p = s["parameters"][KEY]
    assert p["unit"] == "W/K" and p["start"] == pytest.approx(1e-3)
    assert p["value"] == pytest.approx(TRUE_G, rel=0.05) and p["value"] == p["value_si"]
    assert p["stderr"] > 0
    lo, hi = p["ci95"]
    assert lo < TRUE_G < hi and lo < p["value"] < hi
    assert p["identifiable"] is True and p["reason"] is None
    assert p["scale"] == "log"
    assert 0.5 < s["chi2_per_dof"] < 2
    assert s["evaluations"] > 1 and s["wall_time_s"] > 0
    assert s["correlation"] == {KEY: {KEY: pytest.approx(1.0)}}
    assert set(s["residual_rms"]) == {"T_mean_C", "X_mean"}
    assert s["residual_rms"]["T_mean_C"] == pytest.approx(0.5, rel=0.3)
    assert s["sd_source"] == {"T_mean_C": "data", "X_mean": "residuals"}
    assert s["notes"] == [f"wrote {out}", f"wrote {plot}"]
    assert f"wrote {out}" in stderr


def test_fitted_scene(fitted):
    from coupling.scene.load import load

    rc, stdout, _, out, _ = fitted
    assert rc == 0
    value_si = json.loads(stdout)["parameters"][KEY]
    text = out.read_text()
    assert "fitted to data.csv" in text
    sc = load(out)
    assert sc.fit.keys == (KEY,)
    assert sc.reduced.contacts.wall_conductance == pytest.approx(value_si["value_si"], rel=1e-6)
    assert sc.fit.values[0] == pytest.approx(value_si["value_si"], rel=1e-12)
    assert sc.fit.scales == ("log",) and sc.fit.identifiable == (True,)
    assert math.sqrt(sc.fit.covariance[0][0]) == pytest.approx(value_si["stderr"], rel=1e-6)
    assert sc.fit.data == "data.csv" and sc.fit.draws == 16
    # the fit's --set overrides are written in: the fitted scene runs as the fit ran it
    assert (sc.beads.count, sc.reduced.beads, sc.reduced.replicates) == (40, 40, 2)
    assert sc.reduced.contacts.model == "constant"


def test_fit_plot(fitted):
    plot = fitted[4]
    assert plot.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
    assert plot.stat().st_size > 1000


def test_estimate_on_the_fitted_scene(fitted):
    out = fitted[3]
    # the cap of 2 h (the beads dry in ~36 min) keeps the four runs (one and three draws) cheap
    rc, stdout, stderr = captured(["estimate", out, "--set", "fit.draws=3",
                                   "--set", "process.duration=2 h", "--json"])
    assert rc == 0, stderr
    s = json.loads(stdout)
    u = s["parameter_uncertainty"]
    assert u["draws"] == 3 and u["keys"] == [KEY] and len(u["values"][KEY]) == 3
    assert len(u["drying_end_s"]) == 3
    lo, hi = s["drying_end_total_ci_s"]
    assert lo < s["drying_end_s"] < hi
    assert s["stopped_by"] == "dry" and 0 < s["drying_end_s"] < 2 * 3600
    assert all(0 < t < 2 * 3600 for t in u["drying_end_s"])
