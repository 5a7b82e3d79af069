"""Checkpoints of a DEM run: the simulation's state and its observers', written atomically.

A checkpoint is one file, ``DIR/checkpoint.npz``, replaced atomically each time (temporary file
in DIR, fsync, `os.replace`): a run killed at any moment leaves either the previous checkpoint or
the new one. It holds

- ``key``: what the run must share to be resumed from it (the scene digest and the options of
  the command line that change the run), compared field by field on resume;
- ``step``: the number of time steps done; ``state``: `Simulation.get_state()`;
- ``observers``: each observer's state (so that a resumed run reports what an uninterrupted
  one would).

Format: a numpy ``.npz`` of plain numeric arrays ``a0, a1, ...`` and one member ``meta``, the
UTF-8 bytes of a JSON object: ``format``, ``key``, ``step``, the nested state as a JSON tree
whose arrays refer to the members by index (`encode_tree`), and each member's dtype and shape.
Nothing in it is code: it is read with ``allow_pickle=False``, and every member is checked
against ``meta`` (names, dtypes, shapes; numeric dtypes only) and the key against the run's
before any of it is used. A ``checkpoint.pkl`` of earlier versions is never read (unpickling
runs whatever code the file holds).

Resuming restores exactly this state, so the resumed run continues bit for bit, provided the
simulation is deterministic and `advance(a); advance(b)` equals `advance(a + b)`: floats are
kept as float64 arrays or as JSON numbers written with Python's shortest round-trip repr.
"""
from __future__ import annotations

import io
import json
import math
import os
import tempfile
from pathlib import Path

import numpy as np

CHECKPOINT_NAME = "checkpoint.npz"
#: the pickled checkpoint of earlier versions: refused, never read
LEGACY_NAME = "checkpoint.pkl"
FORMAT = 2
#: dtype kinds a member may have: bool, signed and unsigned integers, floats
_KINDS = "biuf"
#: the deepest nesting of the state tree (the observers' states are a few levels deep)
MAX_DEPTH = 32


class CheckpointMismatch(ValueError):
    """The checkpoint in DIR belongs to another scene or other settings, or is unreadable."""

    def __init__(self, path: Path, keys: list[str], reason: str | None = None):
        self.path, self.keys = path, keys
        self.reason = reason or "the checkpoint was made with other settings"
        super().__init__(f"{path}: {self.reason}: {', '.join(keys)}")


class CheckpointInvalid(CheckpointMismatch):
    """The file in DIR is not a checkpoint this version writes (foreign, corrupt, planted)."""

    def __init__(self, path: Path, reason: str):
        super().__init__(path, [], reason)


def checkpoint_path(directory) -> Path:
    return Path(directory) / CHECKPOINT_NAME


# ------------------------------------------------------------------ the state as JSON + arrays
def encode_tree(obj, arrays: list) -> object:
    """A JSON-ready tree of ``obj`` (dicts with string keys, lists, tuples, None, bools, ints,
    floats, strings, numpy arrays and scalars); arrays are appended to ``arrays`` and referred
    to by index. Every container is tagged, so `decode_tree` restores the same types."""
    if obj is None or isinstance(obj, (bool, str)):
        return obj
    if isinstance(obj, int) and not isinstance(obj, np.integer):
        return {"i": str(obj)}  # as text: JSON readers may round big integers
    if isinstance(obj, float) and not isinstance(obj, np.floating):
        return obj if math.isfinite(obj) else {"f": repr(obj)}
    if isinstance(obj, np.ndarray) or isinstance(obj, np.generic):
        a = np.asarray(obj)
        if a.dtype.kind not in _KINDS:
            raise TypeError(f"a checkpoint keeps numeric arrays only, not {a.dtype}")
        arrays.append(np.array(a, order="C"))  # (ascontiguousarray would make 0-d 1-d)
        return {"a" if isinstance(obj, np.ndarray) else "s": len(arrays) - 1}
    if isinstance(obj, dict):
        items = []
        for k, v in obj.items():
            if not isinstance(k, str):
                raise TypeError(f"a checkpoint's dict keys are strings, not {type(k).__name__}")
            items.append([k, encode_tree(v, arrays)])
        return {"d": items}
    if isinstance(obj, list):
        return {"l": [encode_tree(v, arrays) for v in obj]}
    if isinstance(obj, tuple):
        return {"t": [encode_tree(v, arrays) for v in obj]}
    raise TypeError(f"a checkpoint cannot hold a {type(obj).__name__}")


def decode_tree(node, arrays: list, depth: int = 0):
    """Inverse of `encode_tree`; ValueError on anything it would not have written."""
    if depth > MAX_DEPTH:
        raise ValueError("the state is nested too deep")
    if node is None or isinstance(node, (bool, str, float)):
        return node
    if isinstance(node, int):
        raise ValueError("an untagged integer in the state")
    if not isinstance(node, dict) or len(node) != 1:
        raise ValueError(f"an unknown node in the state: {str(node)[:40]}")
    (tag, value), = node.items()
    if tag == "i" and isinstance(value, str) and value.lstrip("-").isdigit() and len(value) < 40:
        return int(value)
    if tag == "f" and value in ("nan", "inf", "-inf"):
        return float(value)
    if tag in ("a", "s") and isinstance(value, int) and not isinstance(value, bool) and (
            0 <= value < len(arrays)):
        a = arrays[value]
        if tag == "a":
            return a
        if a.ndim != 0:
            raise ValueError("a scalar member that is not 0-dimensional")
        return a[()]
    if tag == "d" and isinstance(value, list):
        out = {}
        for item in value:
            if not (isinstance(item, list) and len(item) == 2 and isinstance(item[0], str)):
                raise ValueError("a malformed dict in the state")
            out[item[0]] = decode_tree(item[1], arrays, depth + 1)
        return out
    if tag in ("l", "t") and isinstance(value, list):
        items = [decode_tree(v, arrays, depth + 1) for v in value]
        return items if tag == "l" else tuple(items)
    raise ValueError(f"an unknown node in the state: {tag!r:.20}")


