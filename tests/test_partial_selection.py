"""Selection in saved and replayed states, and partial selection (``[style] clip``): a
``replay --final`` state in selection mode draws only the fibers its regions select, and
``clip = "inside" | "between"`` draws only their parts in or between the regions; the pictures
are checked pixel by pixel."""

from __future__ import annotations

import numpy as np
import pytest
from render_rig import gl_context
from test_fiber_modes import _parsed

import touchframe
from touchframe.data.from_toml import sample_path
from touchframe.view_framing import view_rotation

FOLDER = sample_path().parent
MASK, ARCUATE = FOLDER / "brain_mask.nii.gz", FOLDER / "af_l.trk"
SIZE = (160, 120)
OBLIQUE = {"rotation": list(view_rotation("oblique")), "pan": [0.0, 0.0], "zoom": 1.3}


def _state(selection: bool, *boxes: tuple[tuple[float, float, float], float]) -> dict:
    return {"camera": OBLIQUE, "selection_mode": selection,
            "boxes": [{"center": list(c), "size": [s, s, s]} for c, s in boxes]}


def _dark(picture: np.ndarray) -> np.ndarray:
    return (picture < 100).all(axis=2)


EMPTY = ((60.0, -100.0, 70.0), 4.0)
"""A box no arcuate streamline reaches."""
THROUGH = ((-37.0, -35.0, 27.0), 12.0)
"""A box in the middle of the arcuate: some streamlines pass it, others not."""


def _fiber_ink(picture: np.ndarray, anatomy: np.ndarray) -> np.ndarray:
    """Where the fibers (lines and dots) change the anatomy's picture of the same state."""
    return np.abs(picture.astype(int) - anatomy).max(axis=2) > 40


STATES = {"all": _state(False), "none": _state(True, EMPTY, EMPTY), "some": _state(True, THROUGH, THROUGH)}
gl = pytest.fixture(scope="module", name="gl")(gl_context)


@pytest.fixture(scope="module")
def pictures():
    """Per state: (the anatomy alone, with the arcuate): the boxes are drawn in both."""
    return {name: tuple(touchframe.render(items, size=SIZE, camera=camera, fibers="both")
                        for items in ([MASK], [MASK, ARCUATE]))
            for name, camera in STATES.items()}


@pytest.mark.gl
def test_a_saved_selection_draws_only_the_selected_fibers(pictures):
    every, nothing, some = (_fiber_ink(with_fibers, anatomy).sum()
                            for anatomy, with_fibers in (pictures[k] for k in ("all", "none", "some")))
    assert every > 300  # the arcuate, lines and dots, where the cut opens the brain
    assert nothing == 0  # nothing selected: no line, no dot
    assert 50 < some < 0.85 * every


def _random_tractogram(rng: np.random.Generator, n: int):
    from touchframe.fibers.tractogram import Tractogram

    lines = []
    for _ in range(n):
        k = int(rng.integers(1, 40))
        start = rng.uniform(-30.0, 30.0, 3)
        lines.append(start + np.cumsum(rng.normal(0.0, 3.0, (k, 3)), axis=0))
    lines[0] = lines[0][:1]  # a single point
    if len(lines) > 1:
        lines[1] = np.repeat(lines[1][:1], 3, axis=0)  # zero-length segments
    return Tractogram.from_arrays(lines)


def test_compiled_clip_is_the_reference_on_random_data():
    from touchframe.fibers.clip import clip
    from touchframe.fibers.clip_query import clip_compiled
    from touchframe.fibers.select import select_bruteforce
    from touchframe.scene import Box, Sphere

    rng = np.random.default_rng(25)
    pieces_seen = 0
    for trial in range(40):
        tractogram = _random_tractogram(rng, int(rng.integers(5, 120)))
        boxes = [Box(tuple(rng.uniform(-20, 20, 3)), tuple(rng.uniform(2, 30, 3))) for _ in range(2)]
        spheres = [Sphere(tuple(rng.uniform(-20, 20, 3)), float(rng.uniform(2, 15))) for _ in range(2)]
        for regions in (boxes, spheres, boxes[:1], [boxes[0], spheres[0]], []):
            selected = select_bruteforce(tractogram, regions)
            if trial % 2:
                selected = np.flatnonzero(selected)
            for mode in ("inside", "between"):
                want, want_src = clip(tractogram, selected, regions, mode)
                got, got_src = clip_compiled(tractogram, selected, regions, mode)
                assert np.array_equal(got_src, want_src)
                assert np.array_equal(got.offsets, want.offsets)
                assert np.array_equal(got.points, want.points)  # bit for bit
                pieces_seen += got.n_streamlines
    assert pieces_seen > 500


