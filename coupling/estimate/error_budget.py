"""The numerical error budget of an estimate's drying end: what its 95 % interval does not cover.

Each figure says what it covers (`COVERS`, printed with the summary):

``stochastic``
    the 95 % Student-t interval over the replicates (`coupling.estimate.batch`): the scatter of the
    stochastic contact model between replicates drawn from the same statistics, nothing else.
``time_step``
    the bias of the finite macro step. The accuracy study of the paper scene
    (``benchmarks/results/accuracy_paper.json``, knob ``reduced.step_fraction``) finds it first
    order in the step: relative error ``STEP_SLOPE * dt / tau`` (``tau = m_d c_dry / K_wall``,
    the wall time constant the step is a fraction of). And per run, when the step was refined
    below the thermal one, a pilot ran at the thermal step (`reduced.ensemble.resolved_step`):
    its replicates' batch ends minus those of as many of the run's give the same law's slope
    for this scene, with the scatter of that difference (both runs' replicate scatter) as its
    noise. The larger in
    magnitude counts. Not estimated for a replay (its step is the recorded frame).
``calibration_window``
    the contact statistics are time averages over a DEM window of finite length: the standard
    errors of the heated walls' contact fraction and mean Hertz radius in the statistics file
    (``sampling_errors``: batch means over sub-windows) give that of the mean wall conductance;
    its 95 % half-width (x 1.96) carries over to the drying end as to a wall-limited drying
    (``t ~ 1/K``). It counts the Hertz wall contacts only (the window's gaps and view factors
    carry no sampling error in the file), and it is a lower bound when the bed's memory
    (``wall.exposure_lag_s``) outlasts a sub-window.

``total_s`` = |time step| + calibration window: a bias plus a 95 % half-width, added (not in
quadrature) because the bias has a sign the interval does not know.
"""
from __future__ import annotations

import math

import numpy as np
import pandas as pd

from coupling.estimate import batch as batch_mod

#: relative drying-end error per unit of dt / tau: least squares through the study's fractions
#: 0.02, 0.05, 0.1 against its finest (0.01), e(f) - e(0.01) = STEP_SLOPE (f - 0.01); residuals
#: <= 1e-4 (tests/coupling/test_error_budget.py recomputes it from the file)
STEP_SLOPE = -0.0473
STUDY_FILE = "benchmarks/results/accuracy_paper.json"
Z95 = 1.96
#: a pilot at a step this much coarser than the run's gives the slope; closer ones amplify noise
MIN_LEVERAGE = 1.2

COVERS = {
    "stochastic": "the scatter between replicates of the stochastic contact model only",
    "time_step": "the bias of the solver's finite step (accuracy study's law; this run's pilot)",
    "calibration_window": "the sampling error (95 %) of the DEM window's wall-contact statistics",
}


def _batch_end_of(times: np.ndarray, batch: int) -> list[float | None]:
    R, M = times.shape
    table = pd.DataFrame({"replicate": np.repeat(np.arange(R), M),
                          "t": times.ravel()})
    return batch_mod.batch_end(table, batch, "t")["per_replicate_s"]


