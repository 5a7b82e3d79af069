"""The engineer's quantities of an estimate (issue 18 item 6) against hand computations."""
import math
from pathlib import Path

import numpy as np
import pandas as pd
import pytest
from scipy.optimize import brentq

from coupling.estimate.engineering import R_WATER_VAPOUR, process_quantities, summary_lines, wetted_wall_area
from coupling.estimate.indicators import INDICATOR_NAMES
from coupling.scene.load import load

ROOT = Path(__file__).resolve().parents[3]
SMALL = ROOT / "scenes" / "validate_small.toml"


def hand_area(scene, caps=False):
    """2 eps R L: eps from (eps - sin eps cos eps)/pi = N V / (0.6 pi R^2 L), solved here
    by a bracketing root finder independent of coupling.statistics.provisional's bisection."""
    R, L = scene.drum.diameter / 2, scene.drum.length
    f = scene.beads.count * math.pi / 6 * scene.beads.diameter**3 / (0.6 * math.pi * R * R * L)
    eps = brentq(lambda e: (e - math.sin(e) * math.cos(e)) / math.pi - f, 1e-9, math.pi - 1e-9,
                 xtol=1e-14)
    return 2 * eps * R * L + (2 * R * R * (eps - math.sin(eps) * math.cos(eps)) if caps else 0.0)


def synthetic(scene, t_end=1000.0, n=101, k=2e-4, W=0.5, T_bed_C=-26.7):
    """Linear drying X = X0 - k t, a constant wall heat flow W, a bed at T_bed throughout a
    sublimation period that covers every row."""
    t = np.linspace(0.0, t_end, n)
    X0 = scene.beads.initial_water_content
    return pd.DataFrame({
        "time_s": t, "X_mean": X0 - k * t, "drying_rate_per_s": np.full(n, k),
        "wall_heat_flow_W": np.full(n, W), "wall_heat_J": W * t * 8,  # 8 batches summed
        "frac_sublimating": np.ones(n), "T_mean_C": np.full(n, T_bed_C)})


def test_hand_computed_quantities_of_a_linear_run():
    scene = load(SMALL)
    ts = synthetic(scene)
    t_dry = 750.0
    pq = process_quantities(scene, ts, t_dry)
    M = 100 * 63.5e-6  # beads.count x dry mass
    assert pq["batch_dry_mass_kg"] == pytest.approx(M, rel=1e-12)
    X_end = 0.33 - 2e-4 * t_dry
    assert pq["water_content_end"] == pytest.approx(X_end, rel=1e-12)
    assert pq["water_removed_kg"] == pytest.approx(M * (0.33 - X_end), rel=1e-12)
    assert pq["vapour_flow_peak_kg_per_h"] == pytest.approx(M * 2e-4 * 3600, rel=1e-12)
    # mean = water removed / time to the drying end = the constant rate here
    assert pq["vapour_flow_mean_kg_per_h"] == pytest.approx(M * 2e-4 * 3600, rel=1e-12)
    # ideal gas at 0.5 mbar and T_sub = -26.7 degC
    v = M * 2e-4 * 3600 * R_WATER_VAPOUR * (273.15 - 26.7) / 50.0
    assert pq["vapour_volume_flow_peak_m3_per_h"] == pytest.approx(v, rel=1e-9)
    A = hand_area(scene)
    assert pq["wetted_wall_area_m2"] == pytest.approx(A, rel=1e-9)
    for key in ("wall_heat_flow_peak_W", "wall_heat_flow_plateau_W", "wall_heat_flow_mean_W"):
        assert pq[key] == pytest.approx(0.5, rel=1e-12), key  # per batch, not the 8 summed
    assert pq["wall_heat_flux_plateau_W_per_m2"] == pytest.approx(0.5 / A, rel=1e-9)
    # h = q / (A (T_wall - T_bed)) = 0.5 / (A x 46.7 K)
    assert pq["wall_heat_transfer_coefficient_W_per_m2_K"] == pytest.approx(
        0.5 / (A * 46.7), rel=1e-9)
    assert pq["basis"] == "to the drying end"
    assert all(k.endswith(("_kg", "_kg_per_h", "_m3_per_h", "_W", "_m2", "_W_per_m2",
                           "_W_per_m2_K")) or k in ("basis", "water_content_end", "vapour_volume_flow_basis") for k in pq)


