"""The ``touchframe`` command.

User errors (a bad log, bad arguments) end with one line on stderr and exit code 2, never a
traceback; the traceback of a real bug is kept (that is a report we want).

A composition root (docs/architecture.md's dependency rule, tests/test_layering.py): ``COMMANDS`` names each
command's handler in any of the three packages, imported only when that command runs. Handlers
raise ``touchframe.console.UserError`` and print with ``touchframe.console.print_json``; nothing
of the project imports this module but ``touchframe.__main__`` (and the console script), so no
import chain of a device, a renderer or the core ends here.
"""

from __future__ import annotations

import argparse
import importlib
import sys
from collections.abc import Sequence

from devices.base import DeviceError
from touchframe.console import EXIT_USAGE, UserError
from touchframe.data.errors import DataError
from touchframe.data.scene_args import merge_scene_items
from touchframe.touchlog import TouchLogError


def _bounds(text: str):
    from touchframe.scene import Bounds

    try:
        return Bounds.parse(text)
    except ValueError as exc:
        raise argparse.ArgumentTypeError(str(exc)) from None


def build_parser() -> argparse.ArgumentParser:
    parser = argparse.ArgumentParser(prog="touchframe", description=__doc__.splitlines()[0])
    sub = parser.add_subparsers(dest="command", required=True)

    rp = sub.add_parser("replay", help="replay a touch log through pipeline, gestures and scene")
    rp.add_argument("log", help="touch log (.jsonl, format v1)")
    rp.add_argument("--trace", action="store_true",
                    help="print one JSON object per state transition and per command")
    rp.add_argument("--final", action="store_true",
                    help="print the final state and scene as one JSON object (last line)")
    rp.add_argument("--bounds", type=_bounds, default=None,
                    help="scene bounds in mm: xmin,xmax,ymin,ymax,zmin,zmax "
                         "(default: an adult brain in MNI space)")
    rp.add_argument("--selection", choices=("boxes", "spheres"), default=None,
                    help="selection regions: boxes or spheres (default: the log header's, else boxes)")

    bp = sub.add_parser("bench", help="measure performance")
    bsub = bp.add_subparsers(dest="bench", required=True)
    bi = bsub.add_parser("input", help="events/s through pipeline + gesture machine, "
                                       "and the retain-touch trade")
    bi.add_argument("--events", type=int, default=1_000_000, help="log length (default 10^6)")
    bi.add_argument("--runs", type=int, default=5, help="runs per measurement (median)")
    bi.add_argument("--json", action="store_true", help="print one JSON object")
    bd = bsub.add_parser("devices", help="decoded HID reports/s and serial packets/s")
    bd.add_argument("--reports", type=int, default=200_000, help="reports per measurement")
    bd.add_argument("--runs", type=int, default=5, help="runs per measurement (median)")
    bd.add_argument("--json", action="store_true", help="print one JSON object")

    bs = bsub.add_parser("select", help="two-box fiber selection: index build, query vs brute force")
    bs.add_argument("--streamlines", type=int, default=1_000_000, help="tractogram size")
    bs.add_argument("--runs", type=int, default=5, help="runs per measurement (median)")
    bs.add_argument("--json", action="store_true", help="print one JSON object")
    bsc = bsub.add_parser("scale", help="a whole-brain .tck from file to frame: load, memory, index, "
                                        "frames, query, next to nibabel and the sample alone")
    bsc.add_argument("--streamlines", default="100000",
                     help="tractogram sizes N[,N...] (default 100000; the issue's 1000000 takes minutes)")
    bsc.add_argument("--size", default="880x720", help="frame size in px, WxH (default 880x720)")
    bsc.add_argument("--runs", type=int, default=5, help="frames per measurement (median)")
    bsc.add_argument("--json", action="store_true", help="print one JSON object")

    from renderers.render_cli import add_arguments as add_render_arguments  # stdlib-only module

    add_render_arguments(sub.add_parser("render", help="render a scene offscreen (EGL) into a PNG"))

    from renderers.batch.cli import add_arguments as add_batch_arguments  # stdlib-only module

    add_batch_arguments(sub.add_parser("batch", help="render every subject of a cohort manifest "
                                                     "on a Dask cluster (local by default)"))

    from touchframe.app.cli import add_arguments as add_explore_arguments  # stdlib-only module

    add_explore_arguments(sub.add_parser("explore", help="the explorer: a window, or offscreen PNGs "
                                                         "where there is no display"))
    ba = bsub.add_parser("app", help="touch-to-frame latency and fps of the explorer replaying a log")
    ba.add_argument("--replay", default=None, help="touch log to replay (default: the bundled tour)")
    ba.add_argument("--size", default="880x720", help="window size in px, WxH (default 880x720)")
    ba.add_argument("--seconds", type=float, default=14.0, help="source seconds to replay (default 14)")
    ba.add_argument("--moving-scale", type=float, default=0.5,
                    help="render size during a gesture, fraction of the window (default 0.5)")
    ba.add_argument("--json", action="store_true", help="print one JSON object")

    bb = bsub.add_parser("batch", help="subjects/min of touchframe batch on a local Dask cluster, "
                                       "per worker count, and a 2000-subject model")
    bb.add_argument("--subjects", type=int, default=8, help="subjects per worker count (default 8)")
    bb.add_argument("--workers", default="1,2", help="worker counts, comma-separated (default 1,2)")
    bb.add_argument("--size", default="440x360", help="image size in px, WxH (default 440x360)")
    bb.add_argument("--ssaa", type=int, default=1, help="supersampling factor (default 1)")
    bb.add_argument("--json", action="store_true", help="print one JSON object")

    bt = bsub.add_parser("tradeoffs", help="every speed/accuracy knob: report.md, tradeoffs.json, plots")
    size = bt.add_mutually_exclusive_group()
    size.add_argument("--quick", action="store_true", help="small sizes (under 2 minutes on 2 cores)")
    size.add_argument("--tiny", action="store_true",
                      help="the test suite's sizes (seconds): checks that every trade runs, "
                           "numbers are rough")
    bt.add_argument("--out", default="tradeoffs", help="folder for the report (default ./tradeoffs)")

    br = bsub.add_parser("render", help="ms per frame and per pass, next to same-run floors")
    br.add_argument("--size", default="880x720", help="image size in px, WxH (default 880x720)")
    br.add_argument("--ssaa", type=int, default=1, help="supersampling factor 1-4 (default 1)")
    br.add_argument("--renderer", default=None, help="renderer name (default: the registry's)")
    br.add_argument("--runs", type=int, default=10, help="frames per measurement (median)")
    br.add_argument("--json", action="store_true", help="print one JSON object")
    br.add_argument("--fibers", type=int, default=0,  # fibers (renderers/illustrative/fiber_trade.py)
                    help="add a synthetic tractogram of N streamlines to the sample (e.g. 100000)")
    br.add_argument("--full", action="store_true", help="every feature on: cut, fibers, stipples, halos")
    br.add_argument("--mesh-triangles", type=int, default=0,
                    help="replace the sample's surfaces by a gyroid of about N triangles (e.g. 1000000)")

    # needs the optional extra (pip install -e '.[vtk]'); without it, one line and exit code 2
    bv = bsub.add_parser("vtk", help="our illustrative frame vs VTK's SSAO frame, same mesh, same run")
    bv.add_argument("--size", default="880x720", help="image size in px, WxH (default 880x720)")
    bv.add_argument("--runs", type=int, default=10, help="frames per measurement (median)")
    bv.add_argument("--mesh-triangles", type=int, default=0,
                    help="replace the sample's surfaces by a gyroid of about N triangles (e.g. 1000000)")
    bv.add_argument("--out", default=None, help="write one VTK SSAO frame to this PNG")
    bv.add_argument("--json", action="store_true", help="print one JSON object")

    sp = sub.add_parser("scene", help="scene files")
    ssub = sp.add_subparsers(dest="scene", required=True)
    from touchframe.data.scene_args import add_scene_arguments  # stdlib-only module

    sc = ssub.add_parser("check", help="validate a scene (or data files) and print what would be loaded")
    add_scene_arguments(sc, dest="scene_file", nargs="+")
    sn = ssub.add_parser("new", help="write the scene TOML that data files make, for editing")
    add_scene_arguments(sn, dest="scene_file", nargs="+")
    sn.add_argument("--out", default=None, help="TOML file to write (default: print it)")

    dp = sub.add_parser("devices", help="list digitizers, decode hid-recorder files")
    dsub = dp.add_subparsers(dest="devices", required=True)
    dsub.add_parser("list", help="attached HID digitizers (vendor, product, path, usage)")
    dd = dsub.add_parser("decode", help="print the touch log v1 of a hid-recorder file")
    dd.add_argument("file", help="hid-recorder recording (R:/N:/I:/E: lines)")
    dd.add_argument("--surface", default="1920x1080", help="surface size in px, WxH")

    rc = sub.add_parser("record", help="record a device's contacts (touch log v1) or raw reports")
    rc.add_argument("--device", required=True,
                    help="hid:VID:PID | hid:PATH | serial:///dev/ttyUSB0?protocol=…&baud=…")
    out = rc.add_mutually_exclusive_group(required=True)
    out.add_argument("--out", help="touch log to write (.jsonl, flushed per event)")
    out.add_argument("--raw", help="hid-recorder file to write (HID devices only)")
    rc.add_argument("--seconds", type=float, default=None, help="stop after this long")
    return parser


