"""``touchframe bench vtk``: our illustrative frame next to VTK's SSAO frame, same mesh, same run.

    touchframe bench vtk [--size WxH] [--runs R] [--mesh-triangles N] [--out FILE.png] [--json]

Why: the goal is the whole illustrative frame of the sample (AO + hatching, 1x supersampling,
880x720) no slower than VTK's SSAO frame on a mesh of the same triangle count, and a number
quoted from another day says little on a shared machine; so this measures both in one process,
frame by frame in turn, on the same device (Mesa llvmpipe on EGL for both: VTK's wheels carry
``vtkEGLRenderWindow``, chosen here directly, so no X server and no OSMesa is needed).

What is compared, on three EGL contexts alive together:

- ours: the scene ``touchframe bench render`` draws (the embedded sample: brain and ventricles
  iso-surfaces, its 750 streamlines; or, with ``--mesh-triangles``, the same gyroid
  ``touchframe.commands.bench.phantoms.gyroid_surface`` makes, plus those streamlines), the illustrative
  renderer at
  1x, wall ms of ``renderer.render`` between ``ctx.finish()`` fences (as ``bench render``'s
  ``ms_median``). The triangles VTK gets are read back from the very GPU buffers our renderer
  draws (the extractor's cache, ``touchframe.commands.bench.render.scene_meshes``): the same count, exactly.
- VTK: those triangles as one ``vtkPolyData`` (welded: vertices equal to 1e-4 mm are shared, as
  VTK's own iso-surface filters give them, with our normals), ``vtkPolyDataMapper``, the
  default headlight (one light), white background, the camera of ``touchframe.camera.Projection``
  (eye on the view axis at its distance, its vertical field of view, near/far as
  ``renderers.view.View``), no multisampling (we render 1x; a VTK window asks for 8 samples by
  default). (a) plain; (b) ``vtkSSAOPass`` over ``vtkRenderStepsPass``, kernel 16, no blur
  (ours has none either), radius the illustrative renderer's SSAO disc (``SsaoStyle.radius`` x
  bounding radius, 7.2 mm on the sample), bias 2 % of it (VTK's default ratio, 0.01 at radius
  0.5). Each timed frame nudges the camera azimuth by +-0.001 deg (so no cached image can stand
  in for a frame), then ``Render()`` and ``WaitForCompletion()`` (glFinish; a 1-pixel
  ``GetPixelData`` would do as well).

The three are timed in turn, round after round, after two warm-up frames each: on a shared
machine the load changes within seconds, and interleaving makes a change hit all three alike. Medians are the
result; minima are printed too (the least-disturbed frame of each).

Our mesh is drawn unindexed (three vertices per triangle); VTK gets the indexed one, which runs
its vertex shader several times less: if anything, the comparison favours VTK.
"""

from __future__ import annotations

import argparse
import json
import math
import statistics
import sys
import time
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np

from touchframe.commands.bench import add_runs_and_json
from touchframe.commands.bench.phantoms import GYROID_MIN_TRIANGLES
from touchframe.commands.sizes import DEFAULT_SIZE_TEXT, add_size_argument, parse_size
from touchframe.console import EXIT_USAGE, UserError

VTK_MISSING = "touchframe bench vtk needs VTK: pip install -e '.[vtk]'"
SSAO_KERNEL = 16
SSAO_BIAS = 0.02
"""Bias as a fraction of the SSAO radius (VTK's defaults: radius 0.5, bias 0.01)."""
WELD_MM = 1e-4
"""Vertices closer than this (rounded to this grid) become one VTK point."""
WARMUP = 2


class VtkMissing(Exception):
    """VTK (the optional extra ``vtk``) is not importable."""


@dataclass(frozen=True)
class Vtk:
    """The VTK classes this module uses (imported once, by ``import_vtk``)."""

    version: str
    Points: Any
    PolyData: Any
    CellArray: Any
    UnsignedCharArray: Any
    Actor: Any
    PolyDataMapper: Any
    Renderer: Any
    RenderWindow: Any
    RenderStepsPass: Any
    SSAOPass: Any
    numpy_to_vtk: Any
    numpy_to_vtkIdTypeArray: Any
    vtk_to_numpy: Any


