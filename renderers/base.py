"""The renderer contract: what every renderer does, and the inputs it gets.

A renderer's life, driven by ``renderers.frame.render_image`` (offscreen) or by the app:

    renderer = registry.create("shaded")
    renderer.prepare(gl, render_scene)      # upload only what the scene needs
    renderer.resize(width, height)          # render-pixel size (supersampled); drops targets
    renderer.render(view, framebuffer)      # draw one view into the given framebuffer
    renderer.memory()                       # [(name, kind, bytes, why), ...] it owns
    renderer.release()                      # free everything it owns

Why ``RenderScene`` and not ``SceneSpec``: a renderer should not open files or know TOML; it
gets arrays (a volume with its affine and iso-value, a mesh, a tractogram) and colours, so a
test can hand it an icosphere and a two-point fiber. ``touchframe.commands.scene_inputs`` turns a
``SceneSpec`` into one.

Who owns what: the *frame* (``renderers.gl.RenderTargets``, one table for the whole frame)
owns the render targets, including the framebuffer a renderer draws into; the renderer says
which attachments that framebuffer needs (``output_targets``) and asks the same table for its
intermediate targets. ``memory()`` lists what the renderer owns itself (buffers, volume
textures); ``renderers.gl.memory_report`` adds the targets table, so nothing is counted twice.

Meshes from the iso-surface extractor (``renderers.isosurface``): anything with the
attributes of ``MeshBuffer`` below (``vbo``, ``vertex_count``, ``nbytes``, ``bounds``,
``layout``) can be drawn; ``as_mesh_buffer`` adapts an object that spells ``nbytes`` as
``bytes`` or lacks ``layout`` (then ``"3f 1u"``, ``renderers.mesh_normal.MESH_LAYOUT``:
interleaved world-mm position float32 and the unit normal as an octahedral code in one uint32,
16 B, one vertex per triangle corner, no index buffer — what transform feedback writes).
"""

from __future__ import annotations

from collections.abc import Callable, Sequence
from dataclasses import dataclass, field
from typing import TYPE_CHECKING, Any, NamedTuple, Protocol, TypeVar, runtime_checkable

import numpy as np

from renderers.mesh_normal import MESH_LAYOUT, pack_vertices
from touchframe.console import UserError

if TYPE_CHECKING:
    import moderngl

    from renderers.gl import GLContext
    from renderers.view import View
    from touchframe.fibers.ends import PlacedEnds
    from touchframe.fibers.tractogram import Tractogram
    from touchframe.gestures.overlay import Overlay
    from touchframe.scene import Bounds, Box, Scene, Sphere

Color = tuple[float, float, float, float]
"""Linear RGBA in 0..1 (alpha < 1: drawn translucent, after everything opaque)."""


class RendererError(UserError):
    """A renderer cannot do what was asked (missing feature, GL limit); one line for the user."""


class MemoryEntry(NamedTuple):
    """One GPU allocation: ``kind`` is ``buffer``, ``texture`` or ``renderbuffer``."""

    name: str
    kind: str
    bytes: int
    why: str


# -- inputs ------------------------------------------------------------------------------------


@dataclass(frozen=True, eq=False)
class VolumeSurface:
    """An iso-surface to extract: ``data`` (float32, voxel grid), ``affine`` voxel -> world mm.

    A label mask arrives as a 0/1 volume with ``iso = 0.5``, so one extraction path serves both.
    """

    name: str
    data: np.ndarray
    affine: np.ndarray
    iso: float
    color: Color = (0.85, 0.82, 0.78, 1.0)
    stride: int = 1
    role: str = "context"
    """``context`` (hatched in the illustrative renderer) or ``object`` (own style)."""
    hatching: str = "cross"


class _MadeOnUse:
    """Voxels made on first use by ``_make`` (returns (data, affine)), once: ``data``, ``affine``,
    ``made`` (whether they exist yet), ``made_s`` (seconds ``_make`` took, 0 until made)."""

    _make: Callable[[], tuple[np.ndarray, np.ndarray]]
    _made: tuple[np.ndarray, np.ndarray] | None
    made_s: float

    def _voxels(self) -> tuple[np.ndarray, np.ndarray]:
        if self._made is None:
            import time

            start = time.perf_counter()
            object.__setattr__(self, "_made", self._make())
            object.__setattr__(self, "made_s", time.perf_counter() - start)
        assert self._made is not None
        return self._made

    @property
    def data(self) -> np.ndarray:
        return self._voxels()[0]

    @property
    def affine(self) -> np.ndarray:
        return self._voxels()[1]

    @property
    def made(self) -> bool:
        """Whether the voxels exist yet (tests: a cached start makes none)."""
        return self._made is not None


