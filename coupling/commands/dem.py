"""`lyodrum dem SCENE --out DIR`: a full DEM run with flow statistics (docs/outputs.md §3).

The run fills and settles the bed (t = 0 at the end of the settling, or at the `[[beads.at]]`
placement), then turns the drum for `--duration / S` simulated seconds (S =
`dem.thermal_time_scaling`; every duration on the command line is process time). Observers on
triggers (`dem.observers`) sample the flow statistics every `SAMPLE_S` after the warm-up
(two drum revolutions; at 0 rpm none beyond the settling; half the run when the run is not
longer than that, and the summary says so), the trajectory, the recording frames and the checkpoints. Outputs in DIR:
`summary.json`, `trajectory.parquet` (with `--trajectory-every`), `checkpoint.npz` (with
`--checkpoint-every`, and always after Ctrl-C), all written atomically; with `--vtk VDIR` the
trajectory also as VTK files for ParaView (`coupling.output.vtk`: one `.vtp` per frame and a
`trajectory.pvd` time index; frames at `--trajectory-every`, else at the recording's interval).

The mechanics' own figures (time step, particle-steps per second, episode lengths, warm-up)
are in simulated seconds and say so (docs/model.md §6).
"""
from __future__ import annotations

import json
import math
import sys
import time
from pathlib import Path

import numpy as np

from coupling import interrupts
from coupling.dem_run.flow_statistics import flow_statistics
from coupling.dem_run.setup import (CheckpointObserver, Progress, initial_simulation,
                                    warmup_window)
from coupling.dem_run.stability import (BeadLeftDrum, check_containment, check_time_step,
                                    instability_error)
from coupling.errors import InputError
from dem.checkpoint import (CheckpointInvalid, CheckpointMismatch, checkpoint_path,
                             load_checkpoint, save_checkpoint)
from dem.state import check_dict
from dem.observers import ContactSampler, FlowSampler, SnapshotSampler, run_observed

#: interval of the flow-statistics samples [s simulated] (the anchor's 0.02 s)
SAMPLE_S = 0.02
#: recording frames [s simulated], at most `MAX_RECORD_FRAMES` over a run
RECORD_S = 0.04
MAX_RECORD_FRAMES = 2000
#: the flow-statistics window is at most this many samples (200 s simulated): memory stays
#: bounded in long (thermal) runs; the summary states the window
MAX_STATISTICS_FRAMES = 10000


# ------------------------------------------------------------------ the command
def _key(scene, args, sim_duration, dt) -> dict:
    """What a checkpoint must share with the run resuming it."""
    return {"scene_digest": scene.digest, "overrides": list(scene.overrides),
            "duration_s": sim_duration, "time_step_s": dt,
            "trajectory_every": args.trajectory_every, "checkpoint_every": args.checkpoint_every,
            "record": str(Path(args.record).resolve()) if args.record else None,
            **({"vtk": True} if getattr(args, "vtk", None) else {})}


def _trajectory_table(snap: SnapshotSampler, S: float, diameters=None):
    """The trajectory's rows; `diameters` (N,) [m] of a polydisperse bed add `diameter_m`."""
    import pandas as pd

    n_frames = len(snap.times)
    sized = {} if diameters is None else {"diameter_m": np.tile(diameters, n_frames)}
    if n_frames == 0:
        cols = ("time_s", "bead", "x_m", "y_m", "z_m", "vx_m_per_s", "vy_m_per_s", "vz_m_per_s",
                "T_C", "X", *sized)
        return pd.DataFrame({c: [] for c in cols})
    x, v = np.stack(snap.x), np.stack(snap.v)
    n = x.shape[1]
    return pd.DataFrame({
        "time_s": np.repeat(np.asarray(snap.times) * S, n),  # process time
        "bead": np.tile(np.arange(n), n_frames),
        "x_m": x[..., 0].ravel(), "y_m": x[..., 1].ravel(), "z_m": x[..., 2].ravel(),
        "vx_m_per_s": v[..., 0].ravel(), "vy_m_per_s": v[..., 1].ravel(),
        "vz_m_per_s": v[..., 2].ravel(),
        # the mechanics-only DEM does not change temperatures or water contents: NaN, not a guess
        "T_C": np.full(n * n_frames, np.nan), "X": np.full(n * n_frames, np.nan), **sized})


