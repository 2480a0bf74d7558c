"""The first picture is framed, and a touch log replays from the camera it was recorded from.

``touchframe render sample`` and the explorer's first view of the sample are framed as a user's
own files are (oblique, ``FILL`` of the shorter side); a log's header ``camera`` is where every
replay starts (``touchframe replay``, ``render --replay``, the explorer's ``--replay``); a log
without one starts from ``Camera()``.
"""

from __future__ import annotations

import dataclasses
import io
import json
from pathlib import Path

import numpy as np
import pytest
from conftest import RECORDINGS

from devices.logreplay import LogReplay
from renderers import png
from touchframe import quaternion as qt
from touchframe.camera import Camera
from touchframe.commands.explorer.explorer import build
from touchframe.commands.explorer.options import ExploreOptions
from touchframe.data.from_toml import load_scene
from touchframe.events import DOWN, MOVE, UP, Contact
from touchframe.replay import replay
from touchframe.settings import Settings
from touchframe.touch_surface import Surface
from touchframe.touchlog import TouchLogError, make_header, parse_touchlog, read_touchlog, write_touchlog
from touchframe.view_framing import FILL, start_camera, view_rotation

TURNED = Camera(qt.normalize((0.9, 0.1, 0.3, -0.2)), (12.0, -7.5), 1.8)
WALL = Surface(1920, 1080, 1150.0, 650.0)


def _ink_box(path: Path) -> tuple[float, float, tuple[int, int]]:
    """(ink height, ink width) as shares of the picture's shorter side, and its (H, W)."""
    image, _ = png.read_png(path.read_bytes())
    ink = np.any(image < 200, axis=2)
    rows, cols = np.flatnonzero(ink.any(axis=1)), np.flatnonzero(ink.any(axis=0))
    short = min(ink.shape)
    return (rows[-1] - rows[0] + 1) / short, (cols[-1] - cols[0] + 1) / short, ink.shape


@pytest.mark.gl
def test_render_sample_is_framed_oblique_to_90_percent_of_the_shorter_side(tmp_path, cli):
    out = tmp_path / "sample.png"
    result = cli("render", "sample", "--size", "220x180", "--ssaa", "1", "--out", str(out))
    assert result.returncode == 0, result.stderr
    height, width, shape = _ink_box(out)
    assert shape == (180, 220)
    assert height == pytest.approx(FILL, abs=0.03), (height, width)  # 180 px tall: the height limits
    assert width < 220 / 180  # and the sample is not cut at the sides
    spec = load_scene("sample")
    camera = start_camera(spec, spec.bounds(include_tractograms=False), 220 / 180, Settings())
    assert camera.rotation == pytest.approx(view_rotation("oblique")) and camera.zoom > 1.5
    top = tmp_path / "top.png"  # another view of the sample is framed as well
    assert cli("render", "sample", "--view", "top", "--size", "220x180", "--ssaa", "1",
               "--out", str(top)).returncode == 0
    assert _ink_box(top)[0] == pytest.approx(FILL, abs=0.03)


def _log(camera: Camera | None, contacts=()) -> str:
    header = make_header(WALL, **({} if camera is None else {"camera": camera.to_json()}))
    return "\n".join([json.dumps(header), *(json.dumps(c._asdict()) for c in contacts)]) + "\n"


def test_the_header_camera_is_the_logs_start_camera_and_is_checked():
    log = parse_touchlog(io.StringIO(_log(TURNED)), "turned.jsonl")
    assert log.start_camera.rotation == pytest.approx(TURNED.rotation, abs=1e-12)
    assert (log.start_camera.pan, log.start_camera.zoom) == (TURNED.pan, TURNED.zoom)
    assert parse_touchlog(io.StringIO(_log(None)), "plain.jsonl").start_camera is None
    for bad, said in (({"rotation": [0, 0, 0, 0]}, "camera.rotation"),
                      ({"rotation": [1, 0, 0, 0], "zoom": -1}, "camera.zoom"),
                      ({"rotation": [1, 0, 0, 0], "pan": [1]}, "camera.pan"), ([1, 2], "object")):
        header = {**make_header(WALL), "camera": bad}
        with pytest.raises(TouchLogError) as err:
            parse_touchlog(io.StringIO(json.dumps(header) + "\n"), "bad.jsonl")
        assert str(err.value).startswith("bad.jsonl:1: header camera") and said in str(err.value)
        assert "\n" not in str(err.value)


def _pan_contacts() -> list[Contact]:
    """A left-edge drag of 0.1 of the width: a pan."""
    xs = [0.02 + 0.01 * i for i in range(11)]
    moves = [Contact(0.3 + 0.02 * i, 1, MOVE, x, 0.5) for i, x in enumerate(xs)]
    return [Contact(0.0, 1, DOWN, xs[0], 0.5), *moves, Contact(0.6, 1, UP, xs[-1], 0.5)]


