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
READABLE_VERSIONS = (1, 2)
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

    @property
    def provisional(self) -> bool:
        return bool(self.provenance.get("provisional", False))
