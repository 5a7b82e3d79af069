"""DEM hard cases through the command line: each ends in a clear outcome.

Overlapping placements, a bead driven through the wall, a step too large for the stiffness,
a bed that becomes unstable during the run, a very fast drum (Froude > 1: cataracting and
centrifuging), one bead, a drum filled to 60 %. Scenes are the paper scene's text (or --set
overrides of it) on a small drum, mechanics only, with durations of a second at most.
"""
import json
import math
import subprocess
import sys
from pathlib import Path

import numpy as np
import pandas as pd
import pytest
from tests.common import ROOT

PAPER = ROOT / "scenes" / "paper_drum.toml"
SMALL = ["--set", "drum.diameter=40 mm", "--set", "drum.length=20 mm"]
MECH = ["--set", "effects.wall_conduction=false", "--set", "effects.bead_conduction=false",
        "--set", "effects.drying=false"]
R_DRUM, HALF_L, R_BEAD = 0.02, 0.01, 2.5e-3


def lyodrum(*args, timeout=300):
    p = subprocess.run([sys.executable, "-m", "cli", *map(str, args)], capture_output=True,
                       text=True, timeout=timeout, cwd=ROOT)
    return p.returncode, p.stdout, p.stderr


def last_line(err: str) -> str:
    """The last line on stderr (the progress bar redraws with carriage returns)."""
    return err.strip().splitlines()[-1].split("\r")[-1].strip()


def assert_bad_input(rc, err, *words):
    assert rc == 2, err
    assert "Traceback" not in err
    line = last_line(err)
    for w in words:
        assert w in line, (w, line)
    return line


def scene_with_placements(tmp_path, placements, count=None):
    """The paper scene's text with `[[beads.at]]` tables (position, velocity as TOML)."""
    text = PAPER.read_text().replace("count = 500", f"count = {count or len(placements)}")
    for pos, vel in placements:
        text += "\n[[beads.at]]\nposition = [" + ", ".join(f'"{c} mm"' for c in pos) + "]\n"
        if vel is not None:
            text += "velocity = [" + ", ".join(f'"{c} m/s"' for c in vel) + "]\n"
    path = tmp_path / "scene.toml"
    path.write_text(text)
    return path


def final_frame(out: Path) -> pd.DataFrame:
    t = pd.read_parquet(out / "trajectory.parquet")
    return t[t.time_s == t.time_s.max()]


def assert_inside_and_finite(frame: pd.DataFrame):
    xyz = frame[["x_m", "y_m", "z_m"]].to_numpy()
    assert np.isfinite(xyz).all()
    rho = np.hypot(xyz[:, 0], xyz[:, 1])
    # a bead touches the wall with a small overlap, never with its centre beyond it
    assert rho.max() < R_DRUM - 0.5 * R_BEAD
    assert np.abs(xyz[:, 2]).max() < HALF_L - 0.5 * R_BEAD


# ---------------------------------------------------------------- overlapping beads
def test_overlapping_placements_are_refused_naming_both_beads(tmp_path):
    scene = scene_with_placements(tmp_path, [((0, -10, 0), None), ((4, -10, 0), None)])
    rc, out, err = lyodrum("dem", scene, "--out", tmp_path / "o", *SMALL, *MECH,
                           "--duration", "0.1 s")
    assert_bad_input(rc, err, str(scene), "beads.at[0].position", "beads.at[1].position",
                     "overlap")
    assert not (tmp_path / "o" / "summary.json").exists()


# ---------------------------------------------------------------- a bead escaping the drum
def test_a_placement_outside_the_drum_is_refused(tmp_path):
    scene = scene_with_placements(tmp_path, [((0, -19, 0), None)])  # centre 1 mm from the wall
    rc, out, err = lyodrum("dem", scene, "--out", tmp_path / "o", *SMALL, *MECH,
                           "--duration", "0.1 s")
    assert_bad_input(rc, err, "beads.at[0].position", "not inside the drum")


