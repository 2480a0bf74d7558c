"""Key bindings of the explorer window, as one table: the help text is made from it.

The interface itself has no widgets (as in the thesis); these keys are desktop comforts.
A key is kivy's keycode name (``Window.on_key_down``'s ``codepoint`` for printable keys,
the name in ``kivy.core.window.Keyboard.keycodes`` for the others).
"""

from __future__ import annotations

from typing import NamedTuple


class Binding(NamedTuple):
    keys: tuple[str, ...]
    action: str
    """A key of ``kivy_app.ACTIONS`` (the app's method that does it)."""
    help: str


BINDINGS: tuple[Binding, ...] = (
    Binding(("h", "f1"), "help", "show / hide this help"),
    Binding(("0", "home"), "reset", "reset the view (camera to the start view)"),
    Binding(("s",), "selection", "toggle selection mode (two boxes; also: double tap)"),
    Binding(("e",), "fibers", "fibers as lines, end points (dots on the surface), or both"),
    Binding(("c",), "clip", "selected fibers whole, only inside the regions, or between them"),
    Binding(("p",), "print", "save a print image of the view (window size, 2x ssaa, 300 dpi PNG)"),
    Binding(("r",), "record", "start / stop recording the touches (touch log .jsonl)"),
    Binding(("spacebar",), "pause", "pause / resume a replay"),
    Binding(("q", "escape"), "quit", "quit"),
)

MOUSE_HELP = ("mouse: left button = one finger; right click drops a held finger (a dot) for "
              "two-finger gestures, right click on a dot lifts it; double-click = double tap")

_BY_KEY = {key: b.action for b in BINDINGS for key in b.keys}


def action_for(key: str) -> str | None:
    """The action bound to ``key`` (case-insensitive), or None."""
    return _BY_KEY.get(key.lower())


def help_text(mouse: bool) -> str:
    lines = [f"{'/'.join(b.keys):<12} {b.help}" for b in BINDINGS]
    if mouse:
        lines.append(MOUSE_HELP)
    return "\n".join(lines)
