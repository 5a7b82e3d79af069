"""Design-space sweeps: the grid, one task per point, the table that resumes.

A sweep is the Cartesian product of ``--set KEY=V1,V2,...`` axes over a base scene. Each point
is the base scene loaded with the point's overrides and run with the reduced model; it becomes
one row: the swept keys with their values as typed, ``status`` (``ok``/``failed``), ``error``
(the one-line `InputError` message, or the internal error's short text), the `estimate --json`
fields flattened with dots (`coupling.output.tables.flatten_fields`) and ``point_id``.

``point_id`` identifies a point across runs: a hash of the base scene's digest, the content of
its statistics file, the swept values and, for a point that runs on its own calibration, that
calibration's key. `SweepTable` reads an earlier output with the same ``--out``, keeps its rows
whose ids are in the grid — ``ok`` rows and rows that failed in their task (a bad value fails
the same way again) — and writes the table atomically as points complete. Only a point whose
task was lost (error ``task lost: ...``: a worker died) is tried again.

The task functions (`run_point`, `calibrate_point`) run in Dask workers: they take plain values
(the scene's TOML text and absolute path, the overrides) and never raise for a bad point.
"""
from __future__ import annotations

import hashlib
import itertools
import json
import math
import time
from collections.abc import Mapping, Sequence
from dataclasses import dataclass
from pathlib import Path

STATUS_OK, STATUS_FAILED = "ok", "failed"
ID_COLUMN = "point_id"
MESSAGE_CHARS = 200  # longest error text kept in a row (InputError messages are one line)
LOST = "task lost: "  # error prefix of a point whose task never returned (a worker died, ...)


@dataclass(frozen=True)
class Point:
    """One grid point: its position in the grid, ``(key, value as typed)`` pairs and its id."""

    index: int
    values: tuple[tuple[str, str], ...]
    id: str
    calibration: str | None = None  # key of the calibration this point runs on, if any

    @property
    def overrides(self) -> list[str]:
        return [f"{k}={v}" for k, v in self.values]


def grid(axes: Sequence[tuple[str, Sequence[str]]]) -> list[tuple[tuple[str, str], ...]]:
    """The Cartesian product of the axes, the last axis varying fastest (one empty point for
    no axes)."""
    keys = [k for k, _ in axes]
    return [tuple(zip(keys, combo)) for combo in itertools.product(*(vals for _, vals in axes))]


def file_digest(path) -> str | None:
    """sha256 of a file's bytes, or None when it is not there."""
    try:
        return hashlib.sha256(Path(path).read_bytes()).hexdigest()
    except (OSError, TypeError):
        return None


def point_id(base_digest: str, statistics_digest: str | None, values, calibration=None) -> str:
    """The id matching a point across runs of the same sweep (see the module docstring)."""
    text = json.dumps({"scene": base_digest, "statistics": statistics_digest,
                       "point": [list(kv) for kv in values], "calibration": calibration},
                      separators=(",", ":"))
    return hashlib.sha256(text.encode()).hexdigest()[:24]


def plan(base_scene, axes, calibrations: Mapping | None = None) -> list[Point]:
    """The points of a sweep over ``base_scene`` (a loaded `Scene`), in grid order.

    ``calibrations`` maps a grid index to the calibration key of that point (``--calibrate``).
    """
    stats = base_scene.reduced.statistics
    stats_digest = file_digest(stats) if base_scene.reduced.contacts.model == "statistics" else None
    calibrations = calibrations or {}
    return [Point(i, values, point_id(base_scene.digest, stats_digest, values, calibrations.get(i)),
                  calibrations.get(i))
            for i, values in enumerate(grid(axes))]


# ------------------------------------------------------------------------------ the tasks
def short_error(exc: BaseException) -> str:
    """The one-line text of a failure: an InputError's own message, else ``Type: message``."""
    from coupling.errors import InputError

    text = str(exc) if isinstance(exc, InputError) else f"{type(exc).__name__}: {exc}"
    text = " ".join(text.split())
    return text if len(text) <= MESSAGE_CHARS else text[:MESSAGE_CHARS - 3] + "..."


def _one_numba_thread() -> None:
    """The sweep's parallelism is over points: one numba thread per task (also on a cluster
    whose workers were started without NUMBA_NUM_THREADS=1). The ensemble's results do not
    depend on the thread count (one random stream per replicate, `reduced.rng`)."""
    import numba

    if numba.get_num_threads() != 1:
        numba.set_num_threads(1)


