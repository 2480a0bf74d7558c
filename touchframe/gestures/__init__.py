"""The frame-border gesture machine (docs/architecture.md "Gesture machine"; spec in states.py)."""

from touchframe.gestures.machine import GestureMachine, Transition
from touchframe.gestures.states import State

__all__ = ["GestureMachine", "State", "Transition"]
