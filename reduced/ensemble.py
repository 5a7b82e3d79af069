"""The fast ensemble integrator of the reduced model: replicates of bead ensembles, each with its
own stochastic contact environment, integrated in macro steps by the compiled kernel.

Time-scale gap: contact episodes last ~0.1-1 s, a bead's thermal response ~10^3 s or more. The
macro step is a small fraction of the shortest thermal time constant (`step_fraction`), so the
piecewise-exact path map of each step is accurate, and when a step spans many wall cycles the
step's wall exposure is drawn at once from the renewal process' central limit (kernel docstring).
In a thermally scaled run (S large) the step falls below the cycle and every episode is walked.
"""
from __future__ import annotations

import math
import time
from dataclasses import dataclass, field, replace

import numpy as np

from reduced import bead
from reduced.contacts import Environment
from reduced.heat_paths import N_EXPOSURES, PHI_NODES, PK_SIZE
from reduced.history import FIXED, GEOMETRY, ContactHistory
from reduced.kernel import (N_OUT, WALK_STATE, Beads, Recording, Rows, Run, Slots, WalkPaths,
                            Walls, histogram, make_advance, row_stats)
from reduced.kernel_replay import (Frames, ImpactFrames, NearFrames, ReplayPaths,
                                   class_members, initial_roles, make_replay)
from reduced.law import C_DRY, M_D, T_SUB, VAPOUR, X_DES
from reduced.product import initial_peak
from reduced.pressure import LAW_T_SUB, law_at, law_rows, law_steps, no_law_steps
from reduced.recipe import step_means
from reduced.rng import spawn_states

COARSE_CYCLES = 4.0  # a step spanning at least this many wall cycles draws its exposure at once
STEP_FRACTION = 0.05  # default macro step: this fraction of the shortest thermal time constant
PILOT_REPLICATES = 2  # replicates of the pilot run that finds the drying time (min_rows > 0)
ROWS_MARGIN = 1.1  # the step resolves the pilot's drying time with this many more than min_rows
MAX_ROWS = 50_000  # rows kept up to the duration cap: a finer step is recorded every k steps


@dataclass(frozen=True)
class EnsembleSettings:
    replicates: int
    beads: int  # per replicate
    batch: int  # beads.count: the batch size for min/max
    duration: float  # [s] simulated (process time / S): a cap, the run stops when all are dry
    every: float  # [s] simulated output interval when min_rows = 0 (the step divides it)
    limit: float  # water-content limit
    T_wall: float  # [K]
    lam_wall: float  # [W/(m K)]
    T0: float  # [K]
    X0: float
    seed: int
    wall: bool = True
    pairs: bool = True
    drying: bool = True
    time_step: float | None = None  # [s] simulated; None = auto
    step_fraction: float = STEP_FRACTION
    stop_when_dry: bool = True
    record: bool = False  # keep the contact history of replicate 0 (for the reference solver)
    hist_bins: int = 40  # water-content histogram per output row, from 0 to X0
    # "exact", "coarse" or "replay" to override the automatic choice; "renewal": never replay,
    # exact or coarse by the step as at S = 1
    force_mode: str | None = None
    # > 0: the step is the thermal one, refined so that the drying (its time from a pilot run of
    # PILOT_REPLICATES replicates) spans at least this many steps; a row every step (`every` sets
    # neither: the caller thins the rows). 0: a row every `every`, which also caps the step.
    min_rows: int = 0
    # a wall-temperature recipe: node times [s simulated] and temperatures [K] (linear between
    # nodes, the last held; coupling.scene.recipe); None: T_wall throughout. T_wall is then the
    # recipe's highest temperature
    wall_recipe: tuple | None = None
    # a pressure that changes during the run: node times [s simulated] and pressures [Pa]
    # (linear between nodes, the last held; `reduced.pressure`); None: the law's pressure
    # throughout
    pressure_recipe: tuple | None = None


