"""Mouse emulation: one mouse plays two fingers, so every gesture works on a desktop.

The core is device-independent and clock-explicit (the kivy adapter that comes with the app
only forwards window events): feed it ``press / motion / release`` with positions
normalized to the surface (x right, y down, in [0, 1]) and times in seconds, and it returns
the ``touchframe.events.Contact`` samples a touch screen would have sent.  The rules are
modelled on kivy's multitouch emulation (red dots), so kivy users meet what they know:

* **left button** = one finger: down on press, moves with the pointer, up on release;
* **right click** drops a *persistent* contact (a dot) where you are; it stays down after
  the release, so the next left drag is a *second* finger: edge dot + inside drag = plane
  drag, two inside = RST or box placement.  A right drag moves the new dot while held;
* **right click on a dot** removes it (an ``up``);
* **left press on a dot** grabs it: it follows the pointer (keeping the grab offset, so it
  does not jump) and stays down on release;
* **double-click** = double tap: two short, still clicks are two short, still touches, which
  the pipeline's tap rule turns into a ``double_tap`` (selection mode).  One thing a mouse
  can do that a finger cannot is re-press within the pipeline's ``tap_gap_s`` (30 ms) of the
  release; the retain stage would merge that into *one* touch, so such a down is stamped
  ``tap_gap_s`` + 5 ms after the up.  Timestamps out of this class never go backwards.

Limits, by the pipeline's rules and kept on purpose: a double tap needs no other touch down
(remove the dots first), each click at most ``tap_max_s`` long and the second press within
``double_tap_gap_s`` of the first release; a third contact is a third finger (``Invalid``).
"""

from __future__ import annotations

import math

from touchframe.events import DOWN, MOVE, UP, Contact
from touchframe.settings import Settings
from touchframe.touch_surface import Surface

LEFT = 1
MIDDLE = 2
RIGHT = 3
"""X11 / kivy button numbering; kivy's names ``"left"``, ``"middle"``, ``"right"`` work too."""

_BUTTON_NAMES = {"left": LEFT, "middle": MIDDLE, "right": RIGHT}
_REPRESS_MARGIN_S = 0.005


def _button(button: int | str) -> int | None:
    if isinstance(button, str):
        return _BUTTON_NAMES.get(button.lower())
    return button if button in (LEFT, MIDDLE, RIGHT) else None


def _clamp(v: float) -> float:
    return 0.0 if v < 0.0 else 1.0 if v > 1.0 else v


