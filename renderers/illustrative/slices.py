"""Cutting planes for the illustrative renderer: the cut, the slice faces, gray-matter stipples.

The cut (thesis 3.4, the usual illustration cutaway): the three planes x = p_x, y = p_y,
z = p_z split space into eight octants; the octant on the eye's side of all three planes
(``side = sign(eye - p)`` per axis, ties count as +) is removed from the *context* surfaces
(objects, e.g. the ventricles, stay whole and show inside the opening). Its three walls are
the slice faces, each the part of one plane bounded by the other two, all three turned to the
eye. The G-buffer pass compiles a ``CUT`` variant only in frames with planes (scenes without
planes run the plain program: no uniform branch), with ``u_cut`` 1 for context meshes.

Slice faces (``slices.glsl``) are drawn into the G-buffer like any surface, depth-tested, with
object id -1, -2, -3 (x, y, z): no hatching (the style table has no negative ids), but id
steps still ink their silhouettes against the surfaces and each other. Each samples the
context volume (the first context ``VolumeSurface``: a 0/1 mask or a T1 with its iso-value),
as a linearly filtered 3-D texture, on the plane: outside (value below iso) is discarded, the
iso-line (within one stroke width of it, by ``fwidth``) is inked in the ``slice`` target (red).

Gray matter (``RenderScene.gray_matter``): the same fragments write, in the ``slice`` target's
green channel, a code per pixel = slice id (1..3), + 4 where the gray-matter map (its own 3-D
texture) is at or above its threshold: the three slices share this one screen texture. The
stipple pass then draws the dots of ``renderers.stipple.walk`` (CPU walk of the recursive Wang
tiles, per slice face, against the view frustum) as instanced view-facing quads of
``StippleStyle.size_px`` image px: a dot is kept when the gray-matter map is on at its centre
(sampled there, a world point, so both eyes of a stereo frame keep the same dots) and the pixel
under its centre shows its slice (round, equal-size dots, never cut by the gray-matter
boundary), and each of its pixels only where the slice target shows its slice (an object in
front hides it).

Anatomy (``RenderScene.anatomy``, only where there is no gray matter: a T1 or an FA map alone):
the stipple pass draws the same walk's dots, each with its rank among the dots its tile keeps
(``walk(..., ranks=True)``, a fraction in (0, 1)), and keeps a dot where that fraction is below
the tone of the volume at its centre: a ranked prefix of every tile, blue noise at the tone
times ``AnatomyTone.peak`` times the stipple density, so the ink on the cut follows the
intensity. The tone (``AnatomyTone``): ``(value - lo) / (hi - lo)`` clipped to 0..1, ``lo``,
``hi`` the ``low_pct``, ``high_pct`` percentiles of the volume inside the cut volume (the head
or the brain mask: air and the grid's padding would otherwise set them), baked into the 8-bit
texture; then ``tone ** gamma`` in the shader (a live uniform). Measured in
``touchframe.commands.bench.anatomy_trade``.

Volumes go to the GPU on the first frame that has planes, as normalised 8-bit textures:
``0.5 + (value - iso) / 2 s`` with ``s`` the larger distance of iso to the data's min or max,
so the iso-value is 0.5 for masks and scans alike and linear filtering keeps it (a mask is
exact; a T1's iso-line moves by at most 1/255 of its range). ``memory()`` lists them.

``SliceLayer`` owns all of it (volume textures, the cut variants' vertex arrays, the face and
stipple buffers) and draws the ``slices`` and ``stipple`` passes; the renderer holds one
(``IllustrativeRenderer.slice_layer``) and gives it, explicitly, the shared ``PassContext``,
the scene, the meshes, the stroke width and the stipple style. The cut is decided once per
frame, by ``begin(view)``, from the view's cyclopean (centre-eye) camera, and every pass of the
frame (the G-buffer's ``CUT`` variant, the faces, the stipples) uses that decision: both eyes of
a stereo frame draw the same cut. The stipple walk likewise picks each tile's level and dots
from the cyclopean view and culls with the eye's own frustum (``draw_stipples``).
"""

from __future__ import annotations

import time
from collections.abc import Sequence
from dataclasses import dataclass
from typing import TYPE_CHECKING, Any

