"""Cutting planes and gray-matter stipples in the illustrative renderer, on llvmpipe: the cut,
inside white / iso-line black on an analytic sphere, stipples only on gray matter, live size and
density, nothing allocated without planes or gray matter, the whole sample with every feature."""

from __future__ import annotations

import numpy as np
import pytest
from render_rig import BOUNDS, gl_context, projection

from renderers.base import FrameState, RenderScene, TissueMap, TriangleMesh, VolumeSurface
from renderers.frame import OffscreenFrame
from renderers.gl import memory_report
from renderers.illustrative import IllustrativeRenderer
from renderers.illustrative.gbuffer import unpack_normals, world_positions
from renderers.illustrative.slices import StippleStyle
from renderers.view import View
from touchframe import quaternion as qt
from touchframe.camera import Camera

pytestmark = pytest.mark.gl
gl = pytest.fixture(scope="module", name="gl")(gl_context)

R_MM = 30.0
STEP = 2.0
CUT = FrameState(planes=(0.0, 0.0, 0.0))
TURNED = Camera(rotation=qt.normalize(qt.multiply(qt.from_axis_angle((1.0, 0.0, 0.0), -0.9),
                                                  qt.from_axis_angle((0.0, 0.0, 1.0), 0.6))))
"""From above-front-right: all three slice faces of the cut through the centre show."""


def grid():
    n = 50
    g = (np.arange(n) - (n - 1) / 2) * STEP
    affine = np.diag([STEP, STEP, STEP, 1.0])
    affine[:3, 3] = g[0]
    x, y, z = np.meshgrid(g, g, g, indexing="ij")
    return np.sqrt(x * x + y * y + z * z), affine


def sphere_scene(gray: tuple[float, float] | None = None) -> RenderScene:
    r, affine = grid()
    surface = VolumeSurface("sphere", (r < R_MM).astype(np.float32), affine, 0.5)
    tissue = None
    if gray is not None:
        tissue = TissueMap("shell", ((r > gray[0]) & (r < gray[1])).astype(np.float32), affine, 0.5)
    return RenderScene(BOUNDS, (surface,), gray_matter=tissue)


def render(gl, scene, size=256, camera=None, state=CUT, renderer=None):
    renderer = renderer or IllustrativeRenderer()
    renderer.prepare(gl, scene)
    image = OffscreenFrame(gl).render(renderer, projection(camera), (size, size), 1, state=state)
    return image, renderer


def read(gl, name, size, components, dtype=np.uint8):
    data = np.frombuffer(gl.targets.get(name).read(), dtype)
    return data.reshape(size, size, components)[::-1]


def test_cut_shows_a_white_slice_with_a_black_boundary_at_the_right_radius(gl):
    size = 256
    image, r = render(gl, sphere_scene(), size)
    view = View.from_projection(projection(), size, size)
    (cx, cy), (ex, _) = view.world_to_pixel(np.array([[0.0, 0.0, 0.0], [R_MM, 0.0, 0.0]]))
    radius_px = ex - cx
    yy, xx = np.mgrid[:size, :size] + 0.5
    dx, dy = xx - cx, cy - yy                      # y up, as the world's y seen from above
    dist = np.hypot(dx, dy)
    quadrant = (dx > 3) & (dy > 3)                  # the removed octant x, y, z > 0 faces the eye
    ink = read(gl, "slice", size, 2)[..., 0] > 127
    assert ink[quadrant].sum() > 0.5 * np.pi / 2 * radius_px  # most of the quarter circle
    off = np.abs(dist[quadrant & ink] - radius_px)
    assert np.all(off <= 2.0), off.max()
    black = np.all(image == 0, axis=2)
    assert not black[quadrant & (dist < radius_px - 3)].any()      # inside: white paper
    ring = quadrant & (np.abs(dist - radius_px) <= 2.0)
    angle = np.degrees(np.arctan2(dy, dx))
    for lo in range(10, 80, 5):                     # boundary: black all along the quarter circle
        assert black[ring & (angle >= lo) & (angle < lo + 5)].any(), lo
    other = (dx < -3) & (dist < radius_px - 4)      # the rest of the sphere is still hatched
    assert black[other].mean() > 0.05
    ids = unpack_normals(read(gl, "gb_texel", size, 2, np.uint32)[..., 1])[1]
    assert np.all(ids[quadrant & (dist < radius_px - 3)] == -3)    # the z slice, id -3
    r.release()


