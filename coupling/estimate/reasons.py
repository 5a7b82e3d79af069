"""Why a scene cannot dry at all, whatever the model (docs/model.md §1 "Residual and limits")."""
from __future__ import annotations

from coupling.scene.settings import Scene


def why_no_drying(scene: Scene) -> str | None:
    """The reason nothing can dry in this scene, or None when drying is possible."""
    T_sub = scene.process.sublimation_temperature
    if scene.drum.wall_temperature <= T_sub:
        return (f"the wall ({scene.drum.wall_temperature - 273.15:.2f} degC) is not above the "
                f"sublimation temperature ({T_sub - 273.15:.2f} degC): nothing sublimates")
    if not scene.effects.drying:
        return "effects.drying is off: water contents stay"
    if not scene.effects.wall_conduction and not (scene.effects.gas_conduction
                                                  or scene.effects.radiation):
        return "effects.wall_conduction is off: no heat reaches the bed"
    return None
