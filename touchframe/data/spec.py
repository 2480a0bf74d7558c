"""What a scene is, once read: ``SceneSpec`` and its entries, however the scene was given.

A TOML file (``from_toml``) and data files on the command line (``from_files``) both end
here; the spec names files and opens them lazily (headers first, voxels, triangles and
points on first use), each once, through its caches (``scene_caches``).
"""

from __future__ import annotations

from dataclasses import dataclass, field
from pathlib import Path

from touchframe.data.iso import otsu_threshold
from touchframe.data.mesh_files import SurfaceFile, is_freesurfer_geometry, is_gifti_name
from touchframe.data.scene_caches import SceneCaches
from touchframe.data.shown import shown_box
from touchframe.data.tractogram_files import TractogramFile, check_inside_volumes
from touchframe.data.volumes import Volume

SAMPLE = "sample"
"""The scene name that stands for the embedded sample wherever a scene is expected."""
FRAMED_MARGIN_MM = 3.0
"""Around what a framed scene shows (its voxel points are centres, on every other voxel)."""


def is_scene_path(item: str) -> bool:
    """A TOML scene file, by its extension (anything else is data, or ``sample``)."""
    return item.lower().endswith(".toml")


@dataclass(frozen=True)
class StyleSpec:
    """Style defaults; every field has the renderer's default, a scene overrides some."""

    hatching: str = "cross"
    line_spacing_px: float = 6.0
    stroke_width_px: float = 1.0
    fiber_halo_px: float = 3.0
    stipple_density: float = 1.0
    anaglyph: bool = False
    selection: str = "boxes"
    """The selection regions: ``boxes`` or ``spheres`` (``touchframe.scene.SELECTIONS``)."""
    fibers: str = "lines"
    """How streamlines are drawn (``touchframe.style_names.FIBER_MODES``): ``lines``, ``endpoints``
    (dots only) or ``both``; a tractogram's own ``fibers`` wins for it."""
    endpoint_snap_mm: float = 6.0
    """An end point within this distance of a context surface is drawn on it (the nearest point
    of the surface), one farther away where it is: tracts end in the cortex's gray matter, a few
    mm under the surface that is drawn, and a dot should mark where on the surface it ends."""
    endpoint_mm: float = 1.5
    """End dots' radius in mm (so a dot keeps its size to the brain as the view zooms)."""
    clip: str = "none"
    """Partial selection (``touchframe.style_names.CLIP_MODES``): in selection mode a selected
    fiber is drawn whole (``none``), only its parts inside the regions, or its stretch between
    them (``touchframe.fibers.clip``)."""


def is_surface_path(path: Path) -> bool:
    """A surface file (drawn as it is), by name (GIfTI) or content (FreeSurfer's magic)."""
    return is_gifti_name(path) or is_freesurfer_geometry(path)


@dataclass(frozen=True)
class ContextSpec:
    """A context surface: ``iso`` for a continuous volume (T1; None with no ``label``: Otsu's
    threshold), ``label`` (label values) for a mask, neither for a surface file."""

    name: str
    path: Path
    iso: float | None
    label: tuple[int, ...] | None
    hatching: str
    show: bool = True
    surface: bool = False
    """``path`` is a surface file (FreeSurfer geometry, GIfTI): drawn as it is."""


@dataclass(frozen=True)
class ObjectSpec:
    """A presegmented object: the voxels of ``path`` whose value is one of ``labels``, or the
    surface file ``path`` (``surface``, no labels)."""

    name: str
    path: Path
    labels: tuple[int, ...]
    hatching: str
    show: bool = True
    surface: bool = False


@dataclass(frozen=True)
class TissueSpec:
    """A tissue map (gray or white matter) for the cutting planes: a probability map, or with
    ``labels`` a label map (aseg) whose voxels with those labels are the tissue."""

    path: Path
    threshold: float = 0.5
    labels: tuple[int, ...] = ()


@dataclass(frozen=True)
class TractogramSpec:
    name: str
    path: Path
    show: bool = True
    fibers: str | None = None
    """This tractogram's ``[style] fibers`` (``FIBER_MODES``); None: the scene's."""

    def mode(self, style: StyleSpec) -> str:
        """How this tractogram is drawn: its own ``fibers``, else the scene's."""
        return self.fibers or style.fibers


