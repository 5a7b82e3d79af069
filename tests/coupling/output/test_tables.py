"""Tables by suffix, round trips, metadata, and atomicity of every writer."""
import json
import os

import numpy as np
import pandas as pd
import pytest

from coupling.output import tables
from coupling.errors import InputError
from coupling.output.tables import (
    atomic_output,
    atomic_write_bytes,
    atomic_write_text,
    check_output_path,
    read_table,
    table_metadata,
    write_table,
)


def _df():
    return pd.DataFrame({"replicate": np.array([0, 0, 1], dtype=np.int64), "bead": [0, 1, 0],
                         "T_C": [-26.7, 3.25, 19.0], "X": [0.2, 0.07, 0.0612345678901234],
                         "stage": np.array([2, 3, 4], dtype=np.int8),
                         "drying_time_s": [np.nan, 1.5e5, 123456.789]})


@pytest.mark.parametrize("suffix", [".csv", ".parquet", ".CSV"])
def test_round_trip(tmp_path, suffix):
    path = tmp_path / f"beads{suffix}"
    write_table(_df(), path)
    back = read_table(path)
    assert list(back.columns) == list(_df().columns)
    np.testing.assert_array_equal(back["X"].to_numpy(), _df()["X"].to_numpy())  # full precision
    assert np.isnan(back["drying_time_s"].iloc[0])
    assert back["drying_time_s"].iloc[2] == 123456.789
    assert os.listdir(tmp_path) == [path.name]  # no temporary left behind


def test_csv_leaves_never_dry_empty(tmp_path):
    path = tmp_path / "b.csv"
    write_table(_df(), path)
    first_row = path.read_text().splitlines()[1]
    assert first_row.endswith(",")  # drying_time_s empty
    assert path.read_text().splitlines()[0] == "replicate,bead,T_C,X,stage,drying_time_s"


def test_parquet_keeps_dtypes_nulls_and_metadata(tmp_path):
    import pyarrow.parquet as pq
    path = tmp_path / "ts.parquet"
    meta = {"scene_digest": "ab12", "effects": {"gravity": True, "drying": True}, "code_version": "0.1.0"}
    write_table(_df(), path, metadata=meta)
    assert table_metadata(path) == meta
    back = read_table(path)
    assert back["stage"].dtype == np.int8 and back["replicate"].dtype == np.int64
    assert pq.read_table(path).column("drying_time_s").null_count == 1  # NaN stored as null
    assert table_metadata(tmp_path / "x.csv") == {}


def test_unknown_suffix_is_an_input_error(tmp_path):
    with pytest.raises(InputError) as e:
        write_table(_df(), tmp_path / "beads.xlsx", option="--beads-out")
    assert "--beads-out" in str(e.value) and ".xlsx" in str(e.value)
    assert os.listdir(tmp_path) == []


def test_check_output_path(tmp_path):
    assert check_output_path(tmp_path / "a.parquet", "--timeseries", table=True) == tmp_path / "a.parquet"
    with pytest.raises(InputError, match="does not exist"):
        check_output_path(tmp_path / "missing" / "a.csv", "--timeseries", table=True)
    with pytest.raises(InputError, match="is a directory"):
        check_output_path(tmp_path, "--plot")
    with pytest.raises(InputError):
        check_output_path(tmp_path / "a.txt", "--timeseries", table=True)
    assert check_output_path(tmp_path / "a.txt", "--record") == tmp_path / "a.txt"


def test_a_failed_write_leaves_the_old_file(tmp_path):
    path = tmp_path / "summary.json"
    atomic_write_text(path, json.dumps({"drying_end_s": 1.0}))
    with pytest.raises(RuntimeError):
        with atomic_output(path) as tmp:
            tmp.write_text('{"drying_end_s": ')  # half written when the run dies
            raise RuntimeError("interrupted")
    assert json.loads(path.read_text()) == {"drying_end_s": 1.0}
    assert os.listdir(tmp_path) == ["summary.json"]


def test_a_failed_table_write_leaves_the_old_table(tmp_path, monkeypatch):
    path = tmp_path / "ts.parquet"
    write_table(_df(), path)
    before = path.read_bytes()

    def broken(table, where):
        with open(where, "wb") as f:
            f.write(b"PAR1 partial")
        raise OSError("disk full")
    monkeypatch.setattr(tables.pq, "write_table", broken)
    with pytest.raises(OSError):
        write_table(_df().iloc[:1], path)
    assert path.read_bytes() == before
    assert os.listdir(tmp_path) == ["ts.parquet"]


def test_atomic_bytes_and_mode(tmp_path):
    path = tmp_path / "f.bin"
    atomic_write_bytes(path, b"\x00\x01")
    assert path.read_bytes() == b"\x00\x01"
    assert path.stat().st_mode & 0o777 == 0o666 & ~tables._UMASK
    atomic_write_bytes(path, b"new")  # replaces
    assert path.read_bytes() == b"new"


def test_json_text_is_strict_and_plain():
    from pathlib import Path

    from coupling.output.tables import json_text
    obj = {"drying_end_s": float("nan"), "ci": (np.float64(1.5), np.inf), "n": np.int64(500),
           "arr": np.array([1.0, np.nan]), "path": Path("a/b.rrd"), "flag": np.bool_(True)}
    text = json_text(obj)
    assert json.loads(text) == {"drying_end_s": None, "ci": [1.5, None], "n": 500,
                                "arr": [1.0, None], "path": "a/b.rrd", "flag": True}
    assert "NaN" not in text and "Infinity" not in text


def test_flatten_fields_as_the_sweep_contract_says():
    from coupling.output.tables import flatten_fields
    res = {"drying_end_s": 5.0, "drying_end_ci_s": [4.0, 6.0],
           "drying_time_quantiles_s": {"p90": 3.0},
           "indicators": {"temperature_rise": {"time_s": None, "lag_s": -1.0}},
           "per_replicate_s": [1.0, 2.0, 3.0]}
    assert flatten_fields(res) == {
        "drying_end_s": 5.0, "drying_end_ci_s.low": 4.0, "drying_end_ci_s.high": 6.0,
        "drying_time_quantiles_s.p90": 3.0, "indicators.temperature_rise.time_s": None,
        "indicators.temperature_rise.lag_s": -1.0, "per_replicate_s": "[1.0, 2.0, 3.0]"}
    assert flatten_fields({"drying_end_ci_s": None}) == {"drying_end_ci_s.low": None,
                                                         "drying_end_ci_s.high": None}
