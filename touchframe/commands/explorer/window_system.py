"""Is there a window system to open the explorer on? (Else the headless form runs.)

Why more than "is DISPLAY set": a DISPLAY left over from an ssh session or a stopped Xvfb makes
kivy wait on a window that never comes, silently. So the X server (or Wayland compositor) is
asked, by connecting to its socket with a short timeout; nothing else is opened. The user's
explicit choice of an SDL video driver (``SDL_VIDEODRIVER``, e.g. ``offscreen`` in the tests)
and macOS / Windows (always a window system) are trusted as they are.
"""

from __future__ import annotations

import os
import re
import socket
import sys
from collections.abc import Mapping

X11_DIR = "/tmp/.X11-unix"
TIMEOUT_S = 0.5
_DISPLAY = re.compile(r"(?P<host>[^:]*):(?P<num>\d+)(?:\.\d+)?")


def _connects(family: int, address: object) -> bool:
    with socket.socket(family, socket.SOCK_STREAM) as s:
        s.settimeout(TIMEOUT_S)
        try:
            s.connect(address)  # type: ignore[arg-type]
        except OSError:
            return False
    return True


def _x11(display: str, x11_dir: str) -> bool:
    m = _DISPLAY.fullmatch(display.strip())
    if m is None:
        return False
    host, num = m.group("host"), int(m.group("num"))
    if host in ("", "unix"):
        path = os.path.join(x11_dir, f"X{num}")
        if _connects(socket.AF_UNIX, path):
            return True
        # Linux X servers also listen on an abstract socket of the same name
        return sys.platform.startswith("linux") and _connects(socket.AF_UNIX, "\0" + path)
    return _connects(socket.AF_INET, (host, 6000 + num))


def _wayland(name: str, environ: Mapping[str, str]) -> bool:
    path = name if os.path.isabs(name) else os.path.join(environ.get("XDG_RUNTIME_DIR", ""), name)
    return _connects(socket.AF_UNIX, path)


def no_display_reason(environ: Mapping[str, str] = os.environ, platform: str = sys.platform,
                      x11_dir: str = X11_DIR) -> str | None:
    """None when a window can be opened; else why not, in words (the headless run's first line)."""
    if platform in ("darwin", "win32") or environ.get("SDL_VIDEODRIVER"):
        return None
    wayland, x11 = environ.get("WAYLAND_DISPLAY"), environ.get("DISPLAY")
    if wayland and _wayland(wayland, environ):
        return None
    if x11 and _x11(x11, x11_dir):
        return None
    tried = [f"{k}={v}" for k, v in (("WAYLAND_DISPLAY", wayland), ("DISPLAY", x11)) if v]
    if tried:
        return f"no display ({' and '.join(tried)}: nothing answers there)"
    return "no display (DISPLAY and WAYLAND_DISPLAY are not set)"
