#!/usr/bin/env python3
"""Generate the bundled touch logs ``recordings/*.jsonl`` and ``recordings/README.md``.

    python tools/make_recordings.py [--out DIR]

Every log is a synthetic SMART Board session (1920 x 1080 px, 1150 x 650 mm, two contacts,
200 Hz samples, fingers at 100-400 mm/s on minimum-jerk paths with a 0.2 mm tremor), and
carries in its header, under ``"expect"``, the outcome it must produce.  The expectations are
derived *here*, from the geometry each log was drawn with and the documented model (docs/architecture.md,
the Settings defaults, the camera model in ``touchframe/camera.py``'s docstring) — never by
running the core and copying what it printed.  ``tests/test_recordings.py`` replays every log
and checks it; the checking language is described in ``recordings/README.md`` (written by
this script, see ``LANGUAGE``).

The output is deterministic: no clock, no unseeded randomness, so regenerating gives the same
bytes (a test checks that).  Only ``touchframe.touchlog`` (the writer), ``Surface`` and
``Contact`` are used from the package.
"""

from __future__ import annotations

import argparse
import json
import math
import random
from collections.abc import Callable
from pathlib import Path
from typing import Any

from touchframe.events import DOWN, MOVE, UP, Contact
from touchframe.touch_surface import Surface
from touchframe.touchlog import make_header, write_touchlog

ROOT = Path(__file__).resolve().parents[1]
GENERATOR = "tools/make_recordings.py"

# --- the documented model (docs/architecture.md, Settings defaults, camera.py docstring) --------
RATE_HZ = 200
BORDER_MM = 50.0          # Settings.border_mm
BAND_MM = 25.0            # frame touches land in the middle of the band
PEAK_SPEED = 250.0        # mm/s at the middle of a minimum-jerk move (hands: ~100-400 mm/s)
TREMOR_MM = 0.2           # per-axis amplitude of a finger's tremor (below jitter_mm = 1)
FINGER_TOL_MM = 2.5       # dejitter quantum (1 mm) + tremor + margin, in finger travel
ZOOM_DOUBLING_MM = 150.0  # Settings.zoom_doubling_mm
TRACKBALL_RADIUS = 0.9    # Settings.trackball_radius (fraction of half the shorter view side)
PLANE_AXIS_MIN_DEG = 15.0
PLANE_SEPARATION_DEG = 20.0
BOX_HEADON_DEG = 20.0
FOV_DEG = 30.0
MNI = ((-90.0, 90.0), (-126.0, 90.0), (-72.0, 108.0))  # default scene bounds (RAS+ mm)
CENTER = tuple(0.5 * (lo + hi) for lo, hi in MNI)
RADIUS = 0.5 * math.sqrt(sum((hi - lo) ** 2 for lo, hi in MNI))
DISTANCE = RADIUS / math.sin(math.radians(FOV_DEG / 2))
BOX_SIZE = 20.0
DEFAULT_BOXES = ((CENTER[0] - 25.0, CENTER[1], CENTER[2]), (CENTER[0] + 25.0, CENTER[1], CENTER[2]))
SPHERE_RADIUS = 10.0      # touchframe.scene.DEFAULT_SPHERE_RADIUS: the spheres start where the boxes do
CAMERA = "camera"  # touchframe.crowd.CAMERA: what a camera gesture holds
DEVICE = {"kind": "smartboard", "name": "SMART Board (DViT, two cameras)", "max_contacts": 2}

Vec = tuple[float, ...]


def mm_per_unit(zoom: float = 1.0) -> float:
    """World mm per view unit in the plane through the scene centre (camera.py docstring)."""
    return DISTANCE * math.tan(math.radians(FOV_DEG / 2)) / zoom


# --- quaternions and vectors (written out again here, on purpose) ------------------------------
def q_axis(axis: Vec, angle: float) -> Vec:
    n = math.sqrt(sum(a * a for a in axis))
    s = math.sin(angle / 2) / n
    return (math.cos(angle / 2), axis[0] * s, axis[1] * s, axis[2] * s)


def q_mul(a: Vec, b: Vec) -> Vec:
    aw, ax, ay, az = a
    bw, bx, by, bz = b
    return (aw * bw - ax * bx - ay * by - az * bz, aw * bx + ax * bw + ay * bz - az * by,
            aw * by - ax * bz + ay * bw + az * bx, aw * bz + ax * by - ay * bx + az * bw)


def q_rot(q: Vec, v: Vec) -> Vec:
    _, x, y, z = q_mul(q_mul(q, (0.0, *v)), (q[0], -q[1], -q[2], -q[3]))
    return (x, y, z)


def q_inv(q: Vec) -> Vec:
    return (q[0], -q[1], -q[2], -q[3])


def cross(a: Vec, b: Vec) -> Vec:
    return (a[1] * b[2] - a[2] * b[1], a[2] * b[0] - a[0] * b[2], a[0] * b[1] - a[1] * b[0])


def dot(a: Vec, b: Vec) -> float:
    return sum(x * y for x, y in zip(a, b, strict=True))


def q_between(a: Vec, b: Vec) -> Vec:
    """The rotation taking direction a to direction b (about a x b)."""
    axis = cross(a, b)
    return q_axis(axis, math.atan2(math.sqrt(dot(axis, axis)), dot(a, b)))


def angle_2d(a: Vec, b: Vec) -> float:
    """Counter-clockwise angle from 2-D vector a to b (view units, y up)."""
    return math.atan2(a[0] * b[1] - a[1] * b[0], a[0] * b[0] + a[1] * b[1])


IDENTITY = (1.0, 0.0, 0.0, 0.0)


# --- the board and the view ---------------------------------------------------------------------
class Board:
    """A surface in millimetres; view units (camera.py): u = (2x-1)*aspect, v = 1-2y."""

    def __init__(self, width_px: int, height_px: int, width_mm: float, height_mm: float,
                 device: dict[str, Any] = DEVICE) -> None:
        self.surface = Surface(width_px, height_px, width_mm, height_mm)
        self.device = device
        self.w, self.h = width_mm, height_mm
        self.unit = height_mm / 2  # surface mm per view unit
        self.aspect = width_mm / height_mm

    def uv(self, x: float, y: float) -> tuple[float, float]:
        return (x - self.w / 2) / self.unit, (self.h / 2 - y) / self.unit

    def xy(self, u: float, v: float) -> tuple[float, float]:
        return self.w / 2 + u * self.unit, self.h / 2 - v * self.unit

    def world_per_finger_mm(self, zoom: float = 1.0) -> float:
        return mm_per_unit(zoom) / self.unit

    # frame touch points, in the middle of the band
    def top(self, x: float) -> tuple[float, float]:
        return x, BAND_MM

    def bottom(self, x: float) -> tuple[float, float]:
        return x, self.h - BAND_MM

    def left(self, y: float) -> tuple[float, float]:
        return BAND_MM, y

    def right(self, y: float) -> tuple[float, float]:
        return self.w - BAND_MM, y


SMART = Board(1920, 1080, 1150.0, 650.0)


