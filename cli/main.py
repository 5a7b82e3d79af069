"""`lyodrum` command line: argument parsing and printing only (docs/commands.md).

Everything else happens in `coupling.run.dispatch`, imported only once the arguments are
parsed, so that ``lyodrum --help`` and bad command lines answer at once. Exit status: 0 done,
2 bad input (one line on stderr), 1 internal failure (one line, full report in a file),
130 after Ctrl-C.
"""
from __future__ import annotations

import argparse
import re
import sys

from coupling.statistics.window_length import (DEFAULT_RUN_REVOLUTIONS as _DEFAULT_REV,
                                               ESTIMATE_WINDOW_REVOLUTIONS as _MIN_WINDOW_REV,
                                               MIN_RUN_REVOLUTIONS as _MIN_RUN_REV)

DURATION = "D"  # metavar of options that take a duration with its unit, e.g. "10 s"


class _Parser(argparse.ArgumentParser):
    """An ArgumentParser whose errors are one line naming the option and the reason."""

    def error(self, message: str):
        from coupling.errors import printable

        text = printable(" ".join(message.split()))
        self.exit(2, f"{self.prog}: {text} (see {self.prog} --help)\n")


def _add_common(p: argparse.ArgumentParser, json_option: bool = True) -> None:
    p.add_argument("--set", action="append", default=[], metavar="KEY=VALUE",
                   help="override a scene value, e.g. --set 'drum.speed=3 rpm' (repeatable)")
    if json_option:
        p.add_argument("--json", action="store_true",
                       help="print one JSON object on stdout (the summary goes to stderr)")


