"""A pressure that changes during a run (reduced/pressure.py, docs/model.md §10): a bead on the
plateau follows T_sub(p(t)) as an independent fine-step solution of the model says, both ways;
the flash onto a lower boundary; the energy ledger with the reference moves; consecutive calls
meet bit for bit."""
import numpy as np
import pytest

from reduced import bead
from reduced.law import T_SUB, make_law
from reduced.pressure import LAW_P, LAW_T_SUB, law_rows, law_steps, set_law, to_pressure
from reduced.sublimation import sublimation_temperature

LAW = dict(X_des=0.105, C_des=0.004, c_dry=1000.0, c_ice=2000.0, c_w=4186.0, dh_sub=2.84e6,
           dh_vap=2.5e6, m_d=1e-5, lam_dry=0.1, lam_ice=2.2, eps_dry=0.6, V_bead=6.5e-8,
           X_ini=0.33)


def packed(pressure, **kw):
    return make_law(T_sub=sublimation_temperature(pressure), **{**LAW, **kw})


def test_law_rows_are_the_equilibrium_of_each_pressure():
    rows = law_rows([10.0, 50.0, 100.0])
    for r in rows:
        assert r[LAW_T_SUB] == pytest.approx(sublimation_temperature(r[LAW_P]), abs=1e-9)


def test_consecutive_calls_meet_bit_for_bit_and_step_0_starts_at_the_first_pressure():
    times, p = np.array([0.0, 100.0, 250.0]), np.array([50.0, 10.0, 30.0])
    whole = law_steps(times, p, 0, 0.7, 400)
    assert whole[0, LAW_P] == 50.0
    for k0 in (1, 37, 399):
        part = law_steps(times, p, k0, 0.7, 400 - k0)
        assert np.array_equal(part, whole[k0:])


def test_a_pressure_drop_flashes_an_icy_bead_onto_the_new_plateau_and_the_ledger_holds():
    law = packed(50.0)
    T = np.array([law[T_SUB], law[T_SUB] - 20.0])  # on the plateau, and far below it
    X = np.array([0.3, 0.3])
    h0 = np.array([bead.stored_heat(law, t, x) for t, x in zip(T, X)])
    shift = np.zeros(2)
    row = law_rows([10.0])[0]
    to_pressure(law, row, T, X, shift)
    assert law[T_SUB] == row[LAW_T_SUB]
    # the sensible heat above the new T_sub went into sublimation, T on the new plateau
    dT = sublimation_temperature(50.0) - sublimation_temperature(10.0)
    assert T[0] == pytest.approx(row[LAW_T_SUB], abs=1e-12)
    dX = (LAW["c_dry"] + 0.3 * LAW["c_ice"]) * dT / LAW["dh_sub"]
    assert 0.3 - X[0] == pytest.approx(dX, rel=0.02)  # the capacity at the start, ~1 % less ice
    # no heat flowed: the new state's stored heat minus the reference move is the old one
    h1 = np.array([bead.stored_heat(law, t, x) for t, x in zip(T, X)])
    assert np.allclose(h1 - shift, h0, rtol=0, atol=1e-9)
    # the bead 20 K below the old plateau is still below the new one (dT ~ 15 K): unchanged
    assert dT < 20.0 and X[1] == 0.3 and T[1] == sublimation_temperature(50.0) - 20.0


def test_a_pressure_rise_leaves_beads_where_they_are():
    law = packed(10.0)
    T = np.array([law[T_SUB]])
    X = np.array([0.2])
    shift = np.zeros(1)
    to_pressure(law, law_rows([50.0])[0], T, X, shift)
    assert T[0] == sublimation_temperature(10.0) and X[0] == 0.2
    assert bead.stage(law, T[0], X[0]) == bead.HEATING  # below the new plateau: heats up to it


def test_an_ice_free_bead_above_its_new_isobar_desorbs_onto_it():
    law = packed(50.0)
    X0 = 0.08
    T = np.array([law[T_SUB] + (LAW["X_des"] - X0) / LAW["C_des"]])  # on the isobar
    X = np.array([X0])
    shift = np.zeros(1)
    h0 = bead.stored_heat(law, T[0], X[0])
    to_pressure(law, law_rows([10.0])[0], T, X, shift)
    assert X[0] < X0  # the isobar moved down with T_sub: water left, none returned
    assert bead.stage(law, T[0], X[0]) == bead.DESORPTION
    assert bead.stored_heat(law, T[0], X[0]) - shift[0] == pytest.approx(h0, abs=1e-6)


def test_an_unchanged_pressure_moves_nothing():
    law = packed(50.0)
    set_law(law, law_rows([50.0])[0])
    T, X, shift = np.array([law[T_SUB] + 3.0]), np.array([0.3]), np.zeros(1)
    to_pressure(law, law_rows([50.0])[0], T, X, shift)
    assert shift[0] == 0.0 and X[0] == 0.3