class View:
    """The expected camera and scene, kept by the generator as it draws a session."""

    def __init__(self, board: Board) -> None:
        self.board = board
        self.rot = IDENTITY
        self.pan = (0.0, 0.0)
        self.zoom = 1.0
        self.planes = list(CENTER)
        self.boxes = [list(c) for c in DEFAULT_BOXES]
        self.spheres = [list(c) for c in DEFAULT_BOXES]
        self.radii = [SPHERE_RADIUS, SPHERE_RADIUS]
        self.selection = False
        self.shape = "boxes"
        """The selection regions (the log header's ``selection``): boxes or spheres."""

    @property
    def mpu(self) -> float:
        return mm_per_unit(self.zoom)

    def k(self) -> float:
        """World mm in the centre plane per mm of finger travel."""
        return self.mpu / self.board.unit

    def to_screen(self, p: Vec) -> tuple[float, float]:
        """view = R(p - c) + (pan, -D); u, v = f * view.xy / -view.z."""
        x, y, z = q_rot(self.rot, tuple(a - b for a, b in zip(p, CENTER, strict=True)))
        f = self.zoom / math.tan(math.radians(FOV_DEG / 2))
        depth = DISTANCE - z
        return self.board.xy(f * (x + self.pan[0]) / depth, f * (y + self.pan[1]) / depth)

    def ray(self, x: float, y: float) -> tuple[Vec, Vec]:
        u, v = self.board.uv(x, y)
        f = self.zoom / math.tan(math.radians(FOV_DEG / 2))
        inv = q_inv(self.rot)
        eye = q_rot(inv, (-self.pan[0], -self.pan[1], DISTANCE))
        eye = tuple(a + b for a, b in zip(eye, CENTER, strict=True))
        d = q_rot(inv, (u / f, v / f, -1.0))
        n = math.sqrt(dot(d, d))
        return eye, tuple(c / n for c in d)

    def pick(self, x: float, y: float) -> tuple[int, int, int] | None:
        """(box, axis, sign) of the box face a touch at (x, y) mm lands on (slab test)."""
        eye, d = self.ray(x, y)
        best = None
        for index, c in enumerate(self.boxes):
            t_in, t_out, face = -math.inf, math.inf, None
            for i in range(3):
                lo, hi = c[i] - BOX_SIZE / 2, c[i] + BOX_SIZE / 2
                if abs(d[i]) < 1e-12:
                    if not lo <= eye[i] <= hi:
                        break
                    continue
                t0, t1 = (lo - eye[i]) / d[i], (hi - eye[i]) / d[i]
                sign = -1 if d[i] > 0 else 1  # entering the min face when moving up the axis
                if t0 > t1:
                    t0, t1 = t1, t0
                if t0 > t_in:
                    t_in, face = t0, (index, i, sign)
                t_out = min(t_out, t1)
            else:
                if t_in <= t_out and t_in > 0 and (best is None or t_in < best[0]):
                    best = (t_in, face)
        return best[1] if best else None

    def pick_sphere(self, x: float, y: float) -> int | None:
        """The sphere a touch at (x, y) mm lands on: the nearest whose surface the ray enters."""
        eye, d = self.ray(x, y)
        best = None
        for index, (c, r) in enumerate(zip(self.spheres, self.radii, strict=True)):
            w = tuple(a - b for a, b in zip(c, eye, strict=True))
            along = dot(w, d)
            disc = along * along - (dot(w, w) - r * r)
            if disc >= 0 and along - math.sqrt(disc) > 0:
                t = along - math.sqrt(disc)
                if best is None or t < best[0]:
                    best = (t, index)
        return best[1] if best else None

    def depth(self, p: Vec) -> float:
        """Distance of p in front of the eye along the view axis (camera.py docstring)."""
        return DISTANCE - q_rot(self.rot, tuple(a - b for a, b in zip(p, CENTER, strict=True)))[2]

    def world_per_finger_mm_at(self, p: Vec) -> float:
        """World mm per mm of finger travel in the plane parallel to the view through p: the
        view's mm per unit scales with the depth (f = zoom / tan(fov/2))."""
        return self.depth(p) * math.tan(math.radians(FOV_DEG / 2)) / self.zoom / self.board.unit

    def view_move(self, p: Vec, dx: float, dy: float) -> Vec:
        """p moved by a finger travel (dx, dy) surface mm (y down), parallel to the view plane."""
        k = self.world_per_finger_mm_at(p)
        d = q_rot(q_inv(self.rot), (dx * k, -dy * k, 0.0))
        return tuple(a + b for a, b in zip(p, d, strict=True))

    def plane_hit(self, x: float, y: float) -> Vec | None:
        """Nearest point in front of the eye where the touch's ray meets a cutting plane (each
        plane a rectangle spanning the bounds)."""
        eye, d = self.ray(x, y)
        best_t, best = math.inf, None
        for i in range(3):
            if abs(d[i]) < 1e-12:
                continue
            t = (self.planes[i] - eye[i]) / d[i]
            p = tuple(self.planes[i] if k == i else eye[k] + t * d[k] for k in range(3))
            inside = all(lo - 1e-6 <= p[k] <= hi + 1e-6 for k, (lo, hi) in enumerate(MNI))
            if 0 < t < best_t and inside:
                best_t, best = t, p
        return best

    def plane_lines(self) -> list[tuple[str, float, float, bool]]:
        """Screen line of each plane axis and whether it can be chosen (docs/architecture.md rules)."""
        lines = [q_rot(self.rot, axis)[:2] for axis in ((1, 0, 0), (0, 1, 0), (0, 0, 1))]
        lengths = [math.hypot(*line) for line in lines]
        enabled = [n >= math.sin(math.radians(PLANE_AXIS_MIN_DEG)) for n in lengths]
        for i in range(3):
            for j in range(i + 1, 3):
                if enabled[i] and enabled[j]:
                    c = abs(dot(lines[i], lines[j])) / (lengths[i] * lengths[j])
                    if c > math.cos(math.radians(PLANE_SEPARATION_DEG)):
                        enabled[i if lengths[i] < lengths[j] else j] = False
        return [(a, *line, on) for a, line, on in zip("xyz", lines, enabled, strict=True)]

    def chosen_plane(self, dx: float, dy: float) -> tuple[str, float, float]:
        """The enabled axis best aligned with a finger travel (dx, dy) in surface mm."""
        du, dv = dx / self.board.unit, -dy / self.board.unit
        best = max((line for line in self.plane_lines() if line[3]),
                   key=lambda line: abs(du * line[1] + dv * line[2]) / math.hypot(*line[1:3]))
        return best[:3]

    def trackball(self, x0: float, y0: float, x1: float, y1: float) -> None:
        """A straight trackball drag through the screen centre: every point lies on one great
        circle of Bell's sphere/sheet, so the rotation is the one taking the first trackball
        point to the last."""
        a, b = self.board.uv(x0, y0), self.board.uv(x1, y1)
        assert abs(a[0] * b[1] - a[1] * b[0]) < 1e-9 or math.hypot(*a) < 1e-9, "not via the centre"
        self.rot = q_mul(q_between(self._ball(*a), self._ball(*b)), self.rot)

    def _ball(self, u: float, v: float) -> Vec:
        r = TRACKBALL_RADIUS * min(1.0, self.board.aspect)
        d2 = u * u + v * v
        z = math.sqrt(r * r - d2) if d2 <= r * r / 2 else r * r / (2 * math.sqrt(d2))
        return (u, v, z)

    def rotate_z(self, angle: float) -> None:
        self.rot = q_mul(q_axis((0.0, 0.0, 1.0), angle), self.rot)


# --- fingers and recordings ---------------------------------------------------------------------
def ticks(seconds: float) -> int:
    return round(seconds * RATE_HZ)


def min_jerk(s: float) -> float:
    return s * s * s * (10.0 - 15.0 * s + 6.0 * s * s)


class Finger:
    """One finger's path: segments on the 200 Hz tick grid, then a lift.

    ``hold`` and ``move`` append; ``gap`` makes the board lose the finger for a while (it keeps
    moving and comes back with a new device id); ``swap_ids`` is the two-camera id swap.
    """

    def __init__(self, rec: Recording, t: float, x: float, y: float, ident: int | None,
                 tremor: bool) -> None:
        self.rec = rec
        self.order = len(rec.fingers)
        self.k0 = self.k = ticks(t)
        self.x, self.y = x, y
        self.segs: list[tuple[int, int, Callable[[float], tuple[float, float]]]] = []
        self.k_up: int | None = None
        self.ids: list[tuple[int, int | None]] = [(self.k0, ident)]
        self.gaps: list[tuple[int, int]] = []
        self.tremor = tremor
        self.override: dict[int, tuple[float, float]] | None = None

    @property
    def t(self) -> float:
        return self.k / RATE_HZ

    def hold(self, seconds: float) -> Finger:
        x, y, n = self.x, self.y, ticks(seconds)
        self.segs.append((self.k, self.k + n, lambda s: (x, y)))
        self.k += n
        return self

    def move(self, dx: float, dy: float, speed: float = PEAK_SPEED) -> Finger:
        x0, y0 = self.x, self.y
        n = max(1, math.ceil(1.875 * math.hypot(dx, dy) / speed * RATE_HZ))
        self.segs.append((self.k, self.k + n,
                          lambda s: (x0 + dx * min_jerk(s), y0 + dy * min_jerk(s))))
        self.k += n
        self.x, self.y = x0 + dx, y0 + dy
        return self

    def follow(self, seconds: float, path: Callable[[float], tuple[float, float]]) -> Finger:
        """Any path p(s), s in [0, 1] on a minimum-jerk clock, starting where the finger is."""
        n = ticks(seconds)
        self.segs.append((self.k, self.k + n, lambda s: path(min_jerk(s))))
        self.k += n
        self.x, self.y = path(1.0)
        return self

    def gap(self, at: float, seconds: float, new_id: int) -> Finger:
        ka = ticks(at)
        self.gaps.append((ka, ka + ticks(seconds)))
        self.ids.append((ka + ticks(seconds), new_id))
        return self

    def swap_ids(self, other: Finger, at: float) -> Finger:
        k = ticks(at)
        mine, theirs = self.id_at(k), other.id_at(k)
        self.ids.append((k, theirs))
        other.ids.append((k, mine))
        return self

    def lift(self) -> Finger:
        self.k_up = self.k
        return self

    def id_at(self, k: int) -> int:
        ident = None
        for since, value in self.ids:
            if since <= k:
                ident = value
        assert ident is not None, "finger id used before allocation"
        return ident

    def position(self, k: int) -> tuple[float, float]:
        if self.override is not None:
            return self.override[k]
        x, y = self.segs[-1][2](1.0) if self.segs else (self.x, self.y)
        for ks, ke, f in self.segs:
            if ks <= k <= ke:
                x, y = f((k - ks) / (ke - ks) if ke > ks else 1.0)
                break
        if self.tremor:
            t, phase = k / RATE_HZ, 1.7 * (self.order + 1)
            x += TREMOR_MM * math.sin(2 * math.pi * 7.3 * t + phase)
            y += TREMOR_MM * math.sin(2 * math.pi * 5.1 * t + 2 * phase)
        return x, y

    def samples(self) -> list[tuple[int, int, str, float, float]]:
        assert self.k_up is not None, "finger never lifted"
        out = []
        starts = {self.k0} | {b for _, b in self.gaps}
        ends = {self.k_up} | {a for a, _ in self.gaps}
        for k in range(self.k0, self.k_up + 1):
            if any(a < k < b for a, b in self.gaps):
                continue
            kind = UP if k in ends else DOWN if k in starts else MOVE
            out.append((k, self.id_at(k), kind, *self.position(k)))
        return out


class Recording:
    def __init__(self, name: str, title: str, board: Board = SMART) -> None:
        self.name = name
        self.title = title
        self.board = board
        self.view = View(board)
        self.fingers: list[Finger] = []
        self.path: list[str] = []
        self.commands: set[str] = set()
        self.present: list[dict[str, Any]] = []
        self.absent: list[dict[str, Any]] = []
        self.checks: list[list[Any]] = []
        self.stats: dict[str, int] = {}
        self.person: int | None = None
        """Whose gestures ``expect`` describes, on a wall several people share (user numbers
        count people in the order of their first touch); None: one person, one path."""
        self.users: dict[int, dict[str, Any]] = {}
        self.camera: dict[str, Any] | None = None
        """The start camera the header records (``start_from``); None: ``Camera()``."""

    def header_extra(self) -> dict[str, Any]:
        """Header keys besides the expectation: ``selection`` for a log made with spheres (the
        replay takes the scene's selection shape from it), ``camera`` for one that starts from
        another view than ``Camera()`` (every replay starts from it)."""
        extra: dict[str, Any] = {"selection": self.view.shape} if self.view.shape != "boxes" else {}
        return extra if self.camera is None else {**extra, "camera": self.camera}

    def start_from(self, rotation: Vec, pan: tuple[float, float], zoom: float) -> None:
        """Draw the session from this start camera, and record it in the header."""
        self.view.rot, self.view.pan, self.view.zoom = rotation, pan, zoom
        self.camera = _clean({"rotation": list(rotation), "pan": list(pan), "zoom": zoom})

    def finger(self, t: float, x: float, y: float, ident: int | None = None,
               tremor: bool = True) -> Finger:
        f = Finger(self, t, x, y, ident, tremor)
        self.fingers.append(f)
        return f

    def expect(self, *states: str, commands: tuple[str, ...] = ()) -> None:
        self.commands.update(commands)
        if self.person is None:
            self.path.extend(states)
            return
        user = self.users.setdefault(self.person, {"path": [], "commands": set(),
                                                   "selection_mode": False})
        user["path"].extend(states)
        user["commands"].update(commands)

    def by(self, user: int) -> Recording:
        """This recording, with ``user`` the person whose gestures come next."""
        self.person = user
        return self

    def refused(self, to: str, thing: str, holder: int) -> None:
        """The current person's gesture into ``to`` needed ``thing``, held by ``holder``."""
        self.present.append({"to": to, "user": self.person, "refused": thing, "held_by": holder})

    def check(self, quantity: str, op: str, *args: Any) -> None:
        self.checks.append([quantity, op, *(_clean(a) for a in args)])

    def _allocate_ids(self) -> None:
        """Unassigned device ids: the lowest id not held by an overlapping finger (boards reuse
        their ids after an up)."""
        for f in sorted(self.fingers, key=lambda f: f.k0):
            if f.ids[0][1] is not None:
                continue
            busy = {g.ids[0][1] for g in self.fingers
                    if g is not f and g.ids[0][1] is not None and g.k0 <= f.k0 <= g.k_up}
            f.ids[0] = (f.k0, min(i for i in range(1, 33) if i not in busy))

    def contacts(self) -> list[Contact]:
        self._allocate_ids()
        rows = []
        for f in self.fingers:
            rows.extend((k, f.order, ident, kind, x, y) for k, ident, kind, x, y in f.samples())
        rows.sort(key=lambda r: (r[0], r[1]))
        w, h = self.board.w, self.board.h
        return [Contact(round(k / RATE_HZ, 6), ident, kind,
                        min(max(round(x / w, 6), 0.0), 1.0), min(max(round(y / h, 6), 0.0), 1.0))
                for k, _, ident, kind, x, y in rows]

    def expect_json(self) -> dict[str, Any]:
        out: dict[str, Any] = {"path": self.path} if not self.users else {}
        out["commands"] = sorted(self.commands)
        if self.users:
            out["users"] = {str(u): {**user, "commands": sorted(user["commands"])}
                            for u, user in sorted(self.users.items())}
        if self.present:
            out["present"] = self.present
        if self.absent:
            out["absent"] = self.absent
        if self.stats:
            out["stats"] = self.stats
        if self.checks:
            out["checks"] = self.checks
        return out


