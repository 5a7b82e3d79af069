"""`lyodrum calibrate --engine liggghts` end to end: --write-only writes the deck and prints the
command, --from reads a finished run back into a statistics file; every bad input (engine not
installed, failed run, truncated dumps, a run of another scene) exits 2 with one line naming
the file, and writes no statistics. One small real LIGGGHTS run when it is installed."""
import json
import shutil

import numpy as np
import pytest

from cli.main import main
from coupling.engines import liggghts_input as li
from coupling.scene.load import load
from coupling.statistics.file import read_statistics
from tests.common import PAPER

TINY = ["--set", "beads.count=3"]


def calibrate(capsys, *args):
    rc = main(["calibrate", str(PAPER), "--engine", "liggghts", *args])
    out, err = capsys.readouterr()
    return rc, out, err


@pytest.fixture
def finished(tmp_path, capsys):
    """A --write-only directory of a 3-bead scene with dumps and a log as a finished run
    leaves them (beads at rest on the drum's bottom, one pair touching)."""
    d = tmp_path / "run"
    rc, out, err = calibrate(capsys, *TINY, "--write-only", str(d), "--duration", "0.2 s",
                             "--allow-short")
    assert rc == 0, err
    m = json.loads((d / li.MANIFEST).read_text())
    scene = load(PAPER, ["beads.count=3"])
    R, Rd, M = 0.0025, 0.06, 84.455e-6
    pos = [(-0.0025, 0.02, -(Rd - R)), (0.0025, 0.02, -(Rd - R) + 1e-4), (0.02, 0.01, -0.0572)]
    head = "ITEM: BOX BOUNDS ff ff ff\n-1 1\n-1 1\n-1 1\n"
    atoms, wall, pair = [], [], []
    for k in range(m["frames"]):
        step = k * m["sample_steps"]
        rows = "".join(f"{i + 1} 1 {R} {M} {x} {y} {z} 0 0 0\n" for i, (x, y, z) in enumerate(pos))
        atoms.append(f"ITEM: TIMESTEP\n{step}\nITEM: NUMBER OF ATOMS\n3\n{head}"
                     f"ITEM: ATOMS {' '.join(li.ATOM_COLUMNS)}\n{rows}")
        wall.append(f"ITEM: TIMESTEP\n{step}\nITEM: NUMBER OF ENTRIES\n1\n{head}ITEM: ENTRIES "
                    "a b c d e f g\n0 3 1 0 0 1e-3 1e-6\n")
        pair.append(f"ITEM: TIMESTEP\n{step}\nITEM: NUMBER OF ENTRIES\n1\n{head}ITEM: ENTRIES "
                    "a b c d e f g\n1 2 0 0 0 1e-3 2e-6\n")
    for key, text in (("atoms", atoms), ("wall", wall), ("pair", pair)):
        (d / m["dumps"][key]).write_text("".join(text))
    (d / li.LOG).write_text(f"LYODRUM_SCENE_DIGEST {scene.digest}\nLYODRUM_BEADS 3\n"
                            "Loop time of 1.5 on 1 procs for 9980 steps with 3 atoms\n"
                            "LYODRUM_DONE\n")
    return d, out


def test_write_only_prints_the_command_and_from_reads_the_run(finished, tmp_path, capsys):
    d, out = finished
    assert out.strip() == f"cd {d} && liggghts -echo none -in in.lyodrum -log log.liggghts"
    assert {p.name for p in d.iterdir()} >= {li.DECK, li.MANIFEST, "meshes", "post"}
    f = tmp_path / "x.stats.json"
    rc, _, err = calibrate(capsys, *TINY, "--from", str(d), "--out", str(f))
    assert rc == 0, err
    s = read_statistics(f)
    assert s.provenance["dem"]["engine"] == "liggghts"
    assert s.provenance["scene_digest"] == load(PAPER, ["beads.count=3"]).digest
    assert s.wall.contact_fraction == pytest.approx(1 / 3)
    assert s.pairs.coordination_number == pytest.approx(2 / 3)
    assert np.isfinite(s.pairs.mean_a_m) and s.sampling_interval_s == pytest.approx(
        json.loads((d / li.MANIFEST).read_text())["sample_s"])


def test_mpi_command(tmp_path, capsys):
    rc, out, _ = calibrate(capsys, *TINY, "--write-only", str(tmp_path / "d"), "--mpi", "2",
                           "--mpirun", "mpirun --oversubscribe", "--duration", "0.2 s",
                           "--allow-short")
    assert rc == 0
    assert out.strip().endswith("&& mpirun --oversubscribe -np 2 liggghts -echo none -in "
                                "in.lyodrum -log log.liggghts")


def bad(capsys, *args):
    """The one error line (after at most the "running LIGGGHTS" progress line)."""
    rc, out, err = calibrate(capsys, *args)
    lines = err.strip().splitlines()
    assert rc == 2 and not out, err
    assert len(lines) == 1 or len(lines) == 2 and lines[0].startswith(
        "lyodrum calibrate: running LIGGGHTS"), err
    return lines[-1]


def test_a_run_of_another_scene_is_refused(finished, tmp_path, capsys):
    d, _ = finished
    f = tmp_path / "x.stats.json"
    err = bad(capsys, *TINY, "--set", "beads.seed=2", "--from", str(d), "--out", str(f))
    assert f"{d / li.MANIFEST}: scene_digest: the run is of another scene" in err
    deck = d / li.DECK
    scene = load(PAPER, ["beads.count=3"])
    deck.write_text(deck.read_text().replace(f"index {scene.digest}", "index 0123abcd"))
    assert f"{deck}: scene_digest: the deck is of another scene" in bad(
        capsys, *TINY, "--from", str(d), "--out", str(f))
    assert not f.exists()