@dataclass
class EnsembleResult:
    t_rows: np.ndarray  # (n_rows,) simulated time of each output row
    rows: np.ndarray  # (R, n_rows, N_OUT) per-replicate sums (kernel.O_*)
    hist: np.ndarray  # (R, n_rows, n_bins) bead counts per water-content bin
    hist_edges: np.ndarray  # (n_bins + 1,)
    T: np.ndarray  # (R, M) final [K]
    X: np.ndarray  # (R, M) final
    drying_time: np.ndarray  # (R, M) [s] simulated, nan if never
    primary_time: np.ndarray  # (R, M)
    wall_heat: np.ndarray  # (R, M) [J] scaled (per bead)
    energy_closure: float
    dt: float
    mode: str
    n_steps: int
    wall_time_s: float
    flashed: bool
    interrupted: bool = False
    history: ContactHistory | None = None
    notes: list[str] = field(default_factory=list)
    # min_rows > 0 without a fixed step: the pilot run at the thermal step (`time_step_s`
    # simulated) and its beads' drying and primary times (PILOT_REPLICATES replicates, drawn
    # independently of the run's: the comparison counts both scatters)
    pilot: dict | None = None
    icy_peak: np.ndarray | None = None  # (R, M) [K] highest temperature while icy (nan: never)
    icy_peak_time: np.ndarray | None = None  # (R, M) [s] simulated, when
    law_end: np.ndarray | None = None  # the bead law at the last step's pressure


def thermal_time_constant(law: np.ndarray, env: Environment, lam_max: float) -> float:
    """Thermal time constant m_d c_dry / K_wall of a bead under the mean wall conductance [s]
    (scaled). The wall sets the step: each pair exchange is an exact two-body solution for any
    step, whereas the wall's exposure is spread over the step."""
    if env.sizes is not None:  # the shortest of the classes: each class's lightest bead
        sz = env.sizes
        taus = [law[M_D] * law[C_DRY] * float(sz.mass_ratio[sz.bead_class == c].min())
                / K for c, ws in enumerate(sz.class_walls)
                if (K := sum(lam_max * w.rate_g for w in ws)) > 0.0
                and (sz.bead_class == c).any()]
        return min(taus, default=math.inf)
    if env.fixed_K > 0.0:
        K = env.fixed_K
    elif env.paths is not None:
        K = env.paths.mean_conductance(lam_max)
    else:
        K = sum(lam_max * w.rate_g for w in env.walls)
    if K <= 0.0:
        return math.inf
    return law[M_D] * law[C_DRY] / K


def choose_step(law, env, st: EnsembleSettings, lam_max: float
                ) -> tuple[float, int, bool, float]:
    """Macro step dt, output stride (steps per output row), whether to draw coarsely, and a
    bead's thermal step (dt before the cap by the output interval)."""
    if st.time_step is not None:
        thermal_step = st.time_step
    else:
        thermal_step = st.step_fraction * thermal_time_constant(law, env, lam_max)
    dt = min(thermal_step, st.every)
    stride = max(1, int(math.ceil(st.every / dt * (1.0 - 1e-12))))
    dt = st.every / stride
    coarse = dt >= COARSE_CYCLES * env.shortest_cycle_s
    if st.force_mode in ("exact", "coarse", "replay"):
        coarse = st.force_mode == "coarse"
    return dt, stride, coarse, thermal_step


def thermal_step_of(law, env, st: EnsembleSettings, lam_max: float) -> float:
    """A bead's thermal step: `st.time_step`, else `st.step_fraction` of its time constant."""
    if st.time_step is not None:
        return st.time_step
    return st.step_fraction * thermal_time_constant(law, env, lam_max)


def resolved_step(law, env, st: EnsembleSettings, thermal_step: float
                  ) -> tuple[float, EnsembleResult | None]:
    """The step of a run that resolves its own drying (`st.min_rows > 0`): a fixed
    `st.time_step` as it is; else the thermal step, refined so that the drying time of a pilot
    run at that step spans `ROWS_MARGIN * st.min_rows` steps. The pilot (or None) comes back
    with it; a scene that cannot dry needs none (it runs to the cap)."""
    if st.time_step is not None or st.min_rows <= 0:
        return thermal_step, None
    if st.T_wall <= law[T_SUB] or not st.drying:
        return min(thermal_step, st.duration / (ROWS_MARGIN * st.min_rows)), None
    k = max(1, int(math.ceil(st.duration / thermal_step / MAX_ROWS)))
    pst = replace(st, replicates=min(st.replicates, PILOT_REPLICATES), min_rows=0,
                  time_step=thermal_step, every=min(k * thermal_step, st.duration), record=False)
    pilot = run_ensemble(law, env, pst)
    if pilot.interrupted:
        return thermal_step, pilot
    done = np.isfinite(pilot.drying_time).all()
    t_end = float(np.max(pilot.drying_time)) if done else st.duration
    return min(thermal_step, max(t_end, thermal_step) / (ROWS_MARGIN * st.min_rows)), pilot


