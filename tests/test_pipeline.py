"""The input pipeline, one debounce case per test, each drawn as a timeline in its docstring.

Timelines: time runs right; ``D`` down, ``M`` move, ``U`` up; ``raw`` is what the device
sends (device ids), ``out`` what the pipeline emits (track ids).  Unless a test says
otherwise the surface is 1000 x 1000 mm, so 0.001 in normalized coordinates is 1 mm, and the
settings are the defaults: retain 120 ms / 25 mm, tap hold 30 ms, ghost hold 30 ms,
tap <= 250 ms and <= 8 mm, double-tap gap <= 350 ms and <= 30 mm, jitter 1 mm.

Every test replays samples through ``Pipeline`` with an explicit clock, ends with a ``tick``
far in the future, and compares the *whole* output (nothing extra may come out).
"""

from __future__ import annotations

import io
import itertools
import json
import math
from collections.abc import Iterable, Sequence

import pytest
from hypothesis import given
from hypothesis import settings as hsettings
from hypothesis import strategies as st

from touchframe.events import CANCEL, DOUBLE_TAP, DOWN, MOVE, TAP, UP, Contact, TouchEvent
from touchframe.pipeline import Pipeline
from touchframe.settings import Settings
from touchframe.touch_surface import Surface
from touchframe.touchlog import make_header, parse_touchlog

S = Settings()
SQUARE = Surface(1000, 1000, 1000.0, 1000.0)  # 0.001 = 1 mm on both axes
EPS = 1e-9


def C(t: float, ident: int, kind: str, x: float, y: float = 0.5) -> Contact:
    return Contact(t, ident, kind, x, y)


def snippet(text: str, surface: Surface = SQUARE) -> tuple[Contact, ...]:
    """Contacts from a few .jsonl event lines (the header is made for ``surface``)."""
    lines = [json.dumps(make_header(surface))]
    lines += [line.strip() for line in text.strip().splitlines()]
    return parse_touchlog(io.StringIO("\n".join(lines) + "\n"), "snippet").contacts


def assert_ordered(events: Sequence[TouchEvent]) -> None:
    times = [e.t for e in events]
    assert times == sorted(times), f"output not in time order: {times}"


def run(contacts: Iterable[Contact], *, surface: Surface = SQUARE, settings: Settings = S,
        max_contacts: int | None = None, end: float | None = None,
        pipeline: Pipeline | None = None) -> list[TouchEvent]:
    p = pipeline if pipeline is not None else Pipeline(settings, surface, max_contacts)
    out: list[TouchEvent] = []
    last = 0.0
    for c in contacts:
        out += p.push(c)
        last = max(last, c.t)
    out += p.tick(last + 10.0 if end is None else end)
    assert_ordered(out)
    return out


def assert_events(actual: Sequence[TouchEvent], expected: Sequence[tuple]) -> None:
    """Exact sequence: same types and ids in the same order, t/x/y within 1e-9."""
    def show(events):
        return "\n".join(f"  {e[0]:.6f} {e[2]:<10} id={e[1]} ({e[3]:.6f}, {e[4]:.6f})"
                         for e in events)
    message = f"\nactual:\n{show(actual)}\nexpected:\n{show(expected)}"
    assert len(actual) == len(expected), message
    for a, e in zip(actual, expected, strict=True):
        t, ident, kind, x, y = e
        assert (a.type, a.id) == (kind, ident), message
        assert abs(a.t - t) <= EPS and abs(a.x - x) <= EPS and abs(a.y - y) <= EPS, message


def kinds(events: Sequence[TouchEvent]) -> list[str]:
    return [e.type for e in events]


# --------------------------------------------------------------------------- retain-touch

def test_accidental_40ms_lift_mid_drag_is_bridged():
    """A drag loses contact for 40 ms and comes back 5 mm further on.

        t (ms)    0     100    200 ┆40┆ 240    340   440          560
        raw id1   D─────M──────U        D──────M─────U
        out  1    D─────M────────────── M──────M──────────────────U   (one touch, no up/down)
    """
    contacts = snippet("""
        {"t": 0.00, "id": 1, "type": "down", "x": 0.400, "y": 0.5}
        {"t": 0.10, "id": 1, "type": "move", "x": 0.450, "y": 0.5}
        {"t": 0.20, "id": 1, "type": "up",   "x": 0.450, "y": 0.5}
        {"t": 0.24, "id": 1, "type": "down", "x": 0.455, "y": 0.5}
        {"t": 0.34, "id": 1, "type": "move", "x": 0.500, "y": 0.5}
        {"t": 0.44, "id": 1, "type": "up",   "x": 0.500, "y": 0.5}
    """)
    p = Pipeline(S, SQUARE)
    out = run(contacts, pipeline=p)
    assert_events(out, [(0.00, 1, DOWN, 0.400, 0.5),
                        (0.10, 1, MOVE, 0.450, 0.5),
                        (0.24, 1, MOVE, 0.455, 0.5),
                        (0.34, 1, MOVE, 0.500, 0.5),
                        (0.44 + S.retain_s, 1, UP, 0.500, 0.5)])
    assert p.stats().retained_lifts == 1


