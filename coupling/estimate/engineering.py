"""The quantities a process engineer sizes a plant with, from an estimate's time series: batch
dry mass and water removed, vapour flow (condenser and pump load), wall heat flow, wall heat
flux and the effective wall heat-transfer coefficient (the `process_quantities` object of
`estimate --json`; every key ends in its unit).

Definitions (stated, as the summary and the JSON say them):

* **batch dry mass** ``M = beads.count x beads.dry_mass``;
* **water removed** ``M (X_ini - X_end)``, ``X_end`` the bed-mean water content at the drying
  end (interpolated), or at the run's last row when the batch is not dry;
* **vapour flow** ``M x drying_rate_per_s`` (``-dX_mean/dt``), the condenser load in kg/h;
  peak over the run, mean = water removed / the time it took. The pump's volume flow is that
  mass flow as an ideal gas at ``process.pressure`` and ``T_sub`` (water vapour, R = 461.5
  J/(kg K)), in m3/h; with a recipe whose pressure changes, at each row's pressure and its
  ``T_sub`` (peak over the rows, mean = the volume up to the drying end over that time);
* **wall heat flow** ``wall_heat_flow_W`` of the batch: peak, plateau (the median over the
  sublimation period, the rows where ``frac_sublimating`` is at least half its maximum: the
  indicators' plateau) and mean (the batch's wall heat up to the drying end over that time);
* **wetted wall area** ``A``: the drum wall under the bed, ``2 eps R L``, ``eps`` the half
  central angle of a circular segment that holds the beads at packing 0.6
  (`coupling.statistics.provisional.bed_half_angle`), plus both end caps' segments ``2 R^2 (eps - sin eps
  cos eps)`` when the caps are heated;
* **wall heat flux** = heat flow / A (peak, plateau);
* **effective wall heat-transfer coefficient** ``h = q / (A (T_wall - T_mean))`` over the
  sublimation period, its median (the bed's own resistance included: it is what a jacket sees).
"""
from __future__ import annotations

import math

import numpy as np
import pandas as pd

from coupling.scene.recipe import (pressure_at, pressure_schedule,
                                   sublimation_temperature_at, wall_at)


R_WATER_VAPOUR = 461.5  # [J/(kg K)] specific gas constant of water vapour
KELVIN_OFFSET = 273.15


def wetted_wall_area(scene) -> float:
    """[m^2] the heated wall under the bed (module docstring; `Scene.resolved`)."""
    return scene.resolved.covered_wall_area


def _at(ts: pd.DataFrame, col: str, t_s: float) -> float:
    return float(np.interp(t_s, ts["time_s"].to_numpy(float), ts[col].to_numpy(float)))


def _finite_or_none(x):
    return float(x) if x is not None and np.isfinite(x) else None


def process_quantities(scene, ts: pd.DataFrame, drying_end_s: float | None) -> dict:
    """The `process_quantities` object (module docstring) of a run's time series."""
    b = scene.beads
    M = b.count * b.dry_mass
    t = ts["time_s"].to_numpy(float)
    end = drying_end_s if drying_end_s is not None else float(t[-1])
    X_end = _at(ts, "X_mean", end)
    removed = M * (b.initial_water_content - X_end)
    rate = ts["drying_rate_per_s"].to_numpy(float)
    flow = M * rate * 3600.0  # [kg/h]
    peak_flow = float(np.nanmax(flow)) if np.isfinite(flow).any() else None
    to_volume = R_WATER_VAPOUR * scene.process.sublimation_temperature / scene.process.pressure
    area = wetted_wall_area(scene)
    q = ts["wall_heat_flow_W"].to_numpy(float)
    subl = ts["frac_sublimating"].to_numpy(float)
    plateau_q = h_eff = None
    if np.nanmax(subl) > 0.0:
        period = subl >= 0.5 * np.nanmax(subl)
        plateau_q = float(np.median(q[period]))
        T_wall = wall_at(scene, ts["time_s"].to_numpy(float)[period])  # a recipe's, row by row
        dT = T_wall - (ts["T_mean_C"].to_numpy(float)[period] + KELVIN_OFFSET)
        ok = dT > 0.0
        if ok.any():
            h_eff = float(np.median(q[period][ok] / (area * dT[ok])))
    heat_to_end = float(np.interp(end, t, batch_heat_J(ts)))
    mean_q = heat_to_end / end if end > 0 else None
    peak_q = float(np.nanmax(q)) if np.isfinite(q).any() else None
    mean_flow = removed / (end / 3600.0) if end > 0 else None
    return {
        "basis": "to the drying end" if drying_end_s is not None else
                 "to the end of the run (the batch is not dry)",
        "batch_dry_mass_kg": M,
        "water_content_end": X_end,
        "water_removed_kg": removed,
        "vapour_flow_peak_kg_per_h": peak_flow,
        "vapour_flow_mean_kg_per_h": mean_flow,
        **_volume_flows(scene, t, flow, end, peak_flow, mean_flow, to_volume),
        "wall_heat_flow_peak_W": peak_q,
        "wall_heat_flow_plateau_W": plateau_q,
        "wall_heat_flow_mean_W": _finite_or_none(mean_q),
        "wetted_wall_area_m2": area,
        "wall_heat_flux_peak_W_per_m2": None if peak_q is None else peak_q / area,
        "wall_heat_flux_plateau_W_per_m2": None if plateau_q is None else plateau_q / area,
        "wall_heat_transfer_coefficient_W_per_m2_K": h_eff,
    }


