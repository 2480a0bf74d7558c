"""Window pointer events -> contact samples (kivy-free, so it is tested without a window).

A mouse goes through ``devices.mouse.MouseEmulator`` (left = one finger, right click = a held
finger; the wheel is no finger and is dropped); a touch SDL reports (a touch screen without
its own transport) is one contact per kivy touch, its ``uid`` the contact id.
"""

from __future__ import annotations

from typing import Any

from touchframe.events import DOWN, MOVE, Contact


def pointer_contacts(emulator: Any, is_mouse: bool, button: str, uid: int, kind: str, x: float, y: float,
                     t: float) -> list[Contact]:
    """Samples for one window event at surface position (x, y) (y down, 0..1) and time ``t``."""
    if is_mouse:
        if button.startswith("scroll"):
            return []
        if kind == DOWN:
            return emulator.press(button, x, y, t)
        if kind == MOVE:
            return emulator.motion(x, y, t)
        return emulator.release(button, x, y, t)
    return [Contact(t, uid, kind, min(max(x, 0.0), 1.0), min(max(y, 0.0), 1.0))]