def test_renumbered_retouch_is_bridged_too():
    """Same as above, but the device gives the re-touch a new id (3): still one touch.

        raw id1   D─────M──────U
        raw id3                     D──────M─────U
        out  1    D─────M────────── M──────M──────────────U
    """
    out = run([C(0.00, 1, DOWN, 0.400), C(0.10, 1, MOVE, 0.450), C(0.20, 1, UP, 0.450),
               C(0.24, 3, DOWN, 0.455), C(0.34, 3, MOVE, 0.500), C(0.44, 3, UP, 0.500)])
    assert_events(out, [(0.00, 1, DOWN, 0.400, 0.5), (0.10, 1, MOVE, 0.450, 0.5),
                        (0.24, 1, MOVE, 0.455, 0.5), (0.34, 1, MOVE, 0.500, 0.5),
                        (0.56, 1, UP, 0.500, 0.5)])


@pytest.mark.parametrize("retain_s", [0.12, 0.05, 0.2])
def test_real_release_ends_the_touch_exactly_retain_s_after_the_lift(retain_s):
    """A drag that really ends: its up comes retain_s after the lift, at the lift point.

        t (ms)    0     100    200             200 + retain_s
        raw id1   D─────M──────U
        out  1    D─────M──────────────────────U
    """
    settings = Settings(retain_s=retain_s)
    p = Pipeline(settings, SQUARE)
    out = []
    for c in [C(0.00, 1, DOWN, 0.40), C(0.10, 1, MOVE, 0.45), C(0.20, 1, UP, 0.45)]:
        out += p.push(c)
    assert_events(out, [(0.00, 1, DOWN, 0.40, 0.5), (0.10, 1, MOVE, 0.45, 0.5)])
    assert p.tick(0.20 + retain_s - 1e-6) == []
    assert_events(p.tick(0.20 + retain_s + 1e-6), [(0.20 + retain_s, 1, UP, 0.45, 0.5)])
    assert p.tick(100.0) == []


def test_lift_longer_than_retain_s_ends_the_touch():
    """The finger comes back at the same place, but 150 ms later (> retain_s = 120 ms).

        t (ms)    0     100    200       320 350    450
        raw id1   D─────M──────U             D──────U
        out  1    D─────M────────────────U
        out  2                               D──────────────U
    """
    out = run([C(0.00, 1, DOWN, 0.40), C(0.10, 1, MOVE, 0.45), C(0.20, 1, UP, 0.45),
               C(0.35, 1, DOWN, 0.455), C(0.45, 1, MOVE, 0.50), C(0.55, 1, UP, 0.50)])
    assert_events(out, [(0.00, 1, DOWN, 0.400, 0.5), (0.10, 1, MOVE, 0.450, 0.5),
                        (0.32, 1, UP, 0.450, 0.5),
                        (0.35, 2, DOWN, 0.455, 0.5), (0.45, 2, MOVE, 0.500, 0.5),
                        (0.67, 2, UP, 0.500, 0.5)])


def test_retouch_too_far_away_is_a_new_touch():
    """Back after 40 ms, but 30 mm away (> retain_mm = 25 mm): a new touch.  With no other
    finger down, the held touch ends right there (before the new down), so the two never
    overlap and the new one is a fresh first touch, not a second finger.

        t (ms)    0     100    200 240        400
        raw id1   D─────M──────U   D──────────M──U
        out  1    D─────M──────────U                      (ended at the new touch)
        out  2                     D──────────M──────────────U
    """
    out = run([C(0.00, 1, DOWN, 0.40), C(0.10, 1, MOVE, 0.45), C(0.20, 1, UP, 0.45),
               C(0.24, 1, DOWN, 0.48), C(0.40, 1, MOVE, 0.55), C(0.40, 1, UP, 0.55)])
    assert_events(out, [(0.00, 1, DOWN, 0.40, 0.5), (0.10, 1, MOVE, 0.45, 0.5),
                        (0.24, 1, UP, 0.45, 0.5), (0.24, 2, DOWN, 0.48, 0.5),
                        (0.40, 2, MOVE, 0.55, 0.5), (0.52, 2, UP, 0.55, 0.5)])


def test_retouch_exactly_at_the_retain_deadline_is_a_new_touch():
    """'A lift shorter than the retain time': a gap of exactly retain_s is not bridged."""
    out = run([C(0.00, 1, DOWN, 0.40), C(0.10, 1, MOVE, 0.45), C(0.20, 1, UP, 0.45),
               C(0.20 + S.retain_s, 1, DOWN, 0.455), C(0.70, 1, UP, 0.455)])
    assert kinds(out) == [DOWN, MOVE, UP, DOWN, UP]
    assert out[2].t == pytest.approx(0.20 + S.retain_s, abs=EPS)
    assert [e.id for e in out] == [1, 1, 1, 2, 2]


# --------------------------------------------------------------------------- taps

def test_tap_is_up_after_tap_gap_then_tap():
    """Short (100 ms) and still: the up is held only tap_gap_s (30 ms), then a tap.

        t (ms)    0      100   130
        raw id1   D──────U
        out  1    D────────────U + tap
    """
    contacts = snippet("""
        {"t": 0.0, "id": 1, "type": "down", "x": 0.5, "y": 0.5}
        {"t": 0.1, "id": 1, "type": "up",   "x": 0.5, "y": 0.5}
    """)
    p = Pipeline(S, SQUARE)
    assert_events(p.push(contacts[0]), [(0.0, 1, DOWN, 0.5, 0.5)])
    assert p.push(contacts[1]) == []
    assert p.tick(0.1 + S.tap_gap_s - 1e-6) == []
    assert_events(p.tick(0.2), [(0.13, 1, UP, 0.5, 0.5), (0.13, 1, TAP, 0.5, 0.5)])
    assert p.tick(10.0) == []


