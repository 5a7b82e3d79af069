"""The stochastic contact environment of the reduced model, built from ContactStatistics.

Wall contact of a bead is an alternating renewal process (docs/model.md §6): episodes whose length and
time-mean contact radius are drawn *jointly* from the DEM's episodes, separated by gaps drawn from
the DEM's gaps. Two corrections keep the wall heat `phi_w <K_w>` of the DEM, whatever bridging
rule or window censoring shaped the samples:

- an episode's radius is its time mean over the bridged episode (flicker gaps count as a = 0),
  so it already holds the duty factor of a flickering contact and is kept as measured;
- the gaps are scaled by one factor so that the renewal process spends the time fraction
  `phi_b = phi_w <a> / a_ep` in episodes (`a_ep` the time-weighted mean episode radius): its
  exposure rate is then exactly the DEM's `phi_w <2a>` (censoring by the sampling window loses
  the longest gaps, so the measured mean gap is too short);
- independent cycles drawn from the episode and gap samples spread the beads' exposures more
  than the DEM's bed does (its successive wall passes are regular): when the statistics give the
  DEM's long-lag variance rate of a bead's exposure, the spreads of episode lengths and gaps are
  pulled towards their means until the renewal process has that variance rate.

Bead-bead exchange: `n_slots = ceil(Z)` random matchings of the ensemble, each pair with
conductance geometry `(Z / n_slots) * 2a`, `a` drawn from the DEM's pair radii, so the mean
bead-bead geometry per bead is `Z <2a>`; pairs break as a Poisson process with the DEM's mean
contact lifetime and broken beads are re-paired at random.

For steps much longer than a wall cycle the kernel draws a step's exposure `int 2a dt` from a gamma
distribution with the renewal-reward mean `r dt` and variance `v dt` (the central limit of the
renewal process) instead of walking every episode: `r = E[R]/E[C]`, `v = E[(R - r C)^2]/E[C]`,
`R = 2a tau_on` the reward and `C = tau_on + tau_off` the length of one cycle.
"""
from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from reduced.network import ContactNetwork
from reduced.statistics_record import ContactStatistics, EpisodeStatistics


@dataclass(frozen=True)
class RenewalProcess:
    """One wall (cylinder or heated caps) as seen by one bead."""

    episode_s: np.ndarray  # (n,) [s]
    episode_g: np.ndarray  # (n,) 2a [m], scaled (see module docstring)
    gap_s: np.ndarray  # (m,) [s], scaled
    rate_g: float  # r = E[R]/E[C] [m]: time-mean geometry, = phi * <2a>
    var_g: float  # v [m^2 s]: variance growth of the exposure
    cycle_s: float  # E[C] [s]
    contact_fraction: float  # phi
    shrink: float = 1.0  # lam: 1 = the DEM's episode and gap spreads, < 1 pulled to the means


@dataclass(frozen=True)
class PairProcess:
    coordination: float  # Z
    n_slots: int  # ceil(Z)
    g_samples: np.ndarray  # 2a * Z / n_slots [m]
    lifetime_s: float  # mean contact lifetime [s]


def _moments(tau, g, gap) -> tuple[float, float, float]:
    """Renewal-reward rate r = E[R]/E[C] and variance rate v = E[(R - r C)^2]/E[C] of cycles
    (episode (tau, g) and gap drawn independently), and the mean cycle E[C]."""
    cycle = tau.mean() + gap.mean()
    rate = np.mean(g * tau) / cycle
    dev = (g - rate) * tau
    var = (np.mean(dev**2) - 2.0 * rate * np.mean(dev) * gap.mean()
           + rate**2 * np.mean(gap**2)) / cycle
    return float(rate), float(var), float(cycle)


def _shrunk(x, lam):
    return x.mean() + lam * (x - x.mean())


