"""The handlers of the gestures that start inside the frame, off the selection regions: the
virtual trackball (one finger) and rotate/scale/translate (two fingers, outside selection mode)."""

from __future__ import annotations

import math

from touchframe import quaternion as qt
from touchframe.events import record
from touchframe.gestures.classify import Down, Event, Touch
from touchframe.gestures.context import Context, Output, Step, Why
from touchframe.gestures.geometry import angle_between, trackball_point
from touchframe.gestures.records import RST, BoxPlace, SpherePlace, Trackball
from touchframe.gestures.rules import lost_finger, second_finger, two_touch_rule
from touchframe.gestures.selection_gestures import place_regions
from touchframe.scene import clamp
from touchframe.scene_commands import Pan, Rotate
from touchframe.scene_commands import RotateZ as RotateView
from touchframe.scene_commands import Zoom as ZoomView


def on_trackball(ctx: Context, rec: Trackball, event: Event) -> Step:
    if isinstance(event, Touch):
        if event.id != rec.finger:
            return rec, [], None
        r = ctx.ball_radius
        q = qt.between(trackball_point(event.pu, event.pv, r), trackball_point(event.u, event.v, r))
        if q == qt.IDENTITY:
            return rec, [], None
        return rec, [record(Rotate, (q,))], None
    if isinstance(event, Down):
        refused = second_finger(ctx, event, "trackball + touch on the frame ({})")
        if refused is not None:
            return refused
        touch, scene = event.touch, ctx.scene
        if not ctx.selection_mode:
            return RST(rec.finger, touch.id), [], Why(touch.id, "second touch inside")
        if scene.selection == "spheres":
            place: BoxPlace | SpherePlace = SpherePlace(rec.finger, touch.id)
            why = Why(touch.id, "second touch inside, sphere selection")
        else:
            place = BoxPlace(rec.finger, touch.id)
            why = Why(touch.id, "second touch inside, selection mode")
        return place, place_regions(ctx, rec.finger, touch.id), why
    return lost_finger(ctx, rec, event, rec.finger)


def on_rst(ctx: Context, rec: RST, event: Event) -> Step:
    if not isinstance(event, Touch):
        return two_touch_rule(ctx, rec, event, rec.first, rec.second)
    # where the pair was: the finger that moved before its move, the other where it is
    a, b = ctx.touches[rec.first], ctx.touches[rec.second]
    if event is a:
        au, av, bu, bv = a.pu, a.pv, b.u, b.v
    elif event is b:
        au, av, bu, bv = a.u, a.v, b.pu, b.pv
    else:
        return rec, [], None
    mpu = ctx.mpu
    scene = ctx.scene
    out: Output = []
    # A view-plane point a (mm, = rotate(q, p - c)) shows at (a + pan) / mpu view units.
    # Each step below keeps the world point under the finger centroid m under it.
    pan_x, pan_y = scene.camera.pan
    # translate: centroid travel
    mu, mv = 0.5 * (a.u + b.u), 0.5 * (a.v + b.v)
    du, dv = mu - 0.5 * (au + bu), mv - 0.5 * (av + bv)
    if du != 0.0 or dv != 0.0:
        out.append(record(Pan, (du * mpu, dv * mpu)))
        pan_x += du * mpu
        pan_y += dv * mpu
    old = (bu - au, bv - av)
    new = (b.u - a.u, b.v - a.v)
    old_len, new_len = math.hypot(*old), math.hypot(*new)
    if old_len < ctx.min_spread or new_len < ctx.min_spread:
        return rec, out, None  # fingers (almost) on top of each other: no reliable scale or angle
    # rotate by the turn of the finger pair, about the centroid: rotating about the view
    # axis turns a, so pan by a - turn(a) to bring the centroid's point back
    angle = angle_between(old, new)
    if angle != 0.0:
        ax, ay = mu * mpu - pan_x, mv * mpu - pan_y
        c, sn = math.cos(angle), math.sin(angle)
        out.append(record(RotateView, (angle,)))
        out.append(record(Pan, (ax - (c * ax - sn * ay), ay - (sn * ax + c * ay))))
    # scale by the distance ratio, about the centroid: mm-per-unit becomes mpu / factor,
    # so pan by m * (mpu / factor - mpu)
    zoom = scene.camera.zoom
    s = ctx.settings
    target = clamp(zoom * new_len / old_len, s.zoom_min, s.zoom_max)
    factor = target / zoom
    if factor != 1.0:
        shift = mpu / factor - mpu
        out.append(record(ZoomView, (factor,)))
        out.append(record(Pan, (mu * shift, mv * shift)))
    return rec, out, None
