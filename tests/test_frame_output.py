"""One-channel output: the illustrative renderer draws a gray picture into ``ink`` (R8), the frame
expands it to RGB in ``resolve``; the choice (no GL), then pixels on llvmpipe against the RGBA path."""

from __future__ import annotations

import numpy as np
import pytest
from render_rig import BOUNDS, RED, fiber, gl_context, projection, scene, sphere_mesh

from renderers.base import FrameState, RendererError, RenderScene
from renderers.frame import OffscreenFrame, needs_resolve
from renderers.gl import TARGETS
from renderers.illustrative import IllustrativeRenderer
from renderers.illustrative.fibers import FiberStyle
from renderers.illustrative.output import monochrome, output_target
from touchframe import quaternion as qt
from touchframe.camera import Camera
from touchframe.commands.bench.render import Resolve
from touchframe.gestures.overlay import Overlay, PlaneLine

TURNED = Camera(qt.normalize((0.9, 0.3, 0.25, 0.1)))
FIBER = ((-40.0, -20.0, 35.0), (0.0, 5.0, 40.0), (40.0, 20.0, 35.0))
"""A streamline in front of the sphere (the eye looks down -z from +z)."""
GRAY_FIBER = (0.3, 0.3, 0.3, 1.0)


# -- the choice (no GL) ---------------------------------------------------------------------------


def test_gray_scenes_get_ink_and_any_colour_gets_color():
    bw, coloured = FiberStyle(), FiberStyle(bw=False)
    red = scene([sphere_mesh()], [fiber([FIBER], RED)])
    assert TARGETS["ink"].components == 1 and TARGETS["ink"].bytes_per_pixel == 1
    assert monochrome(red, bw)  # black ink: the set's own red is not drawn
    assert output_target(red, bw) == "ink" and output_target(red, coloured) == "color"
    assert output_target(scene([], [fiber([FIBER], GRAY_FIBER)]), coloured) == "ink"  # gray stays gray
    cream = RenderScene(BOUNDS, (sphere_mesh(),), background=(1.0, 0.98, 0.9))
    assert output_target(cream, bw) == "color"
    assert output_target(RenderScene(BOUNDS, background=(0.9, 0.9, 0.9)), bw) == "ink"
    assert output_target(None, bw) == "color"  # before prepare: what callers always got
    assert output_target(red, bw, "color") == "color" and output_target(cream, bw, "ink") == "ink"
    with pytest.raises(RendererError, match="illustrative output must be one of"):
        output_target(red, bw, "rgb")


def test_renderer_output_follows_the_scene_and_the_fiber_style_live():
    r = IllustrativeRenderer()
    assert r.output_targets == ("color",)  # not prepared
    r.scene = scene([sphere_mesh()], [fiber([FIBER], RED)])
    assert r.output_targets == ("color",)  # no supersampled frame: ink would need a copy pass
    r.output = "ink"
    assert r.output_targets == ("ink",) and needs_resolve(r, 1)
    r.fibers = FiberStyle(bw=False)
    assert r.output_targets == ("ink",)  # forced
    r.output = "auto"
    assert r.output_targets == ("color",) and not needs_resolve(r, 1) and needs_resolve(r, 2)


# -- pixels ---------------------------------------------------------------------------------------

gl = pytest.fixture(scope="module", name="gl")(gl_context)


def made(gl) -> set[str]:
    return {e.name.removeprefix("target:") for e in gl.targets.memory()}


def render(gl, s, output="auto", size=(120, 96), ssaa=1, camera=None, fibers=None, **kw):
    """(image, targets made) of a fresh frame of ``s``; ``output`` forces the path."""
    gl.targets.release()  # targets outlive a frame of the same size: start from none
    r = IllustrativeRenderer(output=output, fibers=fibers or FiberStyle(moving_tolerance_mm=None))
    frame = OffscreenFrame(gl)
    try:
        r.prepare(gl, s)
        image = frame.render(r, projection(camera, size[0] / size[1]), size, ssaa, **kw)
        return image, made(gl)
    finally:
        frame.release()
        r.release()


