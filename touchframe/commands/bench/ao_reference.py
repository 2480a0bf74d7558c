"""Ray-traced ambient occlusion: the reference the SSAO pass is measured against.

What it computes, per surface point p with unit normal n (the normal turned to the viewer):

    AO_ref(p) = 1 - (1 / pi) * integral over the hemisphere of n of  V_R(p, w) cos(theta) dw
    V_R(p, w) = 1 if the ray p + t w meets the mesh at some 0 < t <= R, else 0

that is, range-limited ambient occlusion ("obscurance" with a step falloff), exactly as a ray
tracer computes it, with R the SSAO pass's world radius (``SsaoStyle.radius`` times the scene's
bounding radius). The integral is a fixed quadrature, not random sampling: ``directions``
points of a Vogel spiral on the unit disc lifted onto the hemisphere (Malley's method: uniform
on the disc = cosine-weighted on the hemisphere), so the same mesh and view give the same
numbers every run, and 1 - AO_ref is the fraction of those directions that are blocked.

How it relates to the thesis's SSAO formula (``renderers/illustrative/renderer.py``):
SSAO estimates the same quantity from the depth buffer only: a sample counts as an occluder
when it is nearer the eye (depth difference, full weight up to R, fading out at 2R) and faces
another way (1 - n . n_i), times a strength s = 2. It cannot see occluders hidden in the depth
buffer and counts some that a ray would miss, so even with infinitely many samples it does not
converge to AO_ref: the SSAO-samples trade reports both its error against this reference (bias
+ sampling) and against its own 256-sample estimate (sampling only,
``touchframe.commands.bench.render_trades``).

Visibility details, chosen so closed meshes give exact answers:
- only the FIRST hit along a ray counts; if it is a back face (the ray meets the surface from
  the inside, relative to the side p is on), the direction points below the true surface (the
  shading normal and the facet disagree) and is left out of the estimate (the others are
  renormalised), instead of darkening a convex surface;
- rays start a hair (1e-4 R + 1e-4 mm) above p along n, so p's own facet is not a hit;
- only triangles that can lie within R of p are tested (a KD-tree on triangle centroids,
  searched to R + the largest centroid-to-corner distance).

``occlusion`` works on arrays (tests use analytic meshes); ``view_reference`` reads the
illustrative renderer's G-buffer (world positions, view normals) after a render and traces
from every surface pixel against the scene's meshes (``scene_triangles``).
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any

import numpy as np

from touchframe.commands.bench.distances import point_triangle_distance

GOLDEN_ANGLE = np.pi * (3.0 - np.sqrt(5.0))


def hemisphere_directions(n: int) -> np.ndarray:
    """(n, 3) cosine-weighted directions about +z: a Vogel spiral on the disc, lifted."""
    if n < 1:
        raise ValueError(f"need at least one direction, got {n}")
    i = np.arange(n, dtype=np.float64)
    r = np.sqrt((i + 0.5) / n)
    a = i * GOLDEN_ANGLE
    return np.stack([r * np.cos(a), r * np.sin(a), np.sqrt(np.maximum(0.0, 1.0 - r * r))], axis=1)


def _basis(n: np.ndarray) -> np.ndarray:
    """A rotation (3, 3) whose third row is n: rows t1, t2, n (Frisvad-like, no singularity)."""
    helper = np.array([1.0, 0.0, 0.0]) if abs(n[0]) < 0.9 else np.array([0.0, 1.0, 0.0])
    t1 = np.cross(n, helper)
    t1 /= np.linalg.norm(t1)
    return np.stack([t1, np.cross(n, t1), n])


@dataclass(frozen=True)
class TriangleSet:
    """Triangles (T, 3, 3) float64 with unit facet normals oriented like the mesh's normals,
    and what the ray test needs per triangle, computed once."""

    corners: np.ndarray
    facet_normals: np.ndarray
    tree: Any
    reach: float
    """Largest centroid-to-corner distance: how far beyond R the centroid search must go."""
    winding: np.ndarray
    """(T, 3) unit normals by the winding (b - a) x (c - a): the plane of the ray test."""
    edge_normals: np.ndarray
    """(T, 3, 3): in-plane normal of edge j (from corner j to j + 1), pointing inside."""

    @classmethod
    def build(cls, vertices: np.ndarray, normals: np.ndarray | None = None) -> TriangleSet:
        """``vertices`` (3T, 3), three per triangle (the renderers' layout); ``normals`` (3T, 3)
        orient the facets (None: by the winding). Degenerate triangles are dropped."""
        from scipy.spatial import cKDTree

        corners = np.asarray(vertices, dtype=np.float64).reshape(-1, 3, 3)
        w = np.cross(corners[:, 1] - corners[:, 0], corners[:, 2] - corners[:, 0])
        length = np.linalg.norm(w, axis=1)
        keep = length > 1e-12 * max(1.0, float(np.abs(corners).max(initial=1.0))) ** 2
        corners, w = corners[keep], w[keep] / length[keep, None]
        g = w.copy()
        if normals is not None:
            hint = np.asarray(normals, dtype=np.float64).reshape(-1, 3, 3)[keep].sum(axis=1)
            g *= np.where(np.einsum("ij,ij->i", g, hint) < 0.0, -1.0, 1.0)[:, None]
        edges = np.roll(corners, -1, axis=1) - corners            # corner j -> corner j + 1
        edge_normals = np.cross(w[:, None, :], edges)
        centroids = corners.mean(axis=1)
        reach = float(np.linalg.norm(corners - centroids[:, None], axis=2).max(initial=0.0))
        return cls(corners, g, cKDTree(centroids if len(centroids) else np.zeros((0, 3))), reach, w,
                   edge_normals)


def occlusion(points: np.ndarray, normals: np.ndarray, triangles: TriangleSet, radius: float,
              directions: int = 64) -> np.ndarray:
    """AO_ref (module docstring) at each point (N, 3) with unit normal (N, 3): (N,) in 0..1.

    The ray test per point is plane distance + three edge sides, each a (K, 3) x (3, L) matrix
    product over its K directions and the L triangles within reach."""
    points = np.asarray(points, dtype=np.float64).reshape(-1, 3)
    normals = np.asarray(normals, dtype=np.float64).reshape(-1, 3)
    if not radius > 0.0:
        raise ValueError(f"AO radius must be > 0, got {radius}")
    local_dirs = hemisphere_directions(directions)
    out = np.ones(len(points))
    if len(triangles.corners) == 0 or len(points) == 0:
        return out
    near = triangles.tree.query_ball_point(points, radius + triangles.reach)
    tri, g = triangles.corners, triangles.facet_normals
    hair = 1e-4 * radius + 1e-4
    rows = np.arange(len(local_dirs))
    for i, idx in enumerate(near):
        if not idx:
            continue
        idx = np.asarray(idx)
        n = normals[i] / np.linalg.norm(normals[i])
        corners, w, m = tri[idx], triangles.winding[idx], triangles.edge_normals[idx]
        # which side of the mesh p is on: the facet nearest p, seen along p's normal
        nearest = int(np.argmin(point_triangle_distance(points[i][None], *corners.transpose(1, 0, 2))))
        side = 1.0 if float(g[idx[nearest]] @ n) >= 0.0 else -1.0
        d = local_dirs @ _basis(n)                                   # (K, 3) world directions
        origin = points[i] + hair * n
        to_plane = np.einsum("lj,lj->l", corners[:, 0] - origin, w)  # (L,)
        dw = d @ w.T                                                 # (K, L)
        ok = np.abs(dw) > 1e-12
        t = np.where(ok, to_plane / np.where(ok, dw, 1.0), 0.0)
        hit = ok & (t > hair) & (t <= radius)
        for j in range(3):
            start = np.einsum("lj,lj->l", origin - corners[:, j], m[:, j])
            hit &= start + t * (d @ m[:, j].T) >= 0.0
        t = np.where(hit, t, np.inf)
        first = np.argmin(t, axis=1)
        blocked = np.isfinite(t[rows, first])
        facing = side * np.einsum("kj,kj->k", d, g[idx[first]])
        back = blocked & (facing > 0.0)                              # the ray started below the surface
        used = len(d) - int(back.sum())
        if used:
            out[i] = 1.0 - int((blocked & ~back).sum()) / used
    return out


# -- on a rendered view ----------------------------------------------------------------------

def scene_triangles(gl: Any, scene: Any) -> TriangleSet:
    """Every surface of a ``RenderScene`` as triangles, in world mm: the same meshes the
    renderer draws (iso-surfaces from the same cached GPU extraction)."""
    from renderers.base import TriangleMesh
    from renderers.isosurface import extract

    vertices, normals = [], []
    for surface in scene.surfaces:
        if isinstance(surface, TriangleMesh):
            v, n = surface.vertices, surface.normals
        else:
            v, n = extract(gl.ctx, surface.data, surface.affine, surface.iso, surface.stride).read_back()
        vertices.append(np.asarray(v, dtype=np.float64).reshape(-1, 3))
        normals.append(np.asarray(n, dtype=np.float64).reshape(-1, 3))
    if not vertices:
        return TriangleSet.build(np.zeros((0, 3)))
    return TriangleSet.build(np.concatenate(vertices), np.concatenate(normals))


def gbuffer_points(gl: Any, view: Any) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """After an illustrative render: (surface mask (h, w), world points (M, 3), world normals
    (M, 3)) of the surface pixels, rows in GL order (bottom first), like the ``ao`` target.
    World mm come from the stored view depths (``renderers.illustrative.gbuffer.world_positions``),
    in float64, so no G-buffer origin is involved."""
    from renderers.illustrative.gbuffer import read_depth, read_normals, world_positions

    h, w = view.height, view.width
    depth = read_depth(gl, w, h)
    nrm, _ = read_normals(gl, w, h)
    mask = depth > 0.0
    n_view = nrm[mask]
    n_world = n_view @ np.asarray(view.view_matrix, dtype=np.float64)[:3, :3]  # R^T n, row vectors
    n_world /= np.maximum(np.linalg.norm(n_world, axis=1, keepdims=True), 1e-30)
    return mask, world_positions(depth, view)[mask], n_world


def read_ao(gl: Any, view: Any) -> np.ndarray:
    """The SSAO pass's ``ao`` target (h, w) in 0..1, GL row order (stipple dots read as the AO
    around them: ``renderers.illustrative.gbuffer.read_ao``)."""
    from renderers.illustrative.gbuffer import read_ao as read_target

    return read_target(gl, view.width, view.height)[0]


def view_reference(gl: Any, view: Any, triangles: TriangleSet, radius: float, directions: int = 64
                   ) -> tuple[np.ndarray, np.ndarray]:
    """(surface mask, AO_ref image) for the view just rendered by the illustrative renderer;
    the image is NaN off the surface."""
    mask, points, normals = gbuffer_points(gl, view)
    image = np.full(mask.shape, np.nan)
    image[mask] = occlusion(points, normals, triangles, radius, directions)
    return mask, image


def compare(ao: np.ndarray, reference: np.ndarray, mask: np.ndarray) -> dict[str, float]:
    """SSAO vs reference over surface pixels: mean |difference|, Pearson correlation, and the
    mean of each (the bias shows as a gap between the means)."""
    a, r = ao[mask].astype(np.float64), reference[mask].astype(np.float64)
    if a.size == 0:
        return {"mae": float("nan"), "correlation": float("nan"), "mean_ssao": float("nan"),
                "mean_reference": float("nan")}
    corr = float(np.corrcoef(a, r)[0, 1]) if a.std() > 0 and r.std() > 0 else float("nan")
    return {"mae": float(np.abs(a - r).mean()), "correlation": corr, "mean_ssao": float(a.mean()),
            "mean_reference": float(r.mean())}


def ssao_against_reference(gl: Any, scene: Any, projection: Any, size: tuple[int, int],
                           samples: tuple[int, ...] = (4, 8, 16, 32, 64),
                           directions: int = 64) -> dict[str, Any]:
    """The SSAO-samples trade's error: the illustrative renderer's ``ao`` at each sample count
    against ``view_reference`` of the same view (one trace: the G-buffer does not depend on the
    sample count). ``rows``: samples -> ``compare`` dict."""
    import time
    from dataclasses import replace

    from renderers.frame import OffscreenFrame
    from renderers.illustrative import IllustrativeRenderer
    from renderers.view import View

    w, h = size
    projection = replace(projection, aspect=w / h)
    view = View.from_projection(projection, w, h)
    frame = OffscreenFrame(gl)
    rows: dict[int, dict[str, float]] = {}
    mask = reference = None
    seconds = 0.0
    radius = float("nan")
    try:
        for n in samples:
            renderer = IllustrativeRenderer()
            renderer.ssao = replace(renderer.ssao, samples=n)
            try:
                renderer.prepare(gl, scene)
                frame.render(renderer, projection, size, 1)
                if reference is None:
                    start = time.perf_counter()
                    radius = renderer.ssao.radius * scene.bounds.radius
                    mask, reference = view_reference(gl, view, scene_triangles(gl, scene), radius, directions)
                    seconds = time.perf_counter() - start
                assert mask is not None
                rows[n] = compare(read_ao(gl, view), reference, mask)
            finally:
                renderer.release()
    finally:
        frame.release()
        gl.targets.release()
    assert mask is not None and reference is not None
    return {"rows": rows, "radius_mm": radius, "surface_px": int(mask.sum()), "directions": directions,
            "mean_reference": float(reference[mask].mean()) if mask.any() else float("nan"),
            "seconds": seconds, "reference_image": reference}
