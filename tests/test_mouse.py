"""Mouse emulation: the samples it makes, and the gestures they reach through the real core."""

from __future__ import annotations

from collections import Counter

import pytest

from devices.mouse import LEFT, RIGHT, MouseEmulator
from touchframe.events import Contact
from touchframe.pipeline import Pipeline
from touchframe.replay import Session, trace_json
from touchframe.scene import Scene
from touchframe.settings import Settings
from touchframe.touch_surface import Surface

SURFACE = Surface()  # a 1920 x 1080 desktop window of unknown size: 1155.6 x 650 mm assumed
EDGE_X = 0.02  # 23 mm from the left side: on the 50 mm frame
DT = 0.01


class Desk:
    """A mouse on a desktop feeding the whole core, as the app will; time moves with each call."""

    def __init__(self) -> None:
        self.mouse = MouseEmulator(SURFACE)
        self.trace: list[dict] = []
        self.session = Session(Settings(), SURFACE, Scene(aspect=SURFACE.aspect),
                               on_item=lambda t, item: self.trace.append(trace_json(t, item)))
        self.t = 0.0
        self.contacts: list[Contact] = []

    def _feed(self, contacts: list[Contact]) -> list[Contact]:
        for c in contacts:
            self.session.push(c)
        self.session.tick(self.t)  # what the live loop does between samples
        self.contacts.extend(contacts)
        return contacts

    def press(self, button: int, x: float, y: float, dt: float = DT) -> list[Contact]:
        self.t += dt
        return self._feed(self.mouse.press(button, x, y, self.t))

    def release(self, button: int, x: float, y: float, dt: float = DT) -> list[Contact]:
        self.t += dt
        return self._feed(self.mouse.release(button, x, y, self.t))

    def drag(self, x0: float, y0: float, x1: float, y1: float, steps: int = 30) -> None:
        for i in range(1, steps + 1):
            self.t += DT
            f = i / steps
            self._feed(self.mouse.motion(x0 + (x1 - x0) * f, y0 + (y1 - y0) * f, self.t))

    def click(self, button: int, x: float, y: float) -> None:
        self.press(button, x, y)
        self.release(button, x, y, dt=0.08)

    def wait(self, seconds: float = 1.0) -> None:
        self.t += seconds
        self._feed([])

    @property
    def path(self) -> list[str]:
        return [item["to"] for item in self.trace if "to" in item]

    def commands(self) -> Counter:
        return Counter(item["command"] for item in self.trace if "command" in item)

    @property
    def state(self) -> str:
        return self.session.machine.state.value


# ----------------------------------------------------------------------------- samples


def test_left_button_is_one_touch_that_follows_the_pointer():
    m = MouseEmulator(SURFACE)
    assert m.press(LEFT, 0.5, 0.5, 1.0) == [Contact(1.0, 1, "down", 0.5, 0.5)]
    assert m.motion(0.6, 0.4, 1.1) == [Contact(1.1, 1, "move", 0.6, 0.4)]
    assert m.motion(0.6, 0.4, 1.2) == []  # no zero-length moves
    assert m.release(LEFT, 0.6, 0.4, 1.3) == [Contact(1.3, 1, "up", 0.6, 0.4)]
    assert m.motion(0.7, 0.7, 1.4) == []  # hover is not a touch
    assert m.down == {} and m.dots == []


def test_right_click_drops_a_dot_and_right_click_on_it_removes_it():
    m = MouseEmulator(SURFACE)
    assert m.press(RIGHT, 0.3, 0.3, 0.0) == [Contact(0.0, 1, "down", 0.3, 0.3)]
    assert m.release(RIGHT, 0.3, 0.3, 0.1) == []
    assert m.dots == [(0.3, 0.3)]
    # 5 px away (3 mm on this surface) is on the dot: it goes
    assert m.press("right", 0.3 + 5 / 1920, 0.3, 0.5) == [Contact(0.5, 1, "up", 0.3, 0.3)]
    assert m.release("right", 0.3, 0.3, 0.6) == []
    assert m.dots == [] and m.down == {}