def test_stipples_lie_only_on_gray_matter_of_their_slice(gl):
    size = 256
    shell = (18.0, 27.0)
    image, r = render(gl, sphere_scene(shell), size, TURNED, renderer=IllustrativeRenderer(
        stipple=StippleStyle(size_px=2.0, density=2.0)))
    dots = read(gl, "stipple", size, 1)[..., 0] > 127
    texels = read(gl, "gb_texel", size, 2, np.uint32)
    ids = unpack_normals(texels[..., 1])[1]
    view = View.from_projection(projection(TURNED), size, size)
    depth = np.ascontiguousarray(texels[..., 0][::-1]).view(np.float32).astype(np.float64)   # GL rows
    position = world_positions(depth, view)[::-1]                                          # image rows
    mm_per_px = 1.0 / (view.world_to_pixel(np.array([[0.0, 0.0, 0.0], [1.0, 0.0, 0.0]]))[1, 0]
                       - view.world_to_pixel(np.array([[0.0, 0.0, 0.0]]))[0, 0])
    radius = np.linalg.norm(position[..., :3], axis=2)
    tol = STEP / 2 + 2.0 * abs(mm_per_px)           # half a voxel + a dot radius and a pixel
    assert dots.sum() > 60  # 1285 shell px x 0.024 dots/px^2 = 31 dots of ~3 px: expect ~95
    assert np.all(radius[dots] > shell[0] - tol) and np.all(radius[dots] < shell[1] + tol), (
        radius[dots].min(), radius[dots].max())
    assert set(np.unique(ids[dots]).tolist()) == {-1.0, -2.0, -3.0}     # on all three slices
    assert np.all(np.all(image == 0, axis=2)[dots])                    # and inked in the image
    # inside the shell (white matter of this phantom) no dot
    assert not dots[(radius < shell[0] - tol) & (ids < 0)].any()
    r.release()


def test_stipple_size_and_density_are_live(gl):
    size = 192
    scene = sphere_scene((10.0, 29.0))
    renderer = IllustrativeRenderer(stipple=StippleStyle(size_px=2.0))
    _, r = render(gl, scene, size, TURNED, renderer=renderer)
    count1, pixels1 = r.slice_layer.count, int((read(gl, "stipple", size, 1) > 127).sum())
    r.stipple = StippleStyle(size_px=4.0)
    _, r = render(gl, scene, size, TURNED, renderer=r)
    pixels2 = int((read(gl, "stipple", size, 1) > 127).sum())
    r.stipple = StippleStyle(size_px=2.0, density=2.0)
    _, r = render(gl, scene, size, TURNED, renderer=r)
    assert r.slice_layer.count == pytest.approx(2 * count1, rel=0.15)
    assert 2.5 < pixels2 / pixels1 < 5.0, (pixels1, pixels2)
    r.release()


