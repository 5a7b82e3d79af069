"""A DEM run: `Simulation` = parameters + effects + state + the compiled step.

    sim = Simulation(params, effects, beads)           # beads: dem.state.BeadState
    sim.add_callback(fn, every=100)                      # fn(sim) every 100 steps
    sim.advance(10_000)                                  # compiled steps, in chunks
    sim.time, sim.step, sim.x, sim.v
    sim.pair_contacts(), sim.wall_contacts()             # what observers read
    state = sim.get_state(); ...; sim2 = Simulation.from_state(params, effects, state)

Simulated time is `t0 + step * dt` (never a running sum), so a run continued from
`get_state()` is bit-for-bit the run that was not interrupted: the state holds positions,
velocities, spins, the forces and torques of the last step (velocity Verlet), the Verlet list
and its reference positions, every tangential history and, for a bed the step runs in spatial
order (`dem.reorder`, from `SORT_MIN_BEADS` beads), that order. Every array a reader sees is in
the caller's bead order.
"""
from __future__ import annotations

import time as _time
from dataclasses import dataclass
from typing import Callable

import numba
import numpy as np

from dem.contact.normal_hertz import hertz_elastic_energy
from dem.drum import wall_radius
from dem.effects import Effects
from dem.params import K_SKIN, K_STEP0, K_T0, MechParams
from dem.reorder import SORT_MIN_BEADS, SORT_PERIOD_STEPS, inverse, renumber_pairs, spatial_order
from dem.state import WALL_CAP, WALL_CYLINDER, BeadState, ContactState, as_dict, from_dict
from dem.step import make_step
from dem.threads import StepChooser

STATE_VERSION = 1
#: beds from this size on may run the step on numba's threads (when it measures faster): below
#: it a step is too short for the threads to pay (benchmarks/dem_threads.py: 1.0-1.4x at 250
#: beads, 1.1-1.6x at 500 on an idle 2-core machine)
PARALLEL_MIN_BEADS = 500


@dataclass(frozen=True)
class PairContacts:
    """Bead-bead contacts touching now (overlap > 0). Arrays of equal length.

    i, j : bead indices (i < j); F_n : elastic Hertz normal force (>= 0) [N], with the *used*
    modulus; delta : overlap [m]."""

    i: np.ndarray
    j: np.ndarray
    F_n: np.ndarray
    delta: np.ndarray


@dataclass(frozen=True)
class WallContacts:
    """Bead-wall contacts touching now. kind: 0 = cylinder, 1 = end cap (dem.state.WALL_*);
    F_n : elastic normal force [N]; delta : overlap [m]."""

    i: np.ndarray
    kind: np.ndarray
    F_n: np.ndarray
    delta: np.ndarray


