"""``touchframe bench render``: the JSON it prints, its floors, and its one-line errors."""

from __future__ import annotations

import argparse
import json
import subprocess
import sys

import pytest
from render_rig import fiber, gl_context, projection, scene, sphere_mesh

from renderers import registry
from renderers.frame import OffscreenFrame
from touchframe.commands.bench.render import run as run_bench_render
from touchframe.console import UserError
from touchframe.instrument import NULL, EventLog, pass_stage

pytestmark = pytest.mark.gl
gl = pytest.fixture(scope="module", name="gl")(gl_context)


def bench_args(**kw) -> argparse.Namespace:
    base = {"size": "880x720", "ssaa": 1, "renderer": None, "runs": 10, "json": True}
    return argparse.Namespace(**{**base, **kw})


def test_json_keys_and_floors():
    """Through the CLI, as a user runs it: one JSON object, positive times, floors <= the frame."""
    done = subprocess.run([sys.executable, "-m", "touchframe", "bench", "render", "--size", "160x120",
                           "--runs", "3", "--json", "--renderer", "shaded"], capture_output=True, text=True,
                          timeout=300)
    assert done.returncode == 0, done.stderr
    r = json.loads(done.stdout)
    for key in ("size", "ssaa", "triangles", "ms_median", "baseline_ms_median", "passes", "floors",
                "fiber_points", "isosurface"):
        assert key in r
    assert r["size"] == [160, 120] and r["ssaa"] == 1
    assert r["triangles"] > 0 and r["fiber_points"] > 0
    assert r["ms_median"] > 0 and r["baseline_ms_median"] > 0
    assert set(r["passes"]) == {"surfaces", "fibers", "translucent"}  # the shaded renderer's PASSES
    assert all(ms > 0 for ms in r["passes"].values())
    for name in ("trivial", "fetch16"):
        assert 0 < r["floors"][name] <= r["ms_median"], name
    # the depth-only draw of the same meshes is most of a shaded frame (~80 %, 160x120,
    # llvmpipe); two medians of a few runs on a shared 2-core runner were seen 1.4x apart
    # (72 vs 51 ms), so this only checks the floor is the same order as the frame, not above it
    assert 0 < r["floors"]["depth"] <= 2.0 * r["ms_median"]
    assert r["baseline_ms_median"] == r["floors"]["trivial"]
    assert {row["stride"] for row in r["isosurface"]} == {1, 2, 4}
    assert all(row["ms_median"] > 0 for row in r["isosurface"])


@pytest.mark.parametrize("kw, message", [
    ({"size": "0x120"}, "--size"), ({"size": "big"}, "--size"), ({"ssaa": 5}, "--ssaa"),
    ({"runs": 0}, "--runs"), ({"size": "20000x100"}, "largest target"),
    ({"mesh_triangles": 10}, "--mesh-triangles must be at least 1000"),
])
def test_bad_arguments_are_one_line_user_errors(kw, message):
    with pytest.raises(UserError, match=message) as info:
        run_bench_render(bench_args(**kw))
    assert "\n" not in str(info.value)


def test_bad_size_exits_2():
    done = subprocess.run([sys.executable, "-m", "touchframe", "bench", "render", "--size", "12by3"],
                          capture_output=True, text=True, timeout=60)
    assert done.returncode == 2
    assert done.stderr.count("\n") == 1 and "--size" in done.stderr


@pytest.mark.parametrize("name", ["illustrative", "shaded"])
def test_an_attached_observer_sees_every_pass_of_the_plan(gl, name):
    """The one hook: nobody watches by default; an observer set on a renderer is told each pass
    of its plan as a span ``pass:NAME``, once per frame, in the plan's order."""
    renderer = registry.create(name)
    assert renderer.observer is NULL
    line = fiber([[[-40.0, 0.0, 0.0], [0.0, 5.0, 0.0], [40.0, 10.0, 0.0]]])
    renderer.prepare(gl, scene([sphere_mesh(), sphere_mesh((0.8, 0.8, 0.8, 0.4), 50.0, name="skin")], [line]))
    log = renderer.observer = EventLog()
    frame = OffscreenFrame(gl)
    for _ in range(2):
        frame.render(renderer, projection(), (64, 64), 1)
    planned = [pass_stage(p.name) for p in renderer.passes]
    assert len(planned) >= 3 and log.names("span") == planned * 2
    frame.release()
    renderer.release()
    gl.targets.release()


def test_gyroid_mesh_has_about_the_asked_triangle_count(gl):
    """``--mesh-triangles`` compares with anchors quoted per triangle count: the count must hold."""
    from renderers.isosurface import IsoVolume
    from touchframe.commands.bench.phantoms import gyroid_surface

    for target in (20_000, 60_000):
        surface = gyroid_surface(target, (0.0, 0.0, 0.0))
        mesh = IsoVolume(gl.ctx, surface.data, surface.affine).mesh(surface.iso, 1)
        assert mesh.triangle_count == pytest.approx(target, rel=0.1)
        lo, hi = mesh.bounds
        assert lo.min() >= -75.01 and hi.max() <= 75.01
    with pytest.raises(ValueError, match="at least 1000"):
        gyroid_surface(10, (0.0, 0.0, 0.0))
