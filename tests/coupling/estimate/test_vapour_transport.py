"""effects.vapour_transport in the reduced model on a calibrated scene (docs/model.md §9): every
mode closes its ledger and keeps the invariants, wide pores give back the heat-limited answer,
narrow ones slow the batch and heat its icy beads above T_sub, and the product-temperature
record and block say so; bad combinations are refused with one line."""
import json
import math
import subprocess
import sys
from dataclasses import replace

import numpy as np
import pytest

from coupling.estimate.reduced_run import run_reduced
from coupling.scene.load import load
from tests.common import PAPER, ROOT, cli_env

SMALL = ROOT / "scenes" / "validate_small.toml"
PATHS = ("effects.gas_conduction=true", "effects.radiation=true")
VAPOUR = ("effects.vapour_transport=true", 'process.sublimation_temperature="auto"')


def scene(*sets, replicates=2):
    sc = load(SMALL, ['process.sublimation_temperature="auto"', *PATHS, *sets])
    return replace(sc, reduced=replace(sc.reduced, replicates=replicates))


@pytest.fixture(scope="module")
def heat_limited():
    return run_reduced(scene(), S=100.0, force_mode="exact")


@pytest.mark.parametrize("mode", ["replay", "exact", "coarse"])
def test_every_mode_closes_the_ledger_and_keeps_the_invariants(mode):
    sc = scene(*VAPOUR)
    out = run_reduced(sc, S=100.0, force_mode=mode)
    s, ts = out.summary, out.ts
    assert s["solver_mode"] == mode and s["wet_beads"] == 0
    assert "vapour_transport" in s["effects"]
    assert s["energy_closure"] < 1e-10
    T0, Tw = sc.beads.initial_temperature - 273.15, sc.drum.wall_temperature - 273.15
    assert ts["T_min_C"].min() >= T0 - 1e-9 and ts["T_max_C"].max() <= Tw + 1e-9
    assert np.all(np.diff(ts["X_mean"]) <= 1e-15)  # water never returns
    beads = out.beads
    # with the shell the icy beads rise above T_sub; the record never exceeds the wall
    T_sub = sc.process.sublimation_temperature - 273.15
    assert beads["max_icy_T_C"].max() > T_sub + 1.0
    assert beads["max_icy_T_C"].max() <= Tw + 1e-9
    assert np.all(beads["max_icy_time_s"] <= beads["primary_time_s"] + 1e-6)


def test_wide_pores_give_back_the_heat_limited_batch(heat_limited):
    wide = run_reduced(scene(*VAPOUR, "material.pore_diameter=10 mm"), S=100.0,
                       force_mode="exact")
    a, b = wide.summary, heat_limited.summary
    assert a["drying_end_s"] == pytest.approx(b["drying_end_s"], rel=0.01)
    assert a["primary_drying_end_s"] == pytest.approx(b["primary_drying_end_s"], rel=0.01)
    # the heat-limited law holds an icy bead at T_sub exactly
    T_sub = heat_limited.summary["sublimation_temperature_C"]
    assert heat_limited.beads["max_icy_T_C"].max() <= T_sub + 1e-9
    assert b["product_temperature"]["beads_over_limit"] == 0


def test_narrow_pores_slow_the_batch_and_are_reported_against_the_limit(heat_limited):
    narrow = run_reduced(scene(*VAPOUR, "material.pore_diameter=0.5 um",
                               "material.collapse_temperature=-20 degC"),
                         S=100.0, force_mode="exact")
    s = narrow.summary
    assert s["primary_drying_end_s"] > 1.2 * heat_limited.summary["primary_drying_end_s"]
    block = s["product_temperature"]
    assert block["limit_C"] == pytest.approx(-20.0)
    assert block["limit_source"] == "material.collapse_temperature"
    peak = narrow.beads["max_icy_T_C"]
    assert block["max_icy_C"] == pytest.approx(peak.max())
    frac = float(np.mean(peak > -20.0))
    assert block["beads_over_limit_fraction"] == pytest.approx(frac)
    assert block["beads_over_limit"] == round(frac * narrow.summary["batch_beads"])
    assert block["margin_K"] == pytest.approx(-20.0 - peak.max())
    i = int(np.argmax(peak.to_numpy()))
    assert block["time_s"] == pytest.approx(narrow.beads["max_icy_time_s"].iloc[i])


def lyodrum(*args):
    return subprocess.run([sys.executable, "-m", "cli", *args], capture_output=True, text=True,
                          cwd=ROOT, env=cli_env(), timeout=300)


@pytest.mark.parametrize("sets, keys", [
    (["effects.vapour_transport=true"], "process.sublimation_temperature"),  # pinned in the file
    ([*VAPOUR, "material.collapse_temperature=1 degC"], "material.collapse_temperature"),
    ([*VAPOUR, "material.pore_diameter=0 um"], "material.pore_diameter"),
    ([*VAPOUR, "material.tortuosity=0.5"], "material.tortuosity"),
])
def test_bad_combinations_exit_2_with_one_line(sets, keys):
    args = [a for s in sets for a in ("--set", s)]
    r = lyodrum("estimate", str(PAPER), *args)
    assert r.returncode == 2, r.stderr
    lines = r.stderr.strip().splitlines()
    assert len(lines) == 1 and "Traceback" not in r.stderr
    assert str(PAPER) in lines[0] and keys in lines[0]


def test_the_penetration_model_refuses_vapour_transport():
    r = lyodrum("estimate", str(PAPER), "--model", "penetration",
                *[a for s in VAPOUR for a in ("--set", s)])
    assert r.returncode == 2
    assert "effects.vapour_transport" in r.stderr and "--model reduced" in r.stderr
    assert len(r.stderr.strip().splitlines()) == 1


def test_estimate_json_and_summary_carry_the_product_temperature(tmp_path):
    r = lyodrum("estimate", str(SMALL), "--json", *[a for s in (*PATHS, *VAPOUR)
                                                     for a in ("--set", s)])
    assert r.returncode == 0, r.stderr
    block = json.loads(r.stdout)["product_temperature"]
    assert {"max_icy_C", "time_s", "limit_C", "beads_over_limit"} <= set(block)
    assert block["limit_C"] == 0.0 and math.isfinite(block["max_icy_C"])
    line = [ln for ln in r.stderr.splitlines() if ln.startswith("product temperature:")]
    assert len(line) == 1 and "hottest icy bead" in line[0] and "limit 0.0 degC" in line[0]
