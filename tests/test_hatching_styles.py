"""Hatching styles on llvmpipe: distance functions, AO-widened strokes, per-object styles."""

from __future__ import annotations

import math
from dataclasses import replace

import numpy as np
import pytest
from render_rig import BOUNDS, gl_context, projection, scene
from scipy import ndimage
from test_illustrative import VERTICAL, crossings, ink, quad, runs, tilted_plane

from renderers.base import RenderScene, RenderStyle
from renderers.frame import OffscreenFrame
from renderers.illustrative import HatchStyle, IllustrativeRenderer, SsaoStyle
from renderers.illustrative.gbuffer import read_ao
from renderers.illustrative.styles import DISTANCES
from renderers.passes import targets_of
from renderers.view import View
from touchframe.camera import Camera
from touchframe.commands.bench.render_trades import jaggedness

pytestmark = pytest.mark.gl
gl = pytest.fixture(scope="module", name="gl")(gl_context)
SIZE = 160
WIDE_AO = SsaoStyle(radius=0.3, max_radius_px=24, strength=3.0)
"""A wide AO disc, so the groove's crease is dark over several pixels (not only at its line)."""


def draw(gl, s, renderer, size=SIZE, camera=None):
    renderer.prepare(gl, s)
    image = OffscreenFrame(gl).render(renderer, projection(camera), (size, size), 1)
    return image


def groove(hatching: str, role: str = "context", name: str = "v"):
    """A 90-degree V groove z = |x| seen from above: a dark crease along the y axis."""
    h = 45.0
    return (quad(f"{name}l", [(-h, -h, h), (0, -h, 0), (0, h, 0), (-h, h, h)], hatching=hatching, role=role),
            quad(f"{name}r", [(0, -h, 0), (h, -h, h), (h, h, h), (0, h, 0)], hatching=hatching, role=role))


@pytest.mark.parametrize("distance", list(DISTANCES))
def test_each_distance_function_gives_the_spacing_and_unbroken_strokes(gl, distance):
    r = IllustrativeRenderer(hatch=replace(VERTICAL, distance=distance))
    image = draw(gl, scene([tilted_plane(0.0)]), r)
    r.release()
    window = ink(image)[30:130, 30:130]
    # spacing: every |grad d| is 1 at the centre, so strokes are 8 sqrt 2 px apart there
    row = window[50]
    starts = np.flatnonzero(np.diff(row.astype(np.int8)) == 1)
    central = np.diff(starts[np.abs(starts - 50) < 40])
    assert abs(np.median(central) - 8.0 * math.sqrt(2.0)) <= 1.5, (distance, central)
    # steady: neighbouring gaps differ by at most a pixel or two (no sudden bend)
    assert np.max(np.abs(np.diff(central))) <= 2, (distance, central)
    # connected: no stroke ends inside the window (a gap would leave two ends)
    assert stroke_ends(window) == 0, distance


def stroke_ends(window: np.ndarray) -> int:
    """Ink pixels with exactly one ink 8-neighbour, away from the window's border."""
    neighbours = ndimage.convolve(window.astype(np.int32), np.ones((3, 3), np.int32), mode="constant") - 1
    ends = window & (neighbours == 1)
    return int(ends[1:-1, 1:-1].sum())


def test_an_unknown_distance_is_a_one_line_error(gl):
    from renderers.base import RendererError

    with pytest.raises(RendererError, match="not one of plane, bent, cylinder, sphere"):
        IllustrativeRenderer(hatch=replace(VERTICAL, distance="spiral")).prepare(
            gl, scene([tilted_plane(0.0)]))


def stroke_widths(gl, style: HatchStyle):
    """Mean vertical ink-run length (horizontal strokes) in the groove's dark crease and on its
    open faces, with the AO the renderer computed."""
    r = IllustrativeRenderer(hatch=style, ssao=WIDE_AO)
    image = draw(gl, scene(groove("parallel")), r, size=128)
    ao = np.frombuffer(gl.targets.get("ao").read(), np.uint8).reshape(128, 128)[::-1] / 255.0
    r.release()
    view = View.from_projection(projection(), 128, 128)
    cx = int(view.world_to_pixel(np.array([[0.0, 0.0, 0.0]]))[0, 0])
    line = ink(image)
    dark = [x for x in range(cx - 12, cx + 13) if abs(x - cx) > 1 and ao[40:90, x].mean() < 0.7]
    open_ = [x for x in range(10, 118) if abs(x - cx) > 20 and ao[40:90, x].mean() > 0.97]
    width = {k: float(np.mean([n for x in xs for n in runs(line[30:100, x])])) for k, xs in
             (("dark", dark), ("open", open_))}
    return width, dark, open_


