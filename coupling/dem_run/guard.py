"""A DEM run that stops with a clear error when its bed becomes unstable.

`lyodrum dem` checks containment itself (it keeps a partial summary); `calibrate` and the
DEM seeds of `validate` run through `run_contained`: the containment check of
`coupling.dem_run.stability` after every compiled chunk, and a bed that blew up (non-finite
positions, `FloatingPointError` from `dem.simulate`) or a bead outside the drum becomes the
one-line InputError (exit 2) naming the bead, the simulated time and the stable step, never a
traceback and never statistics of a broken bed.
"""
from __future__ import annotations

from coupling import interrupts
from coupling.dem_run.stability import (BeadLeftDrum, _stability_keys, _stable_step_text,
                                    check_containment)
from coupling.errors import InputError
from dem.observers import run_observed


def unstable_run_error(scene, sim, exc: BaseException, outcome: str) -> InputError:
    """The one-line error of a run whose bed became unstable; `outcome` says what was (not)
    written, e.g. "no statistics file written"."""
    try:
        check_containment(sim)
        what = str(exc)  # a FloatingPointError whose state is whole again: keep its text
    except BeadLeftDrum as left:
        what = left.what
    return InputError(scene.path, _stability_keys(scene),
                      f"{what}; {_stable_step_text(sim.params)}; the run stopped there, "
                      f"{outcome}")


def run_contained(scene, sim, end_step: int, observers, *, outcome: str, on_chunk=None,
                  should_stop=None) -> bool:
    """`dem.observers.run_observed` with the containment check after every chunk.

    Raises InputError (`unstable_run_error`) when a bead's position becomes non-finite or its
    centre leaves the drum, and KeyboardInterrupt after SIGINT or SIGTERM (at the end of a
    chunk: the observers hold what was sampled up to there); otherwise returns what
    `run_observed` returns.
    """
    def chunk(s):
        if on_chunk is not None:
            on_chunk(s)
        check_containment(s)

    def stop():
        return interrupts.requested() or (should_stop is not None and bool(should_stop()))

    try:
        with interrupts.deferred():  # SIGINT, SIGTERM: stop between chunks (the state whole)
            done = run_observed(sim, end_step, observers, on_chunk=chunk, should_stop=stop)
    except (FloatingPointError, BeadLeftDrum) as exc:
        raise unstable_run_error(scene, sim, exc, outcome) from None
    interrupts.check()  # stopped by a signal: KeyboardInterrupt, the observers keep their data
    return done
