"""[[process.recipe]] (coupling/scene/recipe.py, docs/model.md §10): the loader's checks, the
wall schedule, and both models following a ramp as the closed form of a sensible bead says."""
import math
import subprocess
import sys

import numpy as np
import pytest

from coupling.errors import InputError
from coupling.estimate.reduced_run import run_reduced
from coupling.scene import recipe
from coupling.scene.load import load
from reduced.sublimation import sublimation_temperature
from tests.common import ROOT, VALIDATE_SMALL

ROW = 'time = "{t}", wall_temperature = "{T}", pressure = "{p}"'


def rows(*nodes):
    return "process.recipe=[" + ", ".join("{" + ROW.format(t=t, T=T, p=p) + "}"
                                          for t, T, p in nodes) + "]"


RAMP = [("0 h", "-10 degC", "0.5 mbar"), ("2 h", "30 degC", "0.5 mbar")]


def recipe_scene(tmp_path, *sets, nodes=RAMP):
    """validate_small without drum.wall_temperature and process.pressure, with a recipe."""
    text = VALIDATE_SMALL.read_text()
    keep = [ln for ln in text.splitlines()
            if not ln.startswith(("wall_temperature =", "pressure ="))]
    f = tmp_path / "recipe.toml"
    f.write_text("\n".join(keep) + "\n")
    (tmp_path / "validate_small.stats.json").write_bytes(
        (ROOT / "scenes" / "validate_small.stats.json").read_bytes())
    return load(f, [rows(*nodes), *sets])


def test_the_recipe_sets_the_schedule_and_the_one_numbers(tmp_path):
    sc = recipe_scene(tmp_path)
    times, temps = recipe.schedule(sc)
    assert times.tolist() == [0.0, 7200.0] and temps.tolist() == [263.15, 303.15]
    assert recipe.schedule(sc, S=100.0)[0].tolist() == [0.0, 72.0]
    assert recipe.wall_range(sc) == (263.15, 303.15)
    assert sc.drum.wall_temperature == 303.15 and sc.process.pressure == 50.0
    assert recipe.wall_at(sc, [3600.0, 1e5]).tolist() == [283.15, 303.15]
    assert recipe.schedule(load(VALIDATE_SMALL)) is None


@pytest.mark.parametrize("nodes, key, reason", [
    ([("1 h", "0 degC", "0.5 mbar"), ("2 h", "20 degC", "0.5 mbar")], "process.recipe[0].time",
     "starts at time 0"),
    ([("0 h", "0 degC", "0.5 mbar"), ("2 h", "20 degC", "0.5 mbar"),
      ("2 h", "30 degC", "0.5 mbar")], "process.recipe[2].time", "times must increase"),
    ([("0 h", "0 degC", "0.5 mbar"), ("2 h", "20 degC", "0.2 mbar")],
     "process.recipe[1].pressure", "pinned sublimation temperature cannot follow"),
    ([("0 h", "0 degC", "0.5 mbar"), ("2 h", "20 degC", "7 mbar")],
     "process.recipe[1].pressure", "outside the range"),
    ([("0 h", "0 degC", "0.5 mbar"), ("2 h", "-400 degC", "0.5 mbar")],
     "process.recipe[1].wall_temperature", "absolute zero"),
])
def test_bad_recipes_are_refused_naming_the_row(tmp_path, nodes, key, reason):
    with pytest.raises(InputError) as e:
        recipe_scene(tmp_path, nodes=nodes)
    assert key in e.value.keys and reason in str(e.value)


def test_a_changing_pressure_sets_its_schedule_and_t_sub_follows_from_the_first_row(tmp_path):
    nodes = [("0 h", "0 degC", "0.5 mbar"), ("1 h", "30 degC", "0.1 mbar")]
    sc = recipe_scene(tmp_path, 'process.sublimation_temperature="auto"', nodes=nodes)
    times, pressures = recipe.pressure_schedule(sc)
    assert times.tolist() == [0.0, 3600.0] and pressures.tolist() == [50.0, 10.0]
    assert recipe.pressure_schedule(sc, S=100.0)[0].tolist() == [0.0, 36.0]
    assert recipe.pressure_range(sc) == (10.0, 50.0)
    assert sc.process.pressure == 50.0
    assert sc.process.sublimation_temperature == pytest.approx(sublimation_temperature(50.0))
    # one pressure in every row: no schedule (the constant law)
    assert recipe.pressure_schedule(recipe_scene(tmp_path)) is None


def test_a_pinned_t_sub_with_a_changing_pressure_exits_2_with_one_line(tmp_path):
    recipe_scene(tmp_path)  # writes the scene
    nodes = [("0 h", "0 degC", "0.5 mbar"), ("1 h", "30 degC", "0.1 mbar")]
    r = subprocess.run([sys.executable, "-m", "cli", "estimate", str(tmp_path / "recipe.toml"),
                        "--set", rows(*nodes)], capture_output=True, text=True, cwd=ROOT,
                       timeout=120)
    line = r.stderr.strip()
    assert r.returncode == 2 and "\n" not in line
    assert "recipe.toml" in line and "process.sublimation_temperature" in line
    assert "process.recipe[1].pressure" in line and "auto" in line


