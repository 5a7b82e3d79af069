"""Heat paths beyond the paper in the thermal DEM (docs/model.md §5; dem.thermal.paths): the gas gap
against reduced.gas_gap computed independently, radiation against sigma eps A (T_w^4 - T^4)
with the stated view factors, the energy ledger, and switched-off effects leaving every result
bit for bit as a scene without them."""
import math

import numpy as np
import pytest

from dem.drum import concave_equivalent_radius
from dem.effects import Effects
from dem.fill import place
from dem.params import MechParams
from dem.simulate import Simulation
from dem.thermal.conduction import make_thermal_update, thermal_params
from reduced.gas_gap_table import mean_free_path
from dem.thermal.paths import (PATH_COLLISION, PATH_CONTACT, PATH_GAS, PATH_RAD_FREE,
                               PATH_RAD_WALL)
from dem.thermal.paths_setup import build_paths
from reduced.gas_gap import GasInputs
from reduced.radiation import RadiationInputs
from dem.thermal.run import ThermalCoupling
from dem.thermal.state import ThermalState
from reduced import gas_gap, radiation
from reduced.law import C_DRY, C_ICE, make_law
from tests.common import continued_thermal_run, small_scene

R = 2.5e-3
M_DRY = 63.5e-6
X_INI = 0.33
T_SUB = 246.45
T_WALL = 293.15
# [process.gas] defaults of the scene (scenes/README.md) at the paper's 50 Pa
GAS = GasInputs(conductivity=0.016, heat_capacity=1860.0, molar_mass=0.018015, pressure=50.0,
                accommodation=0.7, roughness=0.0, cutoff=0.5e-3, coverage=0.8)
EPS_W, EPS_B, PHI_A = 0.85, 0.9, 0.8


def law(drying=True):
    return make_law(T_sub=T_SUB, X_des=0.105, C_des=0.001, c_dry=1674.0, c_ice=1950.0,
                    c_w=4180.0, dh_sub=2.83e6, dh_vap=2.45e6, m_d=M_DRY, lam_dry=0.24,
                    lam_ice=2.4, eps_dry=0.34, V_bead=math.pi / 6 * (2 * R) ** 3, X_ini=X_INI,
                    drying=drying, S=1.0)


def params(**kw):
    base = dict(bead_radius=R, dry_mass=M_DRY, water_content=X_INI, youngs_modulus=25e9,
                stiffness_scaling=1e-3, drum_speed=0.0)
    base.update(kw)
    return MechParams(**base)


def mean_free_path_at(T):
    return gas_gap.modified_mean_free_path(GAS.conductivity, GAS.heat_capacity, GAS.molar_mass,
                                           GAS.pressure, T, GAS.accommodation)


def free_surface_areas(p):
    return radiation.free_surface_areas(p.drum_radius, p.drum_length, 0.8)


def coupled(p, sim, T0, *, caps=False, gas=True, rad=False, coll=False):
    """Thermal coupling of `sim` with the paper's effects (Hertz wall and pair contacts,
    drying) and the chosen paths, beads starting at T0, X_INI. (The variants are those of the
    tumbling-bed tests, plus heated caps: few compilations on an empty cache.)"""
    A_s, A_o = free_surface_areas(p)
    paths, info = build_paths(
        bead_radius=R, drum_radius=p.drum_radius, drum_length=p.drum_length,
        T_low=T0, T_high=T_WALL, gas=GAS if gas else None,
        radiation=RadiationInputs(EPS_W, EPS_B, PHI_A, A_s, A_o) if rad else None,
        collisional=(p.Y_eff_bead_bead, p.Y_eff_bead_wall) if coll else None)
    tp = thermal_params(T_wall=T_WALL, lam_wall=16.0, Y_real_bead_bead=p.Y_eff_real_bead_bead,
                        Y_real_bead_wall=p.Y_eff_real_bead_wall, R_drum=p.drum_radius,
                        limit=0.07)
    st = ThermalState.create(sim.n, T0, X_INI, limit=0.07, X_des=0.105)
    c = ThermalCoupling(law(), tp, wall=True, pairs=True, drying=True, heated_caps=caps,
                        state=st, interval_steps=50, paths=paths)
    return c, info


def hold(c, sim, n_updates, dt):
    """Thermal updates over contacts and positions that are held (no mechanics)."""
    for m in range(n_updates):
        c.update(sim, m * dt, dt)