@pytest.mark.gl
@pytest.mark.parametrize("ssaa", [1, 2])
def test_ink_frame_equals_the_rgba_frame_with_a_quarter_of_the_output_bytes(gl, ssaa):
    s = scene([sphere_mesh()], [fiber([FIBER], RED)])
    auto, auto_targets = render(gl, s, ssaa=ssaa, camera=TURNED)
    assert ("ink" in auto_targets) == (ssaa > 1)  # auto: ink only where the resolve runs anyway
    ink, ink_targets = render(gl, s, "ink", ssaa=ssaa, camera=TURNED)
    rgba, rgba_targets = render(gl, s, "color", ssaa=ssaa, camera=TURNED)
    assert np.array_equal(auto, ink)
    assert "ink" in ink_targets and "color" not in ink_targets and "resolve" in ink_targets
    assert "color" in rgba_targets and "ink" not in rgba_targets
    assert ("resolve" in rgba_targets) == (ssaa > 1)
    assert np.abs(ink.astype(int) - rgba).max() <= 1
    assert np.array_equal(ink[..., 0], ink[..., 1]) and np.array_equal(ink[..., 0], ink[..., 2])
    dark = (ink[..., 0] < 128).mean()
    assert 0.01 < dark < 0.5, dark  # strokes, silhouettes and the fiber are there
    if ssaa > 1:
        assert len(np.unique(ink)) > 2  # the box filter's gray levels survive the one channel


@pytest.mark.gl
def test_overlays_still_draw_in_colour_on_ink(gl):
    lines = (PlaneLine("x", 0.9, 0.3, True), PlaneLine("y", -0.2, 0.8, True),
             PlaneLine("z", 0.0, -0.9, False))
    ov = Overlay("PlaneChoose", (0.05, 0.1), plane_lines=lines, plane_origin=(0.5, 0.5), chosen_plane="x")
    state = FrameState(overlay=ov)
    s = scene([sphere_mesh()])
    for ssaa in (1, 2):
        image, targets = render(gl, s, "ink", size=(200, 200), ssaa=ssaa, state=state)
        assert "ink" in targets and "color" not in targets
        accent = image[..., 2].astype(int) - image[..., 0] > 60  # the chosen plane's line is blue
        x, y = 100 + 0.5 * 0.9 * 40, 100 - 0.5 * 0.3 * 40
        assert accent[int(y) - 1:int(y) + 2, int(x) - 1:int(x) + 2].any(), ssaa
        rgba, _ = render(gl, s, "color", size=(200, 200), ssaa=ssaa, state=state)
        assert np.abs(image.astype(int) - rgba).max() <= 1


@pytest.mark.gl
def test_anaglyph_with_ink_output(gl):
    s = scene([sphere_mesh()])
    from renderers.anaglyph import Stereo

    ink, targets = render(gl, s, "ink", anaglyph=Stereo(0.25))
    rgba, _ = render(gl, s, "color", anaglyph=Stereo(0.25))
    assert {"ink", "resolve", "anaglyph"} <= targets and "color" not in targets
    assert np.abs(ink.astype(int) - rgba).max() <= 1
    assert np.any(ink[..., 0] != ink[..., 1])  # two eyes: red and cyan differ where the parallax is
    assert np.array_equal(ink[..., 1], ink[..., 2])


