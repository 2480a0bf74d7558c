"""Every bundled touch log produces the outcome written in its header, and nothing else.

The logs and their ``"expect"`` headers are made by ``tools/make_recordings.py``; the checking
language is described in ``recordings/README.md``.  ``check_expect`` is that language's one
interpreter: it returns the list of what does not hold, so a failure names every difference.
"""

from __future__ import annotations

import json
import math
import operator
import shutil
import subprocess
import sys
from pathlib import Path
from typing import Any

import pytest

from touchframe.commands.people_args import log_collaborates
from touchframe.replay import replay
from touchframe.touchlog import read_touchlog

ROOT = Path(__file__).resolve().parents[1]
RECORDINGS = ROOT / "recordings"
LOGS = sorted(RECORDINGS.glob("*.jsonl"))
GENERATOR = ROOT / "tools" / "make_recordings.py"

EXPECT_KEYS = {"path", "users", "commands", "present", "absent", "stats", "checks"}
COUNTERS = ("dropped_samples", "id_swaps", "ghosts", "retained_lifts")
COMPARE = {"==": operator.eq, "!=": operator.ne, "<": operator.lt, "<=": operator.le,
           ">": operator.gt, ">=": operator.ge}
OPS = {*COMPARE, "approx", "rotation_deg"}
QUANTITIES = ("final.", "count.", "sum.", "maxabs.", "stats.")
# What each part of the scene can be changed by: a part no listed command touches must come
# out exactly as it went in.
CHANGED_BY = {
    ("camera", "pan"): {"pan"},
    ("camera", "zoom"): {"zoom"},
    ("camera", "rotation"): {"rotate", "rotate_z"},
    ("planes",): {"move_plane"},
    ("boxes",): {"move_box", "place_boxes"},
    ("spheres",): {"move_sphere", "place_spheres", "resize_sphere"},
    ("selection",): set(),
    ("selection_mode",): {"toggle_selection"},
}


def _dig(obj: Any, path: str) -> Any:
    for part in path.split("."):
        obj = obj[int(part)] if isinstance(obj, list) else obj[part]
    return obj


def _quantity(name: str, trace: list[dict], final: dict, stats: dict | None) -> Any:
    kind, _, rest = name.partition(".")
    if kind == "final":
        return _dig(final, rest)
    if kind == "stats":
        if stats is None:
            raise LookupError("no pipeline stats here")
        return stats[rest]
    command, _, field = rest.partition(".")
    items = [item for item in trace if item.get("command") == command]
    if kind == "count":
        return len(items)
    values = [_dig(item, field) for item in items]
    if kind == "sum":
        return math.fsum(values)
    if kind == "maxabs":
        return max((abs(v) for v in values), default=0.0)
    raise KeyError(name)


def _approx(actual: Any, expected: Any, tol: float) -> bool:
    if isinstance(expected, list):
        return (isinstance(actual, list) and len(actual) == len(expected)
                and all(_approx(a, e, tol) for a, e in zip(actual, expected, strict=True)))
    return isinstance(actual, int | float) and abs(actual - expected) <= tol


def _rotation_deg(q: list[float], p: list[float]) -> float:
    """Angle (degrees) of the rotation between unit quaternions q and p (sign-free)."""
    norm = math.sqrt(math.fsum(a * a for a in q) * math.fsum(b * b for b in p))
    d = min(1.0, abs(math.fsum(a * b for a, b in zip(q, p, strict=True))) / norm)
    return math.degrees(2.0 * math.acos(d))


def _matches(item: dict, pattern: dict) -> bool:
    return all(key in item and item[key] == value for key, value in pattern.items())


