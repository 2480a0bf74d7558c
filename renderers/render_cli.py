"""``touchframe render``: a scene, offscreen through EGL, into a PNG (atomic, with DPI).

    touchframe render [SCENE | FILE…] [--labels FILE] --out FILE.png [--size WxH] [--ssaa N]
                      [--dpi N] [--bw] [--renderer NAME] [--view NAME]
                      [--camera FILE.json | --replay LOG.jsonl] [--memory] [--tile PX] [--anaglyph]

The scene: ``sample``, a ``SCENE.toml``, or data files and folders
(``touchframe.data.scene_files``: ``touchframe render lh.pial rh.pial bundle.trk --out fig.png``).
The renderer: the illustrative one (the product) unless ``--renderer`` names another.

The camera: ``--camera`` takes the JSON ``touchframe replay --final`` prints (the whole object
or just its ``camera``); ``--replay`` replays a touch log first (with the scene's bounds, so the
gestures framed the same box the image shows) and renders its final camera. Otherwise
``--view NAME`` (``touchframe.framing.VIEWS``) frames what is shown so it fills 90 % of the
frame's shorter side; data files without ``--view`` are framed from the ``oblique`` view. A
TOML scene or the sample without ``--view`` keeps the start view (from above, zoom 1: the
golden images' view, and the explorer's start). The bounds (planes, camera centre) are the
anatomy's (the scene's volumes and surfaces, headers and vertices only).
"""

from __future__ import annotations

import argparse
import json
import math
import re
import sys
import time
from pathlib import Path
from typing import Any

from touchframe.console import UserError

DEFAULT_SIZE = (880, 720)
"""The thesis's window."""
DEFAULT_SSAA = 2
DEFAULT_DPI = 300.0
DEFAULT_RENDERER = "illustrative"
"""What ``render`` draws with unless ``--renderer`` says otherwise: the pen-and-ink product."""


def add_arguments(parser: argparse.ArgumentParser) -> None:
    """The ``render`` flags (the same lines as in ``touchframe.cli.build_parser``)."""
    from touchframe.data.scene_args import add_scene_arguments  # stdlib only

    add_scene_arguments(parser, view=True)
    parser.add_argument("--out", required=True, help="PNG file to write (atomically)")
    parser.add_argument("--size", default="880x720", help="image size in px, WxH (default 880x720)")
    parser.add_argument("--ssaa", type=int, default=2, help="supersampling factor 1-4 (default 2)")
    parser.add_argument("--dpi", type=float, default=300.0, help="DPI written to the PNG (default 300)")
    parser.add_argument("--bw", action="store_true", help="write a 1-bit black-and-white PNG")
    parser.add_argument("--renderer", default=None,
                        help="renderer name (entry point group touchframe.renderers; default illustrative)")
    cam = parser.add_mutually_exclusive_group()
    cam.add_argument("--camera", default=None,
                     help="camera JSON: the output of 'touchframe replay --final' or its 'camera'")
    cam.add_argument("--replay", default=None, help="touch log (.jsonl) to replay first; "
                                                    "its final camera is rendered")
    parser.add_argument("--memory", action="store_true",
                        help="print every GPU buffer and texture with its bytes")
    parser.add_argument("--tile", type=int, default=None,
                        help="largest render-target side in px (default: the GL limit); "
                             "smaller values force tiled rendering")
    parser.add_argument("--anaglyph", action="store_true",  # renderers/anaglyph.py
                        help="red/cyan stereo (also the scene's [style] anaglyph = true)")


def _error(message: str) -> Exception:
    return UserError(message)


def parse_size(text: str) -> tuple[int, int]:
    m = re.fullmatch(r"\s*(\d+)\s*[xX]\s*(\d+)\s*", text)
    if not m or int(m.group(1)) < 1 or int(m.group(2)) < 1:
        raise _error(f"--size must be WxH in pixels, e.g. 880x720, got {text!r}")
    return int(m.group(1)), int(m.group(2))


def _number(value: Any) -> bool:
    return isinstance(value, int | float) and not isinstance(value, bool) and math.isfinite(value)


def camera_from_json(obj: Any, source: str):
    """A ``Camera`` from ``replay --final`` output or its ``camera`` object."""
    from touchframe import quaternion as qt
    from touchframe.camera import Camera

    if isinstance(obj, dict) and isinstance(obj.get("camera"), dict):
        obj = obj["camera"]
    if not isinstance(obj, dict):
        raise _error(f"{source}: camera must be a JSON object with rotation, pan, zoom")
    rotation, pan, zoom = obj.get("rotation"), obj.get("pan", [0.0, 0.0]), obj.get("zoom", 1.0)
    if not (isinstance(rotation, list) and len(rotation) == 4 and all(map(_number, rotation))
            and any(rotation)):
        raise _error(f"{source}: camera.rotation must be 4 finite numbers (w, x, y, z), got {rotation!r}")
    if not (isinstance(pan, list) and len(pan) == 2 and all(map(_number, pan))):
        raise _error(f"{source}: camera.pan must be 2 finite numbers (mm), got {pan!r}")
    if not (_number(zoom) and zoom > 0):
        raise _error(f"{source}: camera.zoom must be a positive number, got {zoom!r}")
    return Camera(qt.normalize(tuple(float(c) for c in rotation)), (float(pan[0]), float(pan[1])),
                  float(zoom))