def worker_kernels() -> dict:
    """What this process holds of the reduced model's compiled ensemble step: the variants made
    (`reduced.kernel.make_advance` is memoised, each variant compiled or loaded from numba's
    disk cache once) and how often they were asked for. ``client.run(worker_kernels)`` shows
    that a worker compiles once, not per point."""
    from reduced.kernel import make_advance

    info = make_advance.cache_info()
    return {"variants": info.currsize, "requests": info.hits + info.misses}


def failed_row(values, message: str) -> dict:
    row = dict(values)
    row.update({"status": STATUS_FAILED, "error": message})
    return row


def run_point(scene_text: str, scene_path: str, values, extra: Sequence[str] = (),
              calibration: Mapping | None = None) -> dict:
    """Task: one grid point -> its row (never raises for a bad point).

    Parameters
    ----------
    scene_text, scene_path
        The base scene's TOML and its absolute path (relative files are found from it).
    values
        ``(key, value as typed)`` pairs of the point.
    extra
        Further overrides that are not columns (the calibrated statistics file).
    calibration
        The result of `calibrate_point` when the point runs on its own calibration.
    """
    from coupling.scene.load import loads
    from coupling.output.tables import flatten_fields

    values = tuple(tuple(kv) for kv in values)
    if calibration is not None and calibration.get("status") != STATUS_OK:
        return failed_row(values, "calibration failed: " + str(calibration.get("error")))
    extra = list(extra)
    if calibration is not None:
        extra.append(f"reduced.statistics={json.dumps(calibration['file'])}")
    try:
        scene = loads(scene_text, scene_path, [f"{k}={v}" for k, v in values] + extra)
        _one_numba_thread()
        from coupling.estimate.reduced_run import estimate_fields, run_reduced

        out = run_reduced(scene, S=1.0)
    except Exception as exc:  # a bad point (InputError or other) fails alone, in its row
        return failed_row(values, short_error(exc) + _calibrate_hint(exc, calibration))
    row = dict(values)
    row.update({"status": STATUS_OK, "error": None})
    row.update(flatten_fields(estimate_fields(scene, out.summary)))
    return row


def _calibrate_hint(exc: BaseException, calibration) -> str:
    """What to do about a point refused for its mechanics: run the sweep with --calibrate."""
    from coupling.errors import InputError
    from coupling.statistics.file import MECHANICS_KEYS

    if (calibration is None and isinstance(exc, InputError)
            and set(exc.keys) & set(MECHANICS_KEYS) and "other mechanics" in exc.reason):
        return ("; a sweep over mechanical keys needs a calibration per mechanics: rerun with "
                "--calibrate (once per distinct mechanics, cached)")
    return ""


def calibrate_point(scene_text: str, scene_path: str, overrides: Sequence[str], out_file: str,
                    duration: float | None = None) -> dict:
    """Task: a short mechanics-only DEM calibration of one mechanics, written to ``out_file``.

    Returns ``{"status": "ok", "file": out_file, "wall_time_s": ..}`` or ``{"status": "failed",
    "error": text}``; a file already there (an earlier sweep) is reused.
    """
    t0 = time.perf_counter()
    if Path(out_file).is_file():
        return {"status": STATUS_OK, "file": out_file, "wall_time_s": 0.0, "cached": True}
    try:
        from coupling.statistics.calibrate import calibrate
        from coupling.scene.load import loads
        from coupling.statistics.file import write_statistics

        scene = loads(scene_text, scene_path, list(overrides))
        _one_numba_thread()
        stats = calibrate(scene, duration, progress=False)
        write_statistics(stats, out_file)
        from coupling.statistics import cache as calibration_cache

        calibration_cache.store(stats, scene)
    except Exception as exc:
        return {"status": STATUS_FAILED, "error": short_error(exc)}
    return {"status": STATUS_OK, "file": out_file, "wall_time_s": time.perf_counter() - t0,
            "cached": False}


def calibration_key(mechanics: Mapping, duration: float | None) -> str:
    """Cache key of a calibration: its mechanics (`statistics_file.mechanics_of`) and duration."""
    text = json.dumps({"mechanics": dict(mechanics), "duration_s": duration}, sort_keys=True)
    return hashlib.sha256(text.encode()).hexdigest()[:20]


# ------------------------------------------------------------------------------ the table
def _clean(value):
    """A cell read back from a table as a plain Python value (NaN -> None)."""
    if value is None:
        return None
    if hasattr(value, "item") and not isinstance(value, (str, bytes)):
        value = value.item()
    if isinstance(value, float) and not math.isfinite(value):
        return None
    return value


