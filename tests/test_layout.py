"""The tests mirror the modules: `tests/<package>/.../test_<module>.py` tests
`<package>/.../<module>.py` (or the package `<module>/`). The few files named by a behaviour
that spans modules are listed here; a test file that neither mirrors a module nor is listed,
for instance one left behind when its module moved, fails."""
from tests.common import ROOT

PACKAGES = ("dem", "reduced", "coupling")
TOPICS = {  # file -> what it tests
    "coupling/commands/test_dem_thermal.py": "`lyodrum dem` with the thermal effects",
    "coupling/studies/test_validate_small.py": "the validation acceptance on validate_small",
    "coupling/studies/test_validate_small_gas.py": "the same with the gas gap and radiation at S = 100",
    "coupling/test_atomic_outputs.py": "atomic writes of every output file",
    "coupling/test_hardening.py": "bad input of every kind: exit 2 with one line, sizes, guardrails",
    "coupling/estimate/test_reasons_progress.py": "every reason string and progress bar of an estimate",
    "coupling/estimate/test_resolution.py": "the estimate's outputs do not depend on --every",
    "coupling/estimate/test_vapour_transport.py": "effects.vapour_transport in the reduced model and the estimate",
    "coupling/dem_run/test_vapour_dem.py": "effects.vapour_transport in the thermal DEM",
    "coupling/dem_run/test_pressure_dem.py": "a changing recipe pressure in the thermal DEM",
    "coupling/estimate/test_pressure_recipe.py": "a changing recipe pressure in every estimate mode",
    "dem/test_bed.py": "settled beds and rolling beads",
    "dem/test_conservation.py": "energy and momentum conservation of the DEM",
    "dem/test_impacts.py": "single impacts against contact mechanics",
    "dem/test_path_sampler.py": "dem.observers.PathSampler",
    "reduced/test_cache.py": "numba's disk cache holds the record-taking kernels",
    "reduced/test_fast_vs_reference.py": "the fast ensemble solver against the reference",
    "reduced/test_properties.py": "property-based tests of the bead law",
    "reduced/test_reference_properties.py": "property-based tests of the reference solver",
    "reduced/test_replay.py": "the recorded network (reduced.network) and its replay kernel",
    "reduced/test_sizes.py": "a polydisperse batch in the reduced model's kernels (BeadSizes)",
}


def unmirrored() -> set[str]:
    out = set()
    for package in PACKAGES:
        for test in (ROOT / "tests" / package).rglob("test_*.py"):
            rel = test.relative_to(ROOT / "tests")
            module = ROOT / rel.parent / rel.name.removeprefix("test_")
            if not (module.is_file() or module.with_suffix("").is_dir()):
                out.add(rel.as_posix())
    return out


def test_every_test_file_mirrors_a_module_or_is_a_listed_topic():
    files = unmirrored()
    assert sorted(files - TOPICS.keys()) == [], "mirror a module or list it in TOPICS"
    assert sorted(TOPICS.keys() - files) == [], "listed but mirrors a module now, or gone"


def test_every_test_folder_is_a_package():
    # duplicate basenames (tests/coupling/output/plots/test_estimate.py and
    # .../recording/test_estimate.py) import only as distinct packages
    for folder in (ROOT / "tests").rglob("*"):
        if folder.is_dir() and folder.name != "__pycache__" and any(folder.glob("test_*.py")):
            assert (folder / "__init__.py").is_file(), folder