def _clean(value: Any) -> Any:
    """JSON-friendly, rounded expectation values (tolerances are far above 1e-6)."""
    if isinstance(value, float):
        return round(value, 6)
    if isinstance(value, list | tuple):
        return [_clean(v) for v in value]
    if isinstance(value, dict):
        return {k: _clean(v) for k, v in value.items()}
    return value


# --- expectation helpers -----------------------------------------------------------------------
def expect_pan(rec: Recording, zoom_at_gesture: float = 1.0) -> None:
    k = rec.board.world_per_finger_mm(zoom_at_gesture)
    rec.check("final.camera.pan", "approx", list(rec.view.pan), FINGER_TOL_MM * k)


def expect_rotation(rec: Recording, tol_deg: float = 0.5) -> None:
    rec.check("final.camera.rotation", "rotation_deg", list(rec.view.rot), tol_deg)


def expect_zoom(rec: Recording) -> None:
    z = rec.view.zoom
    rec.check("final.camera.zoom", "approx", z, z * (2 ** (2 * FINGER_TOL_MM / ZOOM_DOUBLING_MM) - 1))


def expect_planes(rec: Recording, moved: str, k: float) -> None:
    for i, axis in enumerate("xyz"):
        if axis == moved:
            rec.check(f"final.planes.{axis}", "approx", rec.view.planes[i], FINGER_TOL_MM * k)
        else:
            rec.check(f"final.planes.{axis}", "==", rec.view.planes[i])
    rec.present.append({"command": "move_plane", "axis": moved})
    rec.absent.extend({"command": "move_plane", "axis": a} for a in "xyz" if a != moved)


def do_translate(rec: Recording, t: float, start: tuple[float, float], dx: float, dy: float,
                 tremor: bool = True) -> float:
    """Edge touch, a pause, a drag across the edge: pan follows the finger from its start."""
    f = rec.finger(t, *start, tremor=tremor).hold(0.15).move(dx, dy).hold(0.1).lift()
    k = rec.view.k()
    rec.view.pan = (rec.view.pan[0] + dx * k, rec.view.pan[1] - dy * k)
    rec.expect("Border", "Translate", "Idle", commands=("pan",))
    return f.t


def do_rotate_z(rec: Recording, t: float, start: tuple[float, float], dx: float, dy: float) -> float:
    f = rec.finger(t, *start).hold(0.15).move(dx, dy).hold(0.1).lift()
    b = rec.board
    rec.view.rotate_z(angle_2d(b.uv(*start), b.uv(start[0] + dx, start[1] + dy)))
    rec.expect("Border", "RotateZ", "Idle", commands=("rotate_z",))
    return f.t


def do_zoom(rec: Recording, t: float, corner: str, moves: list[tuple[float, float]],
            start: tuple[float, float] | None = None, tremor: bool = True) -> float:
    b = rec.board
    sx = 1.0 if corner.endswith("left") else -1.0
    sy = 1.0 if corner.startswith("top") else -1.0
    if start is None:
        start = (BAND_MM if sx > 0 else b.w - BAND_MM, BAND_MM if sy > 0 else b.h - BAND_MM)
    f = rec.finger(t, *start, tremor=tremor).hold(0.15)
    progress = 0.0
    for dx, dy in moves:
        f.move(dx, dy)
        progress += sx * dx + sy * dy  # signed Manhattan travel towards the centre
    f.hold(0.1).lift()
    rec.view.zoom *= 2.0 ** (sy * progress / ZOOM_DOUBLING_MM)  # top corners in, bottom out
    rec.expect("Zoom", "Idle", commands=("zoom",))
    return f.t


def do_trackball(rec: Recording, t: float, start: tuple[float, float], dx: float, dy: float) -> float:
    f = rec.finger(t, *start).hold(0.1).move(dx, dy).hold(0.1).lift()
    rec.view.trackball(*start, start[0] + dx, start[1] + dy)
    rec.expect(_inside_state(rec, *start), "Idle", commands=("rotate",))
    return f.t


def _inside_state(rec: Recording, x: float, y: float) -> str:
    view = rec.view
    if view.selection and view.shape == "spheres":
        return "SphereDrag" if view.pick_sphere(x, y) is not None else "Trackball"
    return "BoxDrag" if view.selection and view.pick(x, y) else "Trackball"


def do_double_tap(rec: Recording, t: float, x: float, y: float) -> float:
    """Two 90 ms taps 150 ms apart, 3 mm from each other: one toggle_selection."""
    for dx in (0.0, 3.0):
        rec.expect(_inside_state(rec, x + dx, y), "Idle")
        f = rec.finger(t, x + dx, y).hold(0.09).lift()
        t = f.t + 0.15
    rec.view.selection = not rec.view.selection
    rec.expect(commands=("toggle_selection",))
    return f.t


def do_plane_drag(rec: Recording, t: float, edge_point: tuple[float, float],
                  second: tuple[float, float], dx: float, dy: float,
                  lift: str = "second") -> tuple[float, Finger]:
    """First finger still on an edge, second inside drags (dx, dy) mm: the plane best aligned
    with the drag moves so that its line follows the finger's component along it.  ``lift``:
    which finger lifts first ("second", "first"), or "second only" (the edge finger stays
    down, back in Border, for the caller to go on with)."""
    first = rec.finger(t, *edge_point)
    sec = rec.finger(t + 0.4, *second).hold(0.15).move(dx, dy).hold(0.1)
    axis, lu, lv = rec.view.chosen_plane(dx, dy)
    du, dv = dx / rec.board.unit, -dy / rec.board.unit
    i = "xyz".index(axis)
    rec.view.planes[i] += (du * lu + dv * lv) / (lu * lu + lv * lv) * rec.view.mpu
    assert MNI[i][0] < rec.view.planes[i] < MNI[i][1], "plane drag runs into the bounds"
    rec.expect("Border", "PlaneChoose", "PlaneDrag", commands=("move_plane",))
    if lift.startswith("second"):
        sec.lift()
        first.hold(sec.t - first.t + 0.4)
        rec.expect("Border")
        if lift == "second":
            first.lift()
            rec.expect("Idle")
    else:
        first.hold(sec.t - first.t).lift()
        sec.hold(0.4).lift()
        rec.expect(_inside_state(rec, sec.x, sec.y), "Idle")
    return max(first.t, sec.t), first


# --- the logs ----------------------------------------------------------------------------------
RECORDINGS: list[tuple[str, str, Board, Callable[[Recording], None]]] = []


def recording(name: str, title: str, board: Board = SMART
              ) -> Callable[[Callable[[Recording], None]], Callable[[Recording], None]]:
    def register(fn: Callable[[Recording], None]) -> Callable[[Recording], None]:
        RECORDINGS.append((name, title, board, fn))
        return fn
    return register


def _translate_log(edge: str, start: tuple[float, float], dx: float, dy: float) -> None:
    @recording(f"translate_{edge}", f"One finger on the {edge} edge drags {math.hypot(dx, dy):.0f} mm "
               "mostly across it: Translate; the pan follows the finger from where it went down.")
    def make(rec: Recording) -> None:
        do_translate(rec, 0.2, start, dx, dy)
        expect_pan(rec)


_translate_log("top", SMART.top(560), 30, 120)
_translate_log("bottom", SMART.bottom(600), -40, -130)
_translate_log("left", SMART.left(300), 140, 25)
_translate_log("right", SMART.right(350), -120, -35)


def _rotate_log(edge: str, start: tuple[float, float], dx: float, dy: float) -> None:
    @recording(f"rotatez_{edge}", f"One finger on the {edge} edge slides {math.hypot(dx, dy):.0f} mm "
               "along it: RotateZ by the finger's angle change around the screen centre.")
    def make(rec: Recording) -> None:
        do_rotate_z(rec, 0.2, start, dx, dy)
        expect_rotation(rec)
        rec.absent.append({"to": "Translate"})


_rotate_log("top", SMART.top(475), 200, 4)
_rotate_log("right", SMART.right(450), -3, -220)
_rotate_log("bottom", SMART.bottom(450), 220, 3)
_rotate_log("left", SMART.left(200), 4, 240)


def _zoom_log(corner: str, moves: list[tuple[float, float]], what: str) -> None:
    @recording(f"zoom_{corner.replace('-', '_')}", f"One finger in the {corner} corner {what}.")
    def make(rec: Recording) -> None:
        do_zoom(rec, 0.2, corner, moves)
        expect_zoom(rec)


_zoom_log("top-left", [(75, 75)], "moves 75 + 75 mm towards the centre: zoom in 2x")
_zoom_log("top-right", [(-120, 105)], "moves 120 + 105 mm towards the centre: zoom in 2^1.5x")
_zoom_log("bottom-left", [(100, -50)], "moves 100 + 50 mm towards the centre: zoom out to 0.5x")
_zoom_log("bottom-right", [(-60, -90), (30, 0)],
          "moves 150 mm towards the centre, then 30 mm back: zoom out to 2^-0.8x")


@recording("trackball", "One finger inside drags 325 mm straight through the centre: the virtual "
           "trackball turns the view 2*asin(0.5/0.9) = 67.5 deg about the screen's vertical axis.")
def _trackball(rec: Recording) -> None:
    do_trackball(rec, 0.2, (575 - 162.5, 325), 325, 0)
    expect_rotation(rec)


