"""The overlay's geometry, pure numpy: what to draw, in whole-image pixels (x right, y down).

Why pure functions: the frame, the icons, the plane lines and the boxes are numbers a test can
check without GL (a border 5 % wide on a 200 px image has its inner edge at 10 px); the GL
side (``painter``) only turns the ``Stroke``s and ``Fill``s into triangles and draws them.

Why whole-image pixels: the gesture machine's hints are in normalized surface coordinates (the
whole image); a tile of a big image (``View.crop``) draws the same shapes shifted by its
``View.origin_px``, so a line crossing a tile seam continues exactly.

Looks (black-and-white first: the pen-and-ink image is printed in B/W): the frame is a thin
gray line at the inner edge of the border band with ticks marking the corner squares, so the
picture inside stays clean; glyphs, boxes and sphere outlines are black; the active element (the
decided edge gesture, the zoom corner, the chosen plane, the lit box face, the grabbed sphere) is
drawn in one accent colour
dark enough to stay black in a 1-bit print (``renderers.png.to_bw``).

Several people at one wall: each person's hints (icons, plane lines, lit box face or sphere)
and a touch mark at each of their fingers are drawn in their own line pattern (``PATTERNS``,
by user number), since colour would vanish in the print and the screen is ink on paper; a
gesture refused because another person holds what it needs gets its touch marks struck
through.  One person's hints carry no user and are drawn exactly as before.
"""

from __future__ import annotations

import math
from typing import TYPE_CHECKING, NamedTuple

import numpy as np

if TYPE_CHECKING:
    from renderers.view import View
    from touchframe.gestures.overlay import Overlay, PlaneLine
    from touchframe.scene import Box, Sphere

Rgba = tuple[float, float, float, float]

INK: Rgba = (0.0, 0.0, 0.0, 1.0)
FRAME: Rgba = (0.45, 0.45, 0.45, 1.0)
ACCENT: Rgba = (0.0, 0.33, 0.85, 1.0)
"""Luminance 0.30 (Rec. 709): black in a 1-bit print, blue on screen."""
LIT: Rgba = (0.0, 0.33, 0.85, 0.25)
PAPER: Rgba = (1.0, 1.0, 1.0, 1.0)
HALO_PX = 1.0
"""Lines drawn over the picture (boxes, plane lines) get a white rim this wide on both sides, so
they stay legible on black hatching."""

FRAME_WIDTH = 1.0
LINE_WIDTH = 1.5
ACTIVE_WIDTH = 2.5
"""Line widths in image pixels (times ``View.pixel_scale``)."""
ICON_MIN_PX = 12.0
"""Smallest icon half-size: a thin border band on a small image still gets a readable icon."""
PLANE_LINE_FRACTION = 0.2
"""A plane line of screen length 1 (axis in the view plane) reaches this fraction of the image
height either side of the second finger (shorter as the axis turns towards the eye)."""

PATTERNS = ("solid", "dashed", "dotted", "double", "hatched")
"""The line of user 1, 2, …, 5 (then round again): five that stay apart at a glance and in a
1-bit print, as long runs of ink, runs of 6 px, single dots, two thin lines, ticks across."""
DASH_PX = (6.0, 4.0)
"""A dashed line's ink and gap lengths (image px, times the scale)."""
DOT_GAP = 2.5
"""A dotted line's gap, in line widths: a dot is as long as the line is wide."""
DOUBLE_PX = (1.0, 1.75)
"""A double line: each line's width and its centre's offset from the stroke's."""
HATCH_PX = (4.0, 3.0)
"""A hatched line: the ticks' spacing along it, and how far each reaches either side."""
PATTERN_MIN_PX = 16.0
"""Strokes shorter than this stay solid (axis letters, arrow tips): a dash there reads as noise."""
TOUCH_MARK_PX = 14.0
"""Radius of the ring at each finger of a person (times the scale): outside a fingertip."""

EDGE_NORMALS = {"top": (0.0, 1.0), "bottom": (0.0, -1.0), "left": (1.0, 0.0), "right": (-1.0, 0.0)}
"""Inward normal of each edge, image pixels (y down)."""


class Stroke(NamedTuple):
    """A polyline, ``width`` px wide (square caps, so joined segments leave no gap)."""

    points: np.ndarray
    width: float
    color: Rgba
    closed: bool = False


