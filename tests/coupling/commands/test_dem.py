"""`lyodrum dem` end to end on a small drum: checkpoints, --resume, Ctrl-C, --json, recording."""
import json
import signal
import subprocess
import sys
import time
from pathlib import Path

import numpy as np
import pytest

from tests.common import PAPER, SMALL_BED, set_options

SCENE = PAPER
SMALL = set_options(SMALL_BED)
# mechanics only (the interruption tests keep the paper's thermal effects on)
MECH = ["--set", "effects.wall_conduction=false", "--set", "effects.bead_conduction=false",
        "--set", "effects.drying=false"]


def lyodrum(*args, **kw):
    # SIGINT as a terminal gives it: a test runner's worker may ignore it, and an ignored
    # SIGINT is inherited (and, rightly, kept by lyodrum, as for a background job)
    return subprocess.Popen([sys.executable, "-m", "cli", *args], stdout=subprocess.PIPE,
                            stderr=subprocess.PIPE, text=True,
                            preexec_fn=lambda: signal.signal(signal.SIGINT, signal.SIG_DFL), **kw)


def run_ok(*args):
    p = lyodrum(*args)
    out, err = p.communicate(timeout=300)
    return p.returncode, out, err


def final_state(directory):
    from dem.checkpoint import read_checkpoint

    return read_checkpoint(Path(directory) / "checkpoint.npz")


def assert_same_state(a, b):
    assert a["step"] == b["step"]
    assert a["state"].keys() == b["state"].keys()
    for k in a["state"]:
        np.testing.assert_array_equal(np.asarray(a["state"][k]), np.asarray(b["state"][k]), err_msg=k)


STAT_KEYS = ("steps", "coordination_number", "wall_contact_fraction", "angle_of_repose_deg",
             "wall_episodes_s", "wall_gaps_s", "wall_force_N", "pair_force_N", "statistics_window")


COMMON = ["dem", str(SCENE), *SMALL, "--duration", "4s", "--checkpoint-every", "0.25s"]


@pytest.fixture(scope="module")
def reference_run(tmp_path_factory):
    """The uninterrupted run, shared by the interruption tests."""
    ref = tmp_path_factory.mktemp("ref")
    rc, out, err = run_ok(*COMMON, "--out", str(ref))
    assert rc == 0, err
    return ref


def _stepping(cut) -> bool:
    try:
        return final_state(cut)["step"] > 0
    except Exception:  # not written yet (the reader refuses a missing or foreign file)
        return False


def interrupt_and_resume(tmp_path, sig, ref, extra=()):
    common = COMMON + list(extra)
    cut = tmp_path / "cut"
    p = lyodrum(*common, "--out", str(cut))
    deadline = time.time() + 120
    # a checkpoint past step 0: the kernel is compiled (or loaded) and stepping, ~3 s of the
    # 4 s run still ahead, so the signal lands between chunks of the run, not after it
    while p.poll() is None and time.time() < deadline and not _stepping(cut):
        time.sleep(0.02)
    assert p.poll() is None, "the run ended before it could be interrupted"
    p.send_signal(sig)
    out, err = p.communicate(timeout=120)
    return common, ref, cut, p.returncode, err


def test_sigkill_then_resume_ends_bit_for_bit_in_the_uninterrupted_state(tmp_path, reference_run):
    common, ref, cut, rc, err = interrupt_and_resume(tmp_path, signal.SIGKILL, reference_run)
    assert rc == -signal.SIGKILL
    interrupted_at = final_state(cut)["step"]
    rc, out, err = run_ok(*common, "--out", str(cut), "--resume")
    assert rc == 0, err
    assert "resuming" in err
    a, b = final_state(ref), final_state(cut)
    assert interrupted_at < a["step"]
    assert_same_state(a, b)
    sa, sb = (json.loads((d / "summary.json").read_text()) for d in (ref, cut))
    for k in STAT_KEYS:
        assert sa[k] == sb[k], k
    assert sb["resumed_from_step"] == interrupted_at
    # the thermal part (the paper's effects are on) continues bit for bit too
    import pandas as pd
    assert sa["energy_closure"] == sb["energy_closure"]
    pd.testing.assert_frame_equal(pd.read_parquet(ref / "timeseries.parquet"),
                                  pd.read_parquet(cut / "timeseries.parquet"))
    pd.testing.assert_frame_equal(pd.read_parquet(ref / "beads.parquet"),
                                  pd.read_parquet(cut / "beads.parquet"))