@recording("trackball_sheet", "A trackball drag far outside the sphere (120 -> 315 mm from the left, "
           "on Bell's hyperbolic sheet): a finite, smooth rotation of about 20.6 deg.")
def _trackball_sheet(rec: Recording) -> None:
    do_trackball(rec, 0.2, (120, 325), 195, 0)
    expect_rotation(rec)


@recording("plane_x", "Left-edge finger holds, a second finger inside drags 110 mm right: the x "
           "plane moves 110 mm * mm_per_unit / 325 mm; lifting the second goes back to Border.")
def _plane_x(rec: Recording) -> None:
    k = rec.view.k()
    do_plane_drag(rec, 0.2, SMART.left(300), (600, 380), 110, 6)
    expect_planes(rec, "x", k)


@recording("plane_y", "Bottom-edge finger holds, a second finger drags 100 mm up: the y plane "
           "moves up; the edge finger lifts first, so the second carries on as a Trackball.")
def _plane_y(rec: Recording) -> None:
    k = rec.view.k()
    do_plane_drag(rec, 0.2, SMART.bottom(700), (450, 400), 5, -100, lift="first")
    expect_planes(rec, "y", k)


@recording("plane_z_after_tilt", "The z plane is parallel to the start view, so first a diagonal "
           "trackball drag tilts the view 40 deg; then top edge + a 60 mm drag up-left along the "
           "z line moves the z plane down by 60 mm * mpu / (325 mm * sin 40).")
def _plane_z(rec: Recording) -> None:
    # from -h to +h along the screen diagonal (down-right), h = r sin 20: 2 asin(h/r) = 40 deg
    d = SMART.unit * TRACKBALL_RADIUS * math.sin(math.radians(20)) / math.sqrt(2)
    t = do_trackball(rec, 0.2, (575 - d, 325 - d), 2 * d, 2 * d)
    axis, _, _ = rec.view.chosen_plane(-42.43, -42.43)
    assert axis == "z", axis
    k = rec.view.k()
    do_plane_drag(rec, t + 0.6, SMART.top(575), (700, 420), -42.43, -42.43)
    expect_planes(rec, "z", k / math.sin(math.radians(40)))
    expect_rotation(rec)


@recording("plane_z_disabled", "From the start view the z axis points at the user: its line is not "
           "offered, so a second finger moving down-right (35 deg below horizontal) picks x, "
           "never z.")
def _plane_z_disabled(rec: Recording) -> None:
    assert not rec.view.plane_lines()[2][3]
    k = rec.view.k()
    do_plane_drag(rec, 0.2, SMART.top(575), (600, 380), 70, 49)
    expect_planes(rec, "x", k)


@recording("back_planechoose_to_translate", "Backward transition: edge + inside -> PlaneChoose; "
           "the second finger lifts before choosing -> Border; the edge finger then moves across "
           "its edge -> Translate.")
def _back_planechoose(rec: Recording) -> None:
    first = rec.finger(0.2, *SMART.left(350))
    sec = rec.finger(0.6, 640, 300).hold(0.3).lift()
    first.hold(sec.t + 0.4 - first.t).move(120, -10).hold(0.1).lift()
    rec.expect("Border", "PlaneChoose", "Border", "Translate", "Idle", commands=("pan",))
    rec.view.pan = (120 * rec.view.k(), 10 * rec.view.k())
    expect_pan(rec)


@recording("back_planedrag_to_rotatez", "Backward transition: a y-plane drag, the second finger "
           "lifts -> Border; the top-edge finger then slides along its edge -> RotateZ.")
def _back_planedrag(rec: Recording) -> None:
    _, first = do_plane_drag(rec, 0.2, SMART.top(500), (650, 420), 0, -90, lift="second only")
    start = (first.x, first.y)
    first.move(180, 3).hold(0.1).lift()
    rec.view.rotate_z(angle_2d(SMART.uv(*start), SMART.uv(start[0] + 180, start[1] + 3)))
    rec.expect("RotateZ", "Idle", commands=("rotate_z",))
    expect_planes(rec, "y", rec.view.k())
    expect_rotation(rec)


@recording("back_invalid_to_translate", "Backward transition: left edge + right edge -> Invalid; the "
           "left finger lifts -> the right one is re-classified -> Border; it moves across its "
           "edge -> Translate.")
def _back_invalid(rec: Recording) -> None:
    first = rec.finger(0.2, *SMART.left(300))
    sec = rec.finger(0.6, *SMART.right(380)).hold(0.5)
    first.hold(sec.t - first.t).lift()
    sec.hold(0.4).move(-130, 10).hold(0.1).lift()
    rec.expect("Border", "Invalid", "Border", "Translate", "Idle", commands=("pan",))
    rec.view.pan = (-130 * rec.view.k(), -10 * rec.view.k())
    expect_pan(rec)


@recording("invalid_trackball_plus_frame", "Invalid: a trackball finger holds, a second touches the "
           "bottom edge and slides (inert); it lifts -> the first is a Trackball again and turns "
           "the view.")
def _invalid(rec: Recording) -> None:
    first = rec.finger(0.2, 525, 325)
    sec = rec.finger(0.6, *SMART.bottom(800)).hold(0.3).move(30, 0).hold(0.1).lift()
    first.hold(sec.t + 0.4 - first.t).move(100, 0).hold(0.1).lift()
    rec.view.trackball(525, 325, 625, 325)
    rec.expect("Trackball", "Invalid", "Trackball", "Idle", commands=("rotate",))
    expect_rotation(rec)


@recording("double_tap_on_off", "Two double taps inside: selection mode on, then off again.")
def _double_tap(rec: Recording) -> None:
    t = do_double_tap(rec, 0.3, 700, 250)
    do_double_tap(rec, t + 0.8, 700, 250)
    rec.check("count.toggle_selection", "==", 2)
    rec.check("final.selection_mode", "==", False)


@recording("taps_too_slow", "Two taps 500 ms apart (double_tap_gap_s is 350 ms): two single taps, "
           "no toggle.")
def _slow_taps(rec: Recording) -> None:
    for t in (0.3, 0.3 + 0.09 + 0.5):
        rec.finger(t, 700, 250).hold(0.09).lift()
        rec.expect("Trackball", "Idle")
    rec.check("final.selection_mode", "==", False)


@recording("box_place", "Double tap (selection on), then two fingers inside: both boxes jump to "
           "where the fingers' rays meet the cutting planes and follow the second finger; when the "
           "first lifts, the second is on box 2 -> BoxDrag.")
def _box_place(rec: Recording) -> None:
    view = rec.view
    t = do_double_tap(rec, 0.3, 700, 250)
    p1 = view.to_screen((-55.0, 20.0, CENTER[2]))
    p2 = view.to_screen((50.0, -75.0, CENTER[2]))
    assert view.pick(*p1) is None
    first = rec.finger(t + 0.6, *p1)
    sec = rec.finger(t + 1.0, *p2).hold(0.3).move(-30, -25).hold(0.2)
    rec.expect(_inside_state(rec, *p1), "BoxPlace")
    view.boxes = [list(view.plane_hit(*p1)), list(view.plane_hit(sec.x, sec.y))]
    first.hold(sec.t - first.t).lift()
    sec.hold(0.4).lift()
    rec.expect(_inside_state(rec, sec.x, sec.y), "Idle", commands=("place_boxes",))
    tol = FINGER_TOL_MM * view.k()
    for i in range(2):
        rec.check(f"final.boxes.{i}.center", "approx", view.boxes[i], tol)
    rec.check("final.selection_mode", "==", True)
    rec.absent.append({"command": "move_box"})


@recording("box_drag_normal", "Trackball 40 deg about the vertical, double tap, then a finger on the "
           "-x face of box 2 drags 30 mm along that face's on-screen normal: the box moves along "
           "-x by 30 mm * mpu / (325 mm * cos 40).")
def _box_drag_normal(rec: Recording) -> None:
    view = rec.view
    d = SMART.unit * TRACKBALL_RADIUS * math.sin(math.radians(20))
    t = do_trackball(rec, 0.2, (575 - d, 325), 2 * d, 0)
    t = do_double_tap(rec, t + 0.5, 820, 200)
    face = (DEFAULT_BOXES[1][0] - BOX_SIZE / 2, DEFAULT_BOXES[1][1], DEFAULT_BOXES[1][2])
    x, y = view.to_screen(face)
    assert view.pick(x, y) == (1, 0, -1), view.pick(x, y)
    nu, nv = q_rot(view.rot, (-1.0, 0.0, 0.0))[:2]
    n = math.hypot(nu, nv)
    assert n > math.sin(math.radians(BOX_HEADON_DEG))
    rec.finger(t + 0.5, x, y).hold(0.2).move(30 * nu / n, -30 * nv / n).hold(0.1).lift()
    view.boxes[1][0] -= 30 / SMART.unit * view.mpu / n
    rec.expect("BoxDrag", "Idle", commands=("move_box",))
    tol = FINGER_TOL_MM * view.k() / n
    rec.check("final.boxes.1.center", "approx", view.boxes[1], tol)
    rec.check("final.boxes.0.center", "==", list(DEFAULT_BOXES[0]))
    rec.present.append({"command": "move_box", "index": 1, "mode": "normal"})
    rec.absent.extend([{"command": "move_box", "mode": "view"}, {"command": "move_box", "index": 0}])
    expect_rotation(rec)


@recording("box_drag_view", "Double tap, then a finger on the top face of box 2, seen head-on, "
           "drags 40 mm right and 30 mm up: the box moves parallel to the view plane, with the "
           "finger.")
def _box_drag_view(rec: Recording) -> None:
    view = rec.view
    t = do_double_tap(rec, 0.3, 700, 250)
    top = (DEFAULT_BOXES[1][0], DEFAULT_BOXES[1][1], DEFAULT_BOXES[1][2] + BOX_SIZE / 2)
    x, y = view.to_screen(top)
    assert view.pick(x, y) == (1, 2, 1), view.pick(x, y)
    rec.finger(t + 0.5, x, y).hold(0.2).move(40, -30).hold(0.1).lift()
    view.boxes[1][0] += 40 * view.k()
    view.boxes[1][1] += 30 * view.k()
    rec.expect("BoxDrag", "Idle", commands=("move_box",))
    rec.check("final.boxes.1.center", "approx", view.boxes[1], FINGER_TOL_MM * view.k())
    rec.check("final.boxes.0.center", "==", list(DEFAULT_BOXES[0]))
    rec.present.append({"command": "move_box", "index": 1, "mode": "view"})
    rec.absent.append({"command": "move_box", "mode": "normal"})


@recording("rst", "Two fingers inside (no selection): they spread from 120 to 240 mm apart, turn "
           "30 deg counter-clockwise and their centre moves 50 mm right: zoom 2x, rotate_z 30 deg, "
           "and the scene centre stays under the fingers' centre.")