class SweepTable:
    """The output table of a sweep: rows by point id, written atomically in grid order.

    Parameters
    ----------
    path
        ``--out`` (``.csv`` or ``.parquet``).
    keys
        The swept keys, in ``--set`` order (the first columns, kept as strings).
    points
        The grid's points.
    metadata
        Parquet metadata (base scene, its digest, the axes).
    """

    #: flush when the time since the last write is this many times the last write's duration,
    #: so writing costs at most ~1/FLUSH_RATIO of the sweep (small tables: after every point)
    FLUSH_RATIO = 20.0

    def __init__(self, path, keys: Sequence[str], points: Sequence[Point], metadata=None):
        self.path = Path(path)
        self.keys = list(keys)
        self.points = list(points)
        self.metadata = dict(metadata or {})
        self.rows: dict[str, dict] = {}
        self.dropped = 0  # rows of an earlier table that are not points of this sweep
        self.added = 0  # rows added by this run (points evaluated now)
        self._dirty = False
        self._last_write = -math.inf
        self._write_s = 0.0

    def load_previous(self) -> int:
        """Keep the rows of an existing ``--out`` that are points of this grid (but lost tasks).

        Returns how many were kept; a table that cannot be read is ignored (it will be
        replaced), as are rows of other sweeps (counted in ``dropped``).
        """
        if not self.path.is_file():
            return 0
        try:
            df = self._read()
        except Exception:
            self.dropped = -1  # unreadable
            self._dirty = True
            return 0
        if ID_COLUMN not in df.columns:
            self.dropped = len(df)
            self._dirty = True
            return 0
        ids = {p.id for p in self.points}
        kept = 0
        for rec in df.to_dict("records"):
            rec = {k: _clean(v) for k, v in rec.items()}
            if rec.get(ID_COLUMN) not in ids:
                self.dropped += 1
            elif not str(rec.get("error") or "").startswith(LOST):
                self.rows[rec[ID_COLUMN]] = rec
                kept += 1
        self._dirty = self.dropped > 0
        return kept

    def _read(self):
        import pandas as pd

        if self.path.suffix.lower() == ".csv":
            # swept values stay as typed ("1e3" must not come back as 1000.0)
            return pd.read_csv(self.path, dtype={k: str for k in self.keys + [ID_COLUMN]})
        return pd.read_parquet(self.path)

    def done(self, point: Point) -> bool:
        return point.id in self.rows

    def add(self, point: Point, row: Mapping) -> None:
        row = dict(row)
        row[ID_COLUMN] = point.id
        self.rows[point.id] = row
        self.added += 1
        self._dirty = True

    def counts(self) -> dict:
        status = [self.rows[p.id].get("status") for p in self.points if p.id in self.rows]
        return {"ok": status.count(STATUS_OK), "failed": status.count(STATUS_FAILED)}

    def frame(self):
        """The rows of the points done so far, in grid order: swept keys, status, error, the
        estimate fields (in the order first seen), point_id."""
        import pandas as pd

        rows = [self.rows[p.id] for p in self.points if p.id in self.rows]
        head = self.keys + ["status", "error"]
        rest: dict[str, None] = {}
        for row in rows:
            for k in row:
                if k not in head and k != ID_COLUMN:
                    rest.setdefault(k)
        columns = head + list(rest) + [ID_COLUMN]
        df = pd.DataFrame([{c: row.get(c) for c in columns} for row in rows], columns=columns)
        for k in self.keys + ["status", "error", ID_COLUMN]:
            df[k] = [None if v is None or (not isinstance(v, str) and pd.isna(v)) else str(v)
                     for v in df[k]]
        return df

    def write(self) -> None:
        """Write the table now (atomically)."""
        from coupling.output.tables import write_table

        t0 = time.perf_counter()
        write_table(self.frame(), self.path, metadata=self.metadata, option="--out")
        self._write_s = time.perf_counter() - t0
        self._last_write = time.perf_counter()
        self._dirty = False

    def maybe_write(self) -> None:
        """Write if there are new rows and the last write is long enough ago (`FLUSH_RATIO`)."""
        if self._dirty and time.perf_counter() - self._last_write >= self.FLUSH_RATIO * self._write_s:
            self.write()

    def flush(self) -> None:
        if self._dirty or not self.path.exists():
            self.write()
