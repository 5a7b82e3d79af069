"""The command line's own behaviour: options of every command (docs/commands.md table), dispatch
to `coupling.commands.<cmd>.run(scene, args)` after the scene is loaded, exit statuses and
the streams (one-line errors, internal-error report, Ctrl-C), and a start-up free of numba."""
from __future__ import annotations

import json
import re
import subprocess
import sys
import types
from pathlib import Path

import pytest

from cli.main import build_parser, main
from coupling import run as run_module
from coupling.errors import InputError
from coupling.scene.settings import Scene
from tests.common import ROOT

PAPER = str(ROOT / "scenes" / "paper_drum.toml")


def parse(*argv):
    return build_parser().parse_args(list(argv))


def test_every_command_takes_its_interface_options():
    a = parse("estimate", PAPER, "--json", "--timeseries", "t.csv", "--beads-out", "b.parquet", "--every", "1 h",
              "--record", "r.rrd", "--plot", "p.png", "--model", "penetration", "--set", "beads.count=1")
    assert (a.command, a.scene, a.json, a.timeseries, a.beads_out, a.every, a.record, a.plot, a.model, a.set) == (
        "estimate", PAPER, True, "t.csv", "b.parquet", "1 h", "r.rrd", "p.png", "penetration", ["beads.count=1"])
    a = parse("dem", PAPER, "--out", "d", "--duration", "10 s", "--json", "--trajectory-every", "1 s",
              "--record", "r.rrd", "--checkpoint-every", "5 s", "--resume", "--color", "X")
    assert (a.out, a.duration, a.trajectory_every, a.checkpoint_every, a.resume, a.color) == (
        "d", "10 s", "1 s", "5 s", True, "X")
    a = parse("calibrate", PAPER, "--out", "f.stats.json", "--duration", "20 s")
    assert (a.out, a.duration, a.set) == ("f.stats.json", "20 s", [])
    a = parse("validate", PAPER, "--json", "--budget", "10 min", "--record", "v.rrd", "--plot", "v.png")
    assert (a.budget, a.record, a.plot) == ("10 min", "v.rrd", "v.png")
    a = parse("accuracy", PAPER, "--json", "--budget", "1 h", "--plot", "a.png", "--out", "a.csv")
    assert (a.budget, a.plot, a.out) == ("1 h", "a.png", "a.csv")
    a = parse("sweep", PAPER, "--set", "drum.speed=3 rpm,6 rpm", "--set", "beads.count=100,500",
              "--scheduler", "tcp://127.0.0.1:8786", "--out", "s.parquet", "--workers", "2", "--plot", "s.png",
              "--calibrate")
    assert (a.set, a.scheduler, a.out, a.workers, a.plot, a.calibrate) == (
        ["drum.speed=3 rpm,6 rpm", "beads.count=100,500"], "tcp://127.0.0.1:8786", "s.parquet", 2, "s.png", True)
    a = parse("replay", "f.rrd", "--web")
    assert (a.file, a.web) == ("f.rrd", True)
    # defaults the command modules rely on
    a = parse("estimate", PAPER)
    assert (a.json, a.model, a.every, a.set) == (False, "reduced", None, [])
    assert parse("dem", PAPER, "--out", "d").color == "T"


@pytest.fixture
def fake_command(monkeypatch):
    """Replace the command modules by one that records what it is given."""
    calls = []

    def run(scene, args):
        calls.append((scene, args))
        if getattr(args, "json", False):
            print(json.dumps({"ok": True, "n": scene.beads.count if scene else None}))
        print("a note for the user", file=sys.stderr)
        return 0

    monkeypatch.setattr(run_module, "_command_module", lambda command: types.SimpleNamespace(run=run))
    return calls


def test_dispatch_loads_the_scene_and_converts_durations(fake_command):
    assert main(["dem", PAPER, "--out", "d", "--duration", "2 h", "--checkpoint-every", "90s",
                 "--set", "beads.count=7", "--set", "drum.speed=3 rpm"]) == 0
    (scene, args), = fake_command
    assert isinstance(scene, Scene)
    assert scene.beads.count == 7 and scene.overrides == ("beads.count=7", "drum.speed=3 rpm")
    assert args.duration == 7200.0 and args.checkpoint_every == 90.0 and args.trajectory_every is None


def test_json_stdout_holds_only_the_command_object(fake_command, capsys):
    assert main(["validate", PAPER, "--json", "--budget", "1 min"]) == 0
    out, err = capsys.readouterr()
    assert json.loads(out) == {"ok": True, "n": 500}
    assert "a note for the user" in err


def test_sweep_keeps_value_lists_and_replay_gets_no_scene(fake_command, tmp_path):
    assert main(["sweep", PAPER, "--out", str(tmp_path / "s.csv"), "--set", "drum.speed=3 rpm,6 rpm"]) == 0
    rec = tmp_path / "x.rrd"
    rec.write_bytes(b"")
    assert main(["replay", str(rec)]) == 0
    (sweep_scene, sweep_args), (replay_scene, replay_args) = fake_command
    assert sweep_scene.overrides == () and sweep_args.set == ["drum.speed=3 rpm,6 rpm"]
    assert replay_scene is None and replay_args.file == str(rec)


