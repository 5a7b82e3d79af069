"""effects.vapour_transport in the thermal DEM (docs/model.md §9): a bead resting on the heated
wall follows an independent stiff solution of the transport equations with its Hertz
conductance, and a tumbling bed closes its ledger and keeps the invariants while its icy beads
rise above T_sub."""
import math

import numpy as np
import pytest

from dem.contact.geometry import cylinder_radius
from dem.thermal.conductance_hertz import hertz_conductance
from dem.thermal.state import ThermalState
from reduced import vapour as V
from reduced.law import C_DRY, C_ICE, DH_SUB, make_law
from reduced.sublimation import sublimation_temperature
from tests.coupling.dem_run.test_thermal import (M_DRY, R, X_INI, coupling, lam_bead,
                                                 resting_bead, thermal_bed)

T_SUB = sublimation_temperature(50.0)


def vapour_law(S, d_pore):
    return make_law(T_sub=T_SUB, X_des=0.105, C_des=0.001, c_dry=1674.0, c_ice=1950.0,
                    c_w=4180.0, dh_sub=2.83e6, dh_vap=2.45e6, m_d=M_DRY, lam_dry=0.24,
                    lam_ice=2.4, eps_dry=0.34, V_bead=math.pi / 6 * (2 * R) ** 3, X_ini=X_INI,
                    S=S, vapour_transport=True, pore_diameter=d_pore)


def test_a_bead_resting_on_the_wall_follows_the_stiff_solution_of_its_conductance():
    """The reference integrates the equations of docs/model.md §9 by scipy's Radau with the
    DEM's wall conductance as a function of the state: the static Hertz contact of the bead's
    weight m_d (1 + X) g with the harmonic-mean conductivity of lam(X) and the wall's."""
    from scipy.integrate import solve_ivp

    S, d_pore, t_sim = 1e5, 1e-6, 0.5
    p, sim, F = resting_bead(1e-3)
    lw = vapour_law(S, d_pore)
    st = ThermalState.create(1, 233.15, X_INI, limit=0.07, X_des=0.105)
    c = coupling(p, lw, st, drying=True, n_th=20)
    c.attach(sim)
    sim.run_for(t_sim)
    c.advance_to(sim)
    assert c.energy_closure() < 1e-12
    # the icy bead on the wall has heated above T_sub: the shell holds the vapour back
    assert 0.105 < c.state.X[0] < X_INI
    assert c.state.T[0] > T_SUB + 1.0
    Rc = cylinder_radius(R, p.drum_radius)

    def K(X):
        lam = lam_bead(X)
        return hertz_conductance(2 * lam * 16.0 / (lam + 16.0), M_DRY * (1 + X) * p.gravity,
                                 Rc, p.Y_eff_real_bead_wall)

    def rhs(_, y):
        T, X = y
        mdot = V.sublimation_rate(lw, T, X)
        dh = lw[DH_SUB] - lw[C_ICE] * (T - T_SUB)
        return [(K(X) * (293.15 - T) - mdot * dh) / (M_DRY * (lw[C_DRY] + X * lw[C_ICE])),
                -mdot / M_DRY]
    sol = solve_ivp(rhs, [0.0, sim.time], [233.15, X_INI - 1e-12], method="Radau", rtol=1e-9,
                    atol=[1e-9, 1e-13])
    T_ref, X_ref = sol.y[0, -1], sol.y[1, -1]
    # the DEM holds each interval's conductance at its start and steps the transport by
    # backward Euler (first order): measured 0.001 K and 0.013 % of the water lost
    assert c.state.T[0] == pytest.approx(T_ref, abs=0.02)
    assert (X_INI - c.state.X[0]) == pytest.approx(X_INI - X_ref, rel=0.001)


def test_tumbling_bed_with_vapour_transport_closes_its_ledger_and_keeps_the_invariants(
        settled_bed):
    scene, sim, run = thermal_bed(settled_bed, "effects.vapour_transport=true",
                                  'process.sublimation_temperature="auto"')
    st = run.coupling.state
    assert run.coupling.energy_closure() < 1e-6
    assert np.all(st.X <= X_INI)
    assert np.all(st.T >= 233.15 - 1e-9) and np.all(st.T <= 293.15 + 1e-9)
    assert st.X.min() < X_INI  # it sublimated
    icy = st.X > 0.105
    # without the shell no icy bead would be above T_sub; with it some are
    assert icy.any() and st.T[icy].max() > T_SUB + 1e-3
    # the product-temperature record: never below a bead's state while icy, never above the
    # wall, and in the summary and bead table
    from coupling.dem_run.thermal import bead_table, summary

    assert np.all(st.icy_peak[icy] >= st.T[icy] - 1e-12)
    assert np.nanmax(st.icy_peak) <= 293.15 + 1e-9
    block = summary(run, scene, sim)["product_temperature"]
    assert block["max_icy_C"] == pytest.approx(np.nanmax(st.icy_peak) - 273.15)
    assert block["limit_C"] == 0.0
    beads = bead_table(run, sim)
    assert beads["max_icy_T_C"].max() == pytest.approx(block["max_icy_C"])
