"""Bead size distributions: the `beads.diameter` table of a polydisperse scene and the sizes
drawn from it (issue 19 item 1).

Forms (`read_diameter`), all of the diameter itself, not of its logarithm:

* ``{ distribution = "normal", mean = "2 mm", sd = "0.3 mm", min = "1.5 mm", max = "2.5 mm" }``
* ``{ distribution = "lognormal", mean = ..., sd = ..., min = ..., max = ... }``: the log of the
  diameter is normal with ``sigma^2 = ln(1 + sd^2/mean^2)`` and ``mu = ln(mean) - sigma^2/2``,
  so that the untruncated diameter has exactly this mean and sd;
* ``{ sizes = ["3 mm", "5 mm"], fractions = [0.5, 0.5] }``: discrete sizes and their number
  fractions (summing to 1).

`min` and `max` truncate (by rejection: the truncated distribution's own mean and sd differ
from `mean` and `sd` when the bounds cut into it); a normal's draws at or below zero are
rejected too. `sample_diameters` draws a batch from the scene's seed on a stream of its own
(`SIZE_STREAM`), so the sizes do not move when other random choices change; a table is drawn
as exact counts (largest remainders), not by chance, so a 50/50 pair of 500 beads is 250/250.
"""
from __future__ import annotations

import math
from dataclasses import dataclass
from functools import lru_cache

import numpy as np

from coupling.scene import units as U
from coupling.scene.units import BadValue

#: spawn key of the size stream under `beads.seed` (other streams use other keys)
SIZE_STREAM = 19
#: the most rejections per accepted draw before a truncation is called empty
MAX_REJECTION = 1000
#: |sum of fractions - 1| accepted (fractions written to a few decimals)
FRACTION_TOLERANCE = 1e-6
KINDS = ("normal", "lognormal")


class BadDistribution(BadValue):
    """A bad distribution table; `subkey` names its entry (`beads.diameter.<subkey>`)."""

    def __init__(self, subkey: str, reason: str):
        super().__init__(reason)
        self.subkey = subkey


@dataclass(frozen=True)
class SizeDistribution:
    """A bead diameter distribution, SI [m]; `kind` "normal", "lognormal" or "table"."""

    kind: str
    mean: float = math.nan
    sd: float = math.nan
    min: float = 0.0
    max: float = math.inf
    sizes: tuple[float, ...] = ()
    fractions: tuple[float, ...] = ()

    @property
    def lognormal_parameters(self) -> tuple[float, float]:
        """(mu, sigma) of ln d from the diameter's mean and sd (module docstring)."""
        s2 = math.log1p((self.sd / self.mean) ** 2)
        return math.log(self.mean) - 0.5 * s2, math.sqrt(s2)


_DISTRIBUTION_KEYS = ("distribution", "mean", "sd", "min", "max")
_TABLE_KEYS = ("sizes", "fractions")


def _length(name: str, value, positive: bool = True) -> float:
    try:
        x = U.quantity(value, U.LENGTH)
    except BadValue as exc:
        raise BadDistribution(name, str(exc)) from None
    if positive and not x > 0:
        raise BadDistribution(name, f"must be positive, got {value!r}")
    if not positive and not x >= 0:
        raise BadDistribution(name, f"must not be negative, got {value!r}")
    return x


def read_distribution(table: dict) -> SizeDistribution:
    """A `SizeDistribution` from the TOML inline table of `beads.diameter` (module docstring);
    `BadDistribution` naming the entry that is wrong."""
    keys = set(table)
    if "sizes" in keys or "fractions" in keys:
        return _read_table(table)
    unknown = sorted(keys - set(_DISTRIBUTION_KEYS))
    if unknown:
        raise BadDistribution(unknown[0], "unknown entry of a size distribution (expected "
                              + ", ".join(_DISTRIBUTION_KEYS) + ", or sizes and fractions)")
    kind = table.get("distribution")
    if kind not in KINDS:
        raise BadDistribution("distribution", 'expected "normal" or "lognormal" (or a table of '
                              f'sizes and fractions), got {kind!r}')
    for name in ("mean", "sd"):
        if name not in table:
            raise BadDistribution(name, f"missing: a {kind} distribution needs mean and sd "
                                  '(of the diameter itself, e.g. mean = "2 mm", sd = "0.3 mm")')
    mean = _length("mean", table["mean"])
    sd = _length("sd", table["sd"], positive=False)
    lo = _length("min", table["min"], positive=False) if "min" in table else 0.0
    hi = _length("max", table["max"]) if "max" in table else math.inf
    if "min" in table and "max" in table and not lo < hi:
        raise BadDistribution("min", f"min ({lo * 1e3:g} mm) must be below max ({hi * 1e3:g} mm)")
    if not lo <= mean <= hi:
        raise BadDistribution("mean", f"the mean {mean * 1e3:g} mm is outside [min, max] = "
                              f"[{lo * 1e3:g}, {hi * 1e3:g}] mm")
    dist = SizeDistribution(kind, mean, sd, lo, hi)
    if sd > 0 and _acceptance(dist) < 1.0 / MAX_REJECTION:
        raise BadDistribution("min", f"[min, max] = [{lo * 1e3:g}, {hi * 1e3:g}] mm keeps less than "
                              f"1/{MAX_REJECTION} of the {kind} distribution")
    return dist