def test_strokes_widen_where_ao_is_dark(gl):
    horizontal = HatchStyle(spacing_px=8.0, plane1=(0.0, 1.0, 0.0))
    width, dark, open_ = stroke_widths(gl, horizontal)
    assert dark and open_, (dark, open_)
    assert width["dark"] >= width["open"] + 0.6, width
    assert 0.8 <= width["open"] <= 1.6, width
    flat, _, _ = stroke_widths(gl, replace(horizontal, wide_px=0.0))  # AO-independent width
    assert abs(flat["dark"] - flat["open"]) <= 0.35, flat


def test_cross_layers_and_the_third_layer_follow_ao(gl):
    fractions = {}
    for name, style in (("parallel", "parallel"), ("cross", "cross")):
        for dark_below in (0.0, 0.6):
            r = IllustrativeRenderer(hatch=HatchStyle(spacing_px=8.0, plane1=(0.0, 1.0, 0.0),
                                                      dark_below=dark_below, wide_px=0.0), ssao=WIDE_AO)
            image = draw(gl, scene(groove(style)), r, size=128)
            fractions[name, dark_below] = ink(image)[30:100, 58:70].mean()
            r.release()
    assert fractions["cross", 0.0] > fractions["parallel", 0.0] + 0.05, fractions
    assert fractions["cross", 0.6] > fractions["cross", 0.0] + 0.03, fractions
    assert fractions["parallel", 0.6] == fractions["parallel", 0.0], fractions


def side_by_side(left_hatching: str, right_hatching: str, right_role: str = "object"):
    """Two faces of z = 0 facing the camera: x < 0 a context surface, x > 0 another one."""
    h = 60.0
    left = quad("left", [(-h, -h, 0), (-2, -h, 0), (-2, h, 0), (-h, h, 0)], hatching=left_hatching)
    right = quad("right", [(2, -h, 0), (h, -h, 0), (h, h, 0), (2, h, 0)], hatching=right_hatching,
                 role=right_role)
    return left, right


def halves(image):
    line = ink(image)
    view = View.from_projection(projection(), SIZE, SIZE)
    (lx, _), (rx, _) = view.world_to_pixel(np.array([[-40.0, 0, 0], [40.0, 0, 0]]))
    return line[40:120, int(lx) - 15:int(lx) + 15], line[40:120, int(rx) - 15:int(rx) + 15]


def test_a_contour_object_has_no_interior_ink(gl):
    r = IllustrativeRenderer(hatch=VERTICAL)
    left, right = halves(draw(gl, scene(side_by_side("cross", "contour")), r))
    r.release()
    assert left.mean() > 0.05 and right.sum() == 0, (left.mean(), right.sum())


def test_object_spacing_and_direction_follow_its_style(gl):
    styles = {"right": replace(VERTICAL, spacing_px=16.0)}
    r = IllustrativeRenderer(hatch=VERTICAL, styles=styles)
    left, right = halves(draw(gl, scene(side_by_side("parallel", "parallel")), r))
    r.release()

    def per_row(a):
        return np.mean([np.count_nonzero(np.diff(row.astype(np.int8)) == 1) for row in a])

    assert per_row(left) == pytest.approx(2.0 * per_row(right), rel=0.3), (per_row(left), per_row(right))
    # no named style: an object gets its own direction, unlike the context beside it
    r = IllustrativeRenderer(hatch=VERTICAL)
    left, right = halves(draw(gl, scene(side_by_side("parallel", "parallel")), r))
    r.release()
    assert not np.array_equal(left, right)
    vertical = [np.mean([np.count_nonzero(np.diff(c.astype(np.int8)) == 1) for c in a.T])
                for a in (left, right)]
    assert vertical[0] < 0.5 and vertical[1] > 1.0, vertical  # left strokes vertical, right not