class Fill(NamedTuple):
    """Filled triangles, (3k, 2) corners."""

    triangles: np.ndarray
    color: Rgba


class Shapes(NamedTuple):
    strokes: list[Stroke]
    fills: list[Fill]

    def __bool__(self) -> bool:
        return bool(self.strokes or self.fills)


# -- the frame -------------------------------------------------------------------------------------


def with_halo(strokes: list[Stroke], scale: float = 1.0) -> list[Stroke]:
    """White copies ``HALO_PX`` wider on each side first, then the strokes themselves."""
    halos = [Stroke(s.points, s.width + 2.0 * HALO_PX * scale, PAPER, s.closed) for s in strokes]
    return halos + strokes


def frame_rect(border: tuple[float, float], size: tuple[float, float]) -> tuple[float, float, float, float]:
    """(x0, y0, x1, y1): the inner edge of the border band (fractions ``border`` of the size)."""
    w, h = size
    bx, by = border[0] * w, border[1] * h
    return bx, by, w - bx, h - by


def snap(v: float) -> float:
    """The nearest pixel centre: a 1-px line there inks one whole pixel row (crisp, and its gray
    stays black in a 1-bit print) instead of two half-covered ones."""
    return math.floor(v) + 0.5


def frame_shapes(border: tuple[float, float], size: tuple[float, float], scale: float = 1.0) -> Shapes:
    """The inner edge of the band, and ticks from its corners to the image edge (the corner squares
    where a touch zooms)."""
    x0, y0, x1, y1 = (snap(v) for v in frame_rect(border, size))
    w, h = size
    width = FRAME_WIDTH * scale
    strokes = [Stroke(np.array([(x0, y0), (x1, y0), (x1, y1), (x0, y1)]), width, FRAME, closed=True)]
    for cx, cy, ex, ey in ((x0, y0, 0.0, 0.0), (x1, y0, w, 0.0), (x1, y1, w, h), (x0, y1, 0.0, h)):
        strokes.append(Stroke(np.array([(cx, cy), (ex, cy)]), width, FRAME))
        strokes.append(Stroke(np.array([(cx, cy), (cx, ey)]), width, FRAME))
    return Shapes(strokes, [])


def icon_half_size(border: tuple[float, float], size: tuple[float, float], scale: float = 1.0) -> float:
    """Half the side of an edge or corner icon: about half the band, at least ``ICON_MIN_PX``."""
    band = min(border[0] * size[0], border[1] * size[1])
    return max(0.6 * band, ICON_MIN_PX * scale)


# -- glyphs ------------------------------------------------------------------------------------------


def arrow_head(tip: np.ndarray, direction: np.ndarray, length: float, color: Rgba) -> Fill:
    """A filled triangle pointing along ``direction`` with its tip at ``tip``."""
    d = direction / np.linalg.norm(direction)
    n = np.array([-d[1], d[0]])
    base = tip - d * length
    return Fill(np.array([tip, base + n * 0.6 * length, base - n * 0.6 * length]), color)


def double_arrow(a: np.ndarray, b: np.ndarray, head: float, width: float, color: Rgba) -> Shapes:
    """A shaft from a to b with a head at both ends."""
    d = b - a
    unit = d / np.linalg.norm(d)
    shaft = Stroke(np.array([a + unit * head * 0.8, b - unit * head * 0.8]), width, color)
    return Shapes([shaft], [arrow_head(b, d, head, color), arrow_head(a, -d, head, color)])


def arc_arrow(center: np.ndarray, radius: float, mid: np.ndarray, span_deg: float, head: float,
              width: float, color: Rgba, segments: int = 16) -> Shapes:
    """An arc of ``radius`` around ``center`` whose middle points along unit ``mid``, ``span_deg``
    either side, with a head at both ends (tangent to the arc)."""
    base = math.atan2(mid[1], mid[0])
    span = math.radians(span_deg)
    trim = head * 0.8 / radius  # the shaft stops where the heads begin
    angles = np.linspace(base - span + trim, base + span - trim, segments + 1)
    points = center + radius * np.stack([np.cos(angles), np.sin(angles)], axis=1)
    fills = []
    for a, sign in ((base + span, 1.0), (base - span, -1.0)):
        tip = center + radius * np.array([math.cos(a), math.sin(a)])
        tangent = sign * np.array([-math.sin(a), math.cos(a)])
        fills.append(arrow_head(tip, tangent, head, color))
    return Shapes([Stroke(points, width, color)], fills)