def resting_on_cylinder(p):
    """One bead at rest at the bottom of the cylinder at its static Hertz overlap."""
    Rc = concave_equivalent_radius(R, p.drum_radius)
    F = p.bead_mass * p.gravity
    delta = (3.0 * F / (4.0 * p.Y_eff_bead_wall * math.sqrt(Rc))) ** (2.0 / 3.0)
    return Simulation(p, Effects(), place(p, [[0.0, -(p.drum_radius - R + delta), 0.0]])), F


# ------------------------------------------------------------------ gas gap: one bead on the wall
def test_mean_free_path_of_the_kernel_is_reduced_gas_gaps_at_every_temperature():
    l_ref = mean_free_path_at(T_WALL)
    for T in (233.15, 250.0, 270.0, 293.15):
        assert mean_free_path(l_ref, T_WALL, T) == pytest.approx(mean_free_path_at(T), rel=1e-14)


def test_gas_gap_of_a_bead_at_rest_on_the_cylinder_is_the_lens_integral_of_reduced_gas_gap():
    """A sublimating bead (held at T_sub) on the wall takes K (T_w - T_sub) dt per interval;
    its gas-gap part (the path split, beside the Hertz contact) from the DEM against
    `reduced.gas_gap.lens_conductance` at the gap's mean temperature (concave wall, h = 0),
    within the table's own measured interpolation error."""
    p = params()
    sim, _ = resting_on_cylinder(p)
    c, info = coupled(p, sim, T_SUB)
    assert info.table.error < 1e-6
    dt = 1e-3
    hold(c, sim, 3, dt)
    st = c.state
    assert st.T[0] == T_SUB and st.X[0] < X_INI  # on the plateau: the flow is K (T_w - T_sub)
    K = st.path_heat[PATH_GAS] / (3 * dt * (T_WALL - T_SUB))
    l_m = mean_free_path_at(0.5 * (T_WALL + T_SUB))
    K_ref = gas_gap.lens_conductance(GAS.conductivity, l_m, R, -1.0 / p.drum_radius, 0.0, 0.0)
    assert abs(K / K_ref - 1.0) <= info.table.error
    assert 3e-4 < K_ref < 4.5e-4  # ~30x the Hertz contact (docs/model.md §5)
    assert st.path_heat[PATH_GAS] + st.path_heat[PATH_CONTACT] == pytest.approx(
        st.wall_heat.sum(), rel=1e-14)
    assert c.energy_closure() < 1e-9


def test_gas_gap_and_hertz_contact_of_a_bead_on_the_wall_add():
    p = params()
    sim, F = resting_on_cylinder(p)
    c, info = coupled(p, sim, T_SUB)
    dt = 1e-3
    hold(c, sim, 2, dt)
    st = c.state
    K = st.wall_heat[0] / (2 * dt * (T_WALL - T_SUB))
    lam = 0.66 * 0.24 + 0.34 * 2.4
    lam_iw = 2 * lam * 16.0 / (lam + 16.0)
    Rc = concave_equivalent_radius(R, p.drum_radius)
    K_hertz = 2 * lam_iw * (0.75 * F * Rc / p.Y_eff_real_bead_wall) ** (1.0 / 3.0)
    K_gas = gas_gap.lens_conductance(GAS.conductivity, mean_free_path_at(0.5 * (T_WALL + T_SUB)),
                                     R, -1.0 / p.drum_radius)
    assert K == pytest.approx(K_hertz + K_gas, rel=2 * info.table.error + 1e-12)
    assert st.path_heat[PATH_CONTACT] / st.path_heat[PATH_GAS] == pytest.approx(
        K_hertz / K_gas, rel=2 * info.table.error + 1e-12)