def _diameters(scene):
    """Each bead's diameter [m] of a polydisperse scene, else None (outputs add `diameter_m`
    only then: one-size outputs keep their columns)."""
    return np.array(scene.beads.diameters()) if scene.beads.polydisperse else None


def _write_trajectory(table, args, out, scene, S, params) -> None:
    """trajectory.parquet (with --trajectory-every) and the VTK files (with --vtk DIR)."""
    from coupling.output.tables import write_table

    if args.trajectory_every:
        write_table(table, out / "trajectory.parquet",
                    metadata={"scene_digest": scene.digest, "time": "process time [s]",
                              "thermal_time_scaling": S})
    if getattr(args, "vtk", None):
        from coupling.output.vtk import write_vtk

        R_bead = (0.5 * _diameters(scene) if scene.beads.polydisperse else params.bead_radius)
        write_vtk(args.vtk, table, R_bead=R_bead, R_drum=params.drum_radius,
                  L=params.drum_length)


def check_dem_size(scene, params, sim_duration: float, args, S: float) -> None:
    """Refuse, before any work, a run whose steps, cells or kept frames cannot fit
    (`coupling.sizes.check_dem`), and intervals shorter than the time step."""
    from coupling import sizes

    dt, n = params.dt, scene.beads.count
    for option, every in (("--trajectory-every", args.trajectory_every),
                          ("--checkpoint-every", args.checkpoint_every)):
        if every is not None and every / S < dt:
            raise InputError(option, (), f"{every:g} s (process time) is shorter than one time "
                             f"step ({dt * S:.3g} s of process time): at most one per step")
    frames = {}
    if args.trajectory_every:  # positions, velocities, T and X per bead and frame
        frames["--trajectory-every"] = (sim_duration / (args.trajectory_every / S), n * 64.0)
    sizes.check_dem(scene, params, sim_duration, frames=frames, option="--duration",
                    warn=sizes.stderr_warning("lyodrum dem"))


def check_output_dir(out: Path, option: str) -> None:
    """Make the output directory and check, by creating and removing a file in it, that it
    can be written (before the run, not after it)."""
    from coupling.output.tables import probe_writable

    try:
        out.mkdir(parents=True, exist_ok=True)
    except OSError as exc:
        raise InputError(out, option, f"cannot make the directory: {exc.strerror or exc}") from None
    probe_writable(out / "summary.json", option)