def edge_icon_center(edge: str, x: float, y: float, border: tuple[float, float],
                     size: tuple[float, float], scale: float = 1.0) -> np.ndarray:
    """Where the edge icon goes: at the touch's place along the edge, just inside the band
    (beside the finger, not under it)."""
    w, h = size
    half = icon_half_size(border, size, scale)
    if edge in ("top", "bottom"):
        depth = border[1] * h + 1.6 * half
        return np.array([x * w, depth if edge == "top" else h - depth])
    depth = border[0] * w + 1.6 * half
    return np.array([depth if edge == "left" else w - depth, y * h])


def edge_icon(edge: str, kind: str, x: float, y: float, border: tuple[float, float],
              size: tuple[float, float], scale: float = 1.0) -> Shapes:
    """Translate: a double arrow across the edge; rotate: a curved double arrow along it;
    undecided: both, in ink (the decided one is drawn alone, in the accent colour)."""
    if edge not in EDGE_NORMALS:
        return Shapes([], [])
    half = icon_half_size(border, size, scale)
    c = edge_icon_center(edge, x, y, border, size, scale)
    n = np.array(EDGE_NORMALS[edge])
    color = INK if kind == "undecided" else ACCENT
    width = (LINE_WIDTH if kind == "undecided" else ACTIVE_WIDTH) * scale
    head = 0.45 * half
    out = Shapes([], [])
    if kind in ("translate", "undecided"):
        part = double_arrow(c - n * half, c + n * half, head, width, color)
        out.strokes.extend(part.strokes)
        out.fills.extend(part.fills)
    if kind in ("rotate", "undecided"):
        radius = 2.2 * half  # rotation about the screen centre, which lies inward of the edge
        part = arc_arrow(c + n * radius, radius, -n, 28.0, head, width, color)
        out.strokes.extend(part.strokes)
        out.fills.extend(part.fills)
    return out


def zoom_icon(corner: str, border: tuple[float, float], size: tuple[float, float],
              scale: float = 1.0) -> Shapes:
    """A magnifier just inside the corner square: '+' at the top corners (zoom in), '-' at the
    bottom ones (zoom out), handle towards the corner."""
    parts = corner.split("-")
    if len(parts) != 2 or parts[0] not in ("top", "bottom") or parts[1] not in ("left", "right"):
        return Shapes([], [])
    w, h = size
    half = icon_half_size(border, size, scale)
    sx = 1.0 if parts[1] == "left" else -1.0
    sy = 1.0 if parts[0] == "top" else -1.0
    cx = (border[0] * w + 1.6 * half) if sx > 0 else w - (border[0] * w + 1.6 * half)
    cy = (border[1] * h + 1.6 * half) if sy > 0 else h - (border[1] * h + 1.6 * half)
    c = np.array([cx, cy])
    r = 0.7 * half
    width = ACTIVE_WIDTH * scale
    angles = np.linspace(0.0, 2.0 * math.pi, 25)[:-1]
    ring = Stroke(c + r * np.stack([np.cos(angles), np.sin(angles)], axis=1), width, ACCENT, closed=True)
    toward = -np.array([sx, sy]) / math.sqrt(2.0)  # to the corner
    handle = Stroke(np.array([c + toward * r, c + toward * (r + 0.8 * half)]), width * 1.4, ACCENT)
    across, up = np.array([0.45 * r, 0.0]), np.array([0.0, 0.45 * r])
    strokes = [ring, handle, Stroke(np.array([c - across, c + across]), width, ACCENT)]
    if sy > 0:
        strokes.append(Stroke(np.array([c - up, c + up]), width, ACCENT))
    return Shapes(strokes, [])


_LETTERS = {
    "x": [[(-1, -1), (1, 1)], [(-1, 1), (1, -1)]],
    "y": [[(-1, -1), (0, 0)], [(1, -1), (0, 0), (0, 1)]],
    "z": [[(-1, -1), (1, -1), (-1, 1), (1, 1)]],
}
"""Axis labels as strokes in a [-1, 1]^2 box, y down."""


def letter(name: str, center: np.ndarray, half: float, width: float, color: Rgba) -> list[Stroke]:
    return [Stroke(center + half * np.asarray(p, dtype=np.float64), width, color)
            for p in _LETTERS.get(name, [])]


