"""The recorded contact network of a calibration window (docs/model.md §6: geometry, not conductance).

Why: the renewal process of `reduced.contacts` treats every bead as exchangeable and every
pair partner as random. In a deep rolling bed neither holds: a bead buried in the bed's core
misses the wall for several revolutions (its exposure variance keeps growing with the lag),
and its neighbours are buried beads as cold as itself. When the thermal time scaling S makes a
bead's drying comparable to a few revolutions, those correlations set the slowest beads, hence
the batch end. The network keeps them: it is the DEM's own sequence of wall contacts and
bead-bead contacts over the calibration window, as runs of frames with the run's time-mean
Hertz geometry `2a` (mechanics only; the reduced kernel `reduced.kernel_replay` replays it).

Runs, not frames, are stored: a run is the presence of one contact (one bead on one wall, or
one bead pair) in consecutive samples, flicker gaps of a few samples bridged, with
`g = mean(2a)` over the run (bridged samples count as 0), so that `sum(g * length)` equals the
sampled `integral 2a dt` exactly. Frames are counted from the
window's start; `f1` is exclusive.
"""
from __future__ import annotations

import base64
import io
import math
from dataclasses import dataclass, replace

import numpy as np

from reduced import network_streams, packing
from reduced.bead_blocks import by_bead_blocks


@dataclass(frozen=True)
class WallRuns:
    """Runs of beads on one wall (the cylinder, or both end caps summed)."""
    bead: np.ndarray  # (nw,) int32
    f0: np.ndarray  # (nw,) int32: first frame
    f1: np.ndarray  # (nw,) int32: one past the last frame
    g: np.ndarray  # (nw,) float32: time-mean 2a over the run [m]


@dataclass(frozen=True)
class PairRuns:
    """Runs of bead-bead contacts."""
    i: np.ndarray  # (np,) int32, i < j
    j: np.ndarray
    f0: np.ndarray
    f1: np.ndarray
    g: np.ndarray  # (np,) float32: time-mean 2a of the contact [m]


@dataclass(frozen=True)
class NearRuns:
    """Runs of near pairs (surfaces < the gas cut-off apart), with the fraction `w` of their
    frames inside the cut-off (bridged frames are outside) and their mean gap `h` there."""
    i: np.ndarray  # (nn,) int32, i < j
    j: np.ndarray
    f0: np.ndarray
    f1: np.ndarray
    w: np.ndarray  # (nn,) float32 in (0, 1]
    h: np.ndarray  # (nn,) float32 [m]


@dataclass(frozen=True)
class PathFrames:
    """The geometry of the gas gap and radiation (`dem.observers.PathSamples`): per frame and
    bead the gap codes to the cylinder and the nearer cap (`dem.thermal.path_geometry.gap_code`
    at `cutoff`) and the layer flags, and the near pairs."""
    cutoff: float  # [m]
    cyl_code: np.ndarray  # (n_frames, n_beads) uint8
    cap_code: np.ndarray
    layer: np.ndarray
    near: NearRuns


@dataclass(frozen=True)
class WallImpacts:
    """Impacts on the walls (new contacts per frame) with Sun & Chen's heat times 1/b,
    sampling weight included [m^2 s^(1/2)] (collisional conduction)."""
    frame: np.ndarray  # (ni,) int32
    bead: np.ndarray
    kind: np.ndarray  # uint8: 0 cylinder, 1 end cap
    g: np.ndarray  # float32


@dataclass(frozen=True)
class PairImpacts:
    """Bead-bead impacts, as `WallImpacts`."""
    frame: np.ndarray
    i: np.ndarray
    j: np.ndarray
    g: np.ndarray


