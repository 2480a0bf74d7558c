"""The hierarchical frame-border gesture machine.

``GestureMachine.handle(event, scene)`` takes one clean ``TouchEvent`` and the current scene
(read only: for the camera scale and hit tests) and returns what happened, in order:
``Transition`` records and scene commands.  The caller applies the commands.  No clock, no
I/O: replaying the same events gives the same output, bit for bit.

Each event goes through three steps.  The machine follows the touches and turns the event
into a gesture event, classifying a touch that lands or is left alone (``classify``).  The
current state's handler (``handlers.HANDLERS``) takes the state's record (``records``) and
that event, and returns the next record and the commands.  The machine writes a
``Transition`` when the state changed.  The rules that are the same in every state (cancel,
last touch up, double tap) are in ``handle``.  What a gesture knows is in its record and the
machine's ``Context``, nothing in a module: machines are independent, one per person.

The diagram in ``states.py`` is the spec (with the rule for two touches on the frame and
for touches the pipeline still holds back).  ``overlay()`` is the machine's second output:
the hints a renderer draws for the current state, read once per frame.
"""

from __future__ import annotations

import logging
from collections.abc import Mapping

from touchframe.events import CANCEL, DOUBLE_TAP, DOWN, MOVE, UP, TouchEvent
from touchframe.gestures.classify import Event, Lift, Touch, classify
from touchframe.gestures.context import Context, Handler, Output, Why
from touchframe.gestures.handlers import HANDLERS
from touchframe.gestures.overlay import Overlay
from touchframe.gestures.records import (
    IDLE,
    STATE_OF,
    Border,
    BoxDrag,
    Idle,
    PlaneChoose,
    PlaneDrag,
    Record,
    RotateZ,
    SphereDrag,
    SphereResize,
    Translate,
    Zoom,
)
from touchframe.gestures.states import State, Transition
from touchframe.scene import Scene
from touchframe.scene_commands import ToggleSelection
from touchframe.settings import Settings, Thresholds
from touchframe.touch_surface import Surface

log = logging.getLogger(__name__)

_EDGE_ICONS = {State.Border: "undecided", State.Translate: "translate", State.RotateZ: "rotate"}


class GestureMachine:
    def __init__(self, settings: Settings, surface: Surface) -> None:
        self.settings = settings
        self._ctx = Context(settings, surface)
        self.th: Thresholds = self._ctx.th
        self.aspect = surface.aspect
        self._record: Record = IDLE
        self._handler: Handler = HANDLERS[State.Idle]  # the current state's, kept by _enter

    @property
    def state(self) -> State:
        return STATE_OF[type(self._record)]

    @property
    def record(self) -> Record:
        """What the current state knows (``records``)."""
        return self._record

    @property
    def touches(self) -> Mapping[int, Touch]:
        """The touches down, by id, where each is now."""
        return self._ctx.touches

    # ------------------------------------------------------------------ entry point
    def handle(self, e: TouchEvent, scene: Scene, holding: bool = False,
               selection_mode: bool | None = None) -> Output:
        """What ``e`` does.  ``holding``: the input pipeline is holding back a contact that went
        down (the ghost filter's wait): a frame gesture neither decides nor acts until that
        contact's fate is known, since a second touch on the frame makes it Invalid.
        ``selection_mode``: this machine's person's, where several people share the wall (the
        double tap that toggles it is then theirs, not the scene's); None: the scene's."""
        ctx = self._ctx
        ctx.scene = scene
        ctx.holding = holding
        mode = ctx.selection_mode = scene.selection_mode if selection_mode is None else selection_mode
        touches = ctx.touches
        _, ident, kind, x, y = e  # one unpack: cheaper than reading the fields by name
        event: Event
        if kind == MOVE:  # most events: tested first
            touch = touches.get(ident)
            if touch is None:
                return []  # an event for a touch this machine never saw
            if touch.x == x and touch.y == y:
                return []  # a zero-length move changes nothing, in any state
            touch.x, touch.y = x, y
            touch.pu, touch.pv = touch.u, touch.v
            touch.u = (2.0 * x - 1.0) * ctx.aspect  # touch_to_view, without a call: most events
            touch.v = 1.0 - 2.0 * y
            event = touch
        elif kind == DOWN:
            if ident in touches:
                return []  # cannot happen after the pipeline; never let it corrupt state
            touch = touches[ident] = Touch(ident, x, y, ctx.aspect)
            event = classify(touch, scene, ctx.th, mode, ctx.projection)
        elif kind == UP:
            lifted = touches.pop(ident, None)
            if lifted is None:
                return []
            if not touches:
                return self._enter(IDLE, Why(ident, "released"))
            rest = (classify(next(iter(touches.values())), scene, ctx.th, mode, ctx.projection)
                    if len(touches) == 1 else None)
            event = Lift(lifted, rest)
        elif kind == CANCEL:
            touches.clear()
            return self._enter(IDLE, Why(0, "cancel"))
        elif kind == DOUBLE_TAP:
            return [ToggleSelection()] if isinstance(self._record, Idle) else []
        else:
            return []  # single taps have no meaning in this interface (yet)
        new, out, why = self._handler(ctx, self._record, event)
        if why is None:  # the same gesture goes on: a handler gives a reason for every new one
            self._record = new
            return out
        out[:0] = self._enter(new, why)
        return out

    def _enter(self, new: Record, why: Why) -> Output:
        """Make ``new`` the current record; a ``Transition`` if its state is another."""
        old = self._record
        self._record = new
        source, target = STATE_OF[type(old)], STATE_OF[type(new)]
        if target is source:
            return []  # a fresh gesture of the same kind (a restart on the same zone)
        self._handler = HANDLERS[target]
        log.debug("%s -> %s (touch %d: %s)", source.value, target.value, why.touch, why.reason)
        return [Transition(source, target, why.touch, why.reason)]

    # ------------------------------------------------------------------ overlay
    def overlay(self) -> Overlay:
        """Hints for the renderer in the current state (see ``gestures.overlay``)."""
        th = self.th
        border = (th.settings.border_mm / th.width_mm, th.settings.border_mm / th.height_mm)
        rec = self._record
        state = STATE_OF[type(rec)]
        name = state.value
        touches = self._ctx.touches
        match rec:
            case Border() | Translate() | RotateZ():
                t = touches[rec.finger]
                return Overlay(name, border, (rec.edge, _EDGE_ICONS[state], t.x, t.y))
            case Zoom():
                return Overlay(name, border, zoom_corner=rec.corner)
            case PlaneChoose():
                t = touches[rec.first]
                return Overlay(name, border, (rec.edge, "undecided", t.x, t.y), plane_lines=rec.lines,
                               plane_origin=(rec.origin.x, rec.origin.y))
            case PlaneDrag():
                t = touches[rec.first]
                return Overlay(name, border, (rec.edge, "undecided", t.x, t.y), plane_lines=(rec.line,),
                               plane_origin=(rec.origin.x, rec.origin.y), chosen_plane=rec.line.axis)
            case BoxDrag():
                f = rec.face
                return Overlay(name, border, lit_face=(f.box, f.axis, f.sign))
            case SphereDrag() | SphereResize():
                return Overlay(name, border, lit_sphere=rec.sphere)
        return Overlay(name, border)