def test_a_recipe_with_a_constant_wall_or_pressure_exits_2_naming_both(tmp_path):
    recipe_scene(tmp_path)  # writes the scene
    f = tmp_path / "recipe.toml"
    for extra, key in (("drum.wall_temperature=20 degC", "drum.wall_temperature"),
                       ("process.pressure=0.5 mbar", "process.pressure")):
        r = subprocess.run([sys.executable, "-m", "cli", "estimate", str(f), "--set", rows(*RAMP),
                            "--set", extra], capture_output=True, text=True, cwd=ROOT,
                           timeout=120)
        assert r.returncode == 2
        line = r.stderr.strip()
        assert "\n" not in line and "process.recipe" in line and key in line
    r = subprocess.run([sys.executable, "-m", "cli", "estimate", str(f), "--set", rows(*RAMP),
                        "--model", "penetration"], capture_output=True, text=True, cwd=ROOT,
                       timeout=120)
    assert r.returncode == 2 and "one wall temperature" in r.stderr


def sensible_ramp(T0, tau, a, b, t1, t):
    """A bead of time constant tau heated through a fixed conductance by a wall at a + b t up
    to t1, then held at a + b t1: the closed form of C dT/dt = K (T_wall(t) - T)."""
    t = np.asarray(t, dtype=float)
    ramp = a + b * (t - tau) + (T0 - a + b * tau) * np.exp(-t / tau)
    T1 = a + b * (t1 - tau) + (T0 - a + b * tau) * math.exp(-t1 / tau)
    Tw1 = a + b * t1
    return np.where(t <= t1, ramp, Tw1 + (T1 - Tw1) * np.exp(-(t - t1) / tau))


def test_the_reduced_model_follows_a_ramp_as_the_closed_form(tmp_path):
    K = 1e-4
    sc = recipe_scene(tmp_path, "effects.drying=false", "reduced.contacts.model=constant",
                      f"reduced.contacts.wall_conductance={K} W/K",
                      "reduced.contacts.wall_contact_fraction=1",
                      "effects.bead_conduction=false", "process.duration=4 h",
                      "reduced.replicates=1", "beads.count=10")
    out = run_reduced(sc)
    ts = out.ts
    m, X = sc.beads.dry_mass, sc.beads.initial_water_content
    tau = m * (sc.material.dry_heat_capacity + X * sc.material.ice_heat_capacity) / K
    ref = sensible_ramp(sc.beads.initial_temperature, tau, 263.15, 40.0 / 7200, 7200.0,
                        ts["time_s"])
    err = np.abs(ts["T_mean_C"].to_numpy() + 273.15 - ref)
    # the step's mean wall temperature with the exact exponential: second order in the step
    # (26 s against tau = 1470 s: measured 2.1e-4 K)
    assert err.max() < 1e-3
    assert out.summary["energy_closure"] < 1e-12
    # a constant wall at the recipe's highest temperature would be far off
    const = sensible_ramp(sc.beads.initial_temperature, tau, 303.15, 0.0, 7200.0, 3600.0)
    i = int(np.argmin(np.abs(ts["time_s"] - 3600.0)))
    assert abs(ts["T_mean_C"].iloc[i] + 273.15 - const) > 5.0


def test_the_thermal_dem_follows_a_ramp_as_the_closed_form():
    """A bead resting on the wall (the Hertz conductance of its weight), drying off, the wall
    ramped from -40 to +20 degC in 2 h of process time at S = 1e4 and then held."""
    from dem.contact.geometry import cylinder_radius
    from reduced.law import C_DRY, C_ICE
    from tests.coupling.dem_run.test_thermal import (M_DRY, R, X_INI, lam_bead, resting_bead,
                                                     coupling, law)
    from dem.thermal.state import ThermalState

    S = 1e4
    p, sim, F = resting_bead(1e-3)
    lw = law(S, drying=False)
    st = ThermalState.create(1, 233.15, X_INI, limit=0.07, X_des=0.105)
    c = coupling(p, lw, st, drying=False, n_th=50, T_wall=293.15)
    c.wall_schedule = (np.array([0.0, 7200.0 / S]), np.array([233.15, 293.15]))
    c.attach(sim)
    sim.run_for(1.2)
    c.advance_to(sim)
    Rc = cylinder_radius(R, p.drum_radius)
    a = (3.0 * F * Rc / (4.0 * p.Y_eff_real_bead_wall)) ** (1.0 / 3.0)
    lam = 2 * lam_bead(X_INI) * 16.0 / (lam_bead(X_INI) + 16.0)
    K = 2.0 * lam * a
    C = M_DRY * (lw[C_DRY] + X_INI * lw[C_ICE])
    T = sensible_ramp(233.15, C / K, 233.15, 60.0 / (7200.0 / S), 7200.0 / S, sim.time)
    assert 0.3 < (float(T) - 233.15) / 60.0 < 0.9
    # the update interval's mean wall temperature with the exact exponential: measured
    # 2.2e-6 K from the closed form
    assert c.state.T[0] == pytest.approx(float(T), abs=1e-4)
    assert c.energy_closure() < 1e-12