def test_bead_on_a_heated_end_cap_takes_schlunders_closed_form_alpha_wp_pi_r2():
    """Flat wall, h = 0: the lens over the projected disc is alpha_WP* pi R^2 exactly
    (`reduced.gas_gap.schlunder_coefficient`, a closed form, not the quadrature)."""
    p = params()
    z = -0.5 * p.drum_length + R - 1e-6
    sim = Simulation(p, Effects(gravity=False), place(p, [[0.0, 0.0, z]]))
    c, info = coupled(p, sim, T_SUB, caps=True, rad=True, coll=True)  # the tumbling bed's
    hold(c, sim, 2, 1e-3)
    K = c.state.path_heat[PATH_GAS] / (2e-3 * (T_WALL - T_SUB))  # beside its Hertz contact
    alpha = gas_gap.schlunder_coefficient(GAS.conductivity, 2 * R,
                                          mean_free_path_at(0.5 * (T_WALL + T_SUB)))
    assert abs(K / (alpha * math.pi * R * R) - 1.0) <= info.table.error + 1e-12
    # adiabatic caps: no gas path to the cap (and the bead is far from the cylinder)
    c2, _ = coupled(p, sim, T_SUB, caps=False)
    hold(c2, sim, 2, 1e-3)
    assert c2.state.wall_heat[0] == 0.0 and c2.state.T[0] == T_SUB


# ------------------------------------------------------------------ gas gap: two beads apart
@pytest.mark.parametrize("gap", [0.0, 0.2e-3, 0.45e-3, 0.6e-3])
def test_two_beads_a_gap_apart_relax_with_the_sphere_sphere_lens_up_to_the_cutoff(gap):
    """Two floating beads (no gravity, mid-drum) with surfaces `gap` apart, the mechanics'
    Verlet list built with a tiny skin (so it does not hold the pair): equal capacities keep the
    mean temperature and so l(T_m) and K, and the difference decays as exp(-2 K t / C)."""
    p = params(neighbor_skin=1e-6)
    d = R + 0.5 * gap
    sim = Simulation(p, Effects(gravity=False), place(p, [[-d, 0.0, 0.0], [d, 0.0, 0.0]]))
    if gap > 0.0:
        assert sim.contacts.pair_i.size == 0  # not in the mechanics' list
    c, info = coupled(p, sim, 233.15)  # both stay below T_sub: sensible, equal capacities
    st = c.state
    st.T[1] = st.T0[1] = 243.15
    dt, n = 5.0, 40  # 2 K t / C ~ 0.5: the relaxation is seen, not its end
    hold(c, sim, n, dt)
    C = M_DRY * (c.law[C_DRY] + X_INI * c.law[C_ICE])
    if gap > GAS.cutoff:
        assert st.T.tolist() == [233.15, 243.15]
        return
    K = gas_gap.lens_conductance(GAS.conductivity, mean_free_path_at(238.15), R, 1.0 / R, gap)
    K_dem = -C / (2 * n * dt) * math.log((st.T[1] - st.T[0]) / 10.0)
    assert 0.05 < (st.T[1] - st.T[0]) / 10.0 < 0.95
    assert abs(K_dem / K - 1.0) <= info.table.error + 1e-9
    assert st.T.mean() == pytest.approx(238.15, rel=1e-14)
    assert np.all(st.wall_heat == 0.0) and c.energy_closure() < 1e-12


# ------------------------------------------------------------------ radiation
def test_radiation_to_a_bead_on_the_wall_at_fixed_temperatures_is_sigma_eps_a_dt4():
    """A sublimating bead (T = T_sub held by the plateau) on the wall: net flow
    sigma eps_WS (pi R^2 / phi_A) (T_w^4 - T_sub^4), eps_WS of two parallel grey plates."""
    p = params()
    sim, _ = resting_on_cylinder(p)
    c, info = coupled(p, sim, T_SUB, gas=False, rad=True)
    # the heat is m_d dh(T, X): long intervals keep its rounding (ulp(X) / dX) below 1e-13
    dt = 10.0
    hold(c, sim, 4, dt)
    st = c.state
    assert st.T[0] == T_SUB
    eps_eff = 1.0 / (1.0 / EPS_W + 1.0 / EPS_B - 1.0)
    A = math.pi * R * R / PHI_A
    Q = 5.670374419e-8 * eps_eff * A * (T_WALL ** 4 - T_SUB ** 4)
    assert st.path_heat[PATH_RAD_WALL] / (4 * dt) == pytest.approx(Q, rel=1e-12)
    assert Q == pytest.approx(radiation.wall_bead_flow(T_WALL, T_SUB, R, EPS_W, EPS_B, PHI_A),
                              rel=1e-14)
    assert st.path_heat[PATH_RAD_WALL] + st.path_heat[PATH_CONTACT] == pytest.approx(
        st.wall_heat[0], rel=1e-14)
    assert st.path_heat[PATH_RAD_FREE] == 0.0  # in the wall layer, not the free surface
    assert c.energy_closure() < 1e-9


