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


def test_a_size_the_memory_cannot_hold_is_refused_up_front(tmp_path, capsys):
    """``--size 400000x400000`` (1.9 TB at ssaa 2): exit 2 at once, one line naming the bytes, the
    largest size that fits in the memory there is, and ``--tile``; with ``--tile`` the finished
    image alone is counted, and the suggestion is a size, not the flag it already has."""
    import re
    import time

    from touchframe.commands.main import main
    from touchframe.commands.render_job import available_memory

    out = tmp_path / "huge.png"
    started = time.perf_counter()
    assert main(["render", "sample", "--size", "400000x400000", "--out", str(out)]) == 2
    assert time.perf_counter() - started < 5  # before any file is read or any GL context made
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and not out.exists()
    assert "needs 1,920,000,000,000 bytes (1.9 TB: 800000x800000x3 at --ssaa 2)" in err[0]
    assert "--tile PX" in err[0]
    w, h = map(int, re.search(r"largest that fits is --size (\d+)x(\d+) \(at --ssaa 2\)", err[0]).groups())
    available = available_memory()
    assert w == h and (2 * w) * (2 * h) * 3 <= available < (2 * w + 4) * (2 * h + 4) * 3 * 1.05
    assert main(["render", "sample", "--size", "400000x400000", "--tile", "4096", "--out", str(out)]) == 2
    err = capsys.readouterr().err.strip()
    assert "needs 480,000,000,000 bytes (480.0 GB: 400000x400000x3)" in err and "--tile PX" not in err


def test_memory_problem_counts_the_supersampled_image_without_tiles():
    from pathlib import Path

    from touchframe.commands.render_job import RenderRequest, memory_problem

    tmp = Path("x.png")
    request = RenderRequest(out=tmp, size=(1000, 500), ssaa=2)
    assert memory_problem(request, available=6_000_000) is None  # 2000 x 1000 x 3 bytes: just fits
    said = memory_problem(request, available=5_999_999)
    assert said is not None and "needs 6,000,000 bytes" in said and "--size 999x499 (at --ssaa 2)" in said
    tiled = RenderRequest(out=tmp, size=(1000, 500), ssaa=2, tile=256)
    assert memory_problem(tiled, available=1_500_000) is None  # only the finished image


def test_a_tiled_render_shows_progress_per_tile_on_a_terminal(tmp_path, monkeypatch, fibers_scene):
    """``--tile`` on a terminal: the bar steps once per tile (2x2 tiles: 25 %, 50 %, 75 %, 100 %) on
    stderr and is cleared at the end; off a terminal, stderr stays empty."""
    import io

    from touchframe import progress

    class Tty(io.StringIO):
        def isatty(self):
            return True

    monkeypatch.setattr(progress, "DELAY_S", 0.0)
    stream = Tty()
    monkeypatch.setattr(progress.sys, "stderr", stream)
    run_render(shaded(fibers_scene, "--out", str(tmp_path / "t.png"), "--size", "80x60", "--ssaa", "1",
                      "--tile", "48"))
    text = stream.getvalue()
    steps = [part.split("] ")[-1].strip() for part in text.split("\r")
             if part.startswith("rendering t.png [")]
    assert steps == ["25 %", "50 %", "75 %", "100 %"] and text.endswith("\r")
    plain = io.StringIO()
    monkeypatch.setattr(progress.sys, "stderr", plain)
    run_render(shaded(fibers_scene, "--out", str(tmp_path / "u.png"), "--size", "80x60", "--ssaa", "1",
                      "--tile", "48"))
    assert plain.getvalue() == ""