def _volume_flows(scene, t, flow, end, peak_flow, mean_flow, to_volume) -> dict:
    """The pump's volume flows [m3/h] (module docstring): at the one process pressure, or at
    each row's pressure of a recipe whose pressure changes."""
    keys = ("vapour_volume_flow_peak_m3_per_h", "vapour_volume_flow_mean_m3_per_h",
            "vapour_volume_flow_basis")
    if pressure_schedule(scene) is None:
        return dict(zip(keys, (None if peak_flow is None else peak_flow * to_volume,
                               None if mean_flow is None else mean_flow * to_volume,
                               "at the process pressure and T_sub")))
    volume = (flow * R_WATER_VAPOUR * sublimation_temperature_at(scene, t)
              / pressure_at(scene, t))  # [m3/h] per row
    peak = float(np.nanmax(volume)) if np.isfinite(volume).any() else None
    upto = t <= end
    mean = None
    if end > 0 and upto.sum() > 1:
        v = np.nan_to_num(volume[upto])
        mean = float(np.sum(0.5 * (v[1:] + v[:-1]) * np.diff(t[upto]))) / end
    return dict(zip(keys, (peak, mean, "at the recipe's pressure and its T_sub at each time")))


def batch_heat_J(ts: pd.DataFrame) -> np.ndarray:
    """[J] the wall heat into one batch up to each row: `wall_heat_flow_W` (per batch, the
    backward difference of the heat over each output interval) summed over the intervals."""
    t = ts["time_s"].to_numpy(float)
    W = ts["wall_heat_flow_W"].to_numpy(float)
    return np.concatenate([[0.0], np.cumsum(W[1:] * np.diff(t))])


def _g(x, unit: str) -> str:
    return "-" if x is None or not math.isfinite(x) else f"{x:.3g} {unit}"


def summary_lines(pq: dict | None) -> list[str]:
    """The summary's lines of `process_quantities` (every number with its unit)."""
    if not pq:
        return []
    return [
        f"batch: dry mass {_g(pq['batch_dry_mass_kg'], 'kg')}, water removed "
        f"{_g(pq['water_removed_kg'], 'kg')} (bed mean X -> {pq['water_content_end']:.3g}, "
        f"{pq['basis']})",
        f"vapour flow (condenser load): peak {_g(pq['vapour_flow_peak_kg_per_h'], 'kg/h')}, mean "
        f"{_g(pq['vapour_flow_mean_kg_per_h'], 'kg/h')}; pump load "
        f"{pq.get('vapour_volume_flow_basis', 'at the process pressure and T_sub')}: peak {_g(pq['vapour_volume_flow_peak_m3_per_h'], 'm3/h')}, mean "
        f"{_g(pq['vapour_volume_flow_mean_m3_per_h'], 'm3/h')}",
        f"wall heat flow: peak {_g(pq['wall_heat_flow_peak_W'], 'W')}, plateau "
        f"{_g(pq['wall_heat_flow_plateau_W'], 'W')}, mean {_g(pq['wall_heat_flow_mean_W'], 'W')}; "
        f"flux over the wetted wall ({_g(pq['wetted_wall_area_m2'], 'm2')}): plateau "
        f"{_g(pq['wall_heat_flux_plateau_W_per_m2'], 'W/m2')}, peak "
        f"{_g(pq['wall_heat_flux_peak_W_per_m2'], 'W/m2')}; effective wall heat-transfer "
        f"coefficient {_g(pq['wall_heat_transfer_coefficient_W_per_m2_K'], 'W/(m2 K)')}",
    ]