def test_radiation_view_free_surface_bead_sees_the_enclosure_and_a_covered_one_nothing():
    """Two floating beads one above the other in mid-drum (no wall within a diameter): the
    free-surface normal points from their centroid to the axis (+y here); the upper bead is on
    the free surface (sigma eps_s A_cell (T_w^4 - T^4)), the lower one is covered by it."""
    p = params()
    lower, upper = [0.0, -0.030, 0.0], [0.0, -0.030 + 2 * R + 1e-4, 0.0]
    sim = Simulation(p, Effects(gravity=False), place(p, [lower, upper]))
    c, info = coupled(p, sim, T_SUB, gas=False, rad=True)
    hold(c, sim, 3, 10.0)  # long intervals: see the wall-layer test
    st = c.state
    A_s, A_o = free_surface_areas(p)
    eps_s = radiation.free_surface_emissivity(EPS_W, EPS_B, A_s, A_o)
    assert info.eps_free_surface == pytest.approx(eps_s, rel=1e-14)
    Q = radiation.net_flow(eps_s, math.pi * R * R / PHI_A, T_WALL, T_SUB)
    assert st.wall_heat[0] == 0.0 and st.T[0] == T_SUB
    assert st.wall_heat[1] / 30.0 == pytest.approx(Q, rel=1e-12)
    assert st.path_heat[PATH_RAD_FREE] == pytest.approx(st.wall_heat[1], rel=1e-14)


# ------------------------------------------------------------------ collisional conduction
def sun_chen_heat(v0, m_eff, R_eff, Y, inv_b):
    """Sun & Chen's heat per kelvin of a Hertz impact (docs/sources.md §1.3, with a_max^2 =
    R* delta_max), written out here independently of dem.thermal.collisional."""
    delta_max = (15.0 * m_eff * v0 ** 2 / (16.0 * Y * math.sqrt(R_eff))) ** 0.4
    # Hertz impact duration, Johnson §11.4: 2 (15/16)^(2/5) sqrt(pi) Gamma(7/5)/Gamma(9/10)
    prefactor = 2.0 * (15.0 / 16.0) ** 0.4 * math.sqrt(math.pi) * math.gamma(1.4) / math.gamma(0.9)
    t_c = prefactor * (m_eff ** 2 / (R_eff * Y ** 2 * v0)) ** 0.2
    return 0.87 * math.pi * R_eff * delta_max * math.sqrt(t_c) / inv_b, t_c


def inverse_effusivity(X, S=1.0):
    lw = law()
    rho_c = M_DRY * (lw[C_DRY] + X * lw[C_ICE]) / (math.pi / 6 * (2 * R) ** 3)
    return 1.0 / math.sqrt(rho_c * (0.66 * 0.24 + 0.34 * 2.4))


