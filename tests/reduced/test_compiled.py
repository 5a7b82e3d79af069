"""`reduced.compiled.closure_as_globals`: a kernel that closes over other kernels is rebuilt
with them as globals, so that numba's disk cache (keyed on the pickled closure, in which a
dispatcher carries an id drawn afresh per process) can hit; the DEM's chunk loop is such a
kernel, and a second process loads it from the cache instead of compiling it again."""
import os
import subprocess
import sys

from numba import njit

from reduced.compiled import closure_as_globals
from tests.common import ROOT


def _factory(k):
    @njit
    def scale(x):
        return k * x

    def twice(x):
        return scale(x) + scale(x)

    return twice


def test_the_closure_becomes_globals_and_computes_the_same():
    f = _factory(3.0)
    g = closure_as_globals(f)
    assert f.__closure__ is not None and g.__closure__ is None
    assert g(2.0) == f(2.0) == 12.0
    assert g.__code__.co_firstlineno == f.__code__.co_firstlineno  # errors name the real line
    assert njit(g)(2.0) == 12.0
    plain = closure_as_globals(closure_as_globals)  # nothing to rebind: the function itself
    assert plain is closure_as_globals


PROBE = """
import numpy as np
from dem.effects import Effects
from dem.step import make_step
run = make_step(Effects(), False)
n = 2
x = np.array([[0.0, -0.05, 0.0], [0.0, -0.044, 0.0]]); v = np.zeros((n, 3)); w = np.zeros((n, 3))
beads = (x, v, w, np.zeros((n, 3)), np.zeros((n, 3)), np.full(n, 0.0025), np.full(n, 6e-5),
         np.full(n, 1.5e-10))
pairs = (np.zeros(0, np.int64), np.zeros(0, np.int64), np.zeros((0, 3)), np.zeros(0), np.zeros(0))
walls = (np.zeros((n, 2, 3)), np.zeros((n, 2)), np.zeros((n, 2)))
from dem import params as P
p = np.zeros(P.K_SIZE)
p[P.K_DT], p[P.K_R_DRUM], p[P.K_HALF_L], p[P.K_SKIN] = 1e-5, 0.06, 0.02, 5e-4
p[P.K_Y_BB] = p[P.K_G_BB] = p[P.K_Y_BW] = p[P.K_G_BW] = 1e7
p[P.K_BETA], p[P.K_MU] = -0.2, 0.5
run(0, beads, pairs, walls, np.full((n, 3), np.nan), p, 0)
print(sum(run.stats.cache_hits.values()), sum(run.stats.cache_misses.values()))
"""


def test_a_second_process_loads_the_dem_chunk_loop_from_the_disk_cache(tmp_path):
    env = {**os.environ, "NUMBA_CACHE_DIR": str(tmp_path), "NUMBA_NUM_THREADS": "1"}
    counts = []
    for _ in range(2):
        p = subprocess.run([sys.executable, "-c", PROBE], cwd=ROOT, env=env, capture_output=True,
                           text=True, timeout=600)
        assert p.returncode == 0, p.stderr[-2000:]
        counts.append(tuple(int(c) for c in p.stdout.split()[-2:]))
    assert counts[0] == (0, 1)  # compiled and saved by the first
    assert counts[1] == (1, 0)  # loaded by the second, not compiled again
