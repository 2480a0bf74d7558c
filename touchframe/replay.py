"""Run a touch log through the whole interaction core: pipeline -> machine -> scene.

This is the deterministic heart of every test and of ``touchframe replay``: the same log
always gives the same trace and the same final scene, bit for bit, faster than real time.
"""

from __future__ import annotations

from collections.abc import Callable, Iterable
from dataclasses import dataclass, field
from typing import Any

from touchframe.camera import Camera
from touchframe.crowd import Crowd, Refusal
from touchframe.events import DOWN, Contact, TouchEvent
from touchframe.gestures import GestureMachine, Transition
from touchframe.gestures.overlay import Overlay
from touchframe.pipeline import Pipeline
from touchframe.pipeline.chain import PipelineStats
from touchframe.scene import Bounds, Scene, apply_all
from touchframe.scene_commands import Command, ToggleSelection, command_json
from touchframe.settings import Settings
from touchframe.touch_surface import Surface

TraceItem = dict[str, Any]


@dataclass
class Session:
    """Pipeline, machine and scene wired together; feed it samples in time order.

    ``collaborate``: several people share the wall (``touchframe.crowd``): one machine per
    person, no ghost filter (a screen that tracks many fingers makes no ghosts), and
    ``on_item`` can read whose item it is in ``user`` (and ``refused``, for a transition into
    a gesture refused because another person holds what it needs).  Off, ``machine`` is the
    one machine of the wall; on, it is the machine of whoever acted last."""

    settings: Settings
    surface: Surface
    scene: Scene
    max_contacts: int | None = None
    on_item: Callable[[float, Transition | Command], None] | None = None
    collaborate: bool = False
    pipeline: Pipeline = field(init=False)
    machine: GestureMachine = field(init=False)
    crowd: Crowd | None = field(init=False, default=None)
    user: int | None = field(init=False, default=None)
    refused: Refusal | None = field(init=False, default=None)
    _run: Callable[[list[TouchEvent]], None] = field(init=False, repr=False)
    """What the pipeline's events go through: one machine, or the people stage."""

    def __post_init__(self) -> None:
        self.pipeline = Pipeline(self.settings, self.surface, self.max_contacts,
                                 ghosts=not self.collaborate)
        self.machine = GestureMachine(self.settings, self.surface)
        if self.collaborate:
            self.crowd = Crowd(self.settings, self.surface, left_mode=self.scene.selection_mode)
            self._track_user: dict[int, int] = {}
        self._run = self._run_crowd if self.collaborate else self._run_one

    def _run_crowd(self, events: list[TouchEvent]) -> None:
        crowd, settings, on_item = self.crowd, self.settings, self.on_item
        assert crowd is not None
        track_user = self._track_user
        handle = crowd.handle
        for e in events:
            said = handle(e, self.scene, False, track_user.get(e[1]) if e[2] == DOWN else None)
            last = crowd.last
            if last is not None:
                self.machine = last.machine
            if not said:
                continue
            for user, items, applies, refused in said:
                if applies:
                    self.scene = apply_all(self.scene, items, settings, skip=Transition)  # type: ignore[arg-type]
                if on_item is not None:
                    self.user = user
                    for item in items:  # a refused gesture's commands never happened
                        kind = type(item)
                        if kind is Transition:
                            self.refused = refused
                            on_item(e.t, item)
                        elif applies or kind is ToggleSelection:
                            self.refused = None
                            on_item(e.t, item)
        self.user = self.refused = None

    def set_selection_mode(self, on: bool) -> None:
        """The explorer's selection key: for everyone at the wall."""
        if self.crowd is not None:
            self.crowd.set_selection_mode(on)
        if self.scene.selection_mode != on:
            self.scene = apply_all(self.scene, (ToggleSelection(),), self.settings)

    def _run_one(self, events: list[TouchEvent]) -> None:
        settings, machine, on_item = self.settings, self.machine, self.on_item
        holding = self.pipeline.holding
        for e in events:
            items = machine.handle(e, self.scene, holding)
            if not items:
                continue
            # One event's commands were all made from the scene before it: apply them as one
            # run (one new scene, not one per command; the same result).
            self.scene = apply_all(self.scene, items, settings, skip=Transition)  # type: ignore[arg-type]
            if on_item is not None:
                for item in items:
                    on_item(e.t, item)

    def push(self, contact: Contact) -> None:
        events = self.pipeline.push(contact)
        if contact[5] is not None and self.crowd is not None:  # the device says who touched
            track = self.pipeline.continuity.track_of.get(contact.id)
            if track is not None:
                self._track_user[track] = contact[5]
        if events:  # a third of a drag's samples are jitter, absorbed by the pipeline
            self._run(events)

    def tick(self, t: float) -> None:
        self._run(self.pipeline.tick(t))

    def cancel(self, t: float) -> None:
        self._run(self.pipeline.cancel(t))

    def feed(self, contacts: Iterable[Contact]) -> None:
        last = 0.0
        for c in contacts:
            self.push(c)
            last = c.t
        # Let every hold expire: the log is over, nobody is touching any more.
        self.tick(last + 10.0)

    def overlay(self) -> Overlay:
        """The hints to draw: the one machine's, or, where several people share the wall,
        everyone's at it (``Crowd.overlay``), not only the last one to act."""
        everyone = self.crowd.overlay() if self.crowd is not None else None
        return everyone if everyone is not None else self.machine.overlay()

    @property
    def state(self) -> str:
        """The wall's gesture state: the one machine's, or, where several people share the
        wall, the last busy person's (``Crowd.state``): Idle only when nobody is in a gesture,
        so a frame is drawn moving while anyone's hand moves, not only the last actor's."""
        return self.crowd.state() if self.crowd is not None else self.machine.state.value

    @property
    def stats(self) -> PipelineStats:
        return self.pipeline.stats()

    def final(self) -> dict[str, Any]:
        if self.crowd is None:
            return self.scene.to_json(self.machine.state.value)
        return {**self.scene.to_json(self.crowd.state()), "users": self.crowd.users_json()}