@dataclass(frozen=True)
class ContactNetwork:
    frame_dt: float  # [s simulated] sampling interval
    n_frames: int
    n_beads: int
    wall: WallRuns  # the cylinder
    cap: WallRuns  # the end caps
    pairs: PairRuns
    paths: PathFrames | None = None  # None: not recorded (files made before it was)
    wall_impacts: WallImpacts | None = None  # None: impacts not recorded
    pair_impacts: PairImpacts | None = None

    @property
    def has_paths(self) -> bool:
        return self.paths is not None

    @property
    def has_impacts(self) -> bool:
        return self.wall_impacts is not None

    @property
    def gas_cutoff(self) -> float | None:
        return self.paths.cutoff if self.paths is not None else None

    def wall_impact_frames(self, caps: bool) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """Wall impacts per frame as CSR: (ptr, bead, geometry), the caps' only when heated."""
        w = self.wall_impacts
        keep = np.ones(w.frame.size, bool) if caps else w.kind == 0
        f = w.frame[keep]
        ptr, src = _csr(f, f + 1, self.n_frames)  # an impact is a run of one frame
        return (ptr, w.bead[keep][src].astype(np.int64), w.g[keep][src].astype(np.float64))

    def pair_impact_frames(self) -> tuple[np.ndarray, ...]:
        """Bead-bead impacts per frame as CSR: (ptr, i, j, geometry)."""
        p = self.pair_impacts
        ptr, src = _csr(p.frame, p.frame + 1, self.n_frames)
        return (ptr, p.i[src].astype(np.int64), p.j[src].astype(np.int64),
                p.g[src].astype(np.float64))

    def near_frames(self) -> tuple[np.ndarray, ...]:
        """The near pairs per frame as CSR: (ptr (n_frames+1,), i, j, w, h [m])."""
        r = self.paths.near
        ptr, src = _csr(r.f0, r.f1, self.n_frames)
        return (ptr, r.i[src].astype(np.int64), r.j[src].astype(np.int64),
                r.w[src].astype(np.float64), r.h[src].astype(np.float64))

    @property
    def window_s(self) -> float:
        return self.n_frames * self.frame_dt

    def wall_frames(self, caps: bool) -> np.ndarray:
        """Dense (n_frames, n_beads) geometry 2a [m] of the wall contacts per frame: the
        cylinder, plus the end caps when they are heated (both share the wall's temperature
        and conductivity)."""
        g = np.zeros((self.n_frames, self.n_beads))
        for r in (self.wall, self.cap) if caps else (self.wall,):
            for k in range(r.bead.size):
                g[r.f0[k]:r.f1[k], r.bead[k]] += r.g[k]
        return g

    def pair_frames(self) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
        """Bead-bead contacts per frame as CSR: (ptr (n_frames+1,), i, j, 2a [m])."""
        r = self.pairs
        ptr, src = _csr(r.f0, r.f1, self.n_frames)
        return (ptr, r.i[src].astype(np.int64), r.j[src].astype(np.int64),
                r.g[src].astype(np.float64))


def _csr(f0, f1, n_frames):
    """Runs [f0, f1) expanded to frames, as (ptr, run index per entry) sorted by frame."""
    length = (f1 - f0).astype(np.int64)
    frame = np.repeat(f0.astype(np.int64), length) + (
        np.arange(length.sum()) - np.repeat(np.cumsum(length) - length, length))
    src = np.repeat(np.arange(f0.size), length)
    order = np.argsort(frame, kind="stable")
    frame, src = frame[order], src[order]
    ptr = np.zeros(n_frames + 1, dtype=np.int64)
    np.add.at(ptr, frame + 1, 1)
    return np.cumsum(ptr), src


_FIELDS = ("wall_bead", "wall_f0", "wall_f1", "wall_g", "cap_bead", "cap_f0", "cap_f1", "cap_g",
           "pair_i", "pair_j", "pair_f0", "pair_f1", "pair_g")
_PATH_FIELDS = ("cyl_code", "cap_code", "layer", "near_i", "near_j", "near_f0", "near_f1",
                "near_w", "near_h")
_BYTES = ("cyl_code", "cap_code", "layer", "imp_kind")
_IMPACT_FIELDS = ("imp_frame", "imp_bead", "imp_kind", "imp_g", "pimp_frame", "pimp_i",
                  "pimp_j", "pimp_g")
#: the record holding each array of the file, by the array's name there
_RECORD = {"wall": "wall", "cap": "cap", "pair": "pairs", "near": "paths.near",
           "imp": "wall_impacts", "pimp": "pair_impacts"}


