"""Packed arrays (reduced/packing.py): exact round trips, the rounding bound, refusals."""
import base64
import json

import numpy as np
import pytest

from reduced.packing import (DTYPES, PackingError, b85decode, b85encode, mantissa_bound, pack,
                             pack_floats, round_mantissa, smallest_int, unpack, unpack_floats)


def test_every_dtype_and_shape_round_trips_bit_for_bit():
    rng = np.random.default_rng(1)
    arrays = {}
    for k, code in enumerate(DTYPES):
        dt = np.dtype(code)
        shape = [(0,), (1,), (37,), (5, 11)][k % 4]
        if dt.kind == "f":
            a = rng.standard_normal(shape).astype(dt) * 10.0 ** rng.integers(-30, 30, shape)
        else:
            info = np.iinfo(dt)
            a = rng.integers(info.min, info.max, shape, dtype=dt, endpoint=True)
        arrays[f"m{k}"] = a
    arrays["nan_inf"] = np.array([np.nan, np.inf, -np.inf, -0.0, 5e-324], np.float64)
    arrays["big_endian"] = np.arange(6, dtype=">i4").reshape(2, 3)
    back = unpack(json.loads(json.dumps(pack(arrays))))
    assert list(back) == list(arrays)
    for k, a in arrays.items():
        assert back[k].shape == a.shape and back[k].dtype == a.dtype.newbyteorder("=")
        assert back[k].tobytes() == a.astype(a.dtype.newbyteorder("=")).tobytes(), k


@pytest.mark.parametrize("n", [0, 1, 2, 3, 4, 5, 8, 999, 4096])
def test_base85_is_the_standard_library_s_and_inverts(n):
    data = np.random.default_rng(n).bytes(n)
    text = b85encode(data)
    assert text == base64.b85encode(data).decode("ascii")
    assert b85decode(text) == data
    assert '"' not in text and "\\" not in text  # JSON takes it as it is


@pytest.mark.parametrize("text, reason", [
    ("012345", "dangling"), ("01 34", "not base85"), ("~~~~~", "overflows"),
    ("abc\u00e9d", "not base85"),
])
def test_bad_base85_is_refused(text, reason):
    with pytest.raises(PackingError, match=reason):
        b85decode(text)


def test_rounding_keeps_its_bound_over_every_exponent_and_is_idempotent():
    rng = np.random.default_rng(2)
    x = (rng.uniform(1.0, 2.0, 200_000) * 2.0 ** rng.integers(-126, 127, 200_000)).astype(
        np.float32)
    x = np.concatenate([x, np.float32([0.0, 1.0, 1.9999999, np.finfo(np.float32).tiny])])
    for bits in (0, 4, 7, 12, 22):
        q = round_mantissa(x, bits)
        nz = x != 0
        rel = np.abs(q[nz].astype(float) / x[nz].astype(float) - 1.0)
        assert rel.max() <= mantissa_bound(bits)
        # nearly reached: its supremum, at a mantissa of 1 + half a kept step, is e / (1 + e)
        e = mantissa_bound(bits)
        assert rel.max() > 0.99 * e / (1.0 + e)
        assert np.array_equal(round_mantissa(q, bits), q)
        assert q[~nz].tolist() == [0.0]
        # rounded to nearest: never further than half a kept step, so unbiased on average
        assert abs(np.mean(q[nz].astype(float) / x[nz] - 1.0)) < 0.05 * mantissa_bound(bits)
    assert np.array_equal(round_mantissa(x, 23), x)


def test_float_lists_round_trip_exactly_and_repeated_values_pack_small():
    rng = np.random.default_rng(3)
    lifetimes = rng.integers(1, 300, 50_000) * 0.02  # whole numbers of samples
    radii = rng.uniform(1e-6, 5e-5, 20_000)
    for a in (lifetimes, radii, np.zeros(0), np.array([1.5])):
        obj = json.loads(json.dumps(pack_floats(a)))
        assert unpack_floats(obj).tobytes() == a.tobytes()
    # 300 distinct values: a table and an index, under 2 bytes per value (as JSON text ~5)
    assert "index" in {m[0] for m in pack_floats(lifetimes)["members"]}
    assert len(pack_floats(lifetimes)["data"]) < 2 * lifetimes.size
    # random float64: no table, at most 8 bytes per value in base85 (10 characters)
    assert len(pack_floats(radii)["data"]) < 10 * radii.size


def test_smallest_int_holds_every_value():
    for a, dt in (([0, -128, 127], np.int8), ([128], np.int16), ([-40000], np.int32),
                  ([2 ** 40], np.int64), ([], np.int8)):
        out = smallest_int(a)
        assert out.dtype == dt and out.tolist() == list(a)


def _packed():
    return pack({"a": np.arange(100, dtype=np.int32), "b": np.ones(10)})


@pytest.mark.parametrize("edit, reason", [
    (lambda o: o.__setitem__("data", o["data"][:20]), "truncated|cannot decode|dangling"),
    (lambda o: o["members"][0].__setitem__(2, [101]), "members 808|truncated|bytes"),
    (lambda o: o["members"][0].__setitem__(2, [99]), "more than"),
    (lambda o: o["members"][0].__setitem__(1, "|O"), "known dtype"),
    (lambda o: o.__setitem__("members", "a"), "members"),
    (lambda o: o.__setitem__("data", 5), "base85 text"),
    (lambda o: o["members"][0].__setitem__(2, [10 ** 12]), "allowed"),
])
def test_a_malformed_packed_object_is_refused_with_a_reason(edit, reason):
    obj = _packed()
    edit(obj)
    with pytest.raises(PackingError, match=reason):
        unpack(obj, max_bytes=1e9)


def test_a_malformed_float_list_is_refused():
    obj = pack_floats(np.arange(1000) * 0.5)
    with pytest.raises(PackingError, match="expected 999 float64 values"):
        unpack_floats({**obj, "n": 999})
    with pytest.raises(PackingError, match="encoding"):
        unpack_floats({**obj, "encoding": "zip"})
    other = pack({"values": np.arange(1000, dtype=np.int32)})
    with pytest.raises(PackingError, match="float64"):
        unpack_floats({**obj, **other})
