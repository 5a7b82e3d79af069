"""`lyodrum sweep`: a real Dask scheduler and worker on loopback against the local
cluster, a bad point failing alone, resume after a lost row and after a killed sweep,
calibration once per distinct mechanics, the plot.

The scene is the paper's with the constant contact model and 50-bead batches in 2 replicates,
so a point takes about a second; swept values that must stay fixed are one-value axes.
"""
from __future__ import annotations

import json
import math
import os
import signal
import subprocess
import sys
import time
from argparse import Namespace
from pathlib import Path

import numpy as np
import pandas as pd
import pytest

from cli.main import main
from coupling.studies import sweep as sw
from coupling.output.tables import read_table
from tests.common import ROOT

SCENE = str(ROOT / "scenes" / "paper_drum.toml")
FAST = ["--set", "reduced.replicates=2", "--set", "reduced.contacts.model=constant",
        "--set", "beads.count=50"]
TIMING = ["wall_time_s", "solver_wall_time_s"]  # the only fields allowed to differ between runs
DASK = str(Path(sys.executable).with_name("dask"))


def _stop(proc: subprocess.Popen) -> None:
    """Stop a process we started, with the children of its own session (a nanny's worker)."""
    if proc.poll() is not None:
        return
    for sig, wait in ((signal.SIGTERM, 10), (signal.SIGKILL, 5)):
        try:
            os.killpg(proc.pid, sig)
        except ProcessLookupError:
            return
        try:
            proc.wait(wait)
            return
        except subprocess.TimeoutExpired:
            continue


@pytest.fixture(scope="module")
def scheduler(tmp_path_factory):
    """A `dask scheduler` and one `dask worker` (1 process, 1 thread) on 127.0.0.1; the
    worker runs in another directory than the tests (the sweep sends absolute paths) and
    without NUMBA_NUM_THREADS (the task sets one thread itself)."""
    from distributed import Client

    d = tmp_path_factory.mktemp("dask")
    file = d / "scheduler.json"
    env = {k: v for k, v in os.environ.items() if k != "NUMBA_NUM_THREADS"}
    procs = []
    try:
        procs.append(subprocess.Popen(
            [DASK, "scheduler", "--host", "127.0.0.1", "--port", "0", "--no-dashboard",
             "--scheduler-file", str(file)], cwd=d, env=env, start_new_session=True,
            stdout=subprocess.DEVNULL, stderr=open(d / "scheduler.log", "w")))
        deadline = time.monotonic() + 60
        address = None
        while address is None:
            if time.monotonic() > deadline or procs[0].poll() is not None:
                pytest.fail("dask scheduler did not start: " + (d / "scheduler.log").read_text()[-500:])
            try:
                address = json.loads(file.read_text())["address"]
            except (OSError, ValueError, KeyError):
                time.sleep(0.1)
        assert address.startswith("tcp://127.0.0.1:")
        (d / "worker").mkdir()
        procs.append(subprocess.Popen(
            [DASK, "worker", address, "--nworkers", "1", "--nthreads", "1", "--no-dashboard",
             "--host", "127.0.0.1", "--local-directory", str(d / "worker"), "--name", "test-worker"],
            cwd=d / "worker", env=env, start_new_session=True, stdout=subprocess.DEVNULL,
            stderr=open(d / "worker.log", "w")))
        with Client(address, timeout=30) as client:
            client.wait_for_workers(1, timeout=90)
        yield address
    finally:
        for proc in reversed(procs):
            _stop(proc)


def sweep(capsys, *args) -> tuple[int, dict]:
    rc = main(["sweep", SCENE, *FAST, *args, "--json"])
    out = capsys.readouterr().out
    return rc, (json.loads(out) if out.strip() else {})


GRID = ["--set", "drum.wall_temperature=10 degC,30 degC", "--set", "beads.diameter=5.5 mm,-5 mm"]


def test_real_scheduler_gives_the_rows_of_the_local_cluster(scheduler, tmp_path, capsys):
    remote, local = tmp_path / "remote.parquet", tmp_path / "local.parquet"
    rc, info = sweep(capsys, *GRID, "--scheduler", scheduler, "--out", str(remote))
    assert rc == 0 and info["points"] == 4 and info["computed"] == 4
    assert info["cluster"] == scheduler
    from distributed import Client

    with Client(scheduler, timeout=30) as client:  # the worker compiled once for its points
        (kernels,) = client.run(sw.worker_kernels).values()
    assert 1 <= kernels["variants"] <= 2 and kernels["requests"] >= 2 * kernels["variants"]
    rc, info = sweep(capsys, *GRID, "--workers", "1", "--out", str(local))
    assert rc == 0 and info["cluster"].startswith("local cluster of 1 worker")
    a, b = read_table(remote), read_table(local)
    assert list(a.columns) == list(b.columns)
    pd.testing.assert_frame_equal(a.drop(columns=TIMING), b.drop(columns=TIMING))
    # the rows are real runs: two ok points with different drying ends, in grid order
    assert list(a["drum.wall_temperature"]) == ["10 degC", "10 degC", "30 degC", "30 degC"]
    assert list(a["status"]) == ["ok", "failed", "ok", "failed"]
    ends = a.loc[a["status"] == "ok", "drying_end_s"].to_numpy()
    assert np.all(np.isfinite(ends)) and ends[1] < ends[0]  # a hotter wall dries sooner


