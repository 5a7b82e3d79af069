"""coupling.fit.data.read_measurements: every refused table is an InputError naming the file,
the column (and row) and the reason; an accepted table keeps its gaps as NaN, from CSV and
Parquet alike."""
from __future__ import annotations

import numpy as np
import pandas as pd
import pytest

from coupling.errors import InputError
from coupling.fit.data import read_measurements


def csv(tmp_path, text: str, name: str = "data.csv"):
    p = tmp_path / name
    p.write_text(text)
    return p


def refused(path, *words) -> str:
    with pytest.raises(InputError) as e:
        read_measurements(path)
    text = str(e.value)
    assert "\n" not in text
    assert text.startswith(f"{path}: "), text
    for w in words:
        assert w in text, text
    return text


@pytest.mark.parametrize("text, words", [
    ("t,T_mean_C\n0,1\n", ("time_s", "no time_s column")),
    ("time_s,T_bed\n0,1\n", ("T_bed: unknown column", "T_mean_C", "_sd")),
    ("time_s,T_mean_C,X_mean\n0,,0.3\n10,,0.2\n", ("T_mean_C: the column holds no value",)),
    ("time_s,T_mean_C\n0,1\n10,2\n10,3\n", ("time_s: row 3: times must increase (10 s after 10 s)",)),
    ("time_s,T_mean_C\n0,1\n10,2\n5,3\n", ("time_s: row 3: times must increase (5 s after 10 s)",)),
    ("time_s,T_mean_C\n-5,1\n10,2\n", ("time_s: row 1: a negative time (-5 s)",)),
    ("time_s,T_mean_C\n0,1\n,2\n", ("time_s: row 2: a time is missing",)),
    ("time_s,T_mean_C\n0,1\n10,abc\n", ("T_mean_C: row 2: 'abc' is not a number",)),
    ("time_s,T_mean_C\n0,1\nx,2\n", ("time_s: row 2: 'x' is not a number",)),
    ("time_s,T_mean_C\n0,1\n10,inf\n", ("T_mean_C: row 2: not finite",)),
    ("time_s,T_mean_C,T_mean_C_sd\n0,1,0.5\n10,2,-0.5\n",
     ("T_mean_C_sd: row 2: the standard deviation of a measured value is -0.5, not positive",)),
    ("time_s,T_mean_C,T_mean_C_sd\n0,1,0\n10,2,0.5\n",
     ("T_mean_C_sd: row 1: the standard deviation of a measured value is 0, not positive",)),
    ("time_s,T_mean_C,T_mean_C_sd\n0,1,0.5\n10,2,\n",
     ("T_mean_C_sd: row 2: the standard deviation of a measured value is missing",)),
    ("time_s,T_mean_C,T_mean_C_sd\n0,1,0.5\n10,2,abc\n", ("T_mean_C_sd: row 2: 'abc' is not a number",)),
    ("time_s,T_mean_C,X_mean_sd\n0,1,0.01\n10,2,0.01\n",
     ("X_mean_sd: a standard deviation without its column X_mean",)),
    ("time_s,T_bed_sd\n0,1\n", ("T_bed_sd: unknown column",)),
    ("time_s,T_mean_C,T_mean_C\n0,1,1\n10,2,2\n", ("T_mean_C: the column is given twice",)),
    ("time_s,time_s,X_mean\n0,0,0.3\n", ("time_s: the column is given twice",)),
    ("time_s,T_mean_C\n", ("the table has no rows",)),
    ("", ("cannot read the table",)),
    ("time_s\n0\n10\n", ("no measured column",)),
], ids=["no-time", "unknown", "empty-column", "equal-times", "decreasing", "negative-time",
        "missing-time", "abc", "abc-time", "inf", "sd-negative", "sd-zero", "sd-missing", "sd-abc",
        "sd-without-base", "sd-unknown-base", "duplicate", "duplicate-time", "no-rows", "empty-file",
        "no-measured-column"])
def test_refused_csv(tmp_path, text, words):
    refused(csv(tmp_path, text), *words)


def test_duplicate_column_in_parquet(tmp_path):
    import pyarrow as pa
    import pyarrow.parquet as pq

    p = tmp_path / "data.parquet"
    a = pa.array([0.0, 10.0])
    pq.write_table(pa.Table.from_arrays([a, a, a], names=["time_s", "X_mean", "X_mean"]), p)
    refused(p, "X_mean: the column is given twice")


def test_refused_files(tmp_path):
    refused(csv(tmp_path, "time_s,T_mean_C\n0,1\n", "data.txt"), "expected a .csv or .parquet")
    refused(tmp_path / "data.xlsx", "expected a .csv or .parquet")
    refused(tmp_path / "missing.csv", "no such data file")
    refused(tmp_path / "missing.parquet", "no such data file")
    (tmp_path / "dir.csv").mkdir()
    refused(tmp_path / "dir.csv", "no such data file")
    broken = tmp_path / "broken.parquet"
    broken.write_bytes(b"not parquet at all")
    refused(broken, "cannot read the table")


TABLE = pd.DataFrame({
    "time_s": [0.0, 60.0, 120.0, 180.0],
    "T_mean_C": [-40.0, np.nan, -30.0, -20.0],
    "T_mean_C_sd": [0.5, np.nan, 0.4, 0.5],  # no sd where nothing is measured: fine
    "X_mean": [0.33, 0.30, np.nan, 0.20],
})


@pytest.mark.parametrize("suffix", [".csv", ".parquet"])
def test_accepted_table_with_gaps_and_sd(tmp_path, suffix):
    p = tmp_path / f"data{suffix}"
    TABLE.to_csv(p, index=False) if suffix == ".csv" else TABLE.to_parquet(p, index=False)
    m = read_measurements(p)
    assert m.path == str(p)
    assert m.columns == ["T_mean_C", "X_mean"]
    np.testing.assert_array_equal(m.time_s, [0, 60, 120, 180])
    np.testing.assert_array_equal(m.values["T_mean_C"], [-40, np.nan, -30, -20])
    np.testing.assert_array_equal(m.values["X_mean"], [0.33, 0.30, np.nan, 0.20])
    np.testing.assert_array_equal(m.sd["T_mean_C"], [0.5, np.nan, 0.4, 0.5])
    assert m.sd["X_mean"] is None
    assert (m.count("T_mean_C"), m.count("X_mean")) == (3, 3)
    assert set(m.sd) == set(m.values)
