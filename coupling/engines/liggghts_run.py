"""`lyodrum calibrate SCENE --engine liggghts`: write the deck, run LIGGGHTS (optionally under
MPI), and reduce its dumps to the `ContactStatistics` lyodrum's own calibration writes.

`--write-only DIR` writes the deck and prints the exact command (run it on a cluster, copy DIR
back); `--from DIR` reads such a run. Every failure is an InputError naming the file and the
reason (exit 2): LIGGGHTS not on PATH, a run that exits non-zero or never reaches its end (the
log's last lines named), missing or truncated dumps, a run of another scene (the digest in the
deck, its log and the manifest must equal the scene's).
"""
from __future__ import annotations

import json
import math
import re
import shlex
import shutil
import subprocess
import sys
import time
from pathlib import Path

from coupling.engines import liggghts_input as deck
from coupling.engines.liggghts_dumps import engine_frames
from coupling.errors import InputError

EXECUTABLE = "liggghts"
INSTALL_HINT = "install it with `apt-get install -y liggghts` (Debian/Ubuntu) or put it on PATH"
#: the anchor's speed on one core with the 96-facet rotating mesh (particle-steps per second),
#: for the expected wall time printed with --write-only
ANCHOR_PARTICLE_STEPS_PER_S = 1.5e6


def command(mpi: int | None, mpirun: str | None, executable: str = EXECUTABLE) -> list[str]:
    """The command line that runs the deck from inside its directory."""
    base = [executable, "-echo", "none", "-in", deck.DECK, "-log", deck.LOG]
    if not mpi and not mpirun:
        return base
    return shlex.split(mpirun or "mpirun") + ["-np", str(mpi or 1)] + base


#: bytes the calibration's samplers keep per bead and frame (as `coupling.statistics.calibrate`)
SAMPLE_BYTES_PER_BEAD = 64.0


def check_memory(scene, frames: int, what) -> None:
    """The frames read back fit this machine's memory (InputError naming `what` otherwise):
    the engine runs anywhere, but its dumps are reduced here."""
    from coupling import sizes

    need = frames * scene.beads.count * SAMPLE_BYTES_PER_BEAD
    if not need <= sizes.memory_limit():
        raise InputError(what, (), f"{frames} frames of {scene.beads.count} beads need "
                         f"~{need / 2**30:.3g} GiB to reduce, more than this machine allows a run; "
                         "a shorter --duration")