def renewal_from_episodes(ep: EpisodeStatistics) -> RenewalProcess:
    """The renewal process of one wall from the DEM's episodes (module docstring).

    Its exposure rate is the DEM's phi <2a> exactly (the mean gap is set by it). When the
    statistics hold the DEM's long-lag exposure variance rate and the independent cycles would
    exceed it (successive passes of a rolling bed are regular, independent draws are not),
    episode lengths and gaps are pulled towards their means by one factor lam in [0, 1] until
    the process' variance rate matches the DEM's."""
    tau0 = np.asarray(ep.episode_s, dtype=float)
    g = 2.0 * np.asarray(ep.episode_a_m, dtype=float)
    gap0 = np.asarray(ep.gap_s, dtype=float)
    if tau0.size == 0 or gap0.size == 0 or ep.contact_fraction <= 0.0:
        raise ValueError("the statistics hold no complete wall episodes or gaps")
    phi = float(ep.contact_fraction)
    target_rate = 2.0 * phi * ep.mean_a_m

    def build(lam):
        tau = _shrunk(tau0, lam)
        shape = _shrunk(gap0, lam)
        mean_gap = np.mean(g * tau) / target_rate - tau.mean()
        mean_gap = max(mean_gap, tau.mean() * 1e-3)  # phi_b < 1 (a bed always off the wall)
        gap = shape * (mean_gap / shape.mean())
        return tau, gap

    lam = 1.0
    tau, gap = build(lam)
    rate, var, cycle = _moments(tau, g, gap)
    if ep.exposure_variance_rate is not None:
        target_var = 4.0 * ep.exposure_variance_rate  # of int 2a dt
        if var > target_var:
            lo, hi = 0.0, 1.0
            for _ in range(60):
                mid = 0.5 * (lo + hi)
                t_, g_ = build(mid)
                if _moments(t_, g, g_)[1] > target_var:
                    hi = mid
                else:
                    lo = mid
            lam = lo
            tau, gap = build(lam)
            rate, var, cycle = _moments(tau, g, gap)
    return RenewalProcess(tau, g, gap, rate, var, cycle, phi, lam)


def pair_process(stats: ContactStatistics) -> PairProcess:
    pairs = stats.pairs
    Z = float(pairs.coordination_number)
    n_slots = max(1, int(math.ceil(Z - 1e-9)))
    a = np.asarray(pairs.a_m, dtype=float)
    if a.size == 0:
        a = np.array([pairs.mean_a_m])
    a = a * (pairs.mean_a_m / a.mean())
    life = np.asarray(pairs.lifetime_s, dtype=float)
    lifetime = float(life.mean()) if life.size else 1.0
    return PairProcess(Z, n_slots, 2.0 * a * Z / n_slots, lifetime)


def empty_renewal() -> RenewalProcess:
    """A wall a class of beads never touches (no complete episode in the calibration): no
    exposure, and a gap longer than any run."""
    return RenewalProcess(np.ones(1), np.zeros(1), np.full(1, 1e300), 0.0, 0.0, math.inf, 0.0)


def renewal_or_empty(ep: EpisodeStatistics | None) -> RenewalProcess:
    """`renewal_from_episodes`, or `empty_renewal` for beads that never complete an episode."""
    if ep is None or ep.contact_fraction <= 0.0 or ep.episode_s.size == 0 or ep.gap_s.size == 0:
        return empty_renewal()
    return renewal_from_episodes(ep)


@dataclass(frozen=True)
class BeadSizes:
    """Each bead's size in a polydisperse batch (docs/model.md §11): bead k of a replicate is
    the batch's bead `k mod batch`. Per kg of dry matter the bead law is one for all sizes,
    so a bead of `mass_ratio` s times the law's dry mass exchanges as a law bead through
    `K / s` and its heat is s times the law bead's (exact: each piece of the path map depends
    on K / m only); its wall exposure is its class's renewal process (`class_walls`)."""

    mass_ratio: np.ndarray  # (batch,) dry mass / the law's dry mass
    bead_class: np.ndarray  # (batch,) int64 size class
    class_walls: tuple  # per class: its walls (cylinder, and the caps when heated)
    # (batch,) t_c = Z_c <a>_c / (Z <a>) of the bead's class: a random pair (i, j) of the
    # matchings carries t_i t_j times the bed's geometry, so that a bead of class c has its
    # class's mean bead-bead geometry Z_c <2a>_c (the number-weighted mean of t is 1)
    pair_weight: np.ndarray | None = None
    # within a class of several sizes (a quantile class): each bead's log-diameter [ln m] and
    # the exponent alpha of the wall exposure rate phi <a> ~ d^alpha across the classes; a
    # bead of diameter d standing for a recorded bead or a class of diameter d_ref has its wall
    # geometry times (d / d_ref)^alpha (1 exactly for a table's sizes)
    log_d: np.ndarray | None = None
    alpha: float = 0.0

    def tiled(self, M: int):
        """(mass_ratio, bead_class) of a replicate of M beads."""
        k = np.arange(M) % self.mass_ratio.size
        return self.mass_ratio[k].copy(), self.bead_class[k].copy()

    def wall_factors(self, M: int) -> np.ndarray:
        """(d_i / d_c)^alpha of a replicate of M beads, d_c the geometric mean diameter of the
        bead's class (the renewal modes' class statistics stand for it); ones without sizes."""
        k = np.arange(M) % self.mass_ratio.size
        if self.log_d is None:
            return np.ones(M)
        ld = np.asarray(self.log_d, float)
        ref = np.array([ld[self.bead_class == c].mean() if (self.bead_class == c).any() else 0.0
                        for c in range(len(self.class_walls))])
        return np.exp(self.alpha * (ld - ref[self.bead_class]))[k]

    def pair_weights(self, M: int) -> np.ndarray:
        """`pair_weight` of a replicate of M beads (1 when not given)."""
        k = np.arange(M) % self.mass_ratio.size
        w = np.ones(self.mass_ratio.size) if self.pair_weight is None else self.pair_weight
        return np.asarray(w, float)[k].copy()


