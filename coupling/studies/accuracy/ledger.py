"""The accuracy study's ledger: runs, rows, the budget and the ladder of one knob's settings."""
from __future__ import annotations

import contextlib
import io
import time
from dataclasses import dataclass, field

import pandas as pd

from coupling import interrupts
from coupling.studies.compare import curve_differences, relative_error

ROW_KEYS = ("knob", "setting", "wall_time_s", "drying_end_s", "drying_end_rel_error",
            "max_abs_dX_mean")


@dataclass
class Run:
    """One setting's outcome: curves (time-series columns, docs/outputs.md §8) and the drying end."""

    ts: pd.DataFrame
    drying_end_s: float | None
    wall_time_s: float
    solver_wall_time_s: float | None = None  # the integration alone (the rest is overhead)


@dataclass
class Study:
    """The budget and what the study has collected so far."""

    budget_s: float
    log: object = print
    start: float = field(default_factory=time.perf_counter)
    rows: list = field(default_factory=list)
    reference: dict = field(default_factory=dict)
    omitted: list = field(default_factory=list)
    extra: dict = field(default_factory=dict)
    seen: set = field(default_factory=set)

    @contextlib.contextmanager
    def notes_once(self):
        """Each run's notes and warnings (stderr) passed on once, not once per row."""
        buf = io.StringIO()
        try:
            with contextlib.redirect_stderr(buf):
                yield
        finally:
            for line in buf.getvalue().splitlines():
                if line.strip() and line not in self.seen:
                    self.seen.add(line)
                    self.log(line)

    def left(self) -> float:
        return self.budget_s - (time.perf_counter() - self.start)

    def omit(self, knob: str, setting: str, reason: str) -> None:
        self.omitted.append({"knob": knob, "setting": setting, "reason": reason})
        self.log(f"accuracy: {knob} = {setting} omitted: {reason}")

    def result(self) -> dict:
        return {"rows": self.rows, "reference": self.reference, "omitted": self.omitted,
                "budget_s": self.budget_s, "wall_time_s": time.perf_counter() - self.start,
                "interrupted": False, **self.extra}


def ladder(study: Study, knob: str, settings: list, work, execute, rate: list, share: float,
           reference_text: str | None = None) -> list:
    """Run `settings` [(label, value)] cheapest first while each one's estimated wall time
    `rate[0] * work(value) + rate[1]` fits `share` (the knob's part of the budget).

    `rate` is [seconds per unit of work, seconds of overhead per row], both updated from every
    measured run (its integration time when it reports one, else its wall time less the
    overhead; the overhead is the rest).
    Returns [(label, Run)] of what ran; the rows (errors against the last, finest one) are
    appended to the study by `add_rows`."""
    spent0 = time.perf_counter()
    done = []
    try:
        _climb(study, knob, settings, work, execute, rate, share, spent0, done)
    except KeyboardInterrupt:  # keep the rows of the settings that ran, then stop the study
        if reference_text is not None and len(done) > 1:
            add_rows(study, knob, done, reference_text)
        raise
    if reference_text is not None:
        add_rows(study, knob, done, reference_text)
    return done


def _climb(study, knob, settings, work, execute, rate, share, spent0, done) -> None:
    """The settings of `ladder`, cheapest first, into `done`."""
    for label, value in settings:
        used = time.perf_counter() - spent0
        est = rate[0] * work(value) + rate[1]
        room = min(share - used, study.left())
        if est > room:
            study.omit(knob, label, f"estimated {est:.3g} s of wall time, {max(room, 0):.3g} s "
                                    "left of the knob's share of the budget")
            continue
        study.log(f"accuracy: {knob} = {label} (estimated {est:.3g} s)")
        with study.notes_once():
            run = execute(value)
        interrupts.check()  # an interrupted run is partial: no row of it
        if run.drying_end_s is None:
            study.omit(knob, label, "no drying end within process.duration (no numbers)")
            continue
        if work(value) > 0:  # zero: a run reused from another knob
            busy = run.solver_wall_time_s if run.solver_wall_time_s is not None \
                else run.wall_time_s - rate[1]
            rate[0] = max(busy, 1e-3) / work(value)
            if run.solver_wall_time_s is not None:
                rate[1] = max(run.wall_time_s - run.solver_wall_time_s, 0.0)
        done.append((label, run))


def _keep_comparable(study: Study, knob: str, done: list) -> bool:
    if len(done) == 1:
        study.omit(knob, done[0][0], "the only setting that fitted the budget: nothing to "
                   "compare it with")
        return False
    return bool(done)


def add_rows(study: Study, knob: str, done: list, reference_text: str,
             reference: Run | None = None) -> None:
    """Rows of one knob against `reference` (default: its last, finest run)."""
    if not done:
        study.omit(knob, "all", "no setting of this knob fitted the budget")
        return
    if reference is None and not _keep_comparable(study, knob, done):
        return
    ref_label, ref = (None, reference) if reference is not None else done[-1]
    study.reference[knob] = reference_text if ref_label is None else \
        f"{reference_text}: {ref_label}"
    for label, run in done:
        diff = curve_differences(ref.ts, run.ts)
        study.rows.append({
            "knob": knob, "setting": label, "wall_time_s": run.wall_time_s,
            "drying_end_s": run.drying_end_s,
            "drying_end_rel_error": relative_error(run.drying_end_s, ref.drying_end_s),
            "max_abs_dX_mean": diff["max_abs_dX_mean"] if diff["max_abs_dX_mean"] is not None
            else 0.0,
            "max_abs_dX_max": diff["max_abs_dX_max"] if diff["max_abs_dX_max"] is not None
            else 0.0,
        })
