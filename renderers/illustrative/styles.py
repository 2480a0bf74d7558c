"""Hatching styles of the illustrative renderer: per object, from the scene file, to uniforms.

Why a module of its own: what a style *means* (directions, spacing, layers, which distance
function, how AO widens a stroke) is plain float64 arithmetic that tests can check without GL;
``hatching.glsl`` only evaluates it. The renderer asks ``hatch_uniforms`` once per frame.

Styles (a surface's ``hatching``): ``none`` and ``contour`` (silhouettes and creases only, no
interior ink), ``parallel`` (one layer), ``cross`` (layer 2 where AO < ``cross_below``, layer 3
where AO < ``dark_below``), ``stipple`` (AO-guided dots, world space: see ``hatching.glsl``).
Objects (``role == "object"``) get their own direction and spacing (``object_style``) unless
``IllustrativeRenderer.styles`` names them.

Far away (thesis brains sit near the origin; a scanner's affine may not): the G-buffer works
relative to ``origin`` (the scene centre snapped to ``ORIGIN_SNAP`` mm, exact in float32;
snapped, so a scene near the world origin, as every brain template is, uses plain world mm):
the vertices are shifted by -origin before a view matrix built for the shifted world in
float64, so view depths carry no cancellation of 1e5 mm numbers; the G-buffer keeps only
that depth, and the hatching rebuilds position - origin from the pixel and its depth
(``gbuffer_world.glsl``; ``renderers.illustrative.gbuffer.world_positions`` gives world mm),
and measures distances from the scene centre; the plane index's integer part at the
centre is removed here in float64 (``u_offset`` is only its fraction). So the index the
shader rounds is |c| / spacing with |c| <~ the scene radius, wherever the scene is, and the
rebuilt position is as exact as float32 at the eye distance: ~2^-24 D per pixel. Without the
origin (world mm in float32) strokes on a plane 1e5 mm away turn jagged from zoom ~100; with
it they stay as straight as at the world origin until the mesh's own float32 vertices are the
limit (tests/test_hatching_styles.py; jaggedness:
``touchframe.commands.bench.render_trades.jaggedness``).
"""

from __future__ import annotations

import math
from dataclasses import dataclass, replace
from typing import Any

import numpy as np

from renderers.base import RendererError, RenderStyle

MAX_OBJECTS = 16
"""Object ids the hatching style table holds; more surfaces: an error. The one source: the
renderer passes it to ``hatching.glsl`` and ``ssao.glsl`` (``stipple_surface.glsl``) as
``#define MAX_OBJECTS``, which they do not define themselves (tests/test_pass_uniforms.py)."""
LAYERS = 3
MAX_WIDTH_PX = 4
"""Widest stroke radius in render px (AO-widened included): the tile overlap counts on it."""
ORIGIN_SNAP = 1024.0
STYLE_CODES = {"none": 0, "contour": 0, "parallel": 1, "cross": 2, "stipple": 3}
"""Hatching styles this renderer draws (the x of the shaders' ``u_object``); others fall back to cross."""
INKED = ("parallel", "cross", "stipple")
"""Styles that need AO and the hatching pass."""
DISTANCES = {"plane": 0, "bent": 1, "cylinder": 2, "sphere": 3}
"""``HatchStyle.distance`` -> the shader's ``DISTANCE`` define (formulas in ``hatching.glsl``)."""


@dataclass(frozen=True)
class HatchStyle:
    spacing_px: float = 6.0
    """Line spacing in image pixels (the scene file's ``line_spacing_px``)."""
    width_px: int = 1
    """Stroke width = neighbourhood radius in image pixels (1: the 8-neighbourhood)."""
    plane1: tuple[float, float, float] = (1.0, 1.0, 0.35)
    plane2: tuple[float, float, float] = (1.0, -1.0, 0.35)
    plane3: tuple[float, float, float] = (0.0, 0.3, 1.0)
    """Third layer's direction (very dark creases)."""
    cross_below: float = 0.8
    """Second layer where AO is below this."""
    dark_below: float = 0.45
    """Third layer where AO is below this."""
    wide_px: float = 1.0
    """Extra stroke radius (image px) at AO 0, growing linearly below ``wide_below``."""
    wide_below: float = 0.8
    distance: str = "plane"
    """Distance function (``DISTANCES``): compiled in, one for the whole frame (the base style's)."""
    bend: float = 4.0
    """Bend radius L of the curved distance functions, in scene bounding radii."""
    stipple_base: float = 0.15
    """Stipple density (dots per cell) where AO = 1 ..."""
    stipple_gain: float = 1.5
    """... plus this times (1 - AO)."""
    dot_px: float = 1.0
    """Stipple dot radius in image px."""
    depth_jump: float = 0.02
    """Relative depth step that separates two surfaces (no strokes, a silhouette)."""
    crease_deg: float = 50.0
    """Normals turning more than this between neighbours draw a line."""

    @classmethod
    def from_scene(cls, style: RenderStyle) -> HatchStyle:
        """The scene file's ``[style]``: ``line_spacing_px`` and ``stroke_width_px``."""
        width = round(style.stroke_width_px)
        if not 1 <= width <= MAX_WIDTH_PX:
            raise RendererError(f"stroke_width_px {style.stroke_width_px:g} is outside 1..{MAX_WIDTH_PX}")
        if not style.line_spacing_px > 0:
            raise RendererError(f"line_spacing_px must be positive, got {style.line_spacing_px:g}")
        return cls(spacing_px=float(style.line_spacing_px), width_px=width)


