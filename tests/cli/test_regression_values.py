"""Every command's output on the shipped scenes, bit for bit against stored values.

The stored values (`regression_values.json` beside this file) were first computed at commit
674eb5c, before the restructuring of issue 14, and the restructured code reproduced every case
bit for bit. They were recomputed (the commit is in the file) once the intended changes of
issues 18 and 21 landed: `estimate`, `sweep` and both `validate` cases changed with the step
chosen by accuracy instead of by the output interval; `calibrate` changed only in the impacts'
geometry sums (the exact Hertz contact-time prefactor 2.8683 instead of 2.87); `dem`,
`accuracy` and `estimate --model penetration` were identical (new keys only). Issue 16 (vapour
transport, product temperature, recipes) recomputed `calibrate`, `dem`, `estimate` and `sweep`
with `--only` at 8805f2f (the other cases are those of 2319e3a): new
columns and keys, and the scene digests and point ids that hash the new scene keys; every number
was unchanged. On the machine of 2026-12-24 (AMD EPYC, numpy 2.4.6, numba 0.68.1) `calibrate`,
`dem` and `estimate --model penetration` differed in the last bits of a few reductions (rel.
2.8e-15, 1.9e-15; the penetration case's energy-closure residual by 8e-4 of itself, its times by at most
7e-7) at the unchanged code of cc828b0: recomputed there with `--only`, and the pressure-recipe
work of issue 16 reproduced them bit for bit; it added one column to `sweep`'s table
(`process_quantities.vapour_volume_flow_basis`), recomputed at a852d98,
every number unchanged. Issue 19 item 5 (statistics files version 2: packed arrays, the network
as packed streams, its gas-gap and impact geometry rounded to 7 mantissa bits) recomputed
`calibrate` with `--only` at 1bc5bbf (the file's `commit`): only `schema_version` (1 -> 2), the
network's `encoding`, its new keys `mantissa_bits` and `pair_impacts_by_pair`, and the sums of
the three rounded members changed (`imp_g` by -2.3e-4, `near_h` by +2.5e-4, `pimp_g` by -4.6e-5
of themselves); the other 168 values (every list, and the network's other arrays, which
`flatten` decodes to the names and sums of version 1) bit for bit. `estimate` (the paper
scene on its rewritten file) and `validate_reduced_replay` were checked there unchanged
(0 of 138 and 0 of 143 values). The rewritten paper file also changed `sweep`'s `point_id`
(a hash of the base scene's statistics file, which the paper scene names even where the points
set the constant model): recomputed with `--only sweep` at the merge e709617, every other value
of the case unchanged. To recompute, run
this module as a script on a checkout (here on 674eb5c, as first done):

    git worktree add /tmp/base 674eb5c
    cd /tmp/base && $REPO/.venv/bin/python $REPO/tests/cli/test_regression_values.py \\
        --root /tmp/base --write $REPO/tests/cli/regression_values.json

(`$REPO` this checkout; `--only CASE...` recomputes some cases and keeps the others.)

Each case runs in a subprocess whose working directory is the checkout under test (so its
packages are the ones imported, which `measure` checks) with `NUMBA_NUM_THREADS=1`. At a fixed
thread count every case is deterministic (fixed seeds, fixed step sizes, no wall-clock
decisions), so the comparison is exact float equality: a change of the last bit of any stored
number fails. Excluded are only what depends on the machine or the moment (wall times,
particle-steps per second, paths, dates, commits, the package version). The values hold for the
numpy, numba and CPU they were computed with (no fastmath anywhere); on another machine the last
bits of a reduction may differ, and the values are recomputed there from 674eb5c as above.

The cases are tiny (tens of beads, seconds of simulated time): with a warm numba cache each
takes seconds to a minute on a loaded 2-core machine (`accuracy` the longest). What they cover:
- `estimate`: the paper scene with its shipped statistics (reduced model, 2 replicates of the
  500 beads), its JSON and both tables; the penetration model (`--model penetration`) too;
- `dem`: 40 beads in a 50 x 15 mm drum at 30 rpm, with the paper's thermal effects at S = 3e5,
  1 s of simulated time after the settling; its JSON summary, time series and bead table;
- `calibrate`: the same bed, 2 s; the statistics file (arrays as length and exact sum);
- `validate`: `scenes/validate_small.toml` with its shipped statistics, 30 beads at 60 rpm,
  S = 1e6, one DEM seed. The command chooses S from its wall-time budget (not reproducible),
  so the study it runs, `coupling.studies.validate.validate`, is called with S given. These
  30 beads are not the 100 of the recorded network, so the reduced model runs the renewal
  process; `validate_reduced_replay` runs validate's reduced half on the shipped scene at the
  S = 6400 (`tests/coupling/studies/test_validate_small.py` ran there until 2026-12-25; it
  runs at 12800 now, to halve its cost), where it replays the recorded
  contacts (`reduced.network`);
- `accuracy`: the reduced model's ladders on 40 beads of the paper scene, constant contact
  model over 2 h, with an unbounded budget (the budget decides which rows run; with no bound
  every row runs) and without the DEM knobs (the DEM is covered by `dem` and `validate`);
- `sweep`: two wall temperatures of the paper scene, constant contact model, one local worker;
  the table's rows.
"""
from __future__ import annotations

