"""Gesture states: the public names (traces and tests use them) and the diagram that is the spec.

``tests/test_gestures.py`` checks that every name in this diagram is a ``State`` and back,
and that the design notes list no state missing here.

    Idle ──down: corner──────────────► Zoom            (top corners in, bottom corners out)
     │  ──down: edge────────────────► Border ──travel ⟂ edge──► Translate
     │                                  │    ──travel ∥ edge──► RotateZ
     │                                  └─down inside─► PlaneChoose ──travel─► PlaneDrag
     │                                  └─down on frame─► Invalid
     │  ──down: inside, selection, on a box face──► BoxDrag
     │  ──down: inside──────────────► Trackball ──down inside──► RST        (not selection)
     │                                          ──down inside──► BoxPlace   (selection)
     │                                          ──down on frame─► Invalid
     └─ double_tap: toggle selection mode (stays Idle)

    Any state, last touch up ──► Idle;  cancel (device lost) ──► Idle.
    A two-touch state that loses a finger re-classifies the remaining touch where it is now,
    as a fresh first touch: PlaneChoose/PlaneDrag minus the second finger ──► Border while
    the first is still on the frame; RST minus one ──► Trackball; Invalid ──► whatever the
    remaining touch is on.  Nobody has to start over after a mistake.
    A third touch in a two-touch state ──► Invalid.  Extra touches during Translate, RotateZ,
    Zoom and BoxDrag are ignored: the gesture continues while its touch stays down.
"""

from __future__ import annotations

from enum import Enum


class State(Enum):
    Idle = "Idle"
    Trackball = "Trackball"
    Border = "Border"
    Translate = "Translate"
    RotateZ = "RotateZ"
    Zoom = "Zoom"
    BoxDrag = "BoxDrag"
    PlaneChoose = "PlaneChoose"
    PlaneDrag = "PlaneDrag"
    BoxPlace = "BoxPlace"
    RST = "RST"
    Invalid = "Invalid"

    @property
    def parent(self) -> str | None:
        """The hierarchy level: OneTouch / TwoTouch (None for Idle)."""
        if self is State.Idle:
            return None
        return "TwoTouch" if self in _TWO_TOUCH else "OneTouch"


_TWO_TOUCH = frozenset({State.PlaneChoose, State.PlaneDrag, State.BoxPlace, State.RST,
                        State.Invalid})