import numpy as np

from renderers.base import AnatomyMap, MemoryEntry, RendererError, RenderScene, TissueMap, VolumeSurface
from renderers.illustrative.context import PassContext
from renderers.illustrative.styles import gbuffer_origin
from renderers.stipple.tiles import TileSet, default_tiles
from renderers.stipple.walk import DEFAULT_DEPTH, Face, WalkStats, walk

if TYPE_CHECKING:
    from renderers.view import View

SLICE_IDS = (-1.0, -2.0, -3.0)
"""G-buffer object ids of the x, y, z slice faces (negative: never hatched)."""
COMPOSE_LEVELS = (0, 1, 2)
"""``SLICES`` of the ink pass: 0 no slices this frame, 1 slices, 2 slices and stipples."""


@dataclass(frozen=True)
class StippleStyle:
    """Live settings of the gray-matter stipples (read every frame)."""

    size_px: float = 2.0
    """Dot diameter in image px (times the supersampling)."""
    density: float | None = None
    """Dots per ``PER_PX2`` image px^2 relative to the default; None: the scene's
    ``[style] stipple_density``."""
    per_px2: float = 0.012
    """Dots per image px^2 at density 1 (one dot per ~83 px^2, ~9 px apart)."""
    depth: int = DEFAULT_DEPTH
    """Levels of tile subdivision the walk may descend."""


@dataclass(frozen=True)
class AnatomyTone:
    """The tone mapping of an anatomy volume to stipple density (see the module docstring;
    the defaults are measured in ``touchframe bench tradeoffs``, trade ``anatomy_tone``)."""

    low_pct: float = 10.0
    """Percentile inside the cut volume that gets no dots."""
    high_pct: float = 90.0
    """Percentile that gets the full density (brighter voxels too)."""
    gamma: float = 2.0
    """Density = tone ** gamma: above 1 spends the dots on the bright end (a T1's white matter
    against its cortex), below 1 on the dark."""
    peak: float = 5.0
    """Density at tone 1 relative to the gray-matter stipples' (``stipple_density``): the dots
    are shared out over a range of tones, not all or nothing."""


TONE_SAMPLES = 500_000
"""Voxels at most that the tone's percentiles are taken from (every k-th voxel per axis):
percentiles of a few 10^5 voxels are those of all to a fraction of a grey level, in ~50 ms
instead of a second for a 256^3 grid."""


def slice_volume(scene: RenderScene) -> VolumeSurface | None:
    """The volume the planes cut: the scene's ``slice_surface``, else the first context
    ``VolumeSurface``; None: nothing is cut."""
    if scene.slice_surface is not None:
        return scene.slice_surface
    return next((s for s in scene.surfaces if isinstance(s, VolumeSurface) and s.role == "context"), None)


def needed(scene: RenderScene) -> bool:
    """The slice pass may run (it draws only in frames with planes)."""
    return slice_volume(scene) is not None


def anatomy_of(scene: RenderScene) -> AnatomyMap | None:
    """The volume stippled by intensity: the scene's ``anatomy`` where it has no gray matter."""
    return scene.anatomy if scene.gray_matter is None else None


def stipples_needed(scene: RenderScene) -> bool:
    return needed(scene) and (scene.gray_matter is not None or anatomy_of(scene) is not None)


def _grid_points(shape: tuple[int, ...], step: int, affine: np.ndarray) -> np.ndarray:
    ijk = np.indices(tuple(len(range(0, n, step)) for n in shape), dtype=np.float64).reshape(3, -1).T * step
    a = np.asarray(affine, np.float64)
    return ijk @ a[:3, :3].T + a[:3, 3]


