"""`lyodrum estimate --model penetration`: the penetration model (reduced.penetration) for a
scene, with its parameters from the scene and the contact statistics, and its outputs in the
shape of `coupling.estimate.reduced_run` (the time-series columns of docs/outputs.md §8, the `estimate --json` keys of §2).

Parameters from the scene and the statistics (nothing is fitted to results):

* **Covered wall** ``A_W = 2 eps R L`` from the filling degree ``f = N V_bead/(phi pi R^2 L)``
  (``phi`` = `coupling.scene.bed.PACKING`), ``(eps - sin eps cos eps)/pi = f``; heated end caps
  add their covered segments ``2 f pi R^2``.
* **Contact time** ``t_R = N_mix / n`` with ``N_mix`` from the wall episodes of the contact
  statistics: a bed patch stays on the wall for one episode ``tau`` and then mixes, so the
  penetration heat per episode is ``prop. sqrt(tau)`` and the time-mean coefficient over the
  episode-length distribution is that of ``t_R = (E[tau] / E[sqrt(tau)])^2`` (= tau for equal
  episodes); ``N_mix = n t_R``, ``n`` the drum's revolutions per second. The constant contact
  model has no episodes: then ``t_R = 2 eps / omega`` (the passive layer's pass, docs/sources.md §6).
* **Wall contacts** (effects.wall_conduction): ``N phi_w`` beads on the wall with the statistics'
  time-mean Hertz radius ``<a>`` (real modulus), ``alpha_contact = N phi_w 2 lam_ij <a>/A_W`` with
  the bed's current conductivity and size factor (docs/model.md §2, §6); the constant model gives
  ``N f K / A_W``.
* **Bead-bead contacts** (effects.bead_conduction): coordination ``Z`` and mean pair radius of
  the statistics, for the bed conductivity.
* **Gas gap and radiation** as the scene's effects and ``[process.gas]``, ``drum.emissivity``,
  ``material.emissivity`` ask.
"""
from __future__ import annotations

import math
import time
from dataclasses import dataclass, replace

import numpy as np
import pandas as pd

from coupling.estimate.reasons import why_no_drying
from coupling.errors import InputError
from coupling.estimate.indicators import add_rates, indicators
from reduced.gas_gap import GasInputs
from reduced.penetration import BedParameters, PenetrationResult, coefficients, simulate
from reduced.radiation import RadiationInputs
from coupling.scene.bed import PACKING
from coupling.estimate.reduced_run import TS_COLUMNS
from coupling.output.tables import json_ready
from coupling.scene.settings import Scene
from coupling.scene.size_distribution import require_one_size
from reduced import bead, radiation
from reduced.law import X_DES

NOTE = ("bed-average continuum model (Schlünder & Mollekopf penetration model): it gives no "
        "bead-to-bead dispersion; drying_end_s is when the bed MEAN reaches the limit and "
        "primary_drying_end_s when the bed MEAN loses its ice, not the last bead")


@dataclass
class PenetrationOutcome:
    ts: pd.DataFrame
    summary: dict
    result: PenetrationResult
    parameters: BedParameters


def _statistics(scene: Scene):
    from coupling.scene.load import require_statistics
    from coupling.statistics.file import check_mechanics, read_statistics

    path = require_statistics(scene)
    stats = read_statistics(path)
    differ = check_mechanics(stats, scene)
    notes = []
    if differ:
        msg = f"the contact statistics {path} come from other mechanics ({', '.join(differ)} differ)"
        if not scene.reduced.allow_other_mechanics:
            raise InputError(scene.path, tuple(differ),
                             msg + "; recalibrate or set reduced.allow_other_mechanics = true")
        notes.append("warning: " + msg)
    return path, stats, notes


def contact_time(episode_s) -> float:
    """``t_R = (E[tau] / E[sqrt(tau)])^2`` of the episode lengths (module docstring)."""
    tau = np.asarray(episode_s, dtype=float)
    tau = tau[np.isfinite(tau) & (tau > 0)]
    if tau.size == 0:
        raise ValueError("no wall episodes")
    return float((tau.mean() / np.sqrt(tau).mean()) ** 2)


