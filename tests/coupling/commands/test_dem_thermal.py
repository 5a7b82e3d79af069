"""`lyodrum dem` with thermal effects: the tables and summary keys of docs/outputs.md §3, §8, §9 in process
units, the trajectory's T and X, and a recording coloured by water content with the series."""
import json
import subprocess
import sys

import numpy as np
import pandas as pd
import pytest

from coupling.estimate.reduced_run import TS_COLUMNS
from tests.common import PAPER, SMALL_BED, set_options

SCENE = PAPER
SMALL = set_options([*SMALL_BED, "dem.thermal_time_scaling=3e5"])


@pytest.fixture(scope="module")
def thermal_run(tmp_path_factory):
    out = tmp_path_factory.mktemp("thermal")
    p = subprocess.run([sys.executable, "-m", "cli", "dem", str(SCENE), *SMALL, "--out",
                        str(out / "o"), "--duration", "9e4 s", "--trajectory-every", "3e4 s",
                        "--record", str(out / "r.rrd"), "--color", "X", "--json"],
                       capture_output=True, text=True, timeout=300)
    assert p.returncode == 0, p.stderr
    return out, json.loads(p.stdout), p.stderr


def test_summary_has_the_thermal_keys_in_process_units(thermal_run):
    out, s, err = thermal_run
    assert s["thermal_time_scaling"] == 3e5
    assert s["energy_closure"] < 1e-6
    assert {"wall_conduction", "bead_conduction", "drying"} <= set(s["effects"])
    assert "note" not in s  # the mechanics-only note is gone
    assert s["process_time_s"] == pytest.approx(9e4, rel=1e-3)
    assert "energy closure" in err


def test_timeseries_and_beads_tables(thermal_run):
    out, s, _ = thermal_run
    ts = pd.read_parquet(out / "o" / "timeseries.parquet")
    assert list(ts.columns) == list(TS_COLUMNS)
    assert ts.time_s.iloc[0] == 0.0 and ts.time_s.iloc[-1] == pytest.approx(9e4, rel=1e-3)
    assert len(ts) == 1001  # rows every duration / 1000, first at 0, last at the end
    assert ts.wall_heat_J.iloc[-1] == pytest.approx(s["wall_heat_J"], rel=1e-12)
    assert ts.X_mean.iloc[-1] < 0.33 and ts.T_mean_C.iloc[0] == pytest.approx(-40.0)
    assert np.all(ts.X_min <= ts.X_mean + 1e-15) and np.all(ts.X_mean <= ts.X_max + 1e-15)
    beads = pd.read_parquet(out / "o" / "beads.parquet")
    for c in ("bead", "T_C", "X", "stage", "drying_time_s", "x_m", "y_m", "z_m"):
        assert c in beads.columns
    assert len(beads) == 40 and set(beads.stage) <= {1, 2, 3, 4}
    assert beads.X.mean() == pytest.approx(ts.X_mean.iloc[-1], rel=1e-12)


def test_trajectory_carries_temperature_and_water_content(thermal_run):
    out, _, _ = thermal_run
    traj = pd.read_parquet(out / "o" / "trajectory.parquet")
    assert traj.T_C.notna().all() and traj.X.notna().all()
    first = traj[traj.time_s == 0.0]
    assert np.all(first.T_C == -40.0) and np.all(first.X == 0.33)
    assert traj.groupby("time_s").X.mean().is_monotonic_decreasing


def test_recording_has_bead_frames_and_the_time_series(thermal_run):
    from rerun.chunk import RrdReader

    out, _, _ = thermal_run
    entities = set()
    for chunk in RrdReader(out / "r.rrd").stream().collect().stream().to_chunks():
        entities.add(chunk.entity_path)
    assert "/world/beads" in entities
    assert "/timeseries/water_content/mean" in entities
    assert "/timeseries/wall_heat_flow" in entities


def test_in_process_simulate_stops_when_every_bead_is_dry():
    from coupling.dem_run.thermal import simulate
    from coupling.scene.load import load

    scene = load(SCENE, ["beads.count=6", "drum.diameter=30 mm", "drum.length=10 mm",
                         "drum.speed=30 rpm", "dem.thermal_time_scaling=1e6",
                         "process.duration=5e6 s"])
    out = simulate(scene, check_every_s=0.2)
    s = out.summary
    assert s["wet_beads"] == 0 and s["drying_end_s"] is not None
    assert s["drying_end_s"] == pytest.approx(out.beads.drying_time_s.max())
    # it stopped within one check interval (0.2 s simulated = 2e5 s process) of the drying end
    assert out.ts.time_s.iloc[-1] - s["drying_end_s"] <= 0.2 * 1e6 + 1e-6
    assert out.ts.time_s.iloc[-1] < 5e6
    assert (out.beads.X <= 0.07).all() and s["energy_closure"] < 1e-6
    assert s["primary_drying_end_s"] < s["drying_end_s"]