def import_vtk() -> Vtk:
    """VTK's modules, or ``VtkMissing``. The EGL window is preferred: the default window class
    tries X first and logs "bad X server connection" before falling back to EGL."""
    try:
        from vtkmodules.util.numpy_support import numpy_to_vtk, numpy_to_vtkIdTypeArray, vtk_to_numpy
        from vtkmodules.vtkCommonCore import vtkLogger, vtkPoints, vtkUnsignedCharArray, vtkVersion
        from vtkmodules.vtkCommonDataModel import vtkCellArray, vtkPolyData
        from vtkmodules.vtkRenderingCore import vtkActor, vtkPolyDataMapper, vtkRenderer, vtkRenderWindow
        from vtkmodules.vtkRenderingOpenGL2 import vtkRenderStepsPass, vtkSSAOPass
    except ImportError as exc:
        raise VtkMissing(VTK_MISSING) from exc
    try:
        from vtkmodules.vtkRenderingOpenGL2 import vtkEGLRenderWindow as window
    except ImportError:  # a build without EGL: the default class, offscreen
        window = vtkRenderWindow
    vtkLogger.SetStderrVerbosity(vtkLogger.VERBOSITY_ERROR)
    return Vtk(vtkVersion.GetVTKVersion(), vtkPoints, vtkPolyData, vtkCellArray, vtkUnsignedCharArray,
               vtkActor, vtkPolyDataMapper, vtkRenderer, window, vtkRenderStepsPass, vtkSSAOPass,
               numpy_to_vtk, numpy_to_vtkIdTypeArray, vtk_to_numpy)