OBJECT_PLANES = (((0.2, 1.0, 0.3), (1.0, -0.2, 0.3), (1.0, 1.0, 1.0)),
                 ((1.0, 0.4, -0.6), (-0.4, 1.0, 0.6), (0.0, 1.0, -1.0)),
                 ((0.6, 1.0, -0.5), (1.0, -0.6, 0.5), (0.0, 0.0, 1.0)))
OBJECT_SPACING = 0.75
"""Objects are hatched closer than their context (and in other directions), so they read
as separate things in black and white."""


def object_style(base: HatchStyle, index: int) -> HatchStyle:
    """The default style of the ``index``-th object surface."""
    p1, p2, p3 = OBJECT_PLANES[index % len(OBJECT_PLANES)]
    return replace(base, plane1=p1, plane2=p2, plane3=p3, spacing_px=base.spacing_px * OBJECT_SPACING)


def surface_styles(base: HatchStyle, surfaces: Any, named: dict[str, HatchStyle]) -> list[HatchStyle]:
    """One style per surface (scene order): ``named`` first, objects their own, else ``base``."""
    out, k = [], 0
    for s in surfaces:
        if s.name in named:
            out.append(named[s.name])
        elif s.role == "object":
            out.append(object_style(base, k))
        else:
            out.append(base)
        k += s.role == "object"
    return out


def unit(v: Any) -> np.ndarray:
    a = np.asarray(v, np.float64)
    n = np.linalg.norm(a)
    if not n > 0:
        raise RendererError(f"hatching direction {tuple(v)} has no length")
    return a / n


def cylinder_axis(n: np.ndarray) -> np.ndarray:
    """Axis of the cylinders of direction ``n``: perpendicular to it, as near world z as may be."""
    ref = np.array([0.0, 0.0, 1.0]) if abs(n[2]) < 0.9 else np.array([0.0, 1.0, 0.0])
    a = ref - n * float(ref @ n)
    return a / np.linalg.norm(a)


def gbuffer_origin(center: Any) -> np.ndarray:
    """The scene centre snapped to ``ORIGIN_SNAP`` mm: subtracted from every stored position."""
    return np.round(np.asarray(center, np.float64) / ORIGIN_SNAP) * ORIGIN_SNAP


def stroke_radii(base: HatchStyle, pixel_scale: float) -> tuple[int, int]:
    """(radius where AO = 1, extra radius at AO = 0) in render px, the sum within MAX_WIDTH_PX."""
    width = round(base.width_px * pixel_scale)
    if not 1 <= width <= MAX_WIDTH_PX:
        raise RendererError(f"stroke width {base.width_px} px x{pixel_scale:g} supersampling "
                            f"is outside 1..{MAX_WIDTH_PX} render px")
    return width, max(0, min(MAX_WIDTH_PX - width, round(base.wide_px * pixel_scale)))


