"""`lyodrum calibrate SCENE --out F.stats.json [--duration D] [--allow-short]`: writes the contact
statistics of a short, mechanics-only DEM run (`coupling.statistics.calibrate`)."""
from __future__ import annotations

import math
import sys

from coupling.statistics.calibrate import MIN_REVOLUTIONS, calibrate, check_duration, partial_path
from coupling.statistics.file import write_statistics


def run(scene, args) -> int:
    """`lyodrum calibrate`: writes the statistics file (and keeps it in the calibration cache);
    returns 0."""
    from coupling.statistics import cache as calibration_cache
    from coupling.output.tables import check_output_path

    check_output_path(args.out, "--out")
    check_duration(scene, args.duration, getattr(args, "allow_short", False))
    stats = calibrate(scene, args.duration, keep_partial=True)
    p = stats.provenance
    cut = p.get("interrupted")
    path = write_statistics(stats, partial_path(args.out) if cut else args.out)
    if not cut:
        calibration_cache.store(stats, scene, warn=lambda m: print(f"lyodrum calibrate: {m}",
                                                                    file=sys.stderr))
    if p.get("short_window"):
        print(f"lyodrum calibrate: warning: the statistics window is "
              f"{p['window_revolutions']:.2g} drum revolutions (< {MIN_REVOLUTIONS:g}): flagged "
              "short in the file; every estimate on it says so", file=sys.stderr)
    if not p["warmup"]["steady_state_found"]:
        print("lyodrum calibrate: warning: no statistically steady state found; the first half "
              "of the run was discarded (a longer --duration helps)", file=sys.stderr)
    se = stats.sampling_errors
    print(f"lyodrum calibrate: {path}: wall fraction {stats.wall.contact_fraction:.3f} "
          f"(+- {se.get('wall.contact_fraction', math.nan):.3f}), coordination "
          f"{stats.pairs.coordination_number:.2f} (+- "
          f"{se.get('pairs.coordination_number', math.nan):.2f}), "
          f"{stats.wall.episode_s.size} wall episodes; warm-up {stats.warmup_s:.2f} s, "
          f"window {stats.window_s:.2f} s simulated; {p['wall_time_s']:.0f} s wall",
          file=sys.stderr)
    if cut:
        print(f"interrupted at {cut['at_s']:.3g} s of {cut['of_s']:.3g} s simulated: the "
              f"statistics of the window sampled so far are in {path}; {args.out} was not "
              "written (rerun to calibrate the whole duration)", file=sys.stderr)
        return 130
    return 0
