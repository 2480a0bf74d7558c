"""``SceneSpec`` (files, TOML) -> ``RenderScene`` (arrays, colours): what a renderer gets.

Why here and not in a renderer: every renderer needs the same thing from a scene file (the
voxels of each shown surface with its iso-value, the triangles of each surface file, the
streamlines of each shown tractogram), so reading data stays in one place and a renderer
never opens a file. A label mask becomes a smoothed 0..255 float32 volume with iso 127.5
(``MASK_SMOOTH_VOXELS``), so one extraction path serves T1 iso-values and masks, and masks
give smooth surfaces. Masks and volume files arrive as ``SourcedVolumeSurface``: keyed by the
file's bytes and how the voxels are made, their voxels made only when used, so a start whose
meshes are in the disk cache reads and smooths nothing for them (the slice pass's smoothed mask
comes back from ``renderers.voxel_cache``).
A surface file (``lh.pial``, ``.gii``) becomes a ``TriangleMesh`` as it is. A continuous volume
without ``iso`` gets Otsu's threshold (``SceneSpec.iso_of``), which
``iso_notes`` lists for the render log.
Hidden entries (``show = false``) are not loaded at all, but for one: where the shown contexts
are all surface files, the first context volume is loaded as the ``slice_surface`` the
cutting planes cut (its iso-surface is not drawn); a scene of surfaces and no volume at all
gets the surfaces' own inside as that volume (``touchframe.data.voxelize``), so
``render lh.pial rh.pial bundle.trk`` is cut open and its fibers show.
A scene without gray matter stipples its first continuous volume on the cuts by intensity
(``anatomy_map``), so ``render T1.mgz`` shows the anatomy where it is cut.
"""

from __future__ import annotations

from functools import partial

import numpy as np

from renderers import voxel_cache
from renderers.base import (
    AnatomyMap,
    Color,
    FiberSet,
    RenderScene,
    RenderStyle,
    SourcedAnatomyMap,
    SourcedVolumeSurface,
    TissueMap,
    TriangleMesh,
    VolumeSurface,
)
from touchframe.cache_dir import file_digest
from touchframe.data.errors import warning
from touchframe.data.iso import iso_problem
from touchframe.data.shown import volume_mask
from touchframe.data.smooth import ISO as SMOOTH_ISO
from touchframe.data.smooth import smooth_mask
from touchframe.data.spec import ContextSpec, SceneSpec
from touchframe.data.voxelize import surfaces_mask
from touchframe.fibers.ends import PlacedEnds, snap_to_mesh, snap_to_volume
from touchframe.scene import Bounds

MASK_SMOOTH_VOXELS = 1.0
"""Label masks are blurred by a Gaussian of this many voxels before extraction, so a voxel mask
gives a smooth surface, not 1 mm terraces that the hatching would trace as contour lines
(``touchframe.data.smooth``); the surface stays within a fraction of a voxel of the mask's."""

CONTEXT_COLOR: Color = (0.86, 0.84, 0.80, 0.35)
"""Context surfaces (the brain) are translucent in the shaded renderer, so what lies inside
(objects, fibers) stays visible."""
OBJECT_COLORS: tuple[Color, ...] = ((0.35, 0.55, 0.85, 1.0), (0.85, 0.65, 0.3, 1.0), (0.5, 0.75, 0.45, 1.0))
FIBER_COLORS: tuple[Color, ...] = ((0.85, 0.15, 0.1, 1.0), (0.1, 0.45, 0.85, 1.0), (0.1, 0.65, 0.25, 1.0),
                                   (0.8, 0.5, 0.05, 1.0), (0.55, 0.2, 0.7, 1.0))


CROP_MARGIN = 3
"""Voxels kept around a mask's box when it is cropped: the smoothing kernel's radius (2 at
sigma 1) plus one, so every smoothed value inside the crop is the uncropped one and outside it
all are 0 (no surface there)."""
CROP_BELOW = 0.5
"""Crop a mask to its box when the box keeps less than this share of the grid (a FreeSurfer
256^3 grid holds a brain in about a quarter of it, the ventricles in a few per cent)."""