def test_stipple_is_dots_denser_where_ao_is_dark(gl):
    r = IllustrativeRenderer(hatch=HatchStyle(spacing_px=6.0), ssao=WIDE_AO)
    image = draw(gl, scene(groove("stipple")), r, size=128)
    ao, dots = read_ao(gl, 128, 128)  # the SSAO pass writes the dots into the ao target
    ao, dots = ao[::-1], dots[::-1]
    r.release()
    assert (ink(image) | ~dots).all()  # every dot it found is ink
    line = ink(image)[20:108, 4:124]
    ao = ao[20:108, 4:124]
    labels, count = ndimage.label(line)
    sizes = np.bincount(labels.ravel())[1:]
    assert count > 20 and np.median(sizes) <= 9, (count, np.median(sizes))
    view = View.from_projection(projection(), 128, 128)
    cx = int(view.world_to_pixel(np.array([[0.0, 0.0, 0.0]]))[0, 0]) - 4
    near = np.abs(np.arange(line.shape[1]) - cx) > 2  # leave out the crease line itself
    dark, open_ = (ao < 0.6) & near, ao > 0.95
    assert line[dark].mean() > 2.0 * line[open_].mean() > 0, (line[dark].mean(), line[open_].mean())


def test_the_scene_files_style_sets_spacing_unless_the_caller_does(gl):
    plane = tilted_plane(0.0)
    counts = {}
    for key, s, hatch in (("6", RenderStyle(), None), ("12", RenderStyle(line_spacing_px=12.0), None),
                          ("override", RenderStyle(line_spacing_px=12.0), HatchStyle(spacing_px=6.0))):
        r = IllustrativeRenderer(hatch=hatch)
        image = draw(gl, RenderScene(BOUNDS, (plane,), (), style=s), r)
        counts[key] = np.mean([crossings(image, row) for row in range(50, 110, 10)])
        r.release()
    assert counts["6"] == pytest.approx(2.0 * counts["12"], rel=0.25), counts
    assert counts["override"] == pytest.approx(counts["6"], rel=0.1), counts


def test_16_bit_positions_plan_the_same_targets(gl):
    """16-bit depth is a shader define on the same ``gb_texel``, not a target of its own."""
    plans = {}
    for bits in (16, 32):
        r = IllustrativeRenderer(position_bits=bits)
        r.prepare(gl, scene([tilted_plane(0.0)]))
        plans[bits] = targets_of(r.passes)
        assert r.pass_context.gb_half == (bits == 16)
        r.release()
    assert plans[16] == plans[32] and "gb_texel" in plans[16]


def test_hatching_far_from_the_origin_keeps_its_strokes(gl):
    """The same plane at the origin and 1e5 mm away (a scanner affine), zoomed in 300x, slanted
    strokes. Without the G-buffer origin (positions stored as world mm in float32) the far
    strokes wobble: jaggedness 1.08 against 0.47 (measured on llvmpipe)."""
    from touchframe.camera import Projection
    from touchframe.scene import Bounds

    far = np.array([1.0e5, -0.7e5, 0.4e5])
    results = {}
    for key, offset in (("origin", np.zeros(3)), ("far", far)):
        p = tilted_plane(0.0)
        mesh = replace(p, vertices=p.vertices + offset)
        b = Bounds(tuple((c - 50.0, c + 50.0) for c in offset))
        r = IllustrativeRenderer(hatch=replace(VERTICAL, plane1=(1.0, 0.45, 1.0)))
        r.prepare(gl, RenderScene(b, (mesh,), ()))
        proj = Projection(Camera(zoom=300.0), b.center, b.radius, 1.0, 30.0)
        image = OffscreenFrame(gl).render(r, proj, (SIZE, SIZE), 1)
        r.release()
        results[key] = image
        counts = [crossings(image, row) for row in range(20, 140, 10)]
        assert min(counts) >= 0.7 * SIZE / (8.0 * math.sqrt(2.0)), (key, counts)
    # the same strokes up to their phase (dot(offset, n) / spacing is no integer): as many, as straight
    rows = {k: [crossings(v, row) for row in range(20, 140, 10)] for k, v in results.items()}
    assert np.mean(rows["far"]) == pytest.approx(np.mean(rows["origin"]), abs=1.0), rows
    jagged = {k: jaggedness(ink(v)[10:150, 10:150]) for k, v in results.items()}
    assert jagged["far"] <= jagged["origin"] + 0.05, jagged