def test_a_bead_too_fast_for_the_soft_contacts_is_refused_before_it_passes_the_wall(tmp_path):
    # 2.5 kPa used modulus: 5 m/s drives the bead 13 mm into the wall (its radius is 2.5 mm);
    # run, it does leave the drum (its centre reaches 1.29 R_drum) and comes back
    scene = scene_with_placements(tmp_path, [((0, 0, 0), (0, -5, 0))])
    rc, out, err = lyodrum("dem", scene, "--out", tmp_path / "o", *SMALL, *MECH,
                           "--set", "dem.stiffness_scaling=1e-7", "--duration", "0.1 s")
    line = assert_bad_input(rc, err, "beads.at[0].velocity", "dem.stiffness_scaling",
                            "more than its radius", "too soft")
    assert "5.9 m/s" in line  # 5 m/s plus a fall across the drum onto the turning wall
    # the same bead at the default stiffness runs and stays inside
    rc, out, err = lyodrum("dem", scene, "--out", tmp_path / "ok", *SMALL, *MECH,
                           "--duration", "0.2 s", "--trajectory-every", "0.1 s")
    assert rc == 0, err
    assert_inside_and_finite(final_frame(tmp_path / "ok"))


def test_a_random_fill_too_soft_for_a_fall_across_the_drum_is_refused(tmp_path):
    # 2.5 kPa: a bead falling across the 120 mm paper drum onto its 6 rpm wall (1.57 m/s)
    # would sink 4.4 mm into it; at 250 kPa (1e-5) it runs
    rc, out, err = lyodrum("dem", PAPER, "--out", tmp_path / "o", *MECH, "--set", "beads.count=30",
                           "--set", "dem.stiffness_scaling=1e-7", "--duration", "0.1 s")
    assert_bad_input(rc, err, "dem.stiffness_scaling", "drum.speed", "1.57 m/s",
                     "more than its radius", "pass through")
    assert not (tmp_path / "o" / "summary.json").exists()


@pytest.mark.parametrize("effects, what", [
    (MECH, "non-finite position at t = "),  # blown up to NaN within a chunk
    ([], "left the drum at t = "),  # the paper's thermal effects on: shorter chunks, caught
])                                  # while the escaped bead is still finite (44.6 mm out)
def test_a_bed_becoming_unstable_during_the_run_stops_with_the_bead_the_time_and_the_cause(
        tmp_path, monkeypatch, capsys, effects, what):
    """The step refusal bypassed (it is the first line of defence): the run itself must then
    notice the broken bed after the chunk it broke in, name the bead, the time and the stable
    step, exit 2 and keep what it computed."""
    import coupling.commands.dem as dem_command
    from cli.main import main

    monkeypatch.setattr(dem_command, "check_time_step", lambda *a, **k: None)
    scene = scene_with_placements(tmp_path, [((0, -10, 0), None), ((6, -10, 0), None),
                                             ((-6, -10, 0), None)])
    out = tmp_path / "o"
    rc = main(["dem", str(scene), "--out", str(out), *SMALL, *effects,
               "--set", "dem.time_step=3e-4 s", "--duration", "0.5 s",
               "--trajectory-every", "0.01 s"])
    err = capsys.readouterr().err
    line = assert_bad_input(rc, err, str(scene), "dem.time_step", "bead 0", what,
                            "stable step ~0.0001 s", "partial summary")
    t_fail = float(line.split("at t = ")[1].split()[0])
    assert 0.0 < t_fail < 0.5
    summary = json.loads((out / "summary.json").read_text())
    assert summary["complete"] is False
    assert summary["failure"] in line
    assert 0 < summary["steps"] < round(0.5 / 3e-4)
    assert not (out / "checkpoint.npz").exists()  # a broken state is not kept to resume from
    frames = pd.read_parquet(out / "trajectory.parquet")
    assert frames.time_s.max() <= t_fail  # the frames before the failure, all of them finite
    assert np.isfinite(frames[["x_m", "y_m", "z_m"]].to_numpy()).all()


# ---------------------------------------------------------------- a step too large
def test_a_time_step_above_the_stable_step_is_refused_naming_it(tmp_path):
    rc, out, err = lyodrum("dem", PAPER, "--out", tmp_path / "o", *SMALL, *MECH,
                           "--set", "beads.count=30", "--set", "dem.time_step=2e-4 s",
                           "--duration", "0.1 s")
    assert_bad_input(rc, err, str(PAPER), "dem.time_step", "0.0002 s",
                            "too large for the contact stiffness", "stable step is ~0.0001 s",
                            "automatic step is 2e-05 s")
    assert len(err.strip().splitlines()) == 1, err  # refused before any work
    assert not (tmp_path / "o" / "summary.json").exists()


