"""``docs/architecture.md`` is the design the code and the tests cite: keep the two in step.

Read from the document, not copied here: the gesture machine's state diagram (mermaid) and its
state table must name exactly the states of ``State``, with the hierarchy level ``State.parent``
reports; the rule that two frame touches are Invalid and the backward transitions must be drawn;
every recorded log's state path (``recordings/*.jsonl``, whose paths ``tests/test_recordings.py``
checks against the machine) must follow the diagram's transitions; the touch-log example must read
and replay as the text says, and the header and sample tables must say which keys are required.
"""

from __future__ import annotations

import io
import json
import re
from collections import defaultdict
from functools import cache

import pytest
from conftest import RECORDINGS, ROOT

from touchframe.gestures import State
from touchframe.replay import replay
from touchframe.touchlog import TouchLogError, parse_touchlog

ARCHITECTURE = ROOT / "docs" / "architecture.md"
STATES = {s.value for s in State}
START = "[*]"
_EDGE = re.compile(r"(\[\*\]|\w+) --> (\w+)(?: : (.*))?")
_CHOICE = re.compile(r"state (\w+) <<choice>>")


def _section(title: str) -> str:
    """The text of the ``## title`` section."""
    text = ARCHITECTURE.read_text(encoding="utf-8")
    assert f"\n## {title}\n" in text, f"docs/architecture.md has no section '## {title}'"
    return text.split(f"\n## {title}\n", 1)[1].split("\n## ", 1)[0]


def _block(section: str, language: str) -> str:
    found = re.search(rf"```{language}\n(.*?)```", section, re.S)
    assert found, f"no ```{language} block"
    return found[1]


@cache
def _diagram() -> tuple[frozenset[str], frozenset[str], dict[tuple[str, str], tuple[str, ...]], str]:
    """(states, choices, edge -> labels, note text) of the gesture machine's diagram.  Every
    line must be understood, so a typo cannot hide a state from the check."""
    lines = _block(_section("Gesture machine"), "mermaid").splitlines()
    assert lines[0].strip() == "stateDiagram-v2"
    nodes: set[str] = set()
    choices: set[str] = set()
    edges: dict[tuple[str, str], list[str]] = defaultdict(list)
    notes: list[str] = []
    in_note = False
    for raw in lines[1:]:
        line = raw.strip()
        if in_note:
            in_note = line != "end note"
            if in_note:
                notes.append(line)
        elif line.startswith("note "):
            in_note = True
        elif choice := _CHOICE.fullmatch(line):
            choices.add(choice[1])
        elif edge := _EDGE.fullmatch(line):
            source, target, label = edge[1], edge[2], edge[3] or ""
            nodes.update((source, target))
            edges[source, target].append(label)
        else:
            assert not line, f"a diagram line this test does not understand: {line!r}"
    states = frozenset(nodes - choices - {START})
    return states, frozenset(choices), {k: tuple(v) for k, v in edges.items()}, " ".join(notes)


def _reaches(source: str, target: str) -> bool:
    """A drawn transition from ``source`` to ``target``, directly or through choices only."""
    _, choices, edges, _ = _diagram()
    todo, seen = [source], set()
    while todo:
        node = todo.pop()
        for a, b in edges:
            if a != node:
                continue
            if b == target:
                return True
            if b in choices and b not in seen:
                seen.add(b)
                todo.append(b)
    return False


def _table(section: str, first_header: str) -> list[list[str]]:
    """The rows (cells stripped of backticks) of the table whose first column is ``first_header``."""
    rows: list[list[str]] = []
    for line in section.split(f"| {first_header} |", 1)[1].splitlines()[2:]:
        if not line.startswith("|"):
            break
        rows.append([cell.strip().strip("`") for cell in line.strip().strip("|").split("|")])
    assert rows, f"no table starting '| {first_header} |'"
    return rows


# ============================================================================ the state diagram
def test_the_diagram_names_every_state_and_no_other():
    states, _, _, _ = _diagram()
    assert sorted(STATES - states) == [], "States missing from the diagram"
    assert sorted(states - STATES) == [], "diagram states that are no State"