def build_parser() -> argparse.ArgumentParser:
    parser = _Parser(prog="lyodrum", allow_abbrev=False,
                     description="Dynamic freeze-drying of frozen beads in a rotating drum with a hot "
                                 "wall: DEM and reduced stochastic bead model.",
                     epilog="Durations take a unit: '10 s', '10s', '2 h'. Exit status: 0 done, 2 bad "
                            "input, 1 internal error, 130 interrupted.")
    parser.add_argument("--version", action="version", version=f"lyodrum {_version()}")
    sub = parser.add_subparsers(dest="command", metavar="COMMAND", required=True, parser_class=_Parser)

    def command(name: str, help_text: str) -> argparse.ArgumentParser:
        return sub.add_parser(name, help=help_text, description=help_text, allow_abbrev=False)

    p = command("estimate", "reduced model (or --model penetration): when is every bead dry?")
    p.add_argument("scene", metavar="SCENE", help="scene file (TOML)")
    _add_common(p)
    p.add_argument("--timeseries", metavar="F", help="time series table (.csv or .parquet)")
    p.add_argument("--beads-out", metavar="F", help="per-bead final state (.csv or .parquet)")
    p.add_argument("--every", metavar=DURATION, help="output interval (default process.duration / 1000)")
    p.add_argument("--record", metavar="F.rrd", help="rerun recording")
    p.add_argument("--plot", metavar="F.png", help="the paper's two figures")
    p.add_argument("--model", choices=("reduced", "penetration"), default="reduced",
                   help="reduced stochastic bead model (default) or the bed-average penetration model")

    p = command("dem", "full DEM run")
    p.add_argument("scene", metavar="SCENE", help="scene file (TOML)")
    _add_common(p)
    p.add_argument("--out", metavar="DIR", required=True, help="output directory")
    p.add_argument("--duration", metavar=DURATION, help="process time to simulate (default process.duration)")
    p.add_argument("--trajectory-every", metavar=DURATION, help="write DIR/trajectory.parquet at this interval")
    p.add_argument("--vtk", metavar="VDIR",
                   help="also write the trajectory as VTK files for ParaView: VDIR/trajectory.pvd "
                        "(open it) and one beads_NNNNN.vtp per frame, VDIR/drum.vtp the wall "
                        "(frames at --trajectory-every, else at the recording's interval)")
    p.add_argument("--record", metavar="F.rrd", help="rerun recording")
    p.add_argument("--color", choices=("T", "X"), default="T", help="colour beads by temperature or water content")
    p.add_argument("--checkpoint-every", metavar=DURATION, help="keep checkpoints in DIR at this interval")
    p.add_argument("--resume", action="store_true", help="continue from the last checkpoint in DIR")

    p = sub.add_parser("calibrate", help="short DEM run -> contact statistics for the reduced model",
                       description="short DEM run -> contact statistics for the reduced model",
                       allow_abbrev=False, add_help=False, epilog=CALIBRATE_EPILOG,
                       formatter_class=argparse.RawDescriptionHelpFormatter)
    p.add_argument("-h", "--help", action=_CalibrateHelp, nargs=0,
                   help="show this help (after SCENE: with that scene's default duration and "
                        "expected wall time) and exit")
    p.add_argument("scene", metavar="SCENE", help="scene file (TOML)")
    _add_common(p)
    p.add_argument("--out", metavar="F.stats.json",
                   help="contact statistics file to write (required but with --write-only)")
    p.add_argument("--engine", choices=("lyodrum", "liggghts"), default="lyodrum",
                   help="the DEM that runs the calibration: lyodrum's own (default) or LIGGGHTS "
                        "3.8 (`liggghts` on PATH), whose dumps are read back into the same "
                        "statistics")
    p.add_argument("--mpi", metavar="N", type=_positive_int,
                   help="--engine liggghts: run on N MPI ranks (mpirun -np N)")
    p.add_argument("--mpirun", metavar="CMD",
                   help="--engine liggghts: the MPI launcher (default mpirun), e.g. 'srun' or "
                        "'mpirun --oversubscribe'")
    p.add_argument("--write-only", metavar="DIR",
                   help="--engine liggghts: write the input deck into DIR and print the command "
                        "to run there (on a cluster); read the results with --from DIR")
    p.add_argument("--from", dest="from_dir", metavar="DIR",
                   help="--engine liggghts: make the statistics from the finished run in DIR")
    p.add_argument("--duration", metavar=DURATION,
                   help=f"simulated time of the DEM run (default {_DEFAULT_REV:g} drum "
                        "revolutions: a detected warm-up of ~0.1-0.3 revolutions and a window "
                        f"of >= {_MIN_WINDOW_REV:g}, from which the estimate's drying and "
                        "primary ends are within 1 %%; 2 s at 0 rpm)")
    p.add_argument("--allow-short", action="store_true",
                   help=f"run a --duration under {_MIN_RUN_REV:g} drum revolutions (refused "
                        f"otherwise: its window would be under {_MIN_WINDOW_REV:g}); the "
                        "statistics are flagged short and every estimate on them says so")

    p = command("validate", "reduced model against full thermal DEM on the same scene")
    p.add_argument("scene", metavar="SCENE", help="scene file (TOML)")
    _add_common(p)
    p.add_argument("--budget", metavar=DURATION, help="wall-time budget (default 30 min)")
    p.add_argument("--record", metavar="F.rrd", help="rerun recording")
    p.add_argument("--plot", metavar="F.png", help="comparison plot (with a ladder: ends against S)")
    p.add_argument("--scaling", metavar="S[,S...]",
                   help="thermal time scaling S of the comparison (instead of the budget's choice); "
                        "a comma list runs a ladder, one row per S, with the DEM's limit S -> 1")
    p.add_argument("--seeds", metavar="N[,N...]",
                   help="DEM seeds per S (default 3), or one count per --scaling value, e.g. "
                        "3,3,3,1 (a costly low S with fewer seeds)")
    p.add_argument("--reduced-mode", metavar="MODE", default="auto",
                   help="auto (the estimate's choice at that S), replay, renewal (the modes of an "
                        "S = 1 estimate), or a comma list of them")
    p.add_argument("--statistics", metavar="F.stats.json",
                   help="use these contact statistics instead of calibrating (same mechanics)")
    p.add_argument("--resume", metavar="DIR",
                   help="keep each finished DEM run in DIR and reuse those already there; an "
                        "unfinished one keeps a checkpoint there (every ~6 min and at Ctrl-C) "
                        "and continues from it")

    p = command("accuracy", "what accuracy costs in time")
    p.add_argument("scene", metavar="SCENE", help="scene file (TOML)")
    _add_common(p)
    p.add_argument("--budget", metavar=DURATION, help="wall-time budget")
    p.add_argument("--plot", metavar="F.png", help="accuracy against cost")
    p.add_argument("--out", metavar="F", help="table of the rows (.csv or .parquet)")

    p = command("sweep", "design-space sweep on Dask")
    p.add_argument("scene", metavar="SCENE", help="scene file (TOML)")
    p.add_argument("--set", action="append", default=[], metavar="KEY=V1,V2,...",
                   help="a swept key and its values (repeatable: the grid is their product)")
    p.add_argument("--json", action="store_true", help="print one JSON object on stdout")
    p.add_argument("--out", metavar="F", required=True, help="one row per grid point (.csv or .parquet)")
    p.add_argument("--scheduler", metavar="ADDR", help="Dask scheduler address, e.g. tcp://127.0.0.1:8786")
    p.add_argument("--workers", metavar="N", type=_positive_int, help="local worker processes")
    p.add_argument("--plot", metavar="F", help="plot of the sweep")
    p.add_argument("--calibrate", action="store_true", help="calibrate contact statistics per mechanical point")

    p = command("design", "design space of a cycle: wall temperature x pressure (x speed)")
    p.add_argument("scene", metavar="SCENE", help="scene file (TOML)")
    _add_common(p)
    p.add_argument("--wall-temperature", nargs="+", required=True, metavar="LIST",
                   help="wall temperatures, e.g. 0,10,20,30 degC")
    p.add_argument("--pressure", nargs="+", required=True, metavar="LIST",
                   help="chamber pressures, e.g. 0.1,0.2,0.5,1 mbar")
    p.add_argument("--speed", nargs="+", metavar="LIST", help="drum speeds, e.g. 3,6 rpm")
    p.add_argument("--out", metavar="F", required=True, help="one row per point (.csv or .parquet)")
    p.add_argument("--plot", metavar="F", help="contours of the drying end, infeasible hatched")
    p.add_argument("--scheduler", metavar="ADDR", help="Dask scheduler address")
    p.add_argument("--workers", metavar="N", type=_positive_int, help="local worker processes")
    p.add_argument("--optimise", action="store_true",
                   help="also the wall-temperature recipe that dries soonest within the product limit")
    p.add_argument("--margin", metavar="D", default="2 K",
                   help="--optimise: keep the hottest icy bead this far below the limit (default 2 K)")
    p.add_argument("--recipe-out", metavar="F.toml",
                   help="--optimise: the scene with the recipe (default: next to --out)")
    # a list such as "-10,0,10 degC" is a value, not an option (argparse takes only plain
    # negative numbers for values by default)
    p._negative_number_matcher = re.compile(r"^-\d")

    p = command("fit", "fit uncertain parameters to pilot-plant measurements")
    p.add_argument("scene", metavar="SCENE", help="scene file (TOML)")
    _add_common(p)
    p.add_argument("--data", metavar="F", required=True,
                   help="measurements (.csv or .parquet): time_s and time-series columns "
                        "(T_mean_C, X_mean, drying_rate_per_s, wall_heat_flow_W, ...), optional "
                        "<column>_sd; missing values allowed")
    p.add_argument("--free", action="append", required=True, metavar="KEY[=LO:HI]",
                   help="a scene key to fit, with optional bounds in its units, e.g. "
                        "--free process.gas.accommodation=0.3:1 (repeatable)")
    p.add_argument("--out", metavar="FITTED.toml", required=True,
                   help="the scene with the fitted values and a [fit] table")
    p.add_argument("--plot", metavar="F", help="data against the fit with bands, a panel per column")
    p.add_argument("--model", choices=("reduced", "penetration"), default="reduced",
                   help="reduced stochastic model at S = 1 (default) or the fast penetration model")
    p.add_argument("--draws", metavar="N", type=int, default=None,
                   help="parameter sets an estimate on FITTED.toml re-estimates over (default 16; "
                        "0: no parameter interval)")

    p = command("replay", "open a recording in the rerun viewer")
    p.add_argument("file", metavar="F.rrd", help="rerun recording")
    p.add_argument("--web", action="store_true", help="serve the web viewer instead of the native one")
    p.add_argument("--set", action="append", default=[], metavar="KEY=VALUE", help=argparse.SUPPRESS)
    return parser