class Simulation:
    """A running DEM of beads in the drum.

    Parameters
    ----------
    params : MechParams (numbers; changing them needs a new Simulation, never a recompile)
    effects : Effects (the compiled sub-models)
    beads : BeadState (copied)
    contacts : ContactState or None (None: no history, the list is built now)
    step : steps already taken (for `time`), t0 : time at step 0 [s]
    chunk : largest number of steps per compiled call (callbacks split chunks further)
    sort : run the step on the beads in spatial order (`dem.reorder`); None: from
        `SORT_MIN_BEADS` beads on
    order : that order, as `get_state()` returns it (None: computed now)
    parallel : the compiled step's loops on numba's threads (bit for bit the serial step: every
        bead and pair is computed by one thread in a fixed order); None: from
        `PARALLEL_MIN_BEADS` beads on, when numba has more than one thread, whichever of the
        two measures faster as the run goes (`dem.threads.StepChooser`: threads that wait on
        a busy machine are dropped, and tried again later)
    """

    def __init__(self, params: MechParams, effects: Effects, beads: BeadState,
                 contacts: ContactState | None = None, *, step: int = 0, t0: float = 0.0,
                 chunk: int = 2000, sort: bool | None = None, order: np.ndarray | None = None,
                 parallel: bool | None = None) -> None:
        self.params = params
        self.effects = effects
        self.beads = beads.copy()
        self.contacts = ContactState.empty(beads.n) if contacts is None else contacts.copy()
        self.step = int(step)
        self.t0 = float(t0)
        self.chunk = int(chunk)
        self._p = params.kernel_array()
        self.dt = float(self._p[0])
        self._callbacks: list[tuple[int, Callable[["Simulation"], None]]] = []
        self.sort = beads.n >= SORT_MIN_BEADS if sort is None else bool(sort)
        self._order = self._rank = None
        if self.sort:
            self._set_order(order)
        t = _time.perf_counter()
        # None: threads allowed, the faster step chosen as the run goes (dem.threads)
        self._chooser = None
        if parallel is None and beads.n >= PARALLEL_MIN_BEADS and numba.get_num_threads() > 1:
            self._chooser = StepChooser((effects.mechanical_key, beads.n,
                                         numba.get_num_threads()))
            self._runs = {False: make_step(effects, False), True: make_step(effects, True)}
            parallel = self._chooser.mode()
        self.parallel = bool(parallel)
        self._run = make_step(effects, self.parallel)
        if contacts is None or not np.all(np.isfinite(self.contacts.x_ref)):
            self._call(0)  # set-up: list and forces at the initial positions
        self.compile_and_setup_s = _time.perf_counter() - t
        self.wall_time_s = 0.0  # time spent in compiled steps (excluding set-up)

    # ---- construction from a checkpoint ------------------------------------------------
    @classmethod
    def from_state(cls, params: MechParams, effects: Effects, state: dict, **kw) -> "Simulation":
        """Continue from `get_state()` (a dict, e.g. loaded from an .npz)."""
        if int(np.asarray(state["version"])) != STATE_VERSION:
            raise ValueError("state of another version")
        beads, contacts = from_dict(state)
        if "order" in state:  # a sorted run goes on sorted, in that order
            kw.setdefault("order", state["order"])
            kw.setdefault("sort", True)
        return cls(params, effects, beads, contacts, step=int(np.asarray(state["step"])),
                   t0=float(np.asarray(state["t0"])), **kw)

    def get_state(self) -> dict[str, np.ndarray | int | float]:
        """Everything needed to continue bit for bit: plain numpy arrays and scalars
        (keys `beads.*`, `contacts.*`, `step`, `t0`, `dt`, `version`; `order` when sorted)."""
        d = as_dict(self.beads, self.contacts)
        d.update(step=self.step, t0=self.t0, dt=self.dt, version=STATE_VERSION)
        if self._order is not None:
            d["order"] = self._order.copy()
        return d

    def set_state(self, state: dict) -> None:
        """Replace the state by one from `get_state()` (same bead count or not)."""
        self.beads, self.contacts = from_dict(state)
        self.step = int(np.asarray(state["step"]))
        self.t0 = float(np.asarray(state["t0"]))
        if self.sort:
            self._set_order(state.get("order"))

    def _set_order(self, order) -> None:
        """The given spatial order (checked to be a permutation), or one from the positions."""
        n = self.beads.n
        # a given order was made at some earlier step: the next multiple of the period re-sorts
        self._sorted_at = -1
        if order is None:
            cell = 2.0 * float(self.beads.radius.max()) + float(self._p[K_SKIN])
            order = spatial_order(self.beads.x, cell)
            self._sorted_at = self.step
        order = np.ascontiguousarray(np.asarray(order, dtype=np.int64))
        if order.shape != (n,) or not np.array_equal(np.sort(order), np.arange(n)):
            raise ValueError(f"order is not a permutation of the {n} beads")
        self._order, self._rank = order, inverse(order)

    # ---- running -----------------------------------------------------------------------
    def add_callback(self, fn: Callable[["Simulation"], None], every: int) -> None:
        """Call `fn(sim)` whenever `sim.step` reaches a multiple of `every` (> 0) during
        `advance`."""
        if every <= 0:
            raise ValueError("every must be > 0")
        self._callbacks.append((int(every), fn))

    def advance(self, n_steps: int) -> None:
        """Run n_steps compiled steps (in chunks, stopping at callback steps).

        Raises FloatingPointError when a position became non-finite (an unstable step)."""
        end = self.step + int(n_steps)
        while self.step < end:
            n = min(self.chunk, end - self.step)
            for every, _ in self._callbacks:
                n = min(n, every - self.step % every)
            if self.sort:
                # a re-sort only at multiples of the period: the order, and so the bits, do
                # not depend on how a run is cut into chunks
                if self.step % SORT_PERIOD_STEPS == 0 and self.step != self._sorted_at:
                    self._set_order(None)
                n = min(n, SORT_PERIOD_STEPS - self.step % SORT_PERIOD_STEPS)
            if self._chooser is not None:
                self.parallel = self._chooser.mode()
                self._run = self._runs[self.parallel]
                n = min(n, self._chooser.chunk_limit() or n)
            t = _time.perf_counter()
            self._call(n)
            wall = _time.perf_counter() - t
            self.wall_time_s += wall
            if self._chooser is not None:
                self._chooser.record(self.parallel, n, wall)
            self.step += n
            if not np.isfinite(self.beads.x).all():
                raise FloatingPointError(
                    f"non-finite bead positions by step {self.step} (t = {self.time:.6g} s): "
                    f"the time step {self.dt:.4g} s is too large for the contact stiffness?")
            for every, fn in self._callbacks:
                if self.step % every == 0:
                    fn(self)

    def run_for(self, duration: float) -> int:
        """Advance by round(duration / dt) steps; returns that number."""
        n = int(round(duration / self.dt))
        self.advance(n)
        return n

    def _call(self, n: int) -> None:
        if self._order is not None:
            self._call_sorted(n)
            return
        b, c = self.beads, self.contacts
        self._p[K_T0] = self.t0
        self._p[K_STEP0] = float(self.step)
        (c.pair_i, c.pair_j, c.pair_xi, c.pair_F_n, c.pair_delta, c.builds) = self._run(
            n, (b.x, b.v, b.omega, b.force, b.torque, b.radius, b.mass, b.inertia),
            (c.pair_i, c.pair_j, c.pair_xi, c.pair_F_n, c.pair_delta),
            (c.wall_xi, c.wall_F_n, c.wall_delta), c.x_ref, self._p, c.builds)

    def _call_sorted(self, n: int) -> None:
        """`_call` on copies in spatial order, scattered back into the live arrays."""
        b, c, order = self.beads, self.contacts, self._order
        self._p[K_T0] = self.t0
        self._p[K_STEP0] = float(self.step)
        live = (b.x, b.v, b.omega, b.force, b.torque, b.radius, b.mass, b.inertia)
        beads = tuple(a[order] for a in live)
        walls_live = (c.wall_xi, c.wall_F_n, c.wall_delta)
        walls = tuple(a[order] for a in walls_live)
        x_ref = c.x_ref[order]
        pairs = renumber_pairs(c.pair_i, c.pair_j, c.pair_xi, c.pair_F_n, c.pair_delta,
                               self._rank)
        *pairs, c.builds = self._run(n, beads, tuple(pairs), walls, x_ref, self._p, c.builds)
        for dst, src in zip(live[:5], beads[:5]):  # radius, mass, inertia are not written
            dst[order] = src
        for dst, src in zip(walls_live, walls):
            dst[order] = src
        c.x_ref[order] = x_ref
        (c.pair_i, c.pair_j, c.pair_xi, c.pair_F_n, c.pair_delta) = renumber_pairs(*pairs, order)

    # ---- what observers read -------------------------------------------------------------
    @property
    def time(self) -> float:
        """Simulated time t0 + step dt [s]."""
        return self.t0 + self.step * self.dt

    @property
    def drum_angle(self) -> float:
        """Angle the drum has turned since t = 0, Omega t [rad]."""
        return self.params.drum_speed * self.time

    @property
    def n(self) -> int:
        return self.beads.n

    @property
    def x(self) -> np.ndarray:
        """Positions (N, 3) [m] (the live array: do not modify)."""
        return self.beads.x

    @property
    def v(self) -> np.ndarray:
        """Velocities (N, 3) [m/s] (live array)."""
        return self.beads.v

    @property
    def omega(self) -> np.ndarray:
        """Angular velocities (N, 3) [rad/s] (live array)."""
        return self.beads.omega

    def pair_contacts(self) -> PairContacts:
        """Bead-bead contacts of the last step (copies)."""
        c = self.contacts
        on = c.pair_delta > 0.0
        return PairContacts(c.pair_i[on], c.pair_j[on], c.pair_F_n[on], c.pair_delta[on])

    def wall_contacts(self) -> WallContacts:
        """Bead-wall contacts of the last step, cylinder and end caps (copies), sorted by
        (bead, kind)."""
        c = self.contacts
        i, kind = np.nonzero(c.wall_delta > 0.0)
        return WallContacts(i.astype(np.int64), kind.astype(np.int64), c.wall_F_n[i, kind],
                            c.wall_delta[i, kind])

    @property
    def particle_steps_per_s(self) -> float:
        """Bead-steps per wall-clock second spent in compiled steps (set-up excluded)."""
        return self.n * self.step / self.wall_time_s if self.wall_time_s > 0 else float("nan")

    # ---- mass changes (drying) -----------------------------------------------------------
    def set_mass(self, mass: np.ndarray) -> None:
        """Per-bead masses [kg] (e.g. m_d (1 + X_i) as beads dry); inertia follows."""
        mass = np.asarray(mass, dtype=np.float64)
        self.beads.mass[:] = mass
        self.beads.inertia[:] = 0.4 * mass * self.beads.radius ** 2

    # ---- energies (tests, diagnostics) ---------------------------------------------------
    def energy(self) -> dict[str, float]:
        """Mechanical energy [J]: `kinetic`, `rotational`, `gravity` (m g y, when on),
        `elastic` (Hertz normal springs of all touching contacts), `total`. The tangential
        springs are left out (they store at most mu^2 F_n^2 / (2 k_t))."""
        b, c, p = self.beads, self.contacts, self.params
        kin = 0.5 * float(np.sum(b.mass * np.sum(b.v ** 2, axis=1)))
        rot = 0.5 * float(np.sum(b.inertia * np.sum(b.omega ** 2, axis=1)))
        grav = float(np.sum(b.mass * p.gravity * b.x[:, 1])) if self.effects.gravity else 0.0
        el = 0.0
        on = c.pair_delta > 0.0
        if np.any(on):
            Ri, Rj = b.radius[c.pair_i[on]], b.radius[c.pair_j[on]]
            el += float(np.sum(hertz_elastic_energy(c.pair_delta[on], p.Y_eff_bead_bead,
                                                    Ri * Rj / (Ri + Rj))))
        for kind in (WALL_CYLINDER, WALL_CAP):
            on = c.wall_delta[:, kind] > 0.0
            if np.any(on):
                concave = p.cylinder_radius == "concave" and p.cylinder_facets == 0
                R = np.array([wall_radius(kind, r, p.drum_radius, concave) for r in b.radius[on]])
                el += float(np.sum(hertz_elastic_energy(c.wall_delta[on, kind], p.Y_eff_bead_wall, R)))
        return dict(kinetic=kin, rotational=rot, gravity=grav, elastic=el,
                    total=kin + rot + grav + el)