def plane_line_segments(lines: tuple[PlaneLine, ...], origin: tuple[float, float],
                        size: tuple[float, float]) -> list[tuple[str, np.ndarray, np.ndarray]]:
    """(axis, start, end) in image px of each enabled line: through the second finger, along
    its screen direction (du, dv) (view units, y up; both axes H / 2 px per unit), reaching
    ``PLANE_LINE_FRACTION`` of the image height times the direction's length either side."""
    w, h = size
    o = np.array([origin[0] * w, origin[1] * h])
    out = []
    for line in lines:
        if not line.enabled or math.hypot(line.du, line.dv) <= 1e-12:
            continue
        d = np.array([line.du, -line.dv]) * PLANE_LINE_FRACTION * h
        out.append((line.axis, o - d, o + d))
    return out


def plane_lines_shapes(lines: tuple[PlaneLine, ...], origin: tuple[float, float], chosen: str | None,
                       border: tuple[float, float], size: tuple[float, float], scale: float = 1.0) -> Shapes:
    """The lines (the chosen one in the accent colour, wider), each labelled at its + end, and a
    ring where the second finger is."""
    half = icon_half_size(border, size, scale)
    strokes: list[Stroke] = []
    for axis, a, b in plane_line_segments(lines, origin, size):
        active = axis == chosen
        color = ACCENT if active else INK
        width = (ACTIVE_WIDTH if active else LINE_WIDTH) * scale
        strokes.append(Stroke(np.array([a, b]), width, color))
        unit = (b - a) / np.linalg.norm(b - a)
        strokes += letter(axis, b + unit * 0.9 * half, 0.35 * half, LINE_WIDTH * scale, color)
    if strokes:
        o = np.array([origin[0] * size[0], origin[1] * size[1]])
        angles = np.linspace(0.0, 2.0 * math.pi, 17)[:-1]
        ring = o + 0.5 * half * np.stack([np.cos(angles), np.sin(angles)], axis=1)
        strokes.append(Stroke(ring, LINE_WIDTH * scale, INK, closed=True))
    return Shapes(with_halo(strokes, scale), [])


# -- whose is whose --------------------------------------------------------------------------------


def pattern_of(user: int | None) -> str:
    """The pattern of a person's hints: solid for one person at the wall (``user`` None)."""
    return "solid" if user is None else PATTERNS[(user - 1) % len(PATTERNS)]


def _path(stroke: Stroke) -> tuple[np.ndarray, np.ndarray]:
    """The stroke's points (closed ones back to the start) and the arclength at each."""
    pts = np.asarray(stroke.points, dtype=np.float64)
    if stroke.closed and len(pts) > 2:
        pts = np.vstack([pts, pts[:1]])
    return pts, np.concatenate([[0.0], np.cumsum(np.linalg.norm(np.diff(pts, axis=0), axis=1))])


