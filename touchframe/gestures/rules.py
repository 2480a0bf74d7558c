"""The rules several states share: starting a gesture from what a touch is on, losing a
finger, and a finger too many.  The state diagram (``states.py``) states each of them once;
the handlers call them rather than repeat them."""

from __future__ import annotations

from touchframe.gestures.classify import Down, Lift
from touchframe.gestures.context import Context, Step, Why
from touchframe.gestures.frame_zones import CORNER, INSIDE
from touchframe.gestures.records import (
    INVALID,
    STATE_OF,
    Border,
    BoxDrag,
    Record,
    SphereDrag,
    Trackball,
    Zoom,
)
from touchframe.scene import AXES


def start(ctx: Context, down: Down, reason: str) -> Step:
    """The gesture that ``down``'s touch starts alone, as a fresh first touch."""
    touch, zone = down.touch, down.zone
    where = zone.where
    if where is not None:
        if zone.kind == CORNER:
            return Zoom(touch.id, where, touch.spot(), 0.0), [], Why(touch.id, f"{reason}: corner {where}")
        return Border(touch.id, where, touch.spot()), [], Why(touch.id, f"{reason}: edge {where}")
    scene = ctx.scene
    if ctx.selection_mode:
        if scene.selection == "spheres":
            hit, grab = down.sphere, down.grab
            if hit is not None and grab is not None:
                why = Why(touch.id, f"{reason}: sphere {hit.sphere + 1}")
                return SphereDrag(touch.id, hit.sphere, grab), [], why
        elif (face := down.face) is not None:
            side = f"{'-+'[face.sign > 0]}{AXES[face.axis]}"
            return BoxDrag(touch.id, face), [], Why(touch.id, f"{reason}: box {face.box + 1} face {side}")
    return Trackball(touch.id), [], Why(touch.id, f"{reason}: inside")


def lost_finger(ctx: Context, record: Record, event: Lift, first: int, second: int | None = None) -> Step:
    """A finger lifted while others stay down.  An ignored extra touch changes nothing; when a
    gesture finger (``first``, ``second``) lifts, a single remaining touch carries on, started
    where it is now; with several remaining there is no gesture to continue."""
    lifted = event.touch.id
    if lifted != first and lifted != second:
        return record, [], None
    if event.rest is not None:
        return start(ctx, event.rest, "finger lifted")
    return INVALID, [], Why(lifted, "gesture finger lifted among extra touches")


def too_many(event: Down) -> Step:
    return INVALID, [], Why(event.touch.id, "more than two touches")


def second_finger(ctx: Context, event: Down, on_frame: str) -> Step | None:
    """A second finger in Border or Trackball: Invalid when it is one too many or lands on the
    frame (``on_frame``: the reason, ``{}`` standing for its edge or corner); None when it
    landed inside, to start the state's two-finger gesture."""
    if len(ctx.touches) > 2:
        return too_many(event)
    zone = event.zone
    if zone.kind != INSIDE:
        return INVALID, [], Why(event.touch.id, on_frame.format(zone.where))
    return None


def two_touch_rule(ctx: Context, record: Record, event: Down | Lift, first: int, second: int) -> Step:
    """Every two-touch state: a third finger is Invalid, a lift re-starts from the one left."""
    if isinstance(event, Down):
        return too_many(event)
    return lost_finger(ctx, record, event, first, second)


def frame_touch_down(record: Record, event: Down, where: str) -> Step:
    """Another finger during Translate, RotateZ or Zoom (its edge or corner: ``where``): on
    the frame it is Invalid, as two frame touches are whenever they come (the gesture keeps
    what it did before); inside it is ignored and the gesture goes on."""
    zone = event.zone
    if zone.kind != INSIDE:
        why = Why(event.touch.id, f"touch on the frame during {STATE_OF[type(record)].value} "
                                     f"({where} + {zone.where})")
        return INVALID, [], why
    return record, [], None
