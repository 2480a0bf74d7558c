"""GPU marching cubes: count, compact, extract — a geometry shader whose triangles transform
feedback writes into a buffer sized exactly by the count, cached until the iso-value or the
stride changes (thesis 3.1).

Why count first (the thesis sized its buffer by a guess, "a quarter of the worst case"): the
worst case is 5 triangles (240 B) a cell — 2.1 GB for the 197 x 233 x 189 sample — and a
guess either wastes memory or drops triangles. The passes (``glsl/mc_*.glsl``):

1. count (full grid): one point per block of 2x2x2 cells classifies its 8 cells from 27 texel
   fetches; the geometry shader emits one bare point per triangle to come, rasterizer off, and
   ``GL_PRIMITIVES_GENERATED`` is the exact triangle count.
2. compact (full grid): the same walk emits the index of each active cell (one with triangles),
   captured into a buffer of ``4 * count`` bytes (active cells <= triangles, a transient).
3. bounds (active cells): their world boxes as points on a 1x1 pair of RGBA32F targets with
   MAX blending, so ``GpuMesh.bounds`` (within one cell of the surface) needs no read-back.
4. extract (active cells): vertices on the cut edges and gradient normals, captured into
   ``48 * count`` bytes; ``GL_PRIMITIVES_GENERATED`` must equal the count or it is an error.

Why compact: a geometry shader's cost is mostly per invocation (on llvmpipe an extraction over
all 8.6 M cells of the sample costs 1.7 s *with nothing to emit*); the heavy shader runs only
on the ~3 % of cells the surface crosses, the full-grid passes stay light. Why queries and not
a compute shader with an atomic counter: compute needs GL 4.3, which macOS never got; this
runs on any GL 3.3 core context.

Output layout ``"3f 1u"`` (16 B a vertex): interleaved position, world mm float32 (voxel
indices through the full 4x4 affine, oblique or mirrored), and the unit normal as an octahedral
code in one uint32 (``renderers.mesh_normal``), three vertices per triangle, no index buffer;
triangles counter-clockwise seen from the side below the iso-value (outside a mask), normals
pointing there (down the gradient). ``renderers.isosurface.reference`` is
the same algorithm on the CPU, vertex for vertex and in the same order.

GL state: extraction binds its own 1x1 framebuffer (every draw needs a complete one, even with
the rasterizer off), enables then disables ``BLEND`` and ``RASTERIZER_DISCARD`` (equation
back to ``FUNC_ADD``), uses texture units 0 and 1, and rebinds the framebuffer that was bound.
"""

from __future__ import annotations

import time
from collections.abc import Callable
from dataclasses import dataclass, field
from pathlib import Path
from typing import TYPE_CHECKING, Any

import numpy as np

from renderers.base import MemoryEntry, RendererError
from renderers.isosurface.reference import cell_grid
from renderers.isosurface.tables import max_triangles, triangle_table
from renderers.isosurface.texture import TexelFormat, choose_format, texel_bytes
from renderers.mesh_normal import LAYOUT_DESCRIPTION, MESH_LAYOUT, VERTEX_BYTES, unpack_vertices
from renderers.shaders import GLSL_DIR, ShaderSource

if TYPE_CHECKING:
    import moderngl

SHADERS = ShaderSource((Path(__file__).resolve().parent / "glsl", GLSL_DIR))
STRIDES = (1, 2, 3, 4)


