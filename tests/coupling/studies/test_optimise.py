"""`design --optimise` (coupling/studies/optimise.py) on a fast variant of the paper scene: the
recipe keeps the hottest icy bead within the limit minus the margin and dries sooner than the
best constant wall, which is itself feasible with its next hotter candidate not; the recipe
scene runs as it is; bad margins exit 2."""
import json
import subprocess
import sys

import pytest

from coupling.estimate.reduced_run import run_reduced
from coupling.scene.load import load
from coupling.studies.optimise import RAMP_S, recipe_rows
from tests.common import PAPER, ROOT, cli_env

FAST = ["reduced.replicates=2", "reduced.contacts.model=constant", "beads.count=50",
        "effects.gas_conduction=true", "effects.radiation=true", "effects.vapour_transport=true",
        "material.collapse_temperature=-5 degC", "material.pore_diameter=10 um",
        "process.water_content_limit=0.08"]
GRID = ["--wall-temperature", "0,20", "degC", "--pressure", "0.2,0.5", "mbar"]


def test_recipe_rows_hot_safe_and_hot_again():
    rows = recipe_rows(293.15, 266.15, 600.0, 1200.0, "0.2 mbar")
    assert [r["time"] for r in rows] == ["0 s", "600 s", f"{600 + RAMP_S:g} s", "1200 s",
                                         f"{1200 + RAMP_S:g} s"]
    assert [r["wall_temperature"] for r in rows] == ["20 degC", "20 degC", "-7 degC", "-7 degC",
                                                     "20 degC"]
    assert {r["pressure"] for r in rows} == {"0.2 mbar"}
    # no switch: safe from the start; the ice gone before the drop: no rise
    assert [r["time"] for r in recipe_rows(293.15, 266.15, 0.0, None, "1 mbar")] == \
        ["0 s", f"{RAMP_S:g} s"]


@pytest.fixture(scope="module")
def optimised(tmp_path_factory):
    d = tmp_path_factory.mktemp("optimise")
    # one numba thread (cli_env) for the optimiser's estimates in the command's own process, one
    # Dask worker for the grid (as tests/coupling/commands/test_design.py)
    r = subprocess.run([sys.executable, "-m", "cli", "design", str(PAPER),
                        *[a for s in FAST for a in ("--set", s)], *GRID, "--out",
                        str(d / "d.csv"), "--optimise", "--json", "--workers", "1"],
                       capture_output=True, text=True, cwd=ROOT, env=cli_env(), timeout=900)
    assert r.returncode == 0, r.stderr
    return json.loads(r.stdout)["optimised"], r.stderr


def test_the_recipe_is_feasible_and_dries_sooner_than_the_best_constant_wall(optimised):
    out, err = optimised
    target = out["limit_C"] - out["margin_K"]
    assert out["limit_C"] == -5.0 and out["margin_K"] == 2.0
    c, r = out["best_constant"], out["recipe"]
    assert c["feasible"] and c["max_icy_C"] <= target
    assert r["feasible"] and r["max_icy_C"] <= target
    assert r["drying_end_s"] < c["drying_end_s"]
    assert out["drying_end_gain"] == pytest.approx(1 - r["drying_end_s"] / c["drying_end_s"])
    # the constant bisection ends next to an infeasible candidate (5 steps over 27 K: < 1 K)
    hotter = [ln for ln in err.splitlines() if ln.strip().startswith("constant")
              and "infeasible" in ln]
    temps = sorted(float(ln.split()[1]) for ln in hotter)
    assert temps and 0.0 < temps[0] - c["wall_temperature_C"] < 1.0
    assert "best constant wall" in err and "sooner" in err


def test_the_recipe_scene_runs_with_estimate_as_reported(optimised):
    out, _ = optimised
    sc = load(out["recipe_scene"])
    assert len(sc.process.recipe) == len(out["recipe"]["rows"])
    assert sc.process.sublimation_temperature_source.startswith("IAPWS")
    s = run_reduced(sc).summary
    # the constant contact model is deterministic: the same drying end as the optimiser's
    assert s["drying_end_s"] == pytest.approx(out["recipe"]["drying_end_s"], rel=1e-9)
    assert s["product_temperature"]["max_icy_C"] <= out["limit_C"] - out["margin_K"]


@pytest.mark.parametrize("margin", ["-1 K", "2 mm", "nan K"])
def test_a_bad_margin_exits_2(margin, tmp_path):
    r = subprocess.run([sys.executable, "-m", "cli", "design", str(PAPER), *GRID, "--out",
                        str(tmp_path / "d.csv"), "--optimise", "--margin", margin],
                       capture_output=True, text=True, cwd=ROOT, timeout=120)
    assert r.returncode == 2, r.stderr
    assert r.stderr.startswith("--margin") and len(r.stderr.strip().splitlines()) == 1