def test_a_bad_value_fails_alone_with_its_reason(scheduler, tmp_path, capsys):
    out = tmp_path / "sweep.csv"
    rc, info = sweep(capsys, "--set", "beads.diameter=5.5 mm,-5 mm,6 mm", "--scheduler", scheduler,
                     "--out", str(out), "--plot", str(tmp_path / "sweep.png"))
    assert rc == 0 and (info["ok"], info["failed"]) == (2, 1)
    assert (tmp_path / "sweep.png").read_bytes()[:4] == b"\x89PNG"
    df = pd.read_csv(out, dtype={"beads.diameter": str})
    bad = df[df["beads.diameter"] == "-5 mm"].iloc[0]
    assert bad["status"] == "failed" and "beads.diameter" in bad["error"]
    assert "positive" in bad["error"] and math.isnan(bad["drying_end_s"])
    good = df[df["status"] == "ok"]
    assert good["error"].isna().all() and good["drying_end_s"].notna().all()
    for column in ("drying_time_quantiles_s.p90", "indicators.temperature_rise.lag_s",
                   "drying_end_ci_s.low", "drying_end_ci_s.high", "primary_drying_end_s",
                   "energy_closure", "replicates", "point_id"):
        assert column in df.columns
    assert (good["drying_end_ci_s.low"] <= good["drying_end_s"]).all()
    assert (good["drying_end_s"] <= good["drying_end_ci_s.high"]).all()
    assert (good["drying_time_quantiles_s.p90"] <= good["drying_time_quantiles_s.max"]).all()
    assert (good["replicates"] == 2).all()
    # a row holds what `estimate --json` prints for the same scene, field by field
    assert main(["estimate", SCENE, *FAST, "--set", "beads.diameter=5.5 mm", "--json"]) == 0
    from coupling.output.tables import flatten_fields

    estimate = flatten_fields(json.loads(capsys.readouterr().out))
    row = good[good["beads.diameter"] == "5.5 mm"].iloc[0]
    for name, value in estimate.items():
        if name in TIMING:
            continue
        got = row[name]
        if value is None:
            assert pd.isna(got), name
        else:
            assert got == value, name  # exact: CSV keeps floats to the last digit


def test_a_lost_row_is_recomputed_and_nothing_else(scheduler, tmp_path, capsys):
    out = tmp_path / "sweep.csv"
    grid = ["--set", "drum.wall_temperature=10 degC,20 degC,30 degC", "--scheduler", scheduler,
            "--out", str(out)]
    rc, first = sweep(capsys, *grid)
    assert rc == 0 and first["computed"] == 3
    full = pd.read_csv(out)
    full.drop(index=1).to_csv(out, index=False)  # the 20 degC row is lost
    rc, again = sweep(capsys, *grid)
    assert rc == 0 and (again["computed"], again["skipped"]) == (1, 2)
    resumed = pd.read_csv(out)
    # kept rows are the old ones to the last digit, wall times included (a recomputed point
    # would have its own); the recomputed row equals the lost one but for its timing
    pd.testing.assert_frame_equal(resumed.drop(index=1), full.drop(index=1))
    pd.testing.assert_frame_equal(resumed.drop(columns=TIMING), full.drop(columns=TIMING))
    assert resumed.loc[1, "wall_time_s"] != full.loc[1, "wall_time_s"]
    rc, third = sweep(capsys, *grid)
    assert (third["computed"], third["skipped"]) == (0, 3)