def hatch_uniforms(base: HatchStyle, styles: dict[int, tuple[str, HatchStyle]], center: Any,
                   radius: float, mm_per_image_px: float, pixel_scale: float) -> dict[str, Any]:
    """Uniform values of ``hatching.glsl`` (and the SSAO pass's surface stipples); ``styles``:
    object id -> (hatching name, style). ``u_object``: per object (style code, cross_below,
    dark_below, 1 / spacing). Every key is a uniform some variant declares (tests/test_pass_uniforms.py)."""
    if base.distance not in DISTANCES:
        raise RendererError(f"hatching distance {base.distance!r} is not one of {', '.join(DISTANCES)}")
    center = np.asarray(center, np.float64)
    curved = DISTANCES[base.distance] >= 2
    planes = np.zeros((MAX_OBJECTS * LAYERS, 3))
    axes = np.zeros((MAX_OBJECTS * LAYERS, 3))
    offsets = np.zeros(MAX_OBJECTS * LAYERS)
    inv_spacing = np.ones(MAX_OBJECTS)
    codes = np.zeros(MAX_OBJECTS, np.int32)
    cross_below = np.zeros(MAX_OBJECTS)
    dark_below = np.zeros(MAX_OBJECTS)
    for oid, (name, st) in styles.items():
        spacing = st.spacing_px * mm_per_image_px
        inv_spacing[oid] = 1.0 / spacing
        codes[oid] = STYLE_CODES.get(name, STYLE_CODES["cross"])
        cross_below[oid], dark_below[oid] = st.cross_below, st.dark_below
        for k, p in enumerate((st.plane1, st.plane2, st.plane3)):
            n = unit(p)
            planes[oid * LAYERS + k] = n
            axes[oid * LAYERS + k] = cylinder_axis(n)
            # the index's integer part at the centre, removed in float64 (see "Far away")
            offsets[oid * LAYERS + k] = 0.0 if curved else math.fmod(float(center @ n) / spacing, 1.0) % 1.0
    width, wide = stroke_radii(base, pixel_scale)
    origin = gbuffer_origin(center)
    objects = np.zeros((MAX_OBJECTS, 4))  # per object, one vec4 for the ink and SSAO passes
    objects[:, 0], objects[:, 1], objects[:, 2], objects[:, 3] = codes, cross_below, dark_below, inv_spacing
    return {"u_plane": planes, "u_axis": axes, "u_offset": offsets, "u_inv_spacing": inv_spacing,
            "u_object": objects,
            "u_centre": tuple(float(c) for c in center - origin),
            "u_bend_mm": float(base.bend * radius), "u_width": width, "u_wide": wide,
            "u_wide_below": float(base.wide_below), "u_dot_mm": float(base.dot_px * mm_per_image_px),
            "u_stipple_base": float(base.stipple_base), "u_stipple_gain": float(base.stipple_gain),
            "u_depth_jump": float(base.depth_jump),
            "u_crease_cos": float(np.cos(np.radians(base.crease_deg)))}


def layer_uniforms(values: dict[str, Any], view: Any, center: Any) -> dict[str, Any]:
    """``u_layer`` of ``hatching.glsl`` (DISTANCE 0) from ``hatch_uniforms``'s ``values``: per
    object and layer, xyz = R n / spacing (R the view rotation) and w = the index's bracket
    fract(n . (eye - centre) / spacing + offset), float64 here.

    Why: with the view position v of a pixel (depth times its ray), the plane index is
    D = (R n / spacing) . v + w, one 3x3 product per neighbour for all layers and no world
    position; the bracket carries the eye's distance from the centre, whose integer part only
    renumbers the planes (a stroke is where floor(D) changes), so it is dropped here and the
    shader's index stays below the view depth over the spacing, wherever the scene is.

    Stereo: this is the one hatching input taken from the eye's own view, and rightly so: R and
    the eye are the frame the shader's v is measured in, while the planes themselves
    (n . (x - centre) / spacing + offset over world points x) depend on neither, so both eyes
    ink the same surface points (the spacing comes from the cyclopean view, ``frame_uniforms``).
    """
    from renderers.illustrative.gbuffer import eye_minus_origin

    rotation = np.asarray(view.view_matrix, np.float64)[:3, :3]
    to_eye = eye_minus_origin(view, center)  # eye - centre, float64
    planes = np.asarray(values["u_plane"], np.float64)
    inv = np.repeat(np.asarray(values["u_inv_spacing"], np.float64), LAYERS)
    layer = np.empty((MAX_OBJECTS * LAYERS, 4))
    layer[:, :3] = (planes @ rotation.T) * inv[:, None]
    layer[:, 3] = np.mod(planes @ to_eye * inv + np.asarray(values["u_offset"], np.float64), 1.0)
    return {"u_layer": layer}


def frame_uniforms(base: HatchStyle, styles: dict[int, tuple[str, HatchStyle]], center: Any, radius: float,
                   background: Any, view: Any, mm_per_image_px: float) -> dict[str, Any]:
    """Everything the SSAO and ink passes take from the styles this frame, one bag for both (each
    program takes the uniforms its variant declares): ``hatch_uniforms``, ``layer_uniforms``, the
    G-buffer's ``gbuffer_world.glsl`` uniforms, the silhouettes' ring and the paper."""
    from renderers.illustrative.gbuffer import world_uniforms

    values = hatch_uniforms(base, styles, center, radius, mm_per_image_px, view.pixel_scale)
    values.update(world_uniforms(view, gbuffer_origin(center)))  # gbuffer_world.glsl
    values.update(layer_uniforms(values, view, center))  # DISTANCE 0: the layers in view space
    values.update(u_edge_px=max(1, round(view.pixel_scale)), u_paper=tuple(float(c) for c in background[:3]))
    # view -> world is R^T: R's rows written row-major are R^T's columns, as GLSL reads a mat3
    values["u_view_to_world"] = np.ascontiguousarray(view.view_matrix[:3, :3], np.float32).tobytes()
    return values
