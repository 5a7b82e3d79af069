"""`lyodrum dem --vtk DIR` (issue 18 item 7): the trajectory as VTK XML PolyData frames and a
.pvd time index, read back with VTK's own reader (the `vtk` package of the test extra) and
compared with trajectory.parquet of the same run, value for value."""
import subprocess
import sys
import xml.etree.ElementTree as ET
from pathlib import Path

import numpy as np
import pandas as pd
import pytest

vtk_io = pytest.importorskip("vtkmodules.vtkIOXML")
from vtkmodules.util.numpy_support import vtk_to_numpy  # noqa: E402

SCENE = Path(__file__).resolve().parents[3] / "scenes" / "paper_drum.toml"
SMALL = ["--set", "beads.count=40", "--set", "drum.diameter=50 mm", "--set", "drum.length=15 mm",
         "--set", "drum.speed=30 rpm"]
MECH = ["--set", "effects.wall_conduction=false", "--set", "effects.bead_conduction=false",
        "--set", "effects.drying=false"]


def read_vtp(path):
    reader = vtk_io.vtkXMLPolyDataReader()
    reader.SetFileName(str(path))
    reader.Update()
    assert reader.GetErrorCode() == 0, path
    return reader.GetOutput()


def point_array(poly, name):
    arr = poly.GetPointData().GetArray(name)
    assert arr is not None, name
    return vtk_to_numpy(arr)


def pvd_entries(path):
    root = ET.parse(path).getroot()
    assert root.tag == "VTKFile" and root.get("type") == "Collection"
    (collection,) = list(root)
    assert collection.tag == "Collection"
    return [(float(d.get("timestep")), d.get("file")) for d in collection]


def run(*args):
    p = subprocess.run([sys.executable, "-m", "cli", *map(str, args)], capture_output=True,
                       text=True, timeout=600)
    return p.returncode, p.stdout, p.stderr


@pytest.fixture(scope="module")
def mech_run(tmp_path_factory):
    d = tmp_path_factory.mktemp("vtk")
    rc, out, err = run("dem", SCENE, *SMALL, *MECH, "--duration", "0.5 s", "--out", d / "out",
                       "--trajectory-every", "0.1 s", "--vtk", d / "vtk")
    assert rc == 0, err
    return d


def test_every_frame_reads_back_equal_to_the_parquet_trajectory(mech_run):
    traj = pd.read_parquet(mech_run / "out" / "trajectory.parquet")
    entries = pvd_entries(mech_run / "vtk" / "trajectory.pvd")
    times = np.unique(traj["time_s"])
    assert [t for t, _ in entries] == pytest.approx(list(times), rel=1e-15)
    assert len(entries) == len(times) >= 5
    for t, name in entries:
        poly = read_vtp(mech_run / "vtk" / name)
        frame = traj[traj["time_s"] == t].sort_values("bead")
        assert poly.GetNumberOfPoints() == 40 and poly.GetNumberOfVerts() == 40
        np.testing.assert_array_equal(vtk_to_numpy(poly.GetPoints().GetData()),
                                      frame[["x_m", "y_m", "z_m"]].to_numpy())
        v = point_array(poly, "velocity_m_per_s")
        np.testing.assert_array_equal(v, frame[["vx_m_per_s", "vy_m_per_s", "vz_m_per_s"]].to_numpy())
        np.testing.assert_allclose(point_array(poly, "speed_m_per_s"), np.linalg.norm(v, axis=1),
                                   rtol=1e-15)
        np.testing.assert_array_equal(point_array(poly, "bead"), np.arange(40))
        np.testing.assert_array_equal(point_array(poly, "radius_m"), np.full(40, 2.5e-3))
        # a mechanics-only run has no temperatures: no array rather than NaN
        assert poly.GetPointData().GetArray("T_C") is None
    # every bead inside the drum of 25 mm radius and 15 mm length
    last = read_vtp(mech_run / "vtk" / entries[-1][1])
    x = vtk_to_numpy(last.GetPoints().GetData())
    assert (np.hypot(x[:, 0], x[:, 1]) <= 25e-3 - 2.5e-3 + 1e-4).all()
    assert (np.abs(x[:, 2]) <= 7.5e-3).all()


def test_the_drum_outline(mech_run):
    poly = read_vtp(mech_run / "vtk" / "drum.vtp")
    assert poly.GetNumberOfLines() == 2 + 6
    x = vtk_to_numpy(poly.GetPoints().GetData())
    np.testing.assert_allclose(np.hypot(x[:, 0], x[:, 1]), 25e-3, rtol=1e-12)
    assert set(np.round(x[:, 2], 12)) == {-7.5e-3, 7.5e-3}


def test_thermal_frames_carry_temperature_and_water_content(tmp_path):
    """A thermal run (the paper's effects, S = 1e4 so that something happens in 0.3 s): T_C and
    X are arrays of every frame, equal to the parquet's."""
    rc, out, err = run("dem", SCENE, *SMALL, "--set", "dem.thermal_time_scaling=10000",
                       "--duration", "3000 s", "--out", tmp_path / "out",
                       "--trajectory-every", "1000 s", "--vtk", tmp_path / "vtk")
    assert rc == 0, err
    traj = pd.read_parquet(tmp_path / "out" / "trajectory.parquet")
    entries = pvd_entries(tmp_path / "vtk" / "trajectory.pvd")
    assert len(entries) == len(np.unique(traj["time_s"]))
    t, name = entries[-1]
    frame = traj[traj["time_s"] == t].sort_values("bead")
    poly = read_vtp(tmp_path / "vtk" / name)
    np.testing.assert_array_equal(point_array(poly, "T_C"), frame["T_C"].to_numpy())
    np.testing.assert_array_equal(point_array(poly, "X"), frame["X"].to_numpy())
    assert np.isfinite(frame["T_C"]).all() and frame["T_C"].max() > -40.0  # it heated


def test_vtk_alone_writes_no_parquet_and_a_file_is_refused(tmp_path):
    rc, out, err = run("dem", SCENE, *SMALL, *MECH, "--duration", "0.2 s", "--out",
                       tmp_path / "out", "--vtk", tmp_path / "vtk")
    assert rc == 0, err
    assert not (tmp_path / "out" / "trajectory.parquet").exists()
    entries = pvd_entries(tmp_path / "vtk" / "trajectory.pvd")
    assert len(entries) >= 2 and all((tmp_path / "vtk" / f).is_file() for _, f in entries)
    (tmp_path / "afile").write_text("x")
    rc, out, err = run("dem", SCENE, *SMALL, *MECH, "--duration", "0.2 s", "--out",
                       tmp_path / "out2", "--vtk", tmp_path / "afile")
    assert rc == 2 and err.strip() == f"{tmp_path / 'afile'}: --vtk: is not a directory"