def test_a_killed_sweep_resumes_from_its_finished_points(scheduler, tmp_path, capsys):
    out = tmp_path / "sweep.csv"
    values = ",".join(f"{t} degC" for t in range(10, 90, 10))  # 8 points: the interrupt lands
    # well before the last one even when later points take a fraction of a second each (the
    # kill follows the first row within ~0.05 s; the other 7 points take seconds)
    argv = [sys.executable, "-m", "cli", "sweep", SCENE, *FAST, "--set",
            f"drum.wall_temperature={values}", "--scheduler", scheduler, "--out", str(out)]
    proc = subprocess.Popen(argv, cwd=ROOT, start_new_session=True, stdout=subprocess.DEVNULL,
                            stderr=subprocess.DEVNULL)
    try:
        deadline = time.monotonic() + 120
        while not out.exists():
            assert proc.poll() is None, "the sweep ended before writing a row"
            assert time.monotonic() < deadline
            time.sleep(0.05)
        os.killpg(proc.pid, signal.SIGKILL)
        proc.wait(10)
    finally:
        _stop(proc)
    before = pd.read_csv(out)
    k = len(before)
    assert 1 <= k < 8 and (before["status"] == "ok").all()
    rc, info = sweep(capsys, "--set", f"drum.wall_temperature={values}", "--scheduler", scheduler,
                     "--out", str(out))
    assert rc == 0 and (info["skipped"], info["computed"]) == (k, 8 - k)
    after = pd.read_csv(out)
    assert len(after) == 8 and (after["status"] == "ok").all()
    kept = after.set_index("point_id").loc[before["point_id"]].reset_index()
    pd.testing.assert_frame_equal(kept[before.columns], before)  # not recomputed


def test_ids_follow_the_base_scene_and_the_values():
    from coupling.scene.load import load

    base = load(SCENE)
    axes = [("drum.speed", ("3 rpm", "6 rpm")), ("beads.seed", ("1", "2", "3"))]
    points = sw.plan(base, axes)
    assert [p.values for p in points][:2] == [(("drum.speed", "3 rpm"), ("beads.seed", "1")),
                                              (("drum.speed", "3 rpm"), ("beads.seed", "2"))]
    assert len({p.id for p in points}) == 6
    assert [p.id for p in sw.plan(base, axes)] == [p.id for p in points]  # stable
    other = load(SCENE, ["process.pressure=0.4 mbar"])
    assert not {p.id for p in sw.plan(other, axes)} & {p.id for p in points}
    # the value as typed counts: "6 rpm" and "6rpm" are different points of the table
    assert sw.plan(base, [("drum.speed", ("6rpm",))])[0].id != points[3].id


def test_a_row_for_any_failure_and_the_plot(tmp_path, monkeypatch):
    from coupling.output.plots.sweep import build_sweep_figure, numeric_axis, plot_sweep

    import coupling.estimate.reduced_run

    text = Path(SCENE).read_text()
    row = sw.run_point(text, SCENE, (("drum.speed", "3 kg"),))
    assert row == {"drum.speed": "3 kg", "status": "failed", "error": row["error"]}
    assert "drum.speed" in row["error"] and "\n" not in row["error"]

    def broken(scene, **kw):
        raise RuntimeError("solver diverged\n at step 7 " + "x" * 500)

    monkeypatch.setattr(coupling.estimate.reduced_run, "run_reduced", broken)
    row = sw.run_point(text, SCENE, (("drum.speed", "3 rpm"),))
    assert row["status"] == "failed" and row["error"].startswith("RuntimeError: solver diverged at")
    assert len(row["error"]) == sw.MESSAGE_CHARS
    mags, unit = numeric_axis(["3 rpm", "6 rpm", "12 rpm"])
    assert unit == "rpm" and list(mags) == [3, 6, 12]
    assert numeric_axis(["3 rpm", "6 Hz"])[0] is None
    df = pd.DataFrame({"k": ["1", "2", "3"], "status": ["ok", "failed", "ok"],
                       "drying_end_s": [7200.0, None, 3600.0],
                       "drying_end_ci_s.low": [7000.0, None, 3500.0],
                       "drying_end_ci_s.high": [7400.0, None, 3700.0]})
    fig = build_sweep_figure(df, ["k"])
    line = fig.axes[0].lines[0]
    assert list(line.get_xdata()) == [1.0, 3.0] and list(line.get_ydata()) == [120.0, 60.0]  # min
    assert fig.axes[0].get_ylabel() == "drying end [min]"
    df2 = pd.DataFrame({"a": ["x", "x", "y", "y"], "b": ["1", "2", "1", "2"],
                        "status": ["ok"] * 3 + ["failed"], "drying_end_s": [3600.0, 7200, 10800, None]})
    image = build_sweep_figure(df2, ["a", "b"]).axes[0].collections[0].get_array()  # the mesh
    assert image[1, 0] == 3.0 and image.mask[1, 1] and not image.mask[0, 1]
    plot_sweep(tmp_path / "p.png", df, ["k"])
    assert (tmp_path / "p.png").read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"


SMALL_DRUM = ["--set", "drum.speed=30 rpm", "--set", "drum.diameter=40 mm",
              "--set", "drum.length=20 mm", "--set", "reduced.replicates=2"]


