"""``touchframe bench vtk``: the one-line message without VTK, the weld, and a small real run.

VTK is an optional extra (``pip install -e '.[vtk]'``) that CI does not install: the real-run
tests skip where ``vtkmodules`` is not importable; the missing-VTK path and the weld always run.
"""

from __future__ import annotations

import argparse
import subprocess
import sys

import numpy as np
import pytest
from conftest import ROOT

from renderers.png import read_png
from touchframe.commands.bench.vtk import VTK_MISSING, weld
from touchframe.console import UserError


def test_without_vtk_one_line_and_exit_2():
    """With every VTK module unimportable (``sys.modules[name] = None`` makes ``import`` raise
    ImportError), the command says how to install it, on one line, exit 2, no traceback."""
    code = ("import sys; sys.modules['vtkmodules'] = None; sys.modules['vtk'] = None; "
            "from touchframe.commands.main import main; "
            "sys.exit(main(['bench', 'vtk', '--size', '160x120']))")
    done = subprocess.run([sys.executable, "-c", code], cwd=ROOT, capture_output=True, text=True, timeout=60)
    assert done.returncode == 2
    assert done.stderr == VTK_MISSING + "\n"
    assert done.stdout == ""


def test_weld_shares_equal_vertices_and_keeps_every_triangle():
    """Two triangles on a shared edge (as marching cubes writes them: each with its own copy,
    one off by float32 rounding) become 4 points; a degenerate triangle is kept."""
    v = np.array([[0, 0, 0], [1, 0, 0], [0, 1, 0],
                  [1, 0, 0], [1, 1, 0], [0, 1 + 1e-6, 0],
                  [2, 2, 2], [2, 2, 2], [3, 2, 2]], dtype=np.float64)
    n = np.tile([0.0, 0.0, 1.0], (9, 1))
    points, normals, triangles = weld(v, n)
    assert triangles.shape == (3, 3)
    assert len(points) == 6 and len(normals) == 6
    np.testing.assert_allclose(points[triangles[:2]].reshape(-1, 3), v[:6], atol=1e-5)
    assert set(triangles[0]) & set(triangles[1]) == {triangles[0][1], triangles[0][2]}
    assert triangles[2][0] == triangles[2][1]


def _vtk():
    return pytest.importorskip("vtkmodules.vtkRenderingOpenGL2", reason="VTK (the optional extra) missing")


@pytest.mark.gl
def test_small_real_run(tmp_path):
    """160x120, 2 runs, the ~20k-triangle gyroid: positive medians, VTK got exactly our
    triangles, and its SSAO frame is not blank (in the result and in the PNG it wrote)."""
    _vtk()
    from touchframe.commands.bench.vtk import bench_vtk

    out = tmp_path / "vtk.png"
    r = bench_vtk((160, 120), runs=2, mesh_triangles=20_000, out=str(out))
    assert r["size"] == [160, 120] and r["mesh"] == "gyroid"
    assert abs(r["triangles"] - 20_000) < 0.1 * 20_000
    assert r["triangles"] == r["our_triangles"] == sum(r["surfaces"].values())
    assert 0 < r["vtk_points"] < r["triangles"] * 3
    for key in ("ms_median", "vtk_plain_ms_median", "vtk_ssao_ms_median", "ratio_vs_vtk_ssao"):
        assert r[key] > 0, key
    assert r["vtk_device"] and r["device"]
    assert r["vtk_image_std"] > 0 and 0.05 < r["vtk_coverage"] < 1.0
    image, _ = read_png(out.read_bytes())
    assert image.shape[:2] == (120, 160)
    assert image.astype(np.float64).var() > 0


@pytest.mark.gl
@pytest.mark.parametrize("kw, message", [({"runs": 0}, "--runs"), ({"size": "0x1"}, "--size"),
                                         ({"out": "frame.jpg"}, "--out"),
                                         ({"out": "/no/such/dir/f.png"}, "does not exist"),
                                         ({"mesh_triangles": 10}, "1000")])
def test_bad_arguments_are_one_line_user_errors(kw, message):
    _vtk()
    from touchframe.commands.bench.vtk import run as run_bench_vtk

    base = {"size": "160x120", "runs": 2, "mesh_triangles": 0, "out": None, "json": True}
    with pytest.raises(UserError, match=message) as info:
        run_bench_vtk(argparse.Namespace(**{**base, **kw}))
    assert "\n" not in str(info.value)