@pytest.mark.parametrize("dt", [1e-4, 2e-3])
def test_a_new_pair_contact_exchanges_sun_and_chens_heat_with_the_real_modulus(dt):
    """Two beads seen mid-impact (overlap delta, approaching at v), both below T_sub: in the
    update where the contact is new they exchange H w, H from the REAL modulus at the impact
    speed sqrt(v^2 + (16/15) Y*_soft sqrt(R*) delta^(5/2) / m*) and w = max(1, dt / t_c,soft);
    in the next update (the contact is no longer new) the static Hertz contact instead."""
    p = params()
    delta, v = 1e-6, 0.1
    sim = Simulation(p, Effects(gravity=False),
                     place(p, [[-R + delta / 2, 0.0, 0.0], [R - delta / 2, 0.0, 0.0]],
                           velocities=[[v / 2, 0.0, 0.0], [-v / 2, 0.0, 0.0]]))
    c, _ = coupled(p, sim, 233.15, gas=False, coll=True)
    st = c.state
    st.T[1] = st.T0[1] = 243.15
    st.touch_keys = np.zeros(0, np.int64)  # nothing touched before: the contact is new
    st.touch_wall = np.zeros((2, 2), np.int8)
    c.update(sim, 0.0, dt)
    m_eff, R_eff = 0.5 * p.bead_mass, 0.5 * R
    v0 = math.sqrt(v ** 2 + 16 / 15 * p.Y_eff_bead_bead * math.sqrt(R_eff) * delta ** 2.5 / m_eff)
    H, _ = sun_chen_heat(v0, m_eff, R_eff, p.Y_eff_real_bead_bead, 2 * inverse_effusivity(X_INI))
    _, t_soft = sun_chen_heat(v0, m_eff, R_eff, p.Y_eff_bead_bead, 1.0)
    w = max(1.0, dt / t_soft)
    assert (w > 1.0) == (dt > 1e-3)  # both sides of the sampling weight
    C = M_DRY * (c.law[C_DRY] + X_INI * c.law[C_ICE])
    assert st.T[1] - st.T[0] == pytest.approx(10.0 * math.exp(-2.0 * H * w / C), rel=1e-12)
    assert 1e-9 < H < 1e-7  # ~1e-8 J/K: a small path (docs/sources.md §1.3)
    assert st.touch_keys.tolist() == [0 * 2 + 1]
    gap = st.T[1] - st.T[0]
    c.update(sim, dt, dt)  # held: the same contact, now static Hertz
    F = sim.contacts.pair_F_n[0]
    K = 2 * (0.66 * 0.24 + 0.34 * 2.4) * (0.75 * F * R_eff / p.Y_eff_real_bead_bead) ** (1 / 3)
    assert st.T[1] - st.T[0] == pytest.approx(gap * math.exp(-2.0 * K * dt / C), rel=1e-12)
    assert st.T.mean() == pytest.approx(238.15, rel=1e-14)  # what one bead loses the other gains
    assert np.all(st.wall_heat == 0.0)


def test_a_bead_hitting_the_wall_takes_the_impact_heat_of_an_isothermal_wall():
    """A sublimating bead (T_sub held) seen mid-impact on the cylinder: q = H w (T_w - T_sub),
    1/b_wall = 0, concave R*, m* = m; the ledger books it as the collisional path."""
    p = params()
    delta, v, dt = 1e-6, 0.2, 1e-3
    Rc = concave_equivalent_radius(R, p.drum_radius)
    y = -(p.drum_radius - R + delta)
    sim = Simulation(p, Effects(gravity=False), place(p, [[0.0, y, 0.0]],
                                                      velocities=[[0.0, -v, 0.0]]))
    c, _ = coupled(p, sim, T_SUB, gas=False, coll=True)
    st = c.state
    st.touch_keys = np.zeros(0, np.int64)
    st.touch_wall = np.zeros((1, 2), np.int8)
    c.update(sim, 0.0, dt)
    m = p.bead_mass
    v0 = math.sqrt(v ** 2 + 16 / 15 * p.Y_eff_bead_wall * math.sqrt(Rc) * delta ** 2.5 / m)
    H, _ = sun_chen_heat(v0, m, Rc, p.Y_eff_real_bead_wall, inverse_effusivity(X_INI))
    _, t_soft = sun_chen_heat(v0, m, Rc, p.Y_eff_bead_wall, 1.0)
    q = H * max(1.0, dt / t_soft) * (T_WALL - T_SUB)
    assert st.wall_heat[0] == pytest.approx(q, rel=1e-9)  # rounding of m_d dh(T, X)
    assert st.path_heat[PATH_COLLISION] == pytest.approx(st.wall_heat[0], rel=1e-14)
    assert st.touch_wall.tolist() == [[1, 0]]


# ------------------------------------------------------------------ a tumbling bed, scene set-up
def tumble(settled_bed, *extra, sim_s=0.15):
    from coupling.dem_run.thermal import setup_thermal
    from dem.observers import run_observed

    _, p, eff, st0 = settled_bed
    scene = small_scene(*extra)
    sim = Simulation.from_state(p, eff, st0)
    run = setup_thermal(scene, sim, p, sim_s)
    run_observed(sim, int(round(sim_s / sim.dt)), [run.sampler])
    run.sampler.finish(sim)
    return scene, sim, run


def same(a, b):
    for k in ("T", "X", "wall_heat", "drying_time", "primary_time", "path_heat"):
        if not np.array_equal(getattr(a, k), getattr(b, k), equal_nan=True):
            return False
    return True