def test_right_drag_places_the_dot_where_the_button_is_released():
    m = MouseEmulator(SURFACE)
    m.press(RIGHT, 0.3, 0.3, 0.0)
    assert m.motion(0.35, 0.3, 0.1) == [Contact(0.1, 1, "move", 0.35, 0.3)]
    assert m.release(RIGHT, 0.4, 0.3, 0.2) == [Contact(0.2, 1, "move", 0.4, 0.3)]
    assert m.dots == [(0.4, 0.3)]


def test_left_press_on_a_dot_grabs_it_without_a_jump_and_leaves_it_down():
    m = MouseEmulator(SURFACE)
    m.press(RIGHT, 0.3, 0.3, 0.0)
    m.release(RIGHT, 0.3, 0.3, 0.1)
    off = 4 / 1920
    assert m.press(LEFT, 0.3 + off, 0.3, 0.2) == []  # grabbed: no new contact
    assert m.motion(0.5 + off, 0.4, 0.3) == [Contact(0.3, 1, "move", pytest.approx(0.5), 0.4)]
    assert m.release(LEFT, 0.5 + off, 0.4, 0.4) == []
    assert m.dots == [(pytest.approx(0.5), 0.4)]
    assert list(m.down) == [1]


def test_a_dot_and_the_left_touch_are_two_contacts():
    m = MouseEmulator(SURFACE)
    m.press(RIGHT, 0.02, 0.5, 0.0)
    m.release(RIGHT, 0.02, 0.5, 0.1)
    assert m.press(LEFT, 0.5, 0.5, 0.2) == [Contact(0.2, 2, "down", 0.5, 0.5)]
    assert sorted(m.down) == [1, 2]
    assert m.clear(0.3) == [Contact(0.3, 1, "up", 0.02, 0.5), Contact(0.3, 2, "up", 0.5, 0.5)]
    assert m.down == {} and m.dots == []
    assert m.motion(0.6, 0.6, 0.4) == [] and m.release(LEFT, 0.6, 0.6, 0.5) == []


def test_odd_input_is_ignored_or_clamped_and_time_never_goes_back():
    m = MouseEmulator(SURFACE)
    assert m.release(LEFT, 0.5, 0.5, 0.0) == []  # release without press
    assert m.press(2, 0.5, 0.5, 0.0) == [] and m.press("scrollup", 0.5, 0.5, 0.0) == []
    assert m.press(LEFT, 1.5, -0.2, 1.0) == [Contact(1.0, 1, "down", 1.0, 0.0)]
    assert m.press(LEFT, 0.5, 0.5, 1.0) == []  # already pressed
    assert m.motion(0.5, 0.5, 0.5) == [Contact(1.0, 1, "move", 0.5, 0.5)]  # stamp clamped
    assert m.release(LEFT, 0.5, 0.5, 1.1)[0].type == "up"


def test_double_click_is_two_short_still_touches_even_when_repressed_at_once():
    m = MouseEmulator(SURFACE)
    first = m.press(LEFT, 0.5, 0.5, 0.0) + m.release(LEFT, 0.5, 0.5, 0.08)
    # re-pressed 10 ms after the release: the down is moved past the 30 ms tap hold
    second = m.press(LEFT, 0.5, 0.5, 0.09) + m.release(LEFT, 0.5, 0.5, 0.17)
    s = Settings()
    assert [(c.type, c.x, c.y) for c in first + second] == [("down", 0.5, 0.5), ("up", 0.5, 0.5)] * 2
    assert second[0].t == pytest.approx(0.08 + s.tap_gap_s + 0.005)
    for down, up in (first, second):
        assert up.t - down.t <= s.tap_max_s
    p = Pipeline(s, SURFACE)
    events = [e for c in first + second for e in p.push(c)] + p.tick(5.0)
    assert [e.type for e in events] == ["down", "up", "tap", "down", "up", "double_tap"]


# ----------------------------------------------------------------------------- gestures


def test_left_drag_from_the_top_edge_translates():
    desk = Desk()
    desk.press(LEFT, 0.5, 0.03)
    desk.drag(0.5, 0.03, 0.5, 0.3)
    desk.release(LEFT, 0.5, 0.3)
    desk.wait()
    assert desk.path == ["Border", "Translate", "Idle"]
    assert set(desk.commands()) == {"pan"}
    pan = desk.session.scene.camera.pan
    assert pan[1] < 0 and abs(pan[0]) < 1e-9  # the finger went down: pan y negative