def test_tap_with_a_little_motion_is_still_a_tap_at_its_lift_point():
    """3 mm of wobble (< tap_max_mm = 8 mm) does not spoil a tap."""
    out = run([C(0.0, 1, DOWN, 0.500), C(0.05, 1, MOVE, 0.503), C(0.1, 1, UP, 0.503)])
    assert_events(out, [(0.0, 1, DOWN, 0.500, 0.5), (0.05, 1, MOVE, 0.503, 0.5),
                        (0.13, 1, UP, 0.503, 0.5), (0.13, 1, TAP, 0.503, 0.5)])


@pytest.mark.parametrize("case", ["too long", "moved"])
def test_touch_that_is_not_short_and_still_is_no_tap(case):
    """Held 300 ms (> tap_max_s) or moved 10 mm (> tap_max_mm): no tap, up after retain_s."""
    if case == "too long":
        contacts = [C(0.0, 1, DOWN, 0.5), C(0.3, 1, UP, 0.5)]
        expected = [(0.0, 1, DOWN, 0.5, 0.5), (0.42, 1, UP, 0.5, 0.5)]
    else:
        contacts = [C(0.0, 1, DOWN, 0.5), C(0.05, 1, MOVE, 0.51), C(0.1, 1, UP, 0.51)]
        expected = [(0.0, 1, DOWN, 0.5, 0.5), (0.05, 1, MOVE, 0.51, 0.5),
                    (0.22, 1, UP, 0.51, 0.5)]
    assert_events(run(contacts), expected)


@pytest.mark.parametrize("gap", [0.08, 0.2])
def test_double_tap_is_reported_at_the_second_release(gap):
    """Two taps, gap ms apart, 5 mm apart.  The gap is shorter than retain_s for 80 ms, yet
    retain-touch must not merge them: a tap-like touch is held only tap_gap_s.

        t (ms)    0      100 130  100+gap   200+gap  230+gap
        raw id1   D──────U
        raw id1                   D─────────U
        out  1    D──────────U + tap
        out  2                    D──────────────────U + double_tap
    """
    t2 = 0.1 + gap
    out = run([C(0.0, 1, DOWN, 0.500), C(0.1, 1, UP, 0.500),
               C(t2, 1, DOWN, 0.505), C(t2 + 0.1, 1, UP, 0.505)])
    assert_events(out, [(0.0, 1, DOWN, 0.500, 0.5), (0.13, 1, UP, 0.500, 0.5),
                        (0.13, 1, TAP, 0.500, 0.5),
                        (t2, 2, DOWN, 0.505, 0.5), (t2 + 0.13, 2, UP, 0.505, 0.5),
                        (t2 + 0.13, 2, DOUBLE_TAP, 0.505, 0.5)])


@pytest.mark.parametrize("case", ["too far apart", "too slow"])
def test_two_taps_too_far_apart_or_too_slow_are_two_taps(case):
    """40 mm apart (> double_tap_mm = 30) or 400 ms gap (> double_tap_gap_s = 350): two taps.

        raw id1   D──U             D──U
        out       D──────U+tap     D──────U+tap
    """
    x2, t2 = (0.54, 0.2) if case == "too far apart" else (0.5, 0.5)
    out = run([C(0.0, 1, DOWN, 0.5), C(0.1, 1, UP, 0.5),
               C(t2, 1, DOWN, x2), C(t2 + 0.1, 1, UP, x2)])
    assert_events(out, [(0.0, 1, DOWN, 0.5, 0.5), (0.13, 1, UP, 0.5, 0.5),
                        (0.13, 1, TAP, 0.5, 0.5),
                        (t2, 2, DOWN, x2, 0.5), (t2 + 0.13, 2, UP, x2, 0.5),
                        (t2 + 0.13, 2, TAP, x2, 0.5)])


def test_triple_tap_is_one_double_tap_then_a_tap():
    """The double tap consumes the first tap; a third tap starts afresh."""
    taps = []
    for n in range(3):
        t = 0.2 * n
        taps += [C(t, 1, DOWN, 0.5), C(t + 0.05, 1, UP, 0.5)]
    assert kinds(run(taps)) == [DOWN, UP, TAP, DOWN, UP, DOUBLE_TAP, DOWN, UP, TAP]


def test_tap_while_another_finger_is_down_is_not_a_tap():
    """Finger A rests; finger B taps elsewhere (100 ms, still).  B is no tap.

        t (ms)    0        500 530 600 630           1000       1120
        raw id1   D─────────────────────────────────U
        raw id2            D───────U
        out  1    D─────────────────────────────────────────────U
        out  2                 D───────U                           (ghost hold, then no tap)
    """
    out = run([C(0.0, 1, DOWN, 0.2), C(0.5, 2, DOWN, 0.7), C(0.6, 2, UP, 0.7),
               C(1.0, 1, UP, 0.2)])
    assert_events(out, [(0.0, 1, DOWN, 0.2, 0.5), (0.53, 2, DOWN, 0.7, 0.5),
                        (0.63, 2, UP, 0.7, 0.5), (1.12, 1, UP, 0.2, 0.5)])


def test_tap_by_the_first_finger_while_a_second_comes_down_is_not_a_tap():
    """A is short and still, but B touched while A was down: A is part of a two-finger act."""
    out = run([C(0.0, 1, DOWN, 0.2), C(0.02, 2, DOWN, 0.7), C(0.1, 1, UP, 0.2),
               C(0.6, 2, UP, 0.7)])
    assert TAP not in kinds(out) and DOUBLE_TAP not in kinds(out)
    assert_events(out, [(0.0, 1, DOWN, 0.2, 0.5), (0.05, 2, DOWN, 0.7, 0.5),
                        (0.13, 1, UP, 0.2, 0.5), (0.72, 2, UP, 0.7, 0.5)])


