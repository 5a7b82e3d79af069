"""DEM checkpoints (`dem.checkpoint`): the round trip, the key compared field by field, and the
refusal of a foreign, truncated or other-format file (never a silent restart over it)."""
import os
import pickle

import numpy as np
import pytest

from dem.checkpoint import (CHECKPOINT_NAME, FORMAT, CheckpointMismatch, checkpoint_path,
                            load_checkpoint, save_checkpoint)

KEY = {"scene_digest": "abc", "duration": 10.0, "trajectory_every": None}


def test_round_trip_and_no_checkpoint(tmp_path):
    assert load_checkpoint(tmp_path, KEY) is None
    state = {"x": np.arange(6.0).reshape(2, 3), "step": 7}
    path = save_checkpoint(tmp_path / "run", key=KEY, step=7, state=state,
                           observers={"flow": [1, 2]}, extra={"resumes": 1})
    assert path == checkpoint_path(tmp_path / "run") and path.name == CHECKPOINT_NAME
    got = load_checkpoint(tmp_path / "run", dict(KEY))
    assert got["step"] == 7 and got["observers"] == {"flow": [1, 2]}
    assert got["extra"] == {"resumes": 1} and got["format"] == FORMAT
    np.testing.assert_array_equal(got["state"]["x"], state["x"])
    assert oct(os.stat(path).st_mode & 0o777) == oct(0o644)
    assert [p.name for p in path.parent.iterdir()] == [CHECKPOINT_NAME]  # no temporary left


def test_a_newer_checkpoint_replaces_the_old(tmp_path):
    save_checkpoint(tmp_path, key=KEY, step=1, state={"x": np.zeros(2)}, observers={})
    save_checkpoint(tmp_path, key=KEY, step=2, state={"x": np.zeros(2)}, observers={})
    assert load_checkpoint(tmp_path, KEY)["step"] == 2


def test_other_settings_are_named_field_by_field(tmp_path):
    save_checkpoint(tmp_path, key=KEY, step=1, state={"x": np.zeros(2)}, observers={})
    other = {**KEY, "duration": 20.0, "record": "x.rrd"}
    with pytest.raises(CheckpointMismatch) as info:
        load_checkpoint(tmp_path, other)
    assert info.value.keys == ["duration", "record"]
    assert "duration, record" in str(info.value)


@pytest.mark.parametrize("content", [b"not an npz", b"PK\x03\x04 truncated zip",
                                     pickle.dumps({"format": FORMAT, "key": KEY})])
def test_foreign_files_are_refused(tmp_path, content):
    """A file that is not a checkpoint of this format (a pickle is never unpickled) is refused,
    naming itself, never read as a fresh start."""
    (tmp_path / CHECKPOINT_NAME).write_bytes(content)
    with pytest.raises(CheckpointMismatch) as info:
        load_checkpoint(tmp_path, KEY)
    assert CHECKPOINT_NAME in str(info.value)
