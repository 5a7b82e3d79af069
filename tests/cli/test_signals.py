"""SIGINT and SIGTERM in every command (issue 21 item 4): exit 130, what was computed kept and
said, also when the signal lands while a compiled kernel runs (it used to end in "internal
error: SystemError: CPUDispatcher(...) returned a result with an exception set", exit 1).

Each test starts the command in a subprocess, waits until its output shows that the work is
under way (a progress bar past its first chunks, a stage's line), then sends the signal once.
No timing is asserted. The SIGINT cases of `estimate`, `dem` and `sweep` are in
test_interrupt_estimate.py, test_commands_dem.py and test_sweep.py; their SIGTERM cases here.
"""
from __future__ import annotations

import json
import os
import re
import signal
import subprocess
import sys
import time
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[2]
PAPER = ROOT / "scenes" / "paper_drum.toml"
SMALL_SCENE = ROOT / "scenes" / "validate_small.toml"
SMALL = ["--set", "drum.diameter=40 mm", "--set", "drum.length=20 mm", "--set", "beads.count=30"]
BOTH = [pytest.param(signal.SIGINT, id="SIGINT"), pytest.param(signal.SIGTERM, id="SIGTERM")]


def start(*args, **kw):
    # SIGINT at its default: a suite started as a background job inherits it ignored
    return subprocess.Popen([sys.executable, "-m", "cli", *map(str, args)], cwd=ROOT,
                            stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True,
                            preexec_fn=lambda: signal.signal(signal.SIGINT, signal.SIG_DFL),
                            **kw)


def wait_for(proc, pattern: str, timeout: float = 600.0) -> str:
    """Read stderr until `pattern` (a regex) shows; returns what was read."""
    seen, deadline = "", time.monotonic() + timeout
    while not re.search(pattern, seen):
        assert proc.poll() is None and time.monotonic() < deadline, seen[-2000:]
        c = proc.stderr.read(1)
        if not c:
            break
        seen += c
    assert re.search(pattern, seen), seen[-2000:]
    return seen


def interrupt(proc, sig, seen: str):
    proc.send_signal(sig)
    out, err = proc.communicate(timeout=300)
    err = seen + err
    assert "Traceback" not in out + err and "internal error" not in err, err[-3000:]
    assert proc.returncode == 130, err[-3000:]
    return out, err


def last_lines(err: str, n: int = 3) -> list[str]:
    """The last lines on stderr without the scene's warnings (printed after the run)."""
    lines = [ln.split("\r")[-1].strip() for ln in err.strip().splitlines()]
    return [ln for ln in lines if ": warning: " not in ln][-n:]


@pytest.mark.parametrize("sig", BOTH)
def test_calibrate_keeps_the_window_sampled_so_far_beside_its_output(tmp_path, sig):
    from coupling.statistics.file import read_statistics

    out = tmp_path / "s.stats.json"
    proc = start("calibrate", PAPER, *SMALL, "--out", out, "--duration", "600 s")
    # the bar past half a simulated second: the kernels run and the window has frames
    seen = wait_for(proc, r"t=(0\.[5-9]|[1-9][0-9]*\.)[0-9]* s sim")
    _, err = interrupt(proc, sig, seen)
    partial = tmp_path / "s.stats.partial.json"
    assert f"statistics of the window sampled so far are in {partial}" in last_lines(err)[-1]
    assert not out.exists()
    stats = read_statistics(partial)
    cut = stats.provenance["interrupted"]
    assert 0.0 < cut["at_s"] < 600.0 and stats.window_s > 0.0


@pytest.mark.parametrize("sig", BOTH)
def test_validate_stops_and_says_where(tmp_path, sig):
    # other mechanics than the shipped statistics' (90 beads, not 100), so that validate calibrates
    proc = start("validate", SMALL_SCENE, "--set", "beads.count=90", "--json")
    seen = wait_for(proc, r"validate: calibrating[\s\S]*steps/s")  # inside the DEM kernels
    out, err = interrupt(proc, sig, seen)
    assert out == ""
    assert last_lines(err)[-1].startswith("interrupted during: calibrating the contact statistics")