def test_tap_swipe_tap_is_not_a_double_tap():
    """A swipe between two taps breaks the double tap: only *consecutive* taps pair up.

        t (ms)    0  80        150 200     320 380 420
        raw       D──U         D─M─U           D───U         (taps at the same place)
        out       D─────U+tap  D─M─────────U   D──────U+tap   (no double_tap)
    """
    out = run([C(0.0, 1, DOWN, 0.5), C(0.08, 1, UP, 0.5),
               C(0.15, 1, DOWN, 0.30, 0.3), C(0.2, 1, MOVE, 0.32, 0.3), C(0.2, 1, UP, 0.32, 0.3),
               C(0.38, 1, DOWN, 0.5), C(0.42, 1, UP, 0.5)])
    assert_events(out, [(0.0, 1, DOWN, 0.5, 0.5), (0.11, 1, UP, 0.5, 0.5),
                        (0.11, 1, TAP, 0.5, 0.5),
                        (0.15, 2, DOWN, 0.30, 0.3), (0.2, 2, MOVE, 0.32, 0.3),
                        (0.32, 2, UP, 0.32, 0.3),
                        (0.38, 3, DOWN, 0.5, 0.5), (0.45, 3, UP, 0.5, 0.5),
                        (0.45, 3, TAP, 0.5, 0.5)])


# --------------------------------------------------------------------------- continuity

def test_id_swap_of_a_two_camera_board_keeps_tracks_continuous():
    """Two fingers 400 mm apart move right 2 mm per frame; at 50 ms the board swaps their ids.

        t (ms)       0      40     50     60     70
        raw id1      A      A      B*     B      U        (* swapped)
        raw id2      B      B      A*     A      U
        out  1       A─────A──────A──────A─────────U     (A: 300, 302, 304, 306 mm)
        out  2          B(30)─B───B──────B─────────U     (B: 700, 702, 704, 706 mm)
    """
    raw = [C(0.00, 1, DOWN, 0.300), C(0.00, 2, DOWN, 0.700),
           C(0.04, 1, MOVE, 0.302), C(0.04, 2, MOVE, 0.702),
           C(0.05, 1, MOVE, 0.704), C(0.05, 2, MOVE, 0.304),
           C(0.06, 1, MOVE, 0.706), C(0.06, 2, MOVE, 0.306),
           C(0.07, 1, UP, 0.706), C(0.07, 2, UP, 0.306)]
    p = Pipeline(S, SQUARE)
    out = run(raw, pipeline=p)
    assert_events(out, [(0.00, 1, DOWN, 0.300, 0.5), (0.03, 2, DOWN, 0.700, 0.5),
                        (0.04, 1, MOVE, 0.302, 0.5), (0.04, 2, MOVE, 0.702, 0.5),
                        (0.05, 2, MOVE, 0.704, 0.5), (0.05, 1, MOVE, 0.304, 0.5),
                        (0.06, 2, MOVE, 0.706, 0.5), (0.06, 1, MOVE, 0.306, 0.5),
                        (0.10, 2, UP, 0.706, 0.5), (0.10, 1, UP, 0.306, 0.5)])
    assert p.stats().id_swaps == 1
    for track in (1, 2):
        xs = [e.x for e in out if e.id == track]
        assert max(abs(b - a) for a, b in itertools.pairwise(xs)) < 0.003


def test_move_for_unknown_id_is_an_implicit_down():
    """A lost ``down``: the first sample of id 7 is a move.

        raw id7   M──────M──U
        out  1    D──────M──────U
    """
    out = run([C(0.0, 7, MOVE, 0.5), C(0.5, 7, MOVE, 0.6), C(0.5, 7, UP, 0.6)])
    assert_events(out, [(0.0, 1, DOWN, 0.5, 0.5), (0.5, 1, MOVE, 0.6, 0.5),
                        (0.62, 1, UP, 0.6, 0.5)])


def test_duplicate_down_is_a_move():
    """A lost ``up`` then ``down`` of the same id: one touch, the second down is a move.

        raw id7   D──────D──U
        out  1    D──────M──────U
    """
    out = run([C(0.0, 7, DOWN, 0.5), C(0.5, 7, DOWN, 0.6), C(0.5, 7, UP, 0.6)])
    assert_events(out, [(0.0, 1, DOWN, 0.5, 0.5), (0.5, 1, MOVE, 0.6, 0.5),
                        (0.62, 1, UP, 0.6, 0.5)])


def test_up_for_unknown_id_is_dropped():
    """raw: U(id 9) alone, then U(id 9) while id 1 is down -> nothing for id 9."""
    p = Pipeline(S, SQUARE)
    assert p.push(C(0.0, 9, UP, 0.5)) == []
    assert p.tick(5.0) == []
    out = run([C(6.0, 1, DOWN, 0.2), C(6.1, 9, UP, 0.5), C(6.5, 1, UP, 0.2)], pipeline=p)
    assert_events(out, [(6.0, 1, DOWN, 0.2, 0.5), (6.62, 1, UP, 0.2, 0.5)])


def test_up_away_from_the_last_sample_moves_there_first():
    """The lift point is where the finger last was: a move to it precedes the up."""
    out = run([C(0.0, 1, DOWN, 0.4), C(0.3, 1, UP, 0.45)])
    assert_events(out, [(0.0, 1, DOWN, 0.4, 0.5), (0.3, 1, MOVE, 0.45, 0.5),
                        (0.42, 1, UP, 0.45, 0.5)])