@pytest.mark.gl
def test_clipped_pieces_replace_the_whole_selected_fibers(gl):
    """The renderer draws ``FrameState.clipped`` as the set's lines: ink inside the box, none
    along the rest of the selected fiber, none of the fiber the box misses."""
    from render_rig import fiber, scene
    from test_fiber_render import ink, line_x, pixel, render

    from renderers.base import FrameState
    from touchframe.fibers.clip_query import clip_compiled
    from touchframe.scene import Box

    s = scene(fibers=[fiber([line_x(20.0, 0.0), line_x(-20.0, 0.0)])])
    boxes = (Box((-15.0, 20.0, 0.0), (10.0, 20.0, 20.0)), Box((15.0, 20.0, 0.0), (10.0, 20.0, 20.0)))
    selected = np.array([True, False])
    (x_box, y_sel), (x_mid, _), (x_out, _), (_, y_other) = pixel(
        [(15.0, 20.0, 0.0), (0.0, 20.0, 0.0), (-35.0, 20.0, 0.0), (0.0, -20.0, 0.0)])

    def drawn(clipped=None) -> np.ndarray:
        state = FrameState(selection_mode=True, boxes=boxes, selected={"fiber": selected}, clipped=clipped)
        image, r = render(gl, s, state=state)
        r.release()
        row = ink(image)[y_sel - 1:y_sel + 2].any(axis=0)
        assert not ink(image)[y_other - 1:y_other + 2, :].any()  # the fiber the boxes miss: never
        return row

    whole = drawn()
    assert whole[x_out] and whole[x_mid] and whole[x_box]
    tractogram = s.fibers[0].tractogram
    pieces = {mode: clip_compiled(tractogram, selected, boxes, mode) for mode in ("inside", "between")}
    assert np.allclose(pieces["inside"][0].points[:, 0], [-20.0, -10.0, 10.0, 20.0])
    assert np.allclose(pieces["between"][0].points[:, 0], [-10.0, 10.0])
    inside, between = (drawn({"fiber": pieces[m][0]}) for m in ("inside", "between"))
    assert inside[x_box] and not inside[x_mid] and not inside[x_out]  # only in the boxes
    assert between[x_mid] and not between[x_out]  # from one box to the other
    assert whole.sum() > between.sum() > 0 and whole.sum() > inside.sum() > 0


@pytest.mark.gl
def test_clip_through_the_api_draws_only_the_parts_in_the_boxes():
    """The arcuate alone (on paper) with two overlapping boxes: clipped, its ink stays in the
    boxes' corner of the picture; whole, it spreads over the picture."""
    camera = _state(True, THROUGH, ((-37.0, -20.0, 35.0), 14.0))
    ink = {mode: (touchframe.render([ARCUATE], size=SIZE, camera=camera, clip=mode) < 128).all(axis=2)
           for mode in ("none", "between", "inside")}
    rows, cols = np.nonzero(ink["inside"])  # the boxes' outlines and the pieces in them
    near = np.zeros(ink["none"].shape, bool)
    near[max(0, rows.min() - 3):rows.max() + 4, max(0, cols.min() - 3):cols.max() + 4] = True
    assert (ink["none"] & ~near).sum() > 150  # whole fibers, far from the boxes
    for mode in ("between", "inside"):
        assert not (ink[mode] & ~near).any()  # clipped: nothing far from the boxes
        assert ink[mode].sum() < 0.7 * ink["none"].sum()
        assert (ink[mode] != ink["none"]).sum() > 150


