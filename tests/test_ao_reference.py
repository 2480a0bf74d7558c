"""touchframe.commands.bench.ao_reference: ray-traced AO on analytic cases, and on a rendered view."""

from __future__ import annotations

from dataclasses import replace

import numpy as np
import pytest
from render_rig import gl_context, projection, scene, sphere_mesh

from renderers.base import TriangleMesh
from renderers.meshes import icosphere
from touchframe.commands.bench.ao_reference import (
    TriangleSet,
    compare,
    hemisphere_directions,
    occlusion,
    scene_triangles,
    ssao_against_reference,
    view_reference,
)

R = 5.0
UP = (0.0, 0.0, 1.0)


def _quad(p0, p1, p2, p3):
    return [p0, p1, p2, p0, p2, p3]


def crease(size: float = 3 * R) -> TriangleSet:
    """A floor z = 0 (x in [0, size]) meeting a wall x = 0 (z in [0, size]): a 90 degree crease
    along y, both faces towards the inside of the corner."""
    s = size
    floor = _quad((0, -s, 0), (s, -s, 0), (s, s, 0), (0, s, 0))
    wall = _quad((0, -s, 0), (0, s, 0), (0, s, s), (0, -s, s))
    normals = [(0.0, 0.0, 1.0)] * 6 + [(1.0, 0.0, 0.0)] * 6
    return TriangleSet.build(np.array(floor + wall, float), np.array(normals))


def crease_analytic(a: np.ndarray) -> np.ndarray:
    """AO on the floor at distance a from the wall, range R, cosine weighting: the blocked
    directions are those with d_x <= -a / R, a segment of the unit disc (Malley's method)."""
    c = np.minimum(np.asarray(a) / R, 1.0)
    return 1.0 - (np.arccos(c) - c * np.sqrt(1.0 - c * c)) / np.pi


def test_directions_are_unit_and_cosine_weighted():
    d = hemisphere_directions(4096)
    assert np.allclose(np.linalg.norm(d, axis=1), 1.0)
    assert d[:, 2].min() > 0.0
    # cosine-weighted: E[cos theta] = 2/3 (uniform would give 1/2)
    assert d[:, 2].mean() == pytest.approx(2.0 / 3.0, abs=1e-3)
    with pytest.raises(ValueError):
        hemisphere_directions(0)


def test_a_convex_sphere_is_not_occluded():
    v, n = icosphere(30.0, (5.0, -3.0, 2.0), subdivisions=3)
    tris = TriangleSet.build(v, n)
    centroids, facets = tris.corners.mean(axis=1)[::5], tris.facet_normals[::5]
    # on the facets and at the vertices with their smooth normals (not the facets')
    assert occlusion(centroids, facets, tris, R, 64) == pytest.approx(1.0)
    assert occlusion(v[::29], n[::29], tris, R, 64) == pytest.approx(1.0)
    # and with a range larger than the sphere: still nothing in the way
    assert occlusion(centroids[::8], facets[::8], tris, 100.0, 64) == pytest.approx(1.0)


def test_a_90_degree_crease_matches_the_analytic_value():
    a = np.array([0.05, 0.5, 1.0, 2.0, 3.0, 4.0, 6.0])
    points = np.stack([a, np.zeros_like(a), np.zeros_like(a)], axis=1)
    got = occlusion(points, np.tile(UP, (len(a), 1)), crease(), R, 256)
    assert got == pytest.approx(crease_analytic(a), abs=0.02)
    assert got[0] == pytest.approx(0.5, abs=0.02)  # at the crease half the hemisphere is wall
    assert got[-1] == 1.0  # beyond R: nothing within range


def test_darker_in_the_crease_than_on_the_flat_face():
    tris = crease()
    near, flat = occlusion(np.array([[0.5, 0.0, 0.0], [10.0, 2.0, 0.0]]), np.array([UP, UP]), tris, R, 128)
    assert near < 0.65 < 0.99 < flat
    # the wall sees the same crease from its side
    wall = occlusion(np.array([[0.0, 0.0, 0.5]]), np.array([[1.0, 0.0, 0.0]]), tris, R, 128)
    assert wall[0] == pytest.approx(near, abs=0.02)


