"""The dump reader on small dumps written here: frames in order, atom columns by name, the
deck's frame mapped to lyodrum's, wall meshes to cylinder and caps, overlaps to lyodrum's
elastic Hertz force, pairs once each; truncated or inconsistent dumps refused with the file
named."""
import math

import numpy as np
import pytest

from coupling.engines.liggghts_dumps import dump_frames, engine_frames
from coupling.errors import InputError
from dem.params import MechParams

P = MechParams(bead_radius=0.0025, dry_mass=63.5e-6, youngs_modulus=25e9, stiffness_scaling=1e-3, drum_speed=0.6283185307179586)
L, R = P.drum_length, P.bead_radius
DT = 2e-5
HEAD = "ITEM: BOX BOUNDS ff ff ff\n-0.07 0.07\n-0.01 0.05\n-0.07 0.07\n"


def atom_frame(step, rows, columns="id type radius mass x y z vx vy vz"):
    body = "".join(" ".join(f"{v:.10g}" for v in r) + "\n" for r in rows)
    return (f"ITEM: TIMESTEP\n{step}\nITEM: NUMBER OF ATOMS\n{len(rows)}\n{HEAD}"
            f"ITEM: ATOMS {columns}\n{body}")


def local_frame(step, rows):
    body = "".join(" ".join(f"{v:.10g}" for v in r) + "\n" for r in rows)
    return (f"ITEM: TIMESTEP\n{step}\nITEM: NUMBER OF ENTRIES\n{len(rows)}\n{HEAD}"
            f"ITEM: ENTRIES c_c[1] c_c[2] c_c[3] c_c[4] c_c[5] c_c[6] c_c[7]\n{body}")


M = P.bead_mass
# engine frame: axis +y (0..L), gravity -z; bead 2 listed first, columns reordered below
BEADS = [(1, 1, R, M, 0.01, 0.02, -0.0575, 0.1, 0.2, 0.3),
         (2, 1, R, M, -0.02, 0.01, -0.05, 0.0, 0.0, -0.4),
         (3, 1, R, M, 0.0, 0.0025, -0.03, 0.0, 0.0, 0.0)]
WALL = [(0, 5, 1, 0, 0, 1e-3, 2e-6),   # bead 1 on the cylinder, two facets: the larger counts
        (0, 6, 1, 0, 0, 1e-3, 3e-6),
        (1, 9, 3, 0, 1e-3, 0, 1e-6),   # bead 3 on an end cap
        (0, 7, 2, 0, 0, 0, -1e-6)]     # listed but not touching
PAIRS = [(2, 1, 0, 0, 0, 0, 4e-6),     # listed twice (MPI ghosts), ids the wrong way round
         (1, 2, 0, 0, 0, 0, 4e-6),
         (1, 3, 0, 0, 0, 0, -2e-6)]    # neighbours, not touching


@pytest.fixture
def dumps(tmp_path):
    cols = "x y z id vx vy vz mass radius type"
    order = [4, 5, 6, 0, 7, 8, 9, 3, 2, 1]
    atoms = "".join(atom_frame(s, [[b[k] for k in order] for b in BEADS[::-1]], cols)
                    for s in (0, 1000))
    paths = tmp_path / "atoms.dump", tmp_path / "wall.dump", tmp_path / "pair.dump"
    paths[0].write_text(atoms)
    paths[1].write_text(local_frame(0, WALL) + local_frame(1000, []))
    paths[2].write_text(local_frame(0, PAIRS) + local_frame(1000, PAIRS[:1]))
    return paths


def test_frames_positions_velocities_in_lyodrums_frame(dumps):
    frames = list(engine_frames(*dumps, P, 3, DT))
    assert [f.step for f in frames] == [0, 1000]
    assert frames[1].time == pytest.approx(1000 * DT)
    b = frames[0].beads
    # x = -x_eng, y = z_eng, z = y_eng - L/2, sorted by id whatever the dump's order
    assert np.allclose(b.x, [[-0.01, -0.0575, 0.02 - L / 2], [0.02, -0.05, 0.01 - L / 2],
                             [0.0, -0.03, 0.0025 - L / 2]])
    assert np.allclose(b.v, [[-0.1, 0.3, 0.2], [0.0, -0.4, 0.0], [0.0, 0.0, 0.0]])
    assert np.allclose(b.radius, R) and np.allclose(b.mass, M)
    assert frames[0].drum_angle == 0.0 and frames[1].drum_angle == pytest.approx(P.drum_speed * 0.02)