def _at(pts: np.ndarray, arc: np.ndarray, s: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Points and unit normals at arclengths ``s`` along the path."""
    i = np.clip(np.searchsorted(arc, s, side="right") - 1, 0, len(pts) - 2)
    seg = pts[i + 1] - pts[i]
    length = np.maximum(arc[i + 1] - arc[i], 1e-12)
    p = pts[i] + seg * ((s - arc[i]) / length)[:, None]
    u = seg / length[:, None]
    return p, np.stack([-u[:, 1], u[:, 0]], axis=1)


def _runs(stroke: Stroke, pts: np.ndarray, arc: np.ndarray, ink: float, gap: float) -> list[Stroke]:
    """Pieces ``ink`` px long (caps included) every ``ink + gap`` px along the path."""
    centre = max(ink - stroke.width, 1e-3)  # square caps add half the width at each end
    out = []
    for start in np.arange(0.5 * stroke.width, arc[-1], ink + gap):
        end = min(start + centre, arc[-1])
        inner = arc[(arc > start) & (arc < end)]
        s = np.concatenate([[start], inner, [max(end, start + 1e-3)]])
        out.append(Stroke(_at(pts, arc, s)[0], stroke.width, stroke.color))
    return out


def _offset(pts: np.ndarray, arc: np.ndarray, d: float) -> np.ndarray:
    """The path moved ``d`` px along its normal (averaged at the joints)."""
    seg = np.diff(pts, axis=0) / np.maximum(np.diff(arc), 1e-12)[:, None]
    normals = np.stack([-seg[:, 1], seg[:, 0]], axis=1)
    at = np.vstack([normals[:1], normals[:-1] + normals[1:], normals[-1:]])
    if np.allclose(pts[0], pts[-1]):  # a closed path: the joint at its start has both
        at[0] = at[-1] = normals[0] + normals[-1]
    return pts + d * at / np.maximum(np.linalg.norm(at, axis=1), 1e-12)[:, None]


def patterned(strokes: list[Stroke], pattern: str, scale: float = 1.0) -> list[Stroke]:
    """``strokes`` drawn in ``pattern`` (``PATTERNS``); solid ones and short ones as they are."""
    if pattern == "solid":
        return strokes
    out: list[Stroke] = []
    for stroke in strokes:
        pts, arc = _path(stroke)
        if arc[-1] < PATTERN_MIN_PX * scale:
            out.append(stroke)
        elif pattern == "dashed":
            out += _runs(stroke, pts, arc, DASH_PX[0] * scale, DASH_PX[1] * scale)
        elif pattern == "dotted":
            out += _runs(stroke, pts, arc, stroke.width, DOT_GAP * stroke.width)
        elif pattern == "double":
            width, d = DOUBLE_PX[0] * scale, DOUBLE_PX[1] * scale
            out += [Stroke(_offset(pts, arc, side * d), width, stroke.color) for side in (-1.0, 1.0)]
        else:  # hatched: the line, and ticks across it
            spacing, reach = HATCH_PX[0] * scale, HATCH_PX[1] * scale
            p, n = _at(pts, arc, np.arange(0.5 * spacing, arc[-1], spacing))
            out.append(Stroke(stroke.points, min(stroke.width, LINE_WIDTH * scale), stroke.color,
                              stroke.closed))
            out += [Stroke(np.array([a - v * reach, a + v * reach]), FRAME_WIDTH * scale, stroke.color)
                    for a, v in zip(p, n, strict=True)]
    return out


def fan(rim: np.ndarray, color: Rgba) -> Fill:
    """The inside of a closed outline (convex, around its mean), as triangles."""
    centre = rim.mean(axis=0)
    nxt = np.roll(rim, -1, axis=0)
    return Fill(np.stack([np.broadcast_to(centre, rim.shape), rim, nxt], axis=1).reshape(-1, 2), color)


def disc(center: np.ndarray, radius: float, color: Rgba, segments: int = 24) -> Fill:
    angles = np.linspace(0.0, 2.0 * math.pi, segments, endpoint=False)
    return fan(center + radius * np.stack([np.cos(angles), np.sin(angles)], axis=1), color)


def touch_marks(fingers: tuple[tuple[float, float], ...], pattern: str, refused: bool,
                size: tuple[float, float], scale: float = 1.0) -> Shapes:
    """A ring in the person's pattern around each finger, on a paper disc (so the pattern reads
    on hatching as on paper); struck through with a cross while the gesture is refused."""
    radius, width = TOUCH_MARK_PX * scale, ACTIVE_WIDTH * scale
    angles = np.linspace(0.0, 2.0 * math.pi, 49)[:-1]
    circle = np.stack([np.cos(angles), np.sin(angles)], axis=1)
    out = Shapes([], [])
    for x, y in fingers:
        c = np.array([x * size[0], y * size[1]])
        out.fills.append(disc(c, radius + 2.0 * width + HATCH_PX[1] * scale, PAPER))
        out.strokes.extend(patterned([Stroke(c + radius * circle, width, INK, closed=True)], pattern, scale))
        if refused:
            k = radius * math.sqrt(0.5)
            for d in (np.array([k, k]), np.array([k, -k])):
                out.strokes.append(Stroke(np.array([c - d, c + d]), width, INK))
    return out


# -- boxes ------------------------------------------------------------------------------------------

BOX_EDGES = tuple((i, i ^ bit) for i in range(8) for bit in (1, 2, 4) if i < i ^ bit)
"""The 12 edges of a box as corner index pairs (corner i has bit k set: + side on axis k)."""


def box_corners(box: Box) -> np.ndarray:
    """(8, 3) world mm; corner i is on the + side of axis k when bit k of i is set."""
    c = np.asarray(box.center, dtype=np.float64)
    half = 0.5 * np.asarray(box.size, dtype=np.float64)
    signs = np.array([[1.0 if i >> k & 1 else -1.0 for k in range(3)] for i in range(8)])
    return c + signs * half


def box_face(axis: int, sign: int) -> tuple[int, int, int, int]:
    """Corner indices of the face on the ``sign`` side of ``axis``, in order around it."""
    bit = 1 << axis
    others = [1 << k for k in range(3) if k != axis]
    base = bit if sign > 0 else 0
    return (base, base | others[0], base | others[0] | others[1], base | others[1])


def project(view: View, points: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """(N, 2) whole-image pixels of world points and whether each lies in front of the near
    plane (those behind would project through the eye)."""
    p = np.asarray(points, dtype=np.float64).reshape(-1, 3)
    depth = -(np.hstack([p, np.ones((len(p), 1))]) @ view.view_matrix.T)[:, 2]
    px = view.world_to_pixel(p) + np.asarray(view.origin_px, dtype=np.float64)
    return px, depth >= view.near


def box_shapes(view: View, boxes: tuple[Box, ...], scale: float = 1.0,
               lit_faces: tuple[tuple[tuple[int, int, int], str], ...] = ()) -> Shapes:
    """Each box's 12 edges (edges with a corner behind the near plane are left out), and each lit
    face filled and outlined in the accent colour; ``lit_faces``: (face, pattern) each, where
    several people each hold a box."""
    strokes: list[Stroke] = []
    fills: list[Fill] = []
    for index, box in enumerate(boxes):
        px, ok = project(view, box_corners(box))
        for i, j in BOX_EDGES:
            if ok[i] and ok[j]:
                strokes.append(Stroke(px[[i, j]], LINE_WIDTH * scale, INK))
        for (box_index, axis, sign), pattern in lit_faces:
            face = list(box_face(axis, sign)) if box_index == index and axis in (0, 1, 2) else None
            if face is not None and ok[face].all():
                quad = px[face]
                fills.append(Fill(quad[[0, 1, 2, 0, 2, 3]], LIT))
                outline = Stroke(quad, ACTIVE_WIDTH * scale, ACCENT, closed=True)
                strokes += patterned([outline], pattern, scale)
    return Shapes(with_halo(strokes, scale), fills)


# -- spheres ----------------------------------------------------------------------------------------

SPHERE_SEGMENTS = 64
"""Points on a sphere's outline: under a pixel from the true curve at 100 px radius."""


