"""Whether a running DEM steps on numba's threads: measured as it runs, not assumed.

The threaded step is bit for bit the serial one (`dem.step`), so the choice changes only the
speed. Which one is faster depends on what else the machine runs: on an idle 2-core machine
the threaded step of the 500-bead paper bed is 1.1-1.6x faster than the serial one, but with a
second busy process on the same cores its two OpenMP threads wait on each other at every loop
(one of them descheduled), and a step took 15 ms instead of 85 us, 190x slower
(benchmarks/dem_threads.py). So a simulation that may use threads keeps both compiled steps and
the cost per step of each, measured on whole chunks; it runs the cheaper one, and tries the
other one again every `REPROBE_WALL_S` of wall time, so it follows the machine's load both ways.
"""
from __future__ import annotations

import math

#: wall time between two trials of the step not in use [s]
REPROBE_WALL_S = 20.0
#: chunks shorter than this many steps are not timed (their call overhead dominates)
MIN_TIMED_STEPS = 20
#: the step in use is kept unless the other one is faster by this factor (no flip-flopping on noise)
SWITCH_MARGIN = 1.1
#: chunks of a trial are at most this long, so that a trial of a step that is 100x slower
#: costs seconds, not minutes
PROBE_STEPS = 200
#: the next trial waits at least this many times what it will cost
PROBE_SHARE = 20.0
#: the choice of the latest comparison in this process, by (effects key, bead count, threads)
_MEASURED: dict = {}


class StepChooser:
    """Picks the serial or the threaded step for the next chunk and learns from its wall time.

    `mode()` -> True for the threaded step, `chunk_limit()` the most steps the next chunk may
    take, `record(threaded, n_steps, wall_s)` after it. A comparison is a pair of short chunks
    run back to back, the step in use first, then the other one, so that both see the same bed
    (the cost of a step changes as a fill settles or a drum starts) and the same load; the
    first call of each kernel (loading or compiling it) is a one-step chunk of its own."""

    def __init__(self, key=None) -> None:
        self.key = key
        self.cost = {False: math.nan, True: math.nan}  # wall seconds per step, latest
        # what this process measured before (a fill's settling, then the run): its choice
        self.current = _MEASURED.get(key, True)  # else the threads: on an idle machine they pay
        self.switches = 0
        self._since = 0.0
        self._wait = REPROBE_WALL_S
        warm = [] if key in _MEASURED else [(True, "warm"), (False, "warm")]
        self._queue = warm + self._comparison()

    def _comparison(self) -> list:
        return [(self.current, "reference"), (not self.current, "trial")]

    def mode(self) -> bool:
        return self._queue[0][0] if self._queue else self.current

    def chunk_limit(self) -> int | None:
        """The most steps the next chunk may take (None: no limit)."""
        if not self._queue:
            return None
        return 1 if self._queue[0][1] == "warm" else PROBE_STEPS

    def record(self, threaded: bool, n_steps: int, wall_s: float) -> None:
        if not self._queue:
            if n_steps >= MIN_TIMED_STEPS:
                self.cost[threaded] = wall_s / n_steps
            self._since += wall_s
            if self._since >= self._wait:
                self._queue = self._comparison()
            return
        mode, role = self._queue[0]
        if mode != threaded or (role != "warm" and n_steps < MIN_TIMED_STEPS):
            return  # a chunk cut short by a callback: the comparison waits for a full one
        self._queue.pop(0)
        if role == "warm":
            return
        self.cost[threaded] = wall_s / n_steps
        if role == "trial":
            if self.cost[threaded] * SWITCH_MARGIN < self.cost[not threaded]:
                self.current = threaded
                self.switches += 1
            # the next trial of the step not in use costs PROBE_STEPS of its steps
            self._since = 0.0
            self._wait = max(REPROBE_WALL_S,
                             PROBE_SHARE * PROBE_STEPS * self.cost[not self.current])
            if self.key is not None:
                _MEASURED[self.key] = self.current

    def summary(self) -> dict:
        """The costs measured [us per step] and the step in use (for run summaries)."""
        return {"threaded": self.current, "switches": self.switches,
                "us_per_step_serial": 1e6 * self.cost[False],
                "us_per_step_threaded": 1e6 * self.cost[True]}