def trace_json(t: float, item: Transition | Command, user: int | None = None,
               refused: Refusal | None = None) -> TraceItem:
    """One trace item; ``user`` only where several people share the wall, and ``refused``
    (what was needed, who held it) on a transition into a gesture that was refused."""
    t = round(t, 9)  # hold deadlines are sums (0.3 + 0.12 = 0.42000000000000004)
    if isinstance(item, Transition):
        out = {"t": t, "from": item.source.value, "to": item.target.value,
               "touch": item.touch, "reason": item.reason}
        if refused is not None:
            out["refused"] = refused.thing
            out["held_by"] = refused.holder
    else:
        out = command_json(item, t)
    if user is not None:
        out["user"] = user
    return out


def replay(contacts: Iterable[Contact], surface: Surface, settings: Settings | None = None,
           bounds: Bounds | None = None, max_contacts: int | None = None,
           selection: str = "boxes", collaborate: bool = False, camera: Camera | None = None,
           ) -> tuple[list[TraceItem], dict[str, Any], PipelineStats]:
    """Replay samples; returns (trace, final scene JSON, pipeline stats).  ``selection``: the
    selection regions of the scene, ``boxes`` or ``spheres`` (``Scene.selection``);
    ``collaborate``: several people share the wall (``Session``); ``camera``: the start camera
    (a log's ``TouchLog.start_camera``; None: ``Camera()``)."""
    trace: list[TraceItem] = []
    session = Session(settings or Settings(), surface,
                      Scene(bounds=bounds or Bounds(), aspect=surface.aspect, selection=selection,
                            camera=camera or Camera()),
                      max_contacts, collaborate=collaborate,
                      on_item=lambda t, item: trace.append(
                          trace_json(t, item, session.user, session.refused)))
    session.feed(contacts)
    return trace, session.final(), session.stats