def bed_parameters(scene: Scene) -> tuple[BedParameters, dict]:
    """The penetration model's parameters of a scene, and what they came from (``info``)."""
    require_one_size(scene, "estimate --model penetration")
    d, b, fx = scene.drum, scene.beads, scene.effects
    R, L, N = d.radius, d.length, b.count
    bed = scene.resolved.bed
    f, eps = bed.filling_degree, bed.half_angle
    heated = d.end_caps == "heated"
    A_W = scene.resolved.covered_wall_area
    n_rev = abs(d.speed) / (2.0 * math.pi)
    info = {"filling_degree": f, "bed_half_angle_deg": math.degrees(eps), "covered_wall_area_m2": A_W,
            "notes": []}
    radii = fixed = Z = a_pair = 0.0
    cm = scene.reduced.contacts
    if cm.model == "constant":
        fixed = N * cm.wall_contact_fraction * cm.wall_conductance if fx.wall_conduction else 0.0
        t_R = 2.0 * eps / max(abs(d.speed), 1e-12)
        info.update(contact_model="constant", statistics=None, provisional=False, statistics_method=None,
                    contact_time_source="passive-layer pass 2 eps / omega (no episode statistics)")
        info["notes"].append("constant contact model: no bead-bead contact statistics, the bed "
                             "conductivity counts gas and radiation only")
    else:
        path, stats, notes = _statistics(scene)
        info["notes"] += notes
        if fx.wall_conduction:
            radii = N * stats.wall.contact_fraction * stats.wall.mean_a_m
            if heated:
                if stats.caps is None:
                    raise InputError(path, ("reduced.statistics", "drum.end_caps"),
                                     "the end caps are heated but the statistics hold no cap episodes")
                radii += N * stats.caps.contact_fraction * stats.caps.mean_a_m
        Z = stats.pairs.coordination_number  # pairs carry the gas lens even without contact conduction
        a_pair = stats.pairs.mean_a_m if fx.bead_conduction else 0.0
        try:
            t_R = contact_time(stats.wall.episode_s)
        except ValueError:
            raise InputError(path, ("reduced.statistics",), "the statistics hold no wall episodes") from None
        info.update(contact_model="statistics", statistics=str(path), provisional=stats.provisional,
                    statistics_method=stats.provenance.get("method"),
                    wall_contact_fraction=stats.wall.contact_fraction,
                    wall_mean_contact_radius_m=stats.wall.mean_a_m,
                    mean_episode_s=float(np.mean(stats.wall.episode_s)),
                    contact_time_source="(E[tau]/E[sqrt tau])^2 of the statistics' wall episodes")
    gas = rad = None
    if fx.gas_conduction:
        g = scene.process.gas
        gas = GasInputs(g.conductivity, g.heat_capacity, g.molar_mass, scene.process.pressure,
                        g.accommodation, g.roughness, g.cutoff, g.coverage)
    if fx.radiation:
        A_s, A_o = radiation.free_surface_areas(R, L, eps)
        rad = RadiationInputs(d.emissivity, scene.material.emissivity, scene.process.gas.coverage,
                              A_s, A_o)
        info["free_surface_area_m2"] = A_s
    info.update(contact_time_s=t_R, mixing_number=n_rev * t_R if n_rev > 0 else None)
    par = BedParameters(law=scene.resolved.law(1.0), beads=N, diameter=b.diameter, packing=PACKING,
                        wall_area=A_W, T_wall=d.wall_temperature, lam_wall=d.conductivity,
                        wall_contact_radii=radii, wall_fixed_conductance=fixed,
                        coordination=Z,
                        pair_radius=a_pair, contact_time=t_R, gas=gas, radiation=rad)
    return par, info


def time_series(res: PenetrationResult) -> pd.DataFrame:
    """columns of docs/outputs.md §8 for the bed mean (min = max = mean, std 0; fractions 0 or 1)."""
    T_C = res.T - 273.15
    st = res.stage
    ts = pd.DataFrame({
        "time_s": res.t, "T_mean_C": T_C, "T_min_C": T_C, "T_max_C": T_C,
        "T_std_K": np.zeros_like(T_C), "X_mean": res.X, "X_min": res.X, "X_max": res.X,
        "X_std": np.zeros_like(T_C),
        "frac_heating": ((st == bead.HEATING) | (st == bead.SENSIBLE)).astype(float),
        "frac_sublimating": (st == bead.SUBLIMATION).astype(float),
        "frac_desorbing": (st == bead.DESORPTION).astype(float),
        "wall_heat_J": res.heat, "wall_heat_flow_W": res.flow,
    })
    return add_rates(ts)[list(TS_COLUMNS)]


def _plateau_coefficients(par: BedParameters, scene: Scene, X0: float) -> dict:
    """The coefficients at the start of the sublimation period (T_sub, X0), for the report."""
    c = coefficients(par, scene.process.sublimation_temperature, max(X0, par.law[X_DES]))
    return {k: c[k] for k in ("alpha_contact", "alpha_gas", "alpha_rad", "alpha_WP", "lam_bed",
                              "alpha_bed", "erf_zeta", "alpha_SB", "alpha", "Q_wall", "Q_free",
                              "penetration_depth")}


