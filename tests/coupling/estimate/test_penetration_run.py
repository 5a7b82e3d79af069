"""The penetration model (reduced.penetration, coupling.estimate.penetration_run): closed forms of the
heating and sublimation periods, the sublimation time with a state-dependent coefficient against
its quadrature, the coefficient algebra, effect switches, and the real command line."""
import json
import math
import subprocess
import sys

import numpy as np
import pytest
from scipy.integrate import quad

from reduced.penetration import coefficients, neumann_root
from coupling.estimate.penetration_run import TS_COLUMNS, bed_parameters, contact_time, run_penetration
from coupling.scene.bed import PACKING, bed_half_angle
from coupling.scene.load import load
from tests.common import ROOT

PAPER = str(ROOT / "scenes" / "paper_drum.toml")
GAS, RAD = "effects.gas_conduction=true", "effects.radiation=true"


@pytest.fixture(scope="module")
def runs():
    """The paper scene with contact only, + gas, + radiation, + both."""
    return {k: run_penetration(load(PAPER, sets)) for k, sets in
            (("contact", []), ("gas", [GAS]), ("rad", [RAD]), ("both", [GAS, RAD]))}


def test_constant_coefficient_periods_against_their_closed_forms():
    # constant contact model: alpha = N f K / A_W, no bed conduction -> alpha_WP alone, constant
    K, f = 2e-5, 0.4
    sc = load(PAPER, ['reduced.contacts.model="constant"', f"reduced.contacts.wall_conductance={K} W/K",
                      f"reduced.contacts.wall_contact_fraction={f}"])
    out = run_penetration(sc)
    N, b, m = sc.beads.count, sc.beads, sc.material
    M_dry = N * b.dry_mass
    T_W, T_sub = sc.drum.wall_temperature, sc.process.sublimation_temperature
    A_alpha = N * f * K  # A_W alpha [W/K]
    # heating: exponential approach, t = tau ln((T_W - T0)/(T_W - T_sub)), tau = M c1 / (A alpha)
    c1 = m.dry_heat_capacity + b.initial_water_content * m.ice_heat_capacity
    t_heat = M_dry * c1 / A_alpha * math.log((T_W - b.initial_temperature) / (T_W - T_sub))
    assert out.summary["heating_end_s"] == pytest.approx(t_heat, rel=1e-7)
    # sublimation: t_I = M_dry (X0 - X_cr) dh_sub / (A_W alpha (T_W - T_sub)), X_cr = X_des
    t_I = M_dry * (b.initial_water_content - m.desorption_threshold) * m.sublimation_enthalpy \
        / (A_alpha * (T_W - T_sub))
    assert out.summary["primary_drying_end_s"] - t_heat == pytest.approx(t_I, rel=1e-7)
    assert out.summary["drying_end_s"] > out.summary["primary_drying_end_s"]
    # the plateau is exactly at T_sub, and the heat flow there is A alpha (T_W - T_sub)
    ts = out.ts
    on = ts["frac_sublimating"] == 1.0
    assert np.allclose(ts.loc[on, "T_mean_C"] + 273.15, T_sub, atol=1e-9)
    assert np.allclose(ts.loc[on, "wall_heat_flow_W"], A_alpha * (T_W - T_sub), rtol=1e-12)


def test_sublimation_time_with_state_dependent_coefficient_against_quadrature(runs):
    out = runs["gas"]
    par, sc = out.parameters, load(PAPER, [GAS])
    b, m = sc.beads, sc.material
    T_sub = sc.process.sublimation_temperature
    # t_I = M_dry dh_sub int_{X_des}^{X0} dX / Q_W(T_sub, X)
    integrand = lambda X: 1.0 / coefficients(par, T_sub, X)["Q_W"]  # noqa: E731
    X_full = m.porosity * m.ice_density * math.pi / 6 * b.diameter**3 / b.dry_mass  # ice fills the pores
    integral, _ = quad(integrand, m.desorption_threshold, b.initial_water_content, epsabs=0, epsrel=1e-10,
                       points=[X_full], limit=200)
    t_I = b.count * b.dry_mass * m.sublimation_enthalpy * integral
    s = out.summary
    assert s["primary_drying_end_s"] - s["heating_end_s"] == pytest.approx(t_I, rel=1e-6)