@dataclass(frozen=True)
class SceneSpec:
    """A validated scene: what to load, where from; files are opened on first use.

    ``caches`` (``SceneCaches``: opened files and what is derived from them) is the only
    mutable part: a volume named twice (a T1 as context and as something else) is opened once.
    """

    source: str
    name: str
    contexts: tuple[ContextSpec, ...] = ()
    objects: tuple[ObjectSpec, ...] = ()
    gray_matter: TissueSpec | None = None
    white_matter: TissueSpec | None = None
    tractograms: tuple[TractogramSpec, ...] = ()
    style: StyleSpec = field(default_factory=StyleSpec)
    view: str | None = None
    """The named view a session starts from (``touchframe.view_names.VIEWS``: framed to fit),
    from ``--view`` or the TOML's ``[scene] view``; None: data files start ``oblique``, a TOML
    scene from ``Camera()``."""
    from_files: bool = False
    """Built from data files named on the command line (``from_files``), not read from TOML:
    ``render`` frames such a scene to fit (``touchframe.view_framing``)."""
    caches: SceneCaches = field(default_factory=SceneCaches, compare=False, repr=False)

    # -- what the scene names --------------------------------------------------------------

    def volume_entries(self) -> list[tuple[str, str, Path]]:
        """(role, name, path) of every volume, in file order: contexts, objects, tissue maps."""
        entries = [("context", c.name, c.path) for c in self.contexts if not c.surface]
        entries += [("object", o.name, o.path) for o in self.objects if not o.surface]
        for role, tissue in (("gray_matter", self.gray_matter), ("white_matter", self.white_matter)):
            if tissue is not None:
                entries.append((role, role, tissue.path))
        return entries

    def surface_entries(self) -> list[tuple[str, str, Path]]:
        """(role, name, path) of every surface file, in file order: contexts, then objects."""
        entries = [("context", c.name, c.path) for c in self.contexts if c.surface]
        return entries + [("object", o.name, o.path) for o in self.objects if o.surface]

    def iso_of(self, context: ContextSpec) -> tuple[float, str]:
        """(iso-value, how it was chosen) of a continuous context volume: the scene's ``iso``,
        else Otsu's threshold of its histogram (reads the voxels; cached)."""
        if context.iso is not None:
            return float(context.iso), "from the scene"
        path = context.path
        threshold = self.caches.otsu.get(path, lambda: otsu_threshold(self.volume(path).data))
        return threshold, "Otsu's threshold of its histogram"

    # -- lazy opening ------------------------------------------------------------------------

    def volume(self, path: Path) -> Volume:
        """The volume at ``path`` (one of this scene's), opened on first use (header only)."""
        return self.caches.volumes.get(path, lambda: Volume.from_path(path))

    def surface_file(self, path: Path) -> SurfaceFile:
        """The surface file at ``path``, opened on first use (its triangles read when used)."""
        return self.caches.surfaces.get(path, lambda: SurfaceFile.from_path(path))

    def surfaces(self) -> list[SurfaceFile]:
        """Every surface file of the scene, each once."""
        return list({path: self.surface_file(path) for _, _, path in self.surface_entries()}.values())

    def tractogram_file(self, path: Path) -> TractogramFile:
        """The tractogram file at ``path``, opened on first use (header only)."""
        return self.caches.tractograms.get(path, lambda: TractogramFile.from_path(path))

    def volumes(self) -> list[Volume]:
        """Every volume of the scene, opened (headers), each file once."""
        seen: dict[Path, Volume] = {}
        for _, _, path in self.volume_entries():
            if path not in seen:
                seen[path] = self.volume(path)
        return list(seen.values())

    @property
    def framed(self) -> bool:
        """The scene is framed to fit (data files, or a scene given a view): it is bounded by
        what it shows, not by its volumes' grids."""
        return self.from_files or self.view is not None

    def bounds(self, include_tractograms: bool = True):
        """World box (RAS+ mm) around everything in the scene, as ``touchframe.scene.Bounds``.

        Volumes need their headers only; tractograms need their points (skip them with
        ``include_tractograms=False`` when only the anatomy should frame the view). A scene
        with nothing in it gets the default MNI brain bounds. A ``framed`` scene is bounded by
        what it shows (``shown.shown_box``, plus ``FRAMED_MARGIN_MM``; reads the voxels), so its
        planes start at the anatomy's centre, not at the centre of a 256 mm FreeSurfer grid.
        """
        from touchframe.scene import Bounds

        boxes = [v.world_bounds() for v in self.volumes()] + [s.world_bounds() for s in self.surfaces()]
        shown = shown_box(self, include_tractograms) if self.framed else None
        if self.framed and shown is None:
            shown = shown_box(self, True)  # only fibers are drawn: they bound it
        if shown is not None:
            return Bounds(tuple((float(lo) - FRAMED_MARGIN_MM, float(hi) + FRAMED_MARGIN_MM)
                                for lo, hi in shown))  # type: ignore[arg-type]
        if include_tractograms:
            for spec in self.tractograms:
                box = self.tractogram_file(spec.path).facts().bounds
                if box is not None:
                    boxes.append(box)
        if not boxes:
            return Bounds()
        ranges = tuple((min(b[a][0] for b in boxes), max(b[a][1] for b in boxes)) for a in range(3))
        # A flat box (one slice, one straight fiber) would be rejected by Bounds: give it 1 mm.
        ranges = tuple((lo, hi) if hi > lo else (lo - 0.5, hi + 0.5) for lo, hi in ranges)
        return Bounds(ranges)  # type: ignore[arg-type]

    def tractogram_warnings(self) -> list[str]:
        """Read every tractogram and return its warnings plus the outside-the-volumes check."""
        volumes = [*self.volumes(), *self.surfaces()]
        lines: list[str] = []
        for spec in self.tractograms:
            opened = self.tractogram_file(spec.path)
            points = opened.check_points()  # all points, or a sample of a big .tck
            lines.extend(opened.warnings)
            outside = check_inside_volumes(str(spec.path), points, volumes)
            if outside:
                lines.append(outside)
        return lines