def check_expect(expect: dict, trace: list[dict], final: dict, initial: dict,
                 stats: dict | None) -> list[str]:
    """Everything in ``expect`` that the replay's (trace, final, stats) does not satisfy.
    ``stats`` None (the CLI prints none) skips the pipeline counters."""
    bad: list[str] = []
    path = [item["to"] for item in trace if "to" in item]
    if "path" in expect and path != expect["path"]:
        bad.append(f"path {path} != expected {expect['path']}")
    if "users" in expect:
        bad += _check_users(expect["users"], trace, final)
    names = sorted({item["command"] for item in trace if "command" in item})
    if names != sorted(expect["commands"]):
        bad.append(f"commands {names} != expected {sorted(expect['commands'])}")
    for pattern in expect.get("present", []):
        if not any(_matches(item, pattern) for item in trace):
            bad.append(f"nothing in the trace matches {pattern}")
    for pattern in expect.get("absent", []):
        hits = [item for item in trace if _matches(item, pattern)]
        if hits:
            bad.append(f"{len(hits)} trace items match absent {pattern}, first {hits[0]}")
    if final["state"] != "Idle":
        bad.append(f"final state {final['state']} (every log ends with all fingers up)")
    for part, commands in CHANGED_BY.items():
        if not commands & set(expect["commands"]):
            got, was = _dig(final, ".".join(part)), _dig(initial, ".".join(part))
            if got != was:
                bad.append(f"{'.'.join(part)} changed to {got} (from {was}) with no command for it")
    sizes = [b["size"] for b in final["boxes"]], [b["size"] for b in initial["boxes"]]
    if sizes[0] != sizes[1]:
        bad.append(f"box sizes changed: {sizes[0]} (from {sizes[1]})")
    radii = [s["radius"] for s in final["spheres"]], [s["radius"] for s in initial["spheres"]]
    if radii[0] != radii[1] and "resize_sphere" not in expect["commands"]:
        bad.append(f"sphere radii changed: {radii[0]} (from {radii[1]}) with no resize_sphere")
    if stats is not None:
        for counter in COUNTERS:
            want = expect.get("stats", {}).get(counter, 0)
            if stats[counter] != want:
                bad.append(f"stats.{counter} = {stats[counter]}, expected {want}")
    for quantity, op, *args in expect.get("checks", []):
        if quantity.startswith("stats.") and stats is None:
            continue
        actual = _quantity(quantity, trace, final, stats)
        if op == "approx":
            ok = _approx(actual, args[0], args[1])
        elif op == "rotation_deg":
            ok = _rotation_deg(actual, args[0]) <= args[1]
            actual = f"{actual} ({_rotation_deg(actual, args[0]):.3f} deg away)"
        else:
            ok = COMPARE[op](actual, args[0])
        if not ok:
            bad.append(f"{quantity} {op} {args}: got {actual}")
    return bad


def _check_users(users: dict[str, dict], trace: list[dict], final: dict) -> list[str]:
    """Each person's own path, commands and selection mode, and nobody else acting."""
    bad = []
    acted = sorted({str(item.get("user")) for item in trace})
    if acted != sorted(users):
        bad.append(f"users {acted} acted, expected {sorted(users)}")
    modes = {str(u["user"]): u["selection_mode"] for u in final.get("users", [])}
    for user, want in users.items():
        mine = [item for item in trace if str(item.get("user")) == user]
        path = [item["to"] for item in mine if "to" in item]
        if path != want["path"]:
            bad.append(f"user {user}: path {path} != expected {want['path']}")
        names = sorted({item["command"] for item in mine if "command" in item})
        if names != sorted(want["commands"]):
            bad.append(f"user {user}: commands {names} != expected {sorted(want['commands'])}")
        if modes.get(user) != want["selection_mode"]:
            bad.append(f"user {user}: selection mode {modes.get(user)}, expected {want['selection_mode']}")
    return bad


def _replay(path: Path) -> tuple[dict, list[dict], dict, dict, dict]:
    log = read_touchlog(path)
    assert not log.warnings, log.warnings
    selection = log.header.get("selection", "boxes")
    trace, final, stats = replay(log.contacts, log.surface, max_contacts=log.max_contacts,
                                 selection=selection, camera=log.start_camera,
                                 collaborate=log_collaborates("auto", log.header, log.max_contacts))
    initial = replay([], log.surface, selection=selection, camera=log.start_camera)[1]
    normal = json.loads(json.dumps({"trace": trace, "final": final, "initial": initial}))
    counters = {name: getattr(stats, name) for name in (*COUNTERS, "jitter_moves")}
    return log.header, normal["trace"], normal["final"], normal["initial"], counters


REQUIRED = {
    *(f"translate_{e}" for e in ("top", "bottom", "left", "right")),
    *(f"rotatez_{e}" for e in ("top", "bottom", "left", "right")),
    *(f"zoom_{c}" for c in ("top_left", "top_right", "bottom_left", "bottom_right")),
    "trackball", "plane_x", "plane_y", "plane_z_after_tilt", "plane_z_disabled",
    "back_planechoose_to_translate", "back_invalid_to_translate", "invalid_trackball_plus_frame",
    "double_tap_on_off", "box_place", "box_drag_normal", "box_drag_view", "rst",
    "glitch_lift_40ms", "glitch_jitter_inside", "glitch_ghost", "glitch_id_swap",
    "exact_corner_00", "exact_right_x1", "exact_bottom_y1", "exact_border_lines", "tour",
    "sphere_place", "sphere_drag", "sphere_resize",
    *(f"people_{name}" for name in ("pan_and_plane", "two_planes", "camera_conflict",
                                    "plane_conflict", "selection_mode", "hand_over",
                                    "one_person_two_hands", "five_ten_fingers")),
}


