"""A scene -> the LIGGGHTS 3.8 input deck of its calibration run (`lyodrum calibrate --engine
liggghts`).

The deck is the anchor's (`in.common`, `in.fill`, `in.stats` of the LIGGGHTS reference case) made
from the scene's resolved mechanics, the very `MechParams` lyodrum's own calibration runs with:
the softened bead modulus against the real wall modulus, Poisson ratios, restitution, sliding
and rolling friction (`pair_style gran model hertz tangential history rolling_friction cdt`,
the same models on the walls), the bead mass as density, gravity and the time step. The drum is
a rotating triangle mesh (the anchor found that a primitive cylinder with `shear` does not drive
the bed) with rotating end-cap meshes; `MESH_SEGMENTS` facets around keep the faceting within
+-16 um (96 facets at 60 mm) of the analytic drum lyodrum's path geometry assumes. Fill: `insert/pack` of
every bead into the resting drum, `SETTLE_S` of settling, then the clock is reset to 0 and the
drum turns for the run's duration with a dump every sampling interval; the warm-up is detected
from the frames afterwards, as for lyodrum's own run.

The scene's digest is written into the deck as a comment, an `index` variable and a printed
line (hence into LIGGGHTS' log), and into the manifest `MANIFEST` beside it: `--from DIR` refuses
dumps made for another scene.
"""
from __future__ import annotations

import json
import math
from pathlib import Path

from coupling.engines.liggghts_frame import AXIS, GRAVITY

DECK = "in.lyodrum"
MANIFEST = "lyodrum-engine.json"
LOG = "log.liggghts"
ATOMS_DUMP = "post/atoms.dump"
WALL_DUMP = "post/wall.dump"
PAIR_DUMP = "post/pair.dump"
#: facets around the cylinder, the anchor's 96: the sagitta R_drum (1 - cos(pi/n)) is 32 um at
#: R_drum = 60 mm (+-16 um about R_drum, `vertex_radius`); 360 facets (2.3 um) cost 2.3x the
#: wall time here, most of LIGGGHTS' step being the mesh
MESH_SEGMENTS = 96
SETTLE_S = 0.5  # [s] the anchor's settling of the poured bed at rest
#: atom dump columns (the reader maps them by name)
ATOM_COLUMNS = ("id", "type", "radius", "mass", "x", "y", "z", "vx", "vy", "vz")
#: local dump columns: `compute wall/gran/local id force_normal delta` (mesh, triangle, atom,
#: F_n xyz, overlap) and `compute pair/gran/local id force_normal delta` (atom 1, atom 2,
#: periodic flag, F_n xyz, overlap)
WALL_COLUMNS = ("mesh", "tri", "atom", "fx", "fy", "fz", "delta")
PAIR_COLUMNS = ("id1", "id2", "periodic", "fx", "fy", "fz", "delta")


def next_prime(n: int) -> int:
    """The smallest prime >= n (LIGGGHTS' random seeds must be primes > 10000)."""
    n = max(int(n), 2)
    while any(n % k == 0 for k in range(2, int(math.isqrt(n)) + 1)):
        n += 1
    return n


def deck_seeds(seed: int) -> tuple[int, int, int]:
    """Three distinct prime seeds from the scene's seed (template, distribution, insertion)."""
    base = 10007 + 7919 * (int(seed) % 100000)
    a = next_prime(base)
    b = next_prime(a + 1)
    return a, b, next_prime(b + 1)


def vertex_radius(R_drum: float, segments: int) -> float:
    """Radius of the mesh's vertices: the facets' mean distance from the axis (between the
    apothem and the vertex) is R_drum, so the faceting errs by +-half a sagitta."""
    return 2.0 * R_drum / (1.0 + math.cos(math.pi / segments))


def _facet(a, b, c) -> str:
    u = [b[i] - a[i] for i in range(3)]
    v = [c[i] - a[i] for i in range(3)]
    n = [u[1] * v[2] - u[2] * v[1], u[2] * v[0] - u[0] * v[2], u[0] * v[1] - u[1] * v[0]]
    s = math.sqrt(sum(x * x for x in n)) or 1.0
    pts = "".join("  vertex %.12g %.12g %.12g\n" % tuple(p) for p in (a, b, c))
    return ("facet normal %g %g %g\n outer loop\n" % tuple(x / s for x in n)
            + pts + " endloop\nendfacet\n")