def foreground(anatomy: AnatomyMap, cut: VolumeSurface, samples: int = TONE_SAMPLES) -> np.ndarray:
    """Values of ``anatomy`` (every k-th voxel per axis, at most ~``samples``) at voxels inside
    ``cut`` (its nearest voxel at or above its iso-value, on any grid); all sampled values when
    none is inside."""
    data = np.asarray(anatomy.data)
    step = max(1, int(np.ceil((data.size / max(samples, 1)) ** (1.0 / 3.0))))
    values = data[::step, ::step, ::step].ravel(order="C")
    world = _grid_points(data.shape, step, anatomy.affine)
    c = np.asarray(cut.affine, np.float64)
    ijk = np.rint((world - c[:3, 3]) @ np.linalg.inv(c[:3, :3]).T).astype(np.int64)
    cut_data = np.asarray(cut.data)
    ok = np.all((ijk >= 0) & (ijk < np.array(cut_data.shape)), axis=1)
    inside = np.zeros(len(values), bool)
    inside[ok] = cut_data[ijk[ok, 0], ijk[ok, 1], ijk[ok, 2]] >= cut.iso
    return values[inside] if inside.any() else values


def tone_window(anatomy: AnatomyMap, cut: VolumeSurface, tone: AnatomyTone) -> tuple[float, float]:
    """(lo, hi): the intensities of tone 0 and 1 (``AnatomyTone``'s percentiles inside ``cut``)."""
    values = foreground(anatomy, cut).astype(np.float64)
    lo, hi = (float(v) for v in np.percentile(values, [tone.low_pct, tone.high_pct]))
    return (lo, hi) if hi > lo else (lo, lo + 1e-6 * max(1.0, abs(lo)))


def toned(data: np.ndarray, lo: float, hi: float) -> bytes:
    """uint8 tones ``255 (value - lo) / (hi - lo)`` clipped, in GL's order (as ``normalised``)."""
    scale = np.float32(255.0 / (hi - lo))
    n = np.asarray(data, np.float32) * scale
    n -= np.float32(lo) * scale
    np.clip(n, 0.0, 255.0, out=n)
    np.rint(n, out=n)
    return n.astype(np.uint8).tobytes(order="F")


@dataclass
class _Volume:
    source: VolumeSurface | TissueMap | AnatomyMap
    texture: Any
    world_to_tex: np.ndarray
    lo: np.ndarray
    hi: np.ndarray
    nbytes: int
    name: str
    window: tuple[float, float] | None = None
    """An anatomy's tone window (``tone_window``): a new one uploads it again."""
    window_of: tuple[Any, float, float] | None = None
    """(cut, low_pct, high_pct) that ``window`` was taken for: the one cache of the window. The
    cut is held, not its ``id()``: an id-keyed cache can answer for a freed object's successor."""


# -- the cut ---------------------------------------------------------------------------------------


def eye_world(view: View) -> np.ndarray:
    return np.linalg.inv(view.view_matrix)[:3, 3]


def cut_of(scene: RenderScene | None, view: View) -> tuple[np.ndarray, np.ndarray] | None:
    """(plane point, eye side per axis) of the cut seen from ``view``; None: no planes or no volume.

    The side is the cyclopean eye's (``View.cyclopean``), not this eye's: in stereo both eyes
    must see one object, and each eye's own side flips wherever the eyes straddle a plane (the
    default view looks straight down the centred x and y planes: the left eye would open the
    upper left quadrant, the right eye the upper right). Every pass of the frame reads it:
    the G-buffer's ``CUT`` variant, the faces, their ``u_side``, the stipples."""
    planes = view.state.planes
    if planes is None or scene is None or slice_volume(scene) is None:
        return None
    p = np.asarray(planes, np.float64)
    side = np.where(eye_world(view.cyclopean) - p >= 0.0, 1.0, -1.0)
    return p, side


# -- volumes ---------------------------------------------------------------------------------------


def normalised(data: np.ndarray, iso: float) -> bytes:
    """uint8 voxels with ``iso`` at 127.5 (see the module docstring), in GL's order (x fastest,
    i.e. Fortran order of ``data[i, j, k]``). float32 arithmetic in place: the sample's two
    197x233x189 volumes take ~0.1 s, not the seconds of float64 temporaries."""
    d = np.asarray(data)
    lo, hi = (float(d.min()), float(d.max())) if d.size else (iso, iso)
    s = max(hi - iso, iso - lo, 1e-12)
    scale = 255.0 / (2.0 * s)
    n = np.asarray(d, np.float32) * np.float32(scale)
    n += np.float32(127.5 - iso * scale)
    np.clip(n, 0.0, 255.0, out=n)
    np.rint(n, out=n)
    return n.astype(np.uint8).tobytes(order="F")