def eye_position(view: View) -> np.ndarray:
    """(3,) world mm of the eye of ``view`` (its view matrix is a rigid motion)."""
    m = np.asarray(view.view_matrix, dtype=np.float64)
    return -m[:3, :3].T @ m[:3, 3]


def sphere_outline(view: View, sphere: Sphere, segments: int = SPHERE_SEGMENTS) -> np.ndarray | None:
    """(segments, 2) whole-image pixels of the sphere's silhouette, or None when the eye is
    inside it or part of the outline lies behind the near plane.

    The silhouette is exact under perspective: the circle where the cone of rays from the eye
    touches the sphere (centre c + w r²/|w|², radius r √(1 − r²/|w|²), w = eye − c, in the plane
    perpendicular to w), projected; an ellipse on screen, a circle on the view axis."""
    c = np.asarray(sphere.center, dtype=np.float64)
    r = float(sphere.radius)
    w = eye_position(view) - c
    dist = float(np.linalg.norm(w))
    if not dist > r:
        return None
    axis = w / dist
    ring_center = c + axis * (r * r / dist)
    ring_radius = r * math.sqrt(max(0.0, 1.0 - (r / dist) ** 2))
    helper = np.eye(3)[int(np.argmin(np.abs(axis)))]
    e1 = np.cross(axis, helper)
    e1 /= np.linalg.norm(e1)
    e2 = np.cross(axis, e1)
    angles = np.linspace(0.0, 2.0 * math.pi, segments, endpoint=False)
    ring = ring_center + ring_radius * (np.cos(angles)[:, None] * e1 + np.sin(angles)[:, None] * e2)
    px, ok = project(view, ring)
    return px if ok.all() else None