def step_error(res, S: float, tau_sim: float, end: dict, batch: int) -> dict:
    """The time step's bias on the drying end [process s]: the study's law and the pilot's
    (`tau_sim` the wall time constant in simulated seconds, as the step)."""
    out = {"time_step_s": res.dt * S, "step_fraction": None, "study_bias_s": None,
           "per_run_bias_s": None, "per_run_noise_s": None, "pilot_step_s": None, "s": None,
           "source": None}
    t = end["estimate_s"]
    if res.mode == "replay" or t is None:
        out["source"] = ("not estimated: a replay steps through the recorded frames"
                         if res.mode == "replay" else "no drying end")
        return out
    if math.isfinite(tau_sim) and tau_sim > 0:
        f = res.dt / tau_sim
        out["step_fraction"] = f
        out["study_bias_s"] = STEP_SLOPE * f * t
    pilot = res.pilot
    if pilot is not None and pilot["time_step_s"] > MIN_LEVERAGE * res.dt:
        per_p = _batch_end_of(pilot["drying_time"] * S, batch)
        per_m = end["per_replicate_s"][: len(per_p)]
        if all(v is not None for v in per_p + per_m) and len(end["per_replicate_s"]) > 1:
            h_p, h_m = pilot["time_step_s"], res.dt
            gain = h_m / (h_p - h_m)
            diff = float(np.mean(per_p) - np.mean(per_m))
            spread = float(np.std(end["per_replicate_s"], ddof=1))
            out["per_run_bias_s"] = diff * gain
            out["per_run_noise_s"] = spread * math.sqrt(2.0 / len(per_p)) * gain
            out["pilot_step_s"] = h_p * S
    figures = [abs(v) for v in (out["study_bias_s"], out["per_run_bias_s"]) if v is not None]
    out["s"] = max(figures) if figures else None
    out["source"] = ("larger of the accuracy study's first-order law "
                     f"({STEP_SLOPE:g} x dt/tau, {STUDY_FILE}) and this run's pilot at the "
                     "thermal step" if out["per_run_bias_s"] is not None else
                     f"accuracy study's first-order law ({STEP_SLOPE:g} x dt/tau, {STUDY_FILE})")
    return out


def window_error(stats, heated_caps: bool, t_s: float | None) -> dict:
    """The calibration window's 95 % error on the drying end [s] from the statistics' sampling
    errors (None when the statistics carry none, e.g. provisional ones)."""
    out = {"relative": None, "s": None, "window_s": None, "source": None}
    if stats is None:
        out["source"] = "none: a fixed wall conductance (no calibration)"
        out["relative"], out["s"] = 0.0, 0.0
        return out
    se = stats.sampling_errors or {}
    out["window_s"] = stats.window_s
    walls = [("wall", stats.wall)] + ([("caps", stats.caps)] if heated_caps and stats.caps else [])
    weights, parts = [], []
    for name, w in walls:
        s_phi, s_a = se.get(f"{name}.contact_fraction"), se.get(f"{name}.mean_a_m")
        if s_phi is None or s_a is None or w.contact_fraction <= 0 or w.mean_a_m <= 0:
            out["source"] = "not available: the statistics carry no sampling errors"
            return out
        rate = w.contact_fraction * w.mean_a_m
        weights.append(rate)
        parts.append(rate * math.hypot(s_phi / w.contact_fraction, s_a / w.mean_a_m))
    rel = math.sqrt(sum(p * p for p in parts)) / sum(weights)
    out["relative"] = Z95 * rel
    out["s"] = None if t_s is None else Z95 * rel * t_s
    lag = stats.wall.exposure_lag_s
    batches = (stats.provenance or {}).get("batches")
    out["source"] = (f"sampling errors of the {stats.window_s:.3g} s window's wall-contact "
                     "fraction and radius, x 1.96, drying end ~ 1/K")
    if lag and batches and lag > stats.window_s / batches:
        out["source"] += (f"; a lower bound: the bed's memory ({lag:.3g} s) outlasts a "
                          f"sub-window ({stats.window_s / batches:.3g} s)")
    return out


def error_budget(scene, S: float, res, end: dict, stats, tau_sim: float) -> dict:
    """The drying end's error budget (`estimate --json` key ``error_budget``); `stats` the
    ContactStatistics record (None: the constant model), `tau_sim` the wall time constant."""
    step = step_error(res, S, tau_sim, end, scene.beads.count)
    window = window_error(stats, scene.drum.end_caps == "heated", end["estimate_s"])
    parts = [step["s"], window["s"]]
    total = None if end["estimate_s"] is None or any(p is None for p in parts) else sum(parts)
    return {"stochastic_ci_s": end["ci_s"], "time_step": step, "calibration_window": window,
            "total_s": total, "covers": dict(COVERS),
            "combined": "total_s = |time step| + calibration window (a bias plus a 95 % "
                        "half-width); the stochastic interval is separate"}
