"""The handlers of selection mode: dragging a box by a face, dragging or resizing a sphere,
and placing both boxes or spheres with two fingers."""

from __future__ import annotations

import math

from touchframe.events import record
from touchframe.gestures.classify import Down, Event, Lift, Touch, view_plane_point
from touchframe.gestures.context import Context, Output, Step, Why
from touchframe.gestures.geometry import spread
from touchframe.gestures.records import BoxDrag, BoxPlace, SphereDrag, SpherePlace, SphereResize
from touchframe.gestures.rules import lost_finger, two_touch_rule
from touchframe.picking import ray_planes
from touchframe.quaternion import Vec3
from touchframe.scene import clamp
from touchframe.scene_commands import MoveBox, MoveSphere, PlaceBoxes, PlaceSpheres, ResizeSphere


def on_boxdrag(ctx: Context, rec: BoxDrag, event: Event) -> Step:
    if isinstance(event, Lift):
        return lost_finger(ctx, rec, event, rec.finger)
    if isinstance(event, Down) or event.id != rec.finger:
        return rec, [], None  # any extra touch is ignored: the drag goes on
    du, dv = event.u - event.pu, event.v - event.pv
    if du == 0.0 and dv == 0.0:
        return rec, [], None
    face = rec.face
    proj = ctx.proj
    mpu = ctx.mpu
    sign = float(face.sign)
    normal: Vec3 = ((sign, 0.0, 0.0) if face.axis == 0 else (0.0, sign, 0.0) if face.axis == 1
                    else (0.0, 0.0, sign))
    nu, nv = proj.axis_on_screen(normal)
    length = math.hypot(nu, nv)
    if length < math.sin(math.radians(ctx.settings.box_headon_deg)):
        delta = proj.view_to_world_direction(du * mpu, dv * mpu)
        return rec, [record(MoveBox, (face.box, delta, "view"))], None
    amount = (du * nu + dv * nv) / (length * length) * mpu
    delta = (normal[0] * amount, normal[1] * amount, normal[2] * amount)
    return rec, [record(MoveBox, (face.box, delta, "normal"))], None


def on_spheredrag(ctx: Context, rec: SphereDrag, event: Event) -> Step:
    if isinstance(event, Lift):
        return lost_finger(ctx, rec, event, rec.finger)
    spheres = ctx.scene.spheres or ()
    if isinstance(event, Down):
        touch, hit = event.touch, event.sphere
        if len(ctx.touches) != 2 or hit is None or hit.sphere != rec.sphere:
            return rec, [], None  # a third finger, or not on the dragged sphere: ignored
        distance = spread(ctx.touches[rec.finger], touch)
        resize = SphereResize(rec.finger, touch.id, hit.sphere, spheres[hit.sphere].radius, distance)
        return resize, [], Why(touch.id, f"second touch on sphere {hit.sphere + 1}")
    if event.id != rec.finger:
        return rec, [], None
    index = rec.sphere
    c = spheres[index].center
    p = view_plane_point(ctx.proj, event, c)
    if p is None:
        return rec, [], None
    gx, gy, gz = rec.grab
    delta = (p[0] + gx - c[0], p[1] + gy - c[1], p[2] + gz - c[2])
    if delta == (0.0, 0.0, 0.0):
        return rec, [], None
    return rec, [record(MoveSphere, (index, delta))], None


def on_sphereresize(ctx: Context, rec: SphereResize, event: Event) -> Step:
    if not isinstance(event, Touch):
        return two_touch_rule(ctx, rec, event, rec.first, rec.second)
    first, second, index, radius0, distance0 = rec
    if event.id != first and event.id != second:
        return rec, [], None
    current = (ctx.scene.spheres or ())[index].radius
    d = spread(ctx.touches[first], ctx.touches[second])
    min_len = ctx.min_spread  # as RST: closer fingers give no reliable ratio
    if distance0 < min_len:  # measure from where the fingers are apart enough
        return SphereResize(first, second, index, current, d), [], None
    if d < min_len:
        return rec, [], None
    s = ctx.settings
    target = clamp(radius0 * d / distance0, s.sphere_radius_min_mm, s.sphere_radius_max_mm)
    factor = target / current
    if factor == 1.0:
        return rec, [], None
    return rec, [record(ResizeSphere, (index, factor))], None


def on_place(ctx: Context, rec: BoxPlace | SpherePlace, event: Event) -> Step:
    """BoxPlace and SpherePlace: every move of either finger places both regions again."""
    if not isinstance(event, Touch):
        return two_touch_rule(ctx, rec, event, rec.first, rec.second)
    if event.id != rec.first and event.id != rec.second:
        return rec, [], None
    return rec, place_regions(ctx, rec.first, rec.second), None


def place_regions(ctx: Context, first: int, second: int) -> Output:
    """Both selection regions (boxes or spheres, as the scene selects) to where the two
    fingers' rays meet the cutting planes."""
    scene, proj = ctx.scene, ctx.proj
    planes = scene.planes or scene.bounds.center  # never None after Scene.__post_init__
    centers = []
    for ident in (first, second):
        t = ctx.touches[ident]
        origin, direction = proj.ray(t.u, t.v)
        centers.append(ray_planes(origin, direction, planes, scene.bounds))
    if all(c is None for c in centers):
        return []
    place = PlaceSpheres if scene.selection == "spheres" else PlaceBoxes
    return [place(tuple(centers))]
