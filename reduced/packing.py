"""Compact binary arrays inside a JSON file: byte-shuffled, xz-compressed, base85-encoded.

Why: the statistics file (docs/outputs.md §4) is JSON, and its long arrays (the recorded contact
network, `reduced.network`, and lists of 10^5 contact lifetimes) dominate it. As JSON text a
float costs ~19 characters; packed it costs what its information does. Packing is lossless:
`unpack(pack(a))` is `a` bit for bit. Rounding a float to fewer mantissa bits
(`round_mantissa`) is a separate, explicit step with a stated bound.

Layout of a packed object: `{"members": [[name, dtype, shape], ...], "data": base85}`; `data`
is one xz stream of the members' bytes in order, each member C-ordered, little-endian and byte
shuffled (all first bytes of its items, then all second bytes, ...): the high bytes of small
integers and the exponents of floats then form long runs the compressor takes almost for free.
Base85 (RFC 1924's alphabet, as Python's `base64.b85encode`) costs 25 % over the bytes where
base64 costs 33 %, and none of its characters needs escaping in JSON.
"""
from __future__ import annotations

import lzma
import math

import numpy as np

#: the item types a packed member may have (no objects, no pickles)
DTYPES = ("|u1", "|i1", "<u2", "<i2", "<u4", "<i4", "<i8", "<f4", "<f8")
#: xz preset: 9 (its largest dictionary) compresses the paper bed's network ~4 % better than 6
#: for ~2x the time (a few seconds, once per calibration)
XZ_PRESET = 9
#: encoding name of a packed float list (`pack_floats`)
FLOATS_ENCODING = "f8+xz+base85"


class PackingError(ValueError):
    """A malformed packed object; `reason` says what is wrong."""

    def __init__(self, reason: str):
        self.reason = reason
        super().__init__(reason)


def _little(a: np.ndarray) -> np.ndarray:
    a = np.ascontiguousarray(a)
    return a.astype(a.dtype.newbyteorder("<")) if a.dtype.byteorder == ">" else a


def pack(arrays: dict) -> dict:
    """The packed object of `arrays` (name -> numeric ndarray), in their order."""
    members, chunks = [], []
    for name, a in arrays.items():
        a = _little(np.asarray(a))
        code = a.dtype.str
        if code not in DTYPES:
            raise TypeError(f"{name}: cannot pack dtype {a.dtype}")
        members.append([name, code, list(a.shape)])
        chunks.append(a.reshape(-1).view(np.uint8).reshape(-1, a.itemsize).T.tobytes())
    data = lzma.compress(b"".join(chunks), format=lzma.FORMAT_XZ, preset=XZ_PRESET)
    return {"members": members, "data": b85encode(data)}


def _members(obj) -> list[tuple[str, np.dtype, tuple[int, ...]]]:
    members = obj.get("members") if isinstance(obj, dict) else None
    if not isinstance(members, list):
        raise PackingError("expected `members`, a list of [name, dtype, shape]")
    out = []
    for m in members:
        if not (isinstance(m, list) and len(m) == 3 and isinstance(m[0], str)
                and m[1] in DTYPES and isinstance(m[2], list)
                and all(isinstance(n, int) and not isinstance(n, bool) and n >= 0
                        for n in m[2])):
            raise PackingError(f"member {str(m)[:40]} is not [name, dtype, shape] of a "
                               f"known dtype ({', '.join(DTYPES)})")
        out.append((m[0], np.dtype(m[1]), tuple(m[2])))
    return out


def unpack(obj, max_bytes: float = math.inf) -> dict:
    """Inverse of `pack`: name -> ndarray (native byte order). PackingError when malformed or
    when the members would exceed `max_bytes` (a guard against a file that claims, or
    decompresses to, more than it may hold)."""
    members = _members(obj)
    sizes = [int(np.prod(shape, dtype=np.int64)) * dt.itemsize for _, dt, shape in members]
    total = sum(sizes)
    if total > max_bytes:
        raise PackingError(f"the members hold {total} bytes, more than the {max_bytes:.3g} "
                           "allowed")
    text = obj.get("data")
    if not isinstance(text, str):
        raise PackingError("expected `data`, base85 text")
    raw = b85decode(text)
    try:
        d = lzma.LZMADecompressor(format=lzma.FORMAT_XZ)
        buf = d.decompress(raw, max_length=total + 1)
    except (ValueError, lzma.LZMAError) as e:
        raise PackingError(f"cannot decode the data ({type(e).__name__}: "
                           f"{' '.join(str(e).split())[:80]})") from None
    if len(buf) > total:
        raise PackingError(f"the data hold more than the members' {total} bytes")
    if not d.eof:
        raise PackingError("the data stream is truncated")
    if len(buf) < total:
        raise PackingError(f"the data hold {len(buf)} bytes, the members {total}")
    out, pos = {}, 0
    for (name, dt, shape), size in zip(members, sizes):
        plane = np.frombuffer(buf, np.uint8, size, pos).reshape(dt.itemsize, -1)
        out[name] = plane.T.copy().view(dt).reshape(shape).astype(dt.newbyteorder("="))
        pos += size
    return out


_B85 = np.frombuffer(b"0123456789ABCDEFGHIJKLMNOPQRSTUVWXYZabcdefghijklmnopqrstuvwxyz"
                     b"!#$%&()*+-;<=>?@^_`{|}~", np.uint8)