def mesh_texts(R_drum: float, L: float, segments: int = MESH_SEGMENTS,
               axial: int | None = None) -> tuple[str, str]:
    """ASCII STL of the cylinder and of the two end caps in the deck's frame (axis y, 0..L)."""
    axial = max(1, round(L / 0.01)) if axial is None else axial
    Rv = vertex_radius(R_drum, segments)
    ring = [(Rv * math.cos(2 * math.pi * k / segments), Rv * math.sin(2 * math.pi * k / segments))
            for k in range(segments)]
    cyl, caps = ["solid cylinder\n"], ["solid caps\n"]
    for k in range(segments):
        (x0, z0), (x1, z1) = ring[k], ring[(k + 1) % segments]
        for j in range(axial):
            y0, y1 = L * j / axial, L * (j + 1) / axial
            a, b, c, d = (x0, y0, z0), (x1, y0, z1), (x1, y1, z1), (x0, y1, z0)
            cyl += [_facet(a, b, c), _facet(a, c, d)]
        for y in (0.0, L):
            caps.append(_facet((0.0, y, 0.0), (x0, y, z0), (x1, y, z1)))
    return "".join(cyl) + "endsolid cylinder\n", "".join(caps) + "endsolid caps\n"


def deck_text(scene, params, effects, duration: float, sample_steps: int,
              settle_s: float = SETTLE_S) -> str:
    """The input deck (LIGGGHTS script) of a scene's calibration run."""
    R, Rd, L = params.bead_radius, params.drum_radius, params.drum_length
    dt = params.dt
    e, mu = params.restitution, params.friction
    mu_r = params.rolling_friction if effects.rolling_friction else 0.0
    roll = " rolling_friction cdt" if effects.rolling_friction else ""
    s1, s2, s3 = deck_seeds(scene.beads.seed)
    pad = Rd * 0.05 + 2.0 * R
    rot = ""
    if params.drum_speed != 0.0:
        period = 2.0 * math.pi / abs(params.drum_speed)
        sign = 1.0 if params.drum_speed > 0 else -1.0
        ax = " ".join(f"{sign * a + 0.0:g}" for a in AXIS)  # +0.0: no "-0"
        rot = (f"fix rot1 all move/mesh mesh cyl  rotate origin 0. 0. 0. axis {ax} period {period!r}\n"
               f"fix rot2 all move/mesh mesh caps rotate origin 0. 0. 0. axis {ax} period {period!r}\n")
    grav = (f"fix gravi all gravity {params.gravity!r} vector {' '.join(f'{g:g}' for g in GRAVITY)}\n"
            if effects.gravity else "")
    pairs3 = lambda v: " ".join([repr(float(v))] * 9)  # noqa: E731  every type pair alike
    n_settle = max(1, int(round(settle_s / dt)))
    n_run = int(round(duration / dt))
    return f"""\
# lyodrum calibrate --engine liggghts: input deck of {scene.path}
# lyodrum scene digest {scene.digest}
# Frame: drum axis +y (y = 0..L), gravity -z (lyodrum: x = -x, y = z, z = y - L/2).
# Written by lyodrum from the scene's resolved mechanics; edit the scene, not this file.
variable  scene_digest index {scene.digest}
print "LYODRUM_SCENE_DIGEST ${{scene_digest}}"

atom_style    granular
atom_modify   map array
boundary      f f f
newton        off
communicate   single vel yes
units         si
# under MPI never cut the vertical: the bed lies in the drum's lower half, a cut there would
# leave the upper ranks idle (LIGGGHTS picks the other two counts)
processors    * * 1
region        reg block {-Rd - pad!r} {Rd + pad!r} {-pad!r} {L + pad!r} {-Rd - pad!r} {Rd + pad!r} units box
create_box    3 reg
neighbor      {params.skin!r} bin
neigh_modify  delay 0
hard_particles yes

# type 1 bead (softened modulus E x stiffness_scaling), 2 cylinder, 3 end caps (real wall)
fix m1 all property/global youngsModulus peratomtype {params.youngs_modulus_used!r} {params.wall_youngs_modulus!r} {params.wall_youngs_modulus!r}
fix m2 all property/global poissonsRatio peratomtype {params.poisson_ratio!r} {params.wall_poisson_ratio!r} {params.wall_poisson_ratio!r}
fix m3 all property/global coefficientRestitution peratomtypepair 3 {pairs3(e)}
fix m4 all property/global coefficientFriction peratomtypepair 3 {pairs3(mu)}
fix m5 all property/global coefficientRollingFriction peratomtypepair 3 {pairs3(mu_r)}
pair_style gran model hertz tangential history{roll}
pair_coeff * *
timestep {dt!r}
{grav}fix cyl  all mesh/surface file meshes/cylinder.stl type 2
fix caps all mesh/surface file meshes/caps.stl type 3
fix wall all wall/gran model hertz tangential history{roll} mesh n_meshes 2 meshes cyl caps
fix integr all nve/sphere

# fill the resting drum, settle
region  insreg cylinder y 0. 0. {Rd - 3.2 * R!r} {1.6 * R!r} {L - 1.6 * R!r} units box
fix pts1 all particletemplate/sphere {s1} atom_type 1 density constant {params.bead_density!r} radius constant {R!r}
fix pdd1 all particledistribution/discrete {s2} 1 pts1 1.0
fix ins all insert/pack seed {s3} distributiontemplate pdd1 vel constant 0. 0. 0. &
    insert_every once overlapcheck yes all_in yes particles_in_region {scene.beads.count} region insreg
compute cw all wall/gran/local id force_normal delta
compute cp all pair/gran/local id force_normal delta
thermo_style custom step time atoms ke cpu
thermo       {max(1, n_run // 20)}
thermo_modify norm no
run {n_settle}
unfix ins
variable  nbeads equal count(all)
print "LYODRUM_BEADS ${{nbeads}}"
# too few beads found room: stop here rather than run the whole duration for nothing
if "${{nbeads}} < {scene.beads.count}" then "jump SELF lyodrum_end"

# the calibration run: t = 0 when the drum starts, a frame every {sample_steps} steps
reset_timestep 0
{rot}dump da all custom {sample_steps} {ATOMS_DUMP} {' '.join(ATOM_COLUMNS)}
dump_modify da sort id
dump dw all local {sample_steps} {WALL_DUMP} c_cw[1] c_cw[2] c_cw[3] c_cw[4] c_cw[5] c_cw[6] c_cw[7]
dump dp all local {sample_steps} {PAIR_DUMP} c_cp[1] c_cp[2] c_cp[3] c_cp[4] c_cp[5] c_cp[6] c_cp[7]
run {n_run}
print "LYODRUM_DONE"
label lyodrum_end
"""


