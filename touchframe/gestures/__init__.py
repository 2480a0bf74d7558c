"""The frame-border gesture machine (DESIGN.md "Gesture machine"; spec in states.py)."""

from touchframe.gestures.machine import GestureMachine
from touchframe.gestures.states import State, Transition

__all__ = ["GestureMachine", "State", "Transition"]
