"""A DEM recording read back with rerun's own API (rerun.chunk.RrdReader)."""
import subprocess
import sys
from pathlib import Path

import numpy as np

from coupling.output.recording.dem import DemRecording, viridis


def read_back(path):
    """(distinct sim_time values per temporal entity, rows per static entity)."""
    from rerun.chunk import RrdReader
    times, static = {}, {}
    for chunk in RrdReader(str(path)).stream().collect().stream().to_chunks():
        if chunk.is_static:
            static[chunk.entity_path] = static.get(chunk.entity_path, 0) + chunk.num_rows
        else:
            rb = chunk.to_record_batch()
            if "sim_time" in rb.schema.names:  # the time series are on process_time only
                times.setdefault(chunk.entity_path, set()).update(rb.column("sim_time").to_pylist())
    return {k: len(v) for k, v in times.items()}, static


def test_recording_has_entities_and_frames(tmp_path):
    n_frames, n = 7, 20
    rng = np.random.default_rng(0)
    out = tmp_path / "sub" / "run.rrd"
    rec = DemRecording(out, R_drum=0.06, L=0.04, R_bead=2.5e-3, omega=0.628)
    for k in range(n_frames):
        rec.log_frame(0.05 * k, rng.normal(0, 0.02, (n, 3)), rng.normal(0, 0.01, (n, 3)))
    assert not out.exists()  # only the temporary file exists until close
    rec.close()
    assert out.exists() and not list(out.parent.glob(".*.tmp"))
    rows, static = read_back(out)
    assert rows["/world/beads"] == n_frames
    assert rows["/world/drum"] == n_frames
    assert "/world/drum/wall" in static
    rrd_cli = Path(sys.executable).with_name("rerun")
    if rrd_cli.exists():
        assert subprocess.run([str(rrd_cli), "rrd", "verify", str(out)],
                              capture_output=True).returncode == 0


def test_abort_leaves_nothing(tmp_path):
    rec = DemRecording(tmp_path / "x.rrd", R_drum=0.06, L=0.04, R_bead=2.5e-3, omega=0.0)
    rec.log_frame(0.0, np.zeros((2, 3)), np.zeros((2, 3)))
    rec.abort()
    assert list(tmp_path.iterdir()) == []


def test_viridis_ends_and_clipping():
    c = viridis(np.array([-1.0, 0.0, 1.0, 2.0, np.nan]))
    np.testing.assert_array_equal(c[[0, 1, 4]], [[68, 1, 84]] * 3)
    np.testing.assert_array_equal(c[[2, 3]], [[253, 231, 37]] * 2)
