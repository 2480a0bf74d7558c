"""Replaying a log is just another transport: samples come out by their own timestamps."""

from __future__ import annotations

import math

import pytest

from devices.logreplay import LogReplay
from touchframe.events import Contact
from touchframe.touch_surface import Surface
from touchframe.touchlog import make_header, write_touchlog


@pytest.fixture
def log_path(tmp_path):
    path = tmp_path / "three.jsonl"
    contacts = [Contact(0.0, 1, "down", 0.5, 0.5), Contact(0.010, 1, "move", 0.51, 0.5),
                Contact(0.020, 1, "move", 0.52, 0.5), Contact(0.500, 1, "up", 0.52, 0.5)]
    header = make_header(Surface(1920, 1080, 1150.0, 650.0),
                         device={"kind": "smartboard", "max_contacts": 2})
    write_touchlog(path, header, contacts)
    return path


def test_poll_returns_samples_up_to_the_given_time_once(log_path):
    source = LogReplay.from_path(log_path)
    source.start()
    assert [c.t for c in source.poll(0.0)] == [0.0]
    assert [c.t for c in source.poll(0.015)] == [0.010]
    assert source.poll(0.015) == []
    assert [c.type for c in source.poll(math.inf)] == ["move", "up"]
    assert source.finished
    assert source.duration == pytest.approx(0.5)
    assert source.max_contacts == 2
    assert source.surface.size_mm() == (1150.0, 650.0)


def test_start_rewinds_and_poll_needs_start(log_path):
    source = LogReplay.from_path(log_path)
    with pytest.raises(RuntimeError):
        source.poll()
    source.start()
    assert len(source.poll()) == 4
    source.start()
    assert len(source.poll()) == 4