def _gl_mat(m: np.ndarray) -> bytes:
    return np.ascontiguousarray(m.T, np.float32).tobytes()


# -- slice faces -----------------------------------------------------------------------------------


def faces(cut: tuple[np.ndarray, np.ndarray], lo: np.ndarray, hi: np.ndarray) -> list[Face]:
    """The three walls of the removed octant inside the box ``lo..hi`` (empty ones left out)."""
    point, side = cut
    out = []
    for axis in range(3):
        if not lo[axis] <= point[axis] <= hi[axis]:
            continue
        j, k = (a for a in range(3) if a != axis)
        ranges = []
        for a in (j, k):
            ranges.append((point[a], hi[a]) if side[a] > 0 else (lo[a], point[a]))
        if any(b - a <= 0 for a, b in ranges):
            continue
        origin = np.zeros(3)
        origin[axis] = point[axis]
        u, v = np.eye(3)[j], np.eye(3)[k]
        out.append(Face(tuple(origin), tuple(u), tuple(v), ranges[0], ranges[1], axis + 1, axis))
    return out


def _corners(fs: list[Face]) -> np.ndarray:
    """Two triangles per face: world xyz + slice id, float32."""
    rows = []
    for f in fs:
        o, u, v = (np.asarray(x) for x in (f.origin, f.u_axis, f.v_axis))
        (u0, u1), (v0, v1) = f.u_range, f.v_range
        quad = [o + a * u + b * v for a, b in ((u0, v0), (u1, v0), (u1, v1), (u0, v0), (u1, v1), (u0, v1))]
        rows += [[*q, float(f.slice_id)] for q in quad]
    return np.asarray(rows, np.float32).reshape(-1, 4)


def stipple_density(style: StippleStyle, scene: RenderScene, view: View) -> float:
    """Dots per render px^2 this frame."""
    relative = style.density if style.density is not None else scene.style.stipple_density
    return max(0.0, float(relative)) * style.per_px2 / view.pixel_scale ** 2


@dataclass
class _Stream:
    """A vbo grown by doubling (never shrunk) and its vertex array for the last program."""

    vbo: Any = None
    vao: Any = None

    def release(self) -> None:
        for obj in (self.vao, self.vbo):
            if obj is not None:
                obj.release()
        self.vbo = self.vao = None


