"""Ctrl-C during a long `lyodrum estimate`: the outputs hold what was computed
so far, the command says where they are and that they are partial, and exits 130.

The paper scene with 20,000 beads per replicate (8 replicates) integrates for tens of seconds;
SIGINT goes in 0.7 s after the progress bar first shows (it shows after 3 s of integrating),
i.e. while the compiled kernel runs: the ensemble stops at the end of that chunk.
"""
import json
import signal
import subprocess
import sys
import time

import pandas as pd
from tests.common import ROOT

PAPER = ROOT / "scenes" / "paper_drum.toml"
DURATION_S = 400 * 3600.0  # process.duration of the paper scene


def test_ctrl_c_during_a_long_estimate_keeps_the_partial_outputs_and_says_where(tmp_path):
    ts, beads = tmp_path / "ts.parquet", tmp_path / "beads.parquet"
    argv = [sys.executable, "-m", "cli", "estimate", str(PAPER), "--set", "reduced.beads=20000",
            "--timeseries", str(ts), "--beads-out", str(beads), "--json"]
    proc = subprocess.Popen(argv, stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True,
                            cwd=ROOT,
                            preexec_fn=lambda: signal.signal(signal.SIGINT, signal.SIG_DFL))
    seen = ""
    deadline = time.time() + 180
    while "process time" not in seen and time.time() < deadline:
        c = proc.stderr.read(1)
        if not c:
            break
        seen += c
    assert "process time" in seen, seen  # the bar: the integration is under way
    time.sleep(0.7)
    proc.send_signal(signal.SIGINT)
    out, err = proc.communicate(timeout=120)
    err = seen + err
    assert "Traceback" not in out + err
    assert proc.returncode == 130, err
    lines = [ln.split("\r")[-1].strip() for ln in err.strip().splitlines()]
    assert lines[-1] == "interrupted: the outputs above hold what was computed so far", err
    assert f"wrote {ts}" in err and f"wrote {beads}" in err  # says where
    summary = json.loads(out)
    assert summary["drying_end_s"] is None
    assert summary["reason"] == "interrupted before every bead was dry"
    # the partial outputs are whole tables up to the interruption, not the full duration
    table = pd.read_parquet(ts)
    assert 1 < len(table) and 0.0 < table["time_s"].iloc[-1] < DURATION_S
    assert table["X_mean"].is_monotonic_decreasing and table["X_mean"].iloc[-1] < 0.33
    per_bead = pd.read_parquet(beads)
    assert len(per_bead) == 8 * 20000  # every bead of every replicate, dry or not


def test_ctrl_c_landing_in_the_progress_bar_still_keeps_the_partial_outputs(tmp_path,
                                                                            monkeypatch, capsys):
    import coupling.commands.estimate as estimate_command
    from cli.main import main

    class BarInterruptedAtItsFirstUpdate(estimate_command._ProcessBar):
        calls = 0

        def update(self, done_s, total):
            type(self).calls += 1
            if self.calls == 1:
                raise KeyboardInterrupt
            super().update(done_s, total)

    monkeypatch.setattr(estimate_command, "_ProcessBar", BarInterruptedAtItsFirstUpdate)
    ts = tmp_path / "ts.parquet"
    rc = main(["estimate", str(PAPER), "--timeseries", str(ts)])
    err = capsys.readouterr().err
    assert rc == 130
    assert err.strip().splitlines()[-1] == ("interrupted: the outputs above hold what was "
                                            "computed so far")
    assert ts.exists()