def test_every_gesture_and_glitch_has_a_recording():
    missing = REQUIRED - {p.stem for p in LOGS}
    assert not missing, sorted(missing)


def test_the_checker_reports_every_kind_of_difference():
    header, trace, final, initial, stats = _replay(RECORDINGS / "translate_left.jsonl")
    expect = header["expect"]
    assert check_expect(expect, trace, final, initial, stats) == []
    (pan_check,) = expect["checks"]
    wrong = {
        "path": ["Border", "Idle"],
        "commands": ["pan", "zoom"],
        "present": [{"command": "zoom"}],
        "absent": [{"to": "Translate"}],
        "stats": {"ghosts": 1},
        "checks": [[pan_check[0], "approx", [-v for v in pan_check[2]], pan_check[3]],
                   ["count.pan", "<", 1], ["sum.pan.dx", "<", 0], ["maxabs.pan.dy", ">", 100],
                   ["final.camera.rotation", "rotation_deg", [0.0, 0.0, 0.0, 1.0], 1.0]],
    }
    bad = check_expect(wrong, trace, final, initial, stats)
    assert len(bad) == 10, bad


@pytest.mark.parametrize("path", LOGS, ids=lambda p: p.stem)
def test_recording_produces_its_outcome(path: Path):
    header, trace, final, initial, stats = _replay(path)
    bad = check_expect(header["expect"], trace, final, initial, stats)
    assert not bad, f"{path.name}: {header.get('note', '')}\n  " + "\n  ".join(bad)


@pytest.mark.parametrize("path", LOGS, ids=lambda p: p.stem)
def test_recording_has_a_well_formed_expectation(path: Path):
    log = read_touchlog(path)
    assert not log.warnings
    expect = log.header.get("expect")
    assert isinstance(expect, dict), f"{path.name} has no 'expect' in its header"
    assert set(expect) <= EXPECT_KEYS, set(expect) - EXPECT_KEYS
    paths = [expect["path"]] if "path" in expect else [u["path"] for u in expect["users"].values()]
    assert ("path" in expect) != ("users" in expect), "one path, or one per person"
    assert paths and all(isinstance(p, list) and p[-1:] == ["Idle"] for p in paths)
    assert isinstance(expect["commands"], list)
    assert set(expect.get("stats", {})) <= set(COUNTERS)
    for check in expect.get("checks", []):
        assert check[0].startswith(QUANTITIES) and check[1] in OPS, check
        assert len(check) == (4 if check[1] in ("approx", "rotation_deg") else 3), check


def _cli() -> list[str]:
    exe = shutil.which("touchframe")
    return [exe] if exe else [sys.executable, "-m", "touchframe.commands.main"]


@pytest.mark.parametrize("name", ["tour", "glitch_id_swap", "back_invalid_to_translate", "sphere_resize"])
def test_cli_replay_gives_the_same_trace_and_outcome(name: str):
    path = RECORDINGS / f"{name}.jsonl"
    result = subprocess.run([*_cli(), "replay", "--trace", "--final", str(path)], cwd=ROOT,
                            capture_output=True, text=True, timeout=60)
    assert result.returncode == 0, result.stderr
    assert result.stderr == ""
    lines = [json.loads(line) for line in result.stdout.splitlines()]
    trace, final = lines[:-1], lines[-1]
    header, want_trace, want_final, initial, _ = _replay(path)
    assert trace == want_trace
    assert final == {**want_final, "clip": header.get("clip", "none")}  # the command adds the log's clip
    bad = check_expect(header["expect"], trace, final, initial, stats=None)
    assert not bad, "\n".join(bad)


def test_generator_is_reproducible(tmp_path: Path):
    result = subprocess.run([sys.executable, str(GENERATOR), "--out", str(tmp_path)], cwd=ROOT,
                            capture_output=True, text=True, timeout=120)
    assert result.returncode == 0, result.stderr
    made = sorted(p.name for p in tmp_path.iterdir())
    assert "README.md" in made and len(made) > 1
    differ = [name for name in made if not (RECORDINGS / name).is_file()
              or (tmp_path / name).read_bytes() != (RECORDINGS / name).read_bytes()]
    assert not differ, f"recordings/ is stale, rerun {GENERATOR.relative_to(ROOT)}: {differ}"
    generated_here = {p.name for p in LOGS
                      if read_touchlog(p).header.get("generator") == "tools/make_recordings.py"}
    assert generated_here <= set(made), generated_here - set(made)
