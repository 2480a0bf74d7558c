"""Several people at one wall (``touchframe.crowd``): who touched, one machine each, holds.

The shared-log checks replay each person's part alone and compare: a person's gesture on a
thing nobody else holds comes out exactly as alone, and a refused gesture changes nothing.
The random cases are made here (not shipped): people far apart on a large wall, each doing
one gesture at a random time.
"""

from __future__ import annotations

import random

import pytest

from touchframe.commands.people_args import log_collaborates
from touchframe.crowd import collaborates
from touchframe.events import Contact
from touchframe.replay import replay
from touchframe.settings import Settings
from touchframe.touch_surface import Surface

WALL = Surface(3840, 1440, 4000.0, 1500.0)
RATE = 200.0


def finger(ident: int, t0: float, path: list[tuple[float, float, float]], user: int | None = None
           ) -> list[Contact]:
    """Samples along ``path`` [(seconds, x_mm, y_mm), …], linear between its points."""
    out = []
    _, xa, ya = path[0]
    out.append(Contact(t0, ident, "down", xa / WALL.width_mm, ya / WALL.height_mm, user))
    t = t0
    for tb, xb, yb in path[1:]:
        n = max(1, round(tb * RATE))
        for k in range(1, n + 1):
            s = k / n
            t = round(t + 1 / RATE, 6)
            out.append(Contact(t, ident, "move", (xa + (xb - xa) * s) / WALL.width_mm,
                               (ya + (yb - ya) * s) / WALL.height_mm, user))
        xa, ya = xb, yb
    out.append(Contact(round(t + 1 / RATE, 6), ident, "up", xa / WALL.width_mm, ya / WALL.height_mm, user))
    return out


def merge(*parts: list[Contact]) -> list[Contact]:
    return sorted((c for p in parts for c in p), key=lambda c: c.t)


def run(contacts: list[Contact]):
    trace, final, _ = replay(contacts, WALL, collaborate=True)
    return trace, final


def paths(trace) -> dict[int, list[str]]:
    out: dict[int, list[str]] = {}
    for item in trace:
        if "to" in item:
            out.setdefault(item["user"], []).append(item["to"])
    return out


# -- gestures, each at a person's spot (x0 mm from the left) ------------------------------------
def pan(x0: float, t0: float, ident: int) -> list[Contact]:
    return finger(ident, t0, [(0, x0, 25), (0.2, x0, 25), (0.6, x0 + 10, 300), (0.1, x0 + 10, 300)])


def trackball(x0: float, t0: float, ident: int) -> list[Contact]:
    return finger(ident, t0, [(0, x0, 700), (0.1, x0, 700), (0.6, x0 + 200, 800)])


def plane(x0: float, t0: float, ident: int, dx: float = 120.0, dy: float = 5.0) -> list[Contact]:
    edge = finger(ident, t0, [(0, x0, 1475), (1.6, x0, 1475)])
    inside = finger(ident + 1, t0 + 0.3, [(0, x0 + 150, 900), (0.15, x0 + 150, 900),
                                          (0.6, x0 + 150 + dx, 900 + dy), (0.1, x0 + 150 + dx, 900 + dy)])
    return merge(edge, inside)


def test_two_people_far_apart_are_two_and_a_second_gesture_on_the_camera_is_refused():
    # (the second comes once the pan has decided: while one person alone holds an undecided
    # edge, a touch inside is theirs, a plane drag with arms spread)
    trace, final = run(merge(pan(300, 0.0, 1), trackball(2500, 0.4, 5)))
    assert paths(trace) == {1: ["Border", "Translate", "Idle"], 2: ["Trackball", "Idle"]}
    refused = [i for i in trace if "refused" in i]
    assert refused == [{**refused[0], "to": "Trackball", "refused": "camera", "held_by": 1, "user": 2}]
    assert not any(i.get("command") == "rotate" for i in trace)
    alone = run(pan(300, 0.0, 1))[1]
    assert final["camera"] == alone["camera"]
    assert final["users"] == [{"user": 1, "state": "Idle", "selection_mode": False},
                              {"user": 2, "state": "Idle", "selection_mode": False}]


