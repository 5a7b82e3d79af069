"""Atomic output files: tables (CSV or Parquet by suffix), text and bytes (docs/outputs.md §1
"Output files": "Tables are written as CSV or Parquet by the file's suffix, always atomically").

Every writer goes through :func:`atomic_output`: the content is written to a temporary file in
the target's own directory (so the final rename stays on one file system), flushed and fsynced,
then moved over the target with ``os.replace`` (atomic on POSIX) and the directory entry is
fsynced. A reader therefore sees the old file or the new one, never a half-written file — also
after Ctrl-C or a crash, which leaves at most a hidden ``.NAME.*.tmp`` that is removed on error.

Also the JSON side of the output layer: :func:`json_text` (strict JSON, ``NaN`` -> ``null``) and
:func:`flatten_fields` (one sweep row from a nested result).

Parquet files carry metadata (scene digest, effects, code version, ...) in their schema
metadata under the key ``lyodrum`` (a JSON object); CSV has no place for it and writes none.
"""
from __future__ import annotations

import contextlib
import dataclasses
import json
import math
import os
import tempfile
from collections.abc import Iterator, Mapping
from pathlib import Path

import numpy as np
import pandas as pd
import pyarrow as pa
import pyarrow.parquet as pq

from coupling.errors import STEERING, InputError

TABLE_SUFFIXES = (".csv", ".parquet")
METADATA_KEY = b"lyodrum"
# Read once at import (setting it is the only way to read it, and not thread-safe later).
_UMASK = os.umask(0o022)
os.umask(_UMASK)


def table_format(path: str | os.PathLike, option: str = "") -> str:
    """``"csv"`` or ``"parquet"`` from the file's suffix (case-insensitive).

    Raises
    ------
    InputError
        For any other suffix (``option`` names the command-line option, e.g. ``--timeseries``).
    """
    suffix = Path(path).suffix.lower()
    if suffix not in TABLE_SUFFIXES:
        raise InputError(path, option, f"a table must end in .csv or .parquet, not {suffix or 'nothing'!r}")
    return suffix[1:]


def check_output_path(path: str | os.PathLike, option: str = "", table: bool = False) -> Path:
    """Check before any work that ``path`` can be written: its directory exists and takes a new
    file (one is created there and removed again: permissions alone miss read-only and virtual
    file systems, and root passes every permission check), and (for a table) its suffix is
    known. Returns the path; raises ``InputError``."""
    p = Path(path)
    if table:
        table_format(p, option)
    parent = p.parent if str(p.parent) else Path(".")
    if not parent.is_dir():
        raise InputError(path, option, f"the directory {str(parent)!r} does not exist")
    if not os.access(parent, os.W_OK):
        raise InputError(path, option, f"the directory {str(parent)!r} is not writable")
    if p.is_dir():
        raise InputError(path, option, "is a directory")
    probe_writable(p, option)
    return p


def probe_writable(path: str | os.PathLike, option: str = "") -> None:
    """Create and remove a temporary file beside ``path`` (where `atomic_output` will write);
    ``InputError`` naming the option when that fails."""
    p = Path(path)
    parent = p.parent if str(p.parent) else Path(".")
    try:
        fd, tmp = tempfile.mkstemp(dir=parent, prefix=f".{p.name}.", suffix=".probe")
        os.close(fd)
        os.unlink(tmp)
    except OSError as exc:
        raise InputError(path, option, f"cannot be written: a file in {str(parent)!r} cannot be "
                         f"created ({exc.strerror or exc})") from None


def _same_file(a: Path, b: Path) -> bool:
    """The same file, through symlinks (resolved paths) or hard links (an existing inode)."""
    if a.resolve() == b.resolve():
        return True
    try:
        return a.exists() and b.exists() and os.path.samefile(a, b)
    except OSError:
        return False


def check_distinct_paths(inputs: list[tuple[str, object]], outputs: list[tuple[str, object]]
                         ) -> None:
    """Refuse an output that is an input (it would be overwritten) or another output (only one
    would be kept). ``inputs`` and ``outputs`` are ``(what, path)`` pairs (``what``: an option
    such as ``--plot``, or ``"the scene"``); None paths are skipped. Raises ``InputError``."""
    ins = [(w, Path(p)) for w, p in inputs if p is not None]
    outs = [(w, Path(p)) for w, p in outputs if p is not None]
    for k, (what, path) in enumerate(outs):
        for in_what, in_path in ins:
            if _same_file(path, in_path):
                raise InputError(path, what, f"is {in_what} ({in_path}) that this command reads: "
                                 "writing it would overwrite it")
        for other_what, other in outs[:k]:
            if _same_file(path, other):
                raise InputError(path, (other_what, what), "the same file for two outputs: only "
                                 "one of them would be kept")


def _fsync_dir(directory: Path) -> None:
    with contextlib.suppress(OSError):  # not every file system lets a directory be opened
        fd = os.open(directory, os.O_RDONLY)
        try:
            os.fsync(fd)
        finally:
            os.close(fd)