# --------------------------------------------------------------------------- ghosts

def test_third_contact_beyond_max_contacts_is_dropped_entirely():
    """max_contacts = 2: a third contact and all its samples vanish.

        t (ms)    0   30   100  200  300  500           620
        raw id1   D────────────────────────U
        raw id2   D────────────────────────U
        raw id3             D────M────U                       (ghost)
        out  1    D───────────────────────────────────U
        out  2        D───────────────────────────────U
    """
    raw = [C(0.0, 1, DOWN, 0.2), C(0.0, 2, DOWN, 0.8), C(0.1, 3, DOWN, 0.5, 0.2),
           C(0.2, 3, MOVE, 0.55, 0.2), C(0.3, 3, UP, 0.55, 0.2),
           C(0.5, 1, UP, 0.2), C(0.5, 2, UP, 0.8)]
    p = Pipeline(S, SQUARE)
    out = run(raw, pipeline=p)
    assert_events(out, [(0.0, 1, DOWN, 0.2, 0.5), (0.03, 2, DOWN, 0.8, 0.5),
                        (0.62, 1, UP, 0.2, 0.5), (0.62, 2, UP, 0.8, 0.5)])
    assert p.stats().ghosts == 1
    # the same log on a three-contact device keeps the third contact
    out3 = run(raw, max_contacts=3)
    assert {e.id for e in out3} == {1, 2, 3}
    assert_events([e for e in out3 if e.id == 3],
                  [(0.13, 3, DOWN, 0.5, 0.2), (0.2, 3, MOVE, 0.55, 0.2),
                   (0.42, 3, UP, 0.55, 0.2)])


def test_brief_second_contact_while_one_is_down_is_dropped():
    """A 20 ms contact (< ghost_s = 30 ms) while A is down is a ghost.

        t (ms)    0    100 120            500      620
        raw id1   D──────────────────────U
        raw id2        D───U                              (ghost)
        out  1    D──────────────────────────────U
    """
    p = Pipeline(S, SQUARE)
    out = run([C(0.0, 1, DOWN, 0.2), C(0.1, 2, DOWN, 0.8), C(0.11, 2, MOVE, 0.81),
               C(0.12, 2, UP, 0.81), C(0.5, 1, UP, 0.2)], pipeline=p)
    assert_events(out, [(0.0, 1, DOWN, 0.2, 0.5), (0.62, 1, UP, 0.2, 0.5)])
    assert p.stats().ghosts == 1


def test_real_second_finger_is_announced_ghost_s_after_its_down_at_its_first_position():
    """B lives past ghost_s: its down comes at t_down + ghost_s, at the first position, then
    one move to where it is by then.

        t (ms)    0    100 110 120 130        300            500   620
        raw id1   D───────────────────────────────────────────U
        raw id2        D───M───M──────────────U
        out  1    D─────────────────────────────────────────────────U
        out  2                     D+M────────────────U
    """
    p = Pipeline(S, SQUARE)
    out = []
    for c in [C(0.0, 1, DOWN, 0.2), C(0.1, 2, DOWN, 0.70), C(0.11, 2, MOVE, 0.71),
              C(0.12, 2, MOVE, 0.72)]:
        out += p.push(c)
    assert_events(out, [(0.0, 1, DOWN, 0.2, 0.5)])
    assert p.tick(0.1 + S.ghost_s - 1e-6) == []
    released = p.tick(0.1 + S.ghost_s)
    assert_events(released, [(0.1 + S.ghost_s, 2, DOWN, 0.70, 0.5),
                             (0.1 + S.ghost_s, 2, MOVE, 0.72, 0.5)])
    rest = run([C(0.3, 2, UP, 0.72), C(0.5, 1, UP, 0.2)], pipeline=p)
    assert_events(rest, [(0.42, 2, UP, 0.72, 0.5), (0.62, 1, UP, 0.2, 0.5)])


def test_two_fingers_in_the_same_frame_second_waits_ghost_s():
    """Both down at t = 0: the first is not delayed, the second is announced at 30 ms."""
    p = Pipeline(S, SQUARE)
    assert_events(p.push(C(0.0, 1, DOWN, 0.2)), [(0.0, 1, DOWN, 0.2, 0.5)])
    assert p.push(C(0.0, 2, DOWN, 0.8)) == []
    assert_events(p.tick(0.05), [(0.03, 2, DOWN, 0.8, 0.5)])


def test_holding_says_while_a_contact_waits_in_the_ghost_filter():
    """``holding`` (what the gesture machine is told): from a held contact's down until its
    down is released, or until it lifts as a ghost; never for a first touch."""
    p = Pipeline(S, SQUARE)
    p.push(C(0.0, 1, DOWN, 0.2))
    assert not p.holding
    p.push(C(0.1, 2, DOWN, 0.8))
    assert p.holding
    p.push(C(0.12, 2, UP, 0.8))  # 20 ms: a ghost
    assert not p.holding
    p.push(C(0.2, 3, DOWN, 0.7))
    assert p.holding
    assert_events(p.push(C(0.23, 1, MOVE, 0.25)), [(0.23, 3, DOWN, 0.7, 0.5),
                                                   (0.23, 1, MOVE, 0.25, 0.5)])
    assert not p.holding


@pytest.mark.parametrize("ghost_s", [0.03, 1.0])
def test_first_touch_is_never_delayed(ghost_s):
    """A single touch cannot have a ghost: its down leaves in the same push, whatever ghost_s."""
    p = Pipeline(Settings(ghost_s=ghost_s), SQUARE)
    assert_events(p.push(C(0.25, 4, DOWN, 0.3, 0.6)), [(0.25, 1, DOWN, 0.3, 0.6)])
    assert_events(p.push(C(0.26, 4, MOVE, 0.35, 0.6)), [(0.26, 1, MOVE, 0.35, 0.6)])


