"""A [[process.recipe]] whose pressure changes (reduced.pressure, docs/model.md §10) in every
reduced mode and the thermal DEM, with the gas gap, radiation and vapour transport: ledgers
close with the reference moves, water never returns, temperatures stay in their bounds, and
the gas gap follows the pressure (the renewal's phi tables at a node against a table built at
that pressure; the batch dries later at a lower pressure)."""
import numpy as np
import pytest

from coupling.estimate.reduced_run import run_reduced
from coupling.scene import recipe
from reduced.sublimation import sublimation_temperature
from tests.coupling.scene.test_recipe import recipe_scene

PATHS = ("effects.gas_conduction=true", "effects.radiation=true",
         'process.sublimation_temperature="auto"', "reduced.replicates=2")
# 0.5 mbar, down to 0.1 mbar in the first half hour, back up to 0.3 mbar (S = 100: simulated
# times are a hundredth)
FALLS = [("0 h", "20 degC", "0.5 mbar"), ("0.5 h", "20 degC", "0.1 mbar"),
         ("1.5 h", "20 degC", "0.3 mbar")]


def bounds_hold(sc, ts):
    T_low = min(sc.beads.initial_temperature, sublimation_temperature(10.0)) - 273.15
    Tw = sc.drum.wall_temperature - 273.15
    assert ts["T_min_C"].min() >= T_low - 1e-9 and ts["T_max_C"].max() <= Tw + 1e-9
    assert np.all(np.diff(ts["X_mean"]) <= 1e-15)  # water never returns


@pytest.mark.parametrize("mode", ["replay", "exact", "coarse"])
def test_every_mode_closes_the_ledger_and_keeps_the_invariants(tmp_path, mode):
    """With vapour transport, whose back pressure follows the pressure too; the heat-limited
    law's kernels differ only in that switch (each is compiled cold in CI: the heat-limited law
    is checked here in the exact mode, below, and against the DEM in
    benchmarks/validate_pressure.py)."""
    sets = PATHS + ("effects.vapour_transport=true",)
    sc = recipe_scene(tmp_path, *sets, nodes=FALLS)
    assert recipe.pressure_schedule(sc) is not None
    out = run_reduced(sc, S=100.0, force_mode=mode)
    s = out.summary
    assert s["solver_mode"] == mode and s["wet_beads"] == 0
    assert s["energy_closure"] < 1e-10
    bounds_hold(sc, out.ts)


def test_a_lower_pressure_dries_later_through_the_gas_gap(tmp_path):
    """Radiation off, the gas gap alone, the heat-limited law: 0.5 mbar held against a recipe
    down to 0.1 mbar; the recipe's run closes its ledger and keeps the invariants."""
    sets = ("effects.gas_conduction=true", 'process.sublimation_temperature="auto"',
            "reduced.replicates=2")
    low = [("0 h", "20 degC", "0.5 mbar"), ("0.2 h", "20 degC", "0.1 mbar")]
    held = [("0 h", "20 degC", "0.5 mbar"), ("0.2 h", "20 degC", "0.5 mbar")]
    sc = recipe_scene(tmp_path, *sets, nodes=low)
    a = run_reduced(sc, S=100.0, force_mode="exact")
    assert a.summary["energy_closure"] < 1e-10 and a.summary["wet_beads"] == 0
    bounds_hold(sc, a.ts)
    b = run_reduced(recipe_scene(tmp_path, *sets, nodes=held), S=100.0, force_mode="exact")
    # the gas gap's conductance falls with the pressure (l ~ 1/p); T_sub falls too (more
    # driving temperature), which alone would make it faster: the gas gap wins here
    assert a.summary["drying_end_s"] > 1.2 * b.summary["drying_end_s"]


def test_the_renewal_gas_conductance_at_a_pressure_is_that_of_a_run_held_there(tmp_path):
    """The renewal modes' mean gas conductance to the wall, mu_B phi(T, p), of the recipe at its
    lowest pressure against a scene held at that pressure (the same recorded gaps; the tables
    differ in their range and reference mean free path)."""
    from coupling.statistics.environment import load_environment
    from reduced.heat_paths import E_GAS, phi_at, phi_at_pressure

    pe = load_environment(recipe_scene(tmp_path, *PATHS, nodes=FALLS))[0].paths
    assert pe.phi_wall_p.shape[0] == 17
    held = recipe_scene(tmp_path, *PATHS, nodes=[("0 h", "20 degC", "0.1 mbar")])
    pc = load_environment(held)[0].paths
    for T in np.linspace(pc.constants.T_low, pc.constants.T_high, 7):
        g = pe.mu[E_GAS] * phi_at_pressure(pe.phi_wall_p, pe.pk, T, 10.0)
        g_held = pc.mu[E_GAS] * phi_at(pc.phi_wall, pc.pk, T)
        assert g == pytest.approx(g_held, rel=1e-4)
    # and at the reference pressure it is the constant scene's own phi
    g0 = pe.mu[E_GAS] * phi_at_pressure(pe.phi_wall_p, pe.pk, pc.constants.T_high, 50.0)
    assert g0 == pytest.approx(pe.mu[E_GAS] * phi_at(pe.phi_wall, pe.pk, pc.constants.T_high),
                               rel=1e-12)
