"""How long a calibration window must be: the lengths `calibrate` and `validate` default to and
the figures they are set from (`benchmarks/calibration_length.py`, its result
`benchmarks/results/calibration_length.json`; docs/validation.md §7).

The study cut one 33-revolution mechanics-only DEM run of the paper bed into consecutive
windows of 1-16 revolutions and ran the reduced model on each window's statistics (the paper
scene, and its gas gap + radiation variant). Short windows bias the batch ends low: a window
sees no burial longer than itself, so the last beads come back to the wall too soon in the
model. The primary drying end (the last bead's ice) is the most sensitive.
"""
from __future__ import annotations

STUDY = "benchmarks/results/calibration_length.json"

#: the estimate (S = 1, the renewal modes): drying and primary ends within ESTIMATE_TARGET of
#: the reference (the DEM's limit S -> 1 of the gas scene; the 16-revolution windows of the
#: paper scene), as the RMS error of one window, on both scenes, from this window on. At 8
#: revolutions the worst is the gas scene's primary end, -0.81 % (RMS 0.91 %); at 4, -1.10 %
#: (1.17 %); at 2 (the window of the 3-revolution default before), -1.77 % (1.85 %).
ESTIMATE_WINDOW_REVOLUTIONS = 8.0
ESTIMATE_TARGET = 0.01

#: `validate` (the replay at the DEM's S): both ends within VALIDATE_TARGET (the low-S
#: acceptance of docs/validation.md §5) of the DEM, mean over the windows, from this window on.
#: At 16 revolutions the paper scene at S = 1e4 -1.68 % / -0.69 %, the gas scene at S = 30
#: -0.12 % / -2.04 %; at 8 the paper scene's drying end misses by -3.39 %.
VALIDATE_WINDOW_REVOLUTIONS = 16.0
VALIDATE_TARGET = 0.03

#: what a run adds to its window: the detected warm-up (0.1-0.3 revolutions on the shipped
#: scenes) with room to spare. A run shorter than the window + half of this is refused
#: unless asked for.
CALIBRATION_WARMUP_REVOLUTIONS = 1.0
#: `calibrate`'s default run and the shortest it runs without --allow-short
DEFAULT_RUN_REVOLUTIONS = ESTIMATE_WINDOW_REVOLUTIONS + CALIBRATION_WARMUP_REVOLUTIONS
MIN_RUN_REVOLUTIONS = ESTIMATE_WINDOW_REVOLUTIONS + 0.5 * CALIBRATION_WARMUP_REVOLUTIONS


def short_window_effect(revolutions: float | None) -> str:
    """What the study measured for a window this short, for the note an estimate carries."""
    measured = ((1.0, "-2.4 %"), (2.0, "-1.8 %"), (4.0, "-1.1 %"))
    if revolutions is None:  # unknown: the shortest measured
        worst = measured[0][1]
    else:  # the window measured next below this one (up to 8, windows of 4 were the next)
        worst = next((text for rev, text in reversed(measured) if revolutions >= rev),
                     measured[0][1])
    return (f"windows of this length moved the primary drying end by up to {worst} on the "
            f"paper scene with the gas gap and radiation ({STUDY})")

