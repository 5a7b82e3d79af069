"""The estimate recording, read back with rerun's own reader (RrdReader)."""
import os
import shutil
import subprocess
import sys
from collections import defaultdict
from pathlib import Path

import numpy as np
import pandas as pd
import pytest
from rerun.chunk import RrdReader

from coupling.output.recording import estimate as rec_estimate
from coupling.output.recording.estimate import record_estimate, water_content_histograms

N_OUT = 40
T_SUB_K = 246.45


def _ts():
    t = np.linspace(0.0, 3600.0, N_OUT) ** 1.2  # non-uniform
    u = t / t[-1]
    T = -40 + 60 * u
    X = 0.33 - 0.26 * u
    return pd.DataFrame({"time_s": t, "T_mean_C": T, "T_min_C": T - 2, "T_max_C": T + 2,
                         "T_std_K": 0.5 + 0 * u, "X_mean": X, "X_min": X - 0.01, "X_max": X + 0.01,
                         "X_std": 0.004 + 0 * u, "frac_heating": 1 - u, "frac_sublimating": u,
                         "frac_desorbing": 0 * u, "wall_heat_J": 10 * t, "wall_heat_flow_W": 10 + 0 * u})


def _read(path):
    """entity -> {'static': [record batches], 'temporal': [...]} aggregated over all chunks."""
    out = defaultdict(lambda: {"static": [], "temporal": []})
    for ch in RrdReader(path).stream().collect().stream().to_chunks():
        out[ch.entity_path]["static" if ch.is_static else "temporal"].append(ch.to_record_batch())
    return out


def _temporal(batches, column):
    """(times [s], values) sorted by time, from all temporal chunks of one entity."""
    times, values = [], []
    for rb in batches:
        times += [v.value / 1e9 for v in rb.column("process_time")]  # duration[ns]
        values += rb.column(column).to_pylist()
    order = np.argsort(times, kind="stable")
    return np.asarray(times)[order], [values[i] for i in order]


def test_water_content_histograms():
    edges = np.array([0.0, 0.1, 0.2, 0.3])
    X = np.array([[0.05, 0.1, 0.15, 0.3, 0.35, -0.01], [0.2, 0.2, 0.2, 0.2, 0.2, 0.2]])
    counts = water_content_histograms(X, edges)
    # [0,0.1): 0.05, -0.01 (below: first bin); [0.1,0.2): 0.1, 0.15; [0.2,0.3]: 0.3, 0.35 (above)
    np.testing.assert_array_equal(counts, [[2, 2, 2], [0, 0, 6]])
    ref = np.stack([np.histogram(np.clip(x, 0, 0.3), edges)[0] for x in X])
    np.testing.assert_array_equal(counts, ref)


def test_recording_round_trip(tmp_path):
    ts = _ts()
    edges = np.linspace(0.0, 0.34, 18)
    rng = np.random.default_rng(3)
    X = np.clip(ts.X_mean.to_numpy()[:, None] + 0.02 * rng.standard_normal((N_OUT, 300)), 0, 0.34)
    counts = water_content_histograms(X, edges)
    inds = {"temperature_rise": {"time_s": 1000.0, "lag_s": -50.0, "threshold": 1.0},
            "drying_rate_fall": {"time_s": None, "lag_s": None, "threshold": 0.5}}
    path = tmp_path / "estimate.rrd"
    record_estimate(path, ts, counts, edges, T_sub_K=T_SUB_K, limit=0.07, indicators=inds,
                    primary_drying_end_s=1050.0, drying_end_s=2000.0, recording_id="test")
    assert os.listdir(tmp_path) == ["estimate.rrd"]
    ents = _read(path)
    bands = ["mean", "min", "max", "mean_minus_sigma", "mean_plus_sigma"]
    expected = ({f"/timeseries/temperature/{b}" for b in bands + ["T_sub"]}
                | {f"/timeseries/water_content/{b}" for b in bands + ["limit"]}
                | {"/timeseries/heating_rate", "/timeseries/drying_rate", "/timeseries/wall_heat_flow"}
                | {f"/timeseries/stage_fraction/{s}" for s in ("heating", "sublimating", "desorbing")}
                | {"/histogram/water_content", "/events"})
    assert set(ents) == expected
    for name in expected - {"/events", "/histogram/water_content",
                            "/timeseries/temperature/T_sub", "/timeseries/water_content/limit"}:
        times, values = _temporal(ents[name]["temporal"], "Scalars:scalars")
        assert len(times) == N_OUT, name
        np.testing.assert_allclose(times, ts.time_s, rtol=1e-9, atol=1e-9)
    _, T = _temporal(ents["/timeseries/temperature/mean_plus_sigma"]["temporal"], "Scalars:scalars")
    np.testing.assert_allclose(np.ravel(T), ts.T_mean_C + 0.5)
    _, sub = _temporal(ents["/timeseries/temperature/T_sub"]["temporal"], "Scalars:scalars")
    np.testing.assert_allclose(np.ravel(sub), [-26.7, -26.7])
    # histogram: one bar chart per output time, with the counts given
    times, rows = _temporal(ents["/histogram/water_content"]["temporal"], "BarChart:values")
    assert len(times) == N_OUT
    got = np.array([row[0]["buffer"] for row in rows])
    np.testing.assert_array_equal(got, counts)
    assert got.sum(axis=1).tolist() == [300] * N_OUT
    # events: primary end, drying end, the one indicator reached; in time order
    times, texts = _temporal(ents["/events"]["temporal"], "TextLog:text")
    np.testing.assert_allclose(times, [1000.0, 1050.0, 2000.0])
    assert texts[0][0].startswith("indicator temperature_rise") and "lag -50 s" in texts[0][0]
    assert texts[1][0].startswith("primary drying end")


def test_rrd_verify(tmp_path):
    exe = shutil.which("rerun") or str(Path(sys.executable).with_name("rerun"))
    if not Path(exe).exists():
        pytest.skip("no rerun executable")
    path = tmp_path / "e.rrd"
    record_estimate(path, _ts())
    res = subprocess.run([exe, "rrd", "verify", str(path)], capture_output=True, text=True, timeout=60)
    assert res.returncode == 0, res.stderr


def test_bad_histogram_shape_writes_nothing(tmp_path):
    with pytest.raises(ValueError, match="do not match"):
        record_estimate(tmp_path / "e.rrd", _ts(), np.zeros((N_OUT - 1, 5)), np.linspace(0, 1, 6))
    assert os.listdir(tmp_path) == []


def test_failure_midway_leaves_the_old_file(tmp_path, monkeypatch):
    path = tmp_path / "e.rrd"
    record_estimate(path, _ts())
    before = path.read_bytes()

    def broken(*args):
        raise RuntimeError("interrupted")
    monkeypatch.setattr(rec_estimate, "_log_histogram", broken)
    with pytest.raises(RuntimeError):
        record_estimate(path, _ts(), np.zeros((N_OUT, 5)), np.linspace(0, 1, 6))
    assert path.read_bytes() == before and os.listdir(tmp_path) == ["e.rrd"]