def test_nothing_for_planes_or_stipples_that_the_frame_or_scene_lacks(gl):
    size = 96
    gl.targets.release()
    _, r = render(gl, sphere_scene((18.0, 27.0)), size, state=FrameState())   # no planes
    names = {e.name for e in memory_report(gl, r)}
    assert not {n for n in names if n.startswith(("volume:", "slice", "stipple", "target:slice",
                                                  "target:stipple"))}, names
    r.release()
    gl.targets.release()
    _, r = render(gl, sphere_scene(), size)                                  # planes, no gray matter
    names = {e.name for e in memory_report(gl, r)}
    assert {"target:slice", "volume:sphere"} <= names
    assert not {"target:stipple", "stipple:points"} & names and "stipple" not in [p.name for p in r.passes]
    r.release()
    gl.targets.release()
    v, n = np.array([[0.0, 0, 0], [9, 0, 0], [0, 9, 0]]), np.tile([0.0, 0.0, 1.0], (3, 1))  # no volume
    _, r = render(gl, RenderScene(BOUNDS, (TriangleMesh("t", v, n),)), size)
    assert not {"slices", "stipple"} & {p.name for p in r.passes}
    assert not [e for e in memory_report(gl, r) if "slice" in e.name or "volume:" in e.name]
    r.release()


def test_whole_sample_renders_with_planes_and_stipples(gl):
    from touchframe.camera import Projection
    from touchframe.commands.scene_inputs import render_scene
    from touchframe.data.from_toml import load_scene

    spec = load_scene("sample")
    bounds = spec.bounds(include_tractograms=False)
    scene = render_scene(spec, bounds)
    assert scene.gray_matter is not None and scene.fibers
    renderer = IllustrativeRenderer()
    renderer.prepare(gl, scene)
    size = (176, 144)
    state = FrameState(planes=tuple(bounds.center))
    camera = Camera(TURNED.rotation, zoom=2.0)
    image = OffscreenFrame(gl).render(renderer, Projection(camera, bounds.center, bounds.radius,
                                                           size[0] / size[1], 30.0), size, 1, state=state)
    names = {e.name for e in memory_report(gl, renderer)}
    assert {"volume:brain", "volume:gray_matter", "target:slice", "target:stipple"} <= names
    assert renderer.slice_layer.count > 20
    dots = np.frombuffer(gl.targets.get("stipple").read(), np.uint8).reshape(size[1], size[0])
    assert (dots > 127).sum() > 20
    assert set(np.unique(image)) <= {0, 255} and 0.01 < (image == 0).mean() < 0.6
    renderer.release()


def test_stipple_pass_gpu_time_is_measured(gl):
    from touchframe.commands.bench.stipple_trade import gpu_ms

    timed = gpu_ms((0.012, 0.024), (160, 120), repeat=2, gl=gl)
    assert timed is not None and all(0.0 < ms < 1000.0 for ms in timed.values()), timed


def test_dots_per_screen_area_on_the_rendered_slice_hold_over_8x_zoom(gl):
    from scipy import ndimage

    _, affine = grid()
    cube = np.ones((50, 50, 50), np.float32)
    cube[[0, -1], :, :] = cube[:, [0, -1], :] = cube[:, :, [0, -1]] = 0.0
    scene = RenderScene(BOUNDS, (VolumeSurface("cube", cube, affine, 0.5),),
                        gray_matter=TissueMap("all", cube, affine, 0.5))
    renderer = IllustrativeRenderer(stipple=StippleStyle(size_px=2.0, density=2.0))
    size, density = 256, 2.0 * StippleStyle().per_px2
    per_area = {}
    for zoom in (1.0, 2.8, 8.0):
        _, renderer = render(gl, scene, size, Camera(zoom=zoom), renderer=renderer)
        face = (read(gl, "slice", size, 2)[..., 1].astype(int) & 3) == 3      # the z slice, seen face-on
        labels, count = ndimage.label(read(gl, "stipple", size, 1)[..., 0] > 127)
        border = set(np.unique(np.r_[labels[0], labels[-1], labels[:, 0], labels[:, -1]]).tolist())
        dots = count - len(border - {0})
        per_area[zoom] = dots / face.sum()
    assert all(abs(v / density - 1.0) < 0.2 for v in per_area.values()), per_area
    assert max(per_area.values()) / min(per_area.values()) < 1.2, per_area
    renderer.release()
