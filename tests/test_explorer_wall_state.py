"""The explorer's snapshot state at a shared wall is the wall's, not the last actor's.

Why it matters: the render thread draws a moving (cheap) frame and gives up a full-detail one
while the snapshot's state is not Idle; with the last actor's state, one person lifting a
finger made the frame full detail while another person's hand was still dragging."""

from __future__ import annotations

import pytest
from conftest import RECORDINGS

from touchframe.commands.explorer.loop import Driver
from touchframe.gestures.states import State
from touchframe.replay import Session
from touchframe.scene import Scene
from touchframe.settings import Settings
from touchframe.touchlog import read_touchlog


@pytest.mark.parametrize("name", ["people_hand_over", "people_pan_and_plane", "people_camera_conflict"])
def test_snapshot_is_idle_only_when_nobody_is_in_a_gesture(name: str) -> None:
    log = read_touchlog(RECORDINGS / f"{name}.jsonl")
    session = Session(Settings(), log.surface, Scene(aspect=log.surface.aspect), log.max_contacts,
                      collaborate=True)
    driver = Driver(session)
    last_actor_idle_others_busy = 0
    for c in log.contacts:
        driver.push([c])
        driver.advance(c.t)
        snap = driver.snapshot(c.t)
        assert session.crowd is not None
        busy = [p.machine.state for p in session.crowd.present.values() if p.machine.state is not State.Idle]
        assert (snap.state == State.Idle.value) == (not busy)
        if busy:
            assert snap.state in {s.value for s in busy}
        if session.machine.state is State.Idle and busy:
            last_actor_idle_others_busy += 1
    assert last_actor_idle_others_busy > 0  # the case the wall state is for happens in this log