def use_replay(env: Environment, st: EnsembleSettings, thermal_step: float) -> bool:
    """Replay the recorded contact network when a bead's thermal step (before any cap by the
    output interval) does not span many wall cycles: a thermally scaled run, where the DEM's
    correlations between successive passes and between neighbours matter (`reduced.network`);
    not at S = 1, where a bead makes ~1e5 passes before it is dry, however finely the output
    is sampled. Never when a contact history is recorded for the reference solver (which takes
    the renewal process), unless forced."""
    if env.network is None or st.record:
        return False
    if st.force_mode is not None:
        return st.force_mode == "replay"
    # the network is one bed: a batch of another size is another bed (other mechanics)
    return (thermal_step < COARSE_CYCLES * env.shortest_cycle_s
            and env.network.n_beads == st.batch)


def _initial_renewal(env: Environment, R: int, M: int, seed: int):
    """Stationary start of every bead's renewal processes: on the wall with probability phi, the
    residual of a length-biased episode (or gap) otherwise uniform within it."""
    n_w = max(1, len(env.walls))
    phase = np.zeros((R, n_w, M), dtype=np.int8)
    remain = np.zeros((R, n_w, M))
    gcur = np.zeros((R, n_w, M))
    rng = np.random.default_rng(np.random.SeedSequence([seed, 7]))
    if env.sizes is not None:
        _initial_renewal_by_class(env, phase, remain, gcur, rng)
        return phase, remain, gcur
    for k, w in enumerate(env.walls):
        on = rng.random((R, M)) < w.contact_fraction
        ie = rng.choice(w.episode_s.size, size=(R, M), p=w.episode_s / w.episode_s.sum())
        ig = rng.choice(w.gap_s.size, size=(R, M), p=w.gap_s / w.gap_s.sum())
        u = rng.random((R, M))
        phase[:, k] = on
        remain[:, k] = np.where(on, w.episode_s[ie], w.gap_s[ig]) * u
        gcur[:, k] = np.where(on, w.episode_g[ie], 0.0)
    return phase, remain, gcur


def _initial_renewal_by_class(env: Environment, phase, remain, gcur, rng) -> None:
    """`_initial_renewal` of a polydisperse batch: each bead from its class's walls."""
    R, _, M = phase.shape
    cls = env.sizes.tiled(M)[1]
    for c, ws in enumerate(env.sizes.class_walls):
        idx = np.flatnonzero(cls == c)
        n = idx.size
        for k, w in enumerate(ws):
            on = rng.random((R, n)) < w.contact_fraction
            ie = rng.choice(w.episode_s.size, size=(R, n), p=w.episode_s / w.episode_s.sum())
            ig = rng.choice(w.gap_s.size, size=(R, n), p=w.gap_s / w.gap_s.sum())
            u = rng.random((R, n))
            phase[:, k, idx] = on
            remain[:, k, idx] = np.where(on, w.episode_s[ie], np.minimum(w.gap_s[ig] * u, 1e300))
            gcur[:, k, idx] = np.where(on, w.episode_g[ie], 0.0)


