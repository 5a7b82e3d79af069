"""`lyodrum replay F.rrd [--web]`: open a recording in the rerun viewer (docs/outputs.md §10).

The file is checked first (rerun's file magic and `rerun rrd verify`: a file that is not a readable recording is bad
input, exit 2). Then this process *becomes* the viewer (`os.execv` of the rerun binary that the
`rerun-sdk` wheel ships in `rerun_cli`), so that stopping it (Ctrl-C, or a signal to its PID)
stops the viewer itself, leaving no orphan behind. The native viewer needs a display; `--web`
serves the web viewer on http://127.0.0.1:9090 (offline, local interface only).
"""
from __future__ import annotations

import importlib.util
import os
import subprocess
import sys
from pathlib import Path

from coupling.errors import InputError

WEB_PORT = 9090
RRD_MAGIC = b"RRF"  # rerun files start with "RRF" and a format digit ("RRF2" in 0.41)


def viewer_binary() -> str:
    """Path of the rerun binary (`RERUN_CLI_PATH` overrides, as rerun's own wrapper does)."""
    if "RERUN_CLI_PATH" in os.environ:
        return os.environ["RERUN_CLI_PATH"]
    spec = importlib.util.find_spec("rerun_cli")
    if spec is None or spec.origin is None:
        raise FileNotFoundError("the rerun viewer (package rerun_cli of rerun-sdk) is not installed")
    path = Path(spec.origin).with_name("rerun")
    if not path.exists():
        raise FileNotFoundError(f"no rerun binary at {path}")
    return str(path)


def viewer_command(binary: str, path: str, web: bool) -> list[str]:
    """The viewer's command line."""
    if web:
        return [binary, "--serve-web", "--bind", "127.0.0.1", "--web-viewer-port",
                str(WEB_PORT), path]
    return [binary, path]


def run(scene, args) -> int:
    """Check the recording, then replace this process by the viewer (never returns on success)."""
    path = str(args.file)
    binary = viewer_binary()
    with open(path, "rb") as f:
        magic = f.read(4)
    # `rrd verify` passes a file that is not a recording at all ("0 files verified"): check the
    # rerun file magic first
    check = subprocess.run([binary, "rrd", "verify", path], capture_output=True, text=True)
    if not magic.startswith(RRD_MAGIC) or check.returncode != 0:
        last = (check.stderr or check.stdout).strip().splitlines()
        raise InputError(path, (), "not a readable rerun recording"
                         + (f" ({last[-1]})" if last else ""))
    if not args.web and not (os.environ.get("DISPLAY") or os.environ.get("WAYLAND_DISPLAY")):
        raise InputError("--web", (), "no display for the native viewer (DISPLAY is not set): "
                         "use `lyodrum replay F.rrd --web` and open http://127.0.0.1:9090")
    if args.web:
        print(f"lyodrum replay: web viewer on http://127.0.0.1:{WEB_PORT} (Ctrl-C stops it)",
              file=sys.stderr)
    sys.stdout.flush()
    sys.stderr.flush()
    os.execv(binary, viewer_command(binary, path, args.web))
    return 1  # not reached
