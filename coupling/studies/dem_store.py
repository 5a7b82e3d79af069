"""Finished thermal DEM runs kept on disk, one folder per (S, seed), so that a validation ladder
that takes hours can stop and go on (`validate --resume DIR`) without redoing a finished run.

Layout: ``DIR/S<S>/seed<seed>/`` with ``timeseries.csv``, ``beads.csv`` and ``summary.json``
(written last, atomically: a folder without it is an unfinished run; it continues from the
``checkpoint.npz`` it left there, `coupling.studies.seed_checkpoint`, or starts afresh). The summary
keeps the scene's resolved settings; a stored run is reused only when the settings the DEM
depends on are the same (a setting that the stored run does not know was added to lyodrum after
it ran, and is reported, not refused).
"""
from __future__ import annotations

import dataclasses
import json
import math
import os
import platform
from datetime import datetime, timezone
from pathlib import Path

import numpy as np
import pandas as pd

from coupling.errors import InputError

#: settings the thermal DEM does not read: they may differ between a stored run and the scene
NOT_DEM = ("reduced.", "indicators.", "dem.thermal_time_scaling", "process.duration")


def settings_record(scene) -> dict:
    """The scene's resolved settings, flattened to ``section.key`` -> JSON value."""
    from coupling.scene.load import _SECTIONS

    flat = {}
    for name in _SECTIONS:
        for key, value in dataclasses.asdict(getattr(scene, name)).items():
            flat[f"{name}.{key}"] = json.loads(json.dumps(value, default=str))
    return flat


def _differences(stored: dict, now: dict) -> tuple[list[str], list[str]]:
    """(keys whose values differ, keys the stored run does not know) among the DEM's settings."""
    differ, unknown = [], []
    for key, value in now.items():
        if key.startswith(NOT_DEM):
            continue
        if key not in stored:
            unknown.append(key)
        elif not _same(stored[key], value):
            differ.append(key)
    return differ, unknown


def _same(a, b) -> bool:
    if isinstance(a, float) and isinstance(b, float):
        return a == b or (math.isnan(a) and math.isnan(b))
    return a == b


def run_dir(root: Path, S: float, seed: int) -> Path:
    return Path(root) / f"S{S:g}" / f"seed{seed}"


@dataclasses.dataclass
class StoredRun:
    ts: pd.DataFrame
    beads: pd.DataFrame
    summary: dict
    wall_time_s: float
    particle_steps_per_s: float
    notes: list[str]


def load_run(root: Path, scene, S: float, seed: int) -> StoredRun | None:
    """The stored run of (S, seed), or None when there is none (or it did not finish); exit 2
    when it is of another scene."""
    d = run_dir(root, S, seed)
    path = d / "summary.json"
    if not path.exists():
        return None
    try:
        summary = json.loads(path.read_text())
        ts = pd.read_csv(d / "timeseries.csv")
        beads = pd.read_csv(d / "beads.csv")
    except (OSError, ValueError) as exc:
        raise InputError(str(path), (), f"unreadable stored DEM run: {exc}") from None
    differ, unknown = _differences(summary.get("settings", {}), settings_record(scene))
    if differ:
        raise InputError(str(path), tuple(differ),
                         "this stored DEM run is of another scene (these settings differ); "
                         "use another --resume folder")
    notes = []
    if unknown:
        notes.append(f"stored DEM run {path.parent}: made before the settings "
                     f"{', '.join(unknown[:6])}{' ...' if len(unknown) > 6 else ''} existed "
                     "(their values now are assumed to be what it ran with)")
    return StoredRun(ts, beads, summary, float(summary.get("wall_time_s", math.nan)),
                     float(summary.get("particle_steps_per_s", math.nan)), notes)


def provenance() -> dict:
    import subprocess

    root = Path(__file__).resolve().parents[2]
    commit = subprocess.run(["git", "rev-parse", "--short", "HEAD"], cwd=root,
                            capture_output=True, text=True).stdout.strip() or None
    return {"commit": commit, "machine": f"{platform.machine()}, {os.cpu_count()} cores",
            "load_1min": os.getloadavg()[0],
            "date": datetime.now(timezone.utc).isoformat(timespec="seconds"),
            "numba_threads": os.environ.get("NUMBA_NUM_THREADS", "default")}


def save_run(root: Path, scene, S: float, seed: int, run, every: float | None) -> None:
    """Store a finished `coupling.studies.validate.DemRun` (summary last, each file atomically)."""
    d = run_dir(root, S, seed)
    d.mkdir(parents=True, exist_ok=True)
    summary = {"thermal_time_scaling": S, "seed": seed, "every_s": every,
               "drying_end_s": run.summary.get("drying_end_s"),
               "primary_drying_end_s": run.summary.get("primary_drying_end_s"),
               "energy_closure": run.summary.get("energy_closure"),
               "wall_time_s": run.wall_time_s, "particle_steps_per_s": run.particle_steps_per_s,
               "scene_digest": scene.digest,
               "settings": {k: v for k, v in settings_record(scene).items()
                            if not k.startswith(NOT_DEM)}, **provenance()}
    for name, table in (("timeseries.csv", run.ts), ("beads.csv", run.beads)):
        tmp = d / (name + ".tmp")
        table.to_csv(tmp, index=False)
        os.replace(tmp, d / name)
    tmp = d / "summary.json.tmp"
    tmp.write_text(json.dumps(summary, indent=1, default=_json_default))
    os.replace(tmp, d / "summary.json")
    from dem.checkpoint import checkpoint_path

    checkpoint_path(d).unlink(missing_ok=True)  # the run is stored: its checkpoint is bulk


def _json_default(x):
    if isinstance(x, np.generic):
        return x.item()
    return str(x)