def test_switched_off_effects_leave_results_bit_identical_and_out_of_the_kernel(settled_bed):
    """Off, an effect's parameters change nothing (bit for bit) and its code is not compiled
    in: without gas and radiation the run uses the paper's kernel itself; with one of them on,
    the other's variant flag is 0. On, each changes the result."""
    odd_gas = ("process.gas.accommodation=0.2", "process.gas.cutoff=3 mm",
               "process.gas.conductivity=0.05 W/m/K")
    odd_rad = ("drum.emissivity=0.1", "material.emissivity=0.3")
    _, _, base = tumble(settled_bed)
    _, _, odd = tumble(settled_bed, *odd_gas, *odd_rad)
    assert base.coupling.paths is None and odd.coupling.paths is None
    assert base.coupling.kernel is make_thermal_update(*base.coupling.switches)
    assert same(base.coupling.state, odd.coupling.state)
    assert base.sampler.rows == odd.sampler.rows
    for on, odd_off, variant in (("effects.gas_conduction=true", odd_rad, "g1_r0_k0"),
                                 ("effects.radiation=true", odd_gas, "g0_r1_k0"),
                                 ("effects.collisional_conduction=true", odd_gas + odd_rad,
                                  "g0_r0_k1")):
        _, _, a = tumble(settled_bed, on)
        _, _, b = tumble(settled_bed, on, *odd_off)
        name = a.coupling.kernel.py_func.__name__
        assert name.endswith(variant)
        assert b.coupling.kernel is a.coupling.kernel
        assert same(a.coupling.state, b.coupling.state) and a.sampler.rows == b.sampler.rows
        assert not same(a.coupling.state, base.coupling.state)  # on, it does something


def st_max(run):
    return float(run.coupling.state.T.max())


def test_tumbling_bed_with_every_path_and_heated_caps_closes_its_ledger_by_path(settled_bed):
    from coupling.dem_run.thermal import summary

    # S = 1: over 0.15 s no bead gets near T_sub (~2 K of warming at most): the heats compare the
    # paths' conductances
    both = ("effects.gas_conduction=true", "effects.radiation=true", "drum.end_caps=heated",
            "effects.collisional_conduction=true")
    scene, sim, run = tumble(settled_bed, *both, "dem.thermal_time_scaling=1")
    assert st_max(run) < T_SUB
    st = run.coupling.state
    assert run.coupling.energy_closure() < 1e-9
    assert float(st.path_heat.sum()) == pytest.approx(float(st.wall_heat.sum()), rel=1e-12)
    assert np.all(st.path_heat > 0.0)  # every path delivered heat (impacts on the wall too)
    # the gas gap carries far more than the Hertz contacts at 50 Pa (docs/model.md §5: ~30x)
    assert st.path_heat[PATH_GAS] > 10.0 * st.path_heat[PATH_CONTACT]
    assert st.wall_heat.sum() > 20.0 * st.path_heat[PATH_CONTACT]
    ice = st.X > 0.105
    assert np.all(st.T[ice] <= T_SUB + 1e-9) and np.all(st.T <= T_WALL + 1e-9)
    s = summary(run, scene, sim)
    by_path = s["wall_heat_by_path_J"]
    assert sum(by_path.values()) == pytest.approx(s["wall_heat_J"], rel=1e-12)
    assert s["gas_gap"]["cutoff_m"] == 0.5e-3 and s["radiation"]["eps_wall_layer"] > 0.0
    assert "Sun & Chen" in s["collisional"]["model"]


def test_vapour_heat_capacity_below_r_over_2m_is_refused_at_load_with_the_keys():
    """The modified mean free path needs 2 c_p > R/M: the scene fails at load, not mid-run."""
    from coupling.errors import InputError

    with pytest.raises(InputError) as e:
        small_scene("effects.gas_conduction=true", "process.gas.heat_capacity=200 J/kg/K")
    assert "process.gas.heat_capacity" in e.value.keys
    small_scene("process.gas.heat_capacity=200 J/kg/K")  # no gas gap: nothing to refuse


