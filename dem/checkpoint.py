"""Checkpoints of a DEM run: the simulation's state and its observers', written atomically.

A checkpoint is one file, ``DIR/checkpoint.pkl``, replaced atomically each time (temporary file
in DIR, fsync, `os.replace`): a run killed at any moment leaves either the previous checkpoint or
the new one. It holds

- ``key``: what the run must share to be resumed from it (the scene digest and the options of
  the command line that change the run), compared field by field on resume;
- ``step``: the number of time steps done; ``state``: `Simulation.get_state()`;
- ``observers``: each observer's state (so that a resumed run reports what an uninterrupted
  one would).

Resuming restores exactly this state, so the resumed run continues bit for bit, provided the
simulation is deterministic and `advance(a); advance(b)` equals `advance(a + b)`.
"""
from __future__ import annotations

import os
import pickle
import tempfile
from pathlib import Path

CHECKPOINT_NAME = "checkpoint.pkl"
FORMAT = 1


class CheckpointMismatch(ValueError):
    """The checkpoint in DIR belongs to another scene or other settings."""

    def __init__(self, path: Path, keys: list[str]):
        self.path, self.keys = path, keys
        super().__init__(f"{path}: the checkpoint was made with other settings: {', '.join(keys)}")


def checkpoint_path(directory) -> Path:
    return Path(directory) / CHECKPOINT_NAME


def save_checkpoint(directory, *, key: dict, step: int, state, observers: dict,
                    extra: dict | None = None) -> Path:
    """Write the checkpoint of DIR atomically. Returns its path."""
    path = checkpoint_path(directory)
    path.parent.mkdir(parents=True, exist_ok=True)
    payload = {"format": FORMAT, "key": dict(key), "step": int(step), "state": state,
               "observers": observers, "extra": dict(extra or {})}
    fd, tmp = tempfile.mkstemp(prefix=f".{path.name}.", suffix=".tmp", dir=path.parent)
    try:
        with os.fdopen(fd, "wb") as f:
            pickle.dump(payload, f, protocol=pickle.HIGHEST_PROTOCOL)
            f.flush()
            os.fsync(f.fileno())
        os.chmod(tmp, 0o644)  # mkstemp makes it private; a checkpoint is an ordinary output
        os.replace(tmp, path)
    except BaseException:
        if os.path.exists(tmp):
            os.unlink(tmp)
        raise
    return path


def load_checkpoint(directory, key: dict) -> dict | None:
    """The checkpoint of DIR, or None when there is none.

    Raises
    ------
    CheckpointMismatch
        Its key differs from `key` (names the differing fields), or it is unreadable.
    """
    path = checkpoint_path(directory)
    if not path.exists():
        return None
    try:
        with open(path, "rb") as f:
            payload = pickle.load(f)
    except Exception:  # a foreign or truncated file: never silently restart over it
        raise CheckpointMismatch(path, ["(unreadable checkpoint file)"]) from None
    if not isinstance(payload, dict) or payload.get("format") != FORMAT:
        raise CheckpointMismatch(path, ["format"])
    theirs = payload["key"]
    differ = sorted(k for k in set(key) | set(theirs) if key.get(k) != theirs.get(k))
    if differ:
        raise CheckpointMismatch(path, differ)
    return payload