def test_retouch_near_a_recent_lift_while_another_finger_is_down_is_not_delayed():
    """Two-finger gesture; B lifts accidentally for 40 ms.  Its re-touch is not held back by
    the ghost rule (that would cost 30 ms of the retain window): it continues B at once.

        t (ms)    0    100 130      300 ┆40┆ 340  400  500     600  620 720
        raw id1   D─────────────────────────────────────────────U
        raw id2        D────────────M─U     D────M────U
        out  1    D───────────────────────────────────────────────────────U
        out  2             D────────M────── M────M─────────────────U
    """
    out = run([C(0.0, 1, DOWN, 0.2), C(0.1, 2, DOWN, 0.60), C(0.3, 2, MOVE, 0.65),
               C(0.3, 2, UP, 0.65), C(0.34, 2, DOWN, 0.652), C(0.4, 2, MOVE, 0.70),
               C(0.5, 2, UP, 0.70), C(0.6, 1, UP, 0.2)])
    assert_events(out, [(0.0, 1, DOWN, 0.2, 0.5), (0.13, 2, DOWN, 0.60, 0.5),
                        (0.3, 2, MOVE, 0.65, 0.5), (0.34, 2, MOVE, 0.652, 0.5),
                        (0.4, 2, MOVE, 0.70, 0.5), (0.62, 2, UP, 0.70, 0.5),
                        (0.72, 1, UP, 0.2, 0.5)])


# --------------------------------------------------------------------------- dejitter

def test_dejitter_suppresses_small_moves_and_reports_up_at_last_passed_position():
    """Moves within 1 mm of the last *passed* position are dropped; the up is reported there.

        x (mm)    500  500.5  500.9  501.5  502.0  502.4 | up at 502.4
        out       D    -      -      M      -      -     | U at 501.5
    """
    p = Pipeline(S, SQUARE)
    out = run([C(0.0, 1, DOWN, 0.5), C(0.1, 1, MOVE, 0.5005), C(0.2, 1, MOVE, 0.5009),
               C(0.3, 1, MOVE, 0.5015), C(0.4, 1, MOVE, 0.5020), C(0.5, 1, MOVE, 0.5024),
               C(0.5, 1, UP, 0.5024)], pipeline=p)
    assert_events(out, [(0.0, 1, DOWN, 0.5, 0.5), (0.3, 1, MOVE, 0.5015, 0.5),
                        (0.62, 1, UP, 0.5015, 0.5)])
    assert p.stats().jitter_moves == 4


def test_dejitter_measures_distance_not_per_axis():
    """0.8 mm in x and 0.8 mm in y is 1.13 mm: passed."""
    out = run([C(0.0, 1, DOWN, 0.5, 0.5), C(0.1, 1, MOVE, 0.5008, 0.5008),
               C(0.5, 1, UP, 0.5008, 0.5008)])
    assert_events(out, [(0.0, 1, DOWN, 0.5, 0.5), (0.1, 1, MOVE, 0.5008, 0.5008),
                        (0.62, 1, UP, 0.5008, 0.5008)])


# --------------------------------------------------------------------------- bad samples

def test_slightly_out_of_range_positions_are_clamped():
    """Pushed directly (a log could not hold them): clamped to [0, 1]."""
    out = run([C(0.0, 1, DOWN, -0.01, 1.02), C(0.1, 1, MOVE, 1.5, -3.0),
               C(0.5, 1, UP, 1.0000001, -1e-12)])
    assert_events(out, [(0.0, 1, DOWN, 0.0, 1.0), (0.1, 1, MOVE, 1.0, 0.0),
                        (0.62, 1, UP, 1.0, 0.0)])


def test_nan_samples_are_dropped_and_counted():
    """NaN / inf positions and NaN times are dropped; the touch goes on undisturbed."""
    p = Pipeline(S, SQUARE)
    out = run([C(0.0, 1, DOWN, 0.4), C(0.1, 1, MOVE, math.nan), C(0.2, 1, MOVE, 0.5, math.inf),
               Contact(math.nan, 1, MOVE, 0.45, 0.5), C(0.3, 1, MOVE, 0.45),
               C(0.4, 1, UP, math.nan), C(0.5, 1, UP, 0.45)], pipeline=p)
    assert_events(out, [(0.0, 1, DOWN, 0.4, 0.5), (0.3, 1, MOVE, 0.45, 0.5),
                        (0.62, 1, UP, 0.45, 0.5)])
    assert p.stats().dropped_samples == 4


def test_nan_down_does_not_start_a_touch():
    p = Pipeline(S, SQUARE)
    assert p.push(C(0.0, 1, DOWN, math.nan)) == []
    assert_events(run([C(0.1, 1, MOVE, 0.5)], pipeline=p), [(0.1, 1, DOWN, 0.5, 0.5)])


def test_infinite_time_sample_is_dropped_without_breaking_the_clock():
    """A sample with t = inf is non-finite like any other and must be dropped *before* it can
    move the pipeline's clock; otherwise every later hold expires at once.  After it, an
    accidental 40 ms lift must still be bridged and output must stay in time order."""
    p = Pipeline(S, SQUARE)
    out = p.push(C(0.0, 1, DOWN, 0.40))
    out += p.push(Contact(math.inf, 1, MOVE, 0.41, 0.5))
    for c in [C(0.10, 1, MOVE, 0.45), C(0.20, 1, UP, 0.45), C(0.24, 1, DOWN, 0.455),
              C(0.44, 1, UP, 0.455)]:
        out += p.push(c)
    out += p.tick(10.0)
    assert_ordered(out)
    assert_events(out, [(0.00, 1, DOWN, 0.400, 0.5), (0.10, 1, MOVE, 0.450, 0.5),
                        (0.24, 1, MOVE, 0.455, 0.5), (0.56, 1, UP, 0.455, 0.5)])


