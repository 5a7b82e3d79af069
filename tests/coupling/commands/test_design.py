"""`lyodrum design` end to end on a fast variant of the paper scene (constant wall contact, 50
beads, 2 replicates, gas gap, radiation and vapour transport): the table, its feasibility
against each point's own estimate, the fastest point, the plot, resuming, and bad input."""
import json
import subprocess
import sys

import numpy as np
import pytest

from cli.main import main
from coupling.output.tables import read_table
from coupling.scene.load import load
from coupling.estimate.reduced_run import run_reduced
from tests.common import PAPER, ROOT, cli_env

FAST = ["reduced.replicates=2", "reduced.contacts.model=constant", "beads.count=50",
        "effects.gas_conduction=true", "effects.radiation=true", "effects.vapour_transport=true",
        "material.collapse_temperature=-5 degC", "material.pore_diameter=10 um",
        "process.water_content_limit=0.08"]
GRID = ["--wall-temperature", "0,20", "degC", "--pressure", "0.2,0.5", "mbar"]


def sets(items):
    return [a for s in items for a in ("--set", s)]


@pytest.fixture(scope="module")
def designed(tmp_path_factory):
    d = tmp_path_factory.mktemp("design")
    out, plot = d / "design.csv", d / "design.png"
    # one Dask worker: the points are the same wherever they run (tests/coupling/studies/
    # test_sweep.py), and a second worker process would load (on a cold numba cache: compile)
    # the same kernels beside the suite's other worker
    r = subprocess.run([sys.executable, "-m", "cli", "design", str(PAPER), *sets(FAST), *GRID,
                        "--out", str(out), "--plot", str(plot), "--json", "--workers", "1"],
                       capture_output=True, text=True, cwd=ROOT, env=cli_env(), timeout=600)
    assert r.returncode == 0, r.stderr
    return out, plot, json.loads(r.stdout), r.stderr


def test_one_row_per_point_with_the_swept_keys_first(designed):
    out, plot, summary, err = designed
    t = read_table(out)
    assert list(t.columns[:2]) == ["drum.wall_temperature", "process.pressure"]
    assert len(t) == 4 and summary["points"] == 4
    for col in ("drying_end_h", "drying_end_ci_low_h", "primary_drying_end_h", "max_icy_C",
                "beads_over_limit", "vapour_flow_peak_kg_per_h", "wall_heat_flux_peak_W_per_m2",
                "feasible", "infeasible_reason"):
        assert col in t.columns
    assert plot.is_file() and plot.stat().st_size > 10_000
    assert "follows process.pressure" in err  # the paper scene pins T_sub


def test_each_row_is_the_estimate_of_its_point_and_feasibility_follows_the_limit(designed):
    out, _, summary, _ = designed
    t = read_table(out)
    t = t[t["status"] == "ok"]
    assert len(t) == 4
    row = t.iloc[0]
    point = load(PAPER, [*FAST, 'process.sublimation_temperature="auto"',
                         f"drum.wall_temperature={row['drum.wall_temperature']}",
                         f"process.pressure={row['process.pressure']}"])
    s = run_reduced(point).summary
    assert row["drying_end_h"] == pytest.approx(s["drying_end_s"] / 3600, rel=1e-12)
    assert row["max_icy_C"] == pytest.approx(s["product_temperature"]["max_icy_C"], rel=1e-12)
    assert list(t["feasible"]) == list((t["beads_over_limit"] == 0) & np.isfinite(t["drying_end_h"]))
    # a hotter wall dries sooner and heats the icy beads more, at each pressure
    for p, g in t.groupby("process.pressure"):
        g = g.set_index("drum.wall_temperature")
        assert g.loc["20 degC", "drying_end_h"] < g.loc["0 degC", "drying_end_h"]
        assert g.loc["20 degC", "max_icy_C"] > g.loc["0 degC", "max_icy_C"]
    best = summary["fastest_feasible"]
    ok = t[t["feasible"]]
    if ok.empty:
        assert best is None
    else:
        assert best["drying_end_h"] == pytest.approx(ok["drying_end_h"].min())


def test_a_second_run_keeps_every_point(designed, capsys):
    out, _, _, _ = designed
    rc = main(["design", str(PAPER), *sets(FAST), *GRID, "--out", str(out), "--json"])
    assert rc == 0
    summary = json.loads(capsys.readouterr().out)
    assert summary["skipped"] == 4 and summary["computed"] == 0


@pytest.mark.parametrize("args, where", [
    (["--wall-temperature", "20", "degC", "--pressure", "0.2,0.5", "mbar"], "--wall-temperature"),
    (["--wall-temperature", "20 degC,300 K", "--pressure", "0.2,0.5", "mbar"],
     "--wall-temperature"),
    ([*GRID, "--set", "process.pressure=1 mbar"], "--set"),
    ([*GRID, "--set", "process.sublimation_temperature=-30 degC"], "--set"),
])
def test_bad_input_exits_2_with_one_line(args, where, tmp_path):
    r = subprocess.run([sys.executable, "-m", "cli", "design", str(PAPER), *args,
                        "--out", str(tmp_path / "d.csv")], capture_output=True, text=True,
                       cwd=ROOT, timeout=120)
    assert r.returncode == 2, r.stderr
    lines = r.stderr.strip().splitlines()
    assert len(lines) == 1 and lines[0].startswith(where) and "Traceback" not in r.stderr
    assert not (tmp_path / "d.csv").exists()