def sphere_shapes(view: View, spheres: tuple[Sphere, ...], scale: float = 1.0,
                  patterns: dict[int, str] | None = None) -> Shapes:
    """Each sphere's silhouette; each grabbed one (in ``patterns``: sphere -> its grabber's
    pattern) filled and outlined in the accent colour, as a lit box face is."""
    strokes: list[Stroke] = []
    fills: list[Fill] = []
    grabbed = patterns or {}
    for index, sphere in enumerate(spheres):
        px = sphere_outline(view, sphere)
        if px is None:
            continue
        if index in grabbed:
            fills.append(fan(px, LIT))
            outline = Stroke(px, ACTIVE_WIDTH * scale, ACCENT, closed=True)
            strokes += patterned([outline], grabbed[index], scale)
        else:
            strokes.append(Stroke(px, LINE_WIDTH * scale, INK, closed=True))
    return Shapes(with_halo(strokes, scale), fills)


# -- an approximate selection ----------------------------------------------------------------------

APPROX_PX = (7.0, 2.2, 4.0)
"""The "≈" mark: half its width, its waves' amplitude and the gap between its two waves (image px,
times the scale)."""
APPROX_OFFSET_PX = 6.0
"""How far beside a region's top-right extent the mark stands (clear of its outline)."""


def approx_mark(at: np.ndarray, scale: float = 1.0, segments: int = 12) -> list[Stroke]:
    """"≈" (two waves, one above the other) with its left end's middle at ``at``, in ink."""
    half, amp, gap = (v * scale for v in APPROX_PX)
    x = np.linspace(0.0, 2.0 * half, segments + 1)
    wave = -amp * np.sin(x * math.pi / half)  # y down: up first
    return [Stroke(np.stack([at[0] + x, at[1] + dy + wave], axis=1), LINE_WIDTH * scale, INK)
            for dy in (-0.5 * gap, 0.5 * gap)]


def approx_marks(outlines: list[np.ndarray], scale: float = 1.0) -> list[Stroke]:
    """A "≈" beside each region's outline ((N, 2) px), right of its top-right extent: the
    selection drawn is the display prefix's (``FrameState.approximate``), not yet exact."""
    out: list[Stroke] = []
    for px in outlines:
        if len(px):
            top_right = np.array([px[:, 0].max(), px[:, 1].min()])
            out += approx_mark(top_right + APPROX_OFFSET_PX * scale, scale)
    return out


def region_outlines(view: View) -> list[np.ndarray]:
    """The screen points of each shown region (box corners in front of the eye, sphere outlines)."""
    out = []
    if boxes_shown(view):
        for box in view.state.boxes:
            px, ok = project(view, box_corners(box))
            out.append(px[ok])
    if spheres_shown(view):
        for sphere in view.state.spheres:
            px = sphere_outline(view, sphere)
            if px is not None:
                out.append(px)
    return out


# -- all of it --------------------------------------------------------------------------------------


def people(view: View) -> tuple[Overlay, ...]:
    """The hints of everyone at the wall: the frame state's overlay and its ``others``."""
    ov = view.state.overlay
    return () if ov is None else (ov, *ov.others)


def boxes_shown(view: View) -> bool:
    """Boxes are drawn in selection mode (when boxes select) and while one is grabbed (a lit face)."""
    state = view.state
    grabbed = any(p.lit_face is not None for p in people(view))
    return bool(state.boxes) and ((state.selection_mode and state.selection == "boxes") or grabbed)


def spheres_shown(view: View) -> bool:
    """Spheres are drawn in selection mode when spheres select, and while one is grabbed."""
    state = view.state
    grabbed = any(p.lit_sphere is not None for p in people(view))
    return bool(state.spheres) and ((state.selection_mode and state.selection == "spheres") or grabbed)


def overlay_wanted(view: View) -> bool:
    """Whether ``overlay_shapes`` can draw anything: the frame never builds a painter otherwise."""
    return view.state.overlay is not None or boxes_shown(view) or spheres_shown(view)


def _extend(out: Shapes, part: Shapes) -> None:
    """Append ``part``'s strokes and fills to ``out``'s."""
    out.strokes.extend(part.strokes)
    out.fills.extend(part.fills)


def person_shapes(ov: Overlay, size: tuple[float, float], scale: float) -> Shapes:
    """One person's icons and plane lines, in their pattern, and their touch marks."""
    out = Shapes([], [])
    if ov.edge_icon is not None:
        edge, kind, x, y = ov.edge_icon
        _extend(out, edge_icon(edge, kind, x, y, ov.border, size, scale))  # type: ignore[arg-type]
    if ov.zoom_corner is not None:
        _extend(out, zoom_icon(ov.zoom_corner, ov.border, size, scale))  # type: ignore[arg-type]
    if ov.plane_lines and ov.plane_origin is not None:
        _extend(out, plane_lines_shapes(ov.plane_lines, ov.plane_origin, ov.chosen_plane,
                                        ov.border, size, scale))  # type: ignore[arg-type]
    if ov.user is None:
        return out
    pattern = pattern_of(ov.user)
    marks = touch_marks(ov.fingers, pattern, ov.refused is not None, size, scale)
    return Shapes(patterned(out.strokes, pattern, scale) + marks.strokes, out.fills + marks.fills)


