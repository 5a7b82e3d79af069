"""One helper that compiles a kernel variant under its own name, for every variant factory
(`reduced.kernel`, `reduced.kernel_replay`, `dem.thermal.conduction`, `dem.step`).

A factory captures its switches as closure constants, so numba removes the branches of the
switched-off effects. numba names a function's compiled symbols (and the environment that boxes
its results) after its qualname, and caches it on disk under that name: variants that shared one
name and were cached by different processes would collide when a process loads both ("'descr' is
NULL"). So each variant is named after its switches, e.g. ``advance_w1_p1_d1_c0_f0_r0``.
"""
from __future__ import annotations

from numba import njit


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