@dataclass(frozen=True)
class Environment:
    """Everything the ensemble kernel needs to draw contacts, as flat arrays."""

    walls: tuple[RenewalProcess, ...]  # cylinder, and the end caps when heated
    pairs: PairProcess | None  # None: no bead-bead contacts (constant model)
    fixed_K: float = 0.0  # constant model: f * K [W/K]; 0 with statistics
    # the calibration window's recorded contacts (reduced.network), replayed when steps are
    # shorter than a wall cycle; None: not recorded (older statistics files)
    network: ContactNetwork | None = None
    heated_caps: bool = False
    # the gas gap and radiation the scene asks for (reduced.heat_paths); None: neither
    paths: "PathEnvironment | None" = None
    # a polydisperse batch: each bead's size and its class's walls; None: one size
    sizes: BeadSizes | None = None

    @property
    def kernel_walls(self) -> tuple:
        """The walls the kernel indexes: one size, `walls`; a polydisperse batch, every
        class's walls class by class (class c's wall k is `c * len(walls) + k`)."""
        if self.sizes is None:
            return self.walls
        return tuple(w for ws in self.sizes.class_walls for w in ws)

    def flat(self):
        """Concatenated renewal arrays with offsets, for the kernel."""
        walls = self.kernel_walls
        n = len(walls)
        ep_ptr = np.zeros(n + 1, dtype=np.int64)
        gap_ptr = np.zeros(n + 1, dtype=np.int64)
        for k, w in enumerate(walls):
            ep_ptr[k + 1] = ep_ptr[k] + w.episode_s.size
            gap_ptr[k + 1] = gap_ptr[k] + w.gap_s.size
        cat = lambda xs: np.concatenate(xs) if xs else np.zeros(0)  # noqa: E731
        return dict(
            ep_s=cat([w.episode_s for w in walls]),
            ep_g=cat([w.episode_g for w in walls]),
            ep_ptr=ep_ptr,
            gap_s=cat([w.gap_s for w in walls]),
            gap_ptr=gap_ptr,
            rate_g=np.array([w.rate_g for w in walls]),
            var_g=np.array([w.var_g for w in walls]),
            cycle_s=np.array([w.cycle_s for w in walls]),
            phi=np.array([w.contact_fraction for w in walls]),
        )

    @property
    def shortest_cycle_s(self) -> float:
        return min((w.cycle_s for w in self.kernel_walls), default=math.inf)


def environment_from_statistics(stats: ContactStatistics, heated_caps: bool,
                                paths: "PathConstants | None" = None,
                                wall: bool = True) -> Environment:
    """The environment of a scene; `paths` its gas gap and radiation (ValueError when the
    statistics lack their geometry), `wall` whether the Hertz wall contact conducts."""
    from reduced import heat_paths

    path_env = None
    if paths is not None and (paths.gas or paths.radiation or paths.collisional):
        if stats.network is None or not stats.network.has_paths:
            raise ValueError("the statistics hold no gas-gap or radiation geometry (made "
                             "before lyodrum recorded it): recalibrate (`lyodrum calibrate`)")
        path_env = heat_paths.build(stats.network, paths, heated_caps, wall)
    walls = [renewal_from_episodes(stats.wall)]
    if heated_caps:
        if stats.caps is None:
            raise ValueError("the end caps are heated but the statistics hold no cap episodes")
        walls.append(renewal_from_episodes(stats.caps))
    return Environment(tuple(walls), pair_process(stats), network=stats.network,
                       heated_caps=heated_caps, paths=path_env)


def constant_environment(wall_conductance: float, wall_contact_fraction: float) -> Environment:
    """The constant model (`reduced.contacts.model = "constant"`, docs/scene-reference.md): every bead's wall heat flow is f K (T_wall - T)."""
    return Environment((), None, fixed_K=wall_conductance * wall_contact_fraction)
