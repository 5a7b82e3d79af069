"""The thermal DEM (docs/model.md §1-2, §6): contact conduction against closed forms, the energy
ledger of a tumbling bed, effect switches, mass feedback and bit-for-bit continuation."""
import math
import pickle
from pathlib import Path

import numpy as np
import pytest

from dem.drum import concave_equivalent_radius
from dem.effects import Effects
from dem.fill import place
from dem.params import MechParams
from dem.simulate import Simulation
from dem.thermal.conduction import make_thermal_update, thermal_params
from dem.thermal.run import ThermalCoupling
from dem.thermal.state import ThermalState
from reduced.law import C_DRY, C_ICE, make_law
from tests.common import continued_thermal_run, small_scene

R = 2.5e-3
M_DRY = 63.5e-6
X_INI = 0.33
T_SUB = 246.45


def law(S=1.0, drying=True):
    return make_law(T_sub=T_SUB, X_des=0.105, C_des=0.001, c_dry=1674.0, c_ice=1950.0,
                    c_w=4180.0, dh_sub=2.83e6, dh_vap=2.45e6, m_d=M_DRY, lam_dry=0.24,
                    lam_ice=2.4, eps_dry=0.34, V_bead=math.pi / 6 * (2 * R) ** 3, X_ini=X_INI,
                    drying=drying, S=S)


def params(**kw):
    base = dict(bead_radius=R, dry_mass=M_DRY, water_content=X_INI, youngs_modulus=25e9,
                stiffness_scaling=1e-3, drum_speed=0.0)
    base.update(kw)
    return MechParams(**base)


def coupling(p, lw, state, *, wall=True, pairs=True, drying=True, n_th=50, T_wall=293.15):
    tp = thermal_params(T_wall=T_wall, lam_wall=16.0, Y_real_bead_bead=p.Y_eff_real_bead_bead,
                        Y_real_bead_wall=p.Y_eff_real_bead_wall, R_drum=p.drum_radius, limit=0.07)
    return ThermalCoupling(lw, tp, wall=wall, pairs=pairs, drying=drying, heated_caps=False,
                           state=state, interval_steps=n_th)


def lam_bead(X):
    phi = min(0.34, X * M_DRY / (917.0 * math.pi / 6 * (2 * R) ** 3))
    return 0.66 * 0.24 + phi * 2.4


def two_pressed_beads(delta=2e-6):
    """Two beads overlapping by delta at rest without gravity: the set-up evaluates their Hertz
    force; the mechanics are not advanced, so the contact is held at this overlap."""
    p = params()
    sim = Simulation(p, Effects(gravity=False),
                     place(p, [[-R + delta / 2, 0.0, 0.0], [R - delta / 2, 0.0, 0.0]]))
    return p, sim


def hold(c, sim, n_updates, dt):
    """Run the thermal update n times over a contact state that is held (no mechanics)."""
    for k in range(n_updates):
        c.update(sim, k * dt, dt)


# ------------------------------------------------------------------ two beads in contact
def test_two_pressed_beads_relax_exponentially_to_their_mean_with_the_hertz_conductance():
    delta = 2e-6
    p, sim = two_pressed_beads(delta)
    F = 4.0 / 3.0 * p.Y_eff_bead_bead * math.sqrt(R / 2) * delta ** 1.5  # the softened force
    assert sim.contacts.pair_F_n[0] == pytest.approx(F, rel=1e-12)
    S = 1e4
    lw = law(S)
    st = ThermalState.create(2, 233.15, X_INI, limit=0.07, X_des=0.105)
    st.T[1] = st.T0[1] = 243.15  # both below T_sub: sensible (stage 1), equal capacities
    c = coupling(p, lw, st, wall=False)
    a = (3.0 * F * (R / 2) / (4.0 * p.Y_eff_real_bead_bead)) ** (1.0 / 3.0)  # real modulus
    K = 2.0 * lam_bead(X_INI) * a
    C = M_DRY * (lw[C_DRY] + X_INI * lw[C_ICE])
    dt, n = 1e-3, 400
    hold(c, sim, n, dt)
    t = n * dt
    gap = 10.0 * math.exp(-2.0 * K * t / C)
    assert 0.05 < gap / 10.0 < 0.95  # the test sees the relaxation, not its end
    assert st.T[1] - st.T[0] == pytest.approx(gap, rel=1e-9)
    assert st.T.mean() == pytest.approx(238.15, rel=1e-14)  # energy: equal capacities
    assert c.energy_closure() < 1e-12
    assert np.all(st.wall_heat == 0.0)