def _array(net: ContactNetwork, name: str) -> np.ndarray:
    """The array of `net` that the file names `name` (e.g. ``pair_f0``: ``net.pairs.f0``)."""
    if name in ("cyl_code", "cap_code", "layer"):
        return getattr(net.paths, name)
    pre, field_ = name.split("_", 1)
    obj = net
    for part in _RECORD[pre].split("."):
        obj = getattr(obj, part)
    return getattr(obj, field_)


def _network(frame_dt: float, n_frames: int, n_beads: int, a: dict, cutoff=None
             ) -> ContactNetwork:
    """The network of the file's arrays `a` (by name) and, with paths, their cut-off."""
    def rec(cls, pre, fields):
        return cls(*(a[f"{pre}_{k}"] for k in fields))

    extra = {}
    if cutoff is not None:
        extra["paths"] = PathFrames(cutoff, a["cyl_code"], a["cap_code"], a["layer"],
                                    rec(NearRuns, "near", ("i", "j", "f0", "f1", "w", "h")))
    if "imp_frame" in a:
        extra["wall_impacts"] = rec(WallImpacts, "imp", ("frame", "bead", "kind", "g"))
        extra["pair_impacts"] = rec(PairImpacts, "pimp", ("frame", "i", "j", "g"))
    return ContactNetwork(frame_dt, n_frames, n_beads,
                          rec(WallRuns, "wall", ("bead", "f0", "f1", "g")),
                          rec(WallRuns, "cap", ("bead", "f0", "f1", "g")),
                          rec(PairRuns, "pair", ("i", "j", "f0", "f1", "g")), **extra)


def _merge(new: np.ndarray, key: np.ndarray, f: np.ndarray, nbridge: int) -> np.ndarray:
    """Run starts of samples sorted by (key, frame): a new key, or a gap of more than
    `nbridge` missing frames."""
    new[0] = True
    new[1:] = (key[1:] != key[:-1]) | (f[1:] - f[:-1] > nbridge + 1)
    return new


def _runs(key, frame, a, nbridge):
    """Runs of the samples (key, frame, a>0), bridging gaps of at most `nbridge` frames; the
    run's g is 2 sum(a) / its length in frames (bridged frames count as a = 0, so that
    sum(g * length) is the sampled integral of 2a). Returns key, f0, f1, g per run."""
    order = np.lexsort((frame, key))
    k, f, a = key[order], frame[order], a[order]
    if k.size == 0:
        return k, f, f, np.zeros(0)
    start = _merge(np.empty(k.size, bool), k, f, nbridge)
    first = np.flatnonzero(start)
    last = np.concatenate((first[1:] - 1, [k.size - 1]))
    run_id = np.cumsum(start) - 1
    f0, f1 = f[first], f[last] + 1
    g = 2.0 * np.bincount(run_id, weights=a) / (f1 - f0)
    return k[first], f0, f1, g


def _wall_runs(a: np.ndarray, nbridge: int):
    f, b = np.nonzero(a > 0.0)
    bead, f0, f1, g = _runs(b.astype(np.int64), f.astype(np.int64), a[f, b], nbridge)
    return (bead.astype(np.int32), f0.astype(np.int32), f1.astype(np.int32),
            g.astype(np.float32))


def pair_runs(frame, i, j, a, n_beads: int, nbridge: int = 0):
    """Runs of each bead pair's contact with its mean 2a: i, j, f0, f1, g (as `_runs`), a
    block of beads at a time (`reduced.bead_blocks`)."""
    return by_bead_blocks(lambda i, j, f, a: _pair_runs(f, i, j, a, n_beads, nbridge),
                          i, j, frame, a, n_beads=n_beads)