def test_the_state_table_gives_every_state_and_its_level():
    rows = _table(_section("Gesture machine"), "state")
    levels = {row[0]: row[1] for row in rows}
    assert len(levels) == len(rows), "a state is listed twice"
    assert sorted(levels) == sorted(STATES)
    assert {name: levels[name] for name in STATES} == {s.value: s.parent or "—" for s in State}


def test_two_frame_touches_are_invalid_whatever_the_first_finger_did():
    _, _, edges, _ = _diagram()
    for first in ("Border", "Translate", "RotateZ", "Zoom", "Trackball"):
        labels = edges.get((first, "Invalid"), ())
        assert any("on the frame" in label for label in labels), first
    assert "Two touches on the frame are Invalid, whatever their timing" in _section("Gesture machine")


def test_the_backward_transitions_are_drawn():
    _, _, edges, note = _diagram()
    for back in (("PlaneChoose", "Border"), ("PlaneDrag", "Border"), ("RST", "Trackball"),
                 ("SphereResize", "SphereDrag")):
        assert back in edges, back
    for after in ("Zoom", "Border", "Trackball", "BoxDrag", "SphereDrag"):
        assert _reaches("Invalid", after), after
    assert "last touch up" in note and "cancel" in note  # the rule behind every "-> Idle"


@pytest.mark.parametrize("log", sorted(p.name for p in RECORDINGS.glob("*.jsonl")))
def test_each_recorded_state_path_follows_the_diagram(log):
    with open(RECORDINGS / log, encoding="utf-8") as stream:
        expect = json.loads(stream.readline())["expect"]
    # several people: each person's machine goes its own path
    paths = [expect["path"]] if "path" in expect else [u["path"] for u in expect["users"].values()]
    # back to Idle from anywhere is the diagram's note (last touch up, cancel)
    missing = [(a, b) for path in paths for a, b in zip(["Idle", *path], path, strict=False)
               if b != "Idle" and not _reaches(a, b)]
    assert missing == [], f"{log}: transitions the diagram does not draw"


# ============================================================================ the touch log
def _example() -> tuple[dict, list[str]]:
    lines = _block(_section("Touch log format, version 1"), "json").splitlines()
    return json.loads(lines[0]), lines[1:]


def _parse(header: dict, samples: list[str]):
    return parse_touchlog(io.StringIO("\n".join([json.dumps(header), *samples]) + "\n"), "example")


def test_the_touch_log_example_replays_as_described():
    section = _section("Touch log format, version 1")
    said = re.search(r"replayed,\s+it\s+goes\s+(\w+(?:\s+→\s+\w+)*)\s+with\s+(\w+)\s+`(\w+)`\s+commands",
                     section)
    assert said, "the example's outcome is not stated"
    header, samples = _example()
    log = _parse(header, samples)
    assert len(log.contacts) == len(samples) and log.warnings == ()
    trace, _, _ = replay(log.contacts, log.surface, max_contacts=log.max_contacts)
    assert [item["to"] for item in trace if "to" in item] == re.split(r"\s+→\s+", said[1])
    counts = {"one": 1, "two": 2, "three": 3, "four": 4}
    assert [item["command"] for item in trace if "command" in item] == [said[3]] * counts[said[2]]


def test_the_header_table_says_which_keys_are_required():
    header, samples = _example()
    rows = _table(_section("Touch log format, version 1"), "key")  # the header table comes first
    required = {row[0]: row[1] for row in rows if row[0] in header}
    assert {"format", "version", "surface"} <= set(required)
    for key, need in required.items():
        without = {k: v for k, v in header.items() if k != key}
        if need == "yes":
            with pytest.raises(TouchLogError):
                _parse(without, samples)
        else:
            assert need == "no", key
            _parse(without, samples)


def test_every_key_of_a_sample_line_is_required():
    header, samples = _example()
    section = _section("Touch log format, version 1")
    table = section.split("Sample lines", 1)[1]
    keys = [key.strip("` ") for row in _table(table, "key") for key in row[0].split(",")]
    assert sorted(keys) == sorted(json.loads(samples[0]))
    for key in keys:
        first = {k: v for k, v in json.loads(samples[0]).items() if k != key}
        with pytest.raises(TouchLogError, match="missing"):
            _parse(header, [json.dumps(first), *samples[1:]])
