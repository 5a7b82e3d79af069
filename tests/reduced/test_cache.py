"""numba's disk cache holds the kernels that take records (named tuples of arrays): a second
process with the same NUMBA_CACHE_DIR loads the ensemble kernel and compiles nothing, and
computes the same numbers (as stumpy's test_cache.py checks for its kernels)."""
import json
import os
import subprocess
import sys
from pathlib import Path

ROOT = Path(__file__).resolve().parents[2]

SCRIPT = """
import json
from numba.core import event
from reduced.ensemble import EnsembleSettings, run_ensemble
from reduced.kernel import make_advance
from tests.reduced.conftest import T_W, paper_law, small_environment

st = EnsembleSettings(replicates=2, beads=20, batch=20, duration=3600.0, every=600.0,
                      limit=0.07, T_wall=T_W, lam_wall=16.0, T0=233.15, X0=0.33, seed=3)
with event.install_recorder("numba:compile") as compiled:
    res = run_ensemble(paper_law(), small_environment(), st)
# the variant run_ensemble compiled (the factory is memoised on exactly these arguments)
kernel = make_advance(True, True, True, res.mode == "coarse", False, False, False, False,
                      False)
stats = kernel.stats
print(json.dumps({"mode": res.mode, "hits": sum(stats.cache_hits.values()),
                  "misses": sum(stats.cache_misses.values()),
                  "signatures": len(kernel.signatures),
                  "compiled": sorted({str(data["dispatcher"].py_func.__qualname__)
                                      for _, e in compiled.buffer if e.is_start
                                      for data in [e.data]}),
                  "X": res.X.ravel().tolist()}))
"""


def _run(cache_dir):
    env = dict(os.environ, NUMBA_CACHE_DIR=str(cache_dir))
    env.pop("NUMBA_DISABLE_JIT", None)
    out = subprocess.run([sys.executable, "-c", SCRIPT], cwd=ROOT, env=env, check=True,
                         capture_output=True, text=True)
    return json.loads(out.stdout.strip().splitlines()[-1])


def test_a_second_process_loads_the_ensemble_kernel_from_the_disk_cache(tmp_path):
    first = _run(tmp_path)
    assert first["signatures"] == 1
    assert first["misses"] == 1 and first["hits"] == 0  # a fresh cache: compiled and saved
    assert list(tmp_path.rglob("*.nbi")) and list(tmp_path.rglob("*.nbc"))
    second = _run(tmp_path)
    assert second["mode"] == first["mode"]
    assert first["compiled"]  # the helpers were compiled too
    assert second["hits"] == 1 and second["misses"] == 0  # loaded
    assert second["compiled"] == []  # nothing at all was compiled in the second process
    assert second["X"] == first["X"]