import argparse
import hashlib
import json
import os
import subprocess
import sys
import tempfile
from pathlib import Path

ROOT = Path(__file__).resolve().parents[2]
VALUES = Path(__file__).with_name("regression_values.json")
PAPER = "scenes/paper_drum.toml"
SMALL_BED = ["beads.count=40", "drum.diameter=50 mm", "drum.length=15 mm", "drum.speed=30 rpm"]
CONSTANT = ["reduced.contacts.model=constant", "reduced.replicates=2"]


#: keys (at any depth) whose values depend on the machine or the moment, not on the physics
VOLATILE = {"wall_time_s", "solver_wall_time_s", "particle_steps_per_s", "dem_wall_time_s",
            "reduced_wall_time_s", "dem_particle_steps_per_s", "scene", "path", "date",
            "created", "commit", "version", "lyodrum_version", "code_version", "host",
            "machine", "statistics", "out", "output", "files", "speedup",
            "estimated_wall_time_s", "budget_s", "notes", "progress", "wall_s", "python",
            "numba", "numpy", "timeseries", "beads_table", "trajectory", "checkpoint"}


def _sets(items):
    return [a for s in items for a in ("--set", s)]


def _cli(*argv):
    return [sys.executable, "-m", "cli", *argv]


def _python(code):
    return [sys.executable, "-c", code]


# the library calls name their modules in both layouts: the one of coupling/ in rooms and the
# flat one of 674eb5c where the stored values come from
VALIDATE_CODE = """
import json
try:
    from coupling.scene.load import load
    from coupling.statistics.file import read_statistics
    from coupling.studies.validate import validate
except ImportError:
    from coupling.scene import load
    from coupling.statistics_file import read_statistics
    from coupling.validate import validate
scene = load("scenes/validate_small.toml", ["beads.count=30", "drum.speed=60 rpm",
             "reduced.allow_other_mechanics=true", "reduced.replicates=2"])
stats = read_statistics("scenes/validate_small.stats.json")
out = validate(scene, S=1e6, stats=stats, n_seeds=1, log=lambda m: None)
tables = out.pop("tables")
out["tables"] = {k: {c: [float(v.sum()), len(v)] for c, v in t.items()} for k, t in tables.items()}
print(json.dumps(out, default=float))
"""

REPLAY_CODE = """
import json
try:
    from coupling.scene.load import load
    from coupling.statistics.file import read_statistics
    from coupling.studies.validate import with_scaling
    from coupling.estimate.reduced_run import run_reduced
except ImportError:
    from coupling.scene import load
    from coupling.statistics_file import read_statistics
    from coupling.validate import with_scaling
    from coupling.reduced_run import run_reduced
scene = load("scenes/validate_small.toml", ["reduced.replicates=2"])
stats = read_statistics("scenes/validate_small.stats.json")
S = 6400.0
red = run_reduced(with_scaling(scene, S), S=S, stats=stats, every=scene.process.duration / 1000)
out = dict(red.summary)
out["tables"] = {name: {c: [float(v.sum()), len(v)] for c, v in t.items()}
                 for name, t in (("ts", red.ts), ("beads", red.beads))}
print(json.dumps(out, default=float))
"""

ACCURACY_CODE = """
import json
try:
    from coupling.scene.load import load
    from coupling.studies.accuracy.study import study
except ImportError:
    from coupling.scene import load
    from coupling.accuracy import study
scene = load("scenes/paper_drum.toml", ["beads.count=40", "reduced.replicates=2",
             "process.duration=2 h", "reduced.contacts.model=constant"])
out = study(scene, 1e9, log=lambda m: None, dem=False)
print(json.dumps(out, default=float))
"""