def test_calibration_once_per_mechanics_and_cached(scheduler, tmp_path, capsys):
    """Two bead counts x two wall temperatures: two calibrations (a 2 s DEM each), four points
    on them; a second sweep with a third temperature reuses both files."""
    from coupling.commands import sweep as command
    from coupling.scene.load import load

    out = tmp_path / "cal.csv"

    def run(temperatures):
        items = [SMALL_DRUM[i + 1] for i in range(0, len(SMALL_DRUM), 2)]
        items += ["beads.count=60,70", f"drum.wall_temperature={temperatures}"]
        args = Namespace(scene=SCENE, set=items, out=str(out), scheduler=scheduler, workers=None,
                         plot=None, calibrate=True, json=True, calibrate_duration="2 s")
        rc = command.run(load(SCENE), args)
        return rc, json.loads(capsys.readouterr().out)

    rc, info = run("10 degC,30 degC")
    assert rc == 0 and info["calibrations"] == {"run": 2, "cached": 0}, info
    df = pd.read_csv(out)
    assert (df["status"] == "ok").all(), df["error"].tolist()
    files = sorted((tmp_path / "cal.csv.calibration").glob("*.stats.json"))
    assert len(files) == 2
    by_count = df.groupby("beads.count")["statistics"].unique()
    assert [len(v) for v in by_count] == [1, 1] and by_count[60][0] != by_count[70][0]
    assert {Path(v[0]).name for v in by_count} == {f.name for f in files}
    assert (df["statistics_provisional"] == False).all()  # noqa: E712 (a DEM calibration)
    stamps = [f.stat().st_mtime_ns for f in files]
    rc, info = run("10 degC,20 degC,30 degC")
    assert rc == 0 and info["calibrations"] == {"run": 0, "cached": 2}
    assert (info["computed"], info["skipped"]) == (2, 4)
    assert [f.stat().st_mtime_ns for f in files] == stamps


def test_ctrl_c_keeps_the_finished_points_and_exits_130(tmp_path):
    """Ctrl-C as a terminal sends it: SIGINT to the whole process group, the local cluster's
    worker processes included — they ignore it, the sweep writes its rows and exits 130."""
    out = tmp_path / "sweep.parquet"
    values = ",".join(f"{t} degC" for t in range(10, 90, 5))  # 16 points: the interrupt lands
    # well before the last one even when later points take a fraction of a second each
    argv = [sys.executable, "-m", "cli", "sweep", SCENE, *FAST, "--set",
            f"drum.wall_temperature={values}", "--workers", "1", "--out", str(out), "--json"]
    # SIGINT at its default in the child: a suite started as a shell's background job (nohup
    # ... &) inherits it ignored, and Python then installs no KeyboardInterrupt handler
    proc = subprocess.Popen(argv, cwd=ROOT, start_new_session=True, stdout=subprocess.PIPE,
                            stderr=subprocess.PIPE, text=True,
                            preexec_fn=lambda: signal.signal(signal.SIGINT, signal.SIG_DFL))
    try:
        deadline = time.monotonic() + 120
        while not out.exists():
            assert proc.poll() is None, "the sweep ended before writing a row"
            assert time.monotonic() < deadline
            time.sleep(0.05)
        os.killpg(proc.pid, signal.SIGINT)
        stdout, stderr = proc.communicate(timeout=60)
    finally:
        _stop(proc)
    assert proc.returncode == 130, stderr[-500:]
    assert "Traceback" not in stderr and "KeyboardInterrupt" not in stderr
    assert "interrupted" in stderr
    info = json.loads(stdout)  # still exactly one JSON object
    df = read_table(out)
    assert info["interrupted"] is True and info["ok"] == len(df) == info["computed"]
    assert 1 <= len(df) < 16 and (df["status"] == "ok").all()


def test_input_that_spoils_every_point_exits_2_before_any_work(tmp_path, capsys):
    out = tmp_path / "sweep.csv"
    three = ["--set", "drum.speed=3 rpm,6 rpm", "--set", "beads.seed=1,2", "--set", "beads.count=40,50"]
    assert main(["sweep", SCENE, *three, "--out", str(out), "--plot", str(tmp_path / "p.png")]) == 2
    assert "--plot" in capsys.readouterr().err
    assert main(["sweep", SCENE, "--set", "drum.speed=3 rpm", "--out", str(tmp_path / "s.txt")]) == 2
    assert main(["sweep", SCENE, "--set", "drum.speed=3 rpm", "--out", str(out),
                 "--scheduler", "tcp://127.0.0.1"]) == 2  # no port: refused at once
    assert "--scheduler" in capsys.readouterr().err
    assert not out.exists()