def _rst(rec: Recording) -> None:
    do_spread_turn(rec, 60.0, 1.2)


def do_spread_turn(rec: Recording, r0: float, seconds: float) -> None:
    """Two fingers inside, ``2 r0`` mm apart about the board's centre, spread to twice that
    while turning 30 deg and moving 50 mm right: RST, zoom x2, rotate_z 30 deg, and the centre
    point stays under the centroid."""
    board = rec.board
    cx, cy = board.w / 2, board.h / 2

    def pair(sign: float) -> Callable[[float], tuple[float, float]]:
        def path(s: float) -> tuple[float, float]:
            r, a = r0 + r0 * s, math.radians(30) * s
            return cx + 50 * s + sign * r * math.cos(a), cy - sign * r * math.sin(a)
        return path

    a = rec.finger(0.2, *pair(-1)(0.0))
    b = rec.finger(0.5, *pair(1)(0.0)).hold(0.3)
    a.hold(b.t - a.t).follow(seconds, pair(-1)).hold(0.1).lift()
    b.follow(seconds, pair(1)).hold(0.1).lift()
    rec.expect("Trackball", "RST", "Trackball", "Idle", commands=("pan", "rotate_z", "zoom"))
    view = rec.view
    view.zoom = 2.0
    view.rotate_z(math.radians(30))
    view.pan = (50 / board.unit * view.mpu, 0.0)  # the centre point stays under the centroid
    expect_zoom(rec)
    expect_rotation(rec, tol_deg=1.0)
    expect_pan(rec)


@recording("rst_off_centre", "Two fingers inside, 150 mm apart, centred 260 mm right of the screen "
           "centre, twist 30 deg counter-clockwise about their midpoint without spreading: rotate_z "
           "30 deg, and the content under the fingers stays under them (the pan makes up for the "
           "rotation being about the view axis through the scene centre).")
def _rst_off_centre(rec: Recording) -> None:
    mx, my = SMART.xy(0.8, 0.0)

    def pair(sign: float) -> Callable[[float], tuple[float, float]]:
        def path(s: float) -> tuple[float, float]:
            a = math.radians(30) * s
            return mx + sign * 75 * math.cos(a), my - sign * 75 * math.sin(a)
        return path

    a = rec.finger(0.2, *pair(-1)(0.0))
    b = rec.finger(0.5, *pair(1)(0.0)).hold(0.3)
    a.hold(b.t - a.t).follow(1.0, pair(-1)).hold(0.1).lift()
    b.follow(1.0, pair(1)).hold(0.1).lift()
    # a rigid twist still changes the finger distance by a hair (tremor, dejitter): tiny zooms
    rec.expect("Trackball", "RST", "Trackball", "Idle", commands=("pan", "rotate_z", "zoom"))
    view = rec.view
    m = (0.8 * view.mpu, 0.0)  # centre-plane point (rotated view coords) under the midpoint
    view.rotate_z(math.radians(30))
    c, s = math.cos(math.radians(30)), math.sin(math.radians(30))
    # it must end where it started on screen: R(30) m + pan = m
    view.pan = (m[0] - (c * m[0] - s * m[1]), m[1] - (s * m[0] + c * m[1]))
    expect_rotation(rec, tol_deg=1.0)
    expect_pan(rec)
    rec.check("final.camera.zoom", "approx", 1.0, 0.02)


@recording("glitch_lift_40ms", "A 220 mm translate from the left edge during which the board loses "
           "the finger for 40 ms (it comes back 10 mm on, with a new id): retain-touch bridges it, "
           "one gesture, no Idle in between.")
def _lift_40ms(rec: Recording) -> None:
    f = rec.finger(0.2, *SMART.left(325)).hold(0.15)
    mid = f.t + 0.8
    f.move(220, 0).hold(0.1).lift()
    f.gap(mid, 0.04, new_id=2)
    rec.view.pan = (220 * rec.view.k(), 0.0)
    rec.expect("Border", "Translate", "Idle", commands=("pan",))
    rec.stats["retained_lifts"] = 1
    expect_pan(rec)


@recording("real_release", "A trackball drag, a real release (300 ms), a new drag from the same "
           "place: two gestures with Idle between, rotations adding up.")
def _real_release(rec: Recording) -> None:
    t = do_trackball(rec, 0.2, (480, 325), 95, 0)
    do_trackball(rec, t + 0.3, (575, 325), 95, 0)
    expect_rotation(rec)


def _wander(rec: Recording, x: float, y: float, seconds: float, seed: int) -> None:
    """A resting finger whose samples wander inside a disc of radius 0.495 mm (any two
    samples closer than jitter_mm = 1 mm)."""
    rng = random.Random(seed)
    f = rec.finger(0.2, x, y, tremor=False).hold(seconds).lift()
    f.override = {}
    for k in range(f.k0, f.k_up + 1):
        r, a = 0.495 * math.sqrt(rng.random()), 2 * math.pi * rng.random()
        f.override[k] = (x + r * math.cos(a), y + r * math.sin(a))
    rec.check("stats.jitter_moves", ">=", f.k_up - f.k0 - 1)


@recording("glitch_jitter_inside", "A resting finger inside wanders +-0.5 mm for 2 s: dejitter drops "
           "every move, the trackball never turns.")
def _jitter_inside(rec: Recording) -> None:
    _wander(rec, 700, 300, 2.0, seed=1)
    rec.expect("Trackball", "Idle")


@recording("glitch_jitter_edge", "A resting finger on the right edge wanders +-0.5 mm for 1.5 s: it "
           "never travels the 8 mm that would decide Translate or RotateZ.")
def _jitter_edge(rec: Recording) -> None:
    _wander(rec, *SMART.right(300), 1.5, seed=2)
    rec.expect("Border", "Idle")


@recording("glitch_ghost", "A translate from the left edge with two ghost contacts (15 ms inside "
           "while the finger rests on the edge, 20 ms inside during the drag): both dropped, no "
           "PlaneChoose, no Invalid.")
def _ghost(rec: Recording) -> None:
    f = rec.finger(0.2, *SMART.left(320)).hold(0.4)
    rec.finger(0.35, 640, 300, tremor=False).hold(0.015).lift()
    f.move(150, 10)
    rec.finger(f.t - 0.4, 900, 500, tremor=False).hold(0.02).lift()
    f.hold(0.1).lift()
    rec.view.pan = (150 * rec.view.k(), -10 * rec.view.k())
    rec.expect("Border", "Translate", "Idle", commands=("pan",))
    rec.stats["ghosts"] = 2
    expect_pan(rec)


@recording("glitch_id_swap", "An x-plane drag during which the two-camera board swaps the two "
           "fingers' ids: continuity repairs it, the plane moves smoothly to the same place.")
def _id_swap(rec: Recording) -> None:
    k = rec.view.k()
    first = rec.finger(0.2, *SMART.left(330), ident=1)
    sec = rec.finger(0.6, 500, 300, ident=2).hold(0.15)
    mid = sec.t + 0.5
    sec.move(160, 0).hold(0.2).lift()
    first.swap_ids(sec, mid).hold(sec.t + 0.4 - first.t).lift()
    rec.view.planes[0] += 160 * k
    rec.expect("Border", "PlaneChoose", "PlaneDrag", "Border", "Idle", commands=("move_plane",))
    rec.stats["id_swaps"] = 1
    expect_planes(rec, "x", k)
    # the first command carries the 8 mm decision travel (~5 mm of plane); an unrepaired swap
    # would jump the plane by the fingers' distance (~250 mm)
    rec.check("maxabs.move_plane.delta", "<=", 10.0)


@recording("zoom_extra_touch_ignored", "A bottom-left zoom out during which a second finger touches "
           "inside for 0.5 s: ignored, the zoom goes on to 0.5x.")
def _zoom_extra(rec: Recording) -> None:
    f = rec.finger(0.2, BAND_MM, SMART.h - BAND_MM).hold(0.15)
    rec.finger(f.t + 0.3, 700, 300).hold(0.5).lift()
    f.move(100, -50).hold(0.4).lift()
    rec.view.zoom = 0.5
    rec.expect("Zoom", "Idle", commands=("zoom",))
    expect_zoom(rec)


# Two touches on the frame: Invalid whatever their timing (the first finger moves at once; the
# second lands DELAY later and stays still).  A second touch is held back by the ghost filter for
# ghost_s = 30 ms; no frame decision or action is taken while it is held, so if it went down before
# the first finger's Border decision (8 mm of travel), nothing happens at all.  If it went down
# later, the first finger's gesture did what it did until then, and stops.  The second lifts, the
# first (still by then) is a fresh first touch where it is; it lifts.
TWO_FRAME_DELAYS_MS = (0, 50, 100, 150)
DECISION_MM = 8.0         # Settings.decision_mm
JITTER_MM = 1.0           # Settings.jitter_mm


def _travel_at(f: Finger, t: float) -> tuple[float, float]:
    """Where finger ``f`` (tremor off) is at time t, relative to its down point (mm)."""
    x0, y0 = f.position(f.k0)
    x, y = f.position(ticks(t))
    return x - x0, y - y0