def test_the_facing_side_does_not_depend_on_the_mesh_orientation():
    """The same crease with every facet normal flipped (an inward-oriented mesh) gives the same AO:
    which side a point is on comes from its own normal, not from the file's convention."""
    tris = crease()
    flipped = replace(tris, facet_normals=-tris.facet_normals)
    p = np.array([[1.0, 0.0, 0.0], [2.5, 1.0, 0.0]])
    assert occlusion(p, np.array([UP, UP]), flipped, R, 128) == pytest.approx(
        occlusion(p, np.array([UP, UP]), tris, R, 128))


def test_bad_radius_and_empty_meshes():
    with pytest.raises(ValueError, match="radius"):
        occlusion(np.zeros((1, 3)), np.array([UP]), crease(), 0.0)
    empty = TriangleSet.build(np.zeros((0, 3)))
    assert occlusion(np.zeros((2, 3)), np.array([UP, UP]), empty, R).tolist() == [1.0, 1.0]


def test_compare_reports_bias_and_correlation():
    ref = np.array([[0.5, 0.7], [0.9, 1.0]])
    mask = np.ones((2, 2), bool)
    c = compare(ref - 0.1, ref, mask)
    assert c["mae"] == pytest.approx(0.1)
    assert c["correlation"] == pytest.approx(1.0)
    assert c["mean_reference"] - c["mean_ssao"] == pytest.approx(0.1)


gl = pytest.fixture(scope="module", name="gl")(gl_context)


@pytest.mark.gl
def test_view_reference_on_a_rendered_sphere_is_open(gl):
    from renderers.frame import OffscreenFrame
    from renderers.illustrative import IllustrativeRenderer
    from renderers.view import View

    s = scene([sphere_mesh()])
    r = IllustrativeRenderer()
    frame = OffscreenFrame(gl)
    try:
        r.prepare(gl, s)
        frame.render(r, projection(), (48, 48), 1)
        view = View.from_projection(projection(), 48, 48)
        mask, image = view_reference(gl, view, scene_triangles(gl, s), 5.0, 32)
    finally:
        r.release()
        frame.release()
        gl.targets.release()
    assert 150 < mask.sum() < 48 * 48
    assert np.nanmin(image) == 1.0 and np.isnan(image[~mask]).all()


@pytest.mark.gl
@pytest.mark.parametrize("offset", [(0.0, 0.0, 0.0), (5000.0, -3000.0, 700.0)])
def test_ssao_against_the_reference_in_a_rendered_crease(gl, offset):
    """A floor and a wall seen from inside the corner, zoomed onto the crease: the traced AO
    falls to 1/2 at the crease and is 1 on the open faces; SSAO at 16 samples follows it. Far
    from the origin too (the G-buffer is built about a snapped origin; points come back in world mm)."""
    from renderers.base import RenderScene
    from touchframe import quaternion as qt
    from touchframe.camera import Camera, Projection
    from touchframe.scene import Bounds

    s = 40.0
    o = np.asarray(offset)
    floor = _quad((0, -s, 0), (s, -s, 0), (s, s, 0), (0, s, 0))
    wall = _quad((0, -s, 0), (0, s, 0), (0, s, s), (0, -s, s))
    normals = np.array([UP] * 6 + [(1.0, 0.0, 0.0)] * 6)
    mesh = TriangleMesh("corner", np.array(floor + wall, float) + o, normals)
    bounds = Bounds(tuple((c - 50.0, c + 50.0) for c in offset))
    camera = Camera(zoom=6.0, rotation=qt.compose(qt.from_axis_angle((1.0, 0.0, 0.0), -1.0),
                                                  qt.from_axis_angle((0.0, 0.0, 1.0), -0.6)))
    projection = Projection(camera, bounds.center, bounds.radius, 1.0, 30.0)
    r = ssao_against_reference(gl, RenderScene(bounds, (mesh,)), projection, (64, 64), (4, 16), 64)
    ref = r["reference_image"]
    assert r["surface_px"] == 64 * 64
    assert np.nanmin(ref) == pytest.approx(0.5, abs=0.05) and np.nanmax(ref) == 1.0
    assert 0.1 < np.mean(ref < 0.99) < 0.6  # a band of the image lies within R of the crease
    for n in (4, 16):
        assert r["rows"][n]["correlation"] > 0.8
        assert r["rows"][n]["mae"] < 0.05