def test_gas_pairs_do_not_depend_on_when_their_near_list_was_built(settled_bed):
    """The gas path's near list (skin: rebuilt when two beads may have moved that much) yields
    exactly the pairs closer than the cut-off in (i, j) order: rebuilding it at every update
    (skin 0) must not change a bit of a tumbling bed's run; nor must a coupling that starts
    without a list halfway (as a resumed run does)."""
    from coupling.dem_run.thermal import setup_thermal
    from dem.thermal.paths import PP_SKIN

    _, p, eff, st0 = settled_bed
    scene = small_scene("effects.gas_conduction=true", "dem.thermal_time_scaling=1e3")
    runs = []
    for mode in ("default", "rebuild_every_update", "forget_halfway"):
        sim = Simulation.from_state(p, eff, st0)
        run = setup_thermal(scene, sim, p, 0.1)
        c = run.coupling
        if mode == "rebuild_every_update":
            c.paths.pp[PP_SKIN] = 0.0
        builds = []
        sim.add_callback(lambda s: builds.append(c.near_ref.copy()), 50)
        half = int(round(0.05 / sim.dt))
        sim.advance(half)
        if mode == "forget_halfway":
            c.near_ref[:] = np.nan
        sim.advance(int(round(0.1 / sim.dt)) - half)
        rebuilt = sum(not np.array_equal(a, b) for a, b in zip(builds, builds[1:]))
        runs.append((c.state, rebuilt, len(builds)))
    (a, n_a, u), (b, n_b, _), (f, _, _) = runs
    assert 0 < n_a < u - 1 and n_b == u - 1  # the default list was reused between builds
    assert same(a, b) and same(a, f)


def test_checkpoint_with_every_path_continues_bit_for_bit(settled_bed):
    """Run 0.1 s; or 0.05 s (+7 steps), pickle the simulation's and the sampler's states,
    rebuild both (the gas near list is rebuilt, not restored; the previous update's contacts
    for collisional conduction are restored) and run on: the same bits, path heats included."""
    every = ("effects.gas_conduction=true", "effects.radiation=true", "drum.end_caps=heated",
             "effects.collisional_conduction=true")  # the ledger test's variant
    _, full_sim, full = tumble(settled_bed, *every, sim_s=0.1)
    sim2, run2 = continued_thermal_run(small_scene(*every), settled_bed, 0.1, 0.05)
    assert np.all(run2.coupling.state.path_heat > 0.0)
    assert same(full.coupling.state, run2.coupling.state)
    assert np.array_equal(full.coupling.state.touch_keys, run2.coupling.state.touch_keys)
    assert full.sampler.rows == run2.sampler.rows
    np.testing.assert_array_equal(full_sim.x, sim2.x)


def test_path_geometry_for_samplers_is_what_the_update_radiates_to(settled_bed):
    """`dem.thermal.path_geometry` (for calibration samplers) classifies beads as the update
    treats them: every bead on the sublimation plateau that the radiation-only update heats
    (pairs at equal temperature exchange nothing, Hertz contacts only touch wall-layer beads)
    is in the wall layer or on the free surface, and every such bead is heated."""
    from dem.thermal.path_geometry import (FREE_SURFACE, INTERIOR, WALL_LAYER, near_pair_gaps,
                                           path_states)

    _, p, eff, st0 = settled_bed
    sim = Simulation.from_state(p, eff, st0)
    n = sim.n
    gap, state = np.empty(n), np.empty(n, np.int8)
    path_states(sim.x, sim.beads.radius, p.drum_radius, 0.5 * p.drum_length, False, gap, state)
    assert {INTERIOR, WALL_LAYER, FREE_SURFACE} <= set(state.tolist())
    c, _ = coupled(p, sim, T_SUB, gas=False, rad=True)
    c.update(sim, 0.0, 1e-3)
    heated = c.state.wall_heat > 0.0
    assert np.array_equal(heated, state != INTERIOR)
    assert np.all(gap[state == WALL_LAYER] < R) and np.all(gap[state != WALL_LAYER] >= R)
    # near pairs with their gaps: every touching pair of the mechanics among them at h = 0
    i, j, h = near_pair_gaps(sim.x, sim.beads.radius, 0.5e-3, p.drum_radius, 0.5 * p.drum_length)
    assert np.all((h >= 0.0) & (h < 0.5e-3))
    touching = {(a, b) for a, b, F in zip(sim.contacts.pair_i, sim.contacts.pair_j,
                                          sim.contacts.pair_F_n) if F > 0.0}
    listed = {(a, b): g for a, b, g in zip(i, j, h)}
    assert touching and all(listed[k] == 0.0 for k in touching)