def manifest(scene, params, duration: float, sample_steps: int, command: list[str],
             settle_s: float = SETTLE_S) -> dict:
    """What `--from DIR` needs to read the run back and check it is of this scene."""
    dt = params.dt
    n_run = int(round(duration / dt))
    return {
        "engine": "liggghts", "scene": str(scene.path), "scene_digest": scene.digest,
        "overrides": list(scene.overrides), "duration_s": duration, "time_step_s": dt,
        "steps": n_run, "sample_steps": sample_steps, "sample_s": sample_steps * dt,
        "frames": n_run // sample_steps + 1, "beads": scene.beads.count, "settle_s": settle_s,
        "seed": scene.beads.seed, "mesh_segments": MESH_SEGMENTS,
        "youngs_modulus_used_Pa": params.youngs_modulus_used,
        "dumps": {"atoms": ATOMS_DUMP, "wall": WALL_DUMP, "pair": PAIR_DUMP, "log": LOG},
        "command": command,
        "frame": "deck: axis +y (0..L), gravity -z; lyodrum: x = -x, y = z, z = y - L/2",
    }


def write_deck(directory, scene, params, effects, duration: float, sample_steps: int,
               command: list[str]) -> dict:
    """Write the deck, its meshes and the manifest into `directory`; returns the manifest."""
    d = Path(directory)
    (d / "meshes").mkdir(parents=True, exist_ok=True)
    (d / "post").mkdir(exist_ok=True)
    cyl, caps = mesh_texts(params.drum_radius, params.drum_length)
    (d / "meshes" / "cylinder.stl").write_text(cyl)
    (d / "meshes" / "caps.stl").write_text(caps)
    (d / DECK).write_text(deck_text(scene, params, effects, duration, sample_steps))
    m = manifest(scene, params, duration, sample_steps, command)
    (d / MANIFEST).write_text(json.dumps(m, indent=1) + "\n")
    return m
