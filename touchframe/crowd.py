"""Several people at one wall: who touched, one gesture machine each, shared things held by one.

The stage after the input pipeline.  Every new touch is given a person (``Crowd.assign``):

* **device identity**: where the device says who touched (``Contact.user``), that wins;
* **reach**: the nearest person with a contact down, or lingering, within ``reach_mm``;
* **one person on the frame**: while only one person touches the wall and they hold a frame
  edge (Border), a touch inside joins them at any distance (a plane drag, arms spread);
* otherwise a **new person**.

A person lingers ``linger_s`` after their last lift (where they lifted is what ``reach_mm``
is measured from), so a double tap or a quick re-grip stays one person, with their mode.

Each person has their own ``GestureMachine`` and selection mode (a double tap is theirs; the
scene's ``selection_mode`` is on while anyone's is, and a person who leaves keeps theirs
until someone comes to an empty wall, who takes it over: one person alone works as today).
The camera, each cutting plane and each selection region are held by one person at a time:
a gesture takes what it needs when its state decides (``NEEDS``), and one that needs what
another person holds is refused: it changes nothing until its fingers lift, and is never
handed the thing halfway.  Everything is measured in surface millimetres.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Any, NamedTuple

from touchframe.events import CANCEL, DOUBLE_TAP, DOWN, TAP, TouchEvent
from touchframe.gestures import GestureMachine, State, Transition
from touchframe.gestures.frame_zones import frame_zone
from touchframe.gestures.overlay import Overlay
from touchframe.gestures.records import (
    RST,
    BoxDrag,
    BoxPlace,
    PlaneDrag,
    Record,
    RotateZ,
    SphereDrag,
    SpherePlace,
    SphereResize,
    Trackball,
    Translate,
    Zoom,
)
from touchframe.scene import Scene
from touchframe.scene_commands import Command, ToggleSelection
from touchframe.settings import Settings
from touchframe.touch_surface import Surface

CAMERA = "camera"
_BOXES = frozenset({"box 1", "box 2"})
_SPHERES = frozenset({"sphere 1", "sphere 2"})
_CAMERA = frozenset({CAMERA})


USERS = ("auto", "1")
"""``--users``: ``auto`` lets several people share a wall whose device tracks more than two
contacts; ``1``: one person, whatever the device."""

SMART_VENDOR = 0x0B8C


def collaborates(users: str, device: dict[str, Any] | None, max_contacts: int | None) -> bool:
    """Whether several people share the wall.  A SMART Board (vendor 0b8c, or a log of kind
    ``smartboard``) is a two-touch wall of one person whatever its descriptor declares (10):
    its second contact may be a ghost, never another person's finger."""
    if users == "1" or max_contacts is None or max_contacts <= 2:
        return False
    device = device or {}
    return device.get("kind") != "smartboard" and device.get("vendor") != SMART_VENDOR


def needs(record: Record) -> frozenset[str]:
    """What the gesture in ``record`` changes, so holds while it goes on: the camera, a plane
    (``plane x``), a region (``box 1``, ``sphere 2``); nothing while it is undecided."""
    kind = type(record)
    if kind in _CAMERA_GESTURES:
        return _CAMERA
    if kind is PlaneDrag:
        return frozenset({f"plane {record.line.axis}"})  # type: ignore[union-attr]
    if kind is BoxDrag:
        return frozenset({f"box {record.face.box + 1}"})  # type: ignore[union-attr]
    if kind is SphereDrag or kind is SphereResize:
        return frozenset({f"sphere {record.sphere + 1}"})  # type: ignore[union-attr]
    if kind is BoxPlace:
        return _BOXES
    if kind is SpherePlace:
        return _SPHERES
    return frozenset()


_CAMERA_GESTURES = (Translate, RotateZ, Zoom, Trackball, RST)
_GROUPS = {_BOXES: "boxes", _SPHERES: "spheres"}
_WORDS = {State.Trackball: "turn", State.Border: "edge", State.Translate: "pan", State.RotateZ: "rotate",
          State.Zoom: "zoom", State.PlaneChoose: "choosing a plane", State.RST: "turn and zoom",
          State.Invalid: "invalid"}
"""A gesture that holds no region or plane (or none yet), in the status line's words."""


class Refusal(NamedTuple):
    """What a person's gesture needed and who held it."""

    thing: str
    holder: int


