"""The illustrative renderer on llvmpipe: targets, SSAO in a crease, hatching, CLI."""

from __future__ import annotations

import math

import numpy as np
import pytest
from render_rig import gl_context, projection, scene, sphere_mesh

from renderers.base import TriangleMesh
from renderers.frame import OffscreenFrame
from renderers.gl import TARGETS, memory_report
from renderers.illustrative import PASSES, HatchStyle, IllustrativeRenderer
from renderers.passes import targets_of
from renderers.png import read_png
from renderers.view import View
from touchframe.camera import Camera

pytestmark = pytest.mark.gl
gl = pytest.fixture(scope="module", name="gl")(gl_context)

VERTICAL = HatchStyle(spacing_px=8.0, plane1=(1.0, 0.0, 1.0))
"""Planes x + z = k: vertical strokes on a plane facing the camera (and on one turned about y)."""


def draw(gl, s, size=(128, 128), camera=None, renderer=None):
    renderer = renderer or IllustrativeRenderer()
    renderer.prepare(gl, s)
    image = OffscreenFrame(gl).render(renderer, projection(camera, size[0] / size[1]), size, 1)
    return image, renderer


def quad(name, corners, **kw) -> TriangleMesh:
    """Two triangles over four corners (in order around the quad), flat normal."""
    c = np.asarray(corners, np.float64)
    n = np.cross(c[1] - c[0], c[2] - c[0])
    n /= np.linalg.norm(n)
    v = c[[0, 1, 2, 0, 2, 3]]
    return TriangleMesh(name, v, np.tile(n, (6, 1)), **kw)


def tilted_plane(deg: float, half: float = 150.0) -> TriangleMesh:
    """The plane z = 0 turned by ``deg`` about the y axis, big enough to fill the view."""
    t = math.radians(deg)
    corners = [(sx * half * math.cos(t), sy * half, -sx * half * math.sin(t))
               for sx, sy in ((-1, -1), (1, -1), (1, 1), (-1, 1))]
    return quad(f"plane{deg:g}", corners)


def ink(image) -> np.ndarray:
    return np.all(image == 0, axis=2)


def runs(row: np.ndarray) -> list[int]:
    """Lengths of the runs of True in a 1-D bool array, not touching its ends."""
    edges = np.flatnonzero(np.diff(np.r_[False, row, False].astype(np.int8)))
    starts, ends = edges[::2], edges[1::2]
    return [int(e - s) for s, e in zip(starts, ends, strict=True) if s > 0 and e < len(row)]


def test_every_pass_has_exactly_one_drawing_method():
    """The dispatch table holds every row of ``PASSES`` and nothing else (no GL needed)."""
    draws = IllustrativeRenderer()._pass_draws()
    assert list(draws) == [p.name for p in PASSES]
    assert all(callable(draw) for draw in draws.values())


def test_targets_are_exactly_those_the_passes_use(gl):
    image, r = draw(gl, scene([sphere_mesh()]), (96, 80))
    made = {e.name.removeprefix("target:"): e.bytes for e in memory_report(gl, r)
            if e.name.startswith("target:")}
    assert set(made) == set(targets_of(r.passes)) == {"color", "gb_texel", "gb_depth", "ao"}
    for name, nbytes in made.items():
        assert nbytes == 96 * 80 * TARGETS[name].bytes_per_pixel, name
    assert made["gb_texel"] == 96 * 80 * 8  # RG32UI: view depth (xyz rebuilt from it) + normal, id
    assert [e.name for e in r.memory()] == ["mesh:sphere"]
    # Nothing to draw: paper only, no G-buffer.
    gl.targets.release()
    image, r = draw(gl, scene(), (96, 80))
    assert [e.name for e in memory_report(gl, r)] == ["target:color"] and np.all(image == 255)
    # No surface hatched: no AO.
    gl.targets.release()
    none = TriangleMesh("s", *[getattr(sphere_mesh(), a) for a in ("vertices", "normals")], hatching="none")
    _, r = draw(gl, scene([none]), (96, 80))
    assert {e.name for e in memory_report(gl, r) if e.name.startswith("target:")} == {
        "target:color", "target:gb_texel", "target:gb_depth"}
    r.release()


