"""Shader source assembly: #include, #line, stages, errors that name file:line."""

from __future__ import annotations

from pathlib import Path

import pytest
from render_rig import gl_context

from renderers.shaders import GLSL_DIR, STAGES, ShaderError, ShaderSource

gl = pytest.fixture(scope="module", name="gl")(gl_context)


def write(folder: Path, files: dict[str, str]) -> ShaderSource:
    for name, text in files.items():
        (folder / name).write_text(text, encoding="utf-8")
    return ShaderSource((folder,))


def check_origins(source: ShaderSource, program: str, stage: str) -> int:
    """Every assembled line that came from a file is reported as that file's line."""
    assembled = source.assemble(program, stage)
    checked = 0
    for i, line in enumerate(assembled.text.split("\n")[:-1], start=1):
        origin = assembled.origin(i)
        if origin is None:
            continue
        name, number = origin
        original = (source.dirs[0] / name).read_text(encoding="utf-8").split("\n")[number - 1]
        assert line == original, (i, origin)
        checked += 1
    return checked


def test_stage_define_and_version_first(tmp_path):
    src = write(tmp_path, {"p.glsl": "#if defined VERTEX_SHADER\nvoid main() {}\n#endif\n"})
    text = src.assemble("p.glsl", "VERTEX_SHADER").text
    lines = text.split("\n")
    assert lines[0] == "#version 330 core" and lines[1] == "#define VERTEX_SHADER"
    assert src.stages("p.glsl") == ("VERTEX_SHADER",)


def test_includes_resolved_once_with_lines(tmp_path):
    src = write(tmp_path, {
        "a.glsl": '#include "common.glsl"\n#include "b.glsl"\nfloat a() { return 1.0; }\n',
        "b.glsl": '#include "common.glsl"\nfloat b() { return 2.0; }\n',
        "common.glsl": "const float K = 3.0;\n",
    })
    out = src.assemble("a.glsl", "FRAGMENT_SHADER", {"N": 4})
    assert out.text.count("const float K") == 1
    assert "#define N 4" in out.text and "#include" not in out.text
    assert out.files == ("a.glsl", "common.glsl", "b.glsl")
    assert check_origins(src, "a.glsl", "FRAGMENT_SHADER") == 3


@pytest.mark.parametrize("name", sorted(p.name for p in GLSL_DIR.glob("*.glsl")))
def test_package_shaders_map_back(name):
    source = ShaderSource()
    for stage in source.stages(name) or STAGES[:1]:
        assert check_origins(source, name, stage) > 0


def test_errors_name_the_file(tmp_path):
    src = write(tmp_path, {"x.glsl": '#include "y.glsl"\n', "y.glsl": '#include "x.glsl"\n',
                           "v.glsl": "#version 450\n", "m.glsl": '#include "nope.glsl"\n'})
    with pytest.raises(ShaderError, match=r"cycle: x\.glsl -> y\.glsl -> x\.glsl"):
        src.assemble("x.glsl", "VERTEX_SHADER")
    with pytest.raises(ShaderError, match=r"v.glsl:1: no #version"):
        src.assemble("v.glsl", "VERTEX_SHADER")
    with pytest.raises(ShaderError, match=r"'nope\.glsl' not found"):
        src.assemble("m.glsl", "VERTEX_SHADER")
    with pytest.raises(ShaderError, match="unknown shader stage"):
        src.assemble("m.glsl", "PIXEL_SHADER")


def test_explain_rewrites_driver_logs(tmp_path):
    src = write(tmp_path, {"a.glsl": '#include "b.glsl"\n', "b.glsl": "x\n"})
    out = src.assemble("a.glsl", "VERTEX_SHADER")
    assert out.explain("1:7(3): error: syntax") == "b.glsl:7(3): error: syntax"  # Mesa
    assert out.explain("ERROR: 0:12: 'x' undeclared") == "ERROR: a.glsl:12: 'x' undeclared"  # AMD/Intel
    assert out.explain("0(5) : error C0000") == "a.glsl:5 : error C0000"  # NVIDIA


@pytest.mark.gl
def test_gl_compile_error_points_at_the_included_line(tmp_path, gl):
    src = write(tmp_path, {
        "prog.glsl": '#include "lib.glsl"\n#if defined VERTEX_SHADER\nvoid main() { gl_Position = f(); }\n'
                     "#elif defined FRAGMENT_SHADER\nout vec4 c;\nvoid main() { c = vec4(1.0); }\n#endif\n",
        "lib.glsl": "// helper\n\nvec4 f() {\n    return vec4(0.0)\n}\n",
    })
    with pytest.raises(ShaderError, match=r"lib\.glsl:5\b"):
        src.program(gl.ctx, "prog.glsl")