def test_right_click_on_the_edge_and_left_drag_inside_drags_a_plane():
    desk = Desk()
    desk.click(RIGHT, EDGE_X, 0.5)
    assert desk.state == "Border" and desk.mouse.dots == [(EDGE_X, 0.5)]
    desk.press(LEFT, 0.5, 0.5)
    desk.drag(0.5, 0.5, 0.55, 0.5)
    desk.release(LEFT, 0.55, 0.5)
    desk.wait()
    assert desk.path == ["Border", "PlaneChoose", "PlaneDrag", "Border"]
    assert set(desk.commands()) == {"move_plane"}
    assert desk.state == "Border"  # the dot is still down
    desk.click(RIGHT, EDGE_X + 3 / 1920, 0.5)  # right-click on the dot removes it
    desk.wait()
    assert desk.mouse.dots == [] and desk.state == "Idle"
    assert desk.path[-1] == "Idle"
    assert desk.session.scene.planes[0] > Scene().planes[0]  # dragged right: x plane moved


def test_dot_inside_and_left_drag_inside_is_rst_and_a_dot_alone_ends_when_removed():
    desk = Desk()
    desk.click(RIGHT, 0.3, 0.5)
    desk.wait(0.2)
    assert desk.state == "Trackball"
    desk.press(LEFT, 0.7, 0.5)
    desk.drag(0.7, 0.5, 0.8, 0.5)
    desk.release(LEFT, 0.8, 0.5)
    desk.wait()
    assert desk.path == ["Trackball", "RST", "Trackball"]
    desk.click(RIGHT, 0.3, 0.5)
    desk.wait()
    assert desk.path[-1] == "Idle" and desk.state == "Idle" and desk.mouse.down == {}


def test_double_click_toggles_selection_mode_and_back():
    desk = Desk()
    for expected in (True, False):
        desk.click(LEFT, 0.5, 0.5)
        desk.press(LEFT, 0.5, 0.5, dt=0.1)
        desk.release(LEFT, 0.5, 0.5, dt=0.08)
        desk.wait()
        assert desk.session.scene.selection_mode is expected
        assert desk.state == "Idle"
    assert desk.commands() == Counter(toggle_selection=2)
    assert set(desk.path) == {"Trackball", "Idle"}
    assert [c.type for c in desk.contacts] == ["down", "up"] * 4


def test_dropping_and_grabbing_a_dot_then_clearing_returns_to_idle():
    desk = Desk()
    desk.click(RIGHT, 0.5, 0.03)  # a dot on the top edge: Border
    desk.press(LEFT, 0.5, 0.03)  # grab it and drag it down: it is a one-finger translate
    desk.drag(0.5, 0.03, 0.5, 0.2)
    desk.release(LEFT, 0.5, 0.2)
    desk.wait()
    assert desk.path == ["Border", "Translate"] and desk.state == "Translate"
    desk.t += DT
    desk._feed(desk.mouse.clear(desk.t))
    desk.wait()
    assert desk.state == "Idle"


def test_in_selection_mode_a_dot_and_a_left_drag_inside_place_the_boxes():
    desk = Desk()
    desk.click(LEFT, 0.5, 0.5)  # double-click: selection mode on
    desk.press(LEFT, 0.5, 0.5, dt=0.1)
    desk.release(LEFT, 0.5, 0.5, dt=0.08)
    desk.wait()
    assert desk.session.scene.selection_mode
    boxes_before = desk.session.scene.boxes
    desk.trace.clear()
    desk.click(RIGHT, 0.2, 0.5)
    desk.wait(0.2)
    desk.press(LEFT, 0.6, 0.6)
    desk.drag(0.6, 0.6, 0.65, 0.6)
    desk.release(LEFT, 0.65, 0.6)
    desk.click(RIGHT, 0.2, 0.5)
    desk.wait()
    assert desk.path == ["Trackball", "BoxPlace", "Trackball", "Idle"]
    assert set(desk.commands()) == {"place_boxes"}
    assert desk.session.scene.boxes != boxes_before and desk.mouse.dots == []