def test_bead_conduction_off_two_touching_beads_do_not_exchange_heat():
    p, sim = two_pressed_beads()
    assert sim.contacts.pair_F_n[0] > 0.0
    st = ThermalState.create(2, 233.15, X_INI, limit=0.07, X_des=0.105)
    st.T[1] = st.T0[1] = 243.15
    c = coupling(p, law(1e4), st, wall=True, pairs=False)
    hold(c, sim, 200, 1e-3)  # floating, no wall contact either
    assert st.T.tolist() == [233.15, 243.15]


# ------------------------------------------------------------------ a bead on the heated wall
def resting_bead(stiffness_scaling, X=X_INI):
    """One bead at rest at the bottom of the cylinder, placed at its static Hertz overlap."""
    p = params(stiffness_scaling=stiffness_scaling, water_content=X)
    Rc = concave_equivalent_radius(R, p.drum_radius)
    F = p.bead_mass * p.gravity
    delta = (3.0 * F / (4.0 * p.Y_eff_bead_wall * math.sqrt(Rc))) ** (2.0 / 3.0)
    y = -(p.drum_radius - R + delta)
    sim = Simulation(p, Effects(gravity=True, rolling_friction=True), place(p, [[0.0, y, 0.0]]))
    return p, sim, F


def wall_heating(stiffness_scaling, S, t_end, drying=False, n_th=50):
    p, sim, F = resting_bead(stiffness_scaling)
    lw = law(S, drying=drying)
    st = ThermalState.create(1, 233.15, X_INI, limit=0.07, X_des=0.105)
    c = coupling(p, lw, st, drying=drying, n_th=n_th)
    c.attach(sim)
    sim.run_for(t_end)
    c.advance_to(sim)
    return p, sim, F, c


def test_bead_resting_on_the_wall_heats_as_the_closed_form_with_k_of_its_weight():
    S = 1e4
    p, sim, F, c = wall_heating(1e-3, S, 0.6)
    assert abs(sim.x[0, 1] + p.drum_radius) < R + 1e-5  # still at the bottom
    assert sim.contacts.wall_F_n[0, 0] == pytest.approx(F, rel=1e-6)  # static: F = m g
    Rc = concave_equivalent_radius(R, p.drum_radius)
    a = (3.0 * F * Rc / (4.0 * p.Y_eff_real_bead_wall)) ** (1.0 / 3.0)
    lam = 2 * lam_bead(X_INI) * 16.0 / (lam_bead(X_INI) + 16.0)
    K = 2.0 * lam * a
    lw = c.law
    C = M_DRY * (lw[C_DRY] + X_INI * lw[C_ICE])
    t = sim.time
    T = 293.15 + (233.15 - 293.15) * math.exp(-K * t / C)
    assert 0.2 < (T - 233.15) / 60.0 < 0.8
    assert c.state.T[0] == pytest.approx(T, abs=1e-6 * 60.0)
    assert c.state.X[0] == X_INI  # drying off
    assert c.energy_closure() < 1e-12
    # the ledger counts the heat the wall delivered
    assert c.state.wall_heat[0] == pytest.approx(C * (c.state.T[0] - 233.15), rel=1e-10)


