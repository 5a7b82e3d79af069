"""The calibration window's lengths are the study's (benchmarks/calibration_length.py): its result
file is the provenance, and the rule is recomputed here from the per-window values it holds, so
that a rerun of the study that moves the answer fails this test until the constants follow."""
import json
import math
from pathlib import Path

import numpy as np
import pytest

from coupling.statistics import window_length as wl

ROOT = Path(__file__).resolve().parents[3]
FIGURES = json.loads((ROOT / wl.STUDY).read_text())["figures"]
ENDS = ("drying_end_s", "primary_drying_end_s")


def errors(case: str, end: str, L: float) -> np.ndarray:
    table = FIGURES["summary"][case][end]
    values = np.array(table["by_window_revolutions"][f"{L:g}"]["values_s"], float)
    return values / table["reference_s"] - 1.0


def shortest(cases, target: float, statistic) -> float | None:
    lengths = sorted(float(L) for L in FIGURES["summary"][cases[0]][ENDS[0]]
                     ["by_window_revolutions"])
    return next((L for L in lengths
                 if all(abs(statistic(errors(c, e, L))) <= target for c in cases for e in ENDS)),
                None)


def rms(e):
    return math.sqrt(float(np.mean(e ** 2)))


def test_the_estimates_window_is_the_shortest_within_its_target():
    cases = ("paper S=1", "gasrad S=1")
    assert shortest(cases, wl.ESTIMATE_TARGET, rms) == wl.ESTIMATE_WINDOW_REVOLUTIONS
    assert FIGURES["window_choice"]["estimate"]["revolutions"] == wl.ESTIMATE_WINDOW_REVOLUTIONS


def test_validates_window_is_the_shortest_whose_replay_is_within_its_target():
    cases = ("paper S=1e4 replay", "gasrad S=30 replay")
    assert shortest(cases, wl.VALIDATE_TARGET, np.mean) == wl.VALIDATE_WINDOW_REVOLUTIONS
    assert FIGURES["window_choice"]["validate"]["revolutions"] == wl.VALIDATE_WINDOW_REVOLUTIONS


@pytest.mark.parametrize("L, quoted", [(1.0, "-2.4 %"), (2.0, "-1.8 %"), (4.0, "-1.1 %")])
def test_the_short_window_note_quotes_the_studys_primary_end(L, quoted):
    mean = float(np.mean(errors("gasrad S=1", "primary_drying_end_s", L)))
    assert f"{100 * mean:.1f} %" == quoted
    assert quoted in wl.short_window_effect(L)
    # a window between two measured lengths quotes the shorter one's error (an upper bound)
    assert quoted in wl.short_window_effect(L * 1.5)


def test_a_window_shorter_than_any_measured_quotes_the_shortest():
    assert "-2.4 %" in wl.short_window_effect(0.5) and "-2.4 %" in wl.short_window_effect(None)


def test_calibrate_and_validate_take_their_lengths_from_here():
    from coupling.statistics import calibrate
    from coupling.studies import validate

    assert calibrate.MIN_REVOLUTIONS == wl.ESTIMATE_WINDOW_REVOLUTIONS
    # the default run holds the warm-up the detection measured (0.1 revolutions here) and more
    warmup_rev = FIGURES["dem"]["warmup_s"] / 10.0  # the paper drum turns in 10 s
    assert calibrate.DEFAULT_REVOLUTIONS - wl.ESTIMATE_WINDOW_REVOLUTIONS > warmup_rev
    assert wl.MIN_RUN_REVOLUTIONS - wl.ESTIMATE_WINDOW_REVOLUTIONS > warmup_rev
    assert validate.CALIBRATION_REVOLUTIONS - wl.VALIDATE_WINDOW_REVOLUTIONS > warmup_rev
