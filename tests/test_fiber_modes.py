"""``[style] fibers = "lines" | "endpoints" | "both"``: the streamlines' end points as pen-and-ink
dots on the context surface (snapped within ``endpoint_snap_mm``), through the API, the command
lines and scene files; the pictures are checked pixel by pixel."""

from __future__ import annotations

import argparse

import numpy as np
import pytest
from render_rig import gl_context

import touchframe
from touchframe.data.errors import DataError
from touchframe.data.from_toml import load_scene, sample_path, scene_from_stream
from touchframe.fibers.ends import snap_to_mesh, snap_to_volume

FOLDER = sample_path().parent
MASK, ARCUATE = FOLDER / "brain_mask.nii.gz", FOLDER / "af_l.trk"
SIZE = (160, 120)
gl = pytest.fixture(scope="module", name="gl")(gl_context)
NOTHING_SELECTED = {"camera": {"rotation": [1, 0, 0, 0], "pan": [0, 0], "zoom": 1.0}, "selection_mode": True,
                    "boxes": [{"center": [60.0, -100.0, 70.0], "size": [4.0, 4.0, 4.0]}]}


def _dark(picture: np.ndarray) -> np.ndarray:
    return (picture < 100).all(axis=2)


@pytest.fixture(scope="module")
def pictures():
    anatomy = touchframe.render(MASK, size=SIZE)
    return {"anatomy": anatomy, **{mode: touchframe.render([MASK, ARCUATE], size=SIZE, fibers=mode)
                                   for mode in ("lines", "endpoints", "both")}}


@pytest.mark.gl
def test_end_points_change_the_picture(pictures):
    anatomy = _dark(pictures["anatomy"])
    lines, ends, both = (_dark(pictures[m]) for m in ("lines", "endpoints", "both"))
    # the framing is the anatomy's, so what the fibers add is where they differ from it
    line_ink, dot_ink = lines & ~anatomy, ends & ~anatomy
    assert line_ink.sum() > 60 and dot_ink.sum() > 50
    assert np.mean(pictures["endpoints"] != pictures["lines"]) > 0.02  # lines gone, dots drawn
    assert (dot_ink & both).sum() >= 0.7 * dot_ink.sum()  # both: the dots stay
    assert (line_ink & both).sum() >= 0.5 * line_ink.sum()  # ... and so do most lines
    assert (both & ~anatomy).sum() > max(line_ink.sum(), dot_ink.sum())


@pytest.mark.gl
def test_scene_dots_sit_where_placed_and_selection_applies(gl):
    """A set in ``endpoints`` mode: dots where ``FiberSet.ends`` puts them (on the surface), of
    ``endpoint_mm`` radius, no line; in selection mode only the selected streamline's dots."""
    from dataclasses import replace

    from render_rig import fiber, scene
    from test_fiber_render import ink, line_x, pixel, plane, render

    from renderers.base import FrameState, RenderStyle
    from renderers.illustrative import IllustrativeRenderer
    from renderers.illustrative.fibers import FiberStyle

    lines = [line_x(20.0, -8.0, half=30.0), line_x(-20.0, -8.0, half=30.0)]  # 3 mm under the plane
    placed = np.array([[-30.0, 20.0, -5.0], [30.0, 20.0, -5.0], [-30.0, -20.0, -5.0], [30.0, -20.0, -5.0]])
    fibers = replace(fiber(lines), mode="endpoints", ends=placed)
    s = replace(scene([plane(z=-5.0)], [fibers]), style=RenderStyle(endpoint_mm=4.0))
    style = FiberStyle(moving_tolerance_mm=None)
    image, r = render(gl, s, IllustrativeRenderer(fibers=style))
    for x, y in pixel(placed):
        assert ink(image)[y - 1:y + 2, x - 1:x + 2].sum() >= 7  # an ink dot at each placed end
    bare, plain = render(gl, replace(s, fibers=()), IllustrativeRenderer(fibers=style))
    (cx, cy), = pixel([(0.0, 20.0, -5.0)])
    assert not (ink(image) & ~ink(bare))[cy - 1:cy + 2, cx - 8:cx + 8].any()  # no line between them
    r.release()
    plain.release()
    state = FrameState(selection_mode=True, selected={"fiber": np.array([True, False])})
    image, r = render(gl, s, IllustrativeRenderer(fibers=style), state=state)
    (x0, y0), _, (x1, y1), _ = pixel(placed)
    assert ink(image)[y0 - 1:y0 + 2, x0 - 1:x0 + 2].sum() >= 7  # the selected streamline's dot
    assert not (ink(image) & ~ink(bare))[y1 - 3:y1 + 4, x1 - 3:x1 + 4].any()  # the other's: none
    r.release()