CALIBRATE_EPILOG = """\
Cost: the wall time is about beads x (duration / DEM step) x 162 ns (one thread of a 2-core
AMD EPYC VM; a loaded machine takes 2-3x; the first run adds ~10-25 s of numba compilation).
`lyodrum calibrate SCENE --help` prints the figures for SCENE. The paper scene (500 beads,
6 rpm, 90 s by default): ~4.5e6 steps, ~6 min.
Why 9 revolutions: windows of 8 keep the estimate's drying and primary ends within 1 % of long
ones; shorter windows end early (2 revolutions: primary end -1.8 %; docs/validation.md §7).
The file is also kept in the calibration cache ($LYODRUM_CACHE_DIR, default
~/.cache/lyodrum/calibrations), where estimate, sweep and validate find it for any scene of the
same mechanics."""


class _CalibrateHelp(argparse.Action):
    """--help that adds the scene's default duration and expected wall time when SCENE came
    before it."""

    def __call__(self, parser, namespace, values, option_string=None):
        parser.print_help()
        scene_path = getattr(namespace, "scene", None)
        if scene_path:
            try:
                from coupling.statistics.calibrate import cost_text
                from coupling.scene.load import load

                print("\n" + cost_text(load(scene_path, getattr(namespace, "set", None) or ())))
            except Exception as exc:  # a help text never fails: say why the figures are missing
                print(f"\n(no figures for {scene_path}: {' '.join(str(exc).split())})")
        parser.exit()