def prepare(scene, directory, duration: float, mpi=None, mpirun=None) -> dict:
    """Write the deck of `scene` into `directory`; returns its manifest."""
    from coupling.statistics.calibrate import SAMPLE_S, calibration_mechanics

    params, effects = calibration_mechanics(scene)
    sample_steps = max(1, int(round(SAMPLE_S / params.dt)))
    check_memory(scene, int(round(duration / params.dt)) // sample_steps + 1, "--duration")
    return deck.write_deck(directory, scene, params, effects, duration, sample_steps,
                           command(mpi, mpirun))


def expected_wall_s(m: dict) -> float:
    return m["beads"] * (m["steps"] + m["settle_s"] / m["time_step_s"]) / ANCHOR_PARTICLE_STEPS_PER_S


def _log_tail(log: Path, n: int = 3) -> str:
    try:
        lines = [t.strip() for t in log.read_text(errors="replace").splitlines() if t.strip()]
    except OSError:
        return "no log written"
    errors = [t for t in lines if t.startswith("ERROR")]
    return " | ".join(errors[-1:] or lines[-n:]) or "empty log"


def check_installed(argv: list[str]) -> None:
    """The engine and the MPI launcher of a command are on PATH (InputError otherwise)."""
    for prog in dict.fromkeys((argv[0], EXECUTABLE)):
        if shutil.which(prog) is None:
            raise InputError("--engine" if prog == EXECUTABLE else "--mpirun", (),
                             f"{prog} is not installed (not on PATH): "
                             + (INSTALL_HINT if prog == EXECUTABLE else
                                "install OpenMPI (`apt-get install -y openmpi-bin`) or name the "
                                "launcher with --mpirun"))


def run(directory, m: dict, *, stream=None) -> float:
    """Run the deck in `directory` (its manifest `m`); returns the wall time [s]."""
    argv = list(m["command"])
    check_installed(argv)
    d = Path(directory)
    print(f"lyodrum calibrate: running LIGGGHTS in {d}: {shlex.join(argv)} (expected "
          f"~{expected_wall_s(m) / 60:.0f} min at the anchor's one-core speed)",
          file=stream or sys.stderr)
    t = time.perf_counter()
    with open(d / "stdout.txt", "w") as out:
        rc = subprocess.call(argv, cwd=d, stdout=out, stderr=subprocess.STDOUT)
    wall = time.perf_counter() - t
    log = d / deck.LOG
    if rc != 0:
        how = f"was killed by signal {-rc}" if rc < 0 else f"exited with status {rc}"
        if not log.is_file():  # the launcher failed before LIGGGHTS started: its own words
            raise InputError(d / "stdout.txt", (), f"{shlex.join(argv[:1])} {how} before "
                             f"LIGGGHTS wrote a log: {_launcher_reason(d / 'stdout.txt')}; no "
                             "statistics file written")
        raise InputError(log, (), f"LIGGGHTS {how}: {_log_tail(log)}; no statistics file "
                         "written")
    return wall


def _launcher_reason(out: Path) -> str:
    try:
        text = out.read_text(errors="replace")
    except OSError:
        return "no output"
    if "attempt to run as root" in text:  # OpenMPI's guard, the usual case in containers
        return ("OpenMPI refuses to run as root: add --allow-run-as-root to --mpirun, or set "
                "OMPI_ALLOW_RUN_AS_ROOT=1 and OMPI_ALLOW_RUN_AS_ROOT_CONFIRM=1")
    lines = [t.strip() for t in text.splitlines() if t.strip() and not set(t.strip()) <= set("-=*")]
    return " | ".join(lines[:2]) or "no output"


def read_manifest(directory, scene) -> dict:
    """The manifest of a deck directory, checked against the scene (digest, deck, log)."""
    d = Path(directory)
    path = d / deck.MANIFEST
    try:
        m = json.loads(path.read_text())
    except FileNotFoundError:
        raise InputError(path, (), "missing: not a directory written by `lyodrum calibrate "
                         "--engine liggghts --write-only`") from None
    except (OSError, ValueError) as e:
        raise InputError(path, (), f"unreadable manifest: {e}") from None
    need = ("scene_digest", "time_step_s", "sample_steps", "frames", "beads", "dumps")
    if not isinstance(m, dict) or any(k not in m for k in need):
        raise InputError(path, (), f"malformed manifest: needs {', '.join(need)}")
    if m["scene_digest"] != scene.digest:
        raise InputError(path, "scene_digest", f"the run is of another scene ({m.get('scene')}, "
                         f"digest {str(m['scene_digest'])[:12]}...), not of {scene.path} (digest "
                         f"{scene.digest[:12]}...)")
    deck_path = d / deck.DECK
    try:
        text = deck_path.read_text()
    except OSError:
        raise InputError(deck_path, (), "missing: the deck the dumps came from") from None
    found = re.search(r"^variable\s+scene_digest\s+index\s+(\S+)", text, re.M)
    if not found or found.group(1) != scene.digest:
        raise InputError(deck_path, "scene_digest", f"the deck is of another scene (digest "
                         f"{found.group(1)[:12] if found else 'missing'}..., the scene's "
                         f"{scene.digest[:12]}...)")
    return m


def check_log(directory, scene) -> dict:
    """The log of the run: it printed this scene's digest and reached the end; returns what
    it says about the run (beads inserted, loop time)."""
    log = Path(directory) / deck.LOG
    try:
        text = log.read_text(errors="replace")
    except OSError:
        raise InputError(log, (), "missing: the LIGGGHTS log of the run (was it run in this "
                         "directory with `-log log.liggghts`?)") from None
    printed = re.findall(r"^LYODRUM_SCENE_DIGEST (\S+)", text, re.M)
    if scene.digest not in printed:
        raise InputError(log, "scene_digest", "the run did not print this scene's digest: a log "
                         "of another scene or another deck")
    beads = re.findall(r"^LYODRUM_BEADS (\S+)", text, re.M)
    if beads and int(float(beads[-1])) != scene.beads.count:
        raise InputError(log, "beads.count", f"LIGGGHTS inserted {beads[-1]} of the scene's "
                         f"{scene.beads.count} beads (insert/pack found no room): a larger drum "
                         "or fewer beads")
    if not beads or not re.search(r"^LYODRUM_DONE", text, re.M):
        raise InputError(log, (), f"the run did not reach its end: {_log_tail(log)}")
    loops = re.findall(r"^Loop time of (\S+) on (\d+) procs for (\d+) steps", text, re.M)
    return {"loop_s": [float(a) for a, _, _ in loops], "procs": int(loops[-1][1]) if loops else None,
            "steps": [int(c) for _, _, c in loops]}


def statistics_from(directory, scene, *, wall_s: float | None = None):
    """`ContactStatistics` of the LIGGGHTS run in `directory` (checked to be of `scene`)."""
    from coupling.statistics.calibrate import calibration_mechanics, reduce_samples
    from dem.observers import ContactSampler, FlowSampler, PathSampler

    d = Path(directory)
    m = read_manifest(d, scene)
    info = check_log(d, scene)
    params, effects = calibration_mechanics(scene)
    if not math.isclose(m["time_step_s"], params.dt, rel_tol=1e-12):
        raise InputError(d / deck.MANIFEST, "time_step_s", f"{m['time_step_s']:g} s, the scene's "
                         f"mechanics give {params.dt:g} s")
    check_memory(scene, int(m["frames"]), d / deck.MANIFEST)
    t0 = time.perf_counter()
    period = m["sample_steps"] * params.dt
    sampler, flow = ContactSampler(period), FlowSampler(period)
    path_sampler = PathSampler(period, scene.process.gas.cutoff, moduli=(
        params.Y_eff_real_bead_bead, params.Y_eff_bead_bead, params.Y_eff_real_bead_wall,
        params.Y_eff_bead_wall))
    dumps = [d / m["dumps"][k] for k in ("atoms", "wall", "pair")]
    for p in dumps:
        if not p.is_file():
            raise InputError(p, (), "missing: the run wrote no such dump")
    n = 0
    for frame in engine_frames(*dumps, params, scene.beads.count, params.dt):
        sampler(frame)
        flow(frame)
        path_sampler(frame)
        n += 1
    if n != m["frames"]:
        raise InputError(dumps[0], (), f"{n} frames, the deck asks for {m['frames']} "
                         "(truncated dumps or an unfinished run)")
    loop = sum(info["loop_s"])
    rate = (scene.beads.count * sum(info["steps"]) / loop) if loop > 0 else None
    method = ("lyodrum calibrate --engine liggghts: LIGGGHTS 3.8 (pair_style gran model hertz "
              "tangential history" + (" rolling_friction cdt" if effects.rolling_friction else "")
              + f"; rotating {m.get('mesh_segments')}-facet cylinder mesh and end-cap meshes; "
              "insert/pack fill, settled at rest), dumps every "
              f"{period:.6g} s read back into lyodrum's own samplers; elastic normal force "
              "the one LIGGGHTS applied (its Hertz law on the dumped overlap, R* = R on the "
              "mesh facets), Hertz radii from it with the real moduli; warm-up, gas-gap "
              "geometry and impacts (new contacts between samples, speeds from the dumped "
              "velocities) as in lyodrum's own calibration")
    samplers = [sampler, flow, path_sampler]
    del sampler, path_sampler  # freed inside reduce_samples as their samples are taken
    return reduce_samples(scene, params, samplers, {
        "method": method,
        "dem": {"engine": "liggghts", "time_step_s": params.dt, "steps": m.get("steps"),
                "simulated_s": (n - 1) * period, "stiffness_scaling": params.stiffness_scaling,
                "youngs_modulus_real_Pa": params.youngs_modulus,
                "youngs_modulus_used_Pa": params.youngs_modulus_used,
                "seed": scene.beads.seed,
                "filling": {"filling": "LIGGGHTS insert/pack (its own random stream from the "
                                       "scene's seed) + settling at rest",
                            "settle_s": m.get("settle_s")},
                "particle_steps_per_s": rate, "mpi_ranks": info["procs"],
                "time_step_warning": None},
        "wall_time_s": (wall_s or 0.0) + time.perf_counter() - t0,
        "interrupted": None,
        "engine": {
            "name": "liggghts", "directory_command": m.get("command"),
            "engine_wall_s": wall_s, "loop_s": loop,
            "not_available": {
                "tangential_history": "per-contact tangential springs are not dumped; no "
                                      "statistic uses them (neither does lyodrum's own file)",
                "cylinder_effective_radius": "LIGGGHTS' mechanics take R* = R on the flat "
                                             "facets (lyodrum: the concave sqrt(R R')); the "
                                             "file's forces are the ones LIGGGHTS applied, "
                                             "its contact radii lyodrum's (R* of the scene's "
                                             "mechanics, real moduli) from those forces",
            },
        }}, requested_s=m.get("duration_s"))