@pytest.mark.gl
def test_dot_size_is_a_setting_in_mm(tmp_path):
    def scene(mm: float) -> str:
        path = tmp_path / f"dots{mm}.toml"
        path.write_text(f'[style]\nfibers = "endpoints"\nendpoint_mm = {mm}\n\n'
                        f'[[context]]\nname = "brain"\nfile = "{MASK}"\nlabel = 1\n\n'
                        f'[[tractogram]]\nfile = "{ARCUATE}"\n')
        return str(path)

    small, big = (_dark(touchframe.render(scene(mm), size=SIZE, view="left")) for mm in (1.0, 3.0))
    assert big.sum() > small.sum() + 50


def test_snap_onto_a_volume_iso_surface_and_a_mesh():
    grid = np.arange(64, dtype=np.float64)
    xyz = np.stack(np.meshgrid(grid, grid, grid, indexing="ij"), axis=-1)
    field = 100.0 - np.linalg.norm(xyz - 32.0, axis=-1)  # iso 80: a sphere of radius 20 round (32, 32, 32)
    affine = np.diag([2.0, 2.0, 2.0, 1.0])  # 2 mm voxels: radius 40 mm round (64, 64, 64) mm
    ends = np.array([[64.0, 64.0, 64.0 + 37.0], [64.0 + 43.0, 64.0, 64.0], [64.0, 64.0, 64.0 + 70.0]])
    moved, distance = snap_to_volume(ends, field, affine, 80.0, snap_mm=6.0)
    radius = np.linalg.norm(moved - 64.0, axis=1)
    assert radius[:2] == pytest.approx([40.0, 40.0], abs=0.1)
    assert distance[:2] == pytest.approx([3.0, 3.0], abs=0.1)
    assert np.isinf(distance[2])  # 30 mm from the surface: stays where it is
    vertices = np.array([[0.0, 0.0, 0.0], [10.0, 0.0, 0.0]])
    moved, distance = snap_to_mesh(np.array([[9.0, 1.0, 0.0], [40.0, 0.0, 0.0]]), vertices, 5.0)
    assert np.allclose(moved[0], [10.0, 0.0, 0.0]) and np.isinf(distance[1])


def test_style_keys_in_scene_files_and_one_line_errors(tmp_path):
    good = (b'[style]\nfibers = "both"\nendpoint_snap_mm = 4.0\n\n[[tractogram]]\nfile = "a.trk"\n\n'
            b'[[tractogram]]\nfile = "b.trk"\nfibers = "endpoints"\n')
    import io

    spec = scene_from_stream(io.BytesIO(good), "s.toml", tmp_path)
    assert [t.mode(spec.style) for t in spec.tractograms] == ["both", "endpoints"]
    assert spec.style.endpoint_snap_mm == 4.0 and spec.style.endpoint_mm == 1.5
    one = b'[[tractogram]]\nfile = "a.trk"\n'
    for text, message in ((b'[style]\nfibers = "dots"\n', "style.fibers: must be one of"),
                          (one + b"fibers = 1\n", "tractogram[1].fibers: must be a string"),
                          (one + b'fibers = "ends"\n', "tractogram[1].fibers: must be one of"),
                          (b"[style]\nendpoint_mm = 0\n", "style.endpoint_mm: must be positive"),
                          (b"[style]\nendpoint_snap_mm = -1\n", "endpoint_snap_mm: must be at least 0")):
        with pytest.raises(DataError) as caught:
            scene_from_stream(io.BytesIO(text), "s.toml", tmp_path)
        assert message in str(caught.value) and "\n" not in str(caught.value)


def _parsed(add_arguments, *argv: str) -> argparse.Namespace:
    parser = argparse.ArgumentParser()
    add_arguments(parser)
    return parser.parse_args(list(argv))


def test_fibers_flag_on_render_explore_and_batch(tmp_path):
    from touchframe.commands import batch, explore, render

    for module in (render, explore):
        args = _parsed(module.add_arguments, str(MASK), str(ARCUATE), "--fibers", "endpoints",
                       *(["--out", "x.png"] if module is render else []))
        assert args.scene.style == (("fibers", "endpoints"),)
        spec = load_scene(args.scene)
        assert spec.style.fibers == "endpoints" and spec.tractograms[0].mode(spec.style) == "endpoints"
    flags = ("m.csv", "--out", str(tmp_path), "--fibers", "both")
    options = batch.options_of(_parsed(batch.add_arguments, *flags))
    assert options.style == (("fibers", "both"),)
    with pytest.raises(SystemExit):
        _parsed(render.add_arguments, "--fibers", "dots", "--out", "x.png")
    with pytest.raises(touchframe.UserError, match="fibers must be one of"):
        touchframe.render("sample", fibers="dots")
    with pytest.raises(touchframe.UserError, match="clip must be one of"):
        touchframe.render("sample", clip="half")


def test_the_fibers_key_cycles_the_modes():
    from touchframe.commands.explorer.keys import action_for
    from touchframe.commands.explorer.kivy_app import ACTIONS

    assert action_for("e") == "fibers" and "fibers" in ACTIONS