def cases(tmp: Path, root: Path = ROOT) -> dict:
    """name -> (argv, files whose tables are compared); argv prints one JSON object."""
    return {
        "estimate": (_cli("estimate", PAPER, *_sets(["reduced.replicates=2"]),
                          "--timeseries", str(tmp / "ts.parquet"),
                          "--beads-out", str(tmp / "beads.parquet"), "--json"),
                     [tmp / "ts.parquet", tmp / "beads.parquet"]),
        "estimate_penetration": (_cli("estimate", PAPER, "--model", "penetration",
                                      "--timeseries", str(tmp / "pen.parquet"), "--json"),
                                 [tmp / "pen.parquet"]),
        "dem": (_cli("dem", PAPER, *_sets(SMALL_BED + ["dem.thermal_time_scaling=3e5"]),
                     "--duration", "3e5 s", "--out", str(tmp / "dem"), "--json"),
                [tmp / "dem" / "timeseries.parquet", tmp / "dem" / "beads.parquet"]),
        # 2 s is one revolution of this bed: `--allow-short` since the 2-revolution minimum
        # (the stored values are of the same run, made before the option existed)
        "calibrate": (_cli("calibrate", PAPER, *_sets(SMALL_BED), "--duration", "2 s",
                           *(["--allow-short"] if _knows_allow_short(root) else []),
                           "--out", str(tmp / "c.stats.json")), [tmp / "c.stats.json"]),
        "validate": (_python(VALIDATE_CODE), []),
        "validate_reduced_replay": (_python(REPLAY_CODE), []),
        "accuracy": (_python(ACCURACY_CODE), []),
        "sweep": (_cli("sweep", PAPER, *_sets(CONSTANT + ["beads.count=50",
                                                          "drum.wall_temperature=10 degC,30 degC"]),
                       "--workers", "1", "--out", str(tmp / "sweep.parquet"), "--json"),
                  [tmp / "sweep.parquet"]),
    }


def _env():
    env = {k: v for k, v in os.environ.items() if k not in ("PYTHONPATH", "NUMBA_DISABLE_JIT")}
    env["NUMBA_NUM_THREADS"] = "1"
    return env


def volatile(key: str) -> bool:
    """A key whose value is a wall-clock time, a speed of this machine or a path."""
    return (key in VOLATILE or "wall_time" in key or key.endswith("_wall_s")
            or "steps_per_s" in key)


def npz_values(text: str) -> dict:
    """The arrays of an npz+base64 field (the recorded contact network) as shape and exact
    sum each: the zip container itself carries the time it was written."""
    import base64
    import io

    import numpy as np

    out = {}
    with np.load(io.BytesIO(base64.b64decode(text))) as z:
        for name in sorted(z.files):
            a = z[name]
            out[f"{name}.shape"] = list(a.shape)
            out[f"{name}.sum"] = float(np.sum(a, dtype=np.float64))
    return out


def stream_values(network: dict) -> dict:
    """The arrays of a network in the stream encoding of statistics files version 2, by the
    names and dtypes-free values `npz_values` gives those of version 1 (so that a network
    stored either way compares member by member)."""
    import numpy as np

    from reduced.network import (_FIELDS, _IMPACT_FIELDS, _PATH_FIELDS, _array,
                                 network_from_text)

    net = network_from_text(network)
    names = (_FIELDS + (_PATH_FIELDS if net.has_paths else ())
             + (_IMPACT_FIELDS if net.has_impacts else ()))
    out = {}
    for name in sorted(names):
        a = _array(net, name)
        out[f"{name}.shape"] = list(a.shape)
        out[f"{name}.sum"] = float(np.sum(a, dtype=np.float64))
    return out


def _numbers(obj, prefix: str) -> dict:
    return {prefix + "len": len(obj), prefix + "sum": float(sum(float(v) for v in obj))}


def flatten(obj, prefix="") -> dict:
    """Numbers, strings, booleans and None of a JSON object by their dotted path, volatile keys
    left out; a list of numbers longer than 8 (or a packed one, `reduced.packing`) becomes its
    length and exact sum, a recorded network its arrays' shapes and exact sums."""
    from reduced.network import ENCODING
    from reduced.packing import FLOATS_ENCODING, unpack_floats

    out = {}
    if isinstance(obj, dict) and obj.get("encoding") == FLOATS_ENCODING:
        return _numbers(unpack_floats(obj).tolist(), prefix)
    if isinstance(obj, dict):
        for k, v in obj.items():
            if volatile(k):
                continue
            if k == "arrays" and obj.get("encoding") == "npz+base64":
                out.update({f"{prefix}{k}.{n}": x for n, x in npz_values(v).items()})
                continue
            if k == "arrays" and obj.get("encoding") == ENCODING:
                out.update({f"{prefix}{k}.{n}": x for n, x in stream_values(obj).items()})
                continue
            if k == "members" and obj.get("encoding") == ENCODING:
                continue  # the streams' layout: `arrays` holds what they decode to
            out.update(flatten(v, f"{prefix}{k}."))
    elif isinstance(obj, list):
        if len(obj) > 8 and all(isinstance(v, (int, float)) and not isinstance(v, bool)
                                for v in obj):
            out.update(_numbers(obj, prefix))
        else:
            for i, v in enumerate(obj):
                out.update(flatten(v, f"{prefix}{i}."))
    else:
        out[prefix.rstrip(".")] = obj
    return out


