"""The whole accuracy study: the pilot, the reduced knobs, then the DEM knobs."""
from __future__ import annotations

from coupling import interrupts
from coupling.scene.settings import Scene
from coupling.studies.accuracy.dem_knobs import DEM_KNOBS, dem_knobs
from coupling.studies.accuracy.ledger import Study
from coupling.studies.accuracy.reduced_knobs import reduced_knobs, reduced_run


def study(scene: Scene, budget_s: float, log=print, dem: bool = True) -> dict:
    """The whole study (module docstring): the pilot, the reduced knobs, then the DEM knobs.

    SIGINT or SIGTERM stop it after the current run: the result holds the rows finished so
    far and ``interrupted: true``."""
    st = Study(budget_s, log)
    try:
        _study(scene, st, log, dem)
    except KeyboardInterrupt:
        st.extra["interrupted"] = True
    return st.result()


def _study(scene: Scene, st: Study, log, dem: bool) -> None:
    log("accuracy: pilot (the scene's default estimate)")
    with st.notes_once():
        pilot = reduced_run(scene)
    interrupts.check()
    st.extra["pilot"] = {"wall_time_s": pilot.wall_time_s, "drying_end_s": pilot.drying_end_s}
    if pilot.drying_end_s is None:
        st.omit("all", "all", "the scene's estimate does not dry within process.duration")
        return
    left = reduced_knobs(scene, st, pilot, 5 + (DEM_KNOBS if dem else 0))
    if dem:
        dem_knobs(scene, st, pilot, left)
