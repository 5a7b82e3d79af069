"""Pilot-plant measurements for `lyodrum fit`: a CSV or Parquet table with `time_s` and any of
the time-series columns lyodrum writes, with optional `<column>_sd` standard deviations.

Every check runs before anything is computed or written; a table that fails one is an
InputError naming the file, the column (and row) and the reason.
"""
from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path

import numpy as np

from coupling.errors import InputError
from coupling.estimate.reduced_run import TS_COLUMNS

#: the columns a fit can use: every time-series column lyodrum writes (docs/outputs.md §8; which
#: instrument measures which: docs/commands.md "Fitting to pilot data")
MEASURABLE = tuple(c for c in TS_COLUMNS if c != "time_s")
SD_SUFFIX = "_sd"


@dataclass(frozen=True)
class Measurements:
    path: str
    time_s: np.ndarray  # (n,) increasing
    values: dict  # column -> (n,) float, NaN where not measured
    sd: dict  # column -> (n,) float or None (then estimated from the residuals)

    @property
    def columns(self) -> list[str]:
        return list(self.values)

    def count(self, column: str) -> int:
        return int(np.isfinite(self.values[column]).sum())


def read_measurements(path) -> Measurements:
    """The table at `path`, checked (module docstring)."""
    import pandas as pd

    file = str(path)
    p = Path(path)
    suffix = p.suffix.lower()
    if suffix not in (".csv", ".parquet"):
        raise InputError(file, (), "expected a .csv or .parquet table of measurements")
    if not p.is_file():
        raise InputError(file, (), "no such data file")
    try:
        # the names as written: pandas renames a CSV's second "X" to "X.1", and pyarrow refuses
        # a Parquet table with a name twice before pandas sees its columns
        header = _header(p, suffix)
        if len(set(header)) != len(header):
            dup = next(c for c in header if header.count(c) > 1)
            raise InputError(file, dup, "the column is given twice")
        table = pd.read_csv(p) if suffix == ".csv" else pd.read_parquet(p)
    except InputError:
        raise
    except Exception as exc:  # pandas and pyarrow raise many kinds for a broken file
        raise InputError(file, (), f"cannot read the table: {' '.join(str(exc).split())[:160]}") from None
    columns = [str(c) for c in table.columns]
    if "time_s" not in columns:
        raise InputError(file, "time_s", "no time_s column (the process time of each row, in s)")
    time = _numbers(table["time_s"], file, "time_s")
    bad = np.flatnonzero(~np.isfinite(time))
    if bad.size:
        raise InputError(file, "time_s", f"row {bad[0] + 1}: a time is missing or not finite")
    if time.size == 0:
        raise InputError(file, (), "the table has no rows")
    if time[0] < 0:
        raise InputError(file, "time_s", f"row 1: a negative time ({time[0]:g} s)")
    steps = np.flatnonzero(np.diff(time) <= 0)
    if steps.size:
        i = steps[0] + 1
        raise InputError(file, "time_s", f"row {i + 1}: times must increase ({time[i]:g} s after "
                         f"{time[i - 1]:g} s)")
    values, sd = {}, {}
    for c in columns:
        if c == "time_s" or c.endswith(SD_SUFFIX) and c[:-len(SD_SUFFIX)] in MEASURABLE:
            continue
        if c not in MEASURABLE:
            raise InputError(file, c, "unknown column: expected time_s and any of "
                             + ", ".join(MEASURABLE) + f" (each with an optional {SD_SUFFIX} column)")
        v = _numbers(table[c], file, c)
        if np.isinf(v).any():
            raise InputError(file, c, f"row {np.flatnonzero(np.isinf(v))[0] + 1}: not finite")
        if not np.isfinite(v).any():
            raise InputError(file, c, "the column holds no value (leave it out)")
        values[c] = v
    for c in columns:
        if not c.endswith(SD_SUFFIX) or c == "time_s":
            continue
        base = c[:-len(SD_SUFFIX)]
        if base not in MEASURABLE:
            continue
        if base not in values:
            raise InputError(file, c, f"a standard deviation without its column {base}")
        s = _numbers(table[c], file, c)
        has = np.isfinite(values[base])
        neg = np.flatnonzero(has & ~(s > 0))
        if neg.size:
            i = neg[0]
            what = "missing" if np.isnan(s[i]) else f"{s[i]:g}, not positive"
            raise InputError(file, c, f"row {i + 1}: the standard deviation of a measured value is {what}")
        sd[base] = s
    if not values:
        raise InputError(file, (), "no measured column: give at least one of " + ", ".join(MEASURABLE))
    return Measurements(file, time, values, {c: sd.get(c) for c in values})


def _header(p: Path, suffix: str) -> list[str]:
    """The column names as the file writes them (duplicates kept)."""
    if suffix == ".parquet":
        import pyarrow.parquet as pq

        return [str(c) for c in pq.read_schema(p).names]
    import csv

    with open(p, newline="", encoding="utf-8-sig", errors="replace") as fh:
        for row in csv.reader(fh):
            if row:  # pandas skips blank lines before the header too
                return row
    return []


def _numbers(series, file: str, column: str) -> np.ndarray:
    import pandas as pd

    v = pd.to_numeric(series, errors="coerce")
    text = series.astype(str).str.strip()
    wrong = v.isna() & series.notna() & ~text.str.lower().isin(("", "nan", "na", "null"))
    if wrong.any():
        i = int(np.flatnonzero(wrong.to_numpy())[0])
        raise InputError(file, column, f"row {i + 1}: {series.iloc[i]!r} is not a number")
    return v.to_numpy(dtype=float)
