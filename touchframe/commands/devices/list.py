"""``touchframe devices list``: the HID digitizers attached, or one line saying there are none."""

from __future__ import annotations

import argparse
from typing import Any

from devices.hid.transport import UDEV_HINT, enumerate_digitizers, format_digitizers


def add_arguments(parser: argparse.ArgumentParser) -> None:
    """No options: every digitizer hidapi sees is listed."""


def run(args: argparse.Namespace, module: Any = None) -> int:
    """``touchframe devices list``: attached digitizers, or one line saying there are none."""
    digitizers = enumerate_digitizers(module)
    if not digitizers:
        print("no HID digitizers found")
        print(f"hint: is the board plugged in (USB)? {UDEV_HINT}")
        return 0
    for line in format_digitizers(digitizers):
        print(line)
    print("open one with: touchframe record --device hid:VID:PID (or hid:PATH) …")
    return 0
