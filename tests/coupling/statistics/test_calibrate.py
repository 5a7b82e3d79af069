"""`lyodrum calibrate`: statistics of two seeds agree within their reported sampling errors."""
import math

import numpy as np
import pytest

from coupling.statistics.calibrate import calibrate
from coupling.scene.load import load
from coupling.statistics.file import check_mechanics, read_statistics, write_statistics
from tests.common import PAPER, SMALL_BED

SCENE = PAPER
SMALL = list(SMALL_BED)

# the statistics the reduced model is parameterised by, and how to read each from a record
CORE = {
    "wall.contact_fraction": lambda s: s.wall.contact_fraction,
    "wall.mean_a_m": lambda s: s.wall.mean_a_m,
    "wall.force_mean_N": lambda s: s.wall.force_percentiles_N["mean"],
    "caps.contact_fraction": lambda s: s.caps.contact_fraction,
    "pairs.coordination_number": lambda s: s.pairs.coordination_number,
    "pairs.mean_a_m": lambda s: s.pairs.mean_a_m,
}


@pytest.fixture(scope="module")
def two_seeds():
    return [calibrate(load(SCENE, SMALL + [f"beads.seed={seed}"]), 8.0, progress=False)
            for seed in (1, 2)]


def test_two_seeds_agree_within_their_sampling_errors(two_seeds):
    a, b = two_seeds
    for key, get in CORE.items():
        se = math.hypot(a.sampling_errors[key], b.sampling_errors[key])
        assert se > 0 and math.isfinite(se), key
        # 3 combined standard errors: a two-sided 0.3 % test per statistic
        assert abs(get(a) - get(b)) <= 3 * se, (key, get(a), get(b), se)


def test_record_is_complete_and_consistent(two_seeds, tmp_path):
    s = two_seeds[0]
    scene = load(SCENE, SMALL + ["beads.seed=1"])
    assert check_mechanics(s, scene) == []
    assert check_mechanics(s, load(SCENE, SMALL[:-1] + ["drum.speed=10 rpm"])) == ["drum.speed"]
    p = s.provenance
    assert p["provisional"] is False and p["warmup"]["discarded_s"] == s.warmup_s
    assert s.warmup_s + s.window_s == pytest.approx(p["dem"]["simulated_s"], abs=0.03)
    assert s.bridging_s == pytest.approx(0.1) and s.sampling_interval_s == 0.02
    # bridging keeps phi <a>: the complete episodes carry no more contact-radius time than
    # the raw signal of the whole window
    beads = 40
    raw_integral = s.wall.contact_fraction * s.wall.mean_a_m * beads * s.window_s
    assert np.sum(s.wall.episode_s * s.wall.episode_a_m) <= raw_integral * (1 + 1e-9)
    # Hertz radii with the real modulus: a few micrometres for mN forces on 5 mm beads
    assert 1e-6 < s.wall.mean_a_m < 2e-5 and 1e-6 < s.pairs.mean_a_m < 2e-5
    assert s.pairs.lifetime_s.size > 0 and s.wall.gap_s.size > 0
    back = read_statistics(write_statistics(s, tmp_path / "s.stats.json"))
    assert back.pairs.coordination_number == s.pairs.coordination_number


def test_a_calibration_whose_samples_cannot_fit_is_refused_before_the_run(monkeypatch):
    """~250 bytes per sampled bead-frame at the peak (benchmarks/stats_file_size.py): 50,000
    beads over the default 9 revolutions (4500 frames) are ~56 GB, refused on an 8 GiB budget
    before any DEM step (the 64 bytes assumed before let 3 revolutions start: 4.8 GB)."""
    from coupling import sizes
    from coupling.dem_run import setup
    from coupling.errors import InputError
    from coupling.statistics.calibrate import PEAK_BYTES_PER_BEAD_FRAME, default_duration

    def no_dem(*args, **kw):
        raise AssertionError("the DEM started")

    monkeypatch.setattr(sizes, "memory_limit", lambda: 8.0 * 2 ** 30)
    monkeypatch.setattr(setup, "initial_simulation", no_dem)
    big = load(PAPER, ["beads.count=50000", "drum.length=4000 mm"])
    with pytest.raises(InputError) as e:
        calibrate(big, progress=False)
    assert e.value.file == "--duration" and "frames of 50000 beads" in e.value.reason
    assert default_duration(big) / 0.02 * 50000 * PEAK_BYTES_PER_BEAD_FRAME > 55e9
    # the paper bed passes the check (and reaches the DEM, stopped here)
    with pytest.raises(AssertionError, match="the DEM started"):
        calibrate(load(PAPER), progress=False)


def test_windows_cut_from_one_run_are_its_calibration_where_they_coincide():
    """`sample_run` + `window_statistics` (what the calibration-length study cuts one run into)
    give `calibrate`'s record over the detected window, and consecutive windows of their own
    length, the shorter one flagged short."""
    from coupling.statistics.calibrate import (MIN_REVOLUTIONS, detect_warmup, reduce_samples,
                                               revolutions, sample_run, window_statistics)
    from coupling.statistics.file import statistics_to_dict

    scene = load(SCENE, SMALL + ["beads.seed=3"])
    params, samplers, run, seg = sample_run(scene, 4.0, progress=False)
    sampler, flow, paths_sampler = samplers
    samples, paths = sampler.samples(), paths_sampler.samples()
    start, steady, block = detect_warmup(samples, flow.table(), scene)
    whole = reduce_samples(scene, params, list(samplers), run, requested_s=4.0)
    info = {"steady_state_found": steady, "block_s": block * samples.dt}
    n = samples.n_frames
    again = window_statistics(scene, params, samples.frames(start, n), paths.frames(start, n),
                              run, requested_s=4.0,
                              warmup={**info, "discarded_s": start * samples.dt})
    a, b = statistics_to_dict(whole), statistics_to_dict(again)
    for d in (a, b):
        d["provenance"].pop("created")
    assert a == b
    half = (n - start) // 2
    parts = [window_statistics(scene, params, samples.frames(lo, lo + half),
                               paths.frames(lo, lo + half), run, requested_s=4.0,
                               warmup={**info, "discarded_s": lo * samples.dt})
             for lo in (start, start + half)]
    for k, s in enumerate(parts):
        assert s.window_s == pytest.approx(half * samples.dt)
        assert s.warmup_s == pytest.approx((start + k * half) * samples.dt)
        rev = revolutions(scene, s.window_s)
        assert s.provenance["window_revolutions"] == pytest.approx(rev)
        assert s.provenance["short_window"] is (rev < MIN_REVOLUTIONS)
