"""The gesture machine's build: one record type and one handler per state, the handler table
written out for grep and readers, a reason for every change of state, and no state shared
between two machines (one machine per person is next).

The behaviour itself is in ``test_gestures.py``, ``test_sphere_gestures.py`` and the recordings.
"""

from __future__ import annotations

import ast
import importlib
import inspect
import pkgutil
import typing
from collections import Counter

import pytest
from conftest import RECORDINGS
from rig import Rig

from touchframe import gestures
from touchframe.events import DOWN, MOVE, UP
from touchframe.gestures import frame_gestures, handlers, inside_gestures, rules, selection_gestures
from touchframe.gestures.handlers import HANDLERS
from touchframe.gestures.records import STATE_OF, Record
from touchframe.gestures.states import State
from touchframe.replay import replay
from touchframe.touchlog import read_touchlog

RECORD_OF = {state: record for record, state in STATE_OF.items()}
HANDLER_MODULES = (handlers, rules, frame_gestures, inside_gestures, selection_gestures)


def _table_keys_as_written() -> list[str]:
    """The keys of the ``HANDLERS`` literal in handlers.py: a key written twice would make the
    dict keep only the last, so the source is what says "exactly once"."""
    tree = ast.parse(inspect.getsource(handlers))
    for node in tree.body:
        if isinstance(node, ast.AnnAssign) and getattr(node.target, "id", None) == "HANDLERS":
            assert isinstance(node.value, ast.Dict)
            return [ast.unparse(key) for key in node.value.keys if key is not None]
    raise AssertionError("no HANDLERS table in touchframe/gestures/handlers.py")


def test_the_handler_table_names_every_state_exactly_once():
    written = _table_keys_as_written()
    assert sorted(written) == sorted(f"State.{state.name}" for state in State)
    assert Counter(written).most_common(1)[0][1] == 1
    assert set(HANDLERS) == set(State)
    assert all(inspect.isfunction(handler) for handler in HANDLERS.values())


def test_every_state_has_one_record_type_named_after_it():
    assert set(typing.get_args(Record)) == set(STATE_OF)
    assert Counter(STATE_OF.values()) == Counter(set(State))
    assert all(record.__name__ == state.name for record, state in STATE_OF.items())


@pytest.mark.parametrize("state", list(State), ids=lambda s: s.name)
def test_each_handler_takes_the_record_of_its_state(state):
    handler = HANDLERS[state]
    _, rec, _ = inspect.signature(handler).parameters
    hints = typing.get_type_hints(handler)
    accepted = typing.get_args(hints[rec]) or (hints[rec],)
    assert RECORD_OF[state] in accepted, f"{handler.__name__} does not take {RECORD_OF[state].__name__}"


def test_the_handlers_never_place_a_touch_themselves():
    """Where a touch is (frame zone, box face, sphere) is decided once, by ``classify``."""
    deciders = {"frame_zone", "pick_box", "pick_sphere", "border_mm", "touch_to_view"}
    for module in HANDLER_MODULES:
        tree = ast.parse(inspect.getsource(module))
        names = {n.id for n in ast.walk(tree) if isinstance(n, ast.Name)}
        names |= {n.attr for n in ast.walk(tree) if isinstance(n, ast.Attribute)}
        names |= {a.name for n in ast.walk(tree) if isinstance(n, ast.ImportFrom) for a in n.names}
        assert not names & deciders, (module.__name__, sorted(names & deciders))


def test_every_change_of_state_comes_with_a_reason(monkeypatch):
    """The machine writes a Transition only when a handler gives a reason, so a handler that
    changed the state without one would go unseen: every recording, with both kinds of
    region, through handlers that check it."""
    seen = Counter()

    def checked(handler):
        def run(ctx, rec, event):
            new, out, why = handler(ctx, rec, event)
            assert why is not None or type(new) is type(rec), (handler.__name__, rec, new)
            seen[STATE_OF[type(rec)], STATE_OF[type(new)]] += 1
            return new, out, why
        return run

    for state, handler in list(HANDLERS.items()):
        monkeypatch.setitem(HANDLERS, state, checked(handler))
    for path in sorted(RECORDINGS.glob("*.jsonl")):
        log = read_touchlog(path)
        for selection in ("boxes", "spheres"):
            replay(log.contacts, log.surface, max_contacts=log.max_contacts, selection=selection)
    changed = {target for (source, target) in seen if source is not target}
    assert changed >= set(State) - {State.Idle}  # every state is entered on the way


def _drive(rig: Rig, script: list[tuple[str, int, float, float]]) -> list:
    return [rig.send(kind, ident, x, y) for kind, ident, x, y in script]


EDGE_PAN = [(DOWN, 1, 0.02, 0.5), *((MOVE, 1, 0.02 + 0.01 * i, 0.5) for i in range(1, 30)),
            (UP, 1, 0.31, 0.5)]
PINCH = [(DOWN, 1, 0.4, 0.5), (DOWN, 2, 0.6, 0.5),
         *((MOVE, 2, 0.6 + 0.005 * i, 0.5 - 0.002 * i) for i in range(1, 30)), (UP, 2, 0.745, 0.442),
         (UP, 1, 0.4, 0.5)]


def test_two_machines_share_nothing():
    """Two people's machines, their events interleaved, do what each does alone."""
    alone = [_drive(Rig(), EDGE_PAN), _drive(Rig(), PINCH)]
    a, b = Rig(), Rig()
    together: list[list] = [[], []]
    for i in range(max(len(EDGE_PAN), len(PINCH))):
        for rig, script, out in ((a, EDGE_PAN, together[0]), (b, PINCH, together[1])):
            if i < len(script):
                out.append(rig.send(*script[i]))
    assert together == alone
    assert a.scene != b.scene  # a pan and a pinch: they did move differently
    assert a.state is b.state is State.Idle


def _module_globals(module) -> list[str]:
    """The names a module's own top level assigns."""
    tree = ast.parse(inspect.getsource(module))
    names = []
    for node in tree.body:
        targets = node.targets if isinstance(node, ast.Assign) else [node.target] if isinstance(
            node, ast.AnnAssign) else []
        names += [t.id for t in targets if isinstance(t, ast.Name)]
    return names


def test_the_gesture_modules_hold_no_state():
    """What the package's modules assign at their top level is constant (names, tables of
    functions, the two record singletons): what a gesture knows lives in its machine."""
    tables = {"HANDLERS", "STATE_OF", "_EDGE_ICONS"}
    for info in pkgutil.iter_modules(gestures.__path__):
        module = importlib.import_module(f"touchframe.gestures.{info.name}")
        for name in _module_globals(module):
            value = getattr(module, name)
            where = f"{module.__name__}.{name}"
            if isinstance(value, dict):
                assert name in tables, where
                assert not any(isinstance(v, dict | list | set) for v in value.values()), where
            else:
                assert not isinstance(value, list | set | bytearray), where
