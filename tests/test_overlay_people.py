"""Several people's hints at once: each person's touch marks in their own pattern, a refused
gesture struck through, one person's hints as before, nothing of it in a print image.

Patterns are told apart by the ink along circles around a finger (``ring_stats``): a solid
ring is ink all round at its radius; dashes are runs of ~6 px; dots are shorter, sparser runs;
a double line leaves paper at its centre radius and ink either side; a hatched ring has ticks
crossing a circle just outside it.
"""

from __future__ import annotations

import dataclasses
import math

import numpy as np
import pytest
from conftest import RECORDINGS
from render_rig import gl_context
from test_overlay import BORDER, paint, view_of

from renderers.base import FrameState
from renderers.overlay.shapes import PATTERNS, TOUCH_MARK_PX, overlay_shapes, pattern_of
from touchframe.gestures.overlay import Overlay
from touchframe.replay import Session
from touchframe.scene import Scene
from touchframe.settings import Settings
from touchframe.touchlog import read_touchlog

CONFLICT = RECORDINGS / "people_camera_conflict.jsonl"
"""User 1 translates from the left edge; user 2's trackball (0.9-2.2 s) is refused: camera."""

gl = pytest.fixture(scope="module", name="gl")(gl_context)


def circle(ink: np.ndarray, centre: tuple[float, float], radius: float, n: int = 720) -> np.ndarray:
    a = np.linspace(0.0, 2.0 * math.pi, n, endpoint=False)
    x = (centre[0] + radius * np.cos(a)).astype(int)
    y = (centre[1] + radius * np.sin(a)).astype(int)
    return ink[y, x]


def runs(on: np.ndarray) -> list[int]:
    """Lengths of the runs of ink around a closed circle (samples)."""
    if on.all():
        return [len(on)]
    on = np.roll(on, -int(np.argmin(on))).astype(int)  # start on paper: no run split at 0
    edges = np.flatnonzero(np.diff(np.r_[0, on, 0]))
    return list(edges[1::2] - edges[::2])


def ring_stats(ink: np.ndarray, centre: tuple[float, float], r: float = TOUCH_MARK_PX) -> dict:
    """Ink fraction and run count on circles at the mark's radius, 1.75 px in and out (a double
    line's two lines) and 3 px out (a hatched ring's ticks)."""
    out = {}
    for name, radius in (("on", r), ("inner", r - 1.75), ("outer", r + 1.75), ("ticks", r + 3.0)):
        on = circle(ink, centre, radius)
        out[name] = (float(on.mean()), len(runs(on)) if on.any() else 0)
    return out


def pattern_seen(stats: dict) -> str:
    """The pattern a mark's ``ring_stats`` read as (``PATTERNS``), or ``?``."""
    (on, on_runs), (inner, _), (outer, _), (ticks, tick_runs) = (
        stats[k] for k in ("on", "inner", "outer", "ticks"))
    if on > 0.9:
        return "hatched" if tick_runs >= 12 and ticks > 0.1 else "solid" if ticks < 0.05 else "?"
    if on < 0.2 and inner > 0.8 and outer > 0.8:
        return "double"
    if 0.45 < on < 0.85 and 6 <= on_runs <= 12:
        return "dashed"
    if 0.15 < on <= 0.45 and on_runs >= 8:
        return "dotted"
    return "?"


def ink_of(image: np.ndarray) -> np.ndarray:
    return image.min(axis=2) < 128


def struck(ink: np.ndarray, centre: tuple[float, float]) -> float:
    """Ink fraction on both diagonals 4-9 px from the finger: a cross there strikes the mark
    (a plain mark leaves paper inside its ring; an edge icon beside it runs level)."""
    d = np.linspace(4.0, 9.0, 11) / math.sqrt(2.0)
    xs = np.concatenate([centre[0] + d, centre[0] - d, centre[0] + d, centre[0] - d]).astype(int)
    ys = np.concatenate([centre[1] + d, centre[1] - d, centre[1] - d, centre[1] + d]).astype(int)
    return float(ink[ys, xs].mean())


def replay_to(t: float, collaborate: bool = True) -> Session:
    log = read_touchlog(CONFLICT)
    session = Session(Settings(), log.surface, Scene(aspect=log.surface.aspect), log.max_contacts,
                      collaborate=collaborate)
    for c in log.contacts:
        if c.t > t:
            break
        session.push(c)
    session.tick(t)
    return session


# -- values -------------------------------------------------------------------------------------