def test_two_hands_350_mm_apart_are_one_person():
    a = finger(1, 0.0, [(0, 1000, 700), (1.0, 1000, 700)])
    b = finger(2, 0.2, [(0, 1350, 700), (0.5, 1450, 750)])
    trace, final = run(merge(a, b))
    assert paths(trace) == {1: ["Trackball", "RST", "Trackball", "Idle"]}
    assert len(final["users"]) == 1


def test_one_person_on_the_frame_takes_a_touch_inside_at_any_distance():
    edge = finger(1, 0.0, [(0, 300, 1475), (1.5, 300, 1475)])
    inside = finger(2, 0.3, [(0, 1500, 700), (0.1, 1500, 700), (0.5, 1650, 705)])
    trace, final = run(merge(edge, inside))
    assert paths(trace)[1][:3] == ["Border", "PlaneChoose", "PlaneDrag"]
    assert len(final["users"]) == 1


def test_two_people_on_two_edges_are_two_gestures_one_person_on_two_is_invalid():
    trace, _ = run(merge(pan(300, 0.0, 1), pan(2500, 0.05, 5)))
    assert paths(trace) == {1: ["Border", "Translate", "Idle"], 2: ["Border", "Translate", "Idle"]}
    assert [i["user"] for i in trace if "refused" in i] == [2]  # the first to decide pans
    one = merge(finger(1, 0.0, [(0, 300, 25), (0.5, 300, 25)]),
                finger(2, 0.1, [(0, 25, 300), (0.3, 25, 300)]))
    assert "Invalid" in paths(run(one)[0])[1]


def test_a_double_tap_is_one_person_and_only_theirs_selection_mode():
    taps = merge(finger(1, 0.0, [(0, 500, 700), (0.09, 500, 700)]),
                 finger(2, 0.25, [(0, 503, 700), (0.09, 503, 700)]))
    other = trackball(3000, 0.0, 7)
    trace, final = run(merge(taps, other))
    assert [i["user"] for i in trace if i.get("command") == "toggle_selection"] == [1]
    modes = {u["user"]: u["selection_mode"] for u in final["users"]}
    assert modes == {1: True, 2: False}
    assert final["selection_mode"] is True


def test_lingering_a_person_comes_back_within_reach_and_time_else_is_new():
    first = pan(300, 0.0, 1)
    soon = pan(400, first[-1].t + 1.0, 2)
    late = pan(400, first[-1].t + 1.0 + Settings().linger_s + 2.0, 3)
    assert len(run(merge(first, soon))[1]["users"]) == 1
    assert len(run(merge(first, late))[1]["users"]) == 2


def test_device_identity_wins_over_reach():
    a = finger(1, 0.0, [(0, 1000, 700), (1.0, 1000, 700)], user=7)
    b = finger(2, 0.2, [(0, 1100, 700), (0.5, 1200, 750)], user=8)
    trace, final = run(merge(a, b))
    assert len(final["users"]) == 2
    assert any(i.get("refused") == "camera" for i in trace)


def test_a_hand_over_takes_the_camera_once_the_first_lifts():
    first = pan(300, 0.0, 1)
    second = pan(2500, first[-1].t + 0.2, 5)
    trace, _ = run(merge(first, second))
    assert not any("refused" in i for i in trace)
    assert paths(trace) == {1: ["Border", "Translate", "Idle"], 2: ["Border", "Translate", "Idle"]}


def _things(final: dict) -> dict[str, object]:
    return {"camera": final["camera"], **{f"plane {a}": v for a, v in final["planes"].items()}}