def _camera(args: argparse.Namespace, bounds, framed):
    """(camera, final scene JSON or None): the JSON carries planes and boxes when given;
    ``framed()`` makes the start camera (``touchframe.framing.start_camera``) otherwise."""
    if args.camera:
        try:
            text = Path(args.camera).read_text(encoding="utf-8")
        except OSError as exc:
            raise _error(f"{args.camera}: cannot read: {exc.strerror or exc}") from None
        lines = [line for line in text.splitlines() if line.strip()]
        try:  # replay --trace --final prints the final object last
            obj = json.loads(text) if len(lines) <= 1 else json.loads(lines[-1])
        except json.JSONDecodeError as exc:
            raise _error(f"{args.camera}: not JSON: {exc}") from None
        return camera_from_json(obj, args.camera), obj if isinstance(obj, dict) else None
    if args.replay:
        from devices.logreplay import LogReplay
        from touchframe.replay import replay

        source = LogReplay.from_path(args.replay)
        for warning in source.log.warnings:
            print(f"touchframe: warning: {warning}", file=sys.stderr)
        source.start()
        _, final, _ = replay(source.poll(), source.surface, bounds=bounds, max_contacts=source.max_contacts)
        return camera_from_json(final, args.replay), final
    return framed(), None


def frame_state(final: dict | None, bounds, source: str = "camera"):
    """The ``FrameState`` (planes, boxes, selection mode) of ``replay --final`` JSON; without
    one (or where it lacks them), the start scene's: planes at the bounds' centre, two boxes."""
    from renderers.base import FrameState
    from touchframe.scene import AXES, Box, Scene

    scene = Scene(bounds=bounds)
    planes, boxes, selection = scene.planes, scene.boxes, False
    if final:
        p = final.get("planes")
        if isinstance(p, dict) and all(_number(p.get(a)) for a in AXES):
            planes = tuple(bounds.clamp(i, float(p[a])) for i, a in enumerate(AXES))
        b = final.get("boxes")
        if isinstance(b, list) and b:
            try:
                boxes = tuple(Box(tuple(map(float, x["center"])), tuple(map(float, x["size"]))) for x in b)
            except (KeyError, TypeError, ValueError):
                raise _error(f"{source}: boxes must be a list of {{center: [x,y,z], size: [...]}}") from None
        selection = bool(final.get("selection_mode", False))
    return FrameState(planes, boxes, selection)


def run_render(args: argparse.Namespace) -> int:
    from renderers import registry
    from renderers.base import RendererError
    from renderers.frame import MAX_SSAA, OffscreenFrame
    from renderers.gl import GLContext, format_memory, memory_report
    from renderers.png import to_bw, write_png
    from renderers.scene_inputs import iso_notes, render_scene
    from touchframe.camera import Projection
    from touchframe.data.scene_file import load_scene
    from touchframe.framing import start_camera
    from touchframe.settings import Settings

    width, height = parse_size(args.size)
    if not 1 <= args.ssaa <= MAX_SSAA:
        raise _error(f"--ssaa must be 1..{MAX_SSAA}, got {args.ssaa}")
    if not (math.isfinite(args.dpi) and args.dpi > 0):
        raise _error(f"--dpi must be positive, got {args.dpi}")
    tile = getattr(args, "tile", None)
    if tile is not None and tile < 16:
        raise _error(f"--tile must be at least 16 px, got {tile}")
    out = Path(args.out)
    if not out.parent.is_dir():
        raise _error(f"{out}: folder {out.parent} does not exist")

    started = time.perf_counter()
    spec = load_scene(args.scene)
    bounds = spec.bounds(include_tractograms=False)
    scene = render_scene(spec, bounds)
    settings = Settings()
    def framed():
        return start_camera(spec, bounds, width / height, settings)

    camera, final = _camera(args, bounds, framed)
    state = frame_state(final, bounds, args.camera or args.replay or "camera")
    projection = Projection(camera, bounds.center, bounds.radius, width / height, settings.fov_deg)
    for note in iso_notes(spec):
        print(f"touchframe: {note}", file=sys.stderr)
    try:
        renderer = registry.create(args.renderer or DEFAULT_RENDERER)
        gl = GLContext.create()
        try:
            renderer.prepare(gl, scene)
            frame = OffscreenFrame(gl)
            anaglyph = bool(getattr(args, "anaglyph", False) or scene.style.anaglyph)
            image = frame.render(renderer, projection, (width, height), args.ssaa, max_tile=tile,
                                 state=state, anaglyph=anaglyph)
            entries = memory_report(gl, renderer) + frame.memory()
            for warning in [*scene.warnings, *getattr(renderer, "warnings", [])]:
                print(f"touchframe: warning: {warning}", file=sys.stderr)
            frame.release()
            renderer.release()
        finally:
            gl.release()
    except RendererError as exc:
        raise _error(str(exc)) from None
    write_png(out, to_bw(image) if args.bw else image, dpi=args.dpi)
    plan = frame.last_plan
    tiles = len(plan.origins()) if plan else 1
    print(f"wrote {out}: {width}x{height} px{' 1-bit' if args.bw else ''}, {args.dpi:g} dpi, "
          f"ssaa {args.ssaa}, renderer {renderer.name}, {tiles} tile{'s' * (tiles != 1)}, "
          f"{'anaglyph, ' * anaglyph}"
          f"{time.perf_counter() - started:.2f} s")
    if args.memory:
        print(format_memory(entries))
    return 0