class SourcedVolumeSurface(_MadeOnUse, VolumeSurface):  # type: ignore[misc]
    """A ``VolumeSurface`` whose voxels are made on first use, named by ``source_key``.

    Why: on a software rasterizer the iso-surface comes from the disk cache
    (``renderers.isosurface.mesh_cache``), and a key made of what produces the voxels (the
    file's bytes, the labels, the smoothing, the crop) finds it without reading or smoothing
    a voxel; ``data`` and ``affine`` are made (once) only when something needs them: a cache
    miss, the slice pass's volume texture, a GPU extraction.
    ``make`` returns (data, affine); ``source_key`` must change whenever its result would.
    ``made_s``: seconds ``make`` took (0 until made), so a preparation's time can be split into
    reading the data and extracting.
    """

    def __init__(self, name: str, make: Callable[[], tuple[np.ndarray, np.ndarray]], iso: float,
                 source_key: tuple[bytes, ...], color: Color = (0.85, 0.82, 0.78, 1.0), stride: int = 1,
                 role: str = "context", hatching: str = "cross") -> None:
        for key, value in (("name", name), ("iso", iso), ("color", color), ("stride", stride),
                           ("role", role), ("hatching", hatching), ("source_key", source_key),
                           ("_make", make), ("_made", None), ("made_s", 0.0)):
            object.__setattr__(self, key, value)

    def __repr__(self) -> str:
        return f"SourcedVolumeSurface({self.name!r}, iso={self.iso}, stride={self.stride}, made={self.made})"


@dataclass(frozen=True, eq=False)
class TriangleMesh:
    """Triangles given directly (tests, imported meshes): (N, 3) vertices, three per triangle."""

    name: str
    vertices: np.ndarray
    normals: np.ndarray
    color: Color = (0.85, 0.82, 0.78, 1.0)
    role: str = "context"
    hatching: str = "cross"


@dataclass(frozen=True, eq=False)
class FiberSet:
    """One tractogram drawn in one colour."""

    name: str
    tractogram: Tractogram
    color: Color = (0.8, 0.1, 0.1, 1.0)
    mode: str = "lines"
    """``lines``, ``endpoints`` (the end dots only) or ``both`` (the scene's ``[style] fibers``)."""
    ends: np.ndarray | PlacedEnds | None = None
    """Where each streamline's two end dots go, (2 S, 3) RAS+ mm, first and last point of each in
    turn: on the context surface where it is near (``touchframe.fibers.ends``; a ``PlacedEnds``
    places them as frames first draw them); None: at the end points themselves."""


@dataclass(frozen=True, eq=False)
class TissueMap:
    """A tissue probability map (gray matter) sampled on the cutting planes: ``data`` float32
    0..1 on a voxel grid, ``affine`` voxel -> world mm; inside where ``data >= threshold``."""

    name: str
    data: np.ndarray
    affine: np.ndarray
    threshold: float = 0.5


@dataclass(frozen=True, eq=False)
class AnatomyMap:
    """A scalar volume (a T1, an FA map) stippled on the cutting planes, its dots denser where
    it is brighter: ``data`` on a voxel grid (any range; the renderer's tone mapping takes robust
    percentiles of it inside the cut volume), ``affine`` voxel -> world mm. A scene gets one only
    when it has no ``gray_matter`` to stipple (``touchframe.commands.scene_inputs``)."""

    name: str
    data: np.ndarray
    affine: np.ndarray


class SourcedAnatomyMap(_MadeOnUse, AnatomyMap):  # type: ignore[misc]
    """An ``AnatomyMap`` whose voxels are read on first use (``make`` returns (data, affine)):
    a frame without planes, or a start whose meshes come from the disk cache, reads none."""

    def __init__(self, name: str, make: Callable[[], tuple[np.ndarray, np.ndarray]]) -> None:
        for key, value in (("name", name), ("_make", make), ("_made", None), ("made_s", 0.0)):
            object.__setattr__(self, key, value)

    def __repr__(self) -> str:
        return f"SourcedAnatomyMap({self.name!r}, made={self.made})"


