"""`lyodrum estimate` gives the same numbers at any thread count ("identical
results for identical seeds"; the kernel runs replicates in parallel with their own random
streams): one and two numba threads, the paper scene with 1000 beads per replicate, every table
and every JSON field equal except wall times and the output names."""
import json
import os
import subprocess
import sys

import pandas as pd
from tests.common import ROOT

PAPER = ROOT / "scenes" / "paper_drum.toml"


def estimate(tmp_path, threads):
    ts, beads = tmp_path / f"ts{threads}.parquet", tmp_path / f"beads{threads}.parquet"
    env = {**os.environ, "NUMBA_NUM_THREADS": str(threads)}
    p = subprocess.run([sys.executable, "-m", "cli", "estimate", str(PAPER),
                        "--set", "reduced.beads=1000", "--timeseries", str(ts),
                        "--beads-out", str(beads), "--json"],
                       capture_output=True, text=True, cwd=ROOT, env=env, timeout=300)
    assert p.returncode == 0, p.stderr
    return json.loads(p.stdout), pd.read_parquet(ts), pd.read_parquet(beads)


def test_one_and_two_threads_give_identical_results(tmp_path):
    (j1, ts1, b1), (j2, ts2, b2) = estimate(tmp_path, 1), estimate(tmp_path, 2)
    pd.testing.assert_frame_equal(ts1, ts2, check_exact=True)
    pd.testing.assert_frame_equal(b1, b2, check_exact=True)
    differ = sorted(k for k in j1 if j1[k] != j2[k])
    assert differ == ["notes", "solver_wall_time_s", "wall_time_s"], differ
    assert j1["drying_end_s"] is not None and j1["replicates"] == 8