def _path_arrays(env: Environment, R: int, M: int, seed: int, dt: float, replay: bool):
    """The kernels' path arguments (renewal, replay; the other None): the scene's gas gap,
    radiation and impacts (`reduced.heat_paths`), or, when it asks for none of them, arrays of
    the right types that the kernels never read (those branches are compiled out)."""
    pe = env.paths
    u8 = np.zeros((1, 1), np.uint8)
    i64 = np.zeros(2, np.int64)
    no_near = NearFrames(i64, i64[:0], i64[:0], np.zeros(0), np.zeros(0))
    no_impacts = ImpactFrames(i64, i64[:0], np.zeros(0), i64, i64[:0], i64[:0], np.zeros(0))
    if pe is None:
        renewal = WalkPaths(np.zeros(PK_SIZE), np.ones((1, PHI_NODES)), np.ones((1, PHI_NODES)),
                            np.zeros(N_EXPOSURES), np.zeros((N_EXPOSURES, N_EXPOSURES)),
                            np.zeros((2, 1, N_EXPOSURES)), 1.0, np.zeros((R, M), np.int64),
                            np.zeros((R, M)), np.full((R, 0, M), -1, np.int64),
                            np.zeros((R, 0, M)), np.zeros(1), 0.0, 0.0)
        replayed = (ReplayPaths(np.zeros(PK_SIZE), np.zeros((3, 2)), u8, u8, u8), no_near,
                    no_impacts)
        return renewal, replayed
    net = env.network
    if replay:
        near = NearFrames(*net.near_frames()) if pe.constants.gas else no_near
        if pe.constants.collisional:
            impacts = ImpactFrames(*net.wall_impact_frames(env.heated_caps),
                                   *net.pair_impact_frames())
        else:
            impacts = no_impacts
        pf = net.paths
        return None, (ReplayPaths(pe.pk, pe.G, pf.cyl_code, pf.cap_code, pf.layer), near,
                      impacts)
    # every bead plays a random recorded bead's series from a random frame (reduced.heat_paths)
    rng = np.random.default_rng(np.random.SeedSequence([seed, 11]))
    srole = rng.integers(0, net.n_beads, size=(R, M)).astype(np.int64)
    spos = rng.random((R, M)) * net.n_frames
    n_gs = pe.near_slots
    p_break = 1.0 - math.exp(-dt / pe.near_lifetime_s) if n_gs else 0.0
    # the bead-bead impacts' rate per bead, spread over the contact slots
    zeta = pe.pair_impact_rate / env.pairs.n_slots if env.pairs is not None else 0.0
    renewal = WalkPaths(pe.pk, pe.phi_wall_p, pe.phi_pair_p, pe.mu, pe.sigma, pe.cumulative,
                        pe.frame_dt, srole, spos, np.full((R, n_gs, M), -1, np.int64),
                        np.zeros((R, n_gs, M)), pe.near_samples, p_break, zeta)
    return renewal, None


@dataclass(frozen=True)
class RunPlan:
    """What a run will do and hold, known before it allocates anything (`run_plan`)."""

    dt: float  # [s simulated] macro step
    stride: int  # steps per output row
    coarse: bool
    thermal_step: float  # [s] a bead's thermal step before the cap by the output interval
    replay: bool
    every: float  # [s simulated] output interval
    rows: int  # output rows after the first
    bead_steps: float  # replicates x beads x steps, over the whole duration (the most it runs)
    bytes: float  # the arrays it allocates [bytes]