# ------------------------------------------------------------------ writing and reading
def save_checkpoint(directory, *, key: dict, step: int, state, observers: dict,
                    extra: dict | None = None) -> Path:
    """Write the checkpoint of DIR atomically. Returns its path."""
    path = checkpoint_path(directory)
    path.parent.mkdir(parents=True, exist_ok=True)
    arrays: list[np.ndarray] = []
    tree = encode_tree({"state": state, "observers": observers, "extra": dict(extra or {})},
                       arrays)
    meta = {"format": FORMAT, "key": encode_tree(dict(key), []), "step": int(step),
            "tree": tree,
            "members": [{"dtype": a.dtype.str, "shape": list(a.shape)} for a in arrays]}
    members = {f"a{k}": a for k, a in enumerate(arrays)}
    members["meta"] = np.frombuffer(json.dumps(meta, allow_nan=False).encode(), np.uint8)
    fd, tmp = tempfile.mkstemp(prefix=f".{path.name}.", suffix=".tmp", dir=path.parent)
    try:
        with os.fdopen(fd, "wb") as f:
            np.savez(f, **members)
            f.flush()
            os.fsync(f.fileno())
        os.chmod(tmp, 0o644)  # mkstemp makes it private; a checkpoint is an ordinary output
        os.replace(tmp, path)
    except BaseException:
        if os.path.exists(tmp):
            os.unlink(tmp)
        raise
    return path


def read_checkpoint(path) -> dict:
    """The payload of a checkpoint file (``format``, ``key``, ``step``, ``state``,
    ``observers``, ``extra``), verified against its own ``meta``.

    Raises
    ------
    CheckpointInvalid
        The file is not a checkpoint of this format: unreadable, corrupt, a member that is not
        a plain numeric array or differs from what ``meta`` records.
    """
    path = Path(path)
    try:
        with open(path, "rb") as f:
            data = f.read()
        with np.load(io.BytesIO(data), allow_pickle=False) as z:
            files = list(z.files)
            if "meta" not in files:
                raise ValueError("no meta member")
            raw = z["meta"]
            if raw.dtype != np.uint8 or raw.ndim != 1:
                raise ValueError("the meta member is not bytes")
            meta = json.loads(raw.tobytes().decode("utf-8"))
            if not isinstance(meta, dict) or meta.get("format") != FORMAT:
                raise ValueError(f"format {meta.get('format') if isinstance(meta, dict) else '?'}"
                                 f", this version reads format {FORMAT}")
            specs = meta.get("members")
            if not isinstance(specs, list) or sorted(files) != sorted(
                    ["meta"] + [f"a{k}" for k in range(len(specs))]):
                raise ValueError("its members are not the ones its meta lists")
            arrays = []
            for k, spec in enumerate(specs):
                a = z[f"a{k}"]
                if not isinstance(spec, dict) or a.dtype.kind not in _KINDS or (
                        a.dtype.str != spec.get("dtype")) or list(a.shape) != spec.get("shape"):
                    raise ValueError(f"member a{k} ({a.dtype}, shape {a.shape}) is not what its "
                                     "meta records")
                arrays.append(a)
        step = meta.get("step")
        if isinstance(step, bool) or not isinstance(step, int) or step < 0:
            raise ValueError("no step count")
        tree = decode_tree(meta.get("tree"), arrays)
        key = decode_tree(meta.get("key"), [])
        if not (isinstance(tree, dict) and isinstance(key, dict)
                and {"state", "observers", "extra"} <= set(tree)
                and all(isinstance(tree[k], dict) for k in ("state", "observers", "extra"))):
            raise ValueError("no state, observers or key")
    except (OSError, EOFError, MemoryError) as exc:
        raise CheckpointInvalid(path, f"cannot read the checkpoint ({type(exc).__name__})") from None
    except RecursionError:
        raise CheckpointInvalid(path, "not a checkpoint of lyodrum: nested too deep") from None
    except Exception as exc:  # a foreign, truncated or planted file: zip, zlib, json, values
        text = " ".join(str(exc).split())[:100]
        raise CheckpointInvalid(path, f"not a checkpoint of lyodrum ({type(exc).__name__}: "
                                      f"{text})") from None
    return {"format": FORMAT, "key": key, "step": step, **tree}


def load_checkpoint(directory, key: dict) -> dict | None:
    """The checkpoint of DIR, or None when there is none.

    Raises
    ------
    CheckpointInvalid
        It is not a checkpoint of this format (see `read_checkpoint`), or DIR holds only a
        pickled checkpoint of an earlier version (never unpickled: it could run code).
    CheckpointMismatch
        Its key differs from `key` (names the differing fields).
    """
    path = checkpoint_path(directory)
    if not path.exists():
        legacy = Path(directory) / LEGACY_NAME
        if legacy.exists():
            raise CheckpointInvalid(legacy, "a pickled checkpoint (earlier versions) is not read: "
                                            "unpickling runs whatever code the file holds")
        return None
    payload = read_checkpoint(path)
    theirs = payload["key"]
    differ = sorted(k for k in set(key) | set(theirs) if key.get(k) != theirs.get(k))
    if differ:
        raise CheckpointMismatch(path, differ)
    return payload