class Said(NamedTuple):
    """A run of one person's output: ``applies`` is False for what the scene must not get
    (a refused gesture's commands, a double tap that changes no one else's view);
    ``refused`` is for the run's transitions (into a gesture refused just now).  A run, not
    an item each: an event's output is nearly always one run, and this is its hottest loop."""

    user: int
    items: list[Transition | Command]
    applies: bool
    refused: Refusal | None


@dataclass
class Person:
    user: int
    machine: GestureMachine
    selection_mode: bool = False
    holds: frozenset[str] = frozenset()
    refused: Refusal | None = None
    """Set when a gesture was refused, until every finger of this person lifts."""
    record: Any = None
    """The machine's record after the last event (the hold is re-decided when it changes)."""
    lifted: tuple[float, float, float] | None = None
    """(t, x, y) of the last lift, while no finger is down: lingering is measured from it."""
    device_user: int | None = None


@dataclass
class Crowd:
    settings: Settings
    surface: Surface
    people: dict[int, Person] = field(default_factory=dict)
    """Everyone who has touched, by user number (1, 2, … in order of first touch)."""
    present: dict[int, Person] = field(default_factory=dict)
    """Those at the wall: touching, or lingering after their last lift."""
    owner: dict[int, int] = field(default_factory=dict)
    """Pipeline touch id -> user, while the person is present."""
    holder: dict[str, int] = field(default_factory=dict)
    device_users: dict[int, int] = field(default_factory=dict)
    """A device's user id -> our user number."""
    last: Person | None = None
    """Whoever acted last (``Session.machine`` is theirs; the status line shows everyone: ``activity``)."""
    left_mode: bool = False
    """The selection mode of a wall nobody has touched yet (the scene's, at the start)."""

    def __post_init__(self) -> None:
        self.th = self.settings.resolve(self.surface)

    # ------------------------------------------------------------------ who touched
    def assign(self, touch: int, x: float, y: float, t: float, device_user: int | None) -> Person:
        """The person a new touch at (x, y) belongs to (module docstring)."""
        self.expire(t)
        person = None
        if device_user is not None:
            user = self.device_users.get(device_user)
            person = self.people.get(user) if user is not None else None
            if person is None:
                person = self._new(device_user)
                self.device_users[device_user] = person.user
        else:
            person = (self._within_reach(x, y)
                      or (frame_zone(x, y, self.th).where is None and self._frame_holder())
                      or self._new(None))
        self.present[person.user] = person
        self.owner[touch] = person.user
        person.lifted = None
        return person

    def _within_reach(self, x: float, y: float) -> Person | None:
        best, best_d = None, self.settings.reach_mm
        distance_mm = self.th.distance_mm
        for person in self.present.values():
            if person.device_user is not None:
                continue  # the device says who its touches are: never guess one in
            touches = person.machine.touches
            points = ([(p.x, p.y) for p in touches.values()] if touches
                      else [person.lifted[1:]] if person.lifted is not None else [])
            for px, py in points:
                d = distance_mm(px, py, x, y)
                if d <= best_d:
                    best, best_d = person, d
        return best

    def _frame_holder(self) -> Person | None:
        touching = [p for p in self.present.values() if p.machine.touches]
        if len(touching) == 1 and touching[0].machine.state is State.Border:
            return touching[0]
        return None

    def _new(self, device_user: int | None) -> Person:
        user = len(self.people) + 1
        person = Person(user, GestureMachine(self.settings, self.surface), device_user=device_user)
        if not self.present:  # an empty wall: whoever left it hands over their mode
            person.selection_mode, self.left_mode = self.left_mode, False
            for other in self.people.values():
                person.selection_mode |= other.selection_mode
                other.selection_mode = False
        self.people[user] = person
        return person

    def expire(self, t: float) -> None:
        """Forget who lifted more than ``linger_s`` before ``t``: a touch near them is a new person."""
        linger = self.settings.linger_s
        gone = [p for p in self.present.values()
                if not p.machine.touches and (p.lifted is None or p.lifted[0] + linger <= t)]
        if not gone:
            return
        for person in gone:
            del self.present[person.user]
        for touch in [k for k, user in self.owner.items() if user not in self.present]:
            del self.owner[touch]

    def set_selection_mode(self, on: bool) -> None:
        """Everyone's at once (the explorer's key); with nobody at the wall, the next one's."""
        for person in self.people.values():
            person.selection_mode = on and person.user in self.present
        self.left_mode = on and not self.present

    @property
    def selection_mode(self) -> bool:
        return self.left_mode or any(p.selection_mode for p in self.people.values())

    # ------------------------------------------------------------------ events
    def handle(self, e: TouchEvent, scene: Scene, holding: bool, device_user: int | None) -> list[Said]:
        kind = e[2]
        if kind == CANCEL:
            out: list[Said] = []
            for person in list(self.present.values()):
                out += self._person_handle(person, e, scene, holding)
            return out
        if kind == DOWN:
            person = self.assign(e[1], e[3], e[4], e[0], device_user)
        else:
            user = self.owner.get(e[1])
            if user is None:
                return []
            person = self.people[user]
        if kind in (DOUBLE_TAP, TAP):
            return self._tap(person, e, scene)
        return self._person_handle(person, e, scene, holding)

    def _tap(self, person: Person, e: TouchEvent, scene: Scene) -> list[Said]:
        items = person.machine.handle(e, scene, False, person.selection_mode)
        out = []
        for item in items:
            if isinstance(item, ToggleSelection):
                before = self.selection_mode
                person.selection_mode = not person.selection_mode
                out.append(Said(person.user, [item], self.selection_mode != before, None))
            else:
                out.append(Said(person.user, [item], True, None))
        return out

    def _person_handle(self, person: Person, e: TouchEvent, scene: Scene, holding: bool) -> list[Said]:
        self.last = person
        machine = person.machine
        items = machine.handle(e, scene, holding, person.selection_mode)
        record = machine.record
        refused_now = None
        if record is not person.record:
            person.record = record
            if not machine.touches:  # every finger lifted: whatever was refused is over
                self._release(person)
                person.refused = None
                person.lifted = (e[0], e[3], e[4])
            elif person.refused is None:
                refused_now = self._take(person, needs(record))
        if not items:
            return []
        return [Said(person.user, items, person.refused is None, refused_now)]

    def _take(self, person: Person, need: frozenset[str]) -> Refusal | None:
        if need == person.holds:
            return None
        holder = self.holder
        for thing in sorted(need):
            other = holder.get(thing)
            if other is not None and other != person.user:
                self._release(person)
                person.refused = Refusal(thing, other)
                return person.refused
        self._release(person)
        for thing in need:
            holder[thing] = person.user
        person.holds = need
        return None

    def _release(self, person: Person) -> None:
        for thing in person.holds:
            if self.holder.get(thing) == person.user:
                del self.holder[thing]
        person.holds = frozenset()

    # ------------------------------------------------------------------ reports
    def users_json(self) -> list[dict[str, Any]]:
        return [{"user": p.user, "state": p.machine.state.value, "selection_mode": p.selection_mode}
                for p in self.people.values()]

    def overlay(self) -> Overlay | None:
        """Everyone's hints at the wall, in user order, each with its user, fingers and refusal
        (``gestures.overlay``); None while nobody is there."""
        marks = [p.machine.overlay()._replace(
                     user=p.user, fingers=tuple((t.x, t.y) for t in p.machine.touches.values()),
                     refused=p.refused.thing if p.refused is not None else None)
                 for _, p in sorted(self.present.items())]
        return marks[0]._replace(others=tuple(marks[1:])) if marks else None

    def activity(self) -> list[tuple[int, str]]:
        """(user, what they do) of everyone at the wall who is not idle, in user order: the
        region or plane a gesture holds (``plane x``, ``box 1``, ``sphere 2``, ``boxes``), else
        the gesture in words (``zoom``, ``pan``); ``(refused)`` after one refused."""
        out = []
        for user, p in sorted(self.present.items()):
            state = p.machine.state
            if state is State.Idle:
                continue
            need = needs(p.machine.record)
            what = (_GROUPS.get(need) or ", ".join(sorted(need))) if need and need != _CAMERA \
                else _WORDS.get(state, state.value.lower())
            out.append((user, what + (" (refused)" if p.refused is not None else "")))
        return out

    def activity_line(self) -> str:
        """``activity`` as the explorer's status line: ``1: zoom · 2: plane x`` (``""``: nobody
        busy). Everyone's, not only the last one to act: at a shared wall the others' gestures
        go on while one person starts another."""
        return " · ".join(f"{user}: {what}" for user, what in self.activity())

    def state(self) -> str:
        """One state for the whole wall: the last person's who is not idle, else Idle."""
        busy = [p for p in self.present.values() if p.machine.state is not State.Idle]
        return busy[-1].machine.state.value if busy else State.Idle.value