class MouseEmulator:
    """Mouse events in, contact samples out; ``dots`` are the persistent contacts to draw.

    ``dot_mm`` is how close (surface millimetres) a click must be to a dot to hit it:
    12 mm is about 20 px on a desktop screen of unknown size (650 mm assumed shorter side).
    """

    def __init__(self, surface: Surface | None = None, settings: Settings | None = None,
                 dot_mm: float = 12.0) -> None:
        self.surface = surface or Surface()
        self.settings = settings or Settings()
        self.w_mm, self.h_mm = self.surface.size_mm()
        self.dot_mm = dot_mm
        self._next_id = 1
        self._pos: dict[int, tuple[float, float]] = {}  # every contact that is down
        self._dots: dict[int, tuple[float, float]] = {}  # the persistent ones, in drop order
        self._left: int | None = None  # contact the left button holds (a touch or a dot)
        self._grab = (0.0, 0.0)  # offset dot - pointer while the left button holds a dot
        self._right: int | None = None  # dot being placed by a right drag
        self._last_t = -math.inf
        self._last_up = -math.inf  # time of the last left-button touch's up

    # ---------------------------------------------------------------- what the overlay draws
    @property
    def dots(self) -> list[tuple[float, float]]:
        """Positions of the persistent contacts (dropped by right clicks), oldest first."""
        return list(self._dots.values())

    @property
    def down(self) -> dict[int, tuple[float, float]]:
        """Every contact currently down, by contact id."""
        return dict(self._pos)

    # ---------------------------------------------------------------- events
    def press(self, button: int | str, x: float, y: float, t: float) -> list[Contact]:
        b = _button(button)
        x, y = _clamp(x), _clamp(y)
        if b == LEFT and self._left is None:
            dot = self._dot_at(x, y, skip=self._right)
            if dot is not None:
                dx, dy = self._dots[dot]
                self._left, self._grab = dot, (dx - x, dy - y)
                return []
            # A re-press inside the retain stage's tap hold would merge two clicks into one.
            t = max(t, self._last_up + self.settings.tap_gap_s + _REPRESS_MARGIN_S)
            self._left = ident = self._new_id()
            return [self._emit(t, ident, DOWN, x, y)]
        if b == RIGHT and self._right is None:
            dot = self._dot_at(x, y, skip=None)
            if dot is not None:
                if dot == self._left:
                    self._left = None
                px, py = self._dots.pop(dot)
                return [self._emit(t, dot, UP, px, py)]
            self._right = ident = self._new_id()
            self._dots[ident] = (x, y)
            return [self._emit(t, ident, DOWN, x, y)]
        return []  # middle button, a second press of a held button, an unknown button

    def motion(self, x: float, y: float, t: float) -> list[Contact]:
        x, y = _clamp(x), _clamp(y)
        out: list[Contact] = []
        if self._left is not None:
            if self._left in self._dots:
                self._move(out, t, self._left, _clamp(x + self._grab[0]), _clamp(y + self._grab[1]))
            else:
                self._move(out, t, self._left, x, y)
        if self._right is not None:
            self._move(out, t, self._right, x, y)
        return out

    def release(self, button: int | str, x: float, y: float, t: float) -> list[Contact]:
        b = _button(button)
        if not ((b == LEFT and self._left is not None) or (b == RIGHT and self._right is not None)):
            return []
        out = self.motion(x, y, t)  # the pointer is where the release says it is
        if b == RIGHT:
            self._right = None  # the dot stays down: that is the point of it
            return out
        ident, self._left = self._left, None
        if ident not in self._dots:  # a grabbed dot stays where it was dropped
            px, py = self._pos[ident]
            out.append(self._emit(t, ident, UP, px, py))
            self._last_up = out[-1].t
        return out

    def clear(self, t: float) -> list[Contact]:
        """Lift everything (window lost focus, user pressed Escape): ups for every contact."""
        out = [self._emit(t, ident, UP, x, y) for ident, (x, y) in list(self._pos.items())]
        self._dots.clear()
        self._left = self._right = None
        return out

    # ---------------------------------------------------------------- helpers
    def _new_id(self) -> int:
        ident = self._next_id
        self._next_id += 1
        return ident

    def _stamp(self, t: float) -> float:
        if t < self._last_t:
            t = self._last_t
        self._last_t = t
        return t

    def _emit(self, t: float, ident: int, kind: str, x: float, y: float) -> Contact:
        if kind == UP:
            self._pos.pop(ident, None)
        else:
            self._pos[ident] = (x, y)
        return Contact(self._stamp(t), ident, kind, x, y)

    def _move(self, out: list[Contact], t: float, ident: int, x: float, y: float) -> None:
        if self._pos.get(ident) == (x, y):
            return
        if ident in self._dots:
            self._dots[ident] = (x, y)
        out.append(self._emit(t, ident, MOVE, x, y))

    def _dot_at(self, x: float, y: float, skip: int | None) -> int | None:
        """The nearest dot within ``dot_mm`` of (x, y), if any."""
        best, best_d = None, self.dot_mm
        for ident, (dx, dy) in self._dots.items():
            if ident == skip:
                continue
            d = math.hypot((x - dx) * self.w_mm, (y - dy) * self.h_mm)
            if d <= best_d:
                best, best_d = ident, d
        return best