def test_validate_with_resume_keeps_each_running_seed_checkpoint(tmp_path):
    """SIGTERM while the DEM seeds run side by side: the parent sets the workers' stop event,
    each saves its checkpoint between two chunks, and the command says where they are."""
    from coupling.studies import seed_pool
    from dem.checkpoint import read_checkpoint

    if seed_pool.cores() < 2:
        pytest.skip("one core: no seed pool")
    store = tmp_path / "ladder"
    proc = start("validate", SMALL_SCENE, "--statistics", ROOT / "scenes" /
                 "validate_small.stats.json", "--scaling", "12800", "--seeds", "2",
                 "--resume", store)
    seen = wait_for(proc, r"side by side on 2 cores")
    deadline = time.monotonic() + 600.0
    while len(list(store.glob("S12800/seed*/checkpoint.npz"))) < 2:  # both past their warm-up
        assert proc.poll() is None and time.monotonic() < deadline
        time.sleep(0.5)
    _, err = interrupt(proc, signal.SIGTERM, seen)
    assert "checkpoints beside them: rerun the same command to continue" in last_lines(err)[-1]
    for seed in (1001, 2001):
        folder = store / "S12800" / f"seed{seed}"
        assert not (folder / "summary.json").exists()
        assert read_checkpoint(folder / "checkpoint.npz")["step"] > 0


@pytest.mark.parametrize("sig", BOTH)
def test_accuracy_keeps_the_rows_finished_so_far(tmp_path, sig):
    table = tmp_path / "rows.csv"
    proc = start("accuracy", PAPER, "--json", "--out", table)
    seen = wait_for(proc, r"accuracy: reduced\.beads = \d+ \(estimated")  # after the pilot
    out, err = interrupt(proc, sig, seen)
    result = json.loads(out)
    assert result["interrupted"] is True
    assert re.match(r"interrupted: the \d+ rows above are the settings finished so far",
                    last_lines(err)[-1])
    assert table.exists()


def test_estimate_on_sigterm_keeps_the_partial_outputs(tmp_path):
    ts = tmp_path / "ts.parquet"
    proc = start("estimate", PAPER, "--set", "reduced.beads=20000", "--timeseries", ts, "--json")
    seen = wait_for(proc, r"\| *[0-9.]+/[0-9.]+ h process time")
    out, err = interrupt(proc, signal.SIGTERM, seen)
    assert last_lines(err)[-1] == "interrupted: the outputs above hold what was computed so far"
    assert json.loads(out)["interrupted"] is True and ts.exists()


def test_sweep_on_sigterm_keeps_the_finished_points(tmp_path):
    """A batch scheduler's SIGTERM goes to the sweep's own process (not its group)."""
    from coupling.output.tables import read_table

    out = tmp_path / "sweep.parquet"
    values = ",".join(f"{t} degC" for t in range(10, 90, 5))
    proc = start("sweep", PAPER, "--set", "reduced.replicates=2", "--set",
                 "reduced.contacts.model=constant", "--set", "beads.count=50", "--set",
                 f"drum.wall_temperature={values}", "--workers", "1", "--out", out, "--json",
                 start_new_session=True)
    try:
        deadline = time.monotonic() + 300
        while not out.exists():
            assert proc.poll() is None and time.monotonic() < deadline
            time.sleep(0.05)
        stdout, err = interrupt(proc, signal.SIGTERM, "")
    finally:
        if proc.poll() is None:
            os.killpg(proc.pid, signal.SIGKILL)
    info = json.loads(stdout)
    assert info["interrupted"] is True and 1 <= len(read_table(out)) < 16


def test_sigterm_is_handled_as_ctrl_c_in_process(monkeypatch):
    """Outside a deferred block the handler raises KeyboardInterrupt at once; inside one it
    only sets the flag that the chunked loops poll."""
    from coupling import interrupts

    old = {s: signal.getsignal(s) for s in interrupts.SIGNALS}
    try:
        interrupts.reset()
        interrupts.install()
        with pytest.raises(KeyboardInterrupt):
            os.kill(os.getpid(), signal.SIGTERM)
            time.sleep(1)
        interrupts.reset()
        with interrupts.deferred():
            os.kill(os.getpid(), signal.SIGTERM)
            time.sleep(0.1)
            assert interrupts.requested()
        with pytest.raises(KeyboardInterrupt):
            interrupts.check()
    finally:
        interrupts.reset()
        for s, h in old.items():
            signal.signal(s, h)


def test_an_interrupt_that_reached_a_compiled_call_still_exits_130(monkeypatch, capsys):
    """numba turns a KeyboardInterrupt raised inside its dispatcher into a SystemError."""
    import coupling.run as run_module
    from cli.main import main

    def dispatch(command, args):
        try:
            raise KeyboardInterrupt
        except KeyboardInterrupt:
            raise SystemError("CPUDispatcher(<function step>) returned a result with an "
                              "exception set")

    monkeypatch.setattr(run_module, "dispatch", dispatch)
    assert main(["estimate", str(PAPER)]) == 130
    assert capsys.readouterr().err == "interrupted\n"