def test_identical_timestamps():
    """Up and re-down in the same frame (t = 200 ms) is bridged; a down/move/up all at t = 1
    is a tap; two downs (and two ups) in one frame are two touches.

        t (ms)    0     100  200=200        300        420
        raw id1   D─────M────U D─────────────M──U
        out  1    D─────M────  M─────────────M──────────U
    """
    out = run([C(0.0, 1, DOWN, 0.40), C(0.1, 1, MOVE, 0.45), C(0.2, 1, UP, 0.45),
               C(0.2, 1, DOWN, 0.452), C(0.3, 1, MOVE, 0.5), C(0.3, 1, UP, 0.5)])
    assert_events(out, [(0.0, 1, DOWN, 0.40, 0.5), (0.1, 1, MOVE, 0.45, 0.5),
                        (0.2, 1, MOVE, 0.452, 0.5), (0.3, 1, MOVE, 0.5, 0.5),
                        (0.42, 1, UP, 0.5, 0.5)])
    same = run([C(1.0, 1, DOWN, 0.5), C(1.0, 1, MOVE, 0.5), C(1.0, 1, UP, 0.5)])
    assert_events(same, [(1.0, 1, DOWN, 0.5, 0.5), (1.03, 1, UP, 0.5, 0.5),
                         (1.03, 1, TAP, 0.5, 0.5)])
    two = run([C(0.0, 1, DOWN, 0.2), C(0.0, 2, DOWN, 0.8), C(0.5, 1, UP, 0.2),
               C(0.5, 2, UP, 0.8)])
    assert_events(two, [(0.0, 1, DOWN, 0.2, 0.5), (0.03, 2, DOWN, 0.8, 0.5),
                        (0.62, 1, UP, 0.2, 0.5), (0.62, 2, UP, 0.8, 0.5)])


# --------------------------------------------------------------------------- cancel

def test_cancel_resets_everything_and_emits_one_cancel():
    """Mid-gesture (A down, B pending as a possible ghost, A's lift held): the source goes away.

        t (ms)    0  10   40  100 200 250
        raw id1   D─────────M───U
        raw id2      D─────────────────
        cancel                         X   -> one cancel event, nothing else, ever
    """
    p = Pipeline(S, SQUARE)
    out = []
    for c in [C(0.0, 1, DOWN, 0.2), C(0.01, 2, DOWN, 0.8), C(0.1, 1, MOVE, 0.3),
              C(0.2, 1, UP, 0.3), C(0.22, 3, DOWN, 0.5, 0.2)]:
        out += p.push(c)
    assert kinds(out) == [DOWN, DOWN, MOVE]  # id 3 is still a possible ghost
    assert p.cancel(0.25) == [TouchEvent(0.25, 0, CANCEL, 0.0, 0.0)]
    assert p.tick(10.0) == []
    # device ids 2 and 3 were still down: after the cancel they are unknown, a move for one
    # of them starts a fresh touch with a fresh track id (never reused), without delay
    fresh = p.push(C(10.5, 2, MOVE, 0.6))
    assert_events(fresh, [(10.5, 4, DOWN, 0.6, 0.5)])
    assert p.push(C(10.6, 3, UP, 0.5, 0.2)) == []


def test_cancel_forgets_the_last_tap():
    """A tap, cancel, a tap: the second tap is a tap, not a double tap."""
    p = Pipeline(S, SQUARE)
    first = run([C(0.0, 1, DOWN, 0.5), C(0.05, 1, UP, 0.5)], pipeline=p, end=0.1)
    assert kinds(first) == [DOWN, UP, TAP]
    assert_events(p.cancel(0.12), [(0.12, 0, CANCEL, 0.0, 0.0)])
    again = run([C(0.2, 1, DOWN, 0.5), C(0.25, 1, UP, 0.5)], pipeline=p)
    assert kinds(again) == [DOWN, UP, TAP]


def test_cancel_is_stamped_no_earlier_than_the_clock():
    p = Pipeline(S, SQUARE)
    p.push(C(1.0, 1, DOWN, 0.5))
    assert p.cancel(0.5) == [TouchEvent(1.0, 0, CANCEL, 0.0, 0.0)]


# --------------------------------------------------------------------------- mm scaling

SMALL = Surface(1000, 1000, 500.0, 500.0)     # 0.02 normalized = 10 mm
LARGE = Surface(1000, 1000, 2000.0, 2000.0)   # 0.02 normalized = 40 mm


def test_retain_distance_scales_with_surface_size():
    """The same normalized re-touch offset (0.02) is 10 mm on a small screen (bridged) and
    40 mm on a wall (> retain_mm: a new touch)."""
    raw = [C(0.0, 1, DOWN, 0.30), C(0.1, 1, MOVE, 0.40), C(0.2, 1, UP, 0.40),
           C(0.24, 1, DOWN, 0.42), C(0.5, 1, UP, 0.42)]
    assert [e.id for e in run(raw, surface=SMALL)] == [1, 1, 1, 1]
    assert {e.id for e in run(raw, surface=LARGE)} == {1, 2}


