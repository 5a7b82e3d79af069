"""A [[process.recipe]] whose pressure changes in the thermal DEM (reduced.pressure,
docs/model.md §10): the small tumbling bed with the gas gap, heat-limited and with vapour
transport, closes its ledger with the reference moves and keeps the invariants; the law follows
the pressure; a run continued from a checkpoint ends bit for bit where the uninterrupted one
does."""
import numpy as np
import pytest

from coupling.scene.load import load
from reduced.law import T_SUB
from reduced.sublimation import sublimation_temperature
from tests.common import PAPER, SMALL_BED, continued_thermal_run

ROW = '{{time = "{t}", wall_temperature = "20 degC", pressure = "{p}"}}'
# process time: the small bed at S = 3e5 runs 0.4 s simulated of 120000 s
NODES = (("0 s", "0.5 mbar"), ("40000 s", "0.1 mbar"), ("80000 s", "0.3 mbar"))


def pressure_scene(tmp_path, *extra):
    keep = [ln for ln in PAPER.read_text().splitlines()
            if not ln.startswith(("wall_temperature =", "pressure ="))]
    f = tmp_path / "paper_recipe.toml"
    f.write_text("\n".join(keep) + "\n")
    for stats in PAPER.parent.glob(PAPER.stem + "*.json"):
        (tmp_path / stats.name).write_bytes(stats.read_bytes())
    recipe = "process.recipe=[" + ", ".join(ROW.format(t=t, p=p) for t, p in NODES) + "]"
    return load(f, [*SMALL_BED, "dem.thermal_time_scaling=3e5", "process.duration=120000 s",
                    recipe, 'process.sublimation_temperature="auto"',
                    "effects.gas_conduction=true", *extra])


def run_bed(settled_bed, scene, sim_s=0.4):
    from coupling.dem_run.thermal import setup_thermal
    from dem.observers import run_observed
    from dem.simulate import Simulation

    _, p, eff, st0 = settled_bed
    sim = Simulation.from_state(p, eff, st0)
    run = setup_thermal(scene, sim, p, sim_s)
    run_observed(sim, int(round(sim_s / sim.dt)), [run.sampler])
    run.sampler.finish(sim)
    return sim, run


@pytest.mark.parametrize("vapour", [False, True], ids=["heat-limited", "vapour"])
def test_the_tumbling_bed_follows_the_pressure_and_closes_its_ledger(tmp_path, settled_bed,
                                                                     vapour):
    scene = pressure_scene(tmp_path, *(("effects.vapour_transport=true",) if vapour else ()))
    sim, run = run_bed(settled_bed, scene)
    c, st = run.coupling, run.coupling.state
    assert c.energy_closure() < 1e-6
    # the law is that of the last interval's pressure: the last row's, held since 80000 s
    assert c.law[T_SUB] == pytest.approx(sublimation_temperature(30.0), abs=1e-9)
    assert st.heat_shift.shape == (st.n,) and np.abs(st.heat_shift).max() > 0.0
    assert np.all(st.X <= 0.33) and st.X.min() < 0.33
    ts = run.sampler.table()
    assert np.all(np.diff(ts["X_mean"]) <= 1e-15)  # water never returns
    T_low = sublimation_temperature(10.0)
    assert np.all(st.T >= min(233.15, T_low) - 1e-9) and np.all(st.T <= 293.15 + 1e-9)
    if not vapour:  # heat-limited: no icy bead above the plateau of its pressure
        ice = st.X > 0.105
        assert np.all(st.T[ice] <= c.law[T_SUB] + 1e-9)


def test_a_continued_run_ends_bit_for_bit_where_the_uninterrupted_one_does(tmp_path,
                                                                         settled_bed):
    scene = pressure_scene(tmp_path)
    full_sim, full = run_bed(settled_bed, scene, 0.2)
    sim2, run2 = continued_thermal_run(scene, settled_bed, 0.2, 0.1)
    a, b = full.coupling.state, run2.coupling.state
    for k in ("T", "X", "wall_heat", "heat_shift", "law_row"):
        np.testing.assert_array_equal(getattr(a, k), getattr(b, k), err_msg=k)
    assert full.sampler.rows == run2.sampler.rows
    assert np.array_equal(full.coupling.law, run2.coupling.law)