def table_values(path: Path) -> dict:
    """A table file's shape, and per column the exact sum of its numbers (or a digest of its
    text): a change in any entry changes it."""
    if path.suffix == ".json":
        return flatten(json.loads(path.read_text()))
    import pandas as pd

    t = pd.read_parquet(path) if path.suffix == ".parquet" else pd.read_csv(path)
    out = {"rows": len(t), "columns": list(t.columns)}
    for c in t.columns:
        if volatile(c):
            continue
        col = t[c]
        if col.dtype.kind in "fiub":
            out[c] = [float(col.astype(float).sum()), int(col.isna().sum())]
        else:
            out[c] = hashlib.sha256("\n".join(map(str, col)).encode()).hexdigest()[:16]
    return out


def _knows_allow_short(root: Path) -> bool:
    """Whether the checkout at `root` has `calibrate --allow-short` (674eb5c, where the values
    were computed, has not: its calibrate ran any duration)."""
    return (root / "coupling" / "statistics" / "calibrate.py").exists()


def measure(name: str, root: Path) -> dict:
    """Run case `name` on the checkout at `root`; its JSON and table values, flattened."""
    env = _env()
    where = subprocess.run(_python("import coupling, dem, reduced; "
                                   "print(coupling.__file__, dem.__file__, reduced.__file__)"),
                           cwd=root, env=env, capture_output=True, text=True, check=True)
    for f in where.stdout.split():
        assert Path(f).resolve().is_relative_to(root.resolve()), (f, root)
    with tempfile.TemporaryDirectory() as d:
        tmp = Path(d)
        argv, tables = cases(tmp, root)[name]
        p = subprocess.run(argv, cwd=root, env=env, capture_output=True, text=True, timeout=900)
        assert p.returncode == 0, p.stderr[-3000:]
        values = flatten(json.loads(p.stdout)) if p.stdout.strip() else {}
        for t in tables:
            if t.exists():
                values.update({f"{t.name}:{k}": v for k, v in table_values(t).items()})
            else:
                values[f"{t.name}:missing"] = True
    return values


# ------------------------------------------------------------------------------------ tests
def _stored() -> dict:
    return json.loads(VALUES.read_text())["values"] if VALUES.exists() else {}


def pytest_generate_tests(metafunc):
    if "case" in metafunc.fixturenames:
        metafunc.parametrize("case", sorted(_stored()))


def test_command_output_is_the_stored_one(case):
    expected = _stored()[case]
    got = json.loads(json.dumps(measure(case, ROOT)))  # the JSON round trip of the stored side
    missing = sorted(set(expected) - set(got))
    extra = sorted(set(got) - set(expected))
    changed = {k: (expected[k], got[k]) for k in expected if k in got and got[k] != expected[k]}
    assert not missing and not changed, {"missing": missing, "changed": changed}
    # new outputs are allowed (a key added to a JSON object) but listed, so a renamed key shows
    assert all(k not in expected for k in extra)


def main() -> None:
    ap = argparse.ArgumentParser(description="compute the regression values of every case")
    ap.add_argument("--root", type=Path, default=ROOT, help="checkout to run")
    ap.add_argument("--write", type=Path, help="JSON file to write (default: print)")
    ap.add_argument("--only", nargs="*", help="cases to compute (default: all)")
    a = ap.parse_args()
    commit = subprocess.run(["git", "rev-parse", "HEAD"], cwd=a.root, capture_output=True,
                            text=True).stdout.strip()
    names = a.only or sorted(cases(Path("/")))
    values = json.loads(a.write.read_text())["values"] if a.write and a.write.exists() else {}
    for n in names:  # written after each case: a failing case keeps the others
        values[n] = measure(n, a.root)
        text = json.dumps({"commit": commit, "numba_num_threads": 1, "values": values},
                          indent=1, sort_keys=True) + "\n"
        if a.write:
            a.write.write_text(text)
    if not a.write:
        print(text)


if __name__ == "__main__":
    main()