def test_replay_starts_from_the_header_camera_else_from_camera(tmp_path, cli):
    turned, plain = tmp_path / "turned.jsonl", tmp_path / "plain.jsonl"
    turned.write_text(_log(TURNED, _pan_contacts()))
    plain.write_text(_log(None, _pan_contacts()))
    finals = {}
    for path in (turned, plain):
        result = cli("replay", "--final", str(path))
        assert result.returncode == 0, result.stderr
        finals[path.name] = json.loads(result.stdout.splitlines()[-1])["camera"]
    start = read_touchlog(turned).start_camera
    assert finals["turned.jsonl"]["rotation"] == pytest.approx(list(start.rotation))
    assert finals["turned.jsonl"]["zoom"] == TURNED.zoom
    assert finals["plain.jsonl"]["rotation"] == [1.0, 0.0, 0.0, 0.0] and finals["plain.jsonl"]["zoom"] == 1.0
    # the same pan, in mm at the centre plane: divided by the zoom it was made at
    pan_turned, pan_plain = finals["turned.jsonl"]["pan"], finals["plain.jsonl"]["pan"]
    assert pan_plain[0] > 10
    assert pan_turned[0] - TURNED.pan[0] == pytest.approx(pan_plain[0] / TURNED.zoom, rel=1e-6)


@pytest.mark.gl
def test_render_replay_starts_from_the_header_camera(tmp_path, cli):
    """An empty log that records a camera renders as ``--camera`` with that camera does."""
    log, cam = tmp_path / "start.jsonl", tmp_path / "cam.json"
    write_touchlog(log, make_header(WALL, camera=TURNED.to_json()), [])
    cam.write_text(json.dumps(read_touchlog(log).start_camera.to_json()))
    pictures = []
    for how in (("--replay", str(log)), ("--camera", str(cam))):
        out = tmp_path / f"{how[0][2:]}.png"
        result = cli("render", "sample", *how, "--size", "96x80", "--ssaa", "1", "--out", str(out))
        assert result.returncode == 0, result.stderr
        pictures.append(png.read_png(out.read_bytes())[0])
    assert np.array_equal(*pictures) and np.any(pictures[0] < 200)


@pytest.fixture(scope="module")
def sample():
    spec = load_scene("sample")
    return spec, spec.bounds(include_tractograms=False)


def test_the_explorers_recording_writes_its_start_camera_and_replays_from_it(sample, tmp_path):
    spec, bounds = sample
    ex = build(ExploreOptions(out_dir=str(tmp_path)), spec, bounds, None, "mouse", None, (880, 720))
    first = ex.driver.session.scene.camera  # the sample's first view: framed, oblique
    assert first.rotation == pytest.approx(view_rotation("oblique"))
    assert first == start_camera(spec, bounds, 880 / 720, Settings())
    session = ex.driver.session
    session.scene = dataclasses.replace(session.scene, camera=TURNED)  # moved before recording
    ex.recorder.start(tmp_path / "rec.jsonl", ex.driver.session.surface, 0.0)
    ex.recorder.stop(1.0)
    log = read_touchlog(tmp_path / "rec.jsonl")
    assert log.start_camera.rotation == pytest.approx(TURNED.rotation, abs=1e-12)  # where recording started
    assert (log.start_camera.pan, log.start_camera.zoom) == (TURNED.pan, TURNED.zoom)

    replayed = build(ExploreOptions(replay=str(tmp_path / "rec.jsonl")), spec, bounds,
                     LogReplay.from_path(tmp_path / "rec.jsonl"), "replay", None, (880, 720))
    assert replayed.driver.session.scene.camera == log.start_camera
    plain = tmp_path / "plain.jsonl"
    write_touchlog(plain, make_header(WALL), [])
    old = build(ExploreOptions(replay=str(plain)), spec, bounds, LogReplay.from_path(plain), "replay", None,
                (880, 720))
    assert old.driver.session.scene.camera == Camera()  # a log from before logs recorded a camera


def test_the_tour_starts_from_the_samples_first_view_on_its_wall(sample):
    spec, bounds = sample
    log = read_touchlog(RECORDINGS / "tour.jsonl")
    framed = start_camera(spec, bounds, log.surface.aspect, Settings())
    start = log.start_camera
    assert start.rotation == pytest.approx(framed.rotation, abs=1e-5)
    assert start.pan == pytest.approx(framed.pan, abs=1e-5)
    assert start.zoom == pytest.approx(framed.zoom, abs=1e-5)
    _, final, _ = replay([], log.surface, camera=start)
    assert final["camera"]["zoom"] == start.zoom