def run_plan(law: np.ndarray, env: Environment, st: EnsembleSettings,
             resolved: tuple | None = None) -> RunPlan:
    """The step, stride, output rows, bead-steps and memory of `run_ensemble(law, env, st)`,
    in floats (a huge duration or a tiny step must not overflow here: the caller refuses it).
    `resolved`: `resolved_step`'s (step, pilot) of a run that resolves its own drying; without
    it (a plan made before the pilot ran) the thermal step stands for the refined one."""
    R, M = st.replicates, st.beads
    lam_max = bead.conductivity(law, st.X0)
    try:
        dt, stride, coarse, thermal_step = choose_step(law, env, st, lam_max)
    except (OverflowError, ValueError):  # an output interval of ~inf steps
        inf = math.inf
        return RunPlan(st.every, 2**62, False, st.every, False, st.every, 1, inf, inf)
    replay = use_replay(env, st, thermal_step)
    every = st.every
    pilot = None
    if replay:
        # one step per recorded frame; output rows on whole frames
        dt = env.network.frame_dt
        stride = max(1, int(round(st.every / dt)))
    elif st.min_rows > 0:
        dt, pilot = resolved if resolved is not None else (thermal_step, None)
        coarse = dt >= COARSE_CYCLES * env.shortest_cycle_s
        if st.force_mode in ("exact", "coarse", "replay"):
            coarse = st.force_mode == "coarse"
    if st.min_rows > 0:
        # a row every step when the pilot found the drying (the run stops there, long before a
        # far cap); else every k steps when the cap would hold too many
        dries = pilot is not None and np.isfinite(pilot.drying_time).all()
        stride = 1 if dries else max(1, int(math.ceil(st.duration / dt / MAX_ROWS - 1e-9)))
    if replay or st.min_rows > 0:
        every = stride * dt
    rows = math.ceil(st.duration / every - 1e-9)
    n_slots = env.pairs.n_slots if env.pairs is not None else 0
    n_w = max(1, len(env.walls))
    # per bead: T, X, heats and times (~12 float64), renewal (3 per wall), slots (2 each), the
    # bead table and histogram bookkeeping afterwards (~10)
    per_bead = 8.0 * (22 + 3 * n_w + 2 * n_slots)
    per_row = 8.0 * R * (N_OUT + st.hist_bins)
    steps = float(rows) * stride
    record = steps * M * 8.0 * (1 + 2 * n_slots) if st.record else 0.0
    return RunPlan(dt, stride, coarse, thermal_step, replay, every, rows, R * M * steps,
                   R * M * per_bead + (rows + 1.0) * per_row + record)


def wall_steps(st: EnsembleSettings, t0: float, dt: float, n: int) -> np.ndarray:
    """The wall temperature of each of n steps from t0: the recipe's mean over the step, or
    an empty array (T_wall throughout)."""
    if st.wall_recipe is None:
        return np.zeros(0)
    times, temps = st.wall_recipe
    return step_means(times, temps, t0, dt, n)


def pressure_steps(st: EnsembleSettings, k0: int, dt: float, n: int) -> np.ndarray:
    """The law before step k0 and at each of n steps' mean pressure
    (`reduced.pressure.law_steps`), or no rows (the pressure does not change)."""
    if st.pressure_recipe is None:
        return no_law_steps()
    return law_steps(*st.pressure_recipe, k0, dt, n)


