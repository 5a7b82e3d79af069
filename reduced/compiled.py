"""One helper that compiles a kernel variant under its own name, for every variant factory
(`reduced.kernel`, `reduced.kernel_replay`, `dem.thermal.conduction`, `dem.step`).

A factory captures its switches as closure constants, so numba removes the branches of the
switched-off effects. numba names a function's compiled symbols (and the environment that boxes
its results) after its qualname, and caches it on disk under that name: variants that shared one
name and were cached by different processes would collide when a process loads both ("'descr' is
NULL"). So each variant is named after its switches, e.g. ``advance_w1_p1_d1_c0_f0_r0``.
"""
from __future__ import annotations

import ast
import inspect
import textwrap

import numba
from numba import njit

# numba takes TBB first when it is installed (a Debian package can bring it along). TBB's task
# scheduling costs ~0.3 ms per parallel loop on this kind of machine: the DEM step of 500 beads
# on 2 threads ran 4.3x slower than serial under TBB and 1.5x faster under OpenMP
# (benchmarks/dem_speed.py). Only the order of preference changes: a layer the user names in
# NUMBA_THREADING_LAYER still wins, and without OpenMP numba falls back to the next one.
if numba.config.THREADING_LAYER_PRIORITY[:1] != ["omp"]:
    numba.config.THREADING_LAYER_PRIORITY = ["omp", "tbb", "workqueue"]


def variant_name(prefix: str, flags) -> str:
    """``prefix_k1v1_k2v2...`` of the (key, bool) pairs `flags`."""
    return prefix + "_" + "_".join(f"{k}{int(bool(v))}" for k, v in flags)


def compiled_variant(fn, prefix: str, flags, **options):
    """`fn` renamed to `variant_name(prefix, flags)` and compiled with ``njit(cache=True,
    **options)``."""
    name = variant_name(prefix, flags)
    fn.__name__ = name
    fn.__qualname__ = name
    return njit(cache=True, **options)(fn)


def closure_as_globals(fn):
    """`fn` compiled anew from its source with its closure variables as globals.

    numba keys a function's disk cache on the pickled contents of its closure, and a compiled
    function (a dispatcher) pickles with an id drawn afresh in every process: a kernel that
    closes over other kernels (`dem.step`'s chunk loop over its force kernels) never hits the
    cache and is compiled again by every process that runs it (~8 s on this machine). The same
    source with those names as globals is keyed by its code alone; numba resolves globals at
    compile time, so the kernel is the same. `fn` must be a plain `def` without decorators."""
    if not fn.__code__.co_freevars:
        return fn
    tree = ast.parse(textwrap.dedent(inspect.getsource(fn)))
    ast.increment_lineno(tree, fn.__code__.co_firstlineno - 1)  # errors name the real lines
    namespace = dict(fn.__globals__)
    namespace.update(zip(fn.__code__.co_freevars, (c.cell_contents for c in fn.__closure__)))
    exec(compile(tree, fn.__code__.co_filename, "exec"), namespace)
    return namespace[fn.__name__]