def run(scene, args) -> int:
    """`lyodrum dem`: returns the exit status (0, or 130 after Ctrl-C)."""
    from coupling.output.tables import atomic_write_text, check_output_path, write_table

    out = Path(args.out)
    if out.exists() and not out.is_dir():
        raise InputError(out, "--out", "is not a directory")
    vtk = getattr(args, "vtk", None)
    if vtk and Path(vtk).exists() and not Path(vtk).is_dir():
        raise InputError(vtk, "--vtk", "is not a directory")
    if args.record:
        check_output_path(args.record, "--record")
    S = float(scene.dem.thermal_time_scaling)
    duration = args.duration if args.duration is not None else scene.process.duration
    sim_duration = duration / S
    params, effects = scene.resolved.mechanics
    check_dem_size(scene, params, sim_duration, args, S)
    time_step_warning = check_time_step(
        scene, params, warn=lambda text: print(f"lyodrum dem: warning: {text}", file=sys.stderr))
    dt = params.dt
    end_step = int(round(sim_duration / dt))
    check_output_dir(out, "--out")
    key = _key(scene, args, sim_duration, dt)
    wall0 = time.perf_counter()

    payload = None
    if args.resume:
        try:
            payload = load_checkpoint(out, key)
        except CheckpointInvalid as exc:
            raise InputError(exc.path, (), f"{exc.reason}; delete it, or rerun without --resume "
                             "to start afresh") from None
        except CheckpointMismatch as exc:
            raise InputError(exc.path, exc.keys, "the checkpoint in --out was made with another "
                             "scene or other options; rerun with the same command line, or "
                             "without --resume to start afresh") from None
        if payload is None:
            print(f"lyodrum dem: no checkpoint in {out}: starting afresh", file=sys.stderr)

    from dem.simulate import Simulation

    fill_info = {}
    if payload is None:
        sim, fill_info = initial_simulation(scene, params, effects)
        resumed_from = None
    else:
        try:
            check_dict(payload["state"], scene.beads.count)
            sim = Simulation.from_state(params, effects, payload["state"])
        except (KeyError, TypeError, ValueError) as exc:
            raise InputError(checkpoint_path(out), (), f"not a checkpoint of this run ({exc}); "
                             "delete it, or rerun without --resume to start afresh") from None
        fill_info = payload["extra"].get("fill", {})
        resumed_from = sim.step
        print(f"lyodrum dem: resuming from {checkpoint_path(out)} at t = {sim.time:g} s "
              "simulated", file=sys.stderr)

    from coupling.dem_run import thermal as dem_thermal  # None when the scene asks for no heat

    thermal = dem_thermal.setup_thermal(scene, sim, params, sim_duration,
                                        every=getattr(args, "every", None))
    warmup, warmup_rule = warmup_window(scene, sim_duration)
    flow = FlowSampler(SAMPLE_S, start=warmup, max_count=MAX_STATISTICS_FRAMES)
    contacts = ContactSampler(SAMPLE_S, start=warmup, max_count=MAX_STATISTICS_FRAMES)
    observers = [flow, contacts] if thermal is None else [thermal.sampler, flow, contacts]
    traj = None
    vtk_dir = getattr(args, "vtk", None)
    if args.trajectory_every or vtk_dir:
        # --vtk without --trajectory-every: the frames at the recording's interval
        every = (args.trajectory_every / S if args.trajectory_every
                 else max(RECORD_S, sim_duration / MAX_RECORD_FRAMES))
        traj = (SnapshotSampler(every) if thermal is None
                else dem_thermal.snapshot_sampler(thermal, every))
        traj.name = "trajectory"
        observers.append(traj)
    recording, rec_obs = None, None
    if args.record:
        from coupling.output.recording.dem import DemRecording

        recording = DemRecording(args.record, R_drum=params.drum_radius, L=params.drum_length,
                                 R_bead=(0.5 * _diameters(scene) if scene.beads.polydisperse
                                         else params.bead_radius), omega=params.drum_speed)

        from coupling.output.recording import PROCESS_TIME

        def sink(t, x, v):
            recording.log_frame(t, x, v, extra_times={PROCESS_TIME: t * S})

        rec_period = max(RECORD_S, sim_duration / MAX_RECORD_FRAMES)
        if thermal is None:
            rec_obs = SnapshotSampler(rec_period, sink=sink)
        else:
            from coupling.output.recording.dem_thermal import thermal_sink

            rec_obs = dem_thermal.snapshot_sampler(thermal, rec_period, sink=thermal_sink(
                recording, thermal.coupling, getattr(args, "color", None) or "T",
                scene.drum.wall_temperature, S, PROCESS_TIME))
        rec_obs.name = "recording"
        observers.append(rec_obs)
    ck_every = args.checkpoint_every / S if args.checkpoint_every else None
    if payload is not None:
        try:
            for o in observers:
                o.set_state(payload["observers"][o.name])
        except (KeyError, TypeError, ValueError, IndexError) as exc:
            raise InputError(checkpoint_path(out), (), f"not a checkpoint of this run (observer "
                             f"state: {exc}); delete it, or rerun without --resume to start "
                             "afresh") from None
        if rec_obs is not None:
            rec_obs.replay()  # the new recording starts with the frames before the resume

    def extra():
        return {"fill": fill_info}

    ck = CheckpointObserver(ck_every or math.inf, out, key, observers)
    if payload is not None and "checkpoint" in payload["observers"]:
        ck.set_state(payload["observers"]["checkpoint"])
    if ck_every:
        observers.append(ck)
    start_step = sim.step
    progress = Progress(end_step, start_step, dt, sim.n, "dem")

    def on_chunk(s):
        progress(s)
        check_containment(s)  # a bead that left the drum stops the run here (BeadLeftDrum)

    failure = None
    with interrupts.deferred():  # SIGINT, SIGTERM: stop between chunks, keep the state whole
        try:
            done = run_observed(sim, end_step, observers, on_chunk=on_chunk,
                                should_stop=interrupts.requested)
        except (FloatingPointError, BeadLeftDrum) as exc:
            done, failure = False, exc
        except BaseException:
            progress.close()
            if recording is not None:
                recording.abort()
            raise
    progress.close(sim, "interrupted" if interrupts.requested() else "failed" if failure else None,
                   complete=bool(done))
    where = None
    if failure is not None:
        # an unstable bed: keep what was computed (summary, trajectory, recording up to here)
        # but no checkpoint of a broken state; then one line naming the bead and the cause
        error = instability_error(scene, sim, failure, out / "summary.json")
        summary = _summary(scene, sim, params, effects, S, dt, end_step, start_step,
                           resumed_from, warmup, warmup_rule, flow, contacts, progress,
                           fill_info, False, time.perf_counter() - wall0)
        summary["failure"] = error.reason
        if thermal is not None:
            summary["thermal_note"] = "thermal tables not written: the run became unstable"
        if traj is not None:
            _write_trajectory(_trajectory_table(traj, S, _diameters(scene)), args, out, scene,
                              S, params)
        if recording is not None:
            recording.close()
        atomic_write_text(out / "summary.json", json.dumps(_finite(summary), indent=1) + "\n")
        raise error
    if not done:
        where = save_checkpoint(out, key=key, step=sim.step, state=sim.get_state(),
                                observers={**{o.name: o.get_state() for o in observers
                                              if o is not ck},
                                           "checkpoint": ck.get_state()}, extra=extra())
    elif ck_every:
        # the final state too, so that a later --resume of a finished run has nothing to do
        save_checkpoint(out, key=key, step=sim.step, state=sim.get_state(),
                        observers={**{o.name: o.get_state() for o in observers if o is not ck},
                                   "checkpoint": ck.get_state()}, extra=extra())

    summary = _summary(scene, sim, params, effects, S, dt, end_step, start_step, resumed_from,
                       warmup, warmup_rule, flow, contacts, progress, fill_info, done,
                       time.perf_counter() - wall0)
    if time_step_warning:
        summary["time_step_warning"] = time_step_warning
    if thermal is not None:
        summary.update(dem_thermal.finish(thermal, scene, sim, summary, out, write_table,
                                          recording))
    if traj is not None:
        _write_trajectory(dem_thermal.with_thermal(_trajectory_table(traj, S, _diameters(scene)),
                                                   traj), args, out,
                          scene, S, params)
        if vtk_dir:
            summary["vtk"] = str(Path(vtk_dir) / "trajectory.pvd")
    if recording is not None:
        recording.close()
    atomic_write_text(out / "summary.json", json.dumps(_finite(summary), indent=1) + "\n")
    print(_one_line_summary(summary, out), file=sys.stderr)
    if args.json:
        print(json.dumps(_finite(summary)))
    if not done:
        print(f"lyodrum dem: interrupted at t = {sim.time:g} s simulated; partial summary in "
              f"{out / 'summary.json'}, checkpoint {where} (continue with the same command "
              "and --resume)", file=sys.stderr)
        return 130
    return 0