def run_ensemble(law: np.ndarray, env: Environment, st: EnsembleSettings, progress=None,
                 should_stop=None) -> EnsembleResult:
    """Integrate R replicates of M beads from (T0, X0) for `st.duration` (simulated seconds).

    `progress(t_done, t_total)` is called after each chunk. Ctrl-C (KeyboardInterrupt), or
    `should_stop()` turning true (checked after each chunk: a signal handler's flag), stops at
    the end of the current chunk and returns what was computed (`interrupted = True`)."""
    R, M = st.replicates, st.beads
    if st.record and R != 1:
        raise ValueError("recording a contact history needs exactly one replicate")
    if st.record and env.paths is not None:
        raise ValueError("the reference solver replays contact histories of the paper's paths "
                         "only (no gas gap, radiation or impacts)")
    resolved, pilot = None, None
    if st.min_rows > 0:
        step0 = thermal_step_of(law, env, st, bead.conductivity(law, st.X0))
        if not use_replay(env, st, step0):
            resolved = resolved_step(law, env, st, step0)
            pilot = resolved[1]
            if pilot is not None and pilot.interrupted:
                pilot.notes.append("interrupted during the pilot run that sets the step: the "
                                   f"outputs hold its {pilot.T.shape[0]} replicate(s)")
                return pilot
    if st.pressure_recipe is not None:  # exactly the law of the kernels' row before step 0
        law = law_at(law, law_rows([st.pressure_recipe[1][0]])[0])
    plan = run_plan(law, env, st, resolved)
    dt, stride, coarse, thermal_step, replay, every = (
        plan.dt, plan.stride, plan.coarse, plan.thermal_step, plan.replay, plan.every)
    n_rows_total = plan.rows
    T0, X0, flashed = bead.flash(law, st.T0, st.X0) if st.drying else (st.T0, st.X0, False)
    T = np.full((R, M), T0)
    X = np.full((R, M), X0)
    wall_heat = np.zeros((R, M))
    drying_time = np.full((R, M), np.nan)
    primary_time = np.full((R, M), np.nan)
    if X0 <= st.limit:
        drying_time[:] = 0.0
    if X0 <= law[X_DES]:
        primary_time[:] = 0.0
    flat = env.flat()
    n_w = len(env.walls)
    phase, remain, gcur = _initial_renewal(env, R, M, st.seed)
    if n_w == 0:  # the constant model: kernel arrays of length 0 keep one signature
        for key in ("rate_g", "var_g"):
            flat[key] = np.zeros(0)
    pairs = env.pairs
    n_slots = pairs.n_slots if (pairs is not None) else 0
    partner = np.full((R, n_slots, M), -1, dtype=np.int64)
    pg = np.zeros((R, n_slots, M))
    g_samples = pairs.g_samples if pairs is not None else np.zeros(1)
    p_break = 1.0 - math.exp(-dt / pairs.lifetime_s) if pairs is not None else 0.0
    rng = spawn_states(st.seed, R)
    fixed = env.fixed_K > 0.0 or n_w == 0
    gas = env.paths is not None and env.paths.constants.gas
    radiation = env.paths is not None and env.paths.constants.radiation
    collisional = env.paths is not None and env.paths.constants.collisional
    path_renewal, path_replay = _path_arrays(env, R, M, st.seed, dt, replay)
    # vapour transport is the bead law's own switch (reduced.law.VAPOUR)
    vapour = {"vapour": True} if st.drying and law[VAPOUR] > 0.0 else {}
    if st.pressure_recipe is not None:
        vapour["pressure"] = True
    if replay:
        net = env.network
        wall_g = net.wall_frames(env.heated_caps)
        pptr, pi, pj, pgeo = net.pair_frames()
        classes = None
        if env.sizes is not None:  # roles within each size class (kernel_replay)
            classes = class_members(env.sizes.bead_class, len(env.sizes.class_walls))
            vapour["sized"] = True
        frame, role, actor = initial_roles(net.n_beads, net.n_frames, R, M, rng, classes)
        advance = make_replay(st.wall, st.pairs, st.drying, gas, radiation, env.heated_caps,
                              collisional, **vapour)
    else:
        sized = {"sized": True} if env.sizes is not None else {}
        advance = make_advance(st.wall, st.pairs and pairs is not None, st.drying, coarse,
                               fixed, st.record, gas, radiation, collisional, **vapour, **sized)
    # rows up to the cap when the caller fixed them; else grown as the run goes (it stops when
    # every bead is dry, usually long before the cap)
    capacity = n_rows_total if st.min_rows <= 0 else min(n_rows_total, 4 * st.min_rows)
    rows = np.zeros((R, capacity + 1, N_OUT))
    edges = np.linspace(0.0, max(st.X0, 1e-6), st.hist_bins + 1)
    hist = np.zeros((R, capacity + 1, st.hist_bins))
    for r in range(R):
        row_stats(law, T[r], X[r], wall_heat[r], st.batch, rows[r, 0])
        histogram(X[r], edges, hist[r, 0])
    n_steps_total = n_rows_total * stride
    if st.record:
        rec_g = np.zeros((n_steps_total, M))
        rec_partner = np.full((n_steps_total, n_slots, M), -1, dtype=np.int64)
        rec_pg = np.zeros((n_steps_total, n_slots, M))
    else:
        rec_g = np.zeros((1, 1))
        rec_partner = np.zeros((1, 1, 1), dtype=np.int64)
        rec_pg = np.zeros((1, 1, 1))
    # chunks of output rows sized to ~2e6 bead-steps, so progress and Ctrl-C stay responsive
    rows_per_chunk = max(1, int(2e6 / max(1, R * M * stride)))
    start = time.perf_counter()
    done_rows = 0
    interrupted = False
    T_sub_low = law[T_SUB]
    if st.pressure_recipe is not None:  # the lowest T_sub of the run: at its lowest pressure
        T_sub_low = float(law_rows([min(st.pressure_recipe[1])])[0, LAW_T_SUB])
    never_dries = st.T_wall <= T_sub_low or not st.drying
    heat_shift = np.zeros((R, M))
    icy_peak, icy_peak_time = initial_peak(T0, X0, law[X_DES], (R, M))
    state = [T, X, wall_heat, drying_time, primary_time, phase, remain, gcur, partner, pg, rng,
             icy_peak, icy_peak_time, heat_shift]
    if replay:
        state += [frame, role, actor]
    elif env.paths is not None:
        state += [getattr(path_renewal, k) for k in WALK_STATE]

    beads = Beads(T, X, wall_heat, drying_time, primary_time, rng, icy_peak, icy_peak_time,
                  heat_shift)
    if replay:
        sized_frames = ()
        if classes is not None:
            sz = env.sizes
            ld = np.zeros(net.n_beads) if sz.log_d is None else np.asarray(sz.log_d, float)
            sized_frames = (sz.tiled(M)[0], *classes, ld[np.arange(M) % ld.size].copy(),
                            ld.copy(), float(sz.alpha))
        frames = Frames(frame, role, actor, wall_g, pptr, pi, pj, pgeo, *sized_frames)
    else:
        walls = Walls(phase, remain, gcur, flat["ep_s"], flat["ep_g"], flat["ep_ptr"],
                      flat["gap_s"], flat["gap_ptr"], flat["rate_g"], flat["var_g"], env.fixed_K,
                      *((*env.sizes.tiled(M), env.sizes.wall_factors(M))
                        if env.sizes is not None else ()))
        slots = Slots(partner, pg, g_samples, p_break,
                      *((env.sizes.pair_weights(M),) if env.sizes is not None else ()))

    def grow(n_rows):
        nonlocal rows, hist
        if rows.shape[1] < n_rows + 1:
            size = min(n_rows_total, max(n_rows, 2 * (rows.shape[1] - 1))) + 1
            rows = np.concatenate([rows, np.zeros((R, size - rows.shape[1], N_OUT))], axis=1)
            hist = np.concatenate([hist, np.zeros((R, size - hist.shape[1], st.hist_bins))],
                                  axis=1)

    def call(row0, n):
        grow(row0 + n)
        s0 = row0 * stride
        run = Run(law, st.T_wall, st.lam_wall, dt, s0 * dt, n * stride, stride, st.limit,
                  st.batch, wall_steps(st, s0 * dt, dt, n * stride),
                  pressure_steps(st, s0, dt, n * stride))
        out = Rows(rows[:, row0 + 1:], edges, hist[:, row0 + 1:])
        if replay:
            advance(run, beads, out, frames, *path_replay)
            return
        recording = (Recording(rec_g[s0:], rec_partner[s0:], rec_pg[s0:]) if st.record
                     else Recording(rec_g, rec_partner, rec_pg))
        advance(run, beads, out, walls, slots, recording, path_renewal)

    def all_dry():
        return st.stop_when_dry and not never_dries and not np.isnan(drying_time).any()

    # Each chunk starts from a snapshot: Ctrl-C (which Python raises only when the kernel call
    # returns) restores it, so the state always matches the rows counted; and when the last bead
    # dries inside a chunk, the chunk is redone row by row from the snapshot (bit-identical, the
    # random streams are part of the state) so that the run ends at the first all-dry row.
    while done_rows < n_rows_total and not interrupted:
        n = min(rows_per_chunk, n_rows_total - done_rows)
        snap = [a.copy() for a in state]
        try:
            call(done_rows, n)
            if all_dry() and n > 1:
                for a, b_ in zip(state, snap):
                    a[...] = b_
                while not all_dry():
                    snap = [a.copy() for a in state]
                    call(done_rows, 1)
                    done_rows += 1
                n = 0
            done_rows += n
        except KeyboardInterrupt:
            for a, b_ in zip(state, snap):
                a[...] = b_
            interrupted = True
            break
        if progress is not None:
            try:
                progress(done_rows * every, n_rows_total * every)
            except KeyboardInterrupt:  # the chunk is complete: keep it, stop here
                interrupted = True
                break
        if all_dry():
            break
        if should_stop is not None and should_stop():
            interrupted = True
            break
    wall_time = time.perf_counter() - start
    rows = rows[:, : done_rows + 1]
    hist = hist[:, : done_rows + 1]
    t_rows = np.arange(done_rows + 1) * every
    # the law of the last step (its pressure), and the reference moves on the way there
    law_end = law if st.pressure_recipe is None else law_at(
        law, pressure_steps(st, done_rows * stride, dt, 0)[0])
    stored = law[M_D] * (_stored(law_end, T, X) - heat_shift
                         - _stored(law, np.full_like(T, st.T0), np.full_like(X, st.X0)))
    if env.sizes is not None:  # each bead's dry mass
        stored = stored * env.sizes.tiled(M)[0]
    delivered = wall_heat.sum()
    closure = abs(stored.sum() - delivered) / max(abs(delivered), 1e-300)
    history = None
    if st.record:
        history = _history(rec_g[: done_rows * stride], rec_partner[: done_rows * stride],
                           rec_pg[: done_rows * stride], dt, fixed, st.lam_wall)
    res = EnsembleResult(t_rows, rows, hist, edges, T, X, drying_time, primary_time, wall_heat, closure, dt,
                         "replay" if replay else "coarse" if coarse else "exact",
                         done_rows * stride, wall_time, flashed,
                         interrupted, history, icy_peak=icy_peak, icy_peak_time=icy_peak_time,
                         law_end=law_end)
    if pilot is not None:
        res.pilot = {"time_step_s": thermal_step, "drying_time": pilot.drying_time,
                     "primary_time": pilot.primary_time, "wall_time_s": pilot.wall_time_s}
    if (not replay and thermal_step < COARSE_CYCLES * env.shortest_cycle_s
            and env.network is not None and not st.record and st.force_mode is None):
        res.notes.append(
            f"the recorded contacts are of a bed of {env.network.n_beads} beads, the batch has "
            f"{st.batch}: the renewal process was walked instead of replaying them")
    if replay:
        t_last = float(np.nanmax(drying_time)) if np.isfinite(drying_time).any() else t_rows[-1]
        if t_last > env.network.window_s:
            res.notes.append(
                f"the contacts were replayed from a {env.network.window_s:.3g} s calibration "
                f"window, shorter than the {t_last:.3g} s (simulated) the beads took to dry: the "
                "bed's memory beyond the window is cut (calibrate longer to keep it)")
    if flashed:
        res.notes.append(
            "the initial state is off equilibrium: beads were flashed adiabatically onto their "
            f"stage boundary first (T0 {st.T0 - 273.15:.2f} -> {T0 - 273.15:.2f} degC, "
            f"X0 {st.X0:.4f} -> {X0:.4f})")
    return res