def test_patterns_by_user_number_and_one_person_solid():
    assert [pattern_of(u) for u in range(1, 7)] == [*PATTERNS, "solid"]
    assert pattern_of(None) == "solid" and len(set(PATTERNS)) == 5


def test_the_session_gives_everyone_at_the_wall_with_their_fingers_and_refusal():
    during = replay_to(1.5).overlay()
    assert (during.user, during.state, during.refused) == (1, "Translate", None)
    assert [(o.user, o.state, o.refused) for o in during.others] == [(2, "Trackball", "camera")]
    assert during.fingers[0] == pytest.approx((0.0517, 0.512), abs=0.01)
    assert during.others[0].fingers[0] == pytest.approx((0.64, 0.5), abs=0.01)
    after = replay_to(2.4).overlay()  # every finger lifted: no marks, no refusal
    assert all(not p.fingers and p.refused is None for p in (after, *after.others))


def test_one_person_has_the_machines_own_hints():
    session = replay_to(1.5, collaborate=False)
    ov = session.overlay()
    assert ov == session.machine.overlay() and ov.user is None and ov.others == ()
    # fingers without a user draw nothing more: one person's overlay is what it always was
    plain = overlay_shapes(view_of(FrameState(overlay=ov)))
    marked = overlay_shapes(view_of(FrameState(overlay=ov._replace(fingers=((0.5, 0.5),)))))
    assert [s.points.tolist() for s in plain.strokes] == [s.points.tolist() for s in marked.strokes]
    assert len(plain.fills) == len(marked.fills)


# -- pixels -------------------------------------------------------------------------------------


@pytest.mark.gl
@pytest.mark.parametrize("user", [1, 2, 3, 4, 5, 6])
def test_each_persons_touch_mark_reads_as_their_pattern(gl, user):
    ov = Overlay("Trackball", BORDER, user=user, fingers=((0.5, 0.5),))
    image, _ = paint(gl, FrameState(overlay=ov))
    ink = ink_of(image)
    assert pattern_seen(ring_stats(ink, (100, 50))) == pattern_of(user)
    assert struck(ink, (100, 50)) == 0.0  # not refused: paper under the finger


@pytest.mark.gl
def test_two_people_from_a_shared_log_differ_and_the_refused_one_is_struck(gl):
    ov = replay_to(1.5).overlay()
    size = (400, 150)  # the wall's 4 x 1.5 m
    image, _ = paint(gl, FrameState(overlay=ov), size)
    ink = ink_of(image)
    first = (ov.fingers[0][0] * size[0], ov.fingers[0][1] * size[1])
    second = (ov.others[0].fingers[0][0] * size[0], ov.others[0].fingers[0][1] * size[1])
    assert ring_stats(ink, first)["on"][0] > 0.9  # user 1: solid (its edge icon is beside it)
    assert pattern_seen(ring_stats(ink, second)) == "dashed"  # user 2
    assert struck(ink, second) > 0.9 and struck(ink, first) == 0.0  # the refused trackball's cross


@pytest.mark.gl
def test_print_image_has_no_marks_the_window_frame_has_them():
    from touchframe.commands.explorer.frames import FrameMaker
    from touchframe.commands.explorer.loop import Driver
    from touchframe.data.from_toml import load_scene

    spec = load_scene("sample")
    bounds = spec.bounds(include_tractograms=False)
    log = read_touchlog(CONFLICT)
    session = Session(Settings(), log.surface, Scene(bounds=bounds, aspect=log.surface.aspect),
                      log.max_contacts, collaborate=True)
    driver = Driver(session)
    for c in log.contacts:
        if c.t > 1.5:
            break
        driver.push([c])
    driver.advance(1.5)
    snap = driver.snapshot(1.5)
    assert snap.overlay.others and snap.overlay.others[0].refused == "camera"
    maker = FrameMaker(spec, bounds, stages=(4,))
    maker.open()
    try:
        maker.prepare_next()
        size = (320, 120)
        frame = ink_of(maker.frame(snap, size))
        second = tuple(v * s for v, s in zip(snap.overlay.others[0].fingers[0], size, strict=True))
        assert pattern_seen(ring_stats(frame, second)) == "dashed" and struck(frame, second) > 0.9
        bare = dataclasses.replace(snap, overlay=Overlay("Idle", snap.overlay.border))
        assert np.array_equal(maker.print_image(snap, size, 1), maker.print_image(bare, size, 1))
    finally:
        maker.release()
