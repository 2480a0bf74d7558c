"""What a state's handler reads besides its record and the event, and what it returns.

A handler is ``handler(ctx, record, event) -> (next record, output, why)``.  ``Context`` is
one machine's (one person's): the settings bound to the surface, the touches the machine
follows, and the scene, selection mode and pipeline hold of the event being handled (read
only).  ``output``
is a new list of the commands the event emits, which the machine hands on as it is (with a
``Transition`` first when the state changed).  ``why`` is the touch and the reason behind a
new gesture, for that ``Transition``; None while a gesture goes on.
"""

from __future__ import annotations

import math
from collections.abc import Callable
from typing import Any, NamedTuple

from touchframe.camera import Projection, mm_per_unit_at_zoom_1
from touchframe.gestures.classify import Event, Spot, Touch
from touchframe.gestures.records import Record
from touchframe.gestures.states import Transition
from touchframe.scene import Scene
from touchframe.scene_commands import Command
from touchframe.settings import Settings, Thresholds
from touchframe.touch_surface import Surface


class Why(NamedTuple):
    touch: int
    reason: str


Output = list[Transition | Command]
"""What one event does, in order: the machine's return value."""

Step = tuple[Record, Output, Why | None]

Handler = Callable[["Context", Any, Event], Step]
"""A state's handler; its record parameter is that state's record type (``handlers.HANDLERS``
pairs them, and a test checks the pairs)."""


class Context:
    __slots__ = ("_mpu_1", "_mpu_radius", "_proj", "_proj_scene", "aspect", "ball_radius", "holding",
                 "min_spread", "scene", "selection_mode", "settings", "th", "touches")

    def __init__(self, settings: Settings, surface: Surface) -> None:
        self.settings = settings
        self.th: Thresholds = settings.resolve(surface)
        self.aspect = surface.aspect
        self.ball_radius = settings.trackball_radius * min(1.0, self.aspect)  # view units
        # Two jitter widths in view units (1 mm = 2 / height_mm on both axes): two fingers
        # closer than this give no reliable distance ratio or angle.
        self.min_spread = 4.0 * settings.jitter_mm / self.th.height_mm
        self.touches: dict[int, Touch] = {}
        # The event being handled: its scene (read only: the camera scale and hit tests) and
        # whether the pipeline holds back a contact that went down (``GestureMachine.handle``).
        self.scene: Scene
        self.holding = False
        self.selection_mode = False
        """The person's selection mode: the scene's, unless several people each have their own."""
        self._proj: Projection | None = None
        self._proj_scene: Scene | None = None
        self._mpu_radius = math.nan  # bounds radius that _mpu_1 was computed for
        self._mpu_1 = math.nan

    @property
    def proj(self) -> Projection:
        scene = self.scene
        proj = self._proj
        if proj is None or self._proj_scene is not scene:
            proj = self._proj = scene.projection(self.settings)
            self._proj_scene = scene
        return proj

    def projection(self) -> Projection:
        """``proj`` as a call: ``classify`` asks for it only where it hit-tests a region."""
        return self.proj

    @property
    def mpu(self) -> float:
        """``proj.mm_per_unit`` without building the projection: pans and drags need it on
        every move, and only the zoom changes it while the bounds stay."""
        scene = self.scene
        radius = scene.bounds.radius
        if radius != self._mpu_radius:
            self._mpu_radius = radius
            self._mpu_1 = mm_per_unit_at_zoom_1(radius, self.settings.fov_deg)
        return self._mpu_1 / scene.camera.zoom

    def travel_mm(self, anchor: Spot, touch: Touch) -> tuple[float, float]:
        """The finger's travel from ``anchor`` in surface millimetres (x right, y down)."""
        return (touch.x - anchor.x) * self.th.width_mm, (touch.y - anchor.y) * self.th.height_mm