def _stored(law, T, X):
    out = np.empty(T.size)
    Tf, Xf = T.ravel(), X.ravel()
    for k in range(T.size):
        out[k] = bead.stored_heat(law, Tf[k], Xf[k])
    return out.reshape(T.shape)


def _history(rec_g, rec_partner, rec_pg, dt, fixed, lam_wall) -> ContactHistory:
    n_steps, n_slots, M = rec_partner.shape
    ptr = np.zeros(n_steps + 1, dtype=np.int64)
    pi, pj, pgs = [], [], []
    for k in range(n_steps):
        cnt = 0
        for sl in range(n_slots):
            part = rec_partner[k, sl]
            i = np.nonzero(part > np.arange(M))[0]
            pi.append(i)
            pj.append(part[i])
            pgs.append(rec_pg[k, sl, i])
            cnt += i.size
        ptr[k + 1] = ptr[k] + cnt
    cat = lambda xs, dt_: np.concatenate(xs).astype(dt_) if xs else np.zeros(0, dt_)  # noqa
    return ContactHistory(
        t_edges=np.arange(n_steps + 1) * dt, g_wall=rec_g.copy(), pair_ptr=ptr,
        pair_i=cat(pi, np.int64), pair_j=cat(pj, np.int64), pair_g=cat(pgs, np.float64),
        wall_mode=FIXED if fixed else GEOMETRY, wall_conductivity=lam_wall)