def _two_frame_log(first: str, second: str, delay_ms: int) -> None:
    kinds = {"left": "edge", "top": "edge", "right": "edge", "top-left": "corner",
             "bottom-left": "corner", "bottom-right": "corner", "top-right": "corner"}
    points = {"left": SMART.left(300), "top": SMART.top(800), "right": SMART.right(420),
              "top-left": (BAND_MM, BAND_MM), "bottom-left": (BAND_MM, SMART.h - BAND_MM),
              "bottom-right": (SMART.w - BAND_MM, SMART.h - BAND_MM),
              "top-right": (SMART.w - BAND_MM, BAND_MM)}
    drags = {"left": (60.0, 5.0), "top": (-60.0, 3.0), "top-left": (40.0, 40.0),
             "bottom-left": (45.0, -35.0)}
    name = f"invalid_{first.replace('-', '_')}_then_{second.replace('-', '_')}_{delay_ms}ms"
    title = (f"Two touches on the frame, {delay_ms} ms apart: the {first} {kinds[first]} finger "
             f"moves at once, the {second} {kinds[second]} finger lands {delay_ms} ms later -> "
             "Invalid; ")

    def make(rec: Recording) -> None:
        t0, delay = 0.2, delay_ms / 1000.0
        # The edge finger reaches its 8 mm decision about 112 ms after its down: in the 100 ms
        # log the second goes down before that and reaches the machine (held 30 ms) after it.
        speed = (1.1 if kinds[first] == "edge" else 2.4) * PEAK_SPEED
        f = rec.finger(t0, *points[first], tremor=False).move(*drags[first], speed=speed)
        sec = rec.finger(t0 + delay, *points[second], tremor=False).hold(0.6)
        f.hold(sec.t - f.t + 0.4)
        sec.lift()
        f.lift()
        dx, dy = _travel_at(f, t0 + delay)  # where the first was when the second went down
        travel = math.hypot(dx, dy)
        if kinds[first] == "edge":
            assert abs(travel - DECISION_MM) > 2.0, "too close to the decision to say"
            across = abs(dy) if first in ("top", "bottom") else abs(dx)
            if travel > DECISION_MM and across >= travel / math.sqrt(2.0):
                rec.expect("Border", "Translate", "Invalid", commands=("pan",))
                rec.view.pan = (dx * rec.view.k(), -dy * rec.view.k())
                expect_pan(rec)
            elif travel > DECISION_MM:
                rec.expect("Border", "RotateZ", "Invalid", commands=("rotate_z",))
                x0, y0 = points[first]
                rec.view.rotate_z(angle_2d(SMART.uv(x0, y0), SMART.uv(x0 + dx, y0 + dy)))
                expect_rotation(rec)
            else:
                rec.expect("Border", "Invalid")
        else:
            sx = 1.0 if first.endswith("left") else -1.0
            sy = 1.0 if first.startswith("top") else -1.0
            assert not 0.5 < travel < 2.0 * JITTER_MM, "too close to the jitter to say"
            if travel > JITTER_MM:
                rec.expect("Zoom", "Invalid", commands=("zoom",))
                rec.view.zoom = 2.0 ** (sy * (sx * dx + sy * dy) / ZOOM_DOUBLING_MM)
                expect_zoom(rec)
            else:
                rec.expect("Zoom", "Invalid")
        # The second lifts: the first (still now) is a fresh first touch where it is.
        on_x = f.x <= BORDER_MM or f.x >= SMART.w - BORDER_MM
        on_y = f.y <= BORDER_MM or f.y >= SMART.h - BORDER_MM
        rec.expect("Zoom" if on_x and on_y else "Border" if on_x or on_y else "Trackball", "Idle")

    recording(name, title + "if the second went down before the first decided or acted, nothing "
              "moves; otherwise what the first did until then stays).")(make)


for _first, _second in (("left", "top"), ("top", "left"), ("left", "bottom-right"),
                        ("top-left", "right"), ("bottom-left", "top-right")):
    for _delay in TWO_FRAME_DELAYS_MS:
        _two_frame_log(_first, _second, _delay)


@recording("exact_corner_00", "A touch at exactly x = 0, y = 0 is the top-left corner: Zoom (75 + 75 "
           "mm towards the centre: 2x).")
def _exact_00(rec: Recording) -> None:
    do_zoom(rec, 0.2, "top-left", [(75, 75)], start=(0.0, 0.0), tremor=False)
    expect_zoom(rec)


@recording("exact_corner_11", "A touch at exactly x = 1, y = 1 is the bottom-right corner: Zoom out "
           "(150 mm towards the centre: 0.5x).")
def _exact_11(rec: Recording) -> None:
    do_zoom(rec, 0.2, "bottom-right", [(-75, -75)], start=(SMART.w, SMART.h), tremor=False)
    expect_zoom(rec)


@recording("exact_right_x1", "A touch at exactly x = 1.0 is on the right edge: moving 100 mm left "
           "translates.")
def _exact_right(rec: Recording) -> None:
    do_translate(rec, 0.2, (SMART.w, 325.0), -100, 0, tremor=False)
    expect_pan(rec)


@recording("exact_bottom_y1", "A touch at exactly y = 1.0 is on the bottom edge: moving 100 mm up "
           "translates.")
def _exact_bottom(rec: Recording) -> None:
    do_translate(rec, 0.2, (575.0, SMART.h), 0, -100, tremor=False)
    expect_pan(rec)


def _border_lines(rec: Recording) -> None:
    """A touch exactly on each of the four border lines, each moved across its edge, then one
    exactly on two lines in the top-left and the bottom-right corner."""
    b = rec.board
    mid_x, mid_y = b.w / 2, b.h / 2
    t = 0.2
    for start, dx, dy in (((BORDER_MM, mid_y), 80, 0), ((mid_x, BORDER_MM), 0, 80),
                          ((b.w - BORDER_MM, mid_y), -40, 0), ((mid_x, b.h - BORDER_MM), 0, -120)):
        t = do_translate(rec, t, start, dx, dy, tremor=False) + 0.4
    t = do_zoom(rec, t, "top-left", [(75, 75)], start=(BORDER_MM, BORDER_MM), tremor=False)
    do_zoom(rec, t + 0.4, "bottom-right", [(-50, -50)],
            start=(b.w - BORDER_MM, b.h - BORDER_MM), tremor=False)
    expect_pan(rec)
    expect_zoom(rec)


OTHER_BOARD = {"kind": "hid", "name": "HID multitouch display", "max_contacts": 2}

recording("exact_border_lines", "On a 1600 x 800 mm board, where the 50 mm border lines are exact "
          "binary fractions (x = 0.03125, 0.96875; y = 0.0625, 0.9375), touches exactly on each "
          "line are on the frame and translate; touches exactly on two lines are corners: Zoom. "
          "(On the 1150 x 650 mm SMART Board the lines are not representable in 6 decimals.)",
          board=Board(1920, 960, 1600.0, 800.0, OTHER_BOARD))(_border_lines)
recording("exact_border_lines_decimal", "The same on a 1000 x 625 mm display, where the lines are "
          "short decimals (x = 0.05, 0.95; y = 0.08, 0.92) but not binary fractions: 0.95 is "
          "exactly 50 mm from the right edge and must be on the frame too.",
          board=Board(1920, 1200, 1000.0, 625.0, OTHER_BOARD))(_border_lines)


@recording("zoom_clamped", "A top-left zoom dragged 875 + 535 mm towards (and past) the centre "
           "would be 2^9.4x: the magnification stops at zoom_max = 50.")
def _zoom_clamped(rec: Recording) -> None:
    do_zoom(rec, 0.2, "top-left", [(875, 535)])
    rec.check("final.camera.zoom", "==", 50.0)


@recording("plane_x_clamped", "An x-plane drag of 300 mm (160 mm of scene) runs into the bounds: the "
           "plane stops at x = 90.")
def _plane_x_clamped(rec: Recording) -> None:
    first = rec.finger(0.2, *SMART.left(300))
    sec = rec.finger(0.6, 400, 380).hold(0.15).move(300, 0).hold(0.1).lift()
    first.hold(sec.t + 0.4 - first.t).lift()
    rec.expect("Border", "PlaneChoose", "PlaneDrag", "Border", "Idle", commands=("move_plane",))
    rec.check("final.planes.x", "==", MNI[0][1])
    rec.check("final.planes.y", "==", CENTER[1])
    rec.check("final.planes.z", "==", CENTER[2])
    rec.present.append({"command": "move_plane", "axis": "x"})


@recording("plane_y_hidden_behind_z", "A vertical trackball drag tilts the view 50 deg about the "
           "screen's horizontal axis: the y and z lines now point the same way on screen, so y (more "
           "parallel to the view) is disabled and a vertical drag of the second finger picks z.")
def _plane_y_hidden(rec: Recording) -> None:
    h = SMART.unit * TRACKBALL_RADIUS * math.sin(math.radians(25))  # 2 asin(h/r) = 50 deg
    t = do_trackball(rec, 0.2, (575, 325 + h), 0, -2 * h)
    lines = rec.view.plane_lines()
    assert not lines[1][3] and lines[2][3], lines
    k = rec.view.k() / math.sin(math.radians(50))
    do_plane_drag(rec, t + 0.6, SMART.left(300), (600, 420), 0, -60)
    expect_planes(rec, "z", k)
    expect_rotation(rec)


@recording("glitch_ghost_third_contact", "During an x-plane drag the board reports a third contact "
           "for 60 ms at the other intersection of the two fingers' sight lines: more than "
           "max_contacts = 2, a ghost; no Invalid.")
def _ghost_third(rec: Recording) -> None:
    k = rec.view.k()
    first = rec.finger(0.2, *SMART.left(330))
    sec = rec.finger(0.6, 500, 300).hold(0.15)
    ghost_at = sec.t + 0.4
    sec.move(140, 0).hold(0.2).lift()
    rec.finger(ghost_at, 560, 330, tremor=False).hold(0.06).lift()
    first.hold(sec.t + 0.4 - first.t).lift()
    rec.view.planes[0] += 140 * k
    rec.expect("Border", "PlaneChoose", "PlaneDrag", "Border", "Idle", commands=("move_plane",))
    rec.stats["ghosts"] = 1
    expect_planes(rec, "x", k)


@recording("glitch_lift_40ms_second_finger", "During an x-plane drag the board loses the second "
           "finger for 40 ms (new id on return): retain-touch bridges it and the ghost filter does "
           "not hold the re-touch back; PlaneDrag goes on, no Border in between.")
def _lift_second(rec: Recording) -> None:
    k = rec.view.k()
    first = rec.finger(0.2, *SMART.left(330))
    sec = rec.finger(0.6, 500, 300).hold(0.15)
    mid = sec.t + 0.5
    sec.move(150, 0).hold(0.2).lift()
    sec.gap(mid, 0.04, new_id=3)
    first.hold(sec.t + 0.4 - first.t).lift()
    rec.view.planes[0] += 150 * k
    rec.expect("Border", "PlaneChoose", "PlaneDrag", "Border", "Idle", commands=("move_plane",))
    rec.stats["retained_lifts"] = 1
    expect_planes(rec, "x", k)


@recording("invalid_third_finger", "On a ten-contact HID screen (same size as the SMART Board): edge "
           "+ inside -> PlaneChoose, a third finger -> Invalid; it lifts (still Invalid: two "
           "touches), the second lifts -> Border; the edge finger then translates.",
           board=Board(1920, 1080, 1150.0, 650.0,
                       {"kind": "hid", "name": "10-finger HID touch screen", "max_contacts": 10}))
def _invalid_third(rec: Recording) -> None:
    first = rec.finger(0.2, *SMART.left(300))
    sec = rec.finger(0.6, 600, 300).hold(0.9).lift()
    rec.finger(1.0, 800, 420).hold(0.3).lift()
    first.hold(sec.t + 0.4 - first.t).move(120, 0).hold(0.1).lift()
    rec.view.pan = (120 * rec.view.k(), 0.0)
    rec.expect("Border", "PlaneChoose", "Invalid", "Border", "Translate", "Idle", commands=("pan",))
    expect_pan(rec)


