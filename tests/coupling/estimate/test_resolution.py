"""An estimate resolved on the drying itself, not on `process.duration` or `--every` (issue 18,
items 1 and 2): the solver's step is chosen by accuracy (a pilot at the thermal step refines it
so that the drying spans >= 500 steps), `--every` only thins the rows written, and the indicators
come from every row the solver kept. So the drying end and the indicator times are the same
computation whatever `--every` is: the tolerance is zero (bit-identical at equal thread count,
which the tests run at). The error budget states the step's bias and the calibration window's
sampling error beside the stochastic interval."""
import json
import math
from dataclasses import replace
from pathlib import Path

import numpy as np
import pytest

from coupling.estimate import error_budget
from coupling.estimate.reduced_run import MIN_ROWS, run_reduced
from coupling.scene.load import load
from coupling.output.summary_text import estimate_summary
from coupling.estimate.reduced_run import estimate_fields

ROOT = Path(__file__).resolve().parents[3]
PAPER = ROOT / "scenes" / "paper_drum.toml"
# --every 1 min, the default, 2 h (rows thinned to the nearest whole
# number of solver steps); each is a whole run, so one thinning stands for all (30 min was a
# second one, dropped for the suite's time). 1 min is below the paper's step (14 min: the
# "at least one step" rounding, and where an --every that capped the step would show); the gas
# gap's step is 18 s, its pilot's 40 s, so there 1 min took the same path as 2 h (both above
# either step, both rounded and noted) and is not run
EVERY = (60.0, None, 7200.0)
VARIANTS = {"paper": ([], EVERY), "gas gap": (["effects.gas_conduction=true"], (None, 7200.0))}


def scene(sets):
    sc = load(PAPER, sets)
    return replace(sc, reduced=replace(sc.reduced, replicates=2))


@pytest.fixture(scope="module", params=list(VARIANTS))
def runs(request):
    sets, everies = VARIANTS[request.param]
    sc = scene(sets)
    return sc, {e: run_reduced(sc, every=e) for e in everies}


def test_drying_end_and_indicators_do_not_depend_on_every(runs):
    _, outs = runs
    base = outs[None].summary
    for every, out in outs.items():
        s = out.summary
        assert s["drying_end_s"] == base["drying_end_s"], every
        assert s["primary_drying_end_s"] == base["primary_drying_end_s"], every
        assert s["time_step_s"] == base["time_step_s"], every
        for name, ind in s["indicators"].items():
            assert ind["time_s"] is not None, (every, name)
            assert ind["time_s"] == base["indicators"][name]["time_s"], (every, name)


def test_the_drying_spans_at_least_500_solver_steps_and_default_rows(runs):
    _, outs = runs
    out = outs[None]
    end = out.summary["drying_end_s"]
    t = out.result.t_rows * out.S
    assert np.count_nonzero(t <= end) >= MIN_ROWS
    assert np.count_nonzero(out.ts["time_s"] <= end) >= MIN_ROWS  # rows written by default
    assert out.summary["stopped_by"] == "dry"
    # the run stopped at the first all-dry row, far before the cap of 400 h
    assert out.ts["time_s"].iloc[-1] - end < out.summary["time_step_s"]
    assert out.ts["time_s"].iloc[-1] < 0.5 * out_cap(runs)


def out_cap(runs):
    return runs[0].process.duration


def test_every_sets_the_rows_only_and_says_when_it_is_rounded(runs):
    _, outs = runs
    dt = outs[None].summary["time_step_s"]
    for every in (7200.0,):
        s, ts = outs[every].summary, outs[every].ts
        gap = np.diff(ts["time_s"].to_numpy())
        assert abs(gap[0] - every) <= 0.5 * dt  # the nearest whole number of solver rows
        assert s["output_interval_s"] == pytest.approx(gap[0])
        assert ts["time_s"].iloc[-1] == outs[None].ts["time_s"].iloc[-1]  # the stop is kept
        # 2 h is no whole number of either scene's steps: a note says why
        assert any("not by --every" in n for n in s["notes"])
    if 60.0 not in outs:  # the gas gap (EVERY)
        return
    # 1 min: the nearest whole number of solver steps, at least one (the paper's step is
    # 14 min: its rows are the solver's), and a note says why the interval is not 1 min
    s = outs[60.0].summary
    assert s["output_interval_s"] == pytest.approx(max(1, round(60.0 / dt)) * dt)
    assert any("not by --every" in n for n in s["notes"])


