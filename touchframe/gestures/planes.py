"""Which cutting planes can be chosen from the current view, and in which screen direction.

Each plane moves along its world axis; on screen that axis is a line through the second
finger.  An axis almost parallel to the view direction has a short, unstable line and is
disabled (its line is not drawn).  Two lines almost the same direction cannot be told apart by
a finger: of the two, the axis more parallel to the view (the shorter line) is disabled.  Of
three axes at most two can be disabled, so a plane is always available.
"""

from __future__ import annotations

import math

from touchframe.camera import Projection
from touchframe.gestures.overlay import PlaneLine
from touchframe.scene import AXES, AXIS_VECTORS
from touchframe.settings import Settings


def plane_lines(proj: Projection, settings: Settings) -> tuple[PlaneLine, ...]:
    lines = [proj.axis_on_screen(AXIS_VECTORS[a]) for a in AXES]
    lengths = [math.hypot(du, dv) for du, dv in lines]
    min_len = math.sin(math.radians(settings.plane_axis_min_deg))
    # length > 0 even when plane_axis_min_deg is 0: a line of length 0 has no direction
    enabled = [length >= min_len and length > 1e-12 for length in lengths]
    sep = math.cos(math.radians(settings.plane_separation_deg))
    for i in range(3):
        for j in range(i + 1, 3):
            if not (enabled[i] and enabled[j]):
                continue
            (ui, vi), (uj, vj) = lines[i], lines[j]
            cos_ij = abs(ui * uj + vi * vj) / (lengths[i] * lengths[j])  # lines: sign-free
            if cos_ij > sep:
                enabled[i if lengths[i] < lengths[j] else j] = False
    return tuple(PlaneLine(a, du, dv, on)
                 for a, (du, dv), on in zip(AXES, lines, enabled, strict=True))


def choose_plane(lines: tuple[PlaneLine, ...], du: float, dv: float) -> PlaneLine | None:
    """The enabled line best aligned (either way) with the finger's travel (du, dv)."""
    best, best_cos = None, -1.0
    travel = math.hypot(du, dv)
    if travel <= 0.0:
        return None
    for line in lines:
        if not line.enabled:
            continue
        c = abs(du * line.du + dv * line.dv) / (travel * math.hypot(line.du, line.dv))
        if c > best_cos:
            best, best_cos = line, c
    return best