def _pair_runs(frame, i, j, a, n_beads: int, nbridge: int):
    key = np.minimum(i, j).astype(np.int64) * n_beads + np.maximum(i, j)
    kk, f0, f1, g = _runs(key, np.asarray(frame, np.int64), np.asarray(a, float), nbridge)
    return ((kk // n_beads).astype(np.int32), (kk % n_beads).astype(np.int32),
            f0.astype(np.int32), f1.astype(np.int32), g.astype(np.float32))


def near_runs(frame, i, j, h, n_beads: int, nbridge: int = 0):
    """Runs of each near pair (bridging gaps of at most `nbridge` frames): i, j, f0, f1, the
    fraction w of the run's frames sampled inside the cut-off and the mean gap h over those;
    a block of beads at a time (`reduced.bead_blocks`)."""
    return by_bead_blocks(lambda i, j, f, h: _near_runs(f, i, j, h, n_beads, nbridge),
                          i, j, frame, h, n_beads=n_beads)


def _near_runs(frame, i, j, h, n_beads: int, nbridge: int):
    frame = np.asarray(frame, np.int64)
    key = np.minimum(i, j).astype(np.int64) * n_beads + np.maximum(i, j)
    order = np.lexsort((frame, key))
    k, f, hh = key[order], frame[order], np.asarray(h, float)[order]
    if k.size == 0:
        z = np.zeros(0, np.int32)
        return z, z, z, z, np.zeros(0, np.float32), np.zeros(0, np.float32)
    start = _merge(np.empty(k.size, bool), k, f, nbridge)
    first = np.flatnonzero(start)
    last = np.concatenate((first[1:] - 1, [k.size - 1]))
    run_id = np.cumsum(start) - 1
    f0, f1 = f[first], f[last] + 1
    inside = np.bincount(run_id).astype(float)
    w = inside / (f1 - f0)
    hm = np.bincount(run_id, weights=hh) / inside
    kk = k[first]
    return ((kk // n_beads).astype(np.int32), (kk % n_beads).astype(np.int32),
            f0.astype(np.int32), f1.astype(np.int32), w.astype(np.float32),
            hm.astype(np.float32))


def _rounded(name: str, x) -> np.ndarray:
    """float32 `x` rounded to the mantissa bits `network_streams.MANTISSA_BITS` gives it."""
    return packing.round_mantissa(np.asarray(x, np.float32), network_streams.MANTISSA_BITS[name])


def rounded(net: ContactNetwork) -> ContactNetwork:
    """`net` with the members of `network_streams.MANTISSA_BITS` rounded, as a calibration
    makes them (`network_from_radii`): for a network recorded before, to write it as compactly.
    Relative error at most `packing.mantissa_bound(bits)` per value."""
    if net.has_paths:
        p = net.paths
        net = replace(net, paths=replace(p, near=replace(p.near, h=_rounded("near_h", p.near.h))))
    if net.has_impacts:
        net = replace(net, wall_impacts=replace(net.wall_impacts,
                                                g=_rounded("imp_g", net.wall_impacts.g)),
                      pair_impacts=replace(net.pair_impacts,
                                           g=_rounded("pimp_g", net.pair_impacts.g)))
    return net


def network_from_radii(a_wall, a_cap, pair_frame, pair_i, pair_j, a_pair, dt: float,
                       nbridge: int = 0, paths=None) -> ContactNetwork:
    """The network of one window from sampled Hertz radii [m] (0 off contact).

    Parameters
    ----------
    a_wall, a_cap : (n_frames, n_beads) radii of the cylinder and end-cap contacts
    pair_frame, pair_i, pair_j, a_pair : every sampled bead-bead contact and its radius
    dt : sampling interval [s]
    nbridge : gaps of at most this many frames within one contact are bridged (its g is then
        the mean over the bridged run, gaps counting as 0: the integral of 2a is kept, and a
        flickering contact is one run instead of many)
    paths : the `dem.observers.PathSamples` of the same frames, or None
    """
    n_frames, n_beads = a_wall.shape
    w = _wall_runs(np.asarray(a_wall, float), nbridge)
    c = _wall_runs(np.asarray(a_cap, float), nbridge)
    p = pair_runs(pair_frame, pair_i, pair_j, a_pair, n_beads, nbridge)
    extra = {}
    if paths is not None:
        if paths.cyl_code.shape != (n_frames, n_beads):
            raise ValueError("the path samples are not of the contact samples' frames")
        near = NearRuns(*near_runs(paths.near_frame, paths.near_i, paths.near_j, paths.near_h,
                                   n_beads, nbridge))
        near = replace(near, h=_rounded("near_h", near.h))
        extra["paths"] = PathFrames(float(paths.cutoff), paths.cyl_code.astype(np.uint8),
                                    paths.cap_code.astype(np.uint8),
                                    paths.flags.astype(np.uint8), near)
        if paths.wall_impacts is not None:
            w_, p_ = paths.wall_impacts, paths.pair_impacts
            extra["wall_impacts"] = WallImpacts(w_[0].astype(np.int32), w_[1].astype(np.int32),
                                                w_[2].astype(np.uint8), _rounded("imp_g", w_[3]))
            extra["pair_impacts"] = PairImpacts(p_[0].astype(np.int32), p_[1].astype(np.int32),
                                                p_[2].astype(np.int32), _rounded("pimp_g", p_[3]))
    return ContactNetwork(float(dt), int(n_frames), int(n_beads), WallRuns(*w), WallRuns(*c),
                          PairRuns(*p), **extra)


#: the encoding `network_to_text` writes (`reduced.network_streams`, `reduced.packing`); files
#: of before 2026-12-24 hold `NPZ_ENCODING`, read as ever
ENCODING = "streams+xz+base85"
NPZ_ENCODING = "npz+base64"


def network_to_text(net: ContactNetwork) -> dict:
    """JSON-ready form: the arrays as small-number streams (`reduced.network_streams`), packed
    (`reduced.packing`); lossless."""
    names = (_FIELDS + (_PATH_FIELDS if net.has_paths else ())
             + (_IMPACT_FIELDS if net.has_impacts else ()))
    streams, meta = network_streams.encode({k: _array(net, k) for k in names})
    out = {"frame_dt_s": net.frame_dt, "n_frames": net.n_frames, "n_beads": net.n_beads,
           "encoding": ENCODING, **meta}
    if net.has_paths:
        out["gas_cutoff_m"] = net.gas_cutoff
    if net.has_impacts:
        out["impacts"] = True
    packed = packing.pack(streams)
    out["members"], out["arrays"] = packed["members"], packed["data"]
    return out


class NetworkError(ValueError):
    """A malformed network; `field` names the member (e.g. ``"wall_f0"``, ``""`` for the
    whole), `reason` says what is wrong."""

    def __init__(self, field: str, reason: str):
        self.field, self.reason = field, reason
        super().__init__(f"{field}: {reason}" if field else reason)


#: the most frames x beads a network may span: the replay expands the wall contacts to a dense
#: (n_frames, n_beads) table of float64 (the paper's window: 5451 x 500)
MAX_FRAME_BEADS = 2e8
_INDEX_FIELDS = ("wall_bead", "wall_f0", "wall_f1", "cap_bead", "cap_f0", "cap_f1", "pair_i",
                 "pair_j", "pair_f0", "pair_f1", "near_i", "near_j", "near_f0", "near_f1",
                 "imp_frame", "imp_bead", "imp_kind", "pimp_frame", "pimp_i", "pimp_j")


def _count(obj: dict, key: str, top: float) -> int:
    v = obj.get(key)
    if isinstance(v, bool) or not isinstance(v, int) or not 0 < v <= top:
        raise NetworkError(key, f"expected a whole number in 1..{top:.3g}, got {v!r:.40}")
    return v


def network_from_text(obj: dict) -> ContactNetwork:
    """Inverse of `network_to_text`; NetworkError (a ValueError naming the member) when
    malformed: an encoding, a member that is not a plain numeric array, a corrupt stream."""
    encoding = obj.get("encoding")
    if encoding not in (ENCODING, NPZ_ENCODING):
        raise NetworkError("encoding", f"unknown encoding {encoding!r:.40}")
    dt = obj.get("frame_dt_s")
    if isinstance(dt, bool) or not isinstance(dt, (int, float)) or not (
            math.isfinite(dt) and dt > 0):
        raise NetworkError("frame_dt_s", f"expected a positive number, got {dt!r:.40}")
    n_frames = _count(obj, "n_frames", MAX_FRAME_BEADS)
    n_beads = _count(obj, "n_beads", MAX_FRAME_BEADS)
    if n_frames * n_beads > MAX_FRAME_BEADS:
        raise NetworkError("n_frames", f"{n_frames} frames x {n_beads} beads is more than the "
                           f"{MAX_FRAME_BEADS:.3g} a network may span")
    paths = "gas_cutoff_m" in obj
    names = (_FIELDS + (_PATH_FIELDS if paths else ())
             + (_IMPACT_FIELDS if obj.get("impacts") else ()))
    text = obj.get("arrays")
    if not isinstance(text, str):
        raise NetworkError("arrays", "expected the arrays as text")
    if encoding == ENCODING:
        arrays = _stream_arrays(obj, text, n_frames, n_beads)
    else:
        arrays = _npz_arrays(text, names)
    return _checked(arrays, obj, paths, float(dt), n_frames, n_beads)


_FLOAT_STREAMS = ("wall_g", "cap_g", "pair_g", "near_w", "near_h", "imp_g", "pimp_g")


def _stream_arrays(obj: dict, text: str, n_frames: int, n_beads: int) -> dict:
    """The arrays of the stream encoding (`network_to_text`)."""
    # a bound against a file that claims (or decompresses to) more than a bed can record: the
    # paper bed's streams are ~9 bytes per frame and bead
    limit = 64.0 * n_frames * n_beads + 1e6
    try:
        streams = packing.unpack({"members": obj.get("members"), "data": text}, limit)
    except packing.PackingError as e:
        raise NetworkError("arrays", f"cannot decode the contact network ({e.reason})") from None
    for k, a in streams.items():
        if a.dtype.kind not in ("f" if k in _FLOAT_STREAMS else "iu"):
            raise NetworkError(k, f"unexpected type {a.dtype} of this stream")
    meta = {"pair_impacts_by_pair": obj.get("pair_impacts_by_pair") is True}
    try:
        with np.errstate(divide="ignore", invalid="ignore"):
            return network_streams.decode(streams, meta)
    except KeyError as e:
        raise NetworkError("members", f"the stream {e.args[0]} is missing") from None
    except (ValueError, IndexError, TypeError) as e:
        raise NetworkError("arrays", "the streams do not fit together ("
                                     f"{' '.join(str(e).split())[:80]})") from None


def _npz_arrays(text: str, names) -> dict:
    """The arrays of the npz encoding (files of before 2026-12-24)."""
    arrays = {}
    try:
        raw = base64.b64decode(text, validate=True)
        with np.load(io.BytesIO(raw), allow_pickle=False) as z:
            members = set(z.files)
            for k in names:
                if k not in members:
                    raise NetworkError(k, "missing from the arrays")
                try:
                    arrays[k] = z[k]
                except Exception as e:  # a corrupt deflate stream, a pickled object, not .npy
                    raise NetworkError(k, f"cannot decode this member ({type(e).__name__}: "
                                          f"{' '.join(str(e).split())[:80]})") from None
    except NetworkError:
        raise
    except Exception as e:  # base64, zip structure
        raise NetworkError("arrays", f"cannot decode the contact network ({type(e).__name__}: "
                                     f"{' '.join(str(e).split())[:80]})") from None
    return arrays


def _checked(arrays: dict, obj: dict, paths: bool, dt: float, n_frames: int, n_beads: int
             ) -> ContactNetwork:
    """The network of decoded arrays, every member checked (type, shape, consistency)."""
    names = (_FIELDS + (_PATH_FIELDS if paths else ())
             + (_IMPACT_FIELDS if obj.get("impacts") else ()))
    for k in names:
        if k not in arrays:
            raise NetworkError(k, "missing from the arrays")
    for k, a in arrays.items():
        if not isinstance(a, np.ndarray) or a.dtype.kind not in "biuf":
            raise NetworkError(k, f"expected a numeric array, got {getattr(a, 'dtype', type(a))}")
        want = 2 if k in ("cyl_code", "cap_code", "layer") else 1
        if a.ndim != want:
            raise NetworkError(k, f"expected a {want}-D array, got shape {a.shape}")
        if k in _INDEX_FIELDS and a.dtype.kind not in "iu":
            raise NetworkError(k, f"expected whole numbers, got {a.dtype}")
        if k in _BYTES and a.dtype != np.uint8:
            raise NetworkError(k, f"expected bytes (uint8), got {a.dtype}")
        if a.dtype.kind == "u" and k not in _BYTES:
            arrays[k] = a.astype(np.int32) if a.dtype.itemsize < 4 else a.astype(np.int64)
    gas_cutoff = None
    if paths:
        cut = obj["gas_cutoff_m"]
        if isinstance(cut, bool) or not isinstance(cut, (int, float)) or not (
                math.isfinite(cut) and cut >= 0):
            raise NetworkError("gas_cutoff_m", f"expected a number >= 0, got {cut!r:.40}")
        gas_cutoff = float(cut)
    net = _network(dt, n_frames, n_beads, arrays, gas_cutoff)
    check_network(net)
    return net


def check_network(net: ContactNetwork) -> None:
    """NetworkError naming what is inconsistent (indices out of range, empty runs, bad g)."""
    if not (net.frame_dt > 0 and net.n_frames > 0 and net.n_beads > 0):
        raise NetworkError("", "frame_dt_s, n_frames and n_beads must be positive")
    for pre, names, beads in (("wall", ("bead",), (net.wall.bead,)),
                              ("cap", ("bead",), (net.cap.bead,)),
                              ("pair", ("i", "j"), (net.pairs.i, net.pairs.j))):
        f0, f1, g = (_array(net, f"{pre}_{k}") for k in ("f0", "f1", "g"))
        sizes = {a.size for a in (*beads, f0, f1, g)}
        if len(sizes) != 1:
            raise NetworkError(f"{pre}_f0", f"the {pre} arrays differ in length")
        if f0.size == 0:
            continue
        if f0.min() < 0 or f1.max() > net.n_frames or (f1 <= f0).any():
            raise NetworkError(f"{pre}_f0", f"{pre} runs outside the window or empty")
        for name, b in zip(names, beads):
            if b.min() < 0 or b.max() >= net.n_beads:
                raise NetworkError(f"{pre}_{name}", f"{pre} bead index out of range")
        if not np.isfinite(g).all() or (g < 0).any():
            raise NetworkError(f"{pre}_g", f"{pre} geometry not finite and >= 0")
    if not net.has_paths:
        return
    if not net.gas_cutoff >= 0.0:
        raise NetworkError("gas_cutoff_m", "gas_cutoff_m must be >= 0")
    for k in ("cyl_code", "cap_code", "layer"):
        a = getattr(net.paths, k)
        if a.shape != (net.n_frames, net.n_beads) or a.dtype != np.uint8:
            raise NetworkError(k, f"{k} is not one byte per frame and bead")
    near = net.paths.near
    n = near.i.size
    if any(getattr(near, k).size != n for k in ("j", "f0", "f1", "w", "h")):
        raise NetworkError("near_i", "the near-pair arrays differ in length")
    if n:
        if near.f0.min() < 0 or near.f1.max() > net.n_frames or (near.f1 <= near.f0).any():
            raise NetworkError("near_f0", "near-pair runs outside the window or empty")
        if min(near.i.min(), near.j.min()) < 0 or max(near.i.max(), near.j.max()) >= net.n_beads:
            raise NetworkError("near_i", "near-pair bead index out of range")
        if not (np.all(near.w > 0) and np.all(near.w <= 1) and np.all(near.h >= 0)
                and np.all(np.isfinite(near.h))):
            raise NetworkError("near_w", "near-pair duty not in (0, 1] or gap not finite and >= 0")
    if not net.has_impacts:
        return
    for pre, beads in (("imp", ("bead",)), ("pimp", ("i", "j"))):
        arrays = [_array(net, f"{pre}_{k}") for k in ("frame", *beads, "g")]
        if len({a.size for a in arrays}) != 1:
            raise NetworkError(f"{pre}_frame", f"the {pre} arrays differ in length")
        f, g = arrays[0], arrays[-1]
        if f.size and (f.min() < 0 or f.max() >= net.n_frames):
            raise NetworkError(f"{pre}_frame", f"{pre} impacts outside the window")
        for name, a in zip(beads, arrays[1:-1]):
            if a.size and (a.min() < 0 or a.max() >= net.n_beads):
                raise NetworkError(f"{pre}_{name}", f"{pre} bead index out of range")
        if not (np.all(np.isfinite(g)) and np.all(g >= 0)):
            raise NetworkError(f"{pre}_g", f"{pre} impact geometry not finite and >= 0")
    kind = _array(net, "imp_kind")
    if kind.size and kind.max() > 1:
        raise NetworkError("imp_kind", "impact kind must be 0 (cylinder) or 1 (end cap)")