class SliceLayer:
    """The cutting planes of one renderer: the cut, the slice faces, the stipples (see the module)."""

    def __init__(self, passes: PassContext) -> None:
        self.passes = passes
        self.scene: RenderScene | None = None
        self.cut: tuple[np.ndarray, np.ndarray] | None = None
        """This frame's cut (``begin``): (plane point, eye side per axis); None: nothing is cut."""
        self.active = False
        """This frame draws slices (the ink pass reads the slice target)."""
        self.stippled = False
        """This frame drew stipples (the ink pass reads the stipple target)."""
        self.count = 0
        """Stipples uploaded in the last frame."""
        self.walk_ms = 0.0
        self.stats = WalkStats()
        self.tiles: TileSet | None = None
        self._volumes: dict[str, _Volume] = {}
        self.tone = AnatomyTone()
        """The anatomy's tone mapping this frame (``begin``)."""
        self._cut_vaos: dict[int, tuple[Any, Any]] = {}
        self._faces = _Stream()
        self._points = _Stream()

    def prepare(self, scene: RenderScene) -> None:
        """Nothing is uploaded here: volumes go to the GPU on the first frame with planes."""
        self.scene = scene

    def begin(self, view: View, tone: AnatomyTone | None = None) -> None:
        """Decide this frame's cut from ``view``'s cyclopean eye (its side of each plane, ``cut_of``);
        ``tone``: the anatomy's tone mapping this frame (the renderer's live setting)."""
        self.cut = cut_of(self.scene, view)
        self.tone = tone or AnatomyTone()

    def _program(self, name: str, defines: dict[str, object]) -> Any:
        """``name`` with ``defines`` and the G-buffer writers' ``GB_HALF`` (16-bit depths rounded)."""
        return self.passes.program(name, {**defines, "GB_HALF": self.passes.gb_half})

    def _origin(self) -> tuple[float, float, float]:
        assert self.scene is not None
        return tuple(float(c) for c in gbuffer_origin(self.scene.bounds.center))  # type: ignore[return-value]

    # -- the G-buffer pass's variant -----------------------------------------------------------

    def gbuffer_program(self, meshes: Sequence[Any], plain: Any) -> tuple[Any, Any]:
        """(program, vao_of(mesh)) for the G-buffer pass: the ``CUT`` variant with its uniforms set
        when this frame cuts, else ``plain`` and the meshes' own vertex arrays. ``meshes``: the
        renderer's uploaded meshes (``vao``, ``buffer``, ``source``, ``vertex_array(ctx,
        program)``); vertex arrays of buffers no longer among them are released."""
        live = {id(m.buffer) for m in meshes}  # a mesh given an index buffer has a new one
        for key in [k for k in self._cut_vaos if k not in live]:
            self._cut_vaos.pop(key)[1].release()
        if self.cut is None:
            return plain, lambda mesh: mesh.vao
        prog = self._program("gbuffer.glsl", {"CUT": 1})
        point, side = self.cut
        self.passes.set(prog, u_cut_point=tuple(float(c) for c in point - np.asarray(self._origin())),
                        u_cut_side=tuple(float(c) for c in side))

        def vao_of(mesh: Any) -> Any:
            if id(mesh.buffer) not in self._cut_vaos:
                self._cut_vaos[id(mesh.buffer)] = (mesh.buffer, mesh.vertex_array(self.passes.ctx, prog))
            self.passes.set(prog, u_cut=1.0 if mesh.source.role == "context" else 0.0)
            return self._cut_vaos[id(mesh.buffer)][1]

        return prog, vao_of

    # -- volumes -------------------------------------------------------------------------------

    def _upload(self, name: str, src: VolumeSurface | TissueMap | AnatomyMap,
                window: tuple[float, float] | None = None) -> _Volume:
        """``src`` as a texture: normalised about its iso-value or threshold, or for an anatomy
        its tones over ``window``."""
        import moderngl

        data, affine = src.data, src.affine
        if data.ndim != 3 or min(data.shape) < 2:
            raise RendererError(f"{name}: a slice volume must be 3-D with at least 2 voxels a side, "
                                f"got shape {data.shape}")
        if isinstance(src, AnatomyMap):
            assert window is not None
            voxels = toned(data, *window)
        else:
            voxels = normalised(data, src.iso if isinstance(src, VolumeSurface) else src.threshold)
        shape = np.array(data.shape, np.float64)
        texture = self.passes.ctx.texture3d(tuple(int(s) for s in data.shape), 1, voxels, dtype="f1")
        texture.filter = (moderngl.LINEAR, moderngl.LINEAR)
        texture.repeat_x = texture.repeat_y = texture.repeat_z = False
        a = np.asarray(affine, np.float64)
        to_tex = np.diag([*(1.0 / shape), 1.0])
        to_tex[:3, 3] = 0.5 / shape
        corners = np.array([[i, j, k, 1.0] for i in (0, shape[0] - 1) for j in (0, shape[1] - 1)
                            for k in (0, shape[2] - 1)]) @ a.T
        lo, hi = corners[:, :3].min(axis=0), corners[:, :3].max(axis=0)
        return _Volume(src, texture, to_tex @ np.linalg.inv(a), lo, hi, len(voxels), name, window)

    def volumes(self) -> tuple[_Volume, _Volume | None, _Volume | None]:
        """The context (and gray-matter or anatomy) textures, uploaded on first use, kept for the
        same inputs; the anatomy's for the same window too (taken again only when the anatomy,
        the cut or the ``tone`` percentiles change: ``_Volume.window_of``)."""
        assert self.scene is not None
        surface = slice_volume(self.scene)
        assert surface is not None
        wanted: dict[str, VolumeSurface | TissueMap | AnatomyMap] = {"context": surface}
        if self.scene.gray_matter is not None:
            wanted["gray"] = self.scene.gray_matter
        anatomy = anatomy_of(self.scene)
        window_of = (surface, self.tone.low_pct, self.tone.high_pct)
        window = None
        if anatomy is not None:
            wanted["anatomy"] = anatomy
            window = self._window(anatomy, window_of)
        for key in list(self._volumes):
            v = self._volumes[key]
            if v.source is not wanted.get(key) or (key == "anatomy" and v.window != window):
                self._volumes.pop(key).texture.release()
        for key, src in wanted.items():
            if key not in self._volumes:
                self._volumes[key] = self._upload(f"volume:{src.name}", src,
                                                  window if key == "anatomy" else None)
        if anatomy is not None:
            self._volumes["anatomy"].window_of = window_of
        return self._volumes["context"], self._volumes.get("gray"), self._volumes.get("anatomy")

    def _window(self, anatomy: AnatomyMap, window_of: tuple[Any, float, float]) -> tuple[float, float]:
        """``tone_window`` of ``anatomy`` in the cut at the percentiles of ``window_of``: the
        uploaded anatomy's own where it was taken for the same three, else computed afresh."""
        held = self._volumes.get("anatomy")
        if (held is not None and held.source is anatomy and held.window is not None
                and held.window_of is not None and held.window_of[0] is window_of[0]
                and held.window_of[1:] == window_of[1:]):
            return held.window
        return tone_window(anatomy, window_of[0], self.tone)  # window_of holds this tone's percentiles

    def _write(self, stream: _Stream, data: np.ndarray, program: Any, layout: str, *names: str) -> Any:
        """``stream``'s vbo holding ``data`` (grown by doubling, never shrunk) and its vertex array."""
        ctx = self.passes.ctx
        if stream.vbo is None or stream.vbo.size < data.nbytes:
            if stream.vbo is not None:
                stream.vao.release()
                stream.vbo.release()
            size = max(256, 1 << int(np.ceil(np.log2(max(data.nbytes, 1)))))
            stream.vbo = ctx.buffer(reserve=size, dynamic=True)
            stream.vao = None
        if stream.vao is None or stream.vao.program is not program:  # another variant (e.g. GRAY)
            if stream.vao is not None:
                stream.vao.release()
            stream.vao = ctx.vertex_array(program, [(stream.vbo, layout, *names)])
        if data.nbytes:
            stream.vbo.write(data.tobytes())
        return stream.vao

    # -- passes --------------------------------------------------------------------------------

    def draw_slices(self, view: View, width_px: float) -> None:
        """The ``slices`` pass: the faces into the G-buffer and the ``slice`` target (nothing
        without a cut); ``width_px``: the base style's stroke width (image px), the iso-line's."""
        import moderngl

        cut = self.cut
        self.active = self.stippled = False
        if cut is None:
            return
        passes = self.passes
        context, gray, _ = self.volumes()
        fs = faces(cut, context.lo, context.hi)
        if not fs:
            return
        self.active = True
        targets = passes.gl.targets
        targets.framebuffer(("slice",)).use()
        targets.framebuffer(("slice",)).clear(0.0, 0.0, 0.0, 0.0)
        passes.target_fbo(("gb_texel", "slice", "gb_depth"), view)
        ctx = passes.ctx
        ctx.enable(moderngl.DEPTH_TEST)
        ctx.depth_mask = True
        prog = self._program("slices.glsl", {"GRAY": int(gray is not None)})
        matrices = view.uniform_bytes()
        passes.set(prog, u_view=matrices["u_view"], u_proj=matrices["u_proj"])
        passes.set(prog, u_side=tuple(float(c) for c in cut[1]),
                   u_line_px=float(max(1.0, round(width_px * view.pixel_scale))))
        passes.texture_unit(prog, "u_volume", context.texture, "slice_volume")
        passes.set(prog, u_volume_tex=_gl_mat(context.world_to_tex))
        if gray is not None:
            passes.texture_unit(prog, "u_gray", gray.texture, "gray_volume")
            passes.set(prog, u_gray_tex=_gl_mat(gray.world_to_tex))
        vao = self._write(self._faces, _corners(fs), prog, "4f", "in_corner")
        vao.render(moderngl.TRIANGLES, vertices=6 * len(fs))
        ctx.disable(moderngl.DEPTH_TEST)

    def draw_stipples(self, view: View, style: StippleStyle) -> None:
        """The ``stipple`` pass: walk the tiles, upload the dots, draw them into ``stipple``
        (the gray matter's, else the anatomy's with their ranks: ``ANATOMY``).

        The walk's levels and dot counts come from the cyclopean view (``View.cyclopean``): a
        tile's screen area differs a little between the eyes, and a count or a subdivision taken
        per eye would give the two eyes other dots, which do not fuse. Culling uses the eye's own
        frustum: it only drops tiles wholly outside the eye's image, so it changes no dot the
        eye shows."""
        import moderngl

        self.stippled = False
        if not self.active:
            return
        assert self.scene is not None
        cut = self.cut
        context, gray, anatomy = self.volumes()
        assert cut is not None and (gray or anatomy) is not None  # planned only with one of them
        if self.tiles is None:
            self.tiles = default_tiles()
        t0 = time.perf_counter()
        stats = WalkStats()
        center = view.cyclopean
        density = stipple_density(style, self.scene, center) * (self.tone.peak if gray is None else 1.0)
        points = walk(self.tiles, faces(cut, context.lo, context.hi), center.mvp, (view.width, view.height),
                      density, style.depth, stats, cull=None if center is view else view.mvp,
                      ranks=gray is None)
        self.walk_ms, self.stats, self.count = 1000.0 * (time.perf_counter() - t0), stats, len(points)
        passes = self.passes
        fbo = passes.target_fbo(("stipple",), view)
        fbo.clear(0.0, 0.0, 0.0, 0.0)
        self.stippled = True
        if not len(points):
            return
        prog = self._program("stipple.glsl", {"ANATOMY": int(gray is None)})
        matrices = view.uniform_bytes()
        passes.set(prog, u_view=matrices["u_view"], u_proj=matrices["u_proj"])
        passes.bind(prog, {"u_slice": "slice"})
        if gray is not None:
            passes.texture_unit(prog, "u_gray", gray.texture, "gray_volume")
            passes.set(prog, u_gray_tex=_gl_mat(gray.world_to_tex))
            layout, names = "4f/i", ("in_point",)
        else:
            assert anatomy is not None
            passes.texture_unit(prog, "u_anatomy", anatomy.texture, "anatomy_volume")
            passes.set(prog, u_anatomy_tex=_gl_mat(anatomy.world_to_tex), u_gamma=float(self.tone.gamma))
            layout, names = "4f 1f/i", ("in_point", "in_rank")
        passes.set(prog, u_viewport=(float(view.width), float(view.height)),
                   u_radius_px=max(0.5, 0.5 * style.size_px * view.pixel_scale))
        vao = self._write(self._points, points, prog, layout, *names)
        vao.render(moderngl.TRIANGLE_STRIP, vertices=4, instances=len(points))

    # -- composition, memory, release ----------------------------------------------------------

    def compose_define(self) -> int:
        """``SLICES`` of the ink pass's composition (``COMPOSE_LEVELS``) this frame."""
        if not self.active:
            return 0
        return 2 if self.stippled else 1

    def compose_targets(self) -> dict[str, str]:
        """Sampler uniform -> target the ink pass's composition reads this frame."""
        level = self.compose_define()
        return {"u_slice": "slice", **({"u_stipple": "stipple"} if level > 1 else {})} if level else {}

    def memory(self) -> list[MemoryEntry]:
        entries = [MemoryEntry(v.name, "texture", v.nbytes,
                               f"{v.texture.width}x{v.texture.height}x{v.texture.depth} R8: volume sampled "
                               f"on the cutting planes (only once a frame has planes)")
                   for v in self._volumes.values()]
        if self._faces.vbo is not None:
            entries.append(MemoryEntry("slice:faces", "buffer", self._faces.vbo.size, "the slice face quads"))
        if self._points.vbo is not None:
            entries.append(MemoryEntry("stipple:points", "buffer", self._points.vbo.size,
                                       f"stipple instances (xyz + slice id (+ rank: an anatomy) float32; "
                                       f"{self.count} last frame)"))
        return entries

    def release(self) -> None:
        for v in self._volumes.values():
            v.texture.release()
        for _, vao in self._cut_vaos.values():
            vao.release()
        self._faces.release()
        self._points.release()
        self._volumes, self._cut_vaos = {}, {}
        self.scene, self.cut = None, None
        self.active = self.stippled = False
        self.count = 0
