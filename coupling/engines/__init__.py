"""External DEM engines for `lyodrum calibrate --engine` (issue 20): lyodrum writes the engine's
input from the scene, runs it (or prints the command to run on a cluster), and reads its dumps
back into the same `ContactStatistics` its own DEM calibration writes.

- `liggghts_input`: scene -> LIGGGHTS 3.8 input deck, meshes and manifest (with the scene digest);
- `liggghts_run`: runs the deck (optionally under MPI), failures as InputError (exit 2);
- `liggghts_dumps`: the dumps frame by frame as a `Simulation` look-alike, so the calibration's
  own observers sample them unchanged.
"""