def test_clip_on_render_explore_batch_replay_and_scene_files(tmp_path):
    import io

    from touchframe.commands import batch, explore, render, replay
    from touchframe.data.errors import DataError
    from touchframe.data.from_toml import load_scene, scene_from_stream

    parsed = [_parsed(m.add_arguments, str(MASK), "--clip", "between", *extra)
              for m, extra in ((render, ["--out", "x.png"]), (explore, []))]
    assert [load_scene(a.scene).style.clip for a in parsed] == ["between", "between"]
    flags = ("m.csv", "--out", str(tmp_path), "--clip", "inside")
    options = batch.options_of(_parsed(batch.add_arguments, *flags))
    assert options.style == (("clip", "inside"),)
    assert _parsed(replay.add_arguments, "log.jsonl", "--clip", "inside").clip == "inside"
    with pytest.raises(SystemExit):
        _parsed(render.add_arguments, "--clip", "half", "--out", "x.png")
    spec = scene_from_stream(io.BytesIO(b'[style]\nclip = "inside"\n'), "s.toml", tmp_path)
    assert spec.style.clip == "inside" and load_scene("sample").style.clip == "none"
    with pytest.raises(DataError) as caught:
        scene_from_stream(io.BytesIO(b'[style]\nclip = "half"\n'), "s.toml", tmp_path)
    assert "style.clip: must be one of" in str(caught.value) and "\n" not in str(caught.value)


def _log_with(tmp_path, **header) -> str:
    import json

    lines = (FOLDER.parents[1] / "recordings" / "box_drag_normal.jsonl").read_text().splitlines()
    path = tmp_path / "log.jsonl"
    path.write_text("\n".join([json.dumps({**json.loads(lines[0]), **header}), *lines[1:]]) + "\n")
    return str(path)


def test_the_log_header_clip_reaches_replay_final(tmp_path, capsys):
    import json

    from touchframe.commands import replay

    def final(*argv: str) -> dict:
        replay.run(_parsed(replay.add_arguments, *argv, "--final"))
        return json.loads(capsys.readouterr().out.splitlines()[-1])

    old = _log_with(tmp_path)
    assert final(old)["clip"] == "none"  # a log from before: whole fibers, as then
    assert final(_log_with(tmp_path, clip="inside"))["clip"] == "inside"
    assert final(_log_with(tmp_path, clip="inside"), "--clip", "between")["clip"] == "between"
    with pytest.raises(touchframe.UserError, match="header clip must be one of"):
        final(_log_with(tmp_path, clip="half"))
    replay.run(_parsed(replay.add_arguments, _log_with(tmp_path, clip="between")))
    assert "clip between" in capsys.readouterr().out


def test_recordings_write_selection_and_clip_and_the_key_cycles_it(tmp_path):
    import json

    from touchframe.commands.explorer.keys import action_for
    from touchframe.commands.explorer.kivy_app import ACTIONS
    from touchframe.commands.explorer.recording import Recorder
    from touchframe.touch_surface import Surface

    said: list[str] = []
    recorder = Recorder("mouse", said.append, header=lambda: {"selection": "spheres", "clip": "between"})
    recorder.start(tmp_path / "r.jsonl", Surface(640, 480), 0.0)
    recorder.stop(1.0)
    header = json.loads((tmp_path / "r.jsonl").read_text().splitlines()[0])
    assert header["selection"] == "spheres" and header["clip"] == "between"
    assert action_for("c") == "clip" and "clip" in ACTIONS


@pytest.mark.gl
def test_a_final_state_with_clip_renders_clipped():
    camera = _state(True, THROUGH, ((-37.0, -20.0, 35.0), 14.0))
    clipped = touchframe.render([ARCUATE], size=SIZE, camera={**camera, "clip": "inside"})
    assert np.array_equal(clipped, touchframe.render([ARCUATE], size=SIZE, camera=camera, clip="inside"))
    assert not np.array_equal(clipped, touchframe.render([ARCUATE], size=SIZE, camera=camera))
