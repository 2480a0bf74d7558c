"""The pipeline as a fold over its stages (see the package docstring for the order)."""

from __future__ import annotations

import math
from dataclasses import dataclass

from touchframe.events import CANCEL, Contact, TouchEvent
from touchframe.pipeline.continuity import Continuity
from touchframe.pipeline.dejitter import Dejitter
from touchframe.pipeline.ghosts import Ghosts
from touchframe.pipeline.retain import Retain
from touchframe.settings import Settings
from touchframe.touch_surface import Surface


@dataclass(frozen=True, slots=True)
class PipelineStats:
    """What the pipeline absorbed: printed by replays so a user sees the debounce work."""

    dropped_samples: int
    id_swaps: int
    ghosts: int
    retained_lifts: int
    jitter_moves: int


class Pipeline:
    def __init__(self, settings: Settings, surface: Surface, max_contacts: int | None = None,
                 ghosts: bool = True) -> None:
        """``ghosts``: the device makes ghosts (a two-camera board).  A screen that tracks ten
        fingers makes none: its third contact is a real finger, and holding each new contact
        back would only delay the people at the wall; and several people use it, so a tap is
        one person's (``Retain``)."""
        th = settings.resolve(surface)
        self.continuity = Continuity(th)
        self.ghosts = Ghosts(th, max_contacts)
        self.retain = Retain(th, per_person=not ghosts)
        self.dejitter = Dejitter(th)
        self.stages = (self.ghosts, self.retain, self.dejitter) if ghosts else (self.retain, self.dejitter)
        self.t = float("-inf")

    def push(self, contact: Contact) -> list[TouchEvent]:
        """Feed one raw sample (in time order); returns the clean events it releases."""
        events = self.continuity.feed_contact(contact)  # drops non-finite samples
        if events and contact.t > self.t:
            self.t = contact.t
        t = self.t
        for stage in self.stages:
            if events or t >= stage.next_deadline:  # an idle stage with no deadline due
                events = stage.feed(events, t)
        return events

    @property
    def holding(self) -> bool:
        """Whether a contact that went down is being held back (the ghost filter's wait): its
        ``down`` or, if it was a ghost, nothing will follow.  The gesture machine takes no
        frame decision meanwhile (see ``GestureMachine.handle``)."""
        return bool(self.ghosts.pending)

    def tick(self, t: float) -> list[TouchEvent]:
        """Advance the clock to ``t`` with no sample: releases expired holds."""
        if t > self.t and math.isfinite(t):
            self.t = t
        events: list[TouchEvent] = []
        for stage in self.stages:
            events = stage.feed(events, self.t)
        return events

    def cancel(self, t: float) -> list[TouchEvent]:
        """The source went away (unplug, read error): forget every touch, emit one cancel."""
        for stage in (self.continuity, *self.stages):
            stage.reset()
        if t > self.t and math.isfinite(t):
            self.t = t
        return [TouchEvent(self.t, 0, CANCEL, 0.0, 0.0)]

    def stats(self) -> PipelineStats:
        return PipelineStats(self.continuity.dropped, self.continuity.swaps, self.ghosts.ghosts,
                             self.retain.retained, self.dejitter.suppressed)