def _positive_int(text: str) -> int:
    try:
        value = int(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"expected a whole number, got {text!r}") from None
    if value < 1:
        raise argparse.ArgumentTypeError(f"must be at least 1, got {value}")
    return value


def _version() -> str:
    try:
        from importlib.metadata import version

        return version("lyodrum")
    except Exception:  # not installed: running from a source tree
        return "unknown"


def main(argv: list[str] | None = None) -> int:
    """Parse ``argv``, run the command, and map every outcome to its exit status."""
    try:
        from coupling import interrupts

        interrupts.install()  # SIGINT and SIGTERM alike (coupling.interrupts)
        _one_line_warnings()
        args = build_parser().parse_args(argv)
        from coupling.run import dispatch

        return dispatch(args.command, args)
    except KeyboardInterrupt:
        print("interrupted", file=sys.stderr)
        return 130
    except SystemExit as exc:  # argparse (--help, errors) and commands that exit on purpose
        if exc.code is None or isinstance(exc.code, int):
            return exc.code or 0
        from coupling.errors import printable

        print(printable(" ".join(str(exc.code).split())), file=sys.stderr)  # sys.exit("message")
        return 1
    except BrokenPipeError:  # e.g. piped into `head`: not an error of ours, say nothing more
        _silence_stdout()
        return 1
    except Exception as exc:
        from coupling.errors import InputError
        from coupling.interrupts import is_interrupt

        if isinstance(exc, InputError):
            print(str(exc), file=sys.stderr)
            return 2
        if is_interrupt(exc):  # Ctrl-C that reached a compiled call (numba's SystemError)
            print("interrupted", file=sys.stderr)
            return 130
        print(_internal_error(exc), file=sys.stderr)
        return 1


_WARNED: set = set()


def _one_line_warnings() -> None:
    """A library's warning (numpy's "Mean of empty slice", an overflow) reaches the user as one
    line, once, without source lines: ``lyodrum: warning (numpy): Mean of empty slice``."""
    import warnings

    def show(message, category, filename, lineno, file=None, line=None):
        text = " ".join(str(message).split())
        path = str(filename).replace("\\", "/")
        where = (path.split("/site-packages/")[-1].split("/")[0].removesuffix(".py")
                 if "/site-packages/" in path else "lyodrum")
        if (where, text) in _WARNED:
            return
        _WARNED.add((where, text))
        from coupling.errors import printable

        try:
            print(printable(f"lyodrum: warning ({where}): {text}"), file=file or sys.stderr)
        except (OSError, ValueError):
            pass

    warnings.showwarning = show


def _internal_error(exc: BaseException) -> str:
    """Write the traceback to a report file; return the one line to show."""
    import tempfile
    import traceback

    from coupling.errors import printable

    message = printable(" ".join(f"{type(exc).__name__}: {exc}".split()))
    if len(message) > 200:
        message = message[:197] + "..."
    try:
        fd, path = tempfile.mkstemp(prefix="lyodrum-error-", suffix=".txt")
        with open(fd, "w") as fh:
            fh.write(f"lyodrum {_version()}\n{' '.join(sys.argv)}\n\n")
            fh.write("".join(traceback.format_exception(exc)))
    except OSError:
        path = "not written"
    return f"lyodrum: internal error: {message} (full report: {path})"


def _silence_stdout() -> None:
    import os

    try:
        devnull = os.open(os.devnull, os.O_WRONLY)
        os.dup2(devnull, sys.stdout.fileno())
    except OSError:
        pass