# Sub-command -> "module:function" taking the parsed args; imported only when run, so the
# core never imports a device or renderer module on its own.
COMMANDS = {
    ("replay",): "touchframe.replay_cli:run_replay",
    ("bench", "input"): "touchframe.bench.input:run_bench_input",
    ("bench", "devices"): "devices.bench:run_bench_devices",
    ("bench", "select"): "touchframe.fibers.bench:run_bench_select",
    ("bench", "scale"): "renderers.scale_bench:run_bench_scale",
    ("bench", "render"): "renderers.bench:run_bench_render",
    ("scene", "check"): "touchframe.data.scene_cli:run_check",
    ("scene", "new"): "touchframe.data.scene_cli:run_new",
    ("devices", "list"): "devices.hid.transport:run_list",
    ("devices", "decode"): "devices.hid.recorder:run_decode",
    ("record",): "devices.record:run_record",
    ("render",): "renderers.render_cli:run_render",
    ("batch",): "renderers.batch.cli:run_batch",
    ("bench", "batch"): "renderers.batch.bench:run_bench_batch",
    ("explore",): "touchframe.app.cli:run_explore",
    ("bench", "app"): "touchframe.app.bench:run_bench_app",
    ("bench", "tradeoffs"): "touchframe.bench.tradeoffs:run_bench_tradeoffs",
    ("bench", "vtk"): "renderers.vtk_compare:run_bench_vtk",
}


def _command_key(args: argparse.Namespace) -> tuple[str, ...]:
    sub = getattr(args, args.command, None) if args.command in ("bench", "devices", "scene") else None
    return (args.command, sub) if sub else (args.command,)


def main(argv: Sequence[str] | None = None) -> int:
    parser = build_parser()
    args, extra = parser.parse_known_args(argv)
    if extra and not merge_scene_items(args, extra):
        parser.error(f"unrecognized arguments: {' '.join(extra)}")
    module_name, _, function = COMMANDS[_command_key(args)].partition(":")
    try:
        handler = getattr(importlib.import_module(module_name), function)
        return handler(args)
    except (TouchLogError, UserError, DeviceError, DataError) as exc:
        print(f"touchframe: error: {exc}", file=sys.stderr)
        return EXIT_USAGE
    except BrokenPipeError:
        return 0
    except KeyboardInterrupt:
        print("touchframe: interrupted", file=sys.stderr)
        return 130


if __name__ == "__main__":
    sys.exit(main())