_B85_VALUE = np.full(256, 255, np.uint8)
_B85_VALUE[_B85] = np.arange(85, dtype=np.uint8)
_POW85 = 85 ** np.arange(4, -1, -1, dtype=np.uint64)


def b85encode(data: bytes) -> str:
    """`base64.b85encode(data).decode()`, vectorised (the standard library's is pure Python:
    ~1 s for the paper bed's 5 MB)."""
    pad = -len(data) % 4
    words = np.frombuffer(data + bytes(pad), ">u4").astype(np.uint64)
    digits = (words[:, None] // _POW85) % 85
    text = _B85[digits.astype(np.intp)].tobytes()
    return text[:len(text) - pad].decode("ascii")


def b85decode(text: str) -> bytes:
    """Inverse of `b85encode`; PackingError on a character outside the alphabet or a group
    beyond 32 bits (as `base64.b85decode`)."""
    try:
        raw = text.encode("ascii")
    except UnicodeEncodeError:
        raise PackingError("the data are not base85 text") from None
    pad = -len(raw) % 5
    if pad == 4:  # one character alone encodes no byte
        raise PackingError("the base85 text has a dangling character")
    values = _B85_VALUE[np.frombuffer(raw + b"~" * pad, np.uint8)]
    if np.any(values == 255):
        k = int(np.argmax(values == 255))
        raise PackingError(f"character {k} of the data is not base85")
    words = values.reshape(-1, 5).astype(np.uint64) @ _POW85
    if words.size and int(words.max()) >= 1 << 32:
        raise PackingError("the base85 text overflows 32 bits")
    out = words.astype(">u4").tobytes()
    return out[:len(out) - pad]


def smallest_int(a) -> np.ndarray:
    """Whole numbers in the smallest signed type that holds them (deltas and run lengths are
    mostly small: one or two bytes instead of four)."""
    a = np.asarray(a, np.int64)
    lo, hi = (int(a.min()), int(a.max())) if a.size else (0, 0)
    for t in (np.int8, np.int16, np.int32):
        info = np.iinfo(t)
        if info.min <= lo and hi <= info.max:
            return a.astype(t)
    return a


def round_mantissa(x, bits: int) -> np.ndarray:
    """float32 `x` rounded to nearest (ties to even) with `bits` of its 23 mantissa bits kept:
    relative error at most 2**-(bits + 1) for every finite value (zero stays zero); idempotent. The
    dropped bits are zeros, which the byte shuffle and xz then store for almost nothing."""
    if not 0 <= bits <= 23:
        raise ValueError("bits must be in 0..23")
    x = np.ascontiguousarray(x, np.float32)
    if bits == 23:
        return x.copy()
    drop = 23 - bits
    u = x.view(np.uint32).astype(np.uint64)
    # to nearest, ties to even (unbiased); a carry into the exponent is still exact rounding
    u = ((u + ((1 << (drop - 1)) - 1) + ((u >> drop) & 1)) >> drop) << drop
    return u.astype(np.uint32).view(np.float32)


def mantissa_bound(bits: int) -> float:
    """The relative error bound of `round_mantissa(x, bits)`."""
    return 2.0 ** -(bits + 1)


def pack_floats(a) -> dict:
    """A float64 array as a packed object `{"encoding": FLOATS_ENCODING, ...}`, lossless: as its
    values, or as a table of its distinct values and an index into it when that is smaller
    (contact lifetimes are whole numbers of samples: a few hundred distinct values)."""
    a = np.ascontiguousarray(a, np.float64).reshape(-1)
    table, index = np.unique(a, return_inverse=True)
    plain = pack({"values": a})
    if table.size < a.size // 4:
        indexed = pack({"table": table, "index": index.astype(
            np.uint16 if table.size <= 1 << 16 else np.uint32).reshape(-1)})
        if len(indexed["data"]) < len(plain["data"]):
            plain = indexed
    return {"encoding": FLOATS_ENCODING, "n": int(a.size), **plain}


def unpack_floats(obj, max_items: float = math.inf) -> np.ndarray:
    """Inverse of `pack_floats`; PackingError when malformed."""
    if obj.get("encoding") != FLOATS_ENCODING:
        raise PackingError(f"unknown encoding {obj.get('encoding')!r:.40}")
    n = obj.get("n")
    if isinstance(n, bool) or not isinstance(n, int) or not 0 <= n <= max_items:
        raise PackingError(f"expected `n`, a whole number in 0..{max_items:.3g}, got {n!r:.40}")
    arrays = unpack(obj, max_bytes=16.0 * n + 8.0 * (1 << 16))
    if set(arrays) == {"values"}:
        out = arrays["values"]
    elif set(arrays) == {"table", "index"}:
        table, index = arrays["table"], arrays["index"]
        if table.dtype != np.float64 or index.dtype.kind != "u":
            raise PackingError("expected a float64 table and an unsigned index")
        if index.size and int(index.max()) >= table.size:
            raise PackingError("an index points beyond the table")
        out = table[index]
    else:
        raise PackingError(f"expected members `values` or `table` and `index`, got "
                           f"{sorted(arrays)}")
    if out.dtype != np.float64 or out.shape != (n,):
        raise PackingError(f"expected {n} float64 values, got {out.dtype} of shape {out.shape}")
    return out
