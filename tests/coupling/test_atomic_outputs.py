"""Atomic writes of the statistics file and the DEM checkpoint: a writer that
dies mid-write (here: the disk fails at fsync, after the bytes went out) leaves the previous
file whole and no temporary file behind. The tables, plots and recordings have their own
tests (test_tables.py, test_plots.py, test_recording*.py)."""
import os

import pytest
from tests.common import ROOT

# the smallest shipped file: writing the paper bed's (7.5 MB, xz) twice cost ~20 s of the suite
SHIPPED = ROOT / "scenes" / "validate_small.stats.json"


def failing_fsync(fd):
    raise OSError("disk failed")


def test_a_statistics_file_written_over_stays_whole_when_the_write_fails(tmp_path, monkeypatch):
    from coupling.statistics import file as sf

    stats = sf.read_statistics(SHIPPED)
    path = tmp_path / "s.stats.json"
    sf.write_statistics(stats, path)
    before = path.read_bytes()
    monkeypatch.setattr(sf.os, "fsync", failing_fsync)
    with pytest.raises(OSError, match="disk failed"):
        sf.write_statistics(stats, path)
    assert path.read_bytes() == before
    assert os.listdir(tmp_path) == ["s.stats.json"]
    assert sf.read_statistics(path).pairs.coordination_number == stats.pairs.coordination_number


def test_a_checkpoint_written_over_stays_whole_when_the_write_fails(tmp_path, monkeypatch):
    from dem import checkpoint

    key = {"scene_digest": "abc"}
    path = checkpoint.save_checkpoint(tmp_path, key=key, step=10, state={"x": [1.0, 2.0]},
                                      observers={})
    monkeypatch.setattr(checkpoint.os, "fsync", failing_fsync)
    with pytest.raises(OSError, match="disk failed"):
        checkpoint.save_checkpoint(tmp_path, key=key, step=20, state={"x": [3.0, 4.0]},
                                   observers={})
    assert os.listdir(tmp_path) == [path.name]
    payload = checkpoint.read_checkpoint(path)
    assert payload["step"] == 10 and payload["state"] == {"x": [1.0, 2.0]}