def test_coefficient_algebra_at_the_plateau(runs):
    par = runs["both"].parameters
    sc = load(PAPER, [GAS, RAD])
    T_sub, X = sc.process.sublimation_temperature, 0.25
    c = coefficients(par, T_sub, X)
    assert c["alpha_WP"] == pytest.approx(c["alpha_contact"] + c["alpha_gas"] + c["alpha_rad"], rel=1e-14)
    assert 1 / c["alpha"] == pytest.approx(1 / c["alpha_WP"] + 1 / c["alpha_SB"], rel=1e-12)
    assert c["alpha_SB"] * c["erf_zeta"] == pytest.approx(c["alpha_bed"], rel=1e-12)
    # alpha_bed = (2/sqrt(pi)) sqrt((rho c lam)_bed / t_R), by hand
    rho_dry = PACKING * sc.beads.dry_mass / (math.pi / 6 * sc.beads.diameter**3)
    rc = rho_dry * (sc.material.dry_heat_capacity + X * sc.material.ice_heat_capacity)
    by_hand = 2 / math.sqrt(math.pi) * math.sqrt(rc * c["lam_bed"] / par.contact_time)
    assert c["alpha_bed"] == pytest.approx(by_hand, rel=1e-12)
    # the Neumann root of Ph = rho_dry (X - X_des) dh_sub / (rho c (T_W - T_sub))
    Ph = rho_dry * (X - 0.105) * sc.material.sublimation_enthalpy / (rc * (sc.drum.wall_temperature - T_sub))
    z = neumann_root(Ph)
    assert math.sqrt(math.pi) * z * math.exp(z * z) * math.erf(z) == pytest.approx(1 / Ph, rel=1e-10)
    assert c["erf_zeta"] == pytest.approx(math.erf(z), rel=1e-10)
    # 5 mm beads: the wall-to-particle resistance controls (docs/sources.md §4.2)
    assert c["alpha"] > 0.9 * c["alpha_WP"]


def test_contact_mapping_from_the_statistics():
    sc = load(PAPER)
    par, info = bed_parameters(sc)
    assert contact_time([2.0, 2.0, 2.0]) == pytest.approx(2.0)
    assert contact_time([1.0, 4.0]) == pytest.approx((2.5 / 1.5) ** 2)
    R, L = sc.drum.radius, sc.drum.length
    f = sc.beads.count * math.pi / 6 * sc.beads.diameter**3 / (PACKING * math.pi * R * R * L)
    assert par.wall_area == pytest.approx(2 * bed_half_angle(f) * R * L)
    assert info["mixing_number"] == pytest.approx(par.contact_time * sc.drum.speed / (2 * math.pi))
    # alpha_contact = N phi_w 2 lam_ij a / A_W at the initial state (size factor 1)
    from coupling.statistics.file import read_statistics
    from reduced import bead
    st = read_statistics(sc.reduced.statistics)
    lam_b = bead.conductivity(par.law, sc.beads.initial_water_content)
    lam_h = 2 * lam_b * sc.drum.conductivity / (lam_b + sc.drum.conductivity)
    c = coefficients(par, 250.0, sc.beads.initial_water_content)
    expect = sc.beads.count * st.wall.contact_fraction * 2 * lam_h * st.wall.mean_a_m / par.wall_area
    assert c["alpha_contact"] == pytest.approx(expect, rel=1e-12)


