"""`lyodrum replay`: bad files are refused (exit 2); --web serves the viewer as this very PID."""
import os
import signal
import socket
import subprocess
import sys
import time

import numpy as np
import pytest

from coupling.commands.replay import WEB_PORT, viewer_command
from coupling.output.recording.dem import DemRecording


def lyodrum(*args, env=None):
    return subprocess.run([sys.executable, "-m", "cli", *args], capture_output=True, text=True,
                          env=env, timeout=60)


def test_not_a_recording_is_refused(tmp_path):
    bad = tmp_path / "bad.rrd"
    bad.write_text("not a recording")
    r = lyodrum("replay", str(bad))
    assert r.returncode == 2 and "not a readable rerun recording" in r.stderr
    assert lyodrum("replay", str(tmp_path / "none.rrd")).returncode == 2


def test_native_viewer_without_display_suggests_web(tmp_path):
    rec = DemRecording(tmp_path / "a.rrd", R_drum=0.06, L=0.04, R_bead=2.5e-3, omega=0.6)
    rec.log_frame(0.0, np.zeros((3, 3)), np.zeros((3, 3)))
    rec.close()
    env = {k: v for k, v in os.environ.items() if k not in ("DISPLAY", "WAYLAND_DISPLAY")}
    r = lyodrum("replay", str(tmp_path / "a.rrd"), env=env)
    assert r.returncode == 2 and "--web" in r.stderr


def port_free(port):
    with socket.socket() as s:
        return s.connect_ex(("127.0.0.1", port)) != 0


@pytest.mark.skipif(not port_free(WEB_PORT), reason=f"port {WEB_PORT} is in use")
def test_web_viewer_serves_and_stops_with_its_pid(tmp_path):
    rec = DemRecording(tmp_path / "a.rrd", R_drum=0.06, L=0.04, R_bead=2.5e-3, omega=0.6)
    rec.log_frame(0.0, np.zeros((3, 3)), np.zeros((3, 3)))
    rec.close()
    p = subprocess.Popen([sys.executable, "-m", "cli", "replay", str(tmp_path / "a.rrd"), "--web"],
                         stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
    try:
        deadline = time.time() + 30
        while port_free(WEB_PORT) and time.time() < deadline and p.poll() is None:
            time.sleep(0.2)
        assert not port_free(WEB_PORT), "the web viewer did not start"
    finally:
        p.send_signal(signal.SIGTERM)  # the PID is the viewer itself (exec), not a wrapper
        p.wait(timeout=20)
    deadline = time.time() + 10
    while not port_free(WEB_PORT) and time.time() < deadline:
        time.sleep(0.2)
    assert port_free(WEB_PORT)


def test_viewer_command_lines():
    assert viewer_command("rr", "f.rrd", False) == ["rr", "f.rrd"]
    assert viewer_command("rr", "f.rrd", True)[:4] == ["rr", "--serve-web", "--bind", "127.0.0.1"]
