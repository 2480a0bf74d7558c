"""``SceneSpec`` (files, TOML) -> ``RenderScene`` (arrays, colours): what a renderer gets.

Why here and not in a renderer: every renderer needs the same thing from a scene file (the
voxels of each shown surface with its iso-value, the streamlines of each shown tractogram),
so reading data stays in one place and a renderer never opens a file. A label mask becomes a
smoothed 0..255 float32 volume with iso 127.5 (``MASK_SMOOTH_VOXELS``), so one extraction path
serves T1 iso-values and masks, and masks give smooth surfaces.
Hidden entries (``show = false``) are not loaded at all.
"""

from __future__ import annotations

import numpy as np

from renderers.base import Color, FiberSet, RenderScene, RenderStyle, TissueMap, VolumeSurface
from touchframe.data.scene_file import SceneSpec
from touchframe.data.smooth import ISO as SMOOTH_ISO
from touchframe.data.smooth import smooth_mask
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


def render_scene(spec: SceneSpec, bounds: Bounds | None = None, stride: int = 1) -> RenderScene:
    """Load the shown surfaces and tractograms of ``spec``; ``bounds`` default: the anatomy's."""
    surfaces: list[VolumeSurface] = []
    for c in spec.contexts:
        if not c.show:
            continue
        volume = spec.volume(c.path)
        if c.iso is not None:
            data, iso = volume.data, float(c.iso)
        else:
            data, iso = smooth_mask(volume.data == c.label, MASK_SMOOTH_VOXELS), SMOOTH_ISO
        surfaces.append(VolumeSurface(c.name, data, volume.affine, iso, CONTEXT_COLOR, stride,
                                      "context", c.hatching))
    for i, o in enumerate(o for o in spec.objects if o.show):
        volume = spec.volume(o.path)
        mask = smooth_mask(np.isin(volume.data, np.asarray(o.labels, dtype=np.float32)), MASK_SMOOTH_VOXELS)
        surfaces.append(VolumeSurface(o.name, mask, volume.affine, SMOOTH_ISO,
                                      OBJECT_COLORS[i % len(OBJECT_COLORS)], stride, "object", o.hatching))
    fibers = [FiberSet(t.name, spec.tractogram_file(t.path).tractogram, FIBER_COLORS[i % len(FIBER_COLORS)])
              for i, t in enumerate(t for t in spec.tractograms if t.show)]
    gray = None
    if spec.gray_matter is not None:
        volume = spec.volume(spec.gray_matter.path)
        gray = TissueMap("gray_matter", volume.data, volume.affine, float(spec.gray_matter.threshold))
    st = spec.style
    style = RenderStyle(float(st.line_spacing_px), float(st.stroke_width_px), float(st.fiber_halo_px),
                        float(st.stipple_density), bool(st.anaglyph))
    return RenderScene(bounds or spec.bounds(include_tractograms=False), tuple(surfaces), tuple(fibers),
                       gray_matter=gray, style=style)