@dataclass(eq=False)
class GpuMesh:
    """An extracted iso-surface in a GPU buffer (``renderers.base.MeshBuffer``'s attributes).

    Owned by the ``IsoVolume`` (or ``extract``'s cache) that made it: valid until that evicts
    or releases it (``released`` says so); callers do not release it themselves.
    """

    vbo: moderngl.Buffer
    vertex_count: int
    nbytes: int
    bounds: tuple[np.ndarray, np.ndarray]
    iso: float
    stride: int
    counted_triangles: int
    """What the count pass said (the buffer's size)."""
    written_triangles: int
    """``GL_PRIMITIVES_GENERATED`` during the transform-feedback pass: must equal the count."""
    active_cells: int
    """Cells with triangles: what the extraction pass visited."""
    timings: dict[str, float]
    """Wall ms of each pass (count, compact, bounds, extract), each ended by a query read."""
    upload_ms: float = 0.0
    """Wall ms of the volume upload this extraction needed (0: the texture was on the GPU)."""
    layout: str = MESH_LAYOUT
    released: bool = False
    source: str = "transform feedback, sized by the count pass"
    """Where the vertices came from (the memory report says it): the GPU passes, or
    ``surface_mesh``'s CPU extraction or disk cache."""

    @property
    def triangle_count(self) -> int:
        return self.vertex_count // 3

    @property
    def extraction_ms(self) -> float:
        """All passes together: what an iso-value change costs."""
        return sum(self.timings.values())

    @property
    def bytes(self) -> int:
        """Alias of ``nbytes`` (the name the renderer issue's plan uses)."""
        return self.nbytes

    def read_back(self) -> tuple[np.ndarray, np.ndarray]:
        """``(vertices, normals)``, each (N, 3) float64: world mm and unit normals, decoded from
        their octahedral codes (tests, export)."""
        if self.released:
            raise RendererError("iso-surface mesh was released (its cache evicted it)")
        if self.vertex_count == 0:
            return np.zeros((0, 3)), np.zeros((0, 3))
        return unpack_vertices(self.vbo.read(size=self.vertex_count * VERTEX_BYTES))

    def memory_entry(self, name: str) -> MemoryEntry:
        return MemoryEntry(name, "buffer", self.nbytes,
                           f"{self.triangle_count} triangles, iso {self.iso:g}, stride {self.stride}: "
                           f"{LAYOUT_DESCRIPTION} vertices from {self.source}")

    def release(self) -> None:
        if not self.released:
            self.vbo.release()
            self.released = True


@dataclass
class _Programs:
    count: Any
    count_vao: Any
    compact: Any
    compact_vao: Any
    bounds: Any
    extract: Any

    def all(self) -> tuple[Any, ...]:
        return (self.count_vao, self.compact_vao, self.count, self.compact, self.bounds, self.extract)