def test_a_time_step_between_auto_and_stable_runs_with_a_warning(tmp_path):
    out = tmp_path / "o"
    rc, stdout, err = lyodrum("dem", PAPER, "--out", out, *SMALL, *MECH,
                              "--set", "beads.count=30", "--set", "dem.time_step=6e-5 s",
                              "--duration", "0.2 s", "--trajectory-every", "0.1 s")
    assert rc == 0, err
    assert "warning" in err and "dem.time_step" in err and "above the automatic step" in err
    summary = json.loads((out / "summary.json").read_text())
    assert summary["time_step_s"] == 6e-5 and "time_step_warning" in summary
    assert_inside_and_finite(final_frame(out))


# ---------------------------------------------------------------- a very fast drum
def fast_drum(tmp_path, rpm, name):
    out = tmp_path / name
    rc, stdout, err = lyodrum("dem", PAPER, "--out", out, *SMALL, *MECH,
                              "--set", "beads.count=30", "--set", f"drum.speed={rpm} rpm",
                              "--duration", "1 s", "--trajectory-every", "0.1 s")
    assert rc == 0, err
    summary = json.loads((out / "summary.json").read_text())
    traj = pd.read_parquet(out / "trajectory.parquet")
    omega = rpm * 2 * math.pi / 60
    assert summary["froude_number"] == pytest.approx(omega ** 2 * R_DRUM / 9.81)
    for _, frame in traj.groupby("time_s"):
        assert_inside_and_finite(frame)
    # energy bound: no bead moves faster than the wall plus a free fall across the drum
    speed = np.linalg.norm(traj[["vx_m_per_s", "vy_m_per_s", "vz_m_per_s"]].to_numpy(), axis=1)
    assert speed.max() < omega * R_DRUM + math.sqrt(2 * 9.81 * 2 * R_DRUM)
    return summary


def test_froude_2_cataracts_beads_thrown_over_the_top_of_the_bed(tmp_path):
    s = fast_drum(tmp_path, 300, "fr2")
    assert s["froude_number"] == pytest.approx(2.01, abs=0.01)
    # measured: coordination 0.30, wall fraction 0.25, mean speed 0.13 m/s; the same bed
    # rolling at 6 rpm: 2.63, 0.62, 0.017 m/s
    assert s["coordination_number"] < 1.0  # the bed is thrown apart, no longer a packed heap
    assert s["wall_contact_fraction"] < 0.5  # most beads are in flight, not on the wall
    assert s["mean_speed_m_per_s"] > 0.05  # three times the rolling bed's


def test_froude_22_centrifuges_nearly_every_bead_on_the_wall(tmp_path):
    s = fast_drum(tmp_path, 1000, "fr22")
    # measured 0.99 and 0.006 over 3 s
    assert s["wall_contact_fraction"] > 0.9
    assert s["coordination_number"] < 0.2


# ---------------------------------------------------------------- one bead
def test_one_bead_runs_alone_on_the_wall(tmp_path):
    out = tmp_path / "one"
    rc, stdout, err = lyodrum("dem", PAPER, "--out", out, *SMALL, *MECH,
                              "--set", "beads.count=1", "--set", "drum.speed=30 rpm",
                              "--duration", "1 s", "--trajectory-every", "0.1 s", "--json")
    assert rc == 0, err
    assert "Traceback" not in err
    s = json.loads(stdout)
    assert s["beads"] == 1 and s["complete"] is True
    assert s["coordination_number"] == 0.0
    assert s["wall_contact_fraction"] == 1.0  # it rolls on the cylinder the whole window
    traj = pd.read_parquet(out / "trajectory.parquet")
    assert traj.bead.unique().tolist() == [0]
    assert_inside_and_finite(traj)
    # at Froude 0.02 it rocks in the lower half (measured: up to 0.073 m/s, the wall 0.063 m/s)
    assert traj.y_m.max() < 0.0
    speed = np.linalg.norm(traj[["vx_m_per_s", "vy_m_per_s", "vz_m_per_s"]].to_numpy(), axis=1)
    assert speed.max() < math.pi * R_DRUM + math.sqrt(2 * 9.81 * R_DRUM)  # wall + fall to the axis