def test_truncated_or_missing_dumps_and_unfinished_logs_are_refused(finished, tmp_path, capsys):
    d, _ = finished
    f = tmp_path / "x.stats.json"
    atoms = d / "post" / "atoms.dump"
    text = atoms.read_text()
    atoms.write_text(text[:-20])
    assert f"{atoms}: frame 9 (step 8982): truncated" in bad(
        capsys, *TINY, "--from", str(d), "--out", str(f))
    atoms.write_text(text[: text.index("ITEM: TIMESTEP\n8982")])
    err = bad(capsys, *TINY, "--from", str(d), "--out", str(f))
    assert "ends after 9 frames" in err
    atoms.unlink()
    assert f"{atoms}: missing" in bad(capsys, *TINY, "--from", str(d), "--out", str(f))
    log = d / li.LOG
    log.write_text(log.read_text().replace("LYODRUM_DONE\n", "ERROR: Lost atoms: original 3 current 2\n"))
    assert f"{log}: the run did not reach its end: ERROR: Lost atoms" in bad(
        capsys, *TINY, "--from", str(d), "--out", str(f))
    assert not f.exists()


def test_engine_not_installed_or_failing(tmp_path, capsys, monkeypatch):
    f = tmp_path / "x.stats.json"
    monkeypatch.setenv("PATH", str(tmp_path / "empty"))
    assert "--engine: liggghts is not installed" in bad(
        capsys, *TINY, "--out", str(f), "--duration", "0.2 s", "--allow-short")
    fake = tmp_path / "bin"
    fake.mkdir()
    (fake / "liggghts").write_text("#!/bin/sh\necho 'ERROR: Cannot open file meshes/x.stl' "
                                   "> log.liggghts\nexit 1\n")
    (fake / "liggghts").chmod(0o755)
    monkeypatch.setenv("PATH", f"{fake}:/usr/bin:/bin")
    err = bad(capsys, *TINY, "--out", str(f), "--duration", "0.2 s", "--allow-short")
    assert "log.liggghts: LIGGGHTS exited with status 1: ERROR: Cannot open file" in err
    assert not f.exists()
    # a launcher that fails before LIGGGHTS starts (OpenMPI's refusal of root): its reason
    (fake / "mpirun").write_text("#!/bin/sh\necho ------\necho 'mpirun has detected an "
                                 "attempt to run as root.'\nexit 1\n")
    (fake / "mpirun").chmod(0o755)
    err = bad(capsys, *TINY, "--out", str(f), "--duration", "0.2 s", "--allow-short",
              "--mpi", "2")
    assert "stdout.txt: mpirun exited with status 1 before LIGGGHTS wrote a log: OpenMPI " \
           "refuses to run as root: add --allow-run-as-root" in err and "\n" not in err.strip()
    assert not f.exists()


def test_engine_options_need_the_engine(capsys, tmp_path):
    rc = main(["calibrate", str(PAPER), "--mpi", "2", "--out", str(tmp_path / "f.json")])
    assert rc == 2 and "--mpi: needs --engine liggghts" in capsys.readouterr().err
    assert "--out: required" in bad(capsys, "--duration", "0.2 s", "--allow-short")


@pytest.mark.skipif(shutil.which("liggghts") is None, reason="LIGGGHTS not installed")
def test_a_small_real_run_on_two_mpi_ranks(tmp_path, capsys, monkeypatch):
    if shutil.which("mpirun") is None:
        pytest.skip("OpenMPI (mpirun) not installed")
    # CI runs as root, which OpenMPI refuses unless told
    monkeypatch.setenv("OMPI_ALLOW_RUN_AS_ROOT", "1")
    monkeypatch.setenv("OMPI_ALLOW_RUN_AS_ROOT_CONFIRM", "1")
    f = tmp_path / "small.stats.json"
    rc, _, err = calibrate(capsys, "--set", "beads.count=30", "--out", str(f), "--duration",
                           "0.4 s", "--allow-short", "--mpi", "2", "--mpirun",
                           "mpirun --oversubscribe")
    assert rc == 0, err
    s = read_statistics(f)
    assert s.provenance["dem"]["engine"] == "liggghts"
    assert s.provenance["dem"]["mpi_ranks"] == 2  # from LIGGGHTS' own log
    assert s.provenance["dem"]["particle_steps_per_s"] > 0
    assert 0.0 < s.wall.contact_fraction <= 1.0 and s.pairs.coordination_number > 0
    # 30 beads at rest on the drum's bottom after 0.5 s of settling: ~every bead on the wall
    assert s.wall.contact_fraction > 0.8
    assert not [p for p in tmp_path.iterdir() if p.name != f.name]  # the run's folder removed


def test_frames_beyond_this_machines_memory_are_refused_before_the_run(tmp_path, capsys):
    d = tmp_path / "big"
    err = bad(capsys, "--set", "beads.count=100000", "--set", "drum.diameter=1.2 m", "--set",
              "drum.length=0.4 m", "--write-only", str(d), "--duration", "1e5 s")
    assert err.startswith("--duration: ") and "GiB to reduce" in err
    assert not d.exists()


@pytest.mark.skipif(shutil.which("liggghts") is None, reason="LIGGGHTS not installed")
def test_a_pour_that_finds_no_room_for_every_bead_stops_after_settling(tmp_path, capsys):
    f = tmp_path / "full.stats.json"
    err = bad(capsys, "--set", "beads.count=60", "--set", "drum.diameter=30 mm", "--set",
              "drum.length=15 mm", "--out", str(f), "--duration", "5 s", "--allow-short")
    assert "log.liggghts: beads.count: LIGGGHTS inserted" in err and "of the scene's 60 beads" in err
    assert not f.exists()
