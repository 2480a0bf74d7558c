"""``touchframe render`` through ``touchframe.commands.render.run_render`` (the lead wires argparse)."""

from __future__ import annotations

import argparse
import json

import numpy as np
import pytest
from conftest import RECORDINGS

from renderers import png
from touchframe.commands.render import add_arguments, camera_from_json, parse_size
from touchframe.commands.render import run as run_render
from touchframe.console import UserError

pytestmark = pytest.mark.gl


def args(*argv: str) -> argparse.Namespace:
    parser = argparse.ArgumentParser()
    add_arguments(parser)
    return parser.parse_args(list(argv))


def shaded(*argv: str) -> argparse.Namespace:
    """``args`` with ``--renderer shaded``: these tests were written against the shaded renderer,
    the default until issue 13 made the illustrative one the default."""
    return args(*argv, "--renderer", "shaded")


@pytest.fixture
def fibers_scene(tmp_path):
    """The sample's three tractograms without its volumes: no iso-surface extraction needed."""
    from touchframe.data.from_toml import sample_path

    folder = sample_path().parent
    path = tmp_path / "fibers.toml"
    path.write_text("".join(f'[[tractogram]]\nname = "{n}"\nfile = "{folder / f}"\n\n' for n, f in (
        ("arcuate_left", "af_l.trk"), ("corticospinal_right", "cst_r.trk"),
        ("forceps_major", "cc_forceps_major.tck"))))
    return str(path)


def test_whole_sample(tmp_path):
    """The embedded sample with its surfaces (needs renderers.isosurface.extract)."""
    out = tmp_path / "sample.png"
    assert run_render(args("--out", str(out), "--size", "64x48", "--ssaa", "1")) == 0
    image, _ = png.read_png(out.read_bytes())
    assert image.shape == (48, 64, 3) and np.any(image != 255)


def test_png_with_dpi_and_memory(tmp_path, capsys, fibers_scene):
    out = tmp_path / "sample.png"
    assert run_render(shaded(fibers_scene, "--out", str(out), "--size", "96x72", "--ssaa", "2",
                             "--dpi", "150", "--memory")) == 0
    image, dpi = png.read_png(out.read_bytes())
    assert image.shape == (72, 96, 3) and dpi == pytest.approx(150, abs=0.02)
    assert np.any(image != 255)  # the fibers at least
    text = capsys.readouterr().out
    assert text.startswith(f"wrote {out}: 96x72 px")
    assert "target:color" in text and "fibers:arcuate_left" in text
    total = next(line for line in text.splitlines() if line.startswith("total"))
    rows = [line.split() for line in text.splitlines()[2:] if line and not line.startswith("total")]
    assert int(total.split()[1]) == sum(int(r[2]) for r in rows if r[2].isdigit())


def test_bw_is_one_bit(tmp_path, fibers_scene):
    out = tmp_path / "bw.png"
    run_render(shaded(fibers_scene, "--out", str(out), "--size", "64x48", "--ssaa", "1", "--bw"))
    image, _ = png.read_png(out.read_bytes())
    assert image.dtype == bool and image.shape == (48, 64)


def test_camera_file_and_replay(tmp_path, fibers_scene):
    final = {"state": "Idle", "camera": {"rotation": [1, 0, 0, 0], "pan": [0, 0], "zoom": 3.0}}
    cam = tmp_path / "cam.json"
    cam.write_text(json.dumps(final))
    zoomed, plain = tmp_path / "z.png", tmp_path / "p.png"
    run_render(shaded(fibers_scene, "--out", str(zoomed), "--size", "64x48", "--ssaa", "1",
                    "--camera", str(cam)))
    run_render(shaded(fibers_scene, "--out", str(plain), "--size", "64x48", "--ssaa", "1"))
    ink = [(~np.all(png.read_png(p.read_bytes())[0] == 255, axis=2)).sum() for p in (zoomed, plain)]
    assert ink[0] > 3 * ink[1]  # zoom 3 magnifies the fibers
    log = sorted(RECORDINGS.glob("*.jsonl"))[0]
    out = tmp_path / "r.png"
    assert run_render(shaded(fibers_scene, "--out", str(out), "--size", "64x48", "--ssaa", "1",
                           "--replay", str(log))) == 0
    assert out.exists()


def test_forced_tiles_match(tmp_path, fibers_scene):
    whole, tiled = tmp_path / "w.png", tmp_path / "t.png"
    run_render(shaded(fibers_scene, "--out", str(whole), "--size", "80x60", "--ssaa", "2"))
    run_render(shaded(fibers_scene, "--out", str(tiled), "--size", "80x60", "--ssaa", "2", "--tile", "40"))
    a, b = (png.read_png(p.read_bytes())[0].astype(int) for p in (whole, tiled))
    diff = np.abs(a - b).max(axis=2)
    assert (diff > 0).mean() < 0.005  # edge pixels only (renderers/view.py: tiles and rounding)


def test_user_errors(tmp_path):
    assert parse_size("880x720") == (880, 720)
    for bad in ("880", "0x5", "ax3"):
        with pytest.raises(UserError, match="--size"):
            parse_size(bad)
    with pytest.raises(UserError, match="--ssaa"):
        run_render(args("--out", str(tmp_path / "x.png"), "--ssaa", "5"))
    with pytest.raises(UserError, match="does not exist"):
        run_render(args("--out", str(tmp_path / "no" / "x.png")))
    with pytest.raises(UserError, match="unknown renderer"):
        run_render(args("--out", str(tmp_path / "x.png"), "--size", "8x8", "--renderer", "nope"))
    for bad in ({"rotation": [0, 0, 0, 0]}, {"rotation": [1, 0, 0, 0], "zoom": -1}, [1, 2],
                {"rotation": [1, 0, 0, 0], "pan": [0]}):
        with pytest.raises(UserError, match="camera"):
            camera_from_json(bad, "c.json")
    assert not list(tmp_path.glob("*.png"))
