"""Checkpoints of one unfinished thermal DEM run of a validation ladder (one seed at one S).

A ladder's DEM runs take hours each at low S (a gas-scene seed at S = 10: ~1.5 h on one core),
longer than a session or a batch job may last. With a folder, `validate.thermal_dem` saves its
state there (`dem.checkpoint`: one ``checkpoint.npz``, replaced atomically) every
`CHECKPOINT_PARTICLE_STEPS` particle-steps of the thermal run and when SIGINT or SIGTERM stops
it; the same call with the same folder continues from there bit for bit (the checkpoint period
is fixed by the bead count, so the chunks of an interrupted run and an uninterrupted one fall on
the same steps). `coupling.studies.dem_store.save_run` deletes the checkpoint once the finished
run is stored: only results are kept, not the bulk.

What the run must share with its checkpoint (the `key`): S, seed, the output interval, the
checkpoint period and every setting the DEM reads (the scene's resolved settings less the
reduced model's), each as canonical JSON text (so that NaN equals NaN). The process-time cap is
part of it only without an output interval (the default interval, and with it the thermal
update's, is a share of the cap): a run ends when its last bead is dry, before any cap, so
`benchmarks/dem_ladder.py` (cap 10 h) and `validate` (a cap from the reduced model's estimate),
both with an interval, continue each other's runs; the continuing call's cap is the one that
holds. The code is not part of the key
either: a checkpoint continued by a changed DEM gives a run of mixed versions, the user's call.
"""
from __future__ import annotations

import json
import math
from pathlib import Path

from coupling.errors import InputError
from dem.checkpoint import (CheckpointInvalid, CheckpointMismatch, checkpoint_path,
                            load_checkpoint)

#: a checkpoint every this many particle-steps: ~6 min of one core at the DEM's 5.7e6 per s
#: (docs/commands.md "Large beds"); a killed run loses at most that much
CHECKPOINT_PARTICLE_STEPS = 2.0e9


def period_steps(n_beads: int) -> int:
    return max(1, math.ceil(CHECKPOINT_PARTICLE_STEPS / max(n_beads, 1)))


def run_key(scene, seed: int, max_process_s: float, every: float | None, steps: int) -> dict:
    from coupling.studies.dem_store import NOT_DEM, settings_record

    key = {"S": float(scene.dem.thermal_time_scaling), "seed": int(seed),
           "every_s": None if every is None else float(every), "period_steps": int(steps)}
    if every is None:
        key["cap_s"] = float(max_process_s)
    key.update({f"setting {k}": v for k, v in settings_record(scene).items()
                if not k.startswith(NOT_DEM)})
    return {k: json.dumps(v, sort_keys=True) for k, v in key.items()}


def load(directory: Path, key: dict) -> dict | None:
    """The checkpoint in `directory` (`dem.checkpoint.load_checkpoint`'s payload), or None;
    exit 2 naming the file when it is not a checkpoint or one of another run."""
    try:
        return load_checkpoint(directory, key)
    except CheckpointInvalid as exc:
        raise InputError(str(exc.path), (), f"{exc.reason}; delete it to start this DEM run "
                         "afresh") from None
    except CheckpointMismatch as exc:
        raise InputError(str(exc.path), tuple(k.removeprefix("setting ") for k in exc.keys),
                         "this checkpoint of an unfinished DEM run was made with other settings "
                         "(these differ); use another --resume folder, or delete it to start "
                         "the run afresh") from None


def simulation(payload: dict, params, effects, n_beads: int, directory: Path):
    """The simulation a checkpoint holds; exit 2 when its state is not one of this bed."""
    from dem.simulate import Simulation
    from dem.state import check_dict

    try:
        check_dict(payload["state"], n_beads)
        return Simulation.from_state(params, effects, payload["state"])
    except (KeyError, TypeError, ValueError) as exc:
        raise InputError(str(checkpoint_path(directory)), (), f"not a checkpoint of this DEM "
                         f"run ({exc}); delete it to start the run afresh") from None


def restore_observers(payload: dict, observers: list, directory: Path) -> None:
    """Give each observer (the checkpoint observer among them) its state from the checkpoint;
    exit 2 when one is missing or not of this run."""
    try:
        for o in observers:
            o.set_state(payload["observers"][o.name])
    except (KeyError, TypeError, ValueError, IndexError) as exc:
        raise InputError(str(checkpoint_path(directory)), (), f"not a checkpoint of this DEM run "
                         f"(observer state: {exc}); delete it to start the run afresh") from None