def test_softening_the_modulus_1000x_leaves_the_wall_conductance_unchanged():
    """Same weight, overlap ~100x larger in the softened run, same real-modulus conductance:
    the heat of a short interval agrees to rounding."""
    heats = []
    overlaps = []
    for scaling in (1e-3, 1.0):
        p, sim, F, c = wall_heating(scaling, S=1.0, t_end=0.005, n_th=1)
        heats.append(c.state.wall_heat[0] / sim.time)
        overlaps.append(sim.contacts.wall_delta[0, 0])
    assert overlaps[0] / overlaps[1] > 50.0  # the mechanics did soften
    assert heats[0] == pytest.approx(heats[1], rel=1e-5)
    # ...whereas the softened modulus in the radius would have raised it (Y/Y_soft)^(1/3) ~ 9.6x
    assert heats[0] > 0.0


def test_mass_feedback_lighter_bead_lower_conductance_by_the_size_factor():
    """A bead that dried to X presses with m_d (1 + X) g: a, and so K, scale as
    ((1 + X)/(1 + X_ini))^(1/3) (the reduced model's bead.size_factor)."""
    from reduced.bead import size_factor

    K = []
    X = 0.1
    for x in (X_INI, X):
        p, sim, F = resting_bead(1e-3, X=x)
        lw = law(1.0, drying=True)
        st = ThermalState.create(1, 233.15, x, limit=0.07, X_des=0.105)
        c = coupling(p, lw, st, drying=True, n_th=1)
        c.attach(sim)
        assert sim.beads.mass[0] == pytest.approx(M_DRY * (1.0 + x), rel=1e-15)
        sim.advance(5)
        c.advance_to(sim)
        K.append(c.state.wall_heat[0] / (sim.time * (293.15 - 233.15)))
        # conductivity differs too (ice volume): compare the contact radius part alone
        K[-1] /= 2 * lam_bead(x) * 16.0 / (lam_bead(x) + 16.0)
    assert K[1] / K[0] == pytest.approx(size_factor(law(), X), rel=1e-4)


# ------------------------------------------------------------------ a tumbling bed
def thermal_bed(settled_bed, *extra, sim_s=0.4, state=None, resume=None):
    from coupling.dem_run.thermal import setup_thermal
    from dem.observers import run_observed

    scene0, p, eff, st0 = settled_bed
    scene = small_scene(*extra)
    sim = Simulation.from_state(p, eff, st0 if state is None else state)
    run = setup_thermal(scene, sim, p, sim_s)
    if resume is not None:
        run.sampler.set_state(pickle.loads(resume))
    end = int(round(sim_s / sim.dt))
    run_observed(sim, end, [run.sampler])
    run.sampler.finish(sim)
    return scene, sim, run