def plateau_reference(par, K, T_wall, T0, X0, times, pressures, t_end, dt=0.5):
    """An independent fine-step solution of one bead through a fixed conductance K while it
    holds ice, from the model's physics (docs/model.md §1, §10): sensible below T_sub(p(t)), on
    the plateau the heat and the fall of T_sub (dT_sub < 0 frees the sensible heat above it)
    sublimate ice: dh_sub dX = -(K (T_w - T_sub) dt / m_d - c(X) dT_sub). `par`: m_d, c_dry,
    c_ice, dh_sub, X_des. Returns (t, T, X) until the ice is gone or t_end."""
    m, c_dry, c_ice, dh = par["m_d"], par["c_dry"], par["c_ice"], par["dh_sub"]
    grid = np.arange(0.0, t_end + dt, dt)
    # the scalar IAPWS solve on 2001 pressures, interpolated in ln p (T_sub is nearly linear in
    # ln p: within 1e-7 K of the solve at every pressure)
    p_nodes = np.geomspace(min(pressures), max(pressures), 2001)
    T_nodes = np.array([sublimation_temperature(q) for q in p_nodes])
    T_sub = np.interp(np.log(np.interp(grid, times, pressures)), np.log(p_nodes), T_nodes)
    T, X = T0, X0
    out = [(0.0, T, X)]
    for k in range(1, grid.size):
        c = c_dry + X * c_ice
        # the heat of the step at its mid temperature (second order)
        T_mid = T + 0.5 * K * (T_wall - T) * dt / (m * c) if T < T_sub[k] else T_sub[k]
        q = K * (T_wall - T_mid) * dt / m
        if T + q / c <= T_sub[k]:
            T = T + q / c
        else:
            q -= c * (T_sub[k] - T)  # more than the step's heat when T_sub fell: the flash
            T = T_sub[k]
            X -= q / dh
        out.append((grid[k], T, X))
        if X <= par["X_des"]:
            break
    return np.array(out).T


@pytest.mark.parametrize("pressures", [(50.0, 10.0, 30.0), (10.0, 50.0, 50.0)],
                         ids=["falls-then-rises", "rises"])
def test_the_constant_model_follows_the_fine_step_solution(tmp_path, pressures):
    """The reduced model (constant model, one bead's conductance K) over a recipe whose pressure
    falls and rises: the water content against the independent fine-step solution."""
    from coupling.estimate.reduced_run import run_reduced
    from tests.coupling.scene.test_recipe import recipe_scene

    K = 2e-4
    nodes = [("0 h", "20 degC", f"{pressures[0]} Pa"), ("1 h", "20 degC", f"{pressures[1]} Pa"),
             ("3 h", "20 degC", f"{pressures[2]} Pa")]
    sc = recipe_scene(tmp_path, 'process.sublimation_temperature="auto"',
                      "reduced.contacts.model=constant",
                      f"reduced.contacts.wall_conductance={K} W/K",
                      "reduced.contacts.wall_contact_fraction=1", "effects.bead_conduction=false",
                      "process.duration=30 h", "reduced.replicates=1", "beads.count=10",
                      nodes=nodes)
    out = run_reduced(sc)
    assert out.summary["energy_closure"] < 1e-12
    m = sc.material
    par = dict(m_d=sc.beads.dry_mass, c_dry=m.dry_heat_capacity, c_ice=m.ice_heat_capacity,
               dh_sub=m.sublimation_enthalpy, X_des=m.desorption_threshold)
    X0 = sc.beads.initial_water_content
    args = (par, K, sc.drum.wall_temperature, sc.beads.initial_temperature, X0)
    t_ref, T_ref, X_ref = plateau_reference(*args, np.array([0.0, 3600.0, 10800.0]),
                                            np.array(pressures, float), 12 * 3600.0)
    primary_ref = t_ref[-1]
    ts = out.ts
    t = ts["time_s"].to_numpy()
    icy = (t > 0.0) & (t < 0.98 * primary_ref)  # (row 0 holds the initial flash)
    err = np.abs(ts["X_mean"].to_numpy()[icy] - np.interp(t[icy], t_ref, X_ref))
    # the step's mean pressure against point values, the flash once a ~10 s step: measured
    # 3.3e-5 and 8.9e-5; the ice-out 2.2e-4 and -3.4e-4 from the reference's
    assert err.max() < 5e-4
    assert out.summary["primary_drying_end_s"] == pytest.approx(primary_ref, rel=2e-3)
    # the pressure matters: at the first pressure throughout the ice is gone elsewhere
    const = plateau_reference(*args, np.array([0.0]), np.array([pressures[0]]), 12 * 3600.0)
    assert abs(const[0][-1] - primary_ref) > 0.03 * primary_ref
    # water never returns
    assert np.all(np.diff(ts["X_max"].to_numpy()) <= 1e-15)
