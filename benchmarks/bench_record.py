"""Where a benchmark's figures go: `benchmarks/results/NAME.json`, stamped with the commit, the
machine, its load and the date, so that every table in benchmarks/README.md can say where its
numbers came from (`make_readme.py` renders the tables from these files).

The machine the project's figures come from is shared: the load average at the start and end of
a run is part of the figure (compare ratios measured in one run, not seconds across runs).
Scripts run as `.venv/bin/python benchmarks/X.py`, so this module is importable as a sibling.
"""
from __future__ import annotations

import datetime
import json
import os
import platform
import subprocess
import sys
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
RESULTS = ROOT / "benchmarks" / "results"
_LOAD_AT_START = os.getloadavg()


def _git(*args: str) -> str:
    try:
        return subprocess.run(["git", *args], cwd=ROOT, capture_output=True, text=True,
                              timeout=10).stdout.strip()
    except (OSError, subprocess.SubprocessError):
        return ""


def _cpu_model() -> str:
    try:
        for line in Path("/proc/cpuinfo").read_text().splitlines():
            if line.startswith("model name"):
                return line.split(":", 1)[1].strip()
    except OSError:
        pass
    return platform.processor()


def provenance() -> dict:
    """commit (with `-dirty` when tracked files differ from it), machine, load, date, command."""
    commit = _git("rev-parse", "HEAD")
    if commit and _git("status", "--porcelain", "--untracked-files=no"):
        commit += "-dirty"
    return {
        "commit": commit or None,
        "machine": {"platform": platform.platform(), "cpus": os.cpu_count(),
                    "cpu": _cpu_model(), "python": platform.python_version()},
        "load": {"start": [round(x, 2) for x in _LOAD_AT_START],
                 "end": [round(x, 2) for x in os.getloadavg()],
                 "note": "1, 5 and 15 min load averages"},
        "date": datetime.datetime.now(datetime.timezone.utc).isoformat(timespec="seconds"),
        "command": " ".join([Path(sys.executable).name, *sys.argv]),
    }


def write(name: str, figures, path: str | Path | None = None) -> Path:
    """Write ``{"meta": provenance(), "figures": figures}`` to `results/NAME.json` (or `path`)."""
    out = Path(path) if path else RESULTS / f"{name}.json"
    out.parent.mkdir(parents=True, exist_ok=True)
    out.write_text(json.dumps({"meta": provenance(), "figures": figures}, indent=1,
                              default=float) + "\n")
    print(f"wrote {out}", file=sys.stderr)
    return out


def stamp(result: dict) -> dict:
    """`result` with its provenance under "meta" (for scripts whose JSON others read back)."""
    return {**result, "meta": provenance()}
