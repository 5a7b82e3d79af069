"""Ctrl-C (SIGINT) and SIGTERM for every command: stop, keep what was computed, say so, exit 130.

Batch schedulers stop a job with SIGTERM, a terminal with SIGINT: both mean the same here.
`install()` (the command line calls it once) routes both to one handler:

- outside a `deferred()` block it raises `KeyboardInterrupt` at once, as Python's own SIGINT
  handler does;
- inside one (the loops that call compiled kernels chunk by chunk: the DEM's `run_observed`, the
  reduced model's ensemble) it only sets a flag, which the loop reads between chunks
  (`requested()`), so that no exception is ever raised inside a kernel call (numba then reports
  "SystemError: CPUDispatcher(...) returned a result with an exception set") and the state stays
  whole; a second signal raises at once.

`stop_when(flag)` adds a stop request that is no signal: a worker process of
`coupling.studies.seed_pool` stops when its parent sets a shared event (a signal to a pool's
worker would also reach the idle ones, whose death breaks the pool).

`is_interrupt(exc)` recognises such a SystemError (an interrupt that reached a compiled call
anyway, e.g. while it compiled), so that the command line still exits 130.
"""
from __future__ import annotations

import contextlib
import signal
import sys

SIGNALS = (signal.SIGINT, signal.SIGTERM)


class _State:
    hit = False  # a signal arrived (since `install` or the last `reset`)
    name = ""  # its name, for messages
    deferring = 0  # depth of `deferred()` blocks
    flag = None  # a callable: a stop request that is no signal (`stop_when`)


_state = _State()


def install() -> None:
    """Route SIGINT and SIGTERM to `_handle` (main thread only; a signal the parent process
    set to be ignored, e.g. SIGINT of a background job, stays ignored); no signal seen yet."""
    reset()
    for sig in SIGNALS:
        try:
            if signal.getsignal(sig) == signal.SIG_IGN:
                continue
            signal.signal(sig, _handle)
        except (ValueError, OSError):  # not the main thread
            pass


def _handle(signum, frame) -> None:
    first = not _state.hit
    _state.hit = True
    _state.name = signal.Signals(signum).name
    if _state.deferring and first:
        print(f"\nlyodrum: interrupted ({_state.name}), finishing the current step and "
              "keeping what was computed so far ...", file=sys.stderr)
        return
    raise KeyboardInterrupt


def requested() -> bool:
    """True once SIGINT or SIGTERM arrived, or the `stop_when` flag is set."""
    if not _state.hit and _state.flag is not None and _state.flag():
        _state.hit, _state.name = True, "stop request"
    return _state.hit


def stop_when(flag) -> None:
    """`requested()` also becomes true once `flag()` is (e.g. a multiprocessing Event's
    ``is_set``)."""
    _state.flag = flag


def reset() -> None:
    """Forget an earlier signal (for callers that go on after one, e.g. tests)."""
    _state.hit, _state.name = False, ""


def check() -> None:
    """Raise KeyboardInterrupt when a signal arrived during a deferred block (a safe point)."""
    if requested():
        raise KeyboardInterrupt


@contextlib.contextmanager
def deferred():
    """Inside: a first signal only sets the flag (`requested()`); the code polls it between
    compiled calls."""
    _state.deferring += 1
    try:
        yield
    finally:
        _state.deferring -= 1


def is_interrupt(exc: BaseException | None) -> bool:
    """A KeyboardInterrupt, or an exception that one caused (numba's SystemError)."""
    seen = set()
    while exc is not None and id(exc) not in seen:
        if isinstance(exc, KeyboardInterrupt):
            return True
        seen.add(id(exc))
        exc = exc.__cause__ or exc.__context__
    return False