def _read_table(table: dict) -> SizeDistribution:
    unknown = sorted(set(table) - set(_TABLE_KEYS))
    if unknown:
        raise BadDistribution(unknown[0], "a table of sizes holds only sizes and fractions")
    for name in _TABLE_KEYS:
        if not isinstance(table.get(name), list) or not table[name]:
            raise BadDistribution(name, 'expected a non-empty array, e.g. sizes = ["3 mm", "5 mm"], '
                                  "fractions = [0.5, 0.5]")
    sizes = tuple(_length(f"sizes[{i}]", v) for i, v in enumerate(table["sizes"]))
    fractions = []
    for i, f in enumerate(table["fractions"]):
        if isinstance(f, bool) or not isinstance(f, (int, float)) or not math.isfinite(f) or f < 0:
            raise BadDistribution(f"fractions[{i}]", f"expected a number fraction >= 0, got {f!r}")
        fractions.append(float(f))
    if len(sizes) != len(fractions):
        raise BadDistribution("fractions", f"{len(fractions)} fractions for {len(sizes)} sizes")
    if len(set(sizes)) != len(sizes):
        raise BadDistribution("sizes", "a size is listed twice")
    if not abs(sum(fractions) - 1.0) <= FRACTION_TOLERANCE:
        raise BadDistribution("fractions", f"the number fractions sum to {sum(fractions):.6g}, "
                              "not 1")
    return SizeDistribution("table", sizes=sizes, fractions=tuple(fractions))


def _acceptance(d: SizeDistribution) -> float:
    """The probability that an untruncated draw falls in (max(min, 0), max]."""
    cdf = lambda z: 0.5 * math.erfc(-z / math.sqrt(2.0))  # noqa: E731
    lo, hi = max(d.min, 0.0), d.max
    if d.kind == "normal":
        return cdf((hi - d.mean) / d.sd) - cdf((lo - d.mean) / d.sd)
    mu, s = d.lognormal_parameters
    z_lo = -math.inf if lo <= 0 else (math.log(lo) - mu) / s
    z_hi = math.inf if hi == math.inf else (math.log(hi) - mu) / s
    return cdf(z_hi) - cdf(z_lo)


def _rng(seed: int) -> np.random.Generator:
    return np.random.default_rng(np.random.SeedSequence(int(seed), spawn_key=(SIZE_STREAM,)))


def table_counts(fractions, n: int) -> np.ndarray:
    """Bead counts per size that sum to n and follow the fractions (largest remainders)."""
    want = np.asarray(fractions, float) * n
    counts = np.floor(want).astype(np.int64)
    rest = n - int(counts.sum())
    order = np.argsort(-(want - counts), kind="stable")
    counts[order[:rest]] += 1
    return counts


@lru_cache(maxsize=8)
def _sample(d: SizeDistribution, n: int, seed: int) -> np.ndarray:
    rng = _rng(seed)
    if d.kind == "table":
        out = np.repeat(np.asarray(d.sizes, float), table_counts(d.fractions, n))
        rng.shuffle(out)  # sizes mixed through the bead indices (the fill places them by size)
    elif d.sd == 0.0:
        out = np.full(n, d.mean)
    else:
        if d.kind == "normal":
            draw = lambda k: rng.normal(d.mean, d.sd, k)  # noqa: E731
        else:
            mu, s = d.lognormal_parameters
            draw = lambda k: rng.lognormal(mu, s, k)  # noqa: E731
        out = np.empty(n)
        filled = 0
        while filled < n:  # rejection, in batches: deterministic for a seed
            x = draw(max(2 * (n - filled), 64))
            x = x[(x > 0.0) & (x >= d.min) & (x <= d.max)][: n - filled]
            out[filled:filled + x.size] = x
            filled += x.size
    out.setflags(write=False)
    return out


def sample_diameters(d: SizeDistribution, n: int, seed: int) -> np.ndarray:
    """The n bead diameters [m] of a batch drawn from `d` with `beads.seed` (read-only;
    module docstring)."""
    return _sample(d, int(n), int(seed))


#: what a command that rests on the reduced model says of a size distribution
ONE_SIZE_ONLY = ("a size distribution runs in `lyodrum dem`, `calibrate`, `estimate` and "
                 "`validate` so far; this command's model treats beads as one size "
                 "(docs/model.md §11)")


def require_one_size(scene, command: str) -> None:
    """Refuse (`InputError`, exit 2) a polydisperse scene in a command whose models take every
    bead as one size (`ONE_SIZE_ONLY`): an answer for the mean bead would be silently wrong."""
    if scene.beads.size_distribution is None:
        return
    from coupling.errors import InputError

    raise InputError(scene.path, "beads.diameter", f"lyodrum {command}: {ONE_SIZE_ONLY}")