def test_ao_darker_in_a_crease_than_on_a_flat_face(gl):
    # A 90-degree V groove seen from above: z = |x|, crease along the y axis at x = 0.
    h = 45.0
    left = quad("left", [(-h, -h, h), (0, -h, 0), (0, h, 0), (-h, h, h)])
    right = quad("right", [(0, -h, 0), (h, -h, h), (h, h, h), (0, h, 0)])
    size = 128
    _, r = draw(gl, scene([left, right]), (size, size))
    ao = np.frombuffer(gl.targets.get("ao").read(), np.uint8).reshape(size, size)[::-1] / 255.0
    view = View.from_projection(projection(), size, size)
    (cx, cy), (fx, _) = view.world_to_pixel(np.array([[0.0, 0.0, 0.0], [-30.0, 0.0, 30.0]]))
    row = int(cy)
    crease = ao[row, int(cx) - 1:int(cx) + 2].mean()
    flat = ao[row, int(fx) - 2:int(fx) + 3].mean()
    assert flat > 0.95, flat
    assert crease < flat - 0.1, (crease, flat)
    r.release()


def test_hatching_on_a_sphere_not_on_the_background(gl):
    size = 128
    image, r = draw(gl, scene([sphere_mesh()]), (size, size))
    assert set(np.unique(image)) <= {0, 255}
    view = View.from_projection(projection(), size, size)
    edge = view.world_to_pixel(np.array([[30.0, 0.0, 0.0]]))[0, 0] - size / 2
    yy, xx = np.mgrid[:size, :size] + 0.5
    dist = np.hypot(xx - size / 2, yy - size / 2)
    inside, outside = dist < edge - 2, dist > edge + 2
    fraction = ink(image)[inside].mean()
    assert 0.08 < fraction < 0.5, fraction
    assert not ink(image)[outside].any()
    r.release()


def crossings(image, row) -> int:
    line = ink(image)[row]
    return int(np.count_nonzero(np.diff(line.astype(np.int8)) == 1))


def test_stroke_spacing_in_pixels_constant_under_zoom(gl):
    size = 160
    counts = {}
    for zoom in (1.0, 1.8):
        image, r = draw(gl, scene([tilted_plane(0.0)]), (size, size), Camera(zoom=zoom),
                        IllustrativeRenderer(hatch=VERTICAL))
        counts[zoom] = crossings(image, size // 2)
        r.release()
    expected = size / (8.0 * math.sqrt(2.0))  # planes x + z = k cut z = 0 every 8 * sqrt 2 px
    assert counts[1.0] > 0.8 * expected, counts
    assert abs(counts[1.8] - counts[1.0]) <= 0.2 * counts[1.0], counts


def test_stroke_width_independent_of_surface_angle(gl):
    size = 160
    widths, spacings = {}, {}
    for deg in (0.0, -35.0):
        image, r = draw(gl, scene([tilted_plane(deg)]), (size, size),
                        renderer=IllustrativeRenderer(hatch=VERTICAL))
        lengths = [n for row in range(40, 120, 8) for n in runs(ink(image)[row, 20:140])]
        widths[deg] = float(np.mean(lengths))
        spacings[deg] = crossings(image, size // 2)
        r.release()
    assert spacings[-35.0] > 1.3 * spacings[0.0], spacings  # the tilt packs strokes closer ...
    assert abs(widths[-35.0] - widths[0.0]) <= 0.3 * widths[0.0], widths  # ... not wider
    assert 0.8 <= widths[0.0] <= 2.0, widths


def test_cli_renders_illustrative_bw_png(cli, tmp_path):
    out = tmp_path / "x.png"
    result = cli("render", "--renderer", "illustrative", "--out", str(out), "--size", "160x120", "--bw",
                 "--ssaa", "1")
    assert result.returncode == 0, result.stderr
    image, _ = read_png(out.read_bytes())
    assert image.dtype == bool and image.shape == (120, 160)
    assert 0 < (~image).sum() < image.size // 2  # some ink, mostly paper
    assert "renderer illustrative" in result.stdout