def test_missing_command_module_says_not_available(monkeypatch, capsys):
    monkeypatch.setattr(run_module, "_command_module", lambda command: None)
    assert main(["accuracy", PAPER, "--json"]) == 2
    out, err = capsys.readouterr()
    assert out == "" and err == "lyodrum accuracy: not available in this version\n"
    assert run_module._command_module("no_such_command_module") is None


def _raising(exc):
    def dispatch(command, args):
        raise exc

    return dispatch


def test_input_error_from_a_command_is_one_line(monkeypatch, capsys):
    monkeypatch.setattr(run_module, "dispatch", _raising(InputError("x.stats.json", ("beads.count",), "differs")))
    assert main(["estimate", PAPER]) == 2
    assert capsys.readouterr() == ("", "x.stats.json: beads.count: differs\n")


def test_ctrl_c_is_one_line_and_130(monkeypatch, capsys):
    monkeypatch.setattr(run_module, "dispatch", _raising(KeyboardInterrupt()))
    assert main(["estimate", PAPER]) == 130
    assert capsys.readouterr() == ("", "interrupted\n")


def test_internal_error_writes_a_report(monkeypatch, capsys):
    monkeypatch.setattr(run_module, "dispatch", _raising(ZeroDivisionError("float division\nby zero")))
    assert main(["estimate", PAPER]) == 1
    out, err = capsys.readouterr()
    assert out == "" and err.count("\n") == 1
    assert err.startswith("lyodrum: internal error: ZeroDivisionError: float division by zero (full report: ")
    report = Path(err.rsplit("(full report: ", 1)[1].rstrip(")\n"))
    try:
        text = report.read_text()
        assert "Traceback" in text and "ZeroDivisionError" in text
    finally:
        report.unlink()


def test_help_and_bad_input_start_without_numba(tmp_path):
    proc = subprocess.run([sys.executable, "-m", "cli", "--help"], capture_output=True, text=True, cwd=ROOT)
    assert proc.returncode == 0
    for command in ("estimate", "dem", "calibrate", "validate", "accuracy", "sweep", "replay"):
        assert command in proc.stdout
    bad = tmp_path / "bad.toml"
    bad.write_text(Path(PAPER).read_text().replace("count = 500", "count = -1"))
    code = ("import sys; from cli.main import main; rc = main(['estimate', sys.argv[1]]); "
            "print(rc, sorted(m for m in ('numba', 'pandas', 'dask', 'rerun') if m in sys.modules))")
    proc = subprocess.run([sys.executable, "-c", code, str(bad)], capture_output=True, text=True, cwd=ROOT)
    assert proc.stdout.strip() == "2 []", proc.stdout + proc.stderr
    assert proc.stderr.strip() == f"{bad}: beads.count: must be at least 1, got -1"


def _interruptible(argv):
    """Start a process with SIGINT at its default (a shell's background job would ignore it)."""
    import signal

    return subprocess.Popen(argv, stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True, cwd=ROOT,
                            preexec_fn=lambda: signal.signal(signal.SIGINT, signal.SIG_DFL))


def test_ctrl_c_in_a_running_command_exits_130_without_traceback():
    import signal

    code = ("import sys, time; import coupling.run as r; from cli.main import main\n"
            "def slow(command, args):\n"
            "    print('running', file=sys.stderr, flush=True); time.sleep(60)\n"
            "r.dispatch = slow; sys.exit(main(['estimate', sys.argv[1]]))")
    proc = _interruptible([sys.executable, "-c", code, PAPER])
    assert proc.stderr.readline() == "running\n"
    proc.send_signal(signal.SIGINT)
    out, err = proc.communicate(timeout=30)
    assert (proc.returncode, out, err) == (130, "", "interrupted\n")


def test_ctrl_c_during_a_real_estimate_has_no_traceback():
    import signal
    import time

    proc = _interruptible([sys.executable, "-m", "cli", "estimate", PAPER, "--json"])
    # interrupt once the progress bar has moved past 0: the kernels are compiled and the run
    # integrates (a Ctrl-C inside numba's compiler lands in llvmlite's C callback, which prints
    # its own "Exception ignored" report: a known limit, docs/findings.md §3)
    seen, deadline = "", time.monotonic() + 120
    while time.monotonic() < deadline and proc.poll() is None:
        seen += proc.stderr.read(1)
        if re.search(r"\| *[1-9][0-9.]*/[0-9.]+ h process time", seen):
            break
    proc.send_signal(signal.SIGINT)
    out, err = proc.communicate(timeout=60)
    err = seen + err
    assert "Traceback" not in out + err
    # 130, or killed by SIGINT (-2: the shell reports 130 as well) when the interrupt landed inside
    # a C extension's import, after which CPython re-raises SIGINT at exit although lyodrum
    # handled it; 0 only if the run had already finished.
    assert proc.returncode in (130, -signal.SIGINT, 0), err
    if proc.returncode != 0:
        assert err.replace("\r", "\n").strip().splitlines()[-1].startswith("interrupted"), err