@dataclass(frozen=True)
class RenderStyle:
    """The scene file's ``[style]`` table, as numbers a renderer reads (defaults: the
    renderer's own). Image pixels, not render pixels: supersampling scales them."""

    line_spacing_px: float = 6.0
    stroke_width_px: float = 1.0
    fiber_halo_px: float = 3.0
    stipple_density: float = 1.0
    anaglyph: bool = False
    endpoint_mm: float = 1.5
    """End dots' radius in mm (``[style] endpoint_mm``)."""
    clip: str = "none"
    """``[style] clip``: in selection mode the application draws the selected fibers' pieces
    (``FrameState.clipped``) instead of the whole fibers."""


@dataclass(frozen=True, eq=False)
class RenderScene:
    """Everything a renderer may draw, as arrays; ``bounds`` frames the camera.

    ``slice_surface``: the context volume the cutting planes cut (inside white, boundary
    black), the first context surface by default; ``gray_matter``: stippled on the slices."""

    bounds: Bounds
    surfaces: tuple[VolumeSurface | TriangleMesh, ...] = ()
    fibers: tuple[FiberSet, ...] = ()
    background: tuple[float, float, float] = (1.0, 1.0, 1.0)
    warnings: list[str] = field(default_factory=list)
    gray_matter: TissueMap | None = None
    style: RenderStyle = field(default_factory=RenderStyle)
    slice_surface: VolumeSurface | None = None
    """The volume the planes cut when it is not drawn itself (a scene of surface files with a
    hidden T1 or segmentation); None: the first context ``VolumeSurface``."""
    anatomy: AnatomyMap | None = None
    """Stippled on the slices by intensity where there is no ``gray_matter`` (which wins)."""


@dataclass(frozen=True, eq=False)
class FrameState:
    """What changes from frame to frame besides the camera: it rides on ``View.state``.

    Why not in ``RenderScene``: a plane drag changes ``planes`` 60 times a second; ``prepare``
    (uploads, extraction) must not run for that. A renderer reads what it draws and ignores
    the rest; the default (no planes, no boxes, no overlay) draws the plain scene.
    """

    planes: tuple[float, float, float] | None = None
    """Positions (mm) of the x, y, z cutting planes; None: the context is not cut."""
    boxes: tuple[Box, ...] = ()
    selection_mode: bool = False
    """Only the fibers through both boxes (or spheres) are drawn (``selected``)."""
    selected: dict[str, np.ndarray] | None = None
    """Fiber set name -> bool mask per streamline, in selection mode (None: all drawn)."""
    overlay: Overlay | None = None
    """The gesture machine's hints (frame border, icons, plane lines, lit box face)."""
    moving: bool = False
    """The view is changing: a renderer may draw a cheaper level and refine when it stops."""
    spheres: tuple[Sphere, ...] = ()
    selection: str = "boxes"
    """Which regions select (``touchframe.scene.Scene.selection``): ``boxes`` or ``spheres``;
    ``selected`` holds the fibers through both of those, and only they are drawn."""
    clipped: dict[str, Tractogram] | None = None
    """Fiber set name -> the pieces of its selected streamlines inside or between the regions
    (``[style] clip``), drawn as its lines instead of the whole selected streamlines; the end
    dots stay the selected streamlines' own (where the tract ends). None: whole fibers."""
    approximate: bool = False
    """``selected`` came from a display prefix while a finger moves (a big tractogram): the
    overlay marks the regions with "≈" until the exact answer of the released hand arrives."""

    @classmethod
    def from_scene(cls, scene: Scene, *, cut: bool = True, overlay: Overlay | None = None,
                   selected: dict[str, np.ndarray] | None = None, moving: bool = False,
                   clipped: dict[str, Tractogram] | None = None, approximate: bool = False) -> FrameState:
        """The state of ``touchframe.scene.Scene`` (planes, boxes or spheres, selection mode)."""
        return cls(tuple(scene.planes) if cut else None, tuple(scene.boxes or ()),  # type: ignore[arg-type]
                   scene.selection_mode, selected, overlay, moving, tuple(scene.spheres or ()),
                   scene.selection, clipped, approximate)


# -- meshes on the GPU ---------------------------------------------------------------------------


@runtime_checkable
class MeshBuffer(Protocol):
    """A triangle mesh in a GPU buffer, drawn with ``GL_TRIANGLES`` and no index buffer."""

    vbo: moderngl.Buffer
    vertex_count: int
    nbytes: int
    bounds: tuple[np.ndarray, np.ndarray]
    layout: str