@pytest.mark.parametrize("seed", range(40))
def test_random_shared_logs_come_out_as_each_part_alone(seed):
    """Two or three people at random spots and times, each a pan, a trackball or a plane drag
    (their device says who touched: the geometry rules have their own tests): everything
    that moved is exactly as one person's part alone, what nobody moved is as it was."""
    rng = random.Random(seed)
    kinds = []
    spots = rng.sample([300.0, 1300.0, 2300.0, 3300.0], rng.choice((2, 3)))
    parts = []
    for n, x0 in enumerate(spots):
        kind = rng.choice(("pan", "trackball", "plane"))
        kinds.append(kind)
        t0 = round(rng.uniform(0.0, 1.2), 3)
        ident = 10 * n + 1
        if kind == "pan":
            part = pan(x0, t0, ident)
        elif kind == "trackball":
            part = trackball(x0 + 50, t0, ident)
        else:
            dx, dy = rng.choice(((120.0, 5.0), (5.0, -120.0)))
            part = plane(x0, t0, ident, dx, dy)
        parts.append([c._replace(user=n) for c in part])
    if "trackball" in kinds and "plane" in kinds:
        return  # a turn while a plane is chosen changes its line: not one part alone
    trace, final = run(merge(*parts))
    start, shared = _things(run([])[1]), _things(final)
    assert len(final["users"]) == len(parts)
    order = list(dict.fromkeys(c.user for c in merge(*parts)))  # user numbers: first touch first
    refused = {order[i["user"] - 1] for i in trace if "refused" in i}
    kept = [p for p in parts if p[0].user not in refused]
    assert _things(run(merge(*kept))[1]) == shared  # the refused changed nothing
    movers: dict[str, list[object]] = {}
    for part in kept:
        alone = _things(run(part)[1])
        for thing in (k for k, v in alone.items() if v != start[k]):
            movers.setdefault(thing, []).append(alone[thing])
    for thing, outcomes in movers.items():
        if len(outcomes) == 1:  # one person moved it: exactly as alone
            assert shared[thing] == outcomes[0], thing
    for thing in set(start) - set(movers):
        assert shared[thing] == start[thing]


def test_when_collaboration_turns_on():
    assert not collaborates("auto", {"kind": "smartboard"}, 10)
    assert not collaborates("auto", {"kind": "hid", "vendor": 0x0B8C}, 10)
    assert not collaborates("auto", {"kind": "hid"}, 2)
    assert not collaborates("1", {"kind": "hid"}, 10)
    assert collaborates("auto", {"kind": "hid"}, 10)
    assert not log_collaborates("auto", {"users": "1", "device": {"kind": "hid"}}, 10)
    assert log_collaborates("auto", {"device": {"kind": "hid"}}, 10)


def test_single_person_replays_keep_their_trace_without_user_keys():
    trace, final, _ = replay(pan(300, 0.0, 1), WALL)
    assert trace and not any("user" in i for i in trace)
    assert "users" not in final


def _activity_at(name: str, times: tuple[float, ...]) -> list[str]:
    """The status line (``Crowd.activity_line``) of the recording ``name`` at each of ``times``."""
    from conftest import RECORDINGS

    from devices.logreplay import LogReplay
    from touchframe.commands.people_args import transport_collaborates
    from touchframe.replay import Session
    from touchframe.scene import Scene

    source = LogReplay.from_path(RECORDINGS / name)
    session = Session(Settings(), source.surface, Scene(aspect=source.surface.aspect), source.max_contacts,
                      collaborate=transport_collaborates("auto", source))
    assert session.crowd is not None
    source.start()
    lines = []
    for t in times:
        for c in source.poll(t):
            session.push(c)
        session.tick(t)
        lines.append(session.crowd.activity_line())
    return lines


def test_the_status_line_names_everyone_busy_at_the_wall_not_only_the_last_one():
    assert _activity_at("people_two_planes.jsonl", (0.0, 0.25, 0.8, 1.4, 2.22, 3.0)) == [
        "", "1: edge", "1: choosing a plane · 2: choosing a plane", "1: plane x · 2: plane y", "2: edge", ""]
    assert _activity_at("people_pan_and_plane.jsonl", (1.5,)) == ["1: pan · 2: plane x"]
    assert _activity_at("people_camera_conflict.jsonl", (1.5,)) == ["1: pan · 2: turn (refused)"]