def test_not_dry_uses_the_last_row_and_heated_caps_add_their_segments():
    scene = load(SMALL)
    pq = process_quantities(scene, synthetic(scene), None)
    assert pq["water_content_end"] == pytest.approx(0.33 - 2e-4 * 1000.0)
    assert "not dry" in pq["basis"]
    heated = load(SMALL, ["drum.end_caps=heated"])
    assert wetted_wall_area(heated) == pytest.approx(hand_area(heated, caps=True), rel=1e-9)
    assert wetted_wall_area(heated) > wetted_wall_area(scene)


def test_a_bed_hotter_than_the_wall_has_no_coefficient():
    scene = load(SMALL)
    pq = process_quantities(scene, synthetic(scene, T_bed_C=25.0), 500.0)
    assert pq["wall_heat_transfer_coefficient_W_per_m2_K"] is None
    assert "effective wall heat-transfer coefficient -" in summary_lines(pq)[2]


def test_the_estimate_carries_them_with_units():
    """A short reduced run: the JSON object and the summary lines, units in every line, and the
    water removed is the dry mass x (X_ini - X_mean at the last row) of the run's own table."""
    from coupling.estimate.reduced_run import estimate_fields, run_reduced
    from coupling.output.summary_text import estimate_summary

    scene = load(SMALL, ["reduced.replicates=2", "process.duration=5 h"])
    out = run_reduced(scene)
    pq = out.summary["process_quantities"]
    assert out.summary["drying_end_s"] is None  # 5 h: not dry, the basis is the run's end
    X_last = float(out.ts["X_mean"].iloc[-1])
    assert pq["water_removed_kg"] == pytest.approx(100 * 63.5e-6 * (0.33 - X_last), rel=1e-9)
    assert pq["water_removed_kg"] > 0
    text = estimate_summary(estimate_fields(scene, out.summary))
    for unit in ("kg/h", "m3/h", "W/m2", "W/(m2 K)", " kg,"):
        assert unit in text, unit
    for name in INDICATOR_NAMES:
        e = out.summary["indicators"][name]
        assert e["level_unit"] in ("K", "K/s", "1/s", "W") and e["threshold_unit"]
    assert out.summary["indicators"]["wall_heat_flow_fall"]["level_unit"] == "W"


def test_the_pump_load_follows_a_recipe_s_pressure(tmp_path):
    """A constant mass flow while a recipe holds 0.5 mbar to 300 s and falls linearly to
    0.1 mbar at 600 s: the volume flow is the ideal gas at each row's pressure and its T_sub,
    here against a fine quadrature of the same law (peak at 0.1 mbar, mean to the drying end)."""
    from reduced.sublimation import sublimation_temperature
    from tests.coupling.scene.test_recipe import recipe_scene

    nodes = [("0 s", "20 degC", "0.5 mbar"), ("300 s", "20 degC", "0.5 mbar"),
             ("600 s", "20 degC", "0.1 mbar")]
    scene = recipe_scene(tmp_path, 'process.sublimation_temperature="auto"', nodes=nodes)
    ts = synthetic(scene, n=10001)
    pq = process_quantities(scene, ts, 750.0)
    flow = 100 * 63.5e-6 * 2e-4 * 3600  # [kg/h]
    volume = lambda p: flow * R_WATER_VAPOUR * sublimation_temperature(p) / p  # noqa: E731
    assert pq["vapour_volume_flow_peak_m3_per_h"] == pytest.approx(volume(10.0), rel=1e-9)
    t = np.linspace(300.0, 600.0, 30001)
    ramp = np.trapezoid([volume(p) for p in np.interp(t, [300, 600], [50.0, 10.0])], t)
    mean = (300.0 * volume(50.0) + ramp + 150.0 * volume(10.0)) / 750.0
    # rows 0.1 s apart: the trapezoid over them misses the ramp's curvature by ~3e-8
    assert pq["vapour_volume_flow_mean_m3_per_h"] == pytest.approx(mean, rel=1e-6)
    assert pq["vapour_volume_flow_basis"].startswith("at the recipe's pressure")
    assert "at the recipe's pressure" in "\n".join(summary_lines(pq))
    # held at 0.5 mbar it is the one process pressure's
    held = process_quantities(load(SMALL), ts, 750.0)
    assert held["vapour_volume_flow_basis"] == "at the process pressure and T_sub"