@dataclass
class SimpleMeshBuffer:
    """The ``MeshBuffer`` this package builds itself (uploads, adapters)."""

    vbo: Any
    vertex_count: int
    nbytes: int
    bounds: tuple[np.ndarray, np.ndarray]
    layout: str = MESH_LAYOUT
    owned: bool = True
    """Release the vbo with the renderer (False: the extractor's cache owns it)."""


def as_mesh_buffer(mesh: Any) -> SimpleMeshBuffer:
    """Adapt an extractor's mesh object (e.g. ``renderers.isosurface.GpuMesh``); not owned."""
    nbytes = getattr(mesh, "nbytes", None)
    if nbytes is None:
        nbytes = getattr(mesh, "bytes", None)
    if nbytes is None:
        nbytes = mesh.vbo.size
    bounds = getattr(mesh, "bounds", None)
    return SimpleMeshBuffer(mesh.vbo, int(mesh.vertex_count), int(nbytes), bounds,
                            getattr(mesh, "layout", MESH_LAYOUT), owned=False)


def upload_mesh(ctx: moderngl.Context, vertices: np.ndarray, normals: np.ndarray) -> SimpleMeshBuffer:
    """Interleave (N, 3) positions (float32) and normals (octahedral uint32 codes) into one vbo
    (layout ``3f 1u``, 16 B a vertex: ``renderers.mesh_normal``)."""
    v = np.asarray(vertices, dtype=np.float64)
    n = np.asarray(normals, dtype=np.float64)
    if v.shape != n.shape or v.ndim != 2 or v.shape[1] != 3 or len(v) % 3:
        raise ValueError(f"mesh needs (3k, 3) vertices and normals, got {v.shape} and {n.shape}")
    vbo = ctx.buffer(pack_vertices(v, n))
    bounds = (v.min(axis=0), v.max(axis=0)) if len(v) else (np.zeros(3), np.zeros(3))
    return SimpleMeshBuffer(vbo, len(v), vbo.size, bounds)


# -- the contract -----------------------------------------------------------------------------


@runtime_checkable
class Renderer(Protocol):
    """What every renderer implements (registered under the entry point group
    ``touchframe.renderers``; chosen with ``--renderer NAME``).

    Optional, the one hook for measurement: an ``observer`` attribute (``touchframe.instrument``,
    default ``NULL``) told each pass of the frame as a span ``pass:NAME``; the benches time passes
    through it, and a renderer without one is measured whole."""

    name: str
    output_targets: tuple[str, ...]
    """Attachments of the framebuffer ``render`` draws into, names in ``renderers.gl.TARGETS``
    (e.g. ``("color", "depth")`` for geometry drawn straight into it, ``("color",)`` for a
    renderer whose last pass is full-screen)."""
    overlap_px: int
    """Widest screen-space kernel in render pixels: tiles overlap by at least this much."""

    def prepare(self, gl: GLContext, scene: RenderScene) -> None:
        """Upload what the scene needs and nothing else; call again when the scene changes
        (a renderer rebuilds only what changed)."""

    def resize(self, width: int, height: int) -> None:
        """Render size in pixels (supersampled); intermediate targets are dropped."""

    def render(self, view: View, framebuffer: moderngl.Framebuffer) -> None:
        """Draw ``view`` into ``framebuffer`` (its size is the last ``resize``)."""

    def memory(self) -> list[MemoryEntry]:
        """Every GPU allocation the renderer owns, with bytes and why it exists."""

    def release(self) -> None:
        """Free everything the renderer owns; ``prepare`` may be called again after."""


_Made = TypeVar("_Made")


def reuse_uploads(uploaded: Sequence[_Made], sources: Sequence[Any], make: Callable[[Any], _Made | None],
                  release: Callable[[_Made], None]) -> list[_Made]:
    """GPU objects for ``sources`` on a new ``prepare``: keep those already uploaded for the same
    input object (``item.source``), make the missing ones (``make`` may return None: nothing
    to draw), and release the ones no source needs any more.  Order follows ``sources``."""
    kept = {id(item.source): item for item in uploaded}  # type: ignore[attr-defined]
    out = []
    for source in sources:
        item = kept.pop(id(source), None) or make(source)
        if item is not None:
            out.append(item)
    for stale in kept.values():
        release(stale)
    return out
