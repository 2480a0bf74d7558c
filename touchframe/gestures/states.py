"""Gesture states: the public names (traces and tests use them), the diagram that is the spec,
and ``Transition``, a change of state as the machine reports it.

``tests/test_gestures.py`` checks that every name in this diagram is a ``State`` and back,
and that the design notes list no state missing here.

    Idle ──down: corner──────────────► Zoom            (top corners in, bottom corners out)
     │  ──down: edge────────────────► Border ──travel ⟂ edge──► Translate
     │                                  │    ──travel ∥ edge──► RotateZ
     │                                  └─down inside─► PlaneChoose ──travel─► PlaneDrag
     │                                  └─down on frame─► Invalid
     │  ──down: inside, selection, on a box face──► BoxDrag
     │  ──down: inside, sphere selection, on a sphere──► SphereDrag ──down on that sphere──► SphereResize
     │  ──down: inside──────────────► Trackball ──down inside──► RST        (not selection)
     │                                          ──down inside──► BoxPlace   (selection: boxes)
     │                                          ──down inside──► SpherePlace (selection: spheres)
     │                                          ──down on frame─► Invalid
     └─ double_tap: toggle selection mode (stays Idle)

    Any state, last touch up ──► Idle;  cancel (device lost) ──► Idle.
    A two-touch state that loses a finger re-classifies the remaining touch where it is now,
    as a fresh first touch: PlaneChoose/PlaneDrag minus the second finger ──► Border while
    the first is still on the frame; RST minus one ──► Trackball; Invalid ──► whatever the
    remaining touch is on; SphereResize minus one ──► SphereDrag while the other is still on
    the sphere.  Nobody has to start over after a mistake.
    A third touch in a two-touch state ──► Invalid.

    Two touches on the frame are Invalid, whatever their timing (the thesis: "an invalid state,
    for instance when touching two frame boards at once"):
      Border    + down on the frame ──► Invalid   (nothing was done yet)
      Translate / RotateZ / Zoom + down on the frame ──► Invalid: the gesture keeps what it did
                before the second finger went down, then nothing moves until fingers lift.
    Why Invalid and not "ignore the extra finger": the same two touches must mean the same
    thing whichever landed first and by how much; ignoring a late one would make a 20 ms
    difference decide between a pan and Invalid.  A touch *inside* during Translate, RotateZ
    or Zoom, any extra touch during BoxDrag, and one during SphereDrag that is not on the dragged
    sphere, is ignored: the gesture goes on.

    Spheres (``Scene.selection == "spheres"``): SphereDrag moves the sphere parallel to the view
    plane, its centre under the finger (the finger's ray meets the plane through the centre
    parallel to the view; the offset from where it was grabbed is kept); SphereResize scales
    the radius by the ratio of the finger distance to the one when the second finger landed.

    Held-back touches: the input pipeline holds a second contact back for ghost_s (30 ms, the
    ghost filter) before its down arrives.  While it holds one (``handle(..., holding=True)``),
    Border does not decide and Translate/RotateZ/Zoom emit nothing; the travel meanwhile is
    applied at the next move once the hold is over (the held contact was a ghost, or it landed
    inside).  So two frame touches whose downs both come before the first finger's decision
    (decision_mm of travel), whatever the ghost hold adds, end in Invalid with nothing done; a
    frame touch after the decision stops the gesture where it was when that touch went down.
"""

from __future__ import annotations

from enum import Enum
from typing import NamedTuple


class State(Enum):
    Idle = "Idle"
    Trackball = "Trackball"
    Border = "Border"
    Translate = "Translate"
    RotateZ = "RotateZ"
    Zoom = "Zoom"
    BoxDrag = "BoxDrag"
    SphereDrag = "SphereDrag"
    PlaneChoose = "PlaneChoose"
    PlaneDrag = "PlaneDrag"
    BoxPlace = "BoxPlace"
    SpherePlace = "SpherePlace"
    SphereResize = "SphereResize"
    RST = "RST"
    Invalid = "Invalid"

    @property
    def parent(self) -> str | None:
        """The hierarchy level: OneTouch / TwoTouch (None for Idle)."""
        if self is State.Idle:
            return None
        return "TwoTouch" if self in _TWO_TOUCH else "OneTouch"


_TWO_TOUCH = frozenset({State.PlaneChoose, State.PlaneDrag, State.BoxPlace, State.SpherePlace,
                        State.SphereResize, State.RST, State.Invalid})


class Transition(NamedTuple):
    source: State
    target: State
    touch: int
    """The touch behind the change."""
    reason: str
