"""The frame-border gesture machine (docs/architecture.md, "Gesture machine"; spec in states.py).

    states.py              the public ``State`` names, the diagram that is the spec, ``Transition``
    frame_zones.py         where on the frame a point lies: inside, an edge, a corner
    classify.py            touch events -> gesture events: what a touch lands on, decided once,
                           before any handler
    records.py             one immutable record per state: what that state knows
    context.py             what a handler reads besides record and event; the handler's signature
    handlers.py            ``HANDLERS``: state -> handler
    rules.py               the rules several states share: start, lose a finger, one too many
    frame_gestures.py      Border, Translate and RotateZ, Zoom, PlaneChoose, PlaneDrag
    inside_gestures.py     Trackball, RST
    selection_gestures.py  BoxDrag, SphereDrag, SphereResize, BoxPlace and SpherePlace
    geometry.py            the trackball, turn angles, finger spread
    planes.py              which cutting planes can be chosen, in which screen direction
    overlay.py             the hints a renderer draws for the current state
    machine.py             ``GestureMachine``: follows the touches, classifies, runs the
                           current state's handler, reports transitions
"""

from touchframe.gestures.machine import GestureMachine
from touchframe.gestures.states import State, Transition

__all__ = ["GestureMachine", "State", "Transition"]
