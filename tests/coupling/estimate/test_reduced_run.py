"""The reduced model with the gas gap and radiation on a calibrated scene: switched
off it computes exactly the paper's paths; switched on, the ledger closes and the
invariants hold in every mode, the walk and the gamma draw agree at S = 1; statistics without
the paths' geometry, or recorded at another cut-off, are refused with a clear line."""
import json
import subprocess
import sys
from dataclasses import replace

import numpy as np
import pytest

from coupling.estimate.reduced_run import run_reduced
from coupling.scene.load import load
from coupling.statistics.file import read_statistics, write_statistics
from tests.common import ROOT

SMALL = ROOT / "scenes" / "validate_small.toml"
GAS, RAD = "effects.gas_conduction=true", "effects.radiation=true"


def scene(*sets, replicates=2):
    sc = load(SMALL, list(sets))
    return replace(sc, reduced=replace(sc.reduced, replicates=replicates))


# Provenance: commit 0b84df0 (before the reduced model had these paths), the shipped
# scenes/validate_small.stats.json of then, 2 replicates; the drying ends [s] it printed. The
# renewal modes (S = 1, exact, coarse) are those of issue 18's step (by accuracy, no longer
# capped by the output interval; were 359993.09450937517, 363921.07358665916,
# 363722.4213949678 with the step capped at process.duration / 1000), printed by
# `run_reduced(scene(), S=S, force_mode=mode).summary["drying_end_s"]` on branch h18.
BEFORE = {(1.0, None): 360469.2437088316, (100.0, "exact"): 365504.83940539206,
          (100.0, "replay"): 365283.32315819035, (100.0, "coarse"): 362417.4206007287}


@pytest.mark.parametrize("S, mode", list(BEFORE))
def test_switched_off_the_results_are_those_of_before(S, mode):
    out = run_reduced(scene(), S=S, **({} if mode is None else {"force_mode": mode}))
    # the replay's step is the recorded frame, unchanged; its crossing times are formed from
    # (row * stride + k) dt with another row stride now, which rounds in the last bit
    rel = 1e-12 if mode == "replay" else 0.0
    assert out.summary["drying_end_s"] == pytest.approx(BEFORE[(S, mode)], rel=rel, abs=0.0)


@pytest.mark.parametrize("mode", ["replay", "exact", "coarse"])
def test_every_path_on_ledger_and_invariants_in_every_mode(mode):
    sc = scene(GAS, RAD)
    out = run_reduced(sc, S=100.0, force_mode=mode)
    s, ts = out.summary, out.ts
    assert s["solver_mode"] == mode and s["wet_beads"] == 0
    assert s["energy_closure"] < 1e-10
    T0, Tw = sc.beads.initial_temperature - 273.15, sc.drum.wall_temperature - 273.15
    assert ts["T_min_C"].min() >= T0 - 1e-9 and ts["T_max_C"].max() <= Tw + 1e-9
    assert np.all(np.diff(ts["X_mean"]) <= 1e-15)  # water never returns
    # the paths are 10-100 times the contact: drying in hours, not days (the contact-only end
    # of the same scene, S and mode is BEFORE's, which test_switched_off_... pins exactly)
    contact = BEFORE[(100.0, mode)]
    assert s["drying_end_s"] < 0.05 * contact


def test_walk_and_gamma_draw_agree_at_S_1():
    """Both from the same recorded series: the gamma draw keeps the mean and variance of the
    combined exposure, so the batch ends differ by its shape only (measured 0.2 %)."""
    sc = scene(GAS, RAD)
    walk = run_reduced(sc, force_mode="exact").summary
    draw = run_reduced(sc, force_mode="coarse").summary
    for key in ("drying_end_s", "primary_drying_end_s"):
        assert draw[key] == pytest.approx(walk[key], rel=0.02), key


def _estimate(scene_path, *sets):
    argv = [sys.executable, "-m", "cli", "estimate", str(scene_path), "--json"]
    for s in sets:
        argv += ["--set", s]
    return subprocess.run(argv, capture_output=True, text=True, cwd=ROOT)


NO_IMPACTS = {"wall_impacts": None, "pair_impacts": None}  # the network's run records


@pytest.mark.parametrize("strip, effect", [({"paths": None, **NO_IMPACTS}, GAS),
                                           (NO_IMPACTS, "effects.collisional_conduction=true")])
def test_statistics_without_the_paths_geometry_are_refused(tmp_path, strip, effect):
    stats = read_statistics(ROOT / "scenes" / "validate_small.stats.json")
    old = replace(stats, network=replace(stats.network, **strip))
    path = write_statistics(old, tmp_path / "old.stats.json")
    text = SMALL.read_text()
    sc = tmp_path / "s.toml"
    sc.write_text(text.replace('statistics = "validate_small.stats.json"',
                               f'statistics = "{path}"'))
    assert f'"{path}"' in sc.read_text()
    ok = _estimate(sc)  # the paper's paths need none of it
    assert ok.returncode == 0, ok.stderr
    bad = _estimate(sc, effect)
    assert bad.returncode == 2 and "Traceback" not in bad.stderr
    line = bad.stderr.strip().splitlines()
    assert len(line) == 1 and str(path) in line[0] and "recalibrate" in line[0]


def test_another_cutoff_than_the_calibrated_one_is_refused():
    r = _estimate(SMALL, GAS, "process.gas.cutoff=0.3 mm")
    assert r.returncode == 2 and "Traceback" not in r.stderr
    line = r.stderr.strip()
    assert "process.gas.cutoff" in line and "0.5 mm" in line and "recalibrate" in line
    ok = _estimate(SMALL, GAS)
    assert ok.returncode == 0, ok.stderr
    summary = json.loads(ok.stdout)
    assert "gas_conduction" in summary["effects"] and summary["drying_end_s"] > 0