class Extractor:
    """One context's programs (uint and float volume variants, compiled on first use), the case
    table texture and the 1x1 bounds targets: shared by every volume on that context."""

    def __init__(self, ctx: moderngl.Context) -> None:
        import moderngl

        if ctx.version_code < 330:
            raise RendererError(f"GPU iso-surfaces need OpenGL 3.3, this context has {ctx.version_code}")
        self.ctx = ctx
        table = np.ascontiguousarray(triangle_table())
        self.table = ctx.texture((table.shape[1], table.shape[0]), 1, table.tobytes(), dtype="u1")
        self.table.filter = (moderngl.NEAREST, moderngl.NEAREST)  # integer texture: must be
        self.bounds_targets = [ctx.texture((1, 1), 4, dtype="f4") for _ in range(2)]
        for tex in self.bounds_targets:
            tex.filter = (moderngl.NEAREST, moderngl.NEAREST)
        self.bounds_fbo = ctx.framebuffer(color_attachments=self.bounds_targets)
        self.query = ctx.query(primitives=True)  # GL_PRIMITIVES_GENERATED; reused (no release)
        self._programs: dict[bool, _Programs] = {}

    def programs(self, integer: bool) -> _Programs:
        """The four programs for a uint or a float volume texture."""
        if integer not in self._programs:
            n = max_triangles()
            defines: dict[str, object] = {"MAX_VERTICES": 3 * n, "BLOCK_MAX_TRIANGLES": 8 * n}
            if integer:
                defines["VOLUME_UINT"] = 1
            count = SHADERS.program(self.ctx, "mc_count.glsl", defines)
            compact = SHADERS.program(self.ctx, "mc_compact.glsl", defines, varyings=("out_cell",))
            bounds = SHADERS.program(self.ctx, "mc_bounds.glsl", defines)
            extract = SHADERS.program(self.ctx, "mc_extract.glsl", defines,
                                      varyings=("out_position", "out_normal"))
            self._programs[integer] = _Programs(count, self.ctx.vertex_array(count, []), compact,
                                                self.ctx.vertex_array(compact, []), bounds, extract)
        return self._programs[integer]

    def memory(self) -> list[MemoryEntry]:
        return [
            MemoryEntry("isosurface:case_table", "texture", self.table.width * self.table.height,
                        "R8UI marching-cubes case table (256 cases x triangles, edges)"),
            MemoryEntry("isosurface:bounds", "texture", 2 * 16,
                        "two 1x1 RGBA32F targets: MAX-blended world box of the active cells"),
        ]

    def release(self) -> None:
        for programs in self._programs.values():
            for obj in programs.all():
                obj.release()
        self._programs.clear()
        self.bounds_fbo.release()
        for tex in (*self.bounds_targets, self.table):
            tex.release()

    def run(self, texture: moderngl.Texture3D, fmt: TexelFormat, shape: tuple[int, int, int],
            affine: np.ndarray, iso: float, stride: int) -> GpuMesh:
        """Count, compact, bound, extract (see the module docstring)."""
        import moderngl

        ctx = self.ctx
        cells = cell_grid(shape, stride)
        blocks = tuple((c + 1) // 2 for c in cells)
        n_blocks = int(np.prod(blocks))
        progs = self.programs(fmt.integer)
        a = np.asarray(affine, dtype=np.float64)
        uniforms = {
            "u_volume": 0, "u_table": 1, "u_iso": float(np.float32(iso)), "u_stride": int(stride),
            "u_cells": tuple(int(c) for c in cells), "u_blocks": tuple(int(b) for b in blocks),
            "u_mirror": bool(np.linalg.det(a[:3, :3]) < 0),
        }
        matrices = {"u_affine": a.T, "u_normal_matrix": np.linalg.inv(a[:3, :3])}  # column-major
        for prog in (progs.count, progs.compact, progs.bounds, progs.extract):
            for name, value in uniforms.items():
                if name in prog:
                    prog[name].value = value
            for name, matrix in matrices.items():
                if name in prog:
                    prog[name].write(np.ascontiguousarray(matrix, dtype=np.float32).tobytes())
        texture.use(0)
        self.table.use(1)
        # every draw needs a complete framebuffer, even with the rasterizer off (a standalone
        # context has none bound): ours, the 1x1 bounds targets, for all four passes
        previous = ctx.fbo
        self.bounds_fbo.use()
        timings: dict[str, float] = {}
        start = time.perf_counter()

        def lap(name: str) -> None:
            nonlocal start
            now = time.perf_counter()
            timings[name] = 1e3 * (now - start)
            start = now

        # 1. count: one point per triangle to come (full grid)
        counted = 0
        if n_blocks:
            ctx.enable(moderngl.RASTERIZER_DISCARD)
            with self.query:
                progs.count_vao.render(mode=moderngl.POINTS, vertices=n_blocks)
            ctx.disable(moderngl.RASTERIZER_DISCARD)
            counted = int(self.query.primitives)
        lap("count")
        vbo = ctx.buffer(reserve=max(counted * 3 * VERTEX_BYTES, VERTEX_BYTES))
        bounds = (np.zeros(3), np.zeros(3))
        active = written = 0
        if counted:
            # 2. compaction: the active cells' indices (full grid), at most one per triangle
            cell_ids = ctx.buffer(reserve=4 * counted)
            with self.query:
                progs.compact_vao.transform(cell_ids, mode=moderngl.POINTS, vertices=n_blocks)
            active = int(self.query.primitives)
            lap("compact")
            # 3. bounds: the active cells' world boxes, MAX-blended on 1x1
            self.bounds_fbo.clear(-3.0e38, -3.0e38, -3.0e38, -3.0e38)
            ctx.enable(moderngl.BLEND)
            ctx.blend_equation = moderngl.MAX
            bounds_vao = ctx.vertex_array(progs.bounds, [(cell_ids, "1u", "in_cell")])
            bounds_vao.render(mode=moderngl.POINTS, vertices=active)
            ctx.blend_equation = moderngl.FUNC_ADD
            ctx.disable(moderngl.BLEND)
            hi = np.frombuffer(self.bounds_fbo.read(components=4, dtype="f4", attachment=0), np.float32)
            neg_lo = np.frombuffer(self.bounds_fbo.read(components=4, dtype="f4", attachment=1), np.float32)
            bounds = (-neg_lo[:3].astype(np.float64), hi[:3].astype(np.float64))
            bounds_vao.release()
            lap("bounds")
            # 4. extraction: the active cells' triangles into exactly count * 3 vertices
            extract_vao = ctx.vertex_array(progs.extract, [(cell_ids, "1u", "in_cell")])
            with self.query:
                extract_vao.transform(vbo, mode=moderngl.POINTS, vertices=active)
            written = int(self.query.primitives)
            extract_vao.release()
            cell_ids.release()
            lap("extract")
        # Re-bind what was bound, unless it was released meanwhile (a frame's targets dropped by
        # a resize): the Framebuffer object still has ``use``, but its ``mglo`` is then moderngl's
        # InvalidObject, which has none.
        if previous is not None and hasattr(getattr(previous, "mglo", None), "use"):  # standalone: maybe none
            previous.use()
        if written != counted:  # a driver bug or a shader/table mismatch: never draw a torn buffer
            vbo.release()
            raise RendererError(f"iso-surface count pass said {counted} triangles, "
                                f"extraction wrote {written}")
        return GpuMesh(vbo, 3 * counted, vbo.size, bounds, float(iso), int(stride), counted, written,
                       active, timings)


class IsoVolume:
    """A volume on the GPU as a 3-D texture, with its affine; meshes cached by (iso, stride).

    Renderers hold one of these per surface: ``mesh()`` runs the passes only for an (iso,
    stride) it has not got, and keeps at most ``keep`` meshes (least recently used goes first),
    so moving an iso slider does not pile up buffers. Values are classified as float32
    (``Volume.data`` already is).

    Why the texture lives only during an extraction (``keep_texture=False``, the default): the
    meshes are what is drawn; the sample's two R8UI volumes held 17.4 MB of GPU memory between
    extractions only to spare a re-extraction an upload that costs a few ms (measured on
    llvmpipe: 7-15 ms for 197 x 233 x 189, half of it numpy's uint8 conversion, against ~480 ms
    for the passes). So the array is *referenced* (not copied: the scene holds it anyway) and
    uploaded again when a new (iso, stride) needs it; a cache hit touches neither. Do not change
    the array in place while this lives (``extract`` hands the caller's current array to
    ``mesh(data=...)``, which its content digest proved equal). ``keep_texture=True`` keeps it
    between extractions (benchmarks that extract the same volume many times).
    """

    def __init__(self, ctx: moderngl.Context, data: np.ndarray, affine: np.ndarray, keep: int = 2,
                 fmt: TexelFormat | None = None, keep_texture: bool = False) -> None:
        data = np.asarray(data)
        if data.ndim != 3 or min(data.shape) < 1:
            raise RendererError(f"iso-surface volume must be a 3-D grid, got shape {data.shape}")
        a = np.array(affine, dtype=np.float64)
        if a.shape != (4, 4) or not np.all(np.isfinite(a)) or abs(np.linalg.det(a[:3, :3])) < 1e-12:
            raise RendererError("iso-surface affine must be a finite, invertible 4x4 matrix")
        limit = int(ctx.info["GL_MAX_3D_TEXTURE_SIZE"])
        if max(data.shape) > limit:
            raise RendererError(f"volume {'x'.join(map(str, data.shape))} exceeds this GPU's 3-D texture "
                                f"limit {limit}: resample it")
        self.ctx = ctx
        self.affine = a
        self.keep = max(int(keep), 1)
        self.keep_texture = bool(keep_texture)
        self.shape: tuple[int, int, int] = (int(data.shape[0]), int(data.shape[1]), int(data.shape[2]))
        self.fmt: TexelFormat = fmt or choose_format(data)
        self.extractions = 0
        """How many times the passes ran for the cache (a hit leaves it alone)."""
        self.uploads = 0
        """How many times the volume went to the GPU (once per extraction without ``keep_texture``)."""
        self.upload_ms: float | None = None
        """Wall ms of the last upload (texel conversion + ``glTexImage3D``)."""
        self._data: np.ndarray | None = data
        self._meshes: dict[tuple[float, int], GpuMesh] = {}
        self._texture: moderngl.Texture3D | None = None
        self.extractor = _extractor(ctx)

    @property
    def holds_texture(self) -> bool:
        """Whether the volume texture is on the GPU now (between extractions only with ``keep_texture``)."""
        return self._texture is not None

    def upload(self, data: np.ndarray | None = None) -> moderngl.Texture3D:
        """The volume texture, uploaded now if it is not on the GPU (``data``: the same content
        as the array given at construction, which it then replaces as the one referenced)."""
        import moderngl

        if data is not None:
            data = np.asarray(data)
            if data.shape != self.shape:
                raise RendererError(f"iso-surface volume is {'x'.join(map(str, self.shape))}, "
                                    f"got {'x'.join(map(str, data.shape))}")
            self._data = data
        if self._texture is None:
            if self._data is None:
                raise RendererError("iso-surface volume was released")
            start = time.perf_counter()
            self._texture = self.ctx.texture3d(self.shape, 1, texel_bytes(self._data, self.fmt),
                                               dtype=self.fmt.moderngl_dtype)
            self._texture.filter = (moderngl.NEAREST, moderngl.NEAREST)
            self.upload_ms = 1e3 * (time.perf_counter() - start)
            self.uploads += 1
        return self._texture

    def drop_texture(self) -> None:
        """Free the volume texture (the meshes stay); the next extraction uploads it again."""
        if self._texture is not None:
            self._texture.release()
            self._texture = None

    def extract_uncached(self, iso: float, stride: int = 1, data: np.ndarray | None = None) -> GpuMesh:
        """Run the passes now and hand over the mesh (the caller releases it): benchmarks.
        Uploads the volume if it is not on the GPU (``data``: the same content, see the class)."""
        if stride not in STRIDES:
            raise RendererError(f"iso-surface stride must be one of {STRIDES}, got {stride}")
        if not np.isfinite(iso):
            raise RendererError(f"iso-value must be finite, got {iso}")
        uploads = self.uploads
        texture = self.upload(data)
        try:
            mesh = self.extractor.run(texture, self.fmt, self.shape, self.affine, iso, stride)
        finally:
            if not self.keep_texture:
                self.drop_texture()
        if self.uploads > uploads:
            mesh.upload_ms = float(self.upload_ms or 0.0)
        return mesh

    def mesh(self, iso: float, stride: int = 1, data: np.ndarray | None = None) -> GpuMesh:
        """The iso-surface at ``iso`` sampled every ``stride`` voxels (1, 2 or 4), cached."""
        key = (float(np.float32(iso)), int(stride))
        mesh = self._meshes.pop(key, None)
        if mesh is None:
            mesh = self.extract_uncached(iso, stride, data)
            self.extractions += 1
            while len(self._meshes) >= self.keep:
                self._meshes.pop(next(iter(self._meshes))).release()
        self._meshes[key] = mesh  # most recent last
        return mesh

    @property
    def texture_bytes(self) -> int:
        """What the volume texture takes while it is on the GPU."""
        return int(np.prod(self.shape)) * self.fmt.bytes_per_voxel

    def memory(self, name: str = "isosurface") -> list[MemoryEntry]:
        """What is on the GPU now: every cached mesh, and the volume texture only while held."""
        entries = []
        if self._texture is not None:
            entries.append(MemoryEntry(f"{name}:volume", "texture", self.texture_bytes,
                                       f"{'x'.join(map(str, self.shape))} {self.fmt.name}: {self.fmt.why}"
                                       " (kept between extractions)"))
        entries += [m.memory_entry(f"{name}:mesh(iso={m.iso:g},stride={m.stride})")
                    for m in self._meshes.values()]
        return entries

    def meshes(self) -> list[GpuMesh]:
        return list(self._meshes.values())

    def drop(self, mesh: GpuMesh) -> None:
        """Release one cached mesh (``trim_cache`` uses this)."""
        for key, value in list(self._meshes.items()):
            if value is mesh:
                del self._meshes[key]
                mesh.release()

    def release(self) -> None:
        for mesh in self._meshes.values():
            mesh.release()
        self._meshes.clear()
        self.drop_texture()
        self._data = None


# -- the one-call API with a per-context cache ------------------------------------------------------

_CACHE_KEY = "renderers.isosurface"
MAX_VOLUMES = 4
"""Volumes ``extract`` keeps per context (least recently used released first)."""


@dataclass
class _ContextCache:
    extractor: Extractor
    volumes: dict[tuple[bytes, ...], IsoVolume] = field(default_factory=dict)
    cpu: dict[tuple[Any, ...], GpuMesh] = field(default_factory=dict)
    """``surface_mesh``'s CPU-extracted (or disk-cached) meshes, least recently used first."""


def _context_cache(ctx: moderngl.Context) -> _ContextCache:
    """Kept in ``ctx.extra`` (moderngl's slot for user objects), so it dies with the context;
    a module-level dict would hold every context alive through its buffers."""
    if ctx.extra is None:
        ctx.extra = {}
    if not isinstance(ctx.extra, dict):
        raise RendererError("ctx.extra holds something else: the iso-surface cache needs it to be a dict")
    cache = ctx.extra.get(_CACHE_KEY)
    if cache is None:
        cache = ctx.extra[_CACHE_KEY] = _ContextCache(Extractor(ctx))
    return cache


def _extractor(ctx: moderngl.Context) -> Extractor:
    return _context_cache(ctx).extractor


def volume_key(data: np.ndarray, affine: np.ndarray) -> tuple[bytes, ...]:
    """What identifies a volume for the cache: its content (a BLAKE2 digest, about 1 GB/s:
    40 ms for the sample's 35 MB float32 mask, against ~460 ms to extract it on llvmpipe),
    shape, dtype and affine."""
    import hashlib

    array = np.ascontiguousarray(data)
    digest = hashlib.blake2b(memoryview(array).cast("B"), digest_size=16).digest()
    meta = f"{array.shape}{array.dtype.str}".encode()
    return (digest, meta, np.asarray(affine, dtype=np.float64).tobytes())


def extract(ctx: moderngl.Context, volume: np.ndarray, affine: np.ndarray, iso: float,
            stride: int = 1) -> GpuMesh:
    """The iso-surface of ``volume`` (voxel grid) at ``iso``, every ``stride`` voxels, in world mm
    through ``affine``; cached on ``ctx``: the same volume, affine, iso and stride return the same
    ``GpuMesh`` without touching the GPU. The volume texture lives only during an extraction
    (``IsoVolume``): a new iso or stride uploads ``volume`` again (7-15 ms for the sample), and
    between extractions only the meshes are held. Renderers that keep their own ``IsoVolume``
    skip the content digest this call computes."""
    cache = _context_cache(ctx)
    key = volume_key(volume, affine)
    iso_volume = cache.volumes.pop(key, None)
    if iso_volume is None:
        iso_volume = IsoVolume(ctx, np.asarray(volume), affine, keep=4)
        while len(cache.volumes) >= MAX_VOLUMES:
            cache.volumes.pop(next(iter(cache.volumes))).release()
    cache.volumes[key] = iso_volume
    return iso_volume.mesh(iso, stride, volume)


MAX_CPU_MESHES = 8
"""CPU meshes ``surface_mesh`` keeps per context (the sample draws 2-4)."""


def surface_mesh(ctx: moderngl.Context, volume: np.ndarray, affine: np.ndarray, iso: float,
                 stride: int = 1) -> GpuMesh:
    """The iso-surface a renderer draws: ``extract`` on a GPU; on a software rasterizer (or with
    ``TOUCHFRAME_MC=cpu``) scikit-image's marching cubes (``renderers.isosurface.cpu``) through
    the disk cache (``renderers.isosurface.mesh_cache``): read when there, else extracted and
    stored. Cached on ``ctx`` like ``extract``'s meshes; ``trim_cache`` and ``release_cache``
    cover both. ``timings`` holds ``cpu_extract`` or ``disk_cache`` (ms)."""
    return keyed_surface_mesh(ctx, None, lambda: (volume, affine), iso, stride)


def keyed_surface_mesh(ctx: moderngl.Context, source_key: tuple[bytes, ...] | None,
                       voxels: Callable[[], tuple[np.ndarray, np.ndarray]], iso: float,
                       stride: int = 1) -> GpuMesh:
    """``surface_mesh`` of the (data, affine) ``voxels()`` returns, called only when needed:
    with a ``source_key`` (what produces the voxels: ``base.SourcedVolumeSurface``) a mesh in
    the memory or disk cache is found without them; None keys by the voxels' content."""
    from renderers.isosurface import cpu, mesh_cache

    if not cpu.use_cpu(str(ctx.info["GL_RENDERER"])):
        return extract(ctx, *voxels(), iso, stride)
    if stride not in STRIDES:
        raise RendererError(f"iso-surface stride must be one of {STRIDES}, got {stride}")
    if not np.isfinite(iso):
        raise RendererError(f"iso-value must be finite, got {iso}")
    cache = _context_cache(ctx)
    digest = (b"source", *source_key) if source_key is not None else volume_key(*voxels())
    key = (digest, float(np.float32(iso)), int(stride))
    mesh = cache.cpu.pop(key, None)
    if mesh is None or mesh.released:
        disk_key = mesh_cache.mesh_key(digest, iso, stride, cpu.VERSION)
        start = time.perf_counter()
        hit = mesh_cache.read(disk_key)
        if hit is not None:
            data, count, bounds = hit
            timings, source = {"disk_cache": 1e3 * (time.perf_counter() - start)}, "the disk cache"
        else:
            data, count, bounds, ms = cpu.cpu_mesh_bytes(*voxels(), iso, stride)
            mesh_cache.write(disk_key, data, count, bounds)
            timings, source = {"cpu_extract": ms}, "scikit-image's marching cubes (CPU)"
        vbo = ctx.buffer(data) if data else ctx.buffer(reserve=VERTEX_BYTES)
        mesh = GpuMesh(vbo, count, len(data), bounds, float(iso), int(stride), count // 3, count // 3, 0,
                       timings, source=source)
        while len(cache.cpu) >= MAX_CPU_MESHES:
            cache.cpu.pop(next(iter(cache.cpu))).release()
    cache.cpu[key] = mesh
    return mesh


def cached_volumes(ctx: moderngl.Context) -> list[IsoVolume]:
    """What ``extract``'s cache holds on ``ctx`` (tests, memory reports)."""
    extra = ctx.extra if isinstance(ctx.extra, dict) else {}
    cache = extra.get(_CACHE_KEY)
    return list(cache.volumes.values()) if cache else []


def cache_memory(ctx: moderngl.Context) -> list[MemoryEntry]:
    """Every GPU allocation ``extract`` holds on ``ctx`` now: meshes, shared tables (and a volume
    texture only if one is kept between extractions, which ``extract``'s volumes never are)."""
    extra = ctx.extra if isinstance(ctx.extra, dict) else {}
    cache = extra.get(_CACHE_KEY)
    if cache is None:
        return []
    entries = cache.extractor.memory()
    for n, vol in enumerate(cache.volumes.values()):
        entries += vol.memory(f"isosurface[{n}]")
    entries += [m.memory_entry(f"isosurface:cpu[{n}]:mesh(iso={m.iso:g},stride={m.stride})")
                for n, m in enumerate(cache.cpu.values())]
    return entries


def trim_cache(ctx: moderngl.Context, keep: list[Any]) -> None:
    """Release every cached mesh not in ``keep`` and every volume left without one: a renderer
    calls this after ``prepare`` with the meshes it now draws."""
    keep_ids = {id(m) for m in keep}
    extra = ctx.extra if isinstance(ctx.extra, dict) else {}
    cache = extra.get(_CACHE_KEY)
    if cache is None:
        return
    for key, vol in list(cache.volumes.items()):
        for mesh in vol.meshes():
            if id(mesh) not in keep_ids:
                vol.drop(mesh)
        if not vol.meshes():
            vol.release()
            del cache.volumes[key]
    for cpu_key, mesh in list(cache.cpu.items()):
        if id(mesh) not in keep_ids:
            mesh.release()
            del cache.cpu[cpu_key]


def release_cache(ctx: moderngl.Context) -> None:
    """Free everything ``extract`` cached on ``ctx`` (meshes, textures, programs)."""
    extra = ctx.extra if isinstance(ctx.extra, dict) else {}
    cache = extra.pop(_CACHE_KEY, None)
    if cache is None:
        return
    for vol in cache.volumes.values():
        vol.release()
    for mesh in cache.cpu.values():
        mesh.release()
    cache.extractor.release()