def test_error_budget_keys_figures_and_what_each_covers(runs):
    sc, outs = runs
    s = outs[None].summary
    b = s["error_budget"]
    assert s["numerical_error_s"] == b["total_s"]
    assert b["stochastic_ci_s"] == s["drying_end_ci_s"]
    step, window = b["time_step"], b["calibration_window"]
    assert b["total_s"] == pytest.approx(step["s"] + window["s"])
    # the study's first-order law at this run's step fraction
    assert step["study_bias_s"] == pytest.approx(
        error_budget.STEP_SLOPE * step["step_fraction"] * s["drying_end_s"])
    assert step["s"] == max(abs(step["study_bias_s"]), abs(step["per_run_bias_s"]))
    # the pilot ran at the thermal step, coarser than the run's: its bias estimate has the
    # study's sign (a coarser step dries earlier). Its size is the scene's own: the study's
    # law is the contact-only paper scene's (measured: paper, 8 replicates, -430 +/- 154 s
    # against the law's -474 s; gas gap, 2 replicates, -34 s against -11 s, which the larger
    # figure then counts)
    assert step["pilot_step_s"] > s["time_step_s"]
    assert step["per_run_bias_s"] < 0 and step["per_run_noise_s"] > 0
    # the window's: 1.96 x the relative SE of phi <a> of the heated wall, from the file
    stats = json.loads(sc.reduced.statistics.read_text())
    se, wall = stats["sampling_errors"], stats["wall"]
    rel = math.hypot(se["wall.contact_fraction"] / wall["contact_fraction"],
                     se["wall.mean_a_m"] / wall["mean_a_m"])
    assert window["relative"] == pytest.approx(1.96 * rel, rel=1e-12)
    assert window["s"] == pytest.approx(1.96 * rel * s["drying_end_s"], rel=1e-12)
    assert set(b["covers"]) == {"stochastic", "time_step", "calibration_window"}


def test_summary_rounds_to_the_numerical_error_and_says_what_each_figure_covers(runs):
    sc, outs = runs
    s = estimate_fields(sc, outs[None].summary)
    lines = estimate_summary(s).splitlines()
    end_line = lines[1]
    assert "+/- " in end_line and "numerical" in end_line and "stochastic 95 % CI" in end_line
    value, unit = end_line.split(": ", 1)[1].split()[:2]
    total = s["numerical_error_s"] / {"h": 3600.0, "min": 60.0, "s": 1.0}[unit]
    decimals = len(value.split(".")[1]) if "." in value else 0
    # the first significant digit of the numerical error is the last digit shown
    assert decimals == max(0, -math.floor(math.log10(total)))
    covers = [ln for ln in lines if ln.startswith(("  stochastic 95 % CI:", "  time step:",
                                                   "  calibration window:"))]
    assert len(covers) == 3


def test_the_step_slope_is_the_accuracy_studys():
    """STEP_SLOPE recomputed from the study's file: least squares of e(f) - e(0.01) on f - 0.01
    over the fractions 0.02-0.1 (where the error is first order)."""
    rows = json.loads((ROOT / error_budget.STUDY_FILE).read_text())["rows"]
    pts = [(float(r["setting"]), r["drying_end_rel_error"]) for r in rows
           if r["knob"] == "reduced.step_fraction"]
    ref = dict(pts)[0.01]
    f = np.array([a for a, _ in pts if 0.01 < a <= 0.1]) - 0.01
    e = np.array([b for a, b in pts if 0.01 < a <= 0.1]) - ref
    assert error_budget.STEP_SLOPE == pytest.approx(float(f @ e / (f @ f)), abs=5e-5)