def _finite(x):
    """JSON-safe: NaN and infinities as null."""
    if isinstance(x, dict):
        return {k: _finite(v) for k, v in x.items()}
    if isinstance(x, (list, tuple)):
        return [_finite(v) for v in x]
    if isinstance(x, float) and not math.isfinite(x):
        return None
    return x


def _summary(scene, sim, params, effects, S, dt, end_step, start_step, resumed_from, warmup,
             warmup_rule, flow, contacts, progress, fill_info, done, wall_s) -> dict:
    rate = progress.steps_per_s()
    from dem.effects import MECHANICAL

    compiled = [e for e in effects.on() if e in MECHANICAL]
    thermal_requested = [e for e in scene.effects.on() if e not in MECHANICAL]
    s = {
        "scene": str(scene.path), "scene_digest": scene.digest, "complete": bool(done),
        "steps": int(sim.step), "time_step_s": dt,
        "simulated_s": sim.time, "process_time_s": sim.time * S,
        "particle_steps_per_s": sim.n * rate if math.isfinite(rate) else None,
        "particle_steps_per_s_note": "this process, compilation and set-up excluded "
                                     "(the first compiled chunk is not counted)",
        "beads": sim.n,
        "effects": compiled,
        "effects_not_simulated": thermal_requested,
        "thermal_time_scaling": S,
        "youngs_modulus_real_Pa": params.youngs_modulus,
        "youngs_modulus_used_Pa": params.youngs_modulus_used,
        "stiffness_scaling": params.stiffness_scaling,
        # Froude number of the drum wall, Omega^2 R_drum / g: above 1 the beads are thrown
        # (cataracting) or carried round (centrifuging), see wall_contact_fraction
        "froude_number": params.drum_speed ** 2 * params.drum_radius / params.gravity,
        "wall_youngs_modulus_Pa": params.wall_youngs_modulus,
        "filling": fill_info,
        "resumed_from_step": resumed_from,
        "notes": list(scene.notes),
        "wall_time_s": wall_s,
        "statistics_window": {"start_s": warmup,
                              "end_s": flow.rows[-1][0] if flow.rows else None,
                              "warmup_s": warmup, "warmup_rule": warmup_rule,
                              "sample_interval_s": SAMPLE_S, "frames": len(flow.rows),
                              "units": "simulated seconds"},
    }
    if scene.beads.polydisperse:
        d = _diameters(scene)
        s["bead_sizes"] = {"distribution": scene.beads.size_distribution.kind,
                           "diameter_min_m": float(d.min()), "diameter_mean_m": float(d.mean()),
                           "diameter_max_m": float(d.max()), "diameter_sd_m": float(d.std()),
                           "time_step_from": "the smallest bead (docs/model.md §11)"}
    if thermal_requested:
        s["note"] = ("mechanics only: this DEM does not yet simulate the scene's thermal effects "
                     f"({', '.join(thermal_requested)}); no energy_closure")
    if contacts.count >= 2:
        st = flow_statistics(contacts.samples(), flow.table())
        s.update(st)
    else:
        s.update({"coordination_number": None, "wall_contact_fraction": None,
                  "angle_of_repose_deg": None})
        s["statistics_window"]["note"] = "the run ended before the warm-up: no flow statistics"
    return s


def _one_line_summary(s, out) -> str:
    f = lambda v, fmt: "n/a" if v is None or (isinstance(v, float) and not math.isfinite(v)) else format(v, fmt)  # noqa: E731
    return (f"lyodrum dem: {s['steps']} steps of {s['time_step_s']:.3g} s, "
            f"{f(s['particle_steps_per_s'], '.3g')} particle-steps/s; coordination "
            f"{f(s.get('coordination_number'), '.3f')}, wall fraction "
            f"{f(s.get('wall_contact_fraction'), '.3f')}, repose "
            f"{f(s.get('angle_of_repose_deg'), '.1f')} deg; summary in {out / 'summary.json'}")