TOUR_START = ((0.386078, -0.192530, 0.402602, 0.807334), (2.910660, -3.320385), 1.674656)
"""The tour's start camera: the explorer's first view of the sample on this wall (oblique, framed
to 90 %, ``touchframe.view_framing.start_camera``; tests/test_recordings.py checks it still is),
so the demo starts from the picture a new user sees first."""


@recording("tour", "A 16 s demo session from the sample's framed oblique start view: translate, zoom "
           "in, double tap, place both boxes, double tap back, drag a plane, turn the brain with the "
           "trackball, rotate about the view axis. The README's main command replays it.")
def _tour(rec: Recording) -> None:
    view = rec.view
    rec.start_from(*TOUR_START)
    t = do_translate(rec, 0.5, SMART.left(200), 70, 15)
    t = do_zoom(rec, t + 0.8, "top-right", [(-45, 30)])
    t = do_double_tap(rec, t + 0.8, 300, 450)
    # box place at the zoomed, panned view
    p1 = view.to_screen((-40.0, 10.0, CENTER[2]))
    p2 = view.to_screen((40.0, -60.0, CENTER[2]))
    for x, y in (p1, p2):
        assert BORDER_MM < x < SMART.w - BORDER_MM and BORDER_MM < y < SMART.h - BORDER_MM, (x, y)
    assert view.pick(*p1) is None
    first = rec.finger(t + 0.8, *p1)
    sec = rec.finger(t + 1.2, *p2).hold(0.3).move(-35, 20).hold(0.2)
    rec.expect(_inside_state(rec, *p1), "BoxPlace")
    view.boxes = [list(view.plane_hit(*p1)), list(view.plane_hit(sec.x, sec.y))]
    first.hold(sec.t - first.t).lift()
    sec.hold(0.4).lift()
    rec.expect(_inside_state(rec, sec.x, sec.y), "Idle", commands=("place_boxes",))
    t = do_double_tap(rec, sec.t + 0.8, 300, 450)
    k_plane = view.k()
    before = list(view.planes)
    t, _ = do_plane_drag(rec, t + 0.8, SMART.bottom(575), (300, 380), 4, -80)
    moved = "xyz"[next(i for i in range(3) if view.planes[i] != before[i])]
    t = do_trackball(rec, t + 0.8, (575 - 130, 325), 260, 0)
    t = do_rotate_z(rec, t + 0.8, SMART.top(400), 250, 2)
    expect_pan(rec)
    expect_zoom(rec)
    expect_rotation(rec)
    expect_planes(rec, moved, k_plane)
    for i in range(2):
        rec.check(f"final.boxes.{i}.center", "approx", view.boxes[i], FINGER_TOL_MM * k_plane)
    rec.check("count.toggle_selection", "==", 2)
    rec.check("final.selection_mode", "==", False)


def expect_spheres_unmoved(rec: Recording, *indices: int) -> None:
    for i in indices:
        rec.check(f"final.spheres.{i}.center", "==", list(DEFAULT_BOXES[i]))


@recording("sphere_place", "Spheres (header selection: spheres), double tap (selection on), then two "
           "fingers inside: both spheres jump to where the fingers' rays meet the cutting planes and "
           "follow the second finger; when the first lifts, the second is on sphere 2 -> SphereDrag.")
def _sphere_place(rec: Recording) -> None:
    view = rec.view
    view.shape = "spheres"
    t = do_double_tap(rec, 0.3, 700, 250)
    p1 = view.to_screen((-55.0, 20.0, CENTER[2]))
    p2 = view.to_screen((50.0, -75.0, CENTER[2]))
    assert view.pick_sphere(*p1) is None
    first = rec.finger(t + 0.6, *p1)
    sec = rec.finger(t + 1.0, *p2).hold(0.3).move(-30, -25).hold(0.2)
    rec.expect(_inside_state(rec, *p1), "SpherePlace")
    view.spheres = [list(view.plane_hit(*p1)), list(view.plane_hit(sec.x, sec.y))]
    first.hold(sec.t - first.t).lift()
    sec.hold(0.4).lift()
    rec.expect(_inside_state(rec, sec.x, sec.y), "Idle", commands=("place_spheres",))
    tol = FINGER_TOL_MM * view.k()
    for i in range(2):
        rec.check(f"final.spheres.{i}.center", "approx", view.spheres[i], tol)
        rec.check(f"final.spheres.{i}.radius", "==", SPHERE_RADIUS)
    rec.check("final.selection_mode", "==", True)
    rec.check("final.selection", "==", "spheres")
    rec.absent.extend([{"command": "move_sphere"}, {"command": "place_boxes"}])


@recording("sphere_drag", "Spheres: trackball 40 deg about the vertical, double tap, then a finger on "
           "the centre of sphere 2 drags 40 mm right and 30 mm up: the sphere moves parallel to the "
           "view plane, its centre under the finger (finger mm times the mm per view unit at the "
           "sphere's depth).")
def _sphere_drag(rec: Recording) -> None:
    view = rec.view
    view.shape = "spheres"
    d = SMART.unit * TRACKBALL_RADIUS * math.sin(math.radians(20))
    t = do_trackball(rec, 0.2, (575 - d, 325), 2 * d, 0)
    t = do_double_tap(rec, t + 0.5, 820, 200)
    x, y = view.to_screen(tuple(view.spheres[1]))
    assert view.pick_sphere(x, y) == 1
    assert abs(view.depth(tuple(view.spheres[1])) - DISTANCE) > 10.0  # not the centre plane
    rec.finger(t + 0.5, x, y).hold(0.2).move(40, -30).hold(0.1).lift()
    k = view.world_per_finger_mm_at(tuple(view.spheres[1]))
    view.spheres[1] = list(view.view_move(tuple(view.spheres[1]), 40, -30))
    rec.expect("SphereDrag", "Idle", commands=("move_sphere",))
    rec.check("final.spheres.1.center", "approx", view.spheres[1], FINGER_TOL_MM * k)
    rec.check("final.spheres.1.radius", "==", SPHERE_RADIUS)
    expect_spheres_unmoved(rec, 0)
    rec.present.append({"command": "move_sphere", "index": 1})
    rec.absent.append({"command": "move_sphere", "index": 0})
    expect_rotation(rec)


@recording("sphere_resize", "Spheres: double tap, a finger on sphere 1 (SphereDrag), a second on the "
           "same sphere 24 mm from it (SphereResize); both move 18 mm apart: 60 mm, the radius "
           "x2.5. The second lifts: the first, still on the sphere, drags again (not moving).")
def _sphere_resize(rec: Recording) -> None:
    view = rec.view
    view.shape = "spheres"
    t = do_double_tap(rec, 0.3, 700, 250)
    cx, cy = view.to_screen(tuple(view.spheres[0]))
    first = rec.finger(t + 0.5, cx - 12, cy).hold(0.6)
    sec = rec.finger(t + 0.8, cx + 12, cy).hold(0.3)
    assert view.pick_sphere(cx - 12, cy) == 0 and view.pick_sphere(cx + 12, cy) == 0
    first.move(-18, 0)
    sec.move(18, 0).hold(0.2).lift()
    first.hold(sec.t - first.t + 0.5).lift()
    view.radii[0] = SPHERE_RADIUS * 60.0 / 24.0
    assert view.pick_sphere(cx - 30, cy) == 0
    rec.expect("SphereDrag", "SphereResize", "SphereDrag", "Idle", commands=("resize_sphere",))
    rec.check("final.spheres.0.radius", "approx", view.radii[0], view.radii[0] * 2 * FINGER_TOL_MM / 24.0)
    rec.check("final.spheres.1.radius", "==", SPHERE_RADIUS)
    expect_spheres_unmoved(rec, 0, 1)
    rec.absent.extend([{"command": "move_sphere"}, {"command": "resize_sphere", "index": 1}])


# --- output ------------------------------------------------------------------------------------
# --- several people at one wall ----------------------------------------------------------------
WALL = Board(3840, 1440, 4000.0, 1500.0,
             {"kind": "hid", "name": "4 x 1.5 m ten-point touch wall", "max_contacts": 10})
"""Room for five people: each person's fingers lie within ``reach_mm`` (600) of each other
and more than that from anyone else's."""


def people(name: str, title: str) -> Callable[[Callable[[Recording], None]], Callable[[Recording], None]]:
    return recording(f"people_{name}", title, board=WALL)


def expect_moved_planes(rec: Recording, moved: dict[str, float]) -> None:
    """Planes ``moved`` (axis -> finger mm to scene mm) within the finger tolerance, the
    others exactly where they were."""
    for i, axis in enumerate("xyz"):
        if axis in moved:
            rec.check(f"final.planes.{axis}", "approx", rec.view.planes[i], FINGER_TOL_MM * moved[axis])
        else:
            rec.check(f"final.planes.{axis}", "==", rec.view.planes[i])


def refused_plane_drag(rec: Recording, t: float, edge: tuple[float, float],
                       inside: tuple[float, float], dx: float, dy: float) -> float:
    """Edge + inside drag of a plane that another person holds: the same path as a plane drag,
    and nothing moves."""
    first = rec.finger(t, *edge)
    sec = rec.finger(t + 0.4, *inside).hold(0.15).move(dx, dy).hold(0.1).lift()
    first.hold(sec.t - first.t + 0.4).lift()
    rec.expect("Border", "PlaneChoose", "PlaneDrag", "Border", "Idle")
    return first.t


@people("pan_and_plane", "Two people at once: one translates from the left edge, 200 mm across "
        "it; the other, 2.5 m away, drags the x plane (bottom edge + a finger inside, 110 mm "
        "right). Each comes out as it would alone: the pan follows the first, the x plane the "
        "second.")
def _people_pan_and_plane(rec: Recording) -> None:
    k = rec.view.k()
    do_translate(rec.by(1), 0.2, WALL.left(750), 200, 20)
    do_plane_drag(rec.by(2), 0.3, WALL.bottom(2500), (2500, 1050), 110, 6)
    expect_pan(rec)
    expect_moved_planes(rec, {"x": k})


@people("two_planes", "Two people drag two planes at once: the left one the x plane (left edge + "
        "inside, 110 mm right), the other the y plane (bottom edge + inside, 100 mm up).")
def _people_two_planes(rec: Recording) -> None:
    k = rec.view.k()
    do_plane_drag(rec.by(1), 0.2, WALL.left(500), (400, 600), 110, 6)
    do_plane_drag(rec.by(2), 0.3, WALL.bottom(2500), (2500, 1050), 5, -100)
    expect_moved_planes(rec, {"x": k, "y": k})


@people("camera_conflict", "One person translates (the camera is theirs); meanwhile another, "
        "2.5 m away, drags a trackball: refused (camera held by user 1), it turns nothing until "
        "its finger lifts. Only the pan happens.")