def overlay_shapes(view: View) -> Shapes:
    """Everything the overlay draws for ``view`` (its ``state``), in whole-image pixels."""
    size = tuple(float(s) for s in view.image_size)
    scale = float(view.pixel_scale)
    out = Shapes([], [])
    ov: Overlay | None = view.state.overlay
    everyone = people(view)
    if boxes_shown(view):
        faces = tuple((p.lit_face, pattern_of(p.user)) for p in everyone if p.lit_face is not None)
        _extend(out, box_shapes(view, view.state.boxes, scale, faces))
    if spheres_shown(view):
        grabbed = {p.lit_sphere: pattern_of(p.user) for p in everyone if p.lit_sphere is not None}
        _extend(out, sphere_shapes(view, view.state.spheres, scale, grabbed))
    if view.state.approximate and view.state.selection_mode:
        out.strokes.extend(with_halo(approx_marks(region_outlines(view), scale), scale))
    if ov is not None:
        _extend(out, frame_shapes(ov.border, size, scale))  # type: ignore[arg-type]
    for person in everyone:
        _extend(out, person_shapes(person, size, scale))  # type: ignore[arg-type]
    return out


# -- triangles ----------------------------------------------------------------------------------------

VERTEX_LAYOUT = "2f 4f 2f"
"""Per vertex: image px (x, y), RGBA, (signed distance across the line px, half width px)."""
FLOATS_PER_VERTEX = 8


def tessellate(shapes: Shapes) -> np.ndarray:
    """(V, 8) float64 vertices, 3 per fill triangle, then 6 per line segment (``VERTEX_LAYOUT``):
    fills first, so a lit face tints the picture under its outline, not the outline.

    A segment becomes a quad ``width / 2 + 1`` px either side of the centre line (1 px for the
    fragment shader's coverage ramp, which anti-aliases the edge), extended by half the width
    at both ends (square caps)."""
    rows: list[np.ndarray] = []
    for f in shapes.fills:
        tri = np.asarray(f.triangles, dtype=np.float64).reshape(-1, 2)
        block = np.empty((len(tri), FLOATS_PER_VERTEX))
        block[:, 0:2] = tri
        block[:, 2:6] = f.color
        block[:, 6] = 0.0
        block[:, 7] = 1.0
        rows.append(block)
    starts, ends, style = [], [], []
    for s in shapes.strokes:
        pts = np.asarray(s.points, dtype=np.float64)
        if s.closed and len(pts) > 2:
            pts = np.vstack([pts, pts[:1]])
        starts.append(pts[:-1])
        ends.append(pts[1:])
        style.append(np.tile((*s.color, 0.5 * s.width), (len(pts) - 1, 1)))
    if starts:
        a, b, st = np.vstack(starts), np.vstack(ends), np.vstack(style)
        length = np.linalg.norm(b - a, axis=1)
        keep = length > 1e-9
        a, b, st, length = a[keep], b[keep], st[keep], length[keep]
        u = (b - a) / length[:, None]
        n = np.stack([-u[:, 1], u[:, 0]], axis=1)
        hw = st[:, 4:5]
        e = hw + 1.0
        a0, b0 = a - u * hw, b + u * hw
        quad = np.empty((len(a), 6, FLOATS_PER_VERTEX))
        for v, (p, side) in enumerate(((a0, -1.0), (a0, 1.0), (b0, 1.0), (a0, -1.0), (b0, 1.0), (b0, -1.0))):
            quad[:, v, 0:2] = p + n * (side * e)
            quad[:, v, 2:6] = st[:, 0:4]
            quad[:, v, 6] = side * e[:, 0]
            quad[:, v, 7] = hw[:, 0]
        rows.append(quad.reshape(-1, FLOATS_PER_VERTEX))
    return np.vstack(rows) if rows else np.empty((0, FLOATS_PER_VERTEX))