def test_overlaps_become_the_elastic_forces_liggghts_applied(dumps):
    c = next(engine_frames(*dumps, P, 3, DT)).contacts
    hertz = lambda Y, Rs, d: 4 / 3 * Y * math.sqrt(Rs) * d ** 1.5  # noqa: E731
    assert np.allclose(c.wall_delta, [[3e-6, 0], [0, 0], [0, 1e-6]])
    # a flat facet: R* = R, not lyodrum's concave sqrt(R R') (that would be 1 % more force)
    assert c.wall_F_n[0, 0] == pytest.approx(hertz(P.Y_eff_bead_wall, R, 3e-6), rel=1e-12)
    R_cyl = math.sqrt(R / (1 / R - 1 / P.drum_radius))
    assert hertz(P.Y_eff_bead_wall, R_cyl, 3e-6) / c.wall_F_n[0, 0] > 1.01
    assert c.wall_F_n[2, 1] == pytest.approx(hertz(P.Y_eff_bead_wall, R, 1e-6))
    assert c.wall_F_n[1].tolist() == [0, 0] and c.wall_F_n[0, 1] == 0 and c.wall_F_n[2, 0] == 0
    assert c.pair_i.tolist() == [0] and c.pair_j.tolist() == [1]
    assert c.pair_F_n[0] == pytest.approx(hertz(P.Y_eff_bead_bead, R / 2, 4e-6))


def test_the_calibration_samplers_read_a_frame_like_a_simulation(dumps):
    from dem.observers import ContactSampler, FlowSampler, PathSampler

    obs = [ContactSampler(1000 * DT), FlowSampler(1000 * DT),
           PathSampler(1000 * DT, 5e-4, moduli=(1e9, 1e6, 1e9, 1e6))]
    for f in engine_frames(*dumps, P, 3, DT):
        for o in obs:
            o(f)
    s = obs[0].samples()
    assert s.n_frames == 2 and s.wall_F[0, 0] > 0 and s.cap_F[0, 2] > 0
    assert s.pair_frame.tolist() == [0, 1]
    assert obs[1].table()["wall_fraction"].tolist() == [pytest.approx(1 / 3), 0.0]


def test_a_truncated_dump_names_the_file_and_the_frame(dumps):
    text = dumps[0].read_text()
    dumps[0].write_text(text[: len(text) - 30])
    with pytest.raises(InputError, match=r"atoms.dump: frame 1 \(step 1000\): truncated"):
        list(engine_frames(*dumps, P, 3, DT))
    dumps[0].write_text(text[: text.index("ITEM: BOX", 200)])
    with pytest.raises(InputError, match="atoms.dump: frame 1: truncated or malformed frame header"):
        list(dump_frames(dumps[0]))


def test_dumps_that_disagree_are_refused(dumps, tmp_path):
    text = dumps[1].read_text()
    dumps[1].write_text(text[: text.index("ITEM: TIMESTEP\n1000")])
    with pytest.raises(InputError, match="wall.dump: ends after 1 frames"):
        list(engine_frames(*dumps, P, 3, DT))
    dumps[1].write_text(text.replace("TIMESTEP\n1000", "TIMESTEP\n999"))
    with pytest.raises(InputError, match="steps 1000, 999, 1000"):
        list(engine_frames(*dumps, P, 3, DT))
    with pytest.raises(InputError, match="2 atoms, the scene has 3 beads"):
        dumps[0].write_text(atom_frame(0, BEADS[:2]))
        dumps[1].write_text(local_frame(0, []))
        dumps[2].write_text(local_frame(0, []))
        list(engine_frames(*dumps, P, 3, DT))
    with pytest.raises(InputError, match="no_such.dump: cannot read"):
        list(dump_frames(tmp_path / "no_such.dump"))