def cropped_mask(mask: np.ndarray, affine: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """(mask, affine) cut to the mask's box plus ``CROP_MARGIN`` voxels where that saves much:
    the smoothing, the extraction and the volume texture work on the box only."""
    hits = [np.flatnonzero(mask.any(axis=tuple(b for b in range(3) if b != a))) for a in range(3)]
    if any(len(h) == 0 for h in hits):
        return mask, affine
    lo = np.array([max(int(h[0]) - CROP_MARGIN, 0) for h in hits])
    hi = np.array([min(int(h[-1]) + 1 + CROP_MARGIN, n) for h, n in zip(hits, mask.shape, strict=True)])
    if np.prod(hi - lo) >= CROP_BELOW * mask.size:
        return mask, affine
    shifted = np.array(affine, dtype=np.float64)
    shifted[:3, 3] = shifted[:3, :3] @ lo + shifted[:3, 3]
    return mask[lo[0]:hi[0], lo[1]:hi[1], lo[2]:hi[2]], shifted


SOURCE_VERSION = 1
"""Part of every ``SourcedVolumeSurface`` key: raise it when what turns a file into voxels
(``label_mask``, ``cropped_mask``, ``smooth_mask``) changes, so cached meshes of the old voxels
are not found."""


def _file_digest(spec: SceneSpec, path) -> bytes:
    """BLAKE2 of the file's bytes (a few ms for a .nii.gz of a few MB), once per scene: a
    changed file gets a new key even where its size and time stamp stay."""
    return spec.caches.file_digests.get(path, lambda: file_digest(path))


def _smoothed(spec: SceneSpec, path, labels: tuple[int, ...], key: tuple[bytes, ...]
              ) -> tuple[np.ndarray, np.ndarray]:
    """The cropped, smoothed mask of ``labels`` in the file at ``path``, once per scene (both
    preparation stages and the slice pass share it), from ``renderers.voxel_cache`` when a
    launch before made it (``key``: its ``source_key``)."""
    def make() -> tuple[np.ndarray, np.ndarray]:
        cached = voxel_cache.read(key)
        if cached is None:
            mask, affine = cropped_mask(volume_mask(spec, path, labels), spec.volume(path).affine)
            cached = (smooth_mask(mask, MASK_SMOOTH_VOXELS), affine)
            voxel_cache.write(key, *cached)
        return cached

    return spec.caches.smoothed.get((path, labels), make)


def _sourced_mask(spec: SceneSpec, name: str, path, labels: tuple[int, ...], color: Color, stride: int,
                  role: str, hatching: str) -> SourcedVolumeSurface:
    """A label mask's smoothed volume, made only when used; keyed by the file's bytes, the labels
    and how they become voxels, so a cached mesh needs no voxels at all."""
    key = (b"mask", _file_digest(spec, path), np.asarray(labels, np.int64).tobytes(),
           np.array([MASK_SMOOTH_VOXELS, CROP_MARGIN, CROP_BELOW, SOURCE_VERSION], np.float64).tobytes())
    return SourcedVolumeSurface(name, lambda: _smoothed(spec, path, labels, key), SMOOTH_ISO, key, color,
                                stride, role, hatching)


def _mask_volume(name: str, mask: np.ndarray, affine: np.ndarray, color: Color, stride: int, role: str,
                 hatching: str) -> VolumeSurface:
    mask, affine = cropped_mask(mask, affine)
    return VolumeSurface(name, smooth_mask(mask, MASK_SMOOTH_VOXELS), affine, SMOOTH_ISO, color, stride,
                         role, hatching)


def _context_volume(spec: SceneSpec, c: ContextSpec, stride: int) -> VolumeSurface:
    if c.label is not None:
        return _sourced_mask(spec, c.name, c.path, c.label, CONTEXT_COLOR, stride, "context",
                             c.hatching)
    volume = spec.volume(c.path)
    iso = spec.iso_of(c)[0]
    key = (b"volume", _file_digest(spec, c.path), np.array([SOURCE_VERSION], np.float64).tobytes())
    return SourcedVolumeSurface(c.name, lambda: (volume.data, volume.affine), iso, key, CONTEXT_COLOR,
                                stride, "context", c.hatching)


def iso_warnings(spec: SceneSpec) -> list[str]:
    """One line per shown context whose scene-given iso-value will not show an anatomy."""
    out = []
    for c in spec.contexts:
        if c.show and not c.surface and c.label is None and c.iso is not None:
            problem = iso_problem(spec.volume(c.path).data, float(c.iso))
            if problem:
                out.append(warning(str(c.path), f"context {c.name}: {problem}"))
    return out


def iso_notes(spec: SceneSpec) -> list[str]:
    """One line per shown context volume whose iso-value the scene did not give (for the log)."""
    return [f"context {c.name}: iso {spec.iso_of(c)[0]:.4g} ({spec.iso_of(c)[1]})"
            for c in spec.contexts if c.show and not c.surface and c.label is None and c.iso is None]


def placed_ends(tractogram, surfaces, snap_mm: float) -> PlacedEnds | None:
    """Where the end dots of ``tractogram`` go: each end on the nearest shown context surface
    within ``snap_mm`` (``touchframe.fibers.ends``), else at the end point, placed when a frame
    first draws it (``PlacedEnds``); None when no context surface is shown (the renderer then
    takes the end points)."""
    if not tractogram.n_streamlines or snap_mm <= 0:
        return None
    snappers = []
    for surface in surfaces:
        if surface.role != "context":
            continue
        if isinstance(surface, TriangleMesh):
            snappers.append(partial(snap_to_mesh, vertices=surface.vertices, snap_mm=snap_mm))
        else:
            snappers.append(partial(snap_to_volume, data=surface.data, affine=surface.affine,
                                    iso=float(surface.iso), snap_mm=snap_mm))
    return PlacedEnds(tractogram.points, tractogram.offsets, snappers) if snappers else None


def fiber_sets(spec: SceneSpec, surfaces) -> list[FiberSet]:
    """The shown tractograms of ``spec`` as ``FiberSet``s, each drawn as its ``fibers`` mode says,
    end dots placed on ``surfaces`` (the scene's; the explorer's fibers key redoes only this)."""
    fibers = []
    for i, t in enumerate(t for t in spec.tractograms if t.show):
        tractogram, mode = spec.tractogram_file(t.path).tractogram, t.mode(spec.style)
        ends = None if mode == "lines" else placed_ends(tractogram, surfaces, spec.style.endpoint_snap_mm)
        fibers.append(FiberSet(t.name, tractogram, FIBER_COLORS[i % len(FIBER_COLORS)], mode, ends))
    return fibers


def render_scene(spec: SceneSpec, bounds: Bounds | None = None, stride: int = 1) -> RenderScene:
    """Load the shown surfaces and tractograms of ``spec``; ``bounds`` default: the anatomy's."""
    surfaces: list[VolumeSurface | TriangleMesh] = []
    for c in spec.contexts:
        if not c.show:
            continue
        if c.surface:
            vertices, normals = spec.surface_file(c.path).corners
            surfaces.append(TriangleMesh(c.name, vertices, normals, CONTEXT_COLOR, "context", c.hatching))
        else:
            surfaces.append(_context_volume(spec, c, stride))
    for i, o in enumerate(o for o in spec.objects if o.show):
        color = OBJECT_COLORS[i % len(OBJECT_COLORS)]
        if o.surface:
            vertices, normals = spec.surface_file(o.path).corners
            surfaces.append(TriangleMesh(o.name, vertices, normals, color, "object", o.hatching))
            continue
        surfaces.append(_sourced_mask(spec, o.name, o.path, o.labels, color, stride, "object", o.hatching))
    slice_surface = None
    if not any(isinstance(s, VolumeSurface) and s.role == "context" for s in surfaces):
        hidden = next((c for c in spec.contexts if not c.surface), None)
        shells = [spec.surface_file(c.path) for c in spec.contexts if c.surface and c.show]
        if hidden is not None:
            slice_surface = _context_volume(spec, hidden, stride)
        elif shells:  # surfaces and no volume: their inside gives the slice faces
            mask, affine = surfaces_mask([(s.vertices, s.faces) for s in shells])
            slice_surface = _mask_volume("surfaces", mask, affine, CONTEXT_COLOR, stride, "context", "cross")
    fibers = fiber_sets(spec, surfaces)
    gray = None
    anatomy = anatomy_map(spec)
    tissue = spec.gray_matter
    if tissue is not None:
        volume = spec.volume(tissue.path)
        data, affine = volume.data, volume.affine
        if tissue.labels:  # a segmentation's cortex: a 0/1 map, cut to its box
            mask, affine = cropped_mask(volume_mask(spec, tissue.path, tissue.labels), affine)
            data = mask.astype(np.float32)
        gray = TissueMap("gray_matter", data, affine, float(tissue.threshold))
    st = spec.style
    style = RenderStyle(float(st.line_spacing_px), float(st.stroke_width_px), float(st.fiber_halo_px),
                        float(st.stipple_density), bool(st.anaglyph), float(st.endpoint_mm), str(st.clip))
    return RenderScene(bounds or spec.bounds(include_tractograms=False), tuple(surfaces), tuple(fibers),
                       warnings=iso_warnings(spec), gray_matter=gray, style=style,
                       slice_surface=slice_surface, anatomy=anatomy)


def anatomy_map(spec: SceneSpec) -> AnatomyMap | None:
    """The scalar volume stippled on the cuts by intensity: the first continuous context volume
    (a T1, an FA map; shown or hidden), where the scene has no gray matter to stipple (the
    sample's cuts keep their gray-matter stipples; an aseg gives its cortex as gray matter)."""
    if spec.gray_matter is not None:
        return None
    c = next((c for c in spec.contexts if not c.surface and c.label is None), None)
    if c is None:
        return None
    volume = spec.volume(c.path)
    return SourcedAnatomyMap(c.name, lambda: (volume.data, volume.affine))