def test_tumbling_bed_closes_its_energy_ledger_and_keeps_the_invariants(settled_bed):
    from coupling.dem_run.thermal import bead_table, summary, timeseries

    scene, sim, run = thermal_bed(settled_bed)
    st = run.coupling.state
    ts = timeseries(run)
    # it heated, sublimated (stage switches happened) and moved heat between beads
    assert st.T.max() > T_SUB - 1e-9 and st.X.min() < X_INI
    assert ts["frac_sublimating"].max() > 0.0 and ts["frac_heating"].iloc[0] == 1.0
    assert st.T.std() > 0.0
    assert run.coupling.energy_closure() < 1e-6
    assert np.all(st.X <= X_INI) and np.all(np.diff(ts["X_mean"]) <= 1e-15)
    assert np.all(st.T >= 233.15 - 1e-9) and np.all(st.T <= 293.15 + 1e-9)
    # no bead above T_sub while it still has ice
    ice = st.X > 0.105
    assert np.all(st.T[ice] <= T_SUB + 1e-9)
    # and so the product-temperature record of the heat-limited law never passes T_sub
    assert np.nanmax(st.icy_peak) <= T_SUB + 1e-9
    # process units: rows every duration / 1000 = 120 s of process time, heat scaled back by S
    assert ts["time_s"].iloc[0] == 0.0
    # (output times fall on whole mechanical steps: within dt S of the grid)
    assert ts["time_s"].iloc[-1] == pytest.approx(sim.time * 3e5, rel=1e-12)
    assert np.allclose(np.diff(ts["time_s"]), 120.0, rtol=0, atol=sim.dt * 3e5)
    assert ts["wall_heat_J"].iloc[-1] == pytest.approx(st.wall_heat.sum() * 3e5, rel=1e-12)
    # the heat flow is in W and not scaled: the stored heat per process second
    t = ts["time_s"].to_numpy()
    delivered = np.sum(ts["wall_heat_flow_W"].to_numpy()[1:] * np.diff(t))
    assert delivered == pytest.approx(ts["wall_heat_J"].iloc[-1], rel=1e-9)
    assert 1e-4 < ts["wall_heat_flow_W"].iloc[-1] < 1.0  # 40 beads, ~1e-5 W/K each, ~60 K
    beads = bead_table(run, sim)
    assert list(beads.columns[:8]) == ["bead", "T_C", "X", "stage", "drying_time_s",
                                       "primary_time_s", "x_m", "y_m"]
    s = summary(run, scene, sim)
    assert s["thermal_time_scaling"] == 3e5 and s["energy_closure"] < 1e-6
    # the scene's run takes the REAL moduli for the contact radii (the mechanics the softened)
    from dem.thermal.conduction import TP_Y_BB, TP_Y_BW
    p = settled_bed[1]
    assert p.stiffness_scaling == 1e-3
    assert run.coupling.tp[TP_Y_BW] == p.Y_eff_real_bead_wall != p.Y_eff_bead_wall
    assert run.coupling.tp[TP_Y_BB] == p.Y_eff_real_bead_bead != p.Y_eff_bead_bead
    # masses follow the water content (mass feedback)
    assert np.array_equal(sim.beads.mass, M_DRY * (1.0 + st.X))


def test_drying_off_heats_without_losing_water(settled_bed):
    scene, sim, run = thermal_bed(settled_bed, "effects.drying=false", sim_s=0.2)
    st = run.coupling.state
    assert np.all(st.X == X_INI)
    assert st.T.mean() > 233.15 + 1.0
    assert st.T.max() > T_SUB  # no plateau at T_sub with drying off
    assert np.all(np.isnan(st.drying_time))
    assert run.coupling.energy_closure() < 1e-6


def test_checkpoint_of_the_thermal_state_continues_bit_for_bit(settled_bed):
    """Run 0.2 s; or run 0.1 s, pickle the simulation's and the sampler's states, rebuild both
    and run on: the same temperatures, water contents, positions and rows."""
    _, full_sim, full = thermal_bed(settled_bed, sim_s=0.2)
    sim2, run2 = continued_thermal_run(small_scene(), settled_bed, 0.2, 0.1)
    a, b = full.coupling.state, run2.coupling.state
    for k in ("T", "X", "wall_heat", "drying_time", "primary_time"):
        np.testing.assert_array_equal(getattr(a, k), getattr(b, k), err_msg=k)
    np.testing.assert_array_equal(full_sim.x, sim2.x)
    assert full.sampler.rows == run2.sampler.rows


def test_a_scene_without_thermal_effects_compiles_and_calls_no_thermal_kernel(settled_bed):
    from coupling.dem_run.thermal import setup_thermal

    scene0, p, eff, st0 = settled_bed
    scene = small_scene("effects.wall_conduction=false", "effects.bead_conduction=false",
                        "effects.drying=false")
    before = make_thermal_update.cache_info()
    sim = Simulation.from_state(p, eff, st0)
    assert setup_thermal(scene, sim, p, 0.1) is None
    assert sim._callbacks == []
    assert make_thermal_update.cache_info() == before


