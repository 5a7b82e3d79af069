"""The estimate recording's 3-D bed view (issue 18 item 7), read back with rerun's reader."""
import numpy as np
import pytest

from coupling.output.recording.bed_view import ABOUT, bed_positions, quantile_values
from coupling.output.recording.dem import viridis
from coupling.output.recording.estimate import record_estimate, water_content_histograms
from tests.coupling.output.recording.test_estimate import N_OUT, T_SUB_K, _read, _temporal, _ts


def test_bed_positions_fill_the_bottom_without_overlap():
    r, R, L = 2.5e-3, 60e-3, 40e-3
    p = bed_positions(500, r, R, L)
    assert p.shape == (500, 3)
    gaps = np.linalg.norm(p[:, None] - p[None], axis=2) + np.eye(500)
    assert gaps.min() >= 2 * r * (1 - 1e-12)  # no two beads overlap
    assert (np.hypot(p[:, 0], p[:, 1]) <= R - r + 1e-12).all()  # inside the wall
    assert (np.abs(p[:, 2]) <= L / 2 - r + 1e-12).all()  # inside the caps
    # a bed: every bead below a flat surface in the lower half, the lowest on the wall
    assert p[:, 1].max() < 0 and p[:, 1].min() == pytest.approx(-R + r)
    # packed: hexagonal columns hold 0.605 of the space in bulk (0.9069 x 2/3); the curved
    # wall's half-empty sites and the partial top row take some, never down to a loose 0.4
    h = p[:, 1].max() + r + R  # bed depth
    eps = np.arccos(1 - h / R)
    segment = R * R * (eps - np.sin(eps) * np.cos(eps)) * L
    assert 0.4 < 500 * 4 / 3 * np.pi * r**3 / segment < 0.605


def test_quantile_values_of_a_histogram():
    rng = np.random.default_rng(1)
    X = rng.uniform(0.05, 0.3, 100_000)
    edges = np.linspace(0.0, 0.33, 34)
    counts = np.histogram(X, edges)[0]
    q = quantile_values(counts, edges, 50)
    assert np.all(np.diff(q) >= 0)
    # uniform on [0.05, 0.3]: the mid-quantiles are 0.05 + 0.25 (k + 1/2)/50 (bins resolve it)
    np.testing.assert_allclose(q, 0.05 + 0.25 * (np.arange(50) + 0.5) / 50, atol=2e-3)
    assert np.isnan(quantile_values(np.zeros(33), edges, 3)).all()


def test_the_recording_has_the_bed_beside_the_curves(tmp_path):
    ts = _ts()
    edges = np.linspace(0.0, 0.33, 34)
    rng = np.random.default_rng(3)
    X = np.clip(0.33 - (0.26 + 0.05 * rng.standard_normal(800))[None, :]
                * (ts.time_s.to_numpy() / ts.time_s.iloc[-1])[:, None], 0, 0.33)
    counts = water_content_histograms(X, edges)
    path = tmp_path / "e.rrd"
    bed = {"n": 100, "r": 2.5e-3, "R": 40e-3, "L": 20e-3, "X0": 0.33}
    record_estimate(path, ts, counts, edges, T_sub_K=T_SUB_K, limit=0.07, bed=bed,
                    recording_id="bed")
    ents = _read(path)
    assert {"/bed/beads", "/bed/drum", "/bed/about"} <= set(ents)
    static = ents["/bed/beads"]["static"][0]
    pos = np.array(static.column("Points3D:positions").to_pylist()[0])
    np.testing.assert_allclose(pos, bed_positions(100, 2.5e-3, 40e-3, 20e-3), rtol=1e-6,
                               atol=1e-9)  # float32 in the file
    times, colours = _temporal(ents["/bed/beads"]["temporal"], "Points3D:colors")
    assert len(times) == N_OUT
    np.testing.assert_allclose(times, ts.time_s, rtol=1e-9, atol=1e-9)
    first = np.array(colours[0], dtype=np.uint32)
    assert len(first) == 100
    # all as loaded: every bead in the histogram's top bin [0.32, 0.33], so its colour between
    # viridis(0.32/0.33) and viridis(1) channel by channel (rerun packs RGBA as 0xRRGGBBAA)
    rgb = np.stack([(first >> 24) & 255, (first >> 16) & 255, (first >> 8) & 255], axis=1)
    ends = viridis(np.array([edges[-2] / 0.33, 1.0])).astype(int)
    lo, hi = ends.min(axis=0), ends.max(axis=0)
    assert ((rgb >= lo) & (rgb <= hi)).all()
    # at the end: the bead nearest the wall is the driest (darkest), the deepest the wettest
    last = np.array(colours[-1], dtype=np.uint32)
    depth = 40e-3 - np.hypot(pos[:, 0], pos[:, 1])
    lum = lambda c: ((c >> 24) & 255) * 0.299 + ((c >> 16) & 255) * 0.587 + ((c >> 8) & 255) * 0.114  # noqa: E731
    assert lum(last[np.argmin(depth)]) < lum(last[np.argmax(depth)])
    about = ents["/bed/about"]["static"][0].column("TextDocument:text").to_pylist()[0]
    assert about[0] == ABOUT if isinstance(about, list) else about == ABOUT
    assert "not DEM positions" in ABOUT


def test_without_a_histogram_no_bed(tmp_path):
    path = tmp_path / "e.rrd"
    record_estimate(path, _ts(), bed={"n": 10, "r": 2.5e-3, "R": 40e-3, "L": 20e-3, "X0": 0.33})
    assert not any(e.startswith("/bed") for e in _read(path))
