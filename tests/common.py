"""Paths and small scenes shared by the test modules (the fixtures are in tests/conftest.py)."""
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
PAPER = ROOT / "scenes" / "paper_drum.toml"
VALIDATE_SMALL = ROOT / "scenes" / "validate_small.toml"

#: the paper scene cut to 40 beads in a 50 x 15 mm drum at 30 rpm: a tumbling bed whose DEM
#: costs seconds per simulated second (the statistics' mechanics differ: the reduced model on
#: it needs `reduced.allow_other_mechanics=true`)
SMALL_BED = ("beads.count=40", "drum.diameter=50 mm", "drum.length=15 mm", "drum.speed=30 rpm")


def set_options(items) -> list[str]:
    """`--set` options of the command line for scene overrides KEY=VALUE."""
    return [a for s in items for a in ("--set", s)]


def small_scene(*extra, S=3e5):
    """The small bed at thermal time scaling S (its 40 beads dry within seconds simulated)."""
    from coupling.scene.load import load

    return load(PAPER, [*SMALL_BED, f"dem.thermal_time_scaling={S:g}",
                        "process.duration=120000 s", *extra])
