"""``touchframe explore``: the window where there is a display, the offscreen replay where not.

    touchframe explore [SCENE.toml|sample|FILE…] [--labels FILE] [--device auto|mouse|hid:VID:PID|serial://…]
                       [--renderer NAME] [--fullscreen] [--record LOG.jsonl] [--replay LOG.jsonl]
                       [--headless] [--speed X] [--out DIR] [--size WxH]

A display is there when the X server of ``DISPLAY`` or the compositor of ``WAYLAND_DISPLAY``
answers, when ``SDL_VIDEODRIVER`` names a driver (``offscreen`` included: the tests' windows),
or on macOS and Windows (``display``). Without one, the command says so in its first line and
runs ``headless.run_headless`` instead, so the README's main command does its job on a server.
"""

from __future__ import annotations

import argparse
import math
import sys
from pathlib import Path

from touchframe.commands.explorer.options import DEFAULT_OUT
from touchframe.commands.sizes import add_size_argument
from touchframe.console import UserError


def add_arguments(parser: argparse.ArgumentParser) -> None:
    from touchframe.data.scene_args import add_scene_arguments  # stdlib only: SCENE.toml|sample|FILE…

    add_scene_arguments(parser, view=True)
    from touchframe.commands.device_args import add_device_arguments

    parser.add_argument("--device", default="auto",
                        help="auto (an attached HID digitizer, else the mouse) | mouse | hid:VID:PID | "
                             "hid:PATH | serial:///dev/ttyUSB0?protocol=… | tuio://[BIND][:PORT] "
                             "(default 127.0.0.1:3333)")
    add_device_arguments(parser)
    parser.add_argument("--renderer", default=None, help="renderer name (default illustrative)")
    parser.add_argument("--fullscreen", action="store_true", help="open the window fullscreen")
    add_size_argument(parser, "window size")
    parser.add_argument("--record", default=None, help="record the touches to this log (.jsonl)")
    parser.add_argument("--replay", default=None, help="replay this touch log instead of a device")
    parser.add_argument("--headless", action="store_true",
                        help="no window: replay offscreen and write PNGs (what happens without a display)")
    parser.add_argument("--speed", type=float, default=1.0, help="replay speed (default 1 = real time)")
    parser.add_argument("--moving-scale", type=float, default=0.5,
                        help="render size during a gesture as a fraction of the window (default 0.5; "
                             "1 = always full size)")
    from touchframe.commands.people_args import add_people_arguments

    add_people_arguments(parser)
    parser.add_argument("--out", default=DEFAULT_OUT,
                        help=f"folder for the headless PNGs and saved print images (default ./{DEFAULT_OUT})")


def run(args: argparse.Namespace) -> int:
    from touchframe.commands.sizes import parse_size

    if not (math.isfinite(args.speed) and args.speed > 0):
        raise UserError(f"--speed must be a positive number, got {args.speed}")
    from touchframe.commands.device_args import device_options as read_device_options

    size = parse_size(args.size)
    device_options = read_device_options(args)  # a bad --surface is one line before anything opens
    if not (math.isfinite(args.moving_scale) and 0.1 <= args.moving_scale <= 1):
        raise UserError(f"--moving-scale must be in 0.1..1, got {args.moving_scale}")
    if args.replay and not Path(args.replay).is_file():
        raise UserError(f"--replay {args.replay}: no such file")
    if args.renderer is not None:
        from renderers import registry

        registry.factory(args.renderer)  # an unknown one is a RendererError, one line
    from touchframe.atomic import check_out_dir
    from touchframe.commands.explorer.window_system import no_display_reason

    problem = check_out_dir(Path(args.out))
    if problem is not None:
        raise UserError(problem)

    why = "--headless" if args.headless else no_display_reason()
    if why is not None:
        print(f"touchframe explore: {why}: replaying "
              f"{args.replay or 'the bundled demo tour'} offscreen into {args.out}/", flush=True)
        if args.record:
            print("touchframe explore: --record needs a window; ignored", file=sys.stderr)
        from touchframe.commands.explorer.headless import run_headless

        run_headless(args.scene, args.replay, args.out, args.renderer)
        return 0
    from touchframe.commands.explorer.options import ExploreOptions
    from touchframe.commands.explorer.window import run_window
    from touchframe.commands.people_args import parse_surface_mm

    options = ExploreOptions(scene=args.scene, device=args.device, renderer=args.renderer,
                             fullscreen=args.fullscreen, size=size, record=args.record,
                             replay=args.replay, speed=args.speed, out_dir=args.out,
                             moving_scale=args.moving_scale, users=args.users,
                             surface_mm=parse_surface_mm(args.surface), device_options=device_options)
    return run_window(options)
