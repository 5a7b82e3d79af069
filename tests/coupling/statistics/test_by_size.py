"""Statistics per size class and the segregation index (coupling/statistics/by_size.py,
dem/segregation.py): closed forms on synthetic samples, the file's version-3 round trip."""
import math

import numpy as np
import pytest

from coupling.scene.size_distribution import SizeDistribution, sample_diameters
from coupling.statistics.by_size import class_bounds, small_classes
from coupling.statistics.calibration import contact_statistics
from coupling.statistics.file import read_statistics, statistics_to_dict, write_statistics
from dem.observers import ContactSamples
from dem.segregation import core_small_fraction, segregation_index

KW = dict(R_drum=0.04, E_bead=25e9, nu_bead=0.4, E_wall=200e9, nu_wall=0.3, caps=True,
          bridging_s=0.0)


def _samples(T=160, seed=0):
    """Beads 0-3 of 3 mm, 4-7 of 5 mm; the small ones on the wall every other 8 samples with
    one force, the large ones never; pairs (0, 4) always and (1, 2) in the first half."""
    F = np.zeros((T, 8))
    on = (np.arange(T) // 8) % 2 == 1
    F[on, :4] = 2e-3
    F[0] = F[-1] = 0.0
    frames = np.arange(T)
    pf = np.concatenate([frames, frames[: T // 2]])
    pi = np.concatenate([np.zeros(T, np.int64), np.ones(T // 2, np.int64)])
    pj = np.concatenate([np.full(T, 4, np.int64), np.full(T // 2, 2, np.int64)])
    pF = np.concatenate([np.full(T, 1e-3), np.full(T // 2, 4e-3)])
    order = np.argsort(pf, kind="stable")
    s = ContactSamples(0.02, 0.0, F, np.zeros_like(F), pf[order], pi[order], pj[order],
                       pF[order])
    d = np.array([3e-3] * 4 + [5e-3] * 4)
    return s, d


def test_classes_closed_forms():
    s, d = _samples()
    st = contact_statistics(s, R=2e-3, radii=0.5 * d, classes=(np.array([4e-3]), "table", None),
                            **KW)
    small, large = st.size_classes.classes
    assert (small.beads, large.beads) == (4, 4)
    # the whole bed: half of the small beads' frames, none of the large ones'
    on = ((np.arange(160) // 8) % 2 == 1).sum() - 1  # frame 159 forced off
    assert small.wall.contact_fraction == pytest.approx(on / 160)
    assert large.wall.contact_fraction == 0.0
    assert st.wall.contact_fraction == pytest.approx(on / 160 / 2)
    # Hertz radius with the bead's own R* = sqrt(R R') on the cylinder
    R = 1.5e-3
    Rs = math.sqrt(R / (1 / R - 1 / 0.04))
    Es = 1 / ((1 - 0.4**2) / 25e9 + (1 - 0.3**2) / 200e9)
    assert small.wall.mean_a_m == pytest.approx((3 * 2e-3 * Rs / (4 * Es)) ** (1 / 3), rel=1e-12)
    # coordination: small beads' contacts per small bead and frame (1 + 2 x 1/2) / 4
    assert small.pairs.coordination_number == pytest.approx((1 + 2 * 0.5) / 4)
    assert large.pairs.coordination_number == pytest.approx(1 / 4)
    assert st.pairs.coordination_number == pytest.approx(2 * 1.5 / 8)
    # the 3/5 mm pair's radius with R* = R_i R_j / (R_i + R_j)
    Ep = 1 / (2 * (1 - 0.4**2) / 25e9)
    a35 = (3 * 1e-3 * (1.5e-3 * 2.5e-3 / 4e-3) / (4 * Ep)) ** (1 / 3)
    assert large.pairs.mean_a_m == pytest.approx(a35, rel=1e-12)
    assert "wall.contact_fraction" in small.sampling_errors
    assert st.size_classes.segregation["small_fraction_bed"] == 0.5


def test_equal_radii_give_the_one_size_record():
    """Per-bead radii all equal to R: the whole bed's statistics are the one-size ones."""
    s, _ = _samples()
    one = contact_statistics(s, R=2e-3, **KW)
    same = contact_statistics(s, R=2e-3, radii=np.full(8, 2e-3), **KW)
    assert same.wall.mean_a_m == pytest.approx(one.wall.mean_a_m, rel=1e-14)
    assert same.pairs.mean_a_m == pytest.approx(one.pairs.mean_a_m, rel=1e-14)
    np.testing.assert_allclose(same.wall.episode_a_m, one.wall.episode_a_m, rtol=1e-14)
    assert one.size_classes is None


def test_quantile_classes_and_small_half():
    d = sample_diameters(SizeDistribution("lognormal", 2e-3, 0.4e-3), 400, 3)
    bounds, rule = class_bounds(SizeDistribution("lognormal", 2e-3, 0.4e-3), d)
    counts = np.bincount(np.searchsorted(bounds, d, side="right"))
    assert counts.tolist() == [100, 100, 100, 100] and "quantile" in rule
    assert small_classes(counts).tolist() == [True, True, False, False]
    assert small_classes(np.array([30, 40, 30])).tolist() == [True, False, False]
    few = class_bounds(SizeDistribution("normal", 2e-3, 0.4e-3), d[:60])[0]
    assert few.size == 1  # 60 beads: two classes of 30


def test_segregation_index_closed_forms():
    rng = np.random.default_rng(1)
    ang = rng.uniform(0, 2 * np.pi, 400)
    r = np.sqrt(rng.uniform(0, 1, 400))
    x, y = r * np.cos(ang), r * np.sin(ang)
    r = np.hypot(x - x.mean(), y - y.mean())  # from the centroid, as the index takes it
    # the small beads are the innermost quarter: the core holds only them
    small = r <= np.sort(r)[99]
    xc = core_small_fraction(x, y, small)
    assert xc == 1.0 and segregation_index(xc, 0.25) == 1.0
    # small beads outside the core: x_core = 0 -> -x_bed / (1 - x_bed)
    small_out = r >= np.sort(r)[300]
    assert segregation_index(core_small_fraction(x, y, small_out), 0.25) == pytest.approx(-1 / 3)
    # a random half: about 0
    mixed = rng.random(400) < 0.5
    assert abs(segregation_index(core_small_fraction(x, y, mixed), mixed.mean())) < 0.25


def test_file_round_trip_version_3_and_one_size_version_2(tmp_path):
    s, d = _samples()
    core = np.full(160, 0.75)
    st = contact_statistics(s, R=2e-3, radii=0.5 * d, classes=(np.array([4e-3]), "table", core),
                            mechanics={"beads.diameter": 4e-3}, **KW)
    assert st.size_classes.segregation["index"] == pytest.approx(0.5)
    p = write_statistics(st, tmp_path / "s.json")
    back = read_statistics(p)
    assert statistics_to_dict(back) == statistics_to_dict(st)
    assert statistics_to_dict(st)["schema_version"] == 3
    one = statistics_to_dict(contact_statistics(s, R=2e-3, **KW))
    assert one["schema_version"] == 2 and "size_classes" not in one


def test_calibrate_writes_the_classes_of_a_small_bidisperse_bed(tmp_path):
    """`lyodrum calibrate` of 30 beads (15 of 3 mm, 15 of 5 mm) in a small drum: version 3,
    two classes holding the batch's beads, the whole bed the sum of its classes, an index."""
    import json
    import subprocess
    import sys
    from pathlib import Path

    root = Path(__file__).resolve().parents[3]
    out = tmp_path / "b.stats.json"
    p = subprocess.run([sys.executable, "-m", "cli", "calibrate", "scenes/bidisperse.toml",
                        "--set", "beads.count=30", "--set", "drum.diameter=40 mm", "--set",
                        "drum.length=20 mm", "--duration", "0.6 s", "--allow-short", "--out",
                        str(out)], cwd=root, capture_output=True, text=True, timeout=300)
    assert p.returncode == 0, p.stderr
    assert "radial segregation index" in p.stderr and "class 1 (5 mm, 15 beads)" in p.stderr
    st = read_statistics(out)
    assert json.loads(out.read_text())["schema_version"] == 3
    small, large = st.size_classes.classes
    assert (small.beads, large.beads) == (15, 15)
    assert (small.diameter_mean_m, large.diameter_mean_m) == pytest.approx((3e-3, 5e-3))
    # the bed's wall fraction is the number-weighted mean of its classes'
    assert st.wall.contact_fraction == pytest.approx(
        0.5 * (small.wall.contact_fraction + large.wall.contact_fraction), rel=1e-12)
    assert st.pairs.coordination_number == pytest.approx(
        0.5 * (small.pairs.coordination_number + large.pairs.coordination_number), rel=1e-12)
    seg = st.size_classes.segregation
    assert -1.0 <= seg["index"] <= 1.0 and seg["small_fraction_bed"] == 0.5


def test_the_drawn_batch_is_part_of_the_mechanics():
    """A one-size scene of the batch's mean size and mass, or another draw of the distribution,
    is not the calibrated bed: `beads.diameter` differs (and the cache keys differ)."""
    from pathlib import Path

    from coupling.scene.load import load
    from coupling.statistics.cache import mechanics_digest
    from coupling.statistics.file import check_mechanics, mechanics_of

    root = Path(__file__).resolve().parents[3]
    lognormal = ['beads.diameter={ distribution = "lognormal", mean = "4 mm", sd = "0.8 mm" }',
                 "beads.count=40"]
    sized = load(root / "scenes" / "bidisperse.toml", lognormal)
    s, _ = _samples()
    st = contact_statistics(s, R=2e-3, **KW, mechanics=mechanics_of(sized))
    assert check_mechanics(st, sized) == []
    other = load(root / "scenes" / "bidisperse.toml", [*lognormal, "beads.seed=2"])
    assert "beads.diameter" in check_mechanics(st, other)
    one = load(root / "scenes" / "paper_drum.toml", [
        "beads.count=40", f"beads.diameter={sized.beads.diameter * 1e3!r} mm",
        f"beads.dry_mass={sized.beads.dry_mass * 1e6!r} mg", "material.porosity=0.4"])
    assert "beads.diameter" in check_mechanics(st, one)
    assert len({mechanics_digest(sized), mechanics_digest(other), mechanics_digest(one)}) == 3