# ---------------------------------------------------------------- a drum filled to 60 %
def test_a_drum_filled_to_60_percent_by_its_settled_bed_is_poured_in_stages(tmp_path):
    """138 beads are 36 % of the small drum's volume, a settled bed filling ~60 % of it. One
    random insertion places 95 of them; the rest go in stages above the settled bed (4 stages
    in all, measured), and the run starts from the settled full bed."""
    out = tmp_path / "o"
    rc, stdout, err = lyodrum("dem", PAPER, "--out", out, *SMALL, *MECH, "--set", "beads.count=138",
                              "--duration", "0.2 s", "--trajectory-every", "0.1 s")
    assert rc == 0, err
    s = json.loads((out / "summary.json").read_text())
    assert s["beads"] == 138 and s["complete"] is True
    assert "stages above the settled bed" in s["filling"]["filling"]
    assert s["filling"]["settled"] is True
    traj = pd.read_parquet(out / "trajectory.parquet")
    assert traj.bead.nunique() == 138
    for _, frame in traj.groupby("time_s"):
        assert_inside_and_finite(frame)
    assert s["coordination_number"] > 3.0  # a packed bed (measured 4.15), not a loose heap
    # the settled bed reaches above the axis: the drum is more than half full
    assert traj[traj.time_s == 0].y_m.max() > 0.0


@pytest.mark.parametrize("count, percent, words", [
    (230, 60, ["only 156 of 230 beads fit", "in 7 stages", "holds here (41 %)"]),
    (300, 78, []),  # the loader's limit is random close packing, 64 %
])
def test_a_drum_filled_to_60_percent_by_the_beads_themselves_is_refused(tmp_path, count,
                                                                        percent, words):
    """230 beads are 60 % of the small drum's volume: below random close packing, so the scene
    loads, but no poured bed holds them (measured: 156, 41 %): exit 2 naming the count and
    the drum, after the stages, never a hang."""
    phi = count * 4 / 3 * math.pi * R_BEAD ** 3 / (math.pi * R_DRUM ** 2 * 2 * HALF_L)
    assert round(100 * phi) == percent
    rc, out, err = lyodrum("dem", PAPER, "--out", tmp_path / "o", *SMALL, *MECH,
                           "--set", f"beads.count={count}", "--duration", "0.1 s", timeout=120)
    line = assert_bad_input(rc, err, str(PAPER), "beads.count", "drum.diameter", "drum.length",
                            *words)
    if count == 230:
        assert f"{percent} % of the drum volume" in line
    else:
        assert "random close packing" in line
    assert not (tmp_path / "o" / "summary.json").exists()


def test_a_bidisperse_bed_runs_in_dem_with_each_beads_diameter_in_its_outputs(tmp_path):
    """The shipped bidisperse scene on the small drum, mechanics only: the summary states the
    drawn sizes and the smallest bead's step, the trajectory carries diameter_m (3 and 5 mm,
    half each), and no bead overlaps another by more than a sliver of the smaller radius."""
    out = tmp_path / "dem"
    scene = ROOT / "scenes" / "bidisperse.toml"
    rc, stdout, err = lyodrum("dem", scene, "--out", out, "--duration", "0.2 s",
                              "--trajectory-every", "0.1 s", "--json", *SMALL, *MECH,
                              "--set", "beads.count=30")
    assert rc == 0, err
    s = json.loads(stdout)
    assert s["bead_sizes"]["diameter_min_m"] == 0.003 and s["bead_sizes"]["diameter_max_m"] == 0.005
    from coupling.scene.load import load
    from dem.params import MechParams

    small = load(scene, [*SMALL[1::2], "beads.diameter=3 mm"])  # one size: 3 mm beads
    assert s["time_step_s"] == pytest.approx(MechParams.from_scene(small).dt, rel=1e-12)
    t = pd.read_parquet(out / "trajectory.parquet")
    last = t[t["time_s"] == t["time_s"].max()].sort_values("bead")
    assert sorted(np.unique(last["diameter_m"], return_counts=True)[1]) == [15, 15]
    x = last[["x_m", "y_m", "z_m"]].to_numpy()
    r = 0.5 * last["diameter_m"].to_numpy()
    gap = np.linalg.norm(x[:, None] - x[None], axis=2) - (r[:, None] + r[None]) + np.eye(len(r))
    assert gap.min() > -0.02 * r.min()
    # the reduced model needs the distribution's statistics per size class: named, one line
    rc, _, err = lyodrum("estimate", scene, "--json")
    assert rc == 2 and "per size class" in err and len(err.strip().splitlines()) == 1