@pytest.mark.parametrize("heated", [False, True])
def test_end_cap_conducts_only_when_heated_with_a_flat_contact_radius(heated):
    """A bead held against the lower end cap (no gravity, set-up force): adiabatic caps pass
    no heat; heated caps pass K = 2 lam a(F, R* = R) at the wall temperature."""
    p = params()
    delta = 1e-6
    z = -0.5 * p.drum_length + R - delta
    sim = Simulation(p, Effects(gravity=False), place(p, [[0.0, 0.0, z]]))
    F = sim.contacts.wall_F_n[0, 1]
    assert F == pytest.approx(4.0 / 3.0 * p.Y_eff_bead_wall * math.sqrt(R) * delta ** 1.5,
                              rel=1e-12)
    assert sim.contacts.wall_F_n[0, 0] == 0.0  # not on the cylinder
    lw = law(1.0, drying=False)
    st = ThermalState.create(1, 233.15, X_INI, limit=0.07, X_des=0.105)
    tp = thermal_params(T_wall=293.15, lam_wall=16.0, Y_real_bead_bead=p.Y_eff_real_bead_bead,
                        Y_real_bead_wall=p.Y_eff_real_bead_wall, R_drum=p.drum_radius,
                        limit=0.07)
    c = ThermalCoupling(lw, tp, wall=True, pairs=True, drying=False, heated_caps=heated,
                        state=st, interval_steps=1)
    dt = 10.0
    hold(c, sim, 1, dt)
    if not heated:
        assert st.T[0] == 233.15 and st.wall_heat[0] == 0.0
        return
    a = (3.0 * F * R / (4.0 * p.Y_eff_real_bead_wall)) ** (1.0 / 3.0)
    lam = 2 * lam_bead(X_INI) * 16.0 / (lam_bead(X_INI) + 16.0)
    C = M_DRY * (lw[C_DRY] + X_INI * lw[C_ICE])
    T = 293.15 - 60.0 * math.exp(-2.0 * lam * a * dt / C)
    assert st.T[0] == pytest.approx(T, rel=1e-12) and st.T[0] > 233.15 + 1e-3


# ------------------------------------------------------------------ polydisperse beds
def law_of_mass(m_d, S=1.0, drying=True):
    """`law` of a bead of dry mass m_d at the same dry density (volume in proportion)."""
    V = math.pi / 6 * (2 * R) ** 3 * m_d / M_DRY
    return make_law(T_sub=T_SUB, X_des=0.105, C_des=0.001, c_dry=1674.0, c_ice=1950.0,
                    c_w=4180.0, dh_sub=2.83e6, dh_vap=2.45e6, m_d=m_d, lam_dry=0.24,
                    lam_ice=2.4, eps_dry=0.34, V_bead=V, X_ini=X_INI, drying=drying, S=S)


@pytest.mark.parametrize("drying", [False, True])
def test_a_bead_of_its_own_dry_mass_heats_on_the_wall_as_a_law_bead_of_that_mass(drying):
    """The polydisperse kernel's wall exchange (K / s_i, heat x s_i) is the one-size kernel's
    with a law of the bead's own dry mass s m_d, through heating, the plateau and beyond, to
    rounding: the scaling is exact, not an approximation."""
    s = 0.216  # a 3 mm bead against the 5 mm law bead
    out = []
    for lw, scale in ((law(1e4, drying), np.array([s])), (law_of_mass(s * M_DRY, 1e4, drying), None)):
        p, sim, F = resting_bead(1e-3)
        st = ThermalState.create(1, 233.15, X_INI, limit=0.07, X_des=0.105)
        tp = thermal_params(T_wall=293.15, lam_wall=16.0, Y_real_bead_bead=p.Y_eff_real_bead_bead,
                            Y_real_bead_wall=p.Y_eff_real_bead_wall, R_drum=p.drum_radius,
                            limit=0.07)
        c = ThermalCoupling(lw, tp, wall=True, pairs=True, drying=drying, heated_caps=False,
                            state=st, interval_steps=1, dry_scale=scale)
        hold(c, sim, 400, 0.05)
        out.append((c.state.T[0], c.state.X[0], c.state.wall_heat[0], c.energy_closure()))
    (T1, X1, q1, e1), (T2, X2, q2, _) = out
    assert T1 == pytest.approx(T2, rel=1e-12) and X1 == pytest.approx(X2, rel=1e-12, abs=1e-15)
    assert q1 == pytest.approx(q2, rel=1e-11)
    assert e1 < 1e-12
    if drying:
        assert X1 < 0.105  # it went through the plateau


