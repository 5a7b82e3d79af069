"""One entry point for every command: load and check the inputs, then run the command module.

`dispatch(command, args)` first does everything that can fail on bad input without any physics
— durations on the command line, the scene with its ``--set`` overrides, files the command needs
— so that bad input exits 2 before any work (docs/outputs.md §1). Then it imports
`coupling.commands.<command>` (lazily: numba and friends load only now) and calls its
``run(scene, args) -> int``; `replay` takes no scene: ``run(None, args)``.

What a command module receives in ``args`` (an argparse Namespace, see `cli.main`):
- ``args.scene`` the scene path as given, ``args.set`` the list of ``KEY=VALUE`` strings;
- every duration option (``--duration``, ``--every``, ``--trajectory-every``,
  ``--checkpoint-every``, ``--budget``) already converted to float seconds, or None;
- ``args.json`` True when stdout must hold exactly one JSON object (the command prints it).
"""
from __future__ import annotations

import importlib
import sys

from coupling.errors import InputError, printable
from coupling.scene.size_distribution import require_one_size

DURATION_OPTIONS = ("duration", "every", "trajectory_every", "checkpoint_every", "budget")
#: the commands that run a size distribution (the others refuse it: `require_one_size`)
SIZED_COMMANDS = ("dem", "calibrate", "estimate", "validate")
COMMANDS = ("estimate", "dem", "calibrate", "validate", "accuracy", "sweep", "design", "fit",
            "replay")


def dispatch(command: str, args) -> int:
    """Check ``args`` for ``command``, load its scene and run it; returns the exit status."""
    if command not in COMMANDS:
        raise InputError("lyodrum", (), f'unknown command "{command}"')
    _convert_durations(args)
    if command == "replay":
        scene = None
        _require_file(args.file, "recording")
    elif command == "sweep":
        from coupling.scene import load as scene_module

        # --set holds value lists here: check their syntax and keys now (each point loads its
        # own scene later and fails alone); the base scene must load as it is.
        scene_module.sweep_axes(args.scene, args.set)
        scene = scene_module.load(args.scene)
        require_one_size(scene, command)
    elif command == "design":
        from coupling.scene import load as scene_module
        from coupling.studies.design import AUTO_SUBLIMATION, check_sets

        # the pressure axis needs T_sub to follow it (coupling.commands.design)
        check_sets(args.set)
        scene = scene_module.load(args.scene, [*args.set, AUTO_SUBLIMATION])
        require_one_size(scene, command)
    else:
        from coupling.scene import load as scene_module

        scene = scene_module.load(args.scene, args.set)
        if command not in SIZED_COMMANDS:  # before what the reduced model needs
            require_one_size(scene, command)
        if command == "estimate" and getattr(args, "model", "reduced") == "reduced":
            if scene.reduced.contacts.model == "statistics":
                from coupling.statistics.cache import lookup

                stats = scene.reduced.statistics
                if stats is not None and stats.is_file() or lookup(scene) is None:
                    scene_module.require_statistics(scene)
    if scene is not None:
        _check_paths(command, args, scene)
    module = _command_module(command)
    if module is None:
        print(f"lyodrum {command}: not available in this version", file=sys.stderr)
        return 2
    rc = int(module.run(scene, args) or 0)
    if scene is not None and command != "estimate":
        # after the run, so that bad input stays one line; estimate's summary lists them
        for note in scene.notes:
            print(printable(f"lyodrum {command}: warning: {note}"), file=sys.stderr)
    return rc


def _convert_durations(args) -> None:
    from coupling.scene.load import parse_duration

    for name in DURATION_OPTIONS:
        value = getattr(args, name, None)
        if isinstance(value, str):
            setattr(args, name, parse_duration(value, "--" + name.replace("_", "-")))


#: the files `lyodrum dem` writes in its --out directory
DEM_OUTPUTS = ("summary.json", "trajectory.parquet", "checkpoint.npz", "timeseries.parquet",
               "beads.parquet")


def _check_paths(command: str, args, scene) -> None:
    """No output over an input or over another output (`coupling.output.tables.check_distinct_paths`,
    through symlinks): the scene, the statistics file a command reads, every output file."""
    from pathlib import Path

    from coupling.output.tables import check_distinct_paths

    inputs = [("the scene", scene.path)]
    reads_statistics = (command in ("estimate", "accuracy", "sweep", "design", "fit")
                        and scene.reduced.contacts.model == "statistics"
                        and getattr(args, "model", "reduced") == "reduced")
    if reads_statistics:
        inputs.append(("the statistics file (reduced.statistics)", scene.reduced.statistics))
    get = lambda name: getattr(args, name, None)  # noqa: E731
    outputs = []
    if command == "estimate":
        outputs = [("--timeseries", get("timeseries")), ("--beads-out", get("beads_out")),
                   ("--record", get("record")), ("--plot", get("plot"))]
    elif command == "dem":
        outputs = [("--record", get("record"))] + [
            (f"--out ({name})", Path(args.out) / name) for name in DEM_OUTPUTS]
    elif command == "calibrate":
        from coupling.statistics.calibrate import partial_path

        outputs = ([("--out", args.out), ("--out (if interrupted)", partial_path(args.out))]
                   if args.out else [])
    elif command == "validate":
        record = get("record")
        if record:
            p = Path(record)
            outputs = [(f"--record ({name})", p.with_name(f"{p.stem}.{name}{p.suffix}"))
                       for name in ("dem", "reduced")]
        outputs.append(("--plot", get("plot")))
    elif command == "accuracy":
        outputs = [("--plot", get("plot")), ("--out", get("out"))]
    elif command in ("sweep", "design"):
        outputs = [("--out", get("out")), ("--plot", get("plot"))]
    elif command == "fit":
        inputs.append(("the data (--data)", args.data))
        outputs = [("--out", get("out")), ("--plot", get("plot"))]
    check_distinct_paths(inputs, outputs)


def _require_file(path: str, what: str) -> None:
    from pathlib import Path

    p = Path(path)
    if not p.is_file():
        raise InputError(path, (), f"no such {what} file" if not p.exists() else f"not a {what} file")


def _command_module(command: str):
    name = f"coupling.commands.{command}"
    try:
        return importlib.import_module(name)
    except ModuleNotFoundError as exc:
        if exc.name == name:
            return None
        raise