def recorded_frames(rrd):
    """Distinct sim_time values per entity (chunks may be split and re-ordered on reading)."""
    from rerun.chunk import RrdReader
    times = {}
    for chunk in RrdReader(str(rrd)).stream().collect().stream().to_chunks():
        if not chunk.is_static:
            rb = chunk.to_record_batch()
            if "sim_time" in rb.schema.names:  # the time series are on process_time only
                times.setdefault(chunk.entity_path, set()).update(rb.column("sim_time").to_pylist())
    return {k: len(v) for k, v in times.items()}


def test_ctrl_c_writes_partial_summary_and_checkpoint_then_resumes(tmp_path, reference_run):
    rrd = tmp_path / "cut.rrd"
    common, ref, cut, rc, err = interrupt_and_resume(tmp_path, signal.SIGINT, reference_run,
                                                     ["--record", str(rrd)])
    assert rc == 130, err
    assert 0 < recorded_frames(rrd)["/world/beads"] < 101  # the partial recording is complete
    assert "checkpoint" in err and "--resume" in err
    partial = json.loads((cut / "summary.json").read_text())
    assert partial["complete"] is False
    assert partial["steps"] == final_state(cut)["step"]
    rc, out, err = run_ok(*common, "--out", str(cut), "--resume")
    assert rc == 0, err
    assert_same_state(final_state(ref), final_state(cut))
    # the resumed run's recording holds every frame of the run (0 to 4 s every 0.04 s)
    assert recorded_frames(rrd)["/world/beads"] == 101


def test_sigterm_is_ctrl_c_partial_summary_checkpoint_and_resume(tmp_path, reference_run):
    """A batch scheduler's SIGTERM ends the run as Ctrl-C does (issue 21 item 4)."""
    common, ref, cut, rc, err = interrupt_and_resume(tmp_path, signal.SIGTERM, reference_run)
    assert rc == 130, err
    assert "interrupted (SIGTERM)" in err and "--resume" in err
    assert json.loads((cut / "summary.json").read_text())["complete"] is False
    rc, out, err = run_ok(*common, "--out", str(cut), "--resume")
    assert rc == 0, err
    assert_same_state(final_state(ref), final_state(cut))


def test_resume_refuses_other_settings_and_starts_afresh_without_checkpoint(tmp_path):
    d = tmp_path / "run"
    base = ["dem", str(SCENE), *SMALL, *MECH, "--out", str(d), "--checkpoint-every", "0.1s"]
    rc, out, err = run_ok(*base, "--duration", "0.2s", "--resume", "--json")
    assert rc == 0, err
    assert "no checkpoint" in err and "starting afresh" in err
    summary = json.loads(out)  # stdout is exactly one JSON object
    assert summary["steps"] == round(0.2 / summary["time_step_s"])
    for key in ("steps", "time_step_s", "particle_steps_per_s", "coordination_number",
                "wall_contact_fraction", "angle_of_repose_deg", "effects", "thermal_time_scaling"):
        assert key in summary
    rc, out, err = run_ok(*base, "--duration", "0.3s", "--resume")
    assert rc == 2 and "duration_s" in err and len(err.strip().splitlines()) == 1
    rc, out, err = run_ok(*base, "--duration", "0.2s", "--resume", "--set", "beads.friction=0.3")
    assert rc == 2 and "scene_digest" in err


def test_recording_of_a_dem_run_has_the_frames(tmp_path):
    rrd = tmp_path / "r.rrd"
    rc, out, err = run_ok("dem", str(SCENE), *SMALL, *MECH, "--out", str(tmp_path / "o"), "--duration",
                          "0.4s", "--record", str(rrd), "--trajectory-every", "0.1s")
    assert rc == 0, err
    import pandas as pd
    traj = pd.read_parquet(tmp_path / "o" / "trajectory.parquet")
    assert list(traj.columns) == ["time_s", "bead", "x_m", "y_m", "z_m", "vx_m_per_s",
                                  "vy_m_per_s", "vz_m_per_s", "T_C", "X"]
    assert len(traj) == 5 * 40 and np.allclose(sorted(set(traj.time_s)), [0, 0.1, 0.2, 0.3, 0.4],
                                                atol=1e-4)
    rows = recorded_frames(rrd)
    # frames every 0.04 s from t = 0 to 0.4 s inclusive
    assert rows["/world/beads"] == 11 and rows["/world/drum"] == 11


def test_warmup_window_rule():
    from coupling.dem_run.setup import warmup_window
    from coupling.scene.load import load
    paper = load(SCENE)  # 6 rpm: one revolution is 10 s
    assert warmup_window(paper, 30.0)[0] == pytest.approx(20.0)  # the anchor's protocol
    w, rule = warmup_window(paper, 10.0)
    assert w == pytest.approx(5.0) and "first half" in rule
    assert warmup_window(load(SCENE, ["drum.speed=0 rpm"]), 10.0)[0] == 0.0
