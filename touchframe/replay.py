"""Run a touch log through the whole interaction core: pipeline -> machine -> scene.

This is the deterministic heart of every test and of ``touchframe replay``: the same log
always gives the same trace and the same final scene, bit for bit, faster than real time.
"""

from __future__ import annotations

from collections.abc import Callable, Iterable
from dataclasses import dataclass, field
from typing import Any

from touchframe.events import Contact, TouchEvent
from touchframe.gestures import GestureMachine, Transition
from touchframe.pipeline import Pipeline
from touchframe.pipeline.chain import PipelineStats
from touchframe.scene import Bounds, Scene, apply_all
from touchframe.scene_commands import Command, command_json
from touchframe.settings import Settings
from touchframe.touch_surface import Surface

TraceItem = dict[str, Any]


@dataclass
class Session:
    """Pipeline, machine and scene wired together; feed it samples in time order."""

    settings: Settings
    surface: Surface
    scene: Scene
    max_contacts: int | None = None
    on_item: Callable[[float, Transition | Command], None] | None = None
    pipeline: Pipeline = field(init=False)
    machine: GestureMachine = field(init=False)

    def __post_init__(self) -> None:
        self.pipeline = Pipeline(self.settings, self.surface, self.max_contacts)
        self.machine = GestureMachine(self.settings, self.surface)

    def _run(self, events: list[TouchEvent]) -> None:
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

    @property
    def stats(self) -> PipelineStats:
        return self.pipeline.stats()

    def final(self) -> dict[str, Any]:
        return self.scene.to_json(self.machine.state.value)


def trace_json(t: float, item: Transition | Command) -> TraceItem:
    t = round(t, 9)  # hold deadlines are sums (0.3 + 0.12 = 0.42000000000000004)
    if isinstance(item, Transition):
        return {"t": t, "from": item.source.value, "to": item.target.value,
                "touch": item.touch, "reason": item.reason}
    return command_json(item, t)


def replay(contacts: Iterable[Contact], surface: Surface, settings: Settings | None = None,
           bounds: Bounds | None = None, max_contacts: int | None = None,
           selection: str = "boxes") -> tuple[list[TraceItem], dict[str, Any], PipelineStats]:
    """Replay samples; returns (trace, final scene JSON, pipeline stats).  ``selection``: the
    selection regions of the scene, ``boxes`` or ``spheres`` (``Scene.selection``)."""
    trace: list[TraceItem] = []
    session = Session(settings or Settings(), surface,
                      Scene(bounds=bounds or Bounds(), aspect=surface.aspect, selection=selection),
                      max_contacts, on_item=lambda t, item: trace.append(trace_json(t, item)))
    session.feed(contacts)
    return trace, session.final(), session.stats