def weld(vertices: np.ndarray, normals: np.ndarray, grid_mm: float = WELD_MM
         ) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Unindexed triangles ((3T, 3) vertices) -> (points, point normals, (T, 3) indices): the
    triangle count is kept (a triangle whose corners merge stays, degenerate)."""
    keys = np.round(np.asarray(vertices, dtype=np.float64) / grid_mm).astype(np.int64)
    _, first, inverse = np.unique(keys, axis=0, return_index=True, return_inverse=True)
    return vertices[first], normals[first], inverse.reshape(-1, 3)


def polydata(vtk: Vtk, points: np.ndarray, normals: np.ndarray, triangles: np.ndarray) -> Any:
    """A ``vtkPolyData`` of triangles (float32 points and normals, as VTK's filters make)."""
    data = vtk.PolyData()
    pts = vtk.Points()
    pts.SetData(vtk.numpy_to_vtk(np.ascontiguousarray(points, dtype=np.float32), deep=True))
    data.SetPoints(pts)
    cells = vtk.CellArray()
    offsets = np.arange(0, 3 * len(triangles) + 1, 3, dtype=np.int64)
    cells.SetData(vtk.numpy_to_vtkIdTypeArray(offsets, deep=True),
                  vtk.numpy_to_vtkIdTypeArray(np.ascontiguousarray(triangles.ravel(), dtype=np.int64),
                                              deep=True))
    data.SetPolys(cells)
    nrm = vtk.numpy_to_vtk(np.ascontiguousarray(normals, dtype=np.float32), deep=True)
    nrm.SetName("Normals")
    data.GetPointData().SetNormals(nrm)
    return data


def _gl_renderer(window: Any) -> str:
    for line in window.ReportCapabilities().splitlines():
        if line.startswith("OpenGL renderer string:"):
            return line.partition(":")[2].strip()
    return ""


class VtkView:
    """One VTK render window (its own EGL context) drawing ``data``: plain, or with
    ``vtkSSAOPass`` when ``ssao_radius_mm`` is given."""

    def __init__(self, vtk: Vtk, data: Any, projection: Any, size: tuple[int, int],
                 ssao_radius_mm: float | None) -> None:
        self.vtk, self.size = vtk, size
        self.window = vtk.RenderWindow()
        self.window.SetOffScreenRendering(1)
        self.window.SetMultiSamples(0)
        self.window.SetSize(*size)
        self.renderer = vtk.Renderer()
        self.renderer.SetBackground(1.0, 1.0, 1.0)
        self.window.AddRenderer(self.renderer)
        self.mapper = vtk.PolyDataMapper()
        self.mapper.SetInputData(data)
        self.actor = vtk.Actor()
        self.actor.SetMapper(self.mapper)
        self.renderer.AddActor(self.actor)
        self.passes: list[Any] = []
        if ssao_radius_mm is not None:
            steps = vtk.RenderStepsPass()
            ssao = vtk.SSAOPass()
            ssao.SetDelegatePass(steps)
            ssao.SetKernelSize(SSAO_KERNEL)
            ssao.SetRadius(ssao_radius_mm)
            ssao.SetBias(SSAO_BIAS * ssao_radius_mm)
            ssao.BlurOff()
            self.renderer.SetPass(ssao)
            self.passes = [steps, ssao]
        self.camera = self.renderer.GetActiveCamera()
        _frame_camera(self.camera, projection)
        self.window.Render()
        self.device = _gl_renderer(self.window)
        if not self.device:
            self.release()
            raise UserError("VTK could not create an offscreen OpenGL context (no EGL?)")
        self.frames = 0

    def frame_ms(self) -> float:
        """One frame, the camera nudged first (so nothing can be reused), glFinish'ed."""
        self.camera.Azimuth(1e-3 if self.frames % 2 else -1e-3)
        self.frames += 1
        start = time.perf_counter()
        self.window.Render()
        self.window.WaitForCompletion()
        return 1e3 * (time.perf_counter() - start)

    def image(self) -> np.ndarray:
        """The last frame, (H, W, 3) uint8, top row first."""
        width, height = self.size
        pixels = self.vtk.UnsignedCharArray()
        self.window.GetPixelData(0, 0, width - 1, height - 1, 0, pixels, 0)
        return self.vtk.vtk_to_numpy(pixels).reshape(height, width, 3)[::-1].copy()

    def release(self) -> None:
        self.window.Finalize()


def _frame_camera(camera: Any, projection: Any) -> None:
    """VTK's camera = ``Projection``'s: eye at ``distance`` on the rotated view axis, vertical
    view angle ``fov_deg`` (VTK's default meaning too), near/far at D -/+ 2 radii like ``View``."""
    from renderers.view import DEPTH_MARGIN, rotation_matrix

    cam = projection.camera
    to_world = rotation_matrix(cam.rotation).T  # world -> view rotation, inverted
    center = np.asarray(projection.center, dtype=np.float64)
    pan = np.array([cam.pan[0], cam.pan[1], 0.0])
    d = projection.distance
    focal = center - to_world @ pan
    eye = focal + to_world @ np.array([0.0, 0.0, d])
    camera.SetFocalPoint(*focal)
    camera.SetPosition(*eye)
    camera.SetViewUp(*(to_world @ np.array([0.0, 1.0, 0.0])))
    camera.SetViewAngle(2.0 * math.degrees(math.atan(projection.tan_half / cam.zoom)))
    camera.SetClippingRange(d - DEPTH_MARGIN * projection.radius, d + DEPTH_MARGIN * projection.radius)


class OurView:
    """Our illustrative renderer on ``bench render``'s scene at 1x, on its own EGL context.

    Every GL call here runs inside ``with ctx:`` (moderngl makes its context current), since the
    VTK windows make theirs current in each ``Render()``; a delete on the wrong context would
    delete VTK's objects of the same number.
    """

    def __init__(self, size: tuple[int, int], mesh_triangles: int) -> None:
        from dataclasses import replace

        from renderers import registry
        from renderers.gl import GLContext
        from renderers.view import View
        from touchframe.camera import Camera, Projection
        from touchframe.commands.bench.phantoms import gyroid_surface
        from touchframe.commands.scene_inputs import render_scene
        from touchframe.data.from_toml import load_scene
        from touchframe.settings import Settings

        width, height = size
        spec = load_scene("sample")
        self.bounds = spec.bounds(include_tractograms=False)
        scene = render_scene(spec, self.bounds)
        if mesh_triangles:
            scene = replace(scene, surfaces=(gyroid_surface(mesh_triangles, self.bounds.center),))
        self.scene = scene
        self.projection = Projection(Camera(), self.bounds.center, self.bounds.radius, width / height,
                                     Settings().fov_deg)
        self.renderer = registry.create("illustrative")
        self.gl = GLContext.create()
        self.ctx = self.gl.ctx
        try:
            if max(width, height) > self.gl.max_size:
                raise UserError(f"--size {width}x{height} exceeds this context's largest target "
                             f"({self.gl.max_size} px)")
            self.renderer.prepare(self.gl, scene)
            self.gl.targets.resize((width, height), (width, height))
            self.renderer.resize(width, height)
            self.view = View.from_projection(self.projection, width, height)
            self.fbo = self.gl.targets.framebuffer(self.renderer.output_targets)
            self.device = f"{self.ctx.info['GL_RENDERER']} (GL {self.ctx.version_code})"
        except BaseException:
            self.release()
            raise

    def meshes(self) -> tuple[dict[str, int], np.ndarray, np.ndarray]:
        """(surface -> triangles, vertices, normals) of the buffers the renderer draws (the
        extractor's cache returns the very ones, ``touchframe.commands.bench.render.scene_meshes``)."""
        from touchframe.commands.bench.render import scene_meshes

        with self.ctx:
            meshes = scene_meshes(self.gl, self.scene)
            parts = [m.read_back() if hasattr(m, "read_back") else _read_back(m) for _, m in meshes]
        return ({n: m.vertex_count // 3 for n, m in meshes},
                np.concatenate([p[0] for p in parts]), np.concatenate([p[1] for p in parts]))

    @property
    def ssao_radius_mm(self) -> float:
        return float(self.renderer.ssao.radius) * self.bounds.radius

    def frame_ms(self) -> float:
        """One frame between ``ctx.finish()`` fences (as ``touchframe.commands.bench.clocks.fenced_ms``)."""
        with self.ctx:
            self.ctx.finish()
            start = time.perf_counter()
            self.renderer.render(self.view, self.fbo)
            self.ctx.finish()
            return 1e3 * (time.perf_counter() - start)

    def release(self) -> None:
        self.ctx.__enter__()  # current for the deletes; the context goes with them
        self.renderer.release()
        self.gl.release()


def _read_back(mesh: Any) -> tuple[np.ndarray, np.ndarray]:
    """An uploaded mesh buffer's (vertices, normals) (``renderers.mesh_normal`` layout)."""
    from renderers.mesh_normal import VERTEX_BYTES, unpack_vertices

    return unpack_vertices(mesh.vbo.read(size=mesh.vertex_count * VERTEX_BYTES))


def bench_vtk(size: tuple[int, int], runs: int = 10, mesh_triangles: int = 0,
              out: str | None = None, vtk: Vtk | None = None, interleave: bool = True) -> dict[str, Any]:
    """Everything ``touchframe bench vtk`` prints, as one dict (see the module docstring);
    ``out``: the VTK SSAO frame is written there as PNG (atomically). ``interleave``: time the
    three frames in turn, round after round (so a load change on a shared machine hits all
    three alike); False: all of ours, then VTK plain, then VTK SSAO."""
    vtk = vtk or import_vtk()
    clock = time.strftime("%H:%M:%S UTC", time.gmtime())
    ours = OurView(size, mesh_triangles)
    views: list[Any] = [ours]
    try:
        surfaces, vertices, normals = ours.meshes()
        start = time.perf_counter()
        points, point_normals, triangles = weld(vertices, normals)
        weld_ms = 1e3 * (time.perf_counter() - start)
        data = polydata(vtk, points, point_normals, triangles)
        plain = VtkView(vtk, data, ours.projection, size, None)
        views.append(plain)
        ssao = VtkView(vtk, data, ours.projection, size, ours.ssao_radius_mm)
        views.append(ssao)
        timed = (ours, plain, ssao)
        for v in timed:
            for _ in range(WARMUP):
                v.frame_ms()
        times: list[list[float]] = [[], [], []]
        if interleave:
            for _ in range(runs):
                for i, v in enumerate(timed):
                    times[i].append(v.frame_ms())
        else:
            for i, v in enumerate(timed):
                times[i] = [v.frame_ms() for _ in range(runs)]
        ms, plain_ms, ssao_ms = (statistics.median(t) for t in times)
        image = ssao.image()
        devices = ours.device, ssao.device
        radius = ours.ssao_radius_mm
        streamlines = sum(f.tractogram.n_streamlines for f in ours.scene.fibers)
    finally:
        for v in reversed(views):
            v.release()
    if out:
        from renderers.png import write_png

        write_png(out, image)
    return {
        "size": list(size), "runs": runs, "started": clock, "mesh": "gyroid" if mesh_triangles else "sample",
        "triangles": int(data.GetNumberOfPolys()), "our_triangles": len(vertices) // 3,
        "vtk_points": int(data.GetNumberOfPoints()), "surfaces": surfaces,
        "streamlines": streamlines, "weld_ms": weld_ms, "interleaved": interleave,
        "ms_median": ms, "vtk_plain_ms_median": plain_ms, "vtk_ssao_ms_median": ssao_ms,
        "ratio_vs_vtk_ssao": ms / ssao_ms, "ratio_vs_vtk_plain": ms / plain_ms,
        "ms_min": min(times[0]), "vtk_plain_ms_min": min(times[1]), "vtk_ssao_ms_min": min(times[2]),
        "ms_all": times[0], "vtk_plain_ms_all": times[1], "vtk_ssao_ms_all": times[2],
        "device": devices[0], "vtk_device": devices[1], "vtk_version": vtk.version,
        "ssao": {"kernel": SSAO_KERNEL, "radius_mm": radius, "bias_mm": SSAO_BIAS * radius, "blur": False},
        "vtk_image_std": float(image.std()),
        "vtk_coverage": float((image.min(axis=2) < 250).mean()),
        "out": out,
        "timing": "wall ms, median; ours between ctx.finish() fences, VTK Render() + WaitForCompletion()",
    }


def format_report(r: dict[str, Any]) -> str:
    from touchframe.commands.bench.render import triangle_counts

    w, h = r["size"]
    verdict = "no slower" if r["ratio_vs_vtk_ssao"] <= 1.0 else "SLOWER"
    lines = [
        f"bench vtk: {w}x{h} px, 1x, {r['runs']} runs "
        f"({'interleaved' if r['interleaved'] else 'one after the other'}), started {r['started']}",
        f"mesh: {r['mesh']}, {triangle_counts(r)}; VTK gets {r['vtk_points']} welded points; "
        f"ours also draws {r['streamlines']} streamlines",
        f"ours    {r['device']}",
        f"VTK {r['vtk_version']} {r['vtk_device']} (vtkEGLRenderWindow, offscreen, no MSAA)",
        f"  illustrative (AO + hatching)  {r['ms_median']:8.2f} ms median  {r['ms_min']:8.2f} min",
        f"  VTK plain                     {r['vtk_plain_ms_median']:8.2f} ms median  "
        f"{r['vtk_plain_ms_min']:8.2f} min",
        f"  VTK vtkSSAOPass (kernel {r['ssao']['kernel']})   {r['vtk_ssao_ms_median']:8.2f} ms median  "
        f"{r['vtk_ssao_ms_min']:8.2f} min   "
        f"(radius {r['ssao']['radius_mm']:.1f} mm, bias {r['ssao']['bias_mm']:.2f} mm, no blur)",
        f"ours / VTK SSAO x{r['ratio_vs_vtk_ssao']:.2f} ({verdict}); "
        f"ours / VTK plain x{r['ratio_vs_vtk_plain']:.2f}",
    ]
    if r.get("out"):
        lines.append(f"wrote the VTK SSAO frame to {r['out']}")
    return "\n".join(lines)


def add_arguments(parser: argparse.ArgumentParser) -> None:
    add_size_argument(parser, "image size")
    parser.add_argument("--mesh-triangles", type=int, default=0,
                        help="replace the sample's surfaces by a gyroid of about N triangles (e.g. 1000000)")
    parser.add_argument("--out", default=None, help="write one VTK SSAO frame to this PNG")
    add_runs_and_json(parser, 10, per="frames per measurement")


def run(args: argparse.Namespace) -> int:
    try:
        vtk = import_vtk()
    except VtkMissing as exc:
        print(exc, file=sys.stderr)
        return EXIT_USAGE
    size = parse_size(getattr(args, "size", DEFAULT_SIZE_TEXT))
    runs = getattr(args, "runs", 10)
    mesh_triangles = getattr(args, "mesh_triangles", 0) or 0
    if runs < 1:
        raise UserError(f"--runs must be at least 1, got {runs}")
    if mesh_triangles and mesh_triangles < GYROID_MIN_TRIANGLES:  # said before any loading
        raise UserError(f"--mesh-triangles must be 0 (the sample) or at least {GYROID_MIN_TRIANGLES}, "
                     f"got {mesh_triangles}")
    out = getattr(args, "out", None)
    if out and not out.lower().endswith(".png"):
        raise UserError(f"--out must name a .png file, got {out!r}")
    if out and not Path(out).resolve().parent.is_dir():
        raise UserError(f"--out: folder {str(Path(out).parent)!r} does not exist")
    result = bench_vtk(size, runs, mesh_triangles, out, vtk)
    print(json.dumps(result) if getattr(args, "json", False) else format_report(result))
    return 0