def test_each_path_speeds_drying_and_the_ledger_closes(runs):
    end = {k: r.summary["drying_end_s"] for k, r in runs.items()}
    prim = {k: r.summary["primary_drying_end_s"] for k, r in runs.items()}
    assert end["contact"] > end["rad"] > end["gas"] > end["both"]
    assert prim["contact"] > prim["rad"] > prim["gas"] > prim["both"]
    for r in runs.values():
        s = r.summary
        assert s["primary_drying_end_s"] < s["drying_end_s"]
        assert s["energy_closure"] < 1e-4
        assert s["model"] == "penetration" and "dispersion" in s["note"]
        ts = r.ts
        assert list(ts.columns) == list(TS_COLUMNS)
        assert (ts["T_min_C"] == ts["T_mean_C"]).all() and (ts["X_std"] == 0).all()
        assert np.all(np.diff(ts["X_mean"]) <= 1e-15) and np.all(np.diff(ts["wall_heat_J"]) >= 0)
        assert ts["time_s"].iloc[-1] == pytest.approx(s["drying_end_s"])
        assert ts["X_mean"].iloc[-1] == pytest.approx(0.07, abs=1e-9)
    # an effect switched off is absent: drying off gives no drying end and keeps X
    off = run_penetration(load(PAPER, ["effects.drying=false", "process.duration=10 h"]))
    assert off.summary["drying_end_s"] is None and off.summary["reason"]
    assert (off.ts["X_mean"] == 0.33).all()


def test_cold_wall_reports_not_dry():
    out = run_penetration(load(PAPER, ["drum.wall_temperature=-30 degC", "process.duration=5 h"]))
    s = out.summary
    assert s["drying_end_s"] is None and s["primary_drying_end_s"] is None
    assert "not above the sublimation temperature" in s["reason"]
    assert out.ts["T_mean_C"].max() <= -30.0 + 1e-9


def test_cli_penetration_estimate(tmp_path):
    p = subprocess.run([sys.executable, "-m", "cli", "estimate", "scenes/paper_drum.toml", "--model",
                        "penetration", "--json", "--timeseries", str(tmp_path / "ts.csv")],
                       capture_output=True, text=True, cwd=ROOT, timeout=300)
    assert p.returncode == 0, p.stderr
    out = json.loads(p.stdout)
    for k in ("drying_end_s", "drying_end_ci_s", "primary_drying_end_s", "water_content_limit", "beads",
              "batch_beads", "replicates", "model", "drying_time_quantiles_s", "indicators",
              "energy_closure", "wall_time_s", "note"):
        assert k in out
    assert out["model"] == "penetration" and "no bead-to-bead dispersion" in out["note"]
    assert 0 < out["primary_drying_end_s"] < out["drying_end_s"]
    assert "bed mean" in p.stderr
    import pandas as pd
    assert list(pd.read_csv(tmp_path / "ts.csv").columns) == list(TS_COLUMNS)
    bad = subprocess.run([sys.executable, "-m", "cli", "estimate", "scenes/paper_drum.toml", "--model",
                          "penetration", "--beads-out", str(tmp_path / "b.csv")],
                         capture_output=True, text=True, cwd=ROOT, timeout=300)
    assert bad.returncode == 2 and "per-bead" in bad.stderr


def test_parameters_of_an_effect_that_is_off_change_nothing(runs):
    base = runs["contact"]
    other = run_penetration(load(PAPER, ["process.gas.accommodation=0.3", "process.gas.conductivity=0.03 W/m/K",
                                         "drum.emissivity=0.2", "material.emissivity=0.5"]))
    for k in ("drying_end_s", "primary_drying_end_s", "heating_end_s"):
        assert other.summary[k] == base.summary[k]
    assert other.ts.equals(base.ts)
    # and with the effect on, they do
    on = run_penetration(load(PAPER, [GAS, "process.gas.accommodation=0.3"]))
    assert on.summary["drying_end_s"] > runs["gas"].summary["drying_end_s"]
