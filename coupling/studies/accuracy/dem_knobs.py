"""The DEM's knobs of the accuracy study and the hybrid-vs-full-DEM comparison.

- `dem.thermal_time_scaling` S: from the largest S (cheapest) down; the reference is the
  smallest S that fitted the budget (docs/model.md §6: a scaled DEM is exact only as S -> 1).
- `dem.time_step`: the automatic step (0.2 Rayleigh times) and halvings of it, at the largest S
  that ran; the reference is the finest step that ran.
- `dem.stiffness_scaling` (conduction from the softened vs the real modulus) is omitted: the
  thermal DEM always takes the contact radius from the real modulus and has no option for the
  softened one (`coupling.dem_run.thermal`, docs/model.md §2).
- hybrid vs full DEM: the reduced model at the reference S against the DEM there; its speed-up
  is reported at that accuracy (`hybrid` in the JSON).

Every DEM row is one seed (the validation's warm-up of two revolutions, then heat until every
bead is dry): its drying end carries the seed-to-seed scatter of a batch maximum.
Cost law: wall = particle-steps / rate, particle-steps = N (fill + warm-up + 1.5 x drying end
/ S) / dt with the reduced model's drying end, the rate from the statistics' calibration run
until a DEM row measures it (the measured rate then also absorbs how much later than the
reduced model the DEM dries). A DEM run goes on until every bead is dry or process.duration.
"""
from __future__ import annotations

import dataclasses
import time

from coupling.studies.accuracy.ledger import Run, Study, add_rows, ladder
from coupling.scene.settings import Scene
from coupling.studies.validate import DRY_MARGIN, thermal_dem, warmup_seconds, with_scaling

DEM_KNOBS = 3  # thermal_time_scaling, time_step, hybrid (stiffness_scaling is omitted at once)
# From 3e4 down: at 1e5 a paper bead's scaled wall time constant m_d c / (K S) (3.9e4 s / S)
# is 0.4 s, shorter than its wall episodes, and the paper scene's DEM at S = 1e5 was not dry
# after 384 h of process time (measured 2026-12-15, ~01:10 UTC) while it dries in 215 h at 1e4.
S_LADDER = (3e4, 1e4, 3e3, 1e3)
DT_FACTORS = (1.0, 0.5, 0.25)  # x the automatic step
SETTLE_S = 1.0  # simulated seconds of filling and settling, in the cost estimate
DEFAULT_RATE = 3e6  # particle-steps per wall second when nothing measured it yet
SHARE_S = 0.7  # of what is left, for the thermal-time-scaling ladder (it gives the reference)


def _rate(scene: Scene) -> float:
    if scene.reduced.contacts.model == "statistics" and scene.reduced.statistics is not None:
        try:
            from coupling.statistics.file import read_statistics

            prov = read_statistics(scene.reduced.statistics).provenance
            return float((prov.get("dem", {}) or {}).get("particle_steps_per_s") or DEFAULT_RATE)
        except Exception:  # an unreadable file only loses the better first guess
            return DEFAULT_RATE
    return DEFAULT_RATE


def dem_run(scene: Scene, S: float, t_dry: float) -> Run:
    t = time.perf_counter()
    max_process = scene.process.duration  # the run stops as soon as every bead is dry
    out = thermal_dem(with_scaling(scene, S), scene.beads.seed + 1000, max_process,
                      every=scene.process.duration / 1000.0, progress=False)
    return Run(out.ts, out.summary.get("drying_end_s"), time.perf_counter() - t)


def dem_knobs(scene: Scene, study: Study, pilot: Run, n_knobs_left: int) -> None:

    study.omit("dem.stiffness_scaling", "softened-modulus conduction",
               "the thermal DEM always computes contact conductances from the real modulus "
               "(docs/model.md §2); it has no option for the softened one, so there is nothing to run")
    N, t_dry = scene.beads.count, pilot.drying_end_s
    dt_auto = scene.resolved.mechanics[0].dt
    rate = [1.0 / _rate(scene), 1.0]  # wall seconds per particle-step; per run beside them

    def steps(S, dt):
        return N * (SETTLE_S + warmup_seconds(scene) + DRY_MARGIN * t_dry / S) / dt

    done = ladder(study, "dem.thermal_time_scaling", [(f"{S:g}", S) for S in S_LADDER],
                  lambda S: steps(S, dt_auto), lambda S: dem_run(scene, S, t_dry), rate,
                  SHARE_S * study.left(),
                  "the smallest S that fitted the budget (one DEM seed)")
    if not done:
        study.omit("hybrid_vs_dem", "all", "no DEM run fitted the budget")
        study.omit("dem.time_step", "all", "no DEM run fitted the budget")
        return
    S_big = float(done[0][0])

    def at_step(f):
        if f == 1.0:
            return done[0][1]  # the largest-S row above is this run
        sc = dataclasses.replace(scene, dem=dataclasses.replace(scene.dem, time_step=f * dt_auto))
        return dem_run(sc, S_big, t_dry)

    ladder(study, "dem.time_step",
           [(f"{f:g} x auto ({f * dt_auto:.3g} s)", f) for f in DT_FACTORS],
           lambda f: 0.0 if f == 1.0 else steps(S_big, f * dt_auto), at_step, rate,
           study.left(), f"the finest step that ran, at S = {S_big:g} (one DEM seed)")
    hybrid(scene, study, done)