@contextlib.contextmanager
def atomic_output(path: str | os.PathLike) -> Iterator[Path]:
    """Yield a temporary path next to ``path``; on a clean exit fsync it and move it onto
    ``path``; on an exception remove it and leave ``path`` untouched.

    For writers that need a file name (rerun's ``save``, pyarrow): they must have closed the
    file when the ``with`` block ends.
    """
    target = Path(path)
    directory = target.parent if str(target.parent) else Path(".")
    fd, tmp_name = tempfile.mkstemp(dir=directory, prefix=f".{target.name}.", suffix=".tmp")
    os.close(fd)
    tmp = Path(tmp_name)
    try:
        yield tmp
        with open(tmp, "rb+") as f:
            os.fsync(f.fileno())
        os.chmod(tmp, 0o666 & ~_UMASK)  # mkstemp makes 0600; give the usual mode
        os.replace(tmp, target)
    except BaseException:
        with contextlib.suppress(FileNotFoundError):
            tmp.unlink()
        raise
    _fsync_dir(directory)


def atomic_write_bytes(path: str | os.PathLike, data: bytes) -> None:
    """Write ``data`` to ``path`` atomically."""
    with atomic_output(path) as tmp:
        with open(tmp, "wb") as f:
            f.write(data)


def atomic_write_text(path: str | os.PathLike, text: str, encoding: str = "utf-8") -> None:
    """Write ``text`` to ``path`` atomically (JSON summaries, reports)."""
    atomic_write_bytes(path, text.encode(encoding))


def write_table(df: pd.DataFrame, path: str | os.PathLike, metadata: Mapping | None = None,
                option: str = "") -> None:
    """Write ``df`` as CSV or Parquet by the suffix of ``path``, atomically, without the index.

    ``metadata`` (JSON-serialisable: scene digest, effects, code version, ...) goes into the
    Parquet schema metadata under ``lyodrum``; CSV ignores it. Missing values (``NaN``) are
    empty fields in CSV and nulls in Parquet.

    Raises
    ------
    InputError
        For a suffix other than ``.csv`` or ``.parquet``.
    """
    fmt = table_format(path, option)
    with atomic_output(path) as tmp:
        if fmt == "csv":
            df.to_csv(tmp, index=False)
        else:
            table = pa.Table.from_pandas(df, preserve_index=False)
            if metadata is not None:
                merged = dict(table.schema.metadata or {})
                merged[METADATA_KEY] = json.dumps(dict(metadata), sort_keys=True, default=str).encode()
                table = table.replace_schema_metadata(merged)
            pq.write_table(table, tmp)


def read_table(path: str | os.PathLike) -> pd.DataFrame:
    """Read a table written by :func:`write_table` (CSV or Parquet by suffix)."""
    fmt = table_format(path)
    return pd.read_csv(path) if fmt == "csv" else pd.read_parquet(path)


def table_metadata(path: str | os.PathLike) -> dict:
    """The ``lyodrum`` metadata of a Parquet table (``{}`` for CSV or none stored)."""
    if table_format(path) == "csv":
        return {}
    meta = pq.read_schema(path).metadata or {}
    return json.loads(meta[METADATA_KEY]) if METADATA_KEY in meta else {}


def json_ready(obj):
    """``obj`` with numpy scalars/arrays, tuples, paths and dataclasses turned into plain JSON
    values, and every non-finite float (NaN, ±inf) into ``None`` (JSON ``null``)."""
    if dataclasses.is_dataclass(obj) and not isinstance(obj, type):
        obj = dataclasses.asdict(obj)
    if isinstance(obj, Mapping):
        return {str(k): json_ready(v) for k, v in obj.items()}
    if isinstance(obj, np.ndarray):
        return [json_ready(v) for v in obj.tolist()]
    if isinstance(obj, (list, tuple)):
        return [json_ready(v) for v in obj]
    if isinstance(obj, np.generic):
        obj = obj.item()
    if isinstance(obj, float):
        return obj if math.isfinite(obj) else None
    if isinstance(obj, os.PathLike):
        return os.fspath(obj)
    return obj


#: characters JSON may leave raw that steer a terminal (C1 controls, DEL, bidirectional
#: overrides): written as \u escapes, which read back as the same characters
_JSON_STEERING = {c: f"\\u{c:04x}" for c in STEERING if c >= 0x20}  # json escapes the C0


def json_text(obj, indent: int | None = 2) -> str:
    """Strict JSON text of ``obj`` (via :func:`json_ready`; never ``NaN`` or ``Infinity``); no
    raw character in it steers a terminal (a scene's name is the user's text)."""
    text = json.dumps(json_ready(obj), indent=indent, allow_nan=False, ensure_ascii=False)
    return text.translate(_JSON_STEERING)


def flatten_fields(obj: Mapping, prefix: str = "") -> dict:
    """One row of scalars from a nested result (docs/outputs.md §7): nested fields joined
    with dots (``indicators.temperature_rise.lag_s``), a two-element list as ``.low`` and
    ``.high`` (also a ``None`` interval, ``*_ci_s``, so every row has the same columns); other
    lists are kept as JSON text."""
    row: dict = {}
    for key, value in obj.items():
        name = f"{prefix}{key}"
        if isinstance(value, Mapping):
            row.update(flatten_fields(value, name + "."))
        elif isinstance(value, (list, tuple)) and len(value) == 2:
            row[name + ".low"], row[name + ".high"] = json_ready(value[0]), json_ready(value[1])
        elif value is None and str(key).endswith("_ci_s"):
            row[name + ".low"], row[name + ".high"] = None, None
        elif isinstance(value, (list, tuple)):
            row[name] = json_text(value, indent=None)
        else:
            row[name] = json_ready(value)
    return row