@pytest.mark.gl
@pytest.mark.parametrize("ssaa", [1, 2])
def test_tiled_ink_render_equals_the_untiled_one(gl, ssaa):
    s = scene([sphere_mesh()])
    whole, _ = render(gl, s, "ink", size=(160, 128), ssaa=ssaa, camera=TURNED)
    gl.targets.release()
    r = IllustrativeRenderer(output="ink")
    frame = OffscreenFrame(gl)
    r.prepare(gl, s)
    tile = ssaa * 64 + 2 * r.overlap_px  # 64 image px of core per tile: 3 x 2 tiles
    tiled = frame.render(r, projection(TURNED, 160 / 128), (160, 128), ssaa, max_tile=tile)
    assert frame.last_plan is not None and len(frame.last_plan.origins()) > 1
    assert "ink" in made(gl) and "color" not in made(gl)
    frame.release()
    r.release()
    diff = np.abs(whole.astype(int) - tiled)
    assert (diff > 1).mean() < 0.005, (diff > 1).mean()  # tile seams: float32 rounding (renderers/view.py)


@pytest.mark.gl
def test_a_coloured_fiber_set_switches_to_color(gl):
    s = scene([sphere_mesh()], [fiber([FIBER], RED)])
    coloured = FiberStyle(bw=False, line_px=3.0, moving_tolerance_mm=None)
    image, targets = render(gl, s, fibers=coloured)
    assert "color" in targets and "ink" not in targets and "resolve" not in targets  # ssaa 1: no copy
    red = (image[..., 0].astype(int) > 200) & (image[..., 1] < 60) & (image[..., 2] < 60)
    assert red.sum() > 20, red.sum()


@pytest.mark.gl
def test_bench_resolve_copies_ink_at_ssaa_1_and_nothing_for_rgb(gl):
    s = scene([sphere_mesh()])
    gl.targets.release()
    r = IllustrativeRenderer(output="ink")
    r.prepare(gl, s)
    assert Resolve.wanted(gl, IllustrativeRenderer(output="color", scene=s), 1) is None
    resolve = Resolve.wanted(gl, r, 1)
    assert resolve is not None
    gl.targets.resize((64, 48), (64, 48))
    fbo = gl.targets.framebuffer(r.output_targets)
    fbo.use()
    fbo.clear(0.4, 0.9, 0.9, 1.0)  # R8: only r is kept
    resolve()
    data = gl.targets.framebuffer(("resolve",)).read(components=4, alignment=1)
    pixels = np.frombuffer(data, np.uint8).reshape(-1, 4)
    assert np.all(pixels == (102, 102, 102, 255))  # 0.4 * 255 rounded, in every channel, opaque
    assert made(gl) == {"ink", "resolve"}
    resolve.release()
    r.release()


@pytest.mark.gl
def test_render_memory_lists_ink_not_color(tmp_path, capsys):
    """``touchframe render --memory`` on the sample's tractograms (no volumes: fast)."""
    import argparse

    from renderers.png import read_png
    from touchframe.commands.render import add_arguments
    from touchframe.commands.render import run as run_render
    from touchframe.data.from_toml import sample_path

    folder = sample_path().parent
    toml = tmp_path / "fibers.toml"
    sets = (("arcuate_left", "af_l.trk"), ("forceps_major", "cc_forceps_major.tck"))
    toml.write_text("".join(f'[[tractogram]]\nname = "{n}"\nfile = "{folder / f}"\n\n' for n, f in sets))
    parser = argparse.ArgumentParser()
    add_arguments(parser)
    out = tmp_path / "fibers.png"
    assert run_render(parser.parse_args([str(toml), "--out", str(out), "--size", "96x72", "--ssaa", "2",
                                         "--memory", "--renderer", "illustrative"])) == 0
    rows = {line.split()[0]: int(line.split()[2]) for line in capsys.readouterr().out.splitlines()
            if line.startswith("target:")}
    assert rows["target:ink"] == 192 * 144 and rows["target:resolve"] == 96 * 72 * 4
    assert "target:color" not in rows
    image, _ = read_png(out.read_bytes())
    assert image.shape == (72, 96, 3) and np.any(image < 128) and np.any(image == 255)
    assert np.array_equal(image[..., 0], image[..., 2])  # gray: the ink expanded to RGB