def hybrid(scene: Scene, study: Study, dem_done: list) -> None:
    """The reduced model against the full DEM at the reference S (the smallest S that ran)."""
    S_label, dem_ref = dem_done[-1]
    S = float(S_label)
    t = time.perf_counter()
    from coupling.estimate.reduced_run import run_reduced

    out = run_reduced(with_scaling(scene, S), S=S, every=scene.process.duration / 1000.0)
    red = Run(out.ts, out.summary["drying_end_s"], time.perf_counter() - t)
    if red.drying_end_s is None:
        study.omit("hybrid_vs_dem", f"reduced model at S = {S:g}", "no drying end")
        return
    add_rows(study, "hybrid_vs_dem", [(f"reduced model (S = {S:g})", red),
                                      (f"full DEM (S = {S:g}, 1 seed)", dem_ref)],
             f"the full thermal DEM at S = {S:g} (one seed)")
    err = abs(study.rows[-2]["drying_end_rel_error"])
    # the cheapest DEM setting at least as accurate as the reduced model, against the same
    # reference: the DEM rows of the S ladder
    dem_rows = [r for r in study.rows if r["knob"] == "dem.thermal_time_scaling"]
    equal = next((r for r in dem_rows if abs(r["drying_end_rel_error"]) <= err),
                 {"setting": S_label, "wall_time_s": dem_ref.wall_time_s})
    study.extra["hybrid"] = {
        "thermal_time_scaling": S,
        "reduced_wall_time_s": red.wall_time_s,
        "dem_wall_time_s": dem_ref.wall_time_s,
        "speedup": dem_ref.wall_time_s / red.wall_time_s,
        "drying_end_rel_error": study.rows[-2]["drying_end_rel_error"],
        "dem_at_equal_accuracy": f"S = {equal['setting']}",
        "speedup_at_equal_accuracy": equal["wall_time_s"] / red.wall_time_s,
        "note": "one DEM seed: the DEM's own seed-to-seed scatter of the batch's drying end is "
                "not resolved here (see `lyodrum validate`)",
    }
    at_s1 = unscaled_cost(scene, study, S, dem_ref)
    if at_s1 is not None:
        study.extra["hybrid"]["at_process_scale"] = at_s1


def unscaled_cost(scene: Scene, study: Study, S: float, dem_ref: Run) -> dict | None:
    """What the hybrid saves where it is used: at S = 1 (the real process) the full DEM would
    have to simulate the whole drying time. Its wall time there is extrapolated from the
    measured DEM run (wall seconds per simulated second, the run's warm-up counted as simulated
    time; the drying time from the pilot estimate); the hybrid pays the calibration run (from
    the statistics' provenance) once and the reduced model's estimate (the pilot)."""
    pilot = study.extra.get("pilot") or {}
    if not pilot.get("drying_end_s") or not dem_ref.drying_end_s:
        return None
    simulated = dem_ref.drying_end_s / S + warmup_seconds(scene)
    per_simulated_s = dem_ref.wall_time_s / simulated
    dem_s1 = per_simulated_s * pilot["drying_end_s"]
    calibration = None
    try:
        from coupling.statistics.file import read_statistics

        calibration = read_statistics(scene.reduced.statistics).provenance.get("wall_time_s")
    except Exception:  # noqa: BLE001 - a missing figure is reported as None, not an error
        calibration = None
    out = {
        "drying_end_s": pilot["drying_end_s"],
        "reduced_wall_time_s": pilot["wall_time_s"],
        "dem_wall_time_s_extrapolated": dem_s1,
        "speedup": dem_s1 / pilot["wall_time_s"],
        "calibration_wall_time_s": calibration,
        "speedup_with_calibration": (dem_s1 / (pilot["wall_time_s"] + calibration)
                                     if calibration else None),
        "note": (f"full DEM at S = 1 extrapolated from the S = {S:g} run "
                 f"({per_simulated_s:.3g} wall s per simulated s, one seed) over the pilot's "
                 "drying time; the reduced model's accuracy at S = 1 is not measured against "
                 "DEM there (no DEM can run it): it is validated at S = 600-10^4 (lyodrum "
                 "validate, README)"),
    }
    return out
