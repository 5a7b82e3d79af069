"""The bed's geometry from the scene: a bead's volume, the packing the filling degree assumes,
the segment a bed of filling degree f covers."""
from __future__ import annotations

import math

#: solid fraction of the rolling bed used for its filling degree (the LIGGGHTS anchor's)
PACKING = 0.6


def bead_volume(scene) -> float:
    """V_bead = pi d^3 / 6 [m^3]; of a size distribution the batch's mean volume (its mean dry
    mass at the dry density), so that N V_bead is the batch's volume."""
    b = scene.beads
    if b.size_distribution is not None:
        return b.dry_mass / b.dry_density
    return math.pi / 6.0 * b.diameter**3


def bed_half_angle(f: float) -> float:
    """Half central angle eps [rad] of a bed segment filling the fraction f of the cross-section."""
    lo, hi = 0.0, math.pi
    for _ in range(100):
        mid = 0.5 * (lo + hi)
        if (mid - math.sin(mid) * math.cos(mid)) / math.pi < f:
            lo = mid
        else:
            hi = mid
    return 0.5 * (lo + hi)
