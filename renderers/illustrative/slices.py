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
``StippleStyle.size_px`` image px: a dot is kept when the pixel under its centre carries its
slice's id + 4 (round, equal-size dots, never cut by the gray-matter boundary), and each of its
pixels only where the slice target shows its slice (an object in front hides it).

Volumes go to the GPU on the first frame that has planes, as normalised 8-bit textures:
``0.5 + (value - iso) / 2 s`` with ``s`` the larger distance of iso to the data's min or max,
so the iso-value is 0.5 for masks and scans alike and linear filtering keeps it (a mask is
exact; a T1's iso-line moves by at most 1/255 of its range). ``memory()`` lists them.
"""

from __future__ import annotations

import time
from dataclasses import dataclass, field
from typing import TYPE_CHECKING, Any

import numpy as np

from renderers.base import MemoryEntry, RenderScene, TissueMap, VolumeSurface
from renderers.gl import SAMPLER_UNITS
from renderers.stipple.tiles import TileSet, default_tiles
from renderers.stipple.walk import DEFAULT_DEPTH, Face, WalkStats, walk

if TYPE_CHECKING:
    from renderers.illustrative.renderer import IllustrativeRenderer
    from renderers.view import View

SLICE_IDS = (-1.0, -2.0, -3.0)
"""G-buffer object ids of the x, y, z slice faces (negative: never hatched)."""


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


def slice_volume(scene: RenderScene) -> VolumeSurface | None:
    """The volume the planes cut: the first context ``VolumeSurface``; None: nothing is cut."""
    return next((s for s in scene.surfaces if isinstance(s, VolumeSurface) and s.role == "context"), None)


def needed(scene: RenderScene) -> bool:
    """The slice pass may run (it draws only in frames with planes)."""
    return slice_volume(scene) is not None


def stipples_needed(scene: RenderScene) -> bool:
    return needed(scene) and scene.gray_matter is not None


@dataclass
class _Volume:
    source: VolumeSurface | TissueMap
    texture: Any
    world_to_tex: np.ndarray
    lo: np.ndarray
    hi: np.ndarray
    nbytes: int
    name: str


@dataclass
class SliceState:
    """What the slices own on the GPU, per renderer (``IllustrativeRenderer._slices``)."""

    volumes: dict[str, _Volume] = field(default_factory=dict)
    cut_vaos: dict[int, tuple[Any, Any]] = field(default_factory=dict)
    faces_vbo: Any = None
    faces_vao: Any = None
    points_vbo: Any = None
    points_vao: Any = None
    active: bool = False
    """This frame draws slices (the ink pass reads the slice target)."""
    stippled: bool = False
    """This frame drew stipples (the ink pass reads the stipple target)."""
    count: int = 0
    """Stipples uploaded in the last frame."""
    walk_ms: float = 0.0
    stats: WalkStats = field(default_factory=WalkStats)
    tiles: TileSet | None = None
    programs: dict[tuple[Any, ...], Any] = field(default_factory=dict)


def state(r: IllustrativeRenderer) -> SliceState:
    if r._slices is None:
        r._slices = SliceState()
    return r._slices


# -- the cut ---------------------------------------------------------------------------------------


def eye_world(view: View) -> np.ndarray:
    return np.linalg.inv(view.view_matrix)[:3, 3]


def cut_of(r: IllustrativeRenderer, view: View) -> tuple[np.ndarray, np.ndarray] | None:
    """(plane point, eye side per axis) of this frame's cut; None: no planes or no volume."""
    planes = view.state.planes
    if planes is None or r.scene is None or slice_volume(r.scene) is None:
        return None
    p = np.asarray(planes, np.float64)
    side = np.where(eye_world(view) - p >= 0.0, 1.0, -1.0)
    return p, side


def program(r: IllustrativeRenderer, name: str, defines: dict[str, object]) -> Any:
    """One program per (file, defines) of this module, compiled on first use."""
    from renderers.illustrative.renderer import SHADERS

    st = state(r)
    defines = {**defines, "GB_HALF": r._gb_half()}  # the G-buffer writers round 16-bit depths
    key = (name, *sorted(defines.items()))
    if key not in st.programs:
        assert r.gl is not None
        st.programs[key] = SHADERS.program(r.gl.ctx, name, defines or None)
    return st.programs[key]


def _origin(r: IllustrativeRenderer) -> tuple[float, float, float]:
    from renderers.illustrative.styles import gbuffer_origin

    assert r.scene is not None
    return tuple(float(c) for c in gbuffer_origin(r.scene.bounds.center))


def gbuffer_program(r: IllustrativeRenderer, view: View) -> tuple[Any, Any]:
    """(program, vao_of(mesh)) for the G-buffer pass: the ``CUT`` variant with its uniforms set
    when this frame cuts, else the plain program and the meshes' own vertex arrays."""
    cut = cut_of(r, view)
    st = state(r)
    live = {id(m) for m in r._meshes}
    for key in [k for k in st.cut_vaos if k not in live]:
        st.cut_vaos.pop(key)[1].release()
    if cut is None:
        return r._program("gbuffer.glsl"), lambda mesh: mesh.vao
    prog = program(r, "gbuffer.glsl", {"CUT": 1})
    point, side = cut
    prog["u_cut_point"].value = tuple(float(c) for c in point - np.asarray(_origin(r)))
    prog["u_cut_side"].value = tuple(float(c) for c in side)

    def vao_of(mesh: Any) -> Any:
        if id(mesh) not in st.cut_vaos:
            assert r.gl is not None
            vao = r.gl.ctx.vertex_array(prog, [(mesh.buffer.vbo, mesh.buffer.layout, "in_position",
                                                   "in_normal")])
            st.cut_vaos[id(mesh)] = (mesh, vao)
        prog["u_cut"].value = 1.0 if mesh.source.role == "context" else 0.0
        return st.cut_vaos[id(mesh)][1]

    return prog, vao_of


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


def _upload(r: IllustrativeRenderer, name: str, src: VolumeSurface | TissueMap) -> _Volume:
    import moderngl

    assert r.gl is not None
    data, affine = src.data, src.affine
    iso = src.iso if isinstance(src, VolumeSurface) else src.threshold
    if data.ndim != 3 or min(data.shape) < 2:
        from renderers.base import RendererError

        raise RendererError(f"{name}: a slice volume must be 3-D with at least 2 voxels a side, "
                            f"got shape {data.shape}")
    voxels = normalised(data, iso)
    shape = np.array(data.shape, np.float64)
    texture = r.gl.ctx.texture3d(tuple(int(s) for s in data.shape), 1, voxels, dtype="f1")
    texture.filter = (moderngl.LINEAR, moderngl.LINEAR)
    texture.repeat_x = texture.repeat_y = texture.repeat_z = False
    a = np.asarray(affine, np.float64)
    to_tex = np.diag([*(1.0 / shape), 1.0])
    to_tex[:3, 3] = 0.5 / shape
    corners = np.array([[i, j, k, 1.0] for i in (0, shape[0] - 1) for j in (0, shape[1] - 1)
                        for k in (0, shape[2] - 1)]) @ a.T
    lo, hi = corners[:, :3].min(axis=0), corners[:, :3].max(axis=0)
    return _Volume(src, texture, to_tex @ np.linalg.inv(a), lo, hi, len(voxels), name)


def volumes(r: IllustrativeRenderer) -> tuple[_Volume, _Volume | None]:
    """The context (and gray-matter) textures, uploaded on first use, kept for the same inputs."""
    assert r.scene is not None
    st = state(r)
    surface = slice_volume(r.scene)
    assert surface is not None
    wanted: dict[str, VolumeSurface | TissueMap] = {"context": surface}
    if r.scene.gray_matter is not None:
        wanted["gray"] = r.scene.gray_matter
    for key in list(st.volumes):
        if st.volumes[key].source is not wanted.get(key):
            st.volumes.pop(key).texture.release()
    for key, src in wanted.items():
        if key not in st.volumes:
            st.volumes[key] = _upload(r, f"volume:{src.name}", src)
    return st.volumes["context"], st.volumes.get("gray")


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


def _write(r: IllustrativeRenderer, attr_vbo: str, attr_vao: str, data: np.ndarray, program: Any,
           layout: str, name: str) -> Any:
    """A vbo holding ``data`` (grown by doubling, never shrunk) and its vertex array."""
    assert r.gl is not None
    st = state(r)
    vbo = getattr(st, attr_vbo)
    if vbo is None or vbo.size < data.nbytes:
        if vbo is not None:
            getattr(st, attr_vao).release()
            vbo.release()
        size = max(256, 1 << int(np.ceil(np.log2(max(data.nbytes, 1)))))
        vbo = r.gl.ctx.buffer(reserve=size, dynamic=True)
        setattr(st, attr_vbo, vbo)
        setattr(st, attr_vao, None)
    vao = getattr(st, attr_vao)
    if vao is None or vao.program is not program:  # another variant (e.g. GRAY) since last frame
        if vao is not None:
            vao.release()
        setattr(st, attr_vao, r.gl.ctx.vertex_array(program, [(vbo, layout, name)]))
    if data.nbytes:
        vbo.write(data.tobytes())
    return getattr(st, attr_vao)


def pass_slices(r: IllustrativeRenderer, view: View) -> None:
    """The slice faces into the G-buffer and the ``slice`` target (nothing without planes)."""
    import moderngl

    st = state(r)
    cut = cut_of(r, view)
    st.active = st.stippled = False
    if cut is None:
        return
    assert r.gl is not None and r.scene is not None
    context, gray = volumes(r)
    fs = faces(cut, context.lo, context.hi)
    if not fs:
        return
    st.active = True
    targets = r.gl.targets
    targets.framebuffer(("slice",)).use()
    targets.framebuffer(("slice",)).clear(0.0, 0.0, 0.0, 0.0)
    r._target_fbo((r._position_target(), "slice", "gb_depth"), view)
    ctx = r.gl.ctx
    ctx.enable(moderngl.DEPTH_TEST)
    ctx.depth_mask = True
    prog = program(r, "slices.glsl", {"GRAY": int(gray is not None)})
    matrices = view.uniform_bytes()
    for key in ("u_view", "u_proj"):
        prog[key].write(matrices[key])
    r._set(prog, u_origin=_origin(r), u_side=tuple(float(c) for c in cut[1]),
           u_line_px=float(max(1.0, round(r.base_style.width_px * view.pixel_scale))))
    context.texture.use(location=SAMPLER_UNITS["slice_volume"])
    prog["u_volume"].value = SAMPLER_UNITS["slice_volume"]
    prog["u_volume_tex"].write(_gl_mat(context.world_to_tex))
    if gray is not None:
        gray.texture.use(location=SAMPLER_UNITS["gray_volume"])
        prog["u_gray"].value = SAMPLER_UNITS["gray_volume"]
        prog["u_gray_tex"].write(_gl_mat(gray.world_to_tex))
    vao = _write(r, "faces_vbo", "faces_vao", _corners(fs), prog, "4f", "in_corner")
    vao.render(moderngl.TRIANGLES, vertices=6 * len(fs))
    ctx.disable(moderngl.DEPTH_TEST)


# -- stipples --------------------------------------------------------------------------------------


def stipple_density(r: IllustrativeRenderer, view: View) -> float:
    """Dots per render px^2 this frame."""
    assert r.scene is not None
    s = r.stipple
    relative = s.density if s.density is not None else r.scene.style.stipple_density
    return max(0.0, float(relative)) * s.per_px2 / view.pixel_scale ** 2


def pass_stipple(r: IllustrativeRenderer, view: View) -> None:
    """Walk the tiles, upload the dots, draw them into the ``stipple`` target."""
    import moderngl

    st = state(r)
    st.stippled = False
    if not st.active:
        return
    assert r.gl is not None
    cut = cut_of(r, view)
    context, _ = volumes(r)
    assert cut is not None
    if st.tiles is None:
        st.tiles = default_tiles()
    t0 = time.perf_counter()
    stats = WalkStats()
    points = walk(st.tiles, faces(cut, context.lo, context.hi), view.mvp, (view.width, view.height),
                  stipple_density(r, view), r.stipple.depth, stats)
    st.walk_ms, st.stats, st.count = 1000.0 * (time.perf_counter() - t0), stats, len(points)
    targets = r.gl.targets
    fbo = r._target_fbo(("stipple",), view)
    fbo.clear(0.0, 0.0, 0.0, 0.0)
    st.stippled = True
    if not len(points):
        return
    prog = program(r, "stipple.glsl", {})
    matrices = view.uniform_bytes()
    for key in ("u_view", "u_proj"):
        prog[key].write(matrices[key])
    unit = SAMPLER_UNITS["slice"]
    targets.get("slice").use(location=unit)
    prog["u_slice"].value = unit
    r._set(prog, u_viewport=(float(view.width), float(view.height)),
           u_radius_px=max(0.5, 0.5 * r.stipple.size_px * view.pixel_scale))
    vao = _write(r, "points_vbo", "points_vao", points, prog, "4f/i", "in_point")
    vao.render(moderngl.TRIANGLE_STRIP, vertices=4, instances=len(points))


# -- composition, memory, release ------------------------------------------------------------------


def compose_define(r: IllustrativeRenderer) -> int:
    """``SLICES`` of the ink pass's composition: 0 none this frame, 1 slices, 2 slices and stipples."""
    st = r._slices
    if st is None or not st.active:
        return 0
    return 2 if st.stippled else 1


def compose_targets(r: IllustrativeRenderer) -> dict[str, str]:
    """Sampler uniform -> target the ink pass's composition reads this frame."""
    level = compose_define(r)
    return {"u_slice": "slice", **({"u_stipple": "stipple"} if level > 1 else {})} if level else {}


def memory(r: IllustrativeRenderer) -> list[MemoryEntry]:
    st = r._slices
    if st is None:
        return []
    entries = [MemoryEntry(v.name, "texture", v.nbytes,
                           f"{v.texture.width}x{v.texture.height}x{v.texture.depth} R8: volume sampled on "
                           f"the cutting planes (only once a frame has planes)") for v in st.volumes.values()]
    if st.faces_vbo is not None:
        entries.append(MemoryEntry("slice:faces", "buffer", st.faces_vbo.size, "the slice face quads"))
    if st.points_vbo is not None:
        entries.append(MemoryEntry("stipple:points", "buffer", st.points_vbo.size,
                                   f"stipple instances (xyz + slice id float32; {st.count} last frame)"))
    return entries


def release(r: IllustrativeRenderer) -> None:
    st = r._slices
    if st is None:
        return
    for v in st.volumes.values():
        v.texture.release()
    for _, vao in st.cut_vaos.values():
        vao.release()
    for name in ("faces_vao", "faces_vbo", "points_vao", "points_vbo"):
        obj = getattr(st, name)
        if obj is not None:
            obj.release()
    for prog in st.programs.values():
        prog.release()
    r._slices = None
