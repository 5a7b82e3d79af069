"""ContactStatistics: the record the reduced model is parameterised by (docs/model.md §6).

Geometry, not conductance: everything here comes from the DEM's mechanics alone. Contact radii
are Hertz radii `a = (3 F_n R* / (4 E*))^(1/3)` computed from the elastic normal force (clipped at
zero) with the **real** moduli, at the beads' initial mass; an episode's radius is the time mean
of `a(F(t))` over the episode (the mean of `F^(1/3)`, not the cube root of the mean force).

An *episode* is one unbroken contact as the DEM sampled it, after bridging gaps of at most
`bridging_s` (0: none). Bridging must keep `phi_w <a>`: the producer records the time fraction
and time-weighted mean radius measured on the raw signal, and the reduced model rescales its
draws so that its renewal process reproduces them exactly.

The versioned JSON file format is written and read by `coupling.statistics.file`.
"""
from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from reduced.network import ContactNetwork

#: the version of the file `coupling.statistics.file` writes: 2 packs the long arrays and the
#: network (2026-12-24); the record it holds is that of version 1, which reads unchanged
SCHEMA_VERSION = 2
#: the version a file with statistics per size class (`SizeClasses`) is written in: 2 plus
#: the optional `size_classes` object, so that a reader of version 2 refuses it rather than
#: read a polydisperse bed as one size; one-size files stay version 2
SIZED_SCHEMA_VERSION = 3
READABLE_VERSIONS = (1, 2, 3)
#: the version of the record's content (what the calibration cache's key hashes): a new file
#: encoding alone keeps it, and with it every cached calibration
CONTENT_VERSION = 1


@dataclass(frozen=True)
class EpisodeStatistics:
    """Contact episodes of beads with one kind of wall (cylinder or end caps)."""

    episode_s: np.ndarray  # (n,) lengths of complete episodes [s]
    episode_a_m: np.ndarray  # (n,) their time-mean Hertz contact radius [m], jointly with episode_s
    gap_s: np.ndarray  # (m,) times between episodes of the same bead [s]
    contact_fraction: float  # phi: mean fraction of beads touching this wall (time average)
    mean_a_m: float  # time-weighted mean contact radius while touching [m]
    force_percentiles_N: dict[str, float] = field(default_factory=dict)  # p10, p50, p90, mean
    # variance growth of a bead's exposure int a dt over long lags, Var/lag [m^2 s], measured on
    # the raw signal at the lag `exposure_lag_s` (None: not measured, e.g. older files)
    exposure_variance_rate: float | None = None
    exposure_lag_s: float | None = None


@dataclass(frozen=True)
class PairStatistics:
    """Bead-bead contacts."""

    coordination_number: float  # mean bead-bead contacts per bead
    mean_a_m: float  # time-mean Hertz contact radius of a bead-bead contact [m]
    a_m: np.ndarray  # samples of contact radii [m] (for the spread of pair conductances)
    lifetime_s: np.ndarray  # lifetimes of complete bead-bead contacts [s]
    force_percentiles_N: dict[str, float] = field(default_factory=dict)


@dataclass(frozen=True)
class SizeClass:
    """The contact statistics of the beads of one size class of a polydisperse bed (their
    wall episodes and gaps, their bead-bead contacts: each contact counted for each of its
    beads in the class; docs/model.md §11)."""

    diameter_lo_m: float  # the class's smallest and largest drawn diameter [m]
    diameter_hi_m: float
    diameter_mean_m: float  # its beads' number-mean diameter [m]
    beads: int  # its beads in the calibrated batch
    wall: EpisodeStatistics
    caps: EpisodeStatistics | None
    pairs: PairStatistics
    sampling_errors: dict = field(default_factory=dict)


@dataclass(frozen=True)
class SizeClasses:
    """Statistics per size class, and the bed's radial segregation (docs/model.md §11)."""

    rule: str  # how the beads were binned (a table's sizes, or quantile bins by number)
    bounds_m: np.ndarray  # (n_classes - 1,) interior class edges [m]: class = #bounds <= d
    classes: tuple[SizeClass, ...]
    segregation: dict  # index, its standard error, the small and core fractions, definition

    def class_of(self, diameters) -> np.ndarray:
        """The class of each diameter [m] (int64)."""
        return class_index(self.bounds_m, diameters)


def class_index(bounds_m, diameters) -> np.ndarray:
    """The size class of each diameter [m] under the interior class edges `bounds_m` (int64)."""
    return np.searchsorted(np.asarray(bounds_m, float), np.asarray(diameters, float),
                           side="right").astype(np.int64)


@dataclass(frozen=True)
class ContactStatistics:
    wall: EpisodeStatistics  # peripheral cylinder
    caps: EpisodeStatistics | None  # end caps (needed when they are heated)
    pairs: PairStatistics
    bridging_s: float  # gap-bridging rule applied to the episodes [s]
    sampling_interval_s: float  # how often contacts were sampled [s]
    window_s: float  # length of the sampling window [s simulated]
    warmup_s: float  # warm-up discarded before the window [s simulated]
    mechanics: dict  # the mechanical settings it came from (scene keys -> SI values)
    provenance: dict  # scene, digest, DEM settings, code version, created, provisional, method
    sampling_errors: dict = field(default_factory=dict)  # statistic -> standard error
    # the window's contacts themselves, for the replay (None: not recorded, older files)
    network: ContactNetwork | None = None
    schema_version: int = SCHEMA_VERSION
    # a polydisperse bed: the statistics per size class (None: one size, or not recorded)
    size_classes: SizeClasses | None = None

    @property
    def provisional(self) -> bool:
        return bool(self.provenance.get("provisional", False))