def test_two_unequal_pressed_beads_relax_to_their_capacity_weighted_mean():
    """A 3 mm and a 5 mm bead pressed together (R* = R1 R2/(R1 + R2)), sensible: the gap decays
    as exp(-K (1/C1 + 1/C2) t) towards (C1 T1 + C2 T2)/(C1 + C2), capacities of their own
    dry masses, and the heat one gains the other loses."""
    R1, R2, delta = 1.5e-3, 2.5e-3, 2e-6
    p = params(size_range=(R1, R2))
    s = np.array([(R1 / R) ** 3, 1.0])
    x = [[-R1 + delta / 2, 0.0, 0.0], [R2 - delta / 2, 0.0, 0.0]]
    sim = Simulation(p, Effects(gravity=False),
                     place(p, x, radius=[R1, R2], mass=M_DRY * s * (1 + X_INI)))
    F = float(sim.contacts.pair_F_n[0])
    R_eff = R1 * R2 / (R1 + R2)
    assert F == pytest.approx(4 / 3 * p.Y_eff_bead_bead * math.sqrt(R_eff) * delta ** 1.5, rel=1e-12)
    S = 1e4
    lw = law(S)
    st = ThermalState.create(2, 233.15, X_INI, limit=0.07, X_des=0.105)
    st.T[1] = st.T0[1] = 243.15
    tp = thermal_params(T_wall=293.15, lam_wall=16.0, Y_real_bead_bead=p.Y_eff_real_bead_bead,
                        Y_real_bead_wall=p.Y_eff_real_bead_wall, R_drum=p.drum_radius, limit=0.07)
    c = ThermalCoupling(lw, tp, wall=False, pairs=True, drying=True, heated_caps=False,
                        state=st, interval_steps=1, dry_scale=s)
    a = (3.0 * F * R_eff / (4.0 * p.Y_eff_real_bead_bead)) ** (1.0 / 3.0)
    K = 2.0 * lam_bead(X_INI) * a
    C = M_DRY * s * (lw[C_DRY] + X_INI * lw[C_ICE])
    t = 0.7 / (K * (1 / C[0] + 1 / C[1]))  # about half the gap left
    hold(c, sim, 100, t / 100)
    gap = 10.0 * math.exp(-K * (1 / C[0] + 1 / C[1]) * t)
    assert 0.2 < gap / 10.0 < 0.8
    assert c.state.T[1] - c.state.T[0] == pytest.approx(gap, rel=1e-9)
    mean = (C[0] * 233.15 + C[1] * 243.15) / (C[0] + C[1])
    assert C @ c.state.T / C.sum() == pytest.approx(mean, rel=1e-13)
    assert c.energy_closure() < 1e-12


def test_a_tumbling_bidisperse_bed_closes_its_ledger_with_each_beads_mass():
    """40 beads of 3 and 5 mm in the small drum with radiation (cells of each bead's cross
    section): the ledger closes, each bead's mechanical mass is m_d,i (1 + X_i), and the
    beads table carries diameter_m."""
    from coupling.dem_run.thermal import simulate
    from coupling.scene.load import load
    from tests.common import SMALL_BED

    scene = load(Path(__file__).resolve().parents[3] / "scenes" / "bidisperse.toml",
                 [*SMALL_BED, "dem.thermal_time_scaling=3e5", "process.duration=60000 s",
                  "effects.radiation=true"])
    out = simulate(scene, duration=60000.0, stop_when_dry=False)
    c = out.run.coupling
    assert out.summary["energy_closure"] < 1e-10
    m = scene.beads.dry_masses() * (1.0 + c.state.X)
    assert np.allclose(c.sim.beads.mass, m, rtol=1e-14)
    b = out.beads
    assert sorted(set(b["diameter_m"])) == [0.003, 0.005]
    assert (c.state.wall_heat > 0).sum() > 5
    small = b["diameter_m"] == 0.003  # lighter beads with the same exchange dry sooner
    assert b["X"][small].mean() < b["X"][~small].mean()