def _people_camera_conflict(rec: Recording) -> None:
    do_translate(rec.by(1), 0.2, WALL.left(750), 200, 20)
    rec.person = 2
    rec.finger(0.9, 2500, 750).hold(0.1).move(150, 0).hold(0.1).lift()
    rec.expect("Trackball", "Idle")
    rec.refused("Trackball", CAMERA, 1)
    rec.absent.append({"command": "rotate"})
    expect_pan(rec)
    expect_rotation(rec, tol_deg=0.0)


@people("plane_conflict", "Both people ask for the x plane: the first drags it (left edge + inside, "
        "200 mm right); the second's drag of it (bottom edge + inside, 110 mm right) starts while "
        "the first holds it: refused (plane x held by user 1), it moves nothing.")
def _people_plane_conflict(rec: Recording) -> None:
    k = rec.view.k()
    do_plane_drag(rec.by(1), 0.2, WALL.left(750), (400, 800), 200, 6)
    refused_plane_drag(rec.by(2), 0.9, WALL.bottom(2500), (2500, 1050), 110, 6)
    rec.refused("PlaneDrag", "plane x", 1)
    rec.absent.append({"command": "move_plane", "user": 2})
    expect_moved_planes(rec, {"x": k})


@people("selection_mode", "One person double-taps (selection mode is theirs alone); half a second "
        "later another person drags a finger 150 mm right from box 1's centre: not in selection mode, "
        "that is a trackball (a box drag in the first person's mode).")
def _people_selection_mode(rec: Recording) -> None:
    view = rec.view
    t = do_double_tap(rec.by(1), 0.2, 600, 750)
    rec.users[1]["selection_mode"] = True
    start = view.to_screen(tuple(view.boxes[0]))
    assert view.pick(*start) is not None, "box 1's centre is on box 1"
    view.selection = False  # the second person's mode
    do_trackball(rec.by(2), t + 0.5, start, 150, 0)
    view.selection = True
    rec.absent.append({"command": "move_box"})
    expect_rotation(rec)


@people("hand_over", "One person translates from the left edge; a second person's finger waits on "
        "the right edge meanwhile (undecided: it holds nothing) and, once the first has lifted, "
        "drags 150 mm left: the camera is handed over, both pans happen.")
def _people_hand_over(rec: Recording) -> None:
    lifted = do_translate(rec.by(1), 0.2, WALL.left(750), 200, 20)
    rec.person = 2
    f = rec.finger(1.0, *WALL.right(750)).hold(lifted - 1.0 + 0.5).move(-150, -10).hold(0.1).lift()
    assert f.t > lifted
    k = rec.view.k()
    rec.view.pan = (rec.view.pan[0] - 150 * k, rec.view.pan[1] + 10 * k)
    rec.expect("Border", "Translate", "Idle", commands=("pan",))
    rec.check("final.camera.pan", "approx", list(rec.view.pan), 2 * FINGER_TOL_MM * k)


@people("one_person_two_hands", "One person's two hands, 350 mm apart (within reach_mm, 600), "
        "spread to 700 mm while turning 30 deg and moving 50 mm right: one person's RST (zoom x2, "
        "rotate_z 30 deg, the centre stays under the centroid), not two people's trackballs.")
def _people_two_hands(rec: Recording) -> None:
    do_spread_turn(rec.by(1), 175.0, 1.5)


@people("five_ten_fingers", "Ten fingers of five people at once: user 1 moves two fingers 200 mm "
        "right together (a pan: the camera is theirs), user 2 drags the x plane, user 3 the y plane, "
        "user 4 the x plane too (refused: user 2 holds it), user 5 two fingers inside (refused: "
        "user 1 holds the camera). Only users 1-3 change anything.")
def _people_five(rec: Recording) -> None:
    cx, cy, view = WALL.w / 2, WALL.h / 2, rec.view
    k = view.k()

    rec.person = 1  # fingers on one line, moved alike: no turn; a hair of zoom between samples
    a = rec.finger(0.2, cx - 75, cy, tremor=False)
    b = rec.finger(0.5, cx + 75, cy, tremor=False).hold(0.3)
    a.hold(b.t - a.t).move(200, 0).hold(0.1).lift()
    b.move(200, 0).hold(0.1).lift()
    rec.expect("Trackball", "RST", "Trackball", "Idle", commands=("pan", "zoom"))
    view.pan = (200 * k, 0.0)
    do_plane_drag(rec.by(2), 0.3, WALL.left(600), (350, 700), 110, 6)
    do_plane_drag(rec.by(3), 0.35, WALL.bottom(1200), (1200, 1050), 5, -100)
    refused_plane_drag(rec.by(4), 0.9, WALL.bottom(2800), (2800, 1050), 110, 6)
    rec.refused("PlaneDrag", "plane x", 2)
    rec.person = 5
    c = rec.finger(1.0, 3500, 700)
    d = rec.finger(1.2, 3700, 700).hold(0.2).move(-60, 40).hold(0.1).lift()
    c.hold(d.t - c.t + 0.3).lift()
    rec.expect("Trackball", "RST", "Trackball", "Idle")
    rec.refused("Trackball", CAMERA, 1)
    rec.check("final.camera.zoom", "approx", 1.0, 0.02)
    expect_pan(rec)
    expect_rotation(rec, tol_deg=0.0)
    expect_moved_planes(rec, {"x": k, "y": k})



LANGUAGE = """\
## The `expect` header

Each log's header has an `"expect"` object (the reader ignores unknown header keys);
`tests/test_recordings.py` replays the log and checks it:

- `path` — the exact list of the `to` states of every transition, in order.
- `commands` — the exact set of command names that occur (no others may).
- `users` — on a wall several people share, instead of `path`: for each person (user numbers
  in the order of their first touch, no others may act) the exact `path` of their
  transitions, the exact set of their `commands` and their final `selection_mode` (the
  `--final` JSON's `users`).  A refused gesture is a `present` filter on its transition
  (`{"to": "Trackball", "user": 2, "refused": "camera", "held_by": 1}`).
- `present` / `absent` — filters on trace items (`{"command": "move_plane", "axis": "x"}`,
  `{"to": "Invalid"}`): each `present` filter matches at least one item, each `absent` none.
- `stats` — pipeline counters `dropped_samples`, `id_swaps`, `ghosts`, `retained_lifts`;
  any not named must be 0.
- `checks` — `[quantity, op, args...]` where quantity is
  `final.<dotted path>` into the `--final` JSON (list indices allowed: `final.boxes.1.center`),
  `count.<command>`, `sum.<command>.<field>[.<i>]`, `maxabs.<command>.<field>[.<i>]`, or
  `stats.<counter>`; and op is one of `==`, `!=`, `<`, `<=`, `>`, `>=`,
  `approx VALUE TOL` (numbers, or lists element by element, absolute tolerance) and
  `rotation_deg QUAT TOL` (the final quaternion is within TOL degrees of QUAT, either sign).
- Implicitly: the final state is `Idle`, and whatever no listed command can change (pan, zoom,
  rotation, planes, boxes, spheres, selection mode; box sizes always, sphere radii unless
  `resize_sphere` is listed) equals the initial scene exactly.
- A header `"selection": "spheres"` replays the log with sphere regions instead of boxes
  (`touchframe replay` does the same unless `--selection` says otherwise).

Expected values come from the geometry each log was drawn with (`tools/make_recordings.py`),
with tolerances of 2.5 mm of finger travel (dejitter quantum, tremor) converted to the
quantity. At zoom 1 with the default MNI bounds, 1 mm of finger travel on the 650 mm high
board is mpu / 325 mm = K_MM mm in the scene's centre plane.
"""


def _describe(expect: dict[str, Any]) -> list[str]:
    lines = [f"- path: {' → '.join(expect['path'])}"] if "path" in expect else []
    for user, want in expect.get("users", {}).items():
        mode = ", selection mode on" if want["selection_mode"] else ""
        lines.append(f"- user {user}: {' → '.join(want['path'])} "
                     f"({', '.join(want['commands']) or 'no commands'}{mode})")
    lines.append(f"- commands: {', '.join(expect['commands']) or 'none'}")
    for key in ("present", "absent"):
        for item in expect.get(key, []):
            lines.append(f"- {key}: `{_json(item)}`")
    for name, value in expect.get("stats", {}).items():
        lines.append(f"- stats: {name} = {value}")
    for q, op, *args in expect.get("checks", []):
        if op == "approx":
            lines.append(f"- {q} ≈ {_json(args[0])} ± {args[1]:.3g}")
        elif op == "rotation_deg":
            lines.append(f"- {q} within {args[1]}° of {_json(args[0])}")
        else:
            lines.append(f"- {q} {op} {_json(args[0])}")
    return lines


def _json(value: Any) -> str:
    return json.dumps(value, ensure_ascii=False)


def build(name: str, title: str, board: Board, make: Callable[[Recording], None]
          ) -> tuple[Recording, list[Contact]]:
    rec = Recording(name, title, board)
    make(rec)
    return rec, rec.contacts()


def write_all(out: Path) -> list[Path]:
    out.mkdir(parents=True, exist_ok=True)
    written = []
    readme = ["# recordings", "",
              f"Synthetic touch logs (format v1), one per gesture and per glitch, written by "
              f"`{GENERATOR}` (do not edit by hand: change the generator and rerun it). Each "
              "header carries the outcome the log must produce; `tests/test_recordings.py` "
              "replays every log and checks it. All are 200 Hz logs of a SMART Board (1150 × 650 mm, "
              "two contacts) unless their entry names another surface or device.", "",
              LANGUAGE.replace("K_MM", f"{SMART.world_per_finger_mm():.4f}"), "## The logs", ""]
    for name, title, board, make in RECORDINGS:
        rec, contacts = build(name, title, board, make)
        expect = rec.expect_json()
        header = make_header(rec.board.surface, device=rec.board.device, note=title, generator=GENERATOR,
                             **rec.header_extra(), expect=expect)
        path = out / f"{name}.jsonl"
        write_touchlog(path, header, contacts)
        written.append(path)
        duration = contacts[-1].t - contacts[0].t
        readme += [f"### `{name}.jsonl` ({duration:.1f} s, {len(contacts)} samples)", "", title, ""]
        if board.device != DEVICE or (board.w, board.h) != (SMART.w, SMART.h):
            readme += [f"Surface {board.w:g} × {board.h:g} mm, device `{_json(board.device)}`.", ""]
        readme += [*_describe(expect), ""]
    (out / "README.md").write_text("\n".join(readme), encoding="utf-8")
    written.append(out / "README.md")
    return written


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--out", type=Path, default=ROOT / "recordings",
                        help="output folder (default: recordings/ of this checkout)")
    args = parser.parse_args(argv)
    for path in write_all(args.out):
        print(path)
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
