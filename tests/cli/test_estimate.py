"""`lyodrum estimate` through the real command line: keys, columns, files, hard cases."""
import json
import math
import subprocess
import sys

import pandas as pd
import pytest
from tests.common import ROOT, cli_env

SCENE = str(ROOT / "scenes" / "paper_drum.toml")

TS_COLUMNS = ["time_s", "T_mean_C", "T_min_C", "T_max_C", "T_std_K", "X_mean", "X_min", "X_max",
              "X_std", "heating_rate_K_per_s", "drying_rate_per_s", "frac_heating",
              "frac_sublimating", "frac_desorbing", "wall_heat_J", "wall_heat_flow_W"]
KEYS = ["drying_end_s", "drying_end_ci_s", "primary_drying_end_s", "water_content_limit", "beads",
        "batch_beads", "replicates", "model", "drying_time_quantiles_s", "indicators",
        "energy_closure", "wall_time_s"]


def estimate(*args, cwd=None):
    p = subprocess.run([sys.executable, "-m", "cli", "estimate", SCENE, "--json", *args],
                       capture_output=True, text=True, cwd=cwd or ROOT, env=cli_env(), timeout=600)
    return p


def test_paper_scene_json_tables_plot_and_recording(tmp_path):
    p = estimate("--set", "reduced.replicates=2", "--timeseries", str(tmp_path / "ts.parquet"),
                 "--beads-out", str(tmp_path / "beads.csv"), "--plot", str(tmp_path / "p.png"),
                 "--record", str(tmp_path / "r.rrd"))
    assert p.returncode == 0, p.stderr
    out = json.loads(p.stdout)  # exactly one JSON object on stdout
    for k in KEYS:
        assert k in out
    assert out["beads"] == 1000 and out["batch_beads"] == 500 and out["replicates"] == 2
    assert out["model"] == "reduced"
    assert set(out["drying_time_quantiles_s"]) == {"p50", "p90", "p99", "max"}
    assert set(out["indicators"]) == {"temperature_rise", "heating_rate_rise", "drying_rate_fall",
                                      "wall_heat_flow_fall"}
    for ind in out["indicators"].values():
        assert {"time_s", "lag_s", "threshold"} <= set(ind)
    lo, hi = out["drying_end_ci_s"]
    assert lo <= out["drying_end_s"] <= hi
    assert out["primary_drying_end_s"] < out["drying_end_s"]
    assert out["energy_closure"] < 1e-9
    assert out["statistics_provisional"] is False  # the shipped statistics are calibrated
    assert "PROVISIONAL" not in p.stderr
    ts = pd.read_parquet(tmp_path / "ts.parquet")
    assert list(ts.columns) == TS_COLUMNS
    assert ts["time_s"].iloc[0] == 0.0
    # the run stops once every bead is dry: the last row is at or just after the drying end
    assert ts["time_s"].iloc[-1] >= out["drying_end_s"]
    assert ts["time_s"].iloc[-1] - out["drying_end_s"] <= 400 * 3600 / 1000 * 1.01
    assert ts["X_max"].iloc[-1] <= 0.07
    beads = pd.read_csv(tmp_path / "beads.csv")
    assert {"bead", "T_C", "X", "stage", "drying_time_s", "replicate"} <= set(beads.columns)
    assert len(beads) == 1000 and beads["drying_time_s"].max() == pytest.approx(
        out["drying_time_quantiles_s"]["max"])
    assert (tmp_path / "p.png").stat().st_size > 10000
    assert (tmp_path / "r.rrd").stat().st_size > 1000


def test_wall_colder_than_tsub_reports_not_dry_with_reason(tmp_path):
    p = estimate("--set", "drum.wall_temperature=-30 degC", "--set", "process.duration=5 h",
                 "--set", "reduced.replicates=2", "--set", "reduced.allow_other_mechanics=true",
                 "--timeseries", str(tmp_path / "ts.csv"))
    assert p.returncode == 0, p.stderr
    out = json.loads(p.stdout)
    assert out["drying_end_s"] is None and out["primary_drying_end_s"] is None
    assert "not above the sublimation temperature" in out["reason"]
    ts = pd.read_csv(tmp_path / "ts.csv")
    assert ts["time_s"].iloc[-1] == pytest.approx(5 * 3600)
    assert ts["X_mean"].to_numpy() == pytest.approx(0.33, abs=1e-12)
    assert (ts["X_max"] == 0.33).all()


def test_constant_model_gives_the_closed_form_for_every_bead():
    K, f = 2e-3, 0.25
    p = estimate("--set", "reduced.contacts.model=constant",
                 "--set", f"reduced.contacts.wall_conductance={K} W/K",
                 "--set", f"reduced.contacts.wall_contact_fraction={f}",
                 "--set", "process.duration=10 h", "--set", "reduced.replicates=2",
                 "--every", "30 s")
    assert p.returncode == 0, p.stderr
    out = json.loads(p.stdout)
    Kf = K * f
    m, c1 = 63.5e-6, 1674 + 0.33 * 1950
    Tw, T0, Ts = 293.15, 233.15, 246.45
    t1 = m * c1 / Kf * math.log((Tw - T0) / (Tw - Ts))
    t2 = m * 2.83e6 * (0.33 - 0.105) / (Kf * (Tw - Ts))
    assert out["primary_drying_end_s"] == pytest.approx(t1 + t2, abs=30.0)  # within one step
    assert out["drying_time_quantiles_s"]["p50"] == pytest.approx(out["drying_end_s"])


def test_no_desorption_slope_dries_when_the_ice_is_gone():
    p = estimate("--set", "material.desorption_slope=0 1/K",
                 "--set", "process.water_content_limit=0.105", "--set", "reduced.replicates=2")
    assert p.returncode == 0, p.stderr
    out = json.loads(p.stdout)
    assert out["drying_end_s"] == pytest.approx(out["primary_drying_end_s"], rel=1e-6)


def test_partly_dry_start_counts_as_dry_from_the_start():
    p = estimate("--set", "beads.initial_water_content=0.05", "--set", "beads.initial_temperature=0 degC",
                 "--set", "reduced.replicates=2", "--set", "reduced.allow_other_mechanics=true")
    assert p.returncode == 0, p.stderr
    out = json.loads(p.stdout)
    assert out["drying_end_s"] == 0.0


def test_mechanics_mismatch_with_the_statistics_is_refused():
    p = estimate("--set", "drum.speed=3 rpm")
    assert p.returncode == 2
    lines = p.stderr.strip().splitlines()
    assert len(lines) == 1 and "drum.speed" in lines[0] and "Traceback" not in p.stderr
    assert p.stdout == ""


def test_provisional_statistics_are_flagged(tmp_path):
    stats = tmp_path / "geo.stats.json"
    subprocess.run([sys.executable, "-m", "coupling.statistics.provisional", SCENE, str(stats)], check=True,
                   cwd=ROOT, timeout=120)
    p = estimate("--set", f"reduced.statistics={stats}", "--set", "reduced.replicates=2")
    assert p.returncode == 0, p.stderr
    out = json.loads(p.stdout)
    assert out["statistics_provisional"] is True
    assert "PROVISIONAL" in p.stderr
