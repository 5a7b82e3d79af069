"""Differences between two runs of the same scene (docs/outputs.md §5).

The reference run (the DEM) is compared with a candidate (the reduced model) on the
reference's output times inside the span both runs cover; the candidate's curves are
interpolated linearly onto those times. Curves that end early (``estimate`` stops once every
bead is dry) are compared only where both exist: the span is reported.
"""
from __future__ import annotations

import numpy as np
import pandas as pd

CURVES = {  # output key -> time-series column
    "max_abs_dX_mean": "X_mean",
    "max_abs_dT_mean_K": "T_mean_C",  # a difference of degC is one of K
    "max_abs_dX_min": "X_min",
    "max_abs_dX_max": "X_max",
}


def curve_differences(reference: pd.DataFrame, candidate: pd.DataFrame) -> dict:
    """``max |candidate - reference|`` of the curves in ``CURVES`` over the common span.

    Returns the four ``max_abs_*`` keys (``None`` when the runs share fewer than two output
    times) and ``compared_span_s`` (``[start, end]`` of the common span, or ``None``).
    """
    t_ref = reference["time_s"].to_numpy(float)
    t_can = candidate["time_s"].to_numpy(float)
    lo, hi = max(t_ref[0], t_can[0]), min(t_ref[-1], t_can[-1])
    inside = (t_ref >= lo) & (t_ref <= hi)
    out: dict = {}
    if inside.sum() < 2:
        out.update({key: None for key in CURVES})
        out["compared_span_s"] = None
        return out
    for key, column in CURVES.items():
        ref = reference[column].to_numpy(float)[inside]
        can = np.interp(t_ref[inside], t_can, candidate[column].to_numpy(float))
        out[key] = float(np.max(np.abs(can - ref)))
    out["compared_span_s"] = [float(lo), float(hi)]
    return out


def relative_error(candidate: float | None, reference: float | None) -> float | None:
    """``(candidate - reference) / reference``; ``None`` if either is missing or the reference
    is zero."""
    if candidate is None or reference is None or reference == 0:
        return None
    return float((candidate - reference) / reference)


def relative_standard_error(end: dict) -> float | None:
    """``sem / estimate`` of a :func:`coupling.estimate.batch.batch_end` result (the DEM's spread over
    its seeds); ``None`` with one seed or no estimate."""
    if end.get("estimate_s") in (None, 0) or end.get("sem_s") is None:
        return None
    return float(end["sem_s"] / end["estimate_s"])