def test_tap_and_jitter_distances_scale_with_surface_size():
    """A 0.01 wobble is 5 mm on the small screen (tap) but 20 mm on the wall (no tap); a
    0.001 move is 0.5 mm (jitter, dropped) vs 2 mm (passed)."""
    tap = [C(0.0, 1, DOWN, 0.5), C(0.05, 1, MOVE, 0.51), C(0.1, 1, UP, 0.51)]
    assert TAP in kinds(run(tap, surface=SMALL))
    assert TAP not in kinds(run(tap, surface=LARGE))
    jitter = [C(0.0, 1, DOWN, 0.5), C(0.1, 1, MOVE, 0.501), C(0.5, 1, UP, 0.501)]
    assert kinds(run(jitter, surface=SMALL)) == [DOWN, UP]
    assert kinds(run(jitter, surface=LARGE)) == [DOWN, MOVE, UP]


@pytest.mark.parametrize("surface", [Surface(1920, 1080), Surface(1080, 1920)],
                         ids=["landscape", "portrait"])
@pytest.mark.parametrize("axis", ["x", "y"])
def test_unknown_mm_uses_650mm_shorter_side(surface, axis):
    """No mm in the header: the shorter side is 650 mm and pixels are square, so a re-touch
    24 mm away (along either axis) is bridged and one 26 mm away is not."""
    w_mm, h_mm = S.resolve(surface).width_mm, S.resolve(surface).height_mm
    assert min(w_mm, h_mm) == pytest.approx(650.0)
    assert w_mm / h_mm == pytest.approx(surface.width_px / surface.height_px)

    def retouch(offset_mm: float) -> set[int]:
        dx = offset_mm / w_mm if axis == "x" else 0.0
        dy = offset_mm / h_mm if axis == "y" else 0.0
        raw = [C(0.0, 1, DOWN, 0.3, 0.3), C(0.1, 1, MOVE, 0.4, 0.4), C(0.2, 1, UP, 0.4, 0.4),
               C(0.24, 1, DOWN, 0.4 + dx, 0.4 + dy), C(0.5, 1, UP, 0.4 + dx, 0.4 + dy)]
        return {e.id for e in run(raw, surface=surface)}

    assert retouch(24.0) == {1}
    assert retouch(26.0) == {1, 2}


# --------------------------------------------------------------------------- property

_dt = st.sampled_from([0.0, 0.005, 0.02, 0.029, 0.03, 0.04, 0.1, 0.12, 0.2, 0.4]) | st.floats(0, 1)
_pos = st.sampled_from([0.0, 0.3, 0.301, 0.31, 0.33, 0.5, 0.7, 1.0]) | st.floats(0, 1)
_raw = st.tuples(_dt, st.integers(1, 4), st.sampled_from([DOWN, MOVE, UP]), _pos, _pos)


def check_stream(events: Sequence[TouchEvent], open_ids: set[int], seen: set[int],
                 last_t: float) -> float:
    """Invariants of the output, carried across calls; returns the last time seen."""
    previous = None
    for e in events:
        assert e.t >= last_t, f"time went backwards: {e}"
        last_t = e.t
        assert math.isfinite(e.x) and math.isfinite(e.y) and 0 <= e.x <= 1 and 0 <= e.y <= 1
        if e.type == DOWN:
            assert e.id not in seen, f"track id reused: {e}"
            seen.add(e.id)
            open_ids.add(e.id)
        elif e.type in (MOVE, UP):
            assert e.id in open_ids, f"{e.type} for a touch that is not down: {e}"
            if e.type == UP:
                open_ids.discard(e.id)
        elif e.type in (TAP, DOUBLE_TAP):
            assert previous is not None and previous.type == UP and previous.id == e.id
            assert previous.t == e.t
        else:
            pytest.fail(f"unexpected event {e}")
        previous = e
    return last_t


@hsettings(max_examples=300, deadline=None)
@given(st.lists(_raw, max_size=40), st.sampled_from([SQUARE, Surface(1920, 1080)]),
       st.sampled_from([None, 1, 3]))
def test_pipeline_invariants_for_arbitrary_valid_samples(raw, surface, max_contacts):
    """Any ordered stream (ids 1..4, any down/move/up order): never raises, output in time
    order, move/up only for touches that are down, tap right after its up; once every device
    contact has lifted, tick(t_last + 10) leaves no touch open."""
    p = Pipeline(S, surface, max_contacts)
    open_ids: set[int] = set()
    seen: set[int] = set()
    last_t = -math.inf
    t = 0.0
    device_down: set[int] = set()
    for dt, ident, kind, x, y in raw:
        t += dt
        last_t = check_stream(p.push(Contact(t, ident, kind, x, y)), open_ids, seen, last_t)
        if kind == UP:
            device_down.discard(ident)
        else:
            device_down.add(ident)
    for ident in sorted(device_down):  # lift whatever the stream left on the surface
        last_t = check_stream(p.push(Contact(t, ident, UP, 0.5, 0.5)), open_ids, seen, last_t)
    last_t = check_stream(p.tick(t + 10.0), open_ids, seen, last_t)
    assert open_ids == set()
    assert p.tick(t + 20.0) == []


@hsettings(max_examples=50, deadline=None)
@given(st.lists(_raw, max_size=30))
def test_pipeline_is_deterministic(raw):
    """The same samples give the same events, bit for bit."""
    contacts, t = [], 0.0
    for dt, ident, kind, x, y in raw:
        t += dt
        contacts.append(Contact(t, ident, kind, x, y))
    assert run(contacts) == run(contacts)
