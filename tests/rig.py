"""A gesture machine wired to the scene it edits, as ``touchframe.replay.Session`` does,
driven with clean ``TouchEvent``s: the shared test rig of the gesture and extreme tests.

The surface is 1600 x 900 mm with 1 px = 1 mm (aspect 16:9), so a finger travel of ``d`` mm
is ``d * 2 / 900`` view units on both axes.
"""

from __future__ import annotations

from touchframe.events import DOWN, MOVE, UP, TouchEvent
from touchframe.gestures import GestureMachine, State, Transition
from touchframe.scene import Scene, apply
from touchframe.settings import Settings
from touchframe.touch_surface import Surface

SETTINGS = Settings()
W_MM, H_MM = 1600.0, 900.0
SURFACE = Surface(1600, 900, W_MM, H_MM)
ASPECT = SURFACE.aspect
UNITS_PER_MM = 2.0 / H_MM
"""View units per millimetre of finger travel (the same on both axes)."""


class Rig:
    """A machine and the scene it edits; each event is ``dt`` seconds after the last."""

    def __init__(self, scene: Scene | None = None, surface: Surface = SURFACE,
                 settings: Settings = SETTINGS, dt: float = 0.01) -> None:
        self.settings = settings
        self.machine = GestureMachine(settings, surface)
        self.scene = scene if scene is not None else Scene(aspect=surface.aspect)
        self.t = 0.0
        self.dt = dt
        self.pos: dict[int, tuple[float, float]] = {}

    def send(self, kind: str, ident: int = 0, x: float = 0.0, y: float = 0.0) -> list:
        self.t += self.dt
        items = self.machine.handle(TouchEvent(self.t, ident, kind, x, y), self.scene)
        for item in items:
            if not isinstance(item, Transition):
                self.scene = apply(self.scene, item, self.settings)
        return items

    def down(self, ident: int, x: float, y: float) -> list:
        self.pos[ident] = (x, y)
        return self.send(DOWN, ident, x, y)

    def move(self, ident: int, x: float, y: float) -> list:
        self.pos[ident] = (x, y)
        return self.send(MOVE, ident, x, y)

    def move_mm(self, ident: int, mm_x: float, mm_y: float) -> list:
        """Move touch ``ident`` by (mm_x, mm_y) surface millimetres (y down)."""
        x, y = self.pos[ident]
        return self.move(ident, x + mm_x / W_MM, y + mm_y / H_MM)

    def up(self, ident: int) -> list:
        return self.send(UP, ident, *self.pos.pop(ident))

    @property
    def state(self) -> State:
        return self.machine.state

    @property
    def mpu(self) -> float:
        return self.scene.projection(self.settings).mm_per_unit


def transitions(items: list) -> list[tuple[str, str]]:
    return [(i.source.value, i.target.value) for i in items if isinstance(i, Transition)]


def commands(items: list) -> list:
    return [i for i in items if not isinstance(i, Transition)]