def _why_not(scene: Scene, res: PenetrationResult, par: BedParameters) -> str | None:
    if res.drying_end_s is not None:
        return None
    T_sub = scene.process.sublimation_temperature
    if scene.drum.wall_temperature <= T_sub or not scene.effects.drying:
        return why_no_drying(scene)
    if coefficients(par, res.T0, res.X0)["Q_W"] <= 0.0:
        return "no heat path is switched on: nothing reaches the bed"
    return (f"not reached within process.duration = {scene.process.duration / 3600:.4g} h: the bed "
            f"mean is at X = {res.X[-1]:.4g}")


def run_penetration(scene: Scene, every: float | None = None) -> PenetrationOutcome:
    """The penetration model for `scene` (always at thermal time scaling 1, docs/model.md §6)."""
    from coupling.estimate.engineering import process_quantities

    if scene.process.recipe:
        raise InputError(scene.path, "process.recipe",
                         "the penetration model runs at one wall temperature: use --model reduced "
                         "for a recipe")
    if scene.effects.vapour_transport and scene.effects.drying:
        raise InputError(scene.path, "effects.vapour_transport",
                         "the penetration model holds the bed's ice at T_sub (heat-limited); it has "
                         "no dried shell to limit the vapour: use --model reduced")
    t0 = time.perf_counter()
    if scene.dem.thermal_time_scaling != 1.0:
        scene = replace(scene, dem=replace(scene.dem, thermal_time_scaling=1.0))
    par, info = bed_parameters(scene)
    pr = scene.process
    step = every if every is not None else pr.duration / 1000.0
    res = simulate(par, scene.beads.initial_temperature, scene.beads.initial_water_content,
                   pr.water_content_limit, pr.duration, min(step, pr.duration), scene.effects.drying)
    ts = time_series(res)
    notes = list(scene.notes) + list(info.pop("notes"))
    if res.flashed:
        notes.append(f"the initial state is off equilibrium: flashed to T = {res.T0 - 273.15:.3f} degC, "
                     f"X = {res.X0:.4g}")
    plateau = _plateau_coefficients(par, scene, res.X0)
    if plateau["penetration_depth"] and plateau["penetration_depth"] < scene.beads.diameter:
        notes.append(f"penetration depth {plateau['penetration_depth'] * 1e3:.3g} mm in t_R is below "
                     f"the bead diameter: the continuum bed side is at its limit (docs/sources.md §4.2)")
    if not par.wall_contact_radii and not par.wall_fixed_conductance and not (par.gas or par.radiation):
        notes.append("no wall heat path is on")
    if scene.effects.collisional_conduction:
        notes.append("effects.collisional_conduction has no counterpart in the penetration model: "
                     "its contacts are the time-mean static ones")
    if plateau["lam_bed"] == 0.0:
        notes.append("no conduction path inside the bed: its side is dropped (alpha = alpha_WP)")
    inds = indicators(ts, pr.sublimation_temperature, res.primary_drying_end_s, scene.indicators)
    summary = {
        "scene": str(scene.path), "name": scene.name, "model": "penetration",
        "drying_end_s": res.drying_end_s, "drying_end_ci_s": None,
        "primary_drying_end_s": res.primary_drying_end_s, "primary_drying_end_ci_s": None,
        "heating_end_s": res.heating_end_s,
        "primary_drying_end_reason": (
            "the bed mean reached the limit (above X_des) while ice remained; the run stops there"
            if res.primary_drying_end_s is None and res.drying_end_s is not None
            else _why_not(scene, res, par) if res.primary_drying_end_s is None else None),
        "reason": _why_not(scene, res, par),
        "method": "bed-mean penetration model (no batch extreme: one bed-average state)",
        "water_content_limit": pr.water_content_limit,
        "beads": None, "batch_beads": scene.beads.count, "replicates": None,
        "drying_time_quantiles_s": None,
        "indicators": inds, "energy_closure": res.energy_closure,
        "wall_time_s": time.perf_counter() - t0, "thermal_time_scaling": 1.0,
        "sublimation_temperature_C": pr.sublimation_temperature - 273.15,
        "effects": list(scene.effects.on()),
        "process_time_simulated_s": float(ts["time_s"].iloc[-1]),
        "penetration": {**info, "plateau_coefficients": plateau},
        "contact_statistics": {"provisional": info.get("provisional", False),
                               "method": info.get("statistics_method"), "file": info.get("statistics")},
        "note": NOTE, "notes": notes, "interrupted": False,
        "process_quantities": process_quantities(scene, ts, res.drying_end_s),
    }
    return PenetrationOutcome(ts, json_ready(summary), res, par)
