"""The handlers of the gestures that start on the frame: an edge (Border, then Translate or
RotateZ, or PlaneChoose and PlaneDrag with a second finger inside) or a corner (Zoom)."""

from __future__ import annotations

import math

from touchframe.events import record
from touchframe.gestures.classify import Down, Event, Touch
from touchframe.gestures.context import Context, Output, Step, Why
from touchframe.gestures.geometry import angle_between
from touchframe.gestures.overlay import PlaneLine
from touchframe.gestures.planes import choose_plane, plane_lines
from touchframe.gestures.records import (
    Border,
    PlaneChoose,
    PlaneDrag,
    Point,
    RotateZ,
    Translate,
    Zoom,
)
from touchframe.gestures.rules import frame_touch_down, lost_finger, second_finger, two_touch_rule
from touchframe.scene_commands import MovePlane, Pan
from touchframe.scene_commands import RotateZ as RotateView
from touchframe.scene_commands import Zoom as ZoomView


def on_border(ctx: Context, rec: Border, event: Event) -> Step:
    if isinstance(event, Touch):
        if event.id != rec.finger:
            return rec, [], None
        anchor = rec.anchor
        dx, dy = ctx.travel_mm(anchor, event)
        if math.hypot(dx, dy) < ctx.settings.decision_mm or ctx.holding:
            return rec, [], None  # undecided; or a held-back touch may still land on the frame: wait
        horizontal_edge = rec.edge in ("top", "bottom")
        perpendicular, parallel = (abs(dy), abs(dx)) if horizontal_edge else (abs(dx), abs(dy))
        # The offset counts from where the finger went down: apply the travel so far.
        start = (anchor.u, anchor.v)
        if perpendicular >= parallel:
            drag: Translate | RotateZ = Translate(rec.finger, rec.edge, start)
            why = Why(event.id, "moved across the edge")
        else:
            drag, why = RotateZ(rec.finger, rec.edge, start), Why(event.id, "moved along the edge")
        dragged, out, _ = on_edge_drag(ctx, drag, event)
        return dragged, out, why
    if isinstance(event, Down):
        refused = second_finger(ctx, event, f"two touches on the frame ({rec.edge} + {{}})")
        if refused is not None:
            return refused
        touch = event.touch
        lines = plane_lines(ctx.proj, ctx.settings)
        choose = PlaneChoose(rec.finger, rec.edge, touch.id, touch.spot(), lines)
        return choose, [], Why(touch.id, "edge + touch inside")
    return lost_finger(ctx, rec, event, rec.finger)


def on_edge_drag(ctx: Context, rec: Translate | RotateZ, event: Event) -> Step:
    """Translate and RotateZ: each move of the edge finger pans the view by its travel, or
    turns it by the polar angle the finger swept about the view's centre."""
    if isinstance(event, Touch):
        if event.id != rec.finger:
            return rec, [], None
        if rec.since is None and not ctx.holding:  # as most moves
            pu, pv = event.pu, event.pv
        else:
            rec, since = _pause_or_catch_up(rec, event, ctx.holding)
            if since is None:
                return rec, [], None
            pu, pv = since
        u, v = event.u, event.v
        if isinstance(rec, Translate):
            if u == pu and v == pv:
                return rec, [], None
            mpu = ctx.mpu
            return rec, [record(Pan, ((u - pu) * mpu, (v - pv) * mpu))], None
        angle = angle_between((pu, pv), (u, v))
        if angle == 0.0:
            return rec, [], None
        return rec, [record(RotateView, (angle,))], None
    if isinstance(event, Down):
        return frame_touch_down(rec, event, rec.edge)
    return lost_finger(ctx, rec, event, rec.finger)


def _pause_or_catch_up(rec: Translate | RotateZ, touch: Touch, holding: bool
                       ) -> tuple[Translate | RotateZ, Point | None]:
    """A move of the edge finger while a held-back contact pauses the gesture (``holding``),
    or the first one after: the record after it and the view point the move acts from, None
    while paused (the record keeps where the pause began)."""
    if holding:
        return (rec._replace(since=(touch.pu, touch.pv)) if rec.since is None else rec), None
    return rec._replace(since=None), rec.since


def on_zoom(ctx: Context, rec: Zoom, event: Event) -> Step:
    if isinstance(event, Touch):
        if event.id != rec.finger or ctx.holding:
            return rec, [], None  # held: zoom later, from the progress so far
        finger, corner, anchor, reached = rec
        sx = 1.0 if corner.endswith("left") else -1.0
        sy = 1.0 if corner.startswith("top") else -1.0
        dx, dy = ctx.travel_mm(anchor, event)
        progress = sx * dx + sy * dy  # signed Manhattan travel towards the centre
        step = progress - reached
        zoomed = Zoom(finger, corner, anchor, progress)
        if step == 0.0:
            return zoomed, [], None
        exponent = step / ctx.settings.zoom_doubling_mm
        return zoomed, [record(ZoomView, (2.0 ** (exponent if sy > 0 else -exponent),))], None
    if isinstance(event, Down):
        return frame_touch_down(rec, event, rec.corner)
    return lost_finger(ctx, rec, event, rec.finger)


def on_planechoose(ctx: Context, rec: PlaneChoose, event: Event) -> Step:
    if not isinstance(event, Touch):
        return two_touch_rule(ctx, rec, event, rec.first, rec.second)
    if event.id != rec.second:
        return rec, [], None  # the edge finger chose the edge; the other one chooses the plane
    origin = rec.origin
    dx, dy = ctx.travel_mm(origin, event)
    if math.hypot(dx, dy) < ctx.settings.decision_mm:
        return rec, [], None
    line = choose_plane(rec.lines, event.u - origin.u, event.v - origin.v)
    if line is None:
        return rec, [], None
    drag = PlaneDrag(rec.first, rec.edge, rec.second, origin, line)
    # The plane moves from where the finger went down: apply the travel so far.
    out = _move_plane(ctx, line, event, origin.u, origin.v)
    return drag, out, Why(event.id, f"chose the {line.axis} plane")


def on_planedrag(ctx: Context, rec: PlaneDrag, event: Event) -> Step:
    if not isinstance(event, Touch):
        return two_touch_rule(ctx, rec, event, rec.first, rec.second)
    if event.id != rec.second:
        return rec, [], None
    return rec, _move_plane(ctx, rec.line, event, event.pu, event.pv), None


def _move_plane(ctx: Context, line: PlaneLine, touch: Touch, pu: float, pv: float) -> Output:
    """The chosen plane moved by the finger's travel from (pu, pv) along its line."""
    axis, du, dv, _ = line
    along = ((touch.u - pu) * du + (touch.v - pv) * dv) / (du * du + dv * dv)
    if along == 0.0:
        return []
    return [record(MovePlane, (axis, along * ctx.mpu))]
