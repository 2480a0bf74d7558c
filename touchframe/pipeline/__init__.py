"""The input pipeline: raw contact samples in, clean touch events out.

    Contact ──► Continuity ──► Ghosts ──► Retain (+ taps) ──► Dejitter ──► TouchEvent

Each stage is a small object with ``feed(events, t) -> events``: it first releases whatever
its own deadlines (≤ each event's time, then ≤ ``t``) produce, then handles the events, so
output stays in time order and a replay never sleeps.  ``Pipeline.tick(t)`` advances the
clock with no new sample (a device calls it from its poll loop; a replay calls it at the end).
"""

from touchframe.pipeline.chain import Pipeline

__all__ = ["Pipeline"]
