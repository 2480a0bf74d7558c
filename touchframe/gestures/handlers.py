"""Which handler each state runs: one table, state -> handler, that grep and a reader can follow.

Each handler names every gesture event it accepts (``classify``: a down, a move, a lift) and takes
its state's record (``records``); the state diagram in ``states.py`` is their spec.  A test
checks that the table covers every ``State`` exactly once and that each handler takes the
record of its state.
"""

from __future__ import annotations

from touchframe.gestures.classify import Down, Event, Lift
from touchframe.gestures.context import Context, Handler, Step
from touchframe.gestures.frame_gestures import on_border, on_edge_drag, on_planechoose, on_planedrag, on_zoom
from touchframe.gestures.inside_gestures import on_rst, on_trackball
from touchframe.gestures.records import Idle, Invalid
from touchframe.gestures.rules import start
from touchframe.gestures.selection_gestures import on_boxdrag, on_place, on_spheredrag, on_sphereresize
from touchframe.gestures.states import State


def on_idle(ctx: Context, rec: Idle, event: Event) -> Step:
    if isinstance(event, Down):
        return start(ctx, event, "down")
    return rec, [], None


def on_invalid(ctx: Context, rec: Invalid, event: Event) -> Step:
    """Inert until touches lift; the last one left starts again as a fresh first touch."""
    if isinstance(event, Lift) and event.rest is not None:
        return start(ctx, event.rest, "finger lifted")
    return rec, [], None


HANDLERS: dict[State, Handler] = {
    State.Idle: on_idle,
    State.Trackball: on_trackball,
    State.Border: on_border,
    State.Translate: on_edge_drag,
    State.RotateZ: on_edge_drag,
    State.Zoom: on_zoom,
    State.BoxDrag: on_boxdrag,
    State.SphereDrag: on_spheredrag,
    State.PlaneChoose: on_planechoose,
    State.PlaneDrag: on_planedrag,
    State.BoxPlace: on_place,
    State.SpherePlace: on_place,
    State.SphereResize: on_sphereresize,
    State.RST: on_rst,
    State.Invalid: on_invalid,
}
