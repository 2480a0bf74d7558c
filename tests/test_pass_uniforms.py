"""The pass tables' uniforms and variants against the GLSL (no GL), and the strict pass context (GL).

Why: a table row that names uniforms the shader lost (``hatching`` listed ``u_cross_below`` and
``u_style`` long after the shader packed them into ``u_object``) misleads every reader and
checks nothing. Here each row of the illustrative renderer's ``PASSES`` must list exactly the
uniforms that the assembled sources of its programs declare, over every ``#define`` variant the
row admits; and under test (tests/conftest.py sets ``TOUCHFRAME_STRICT_UNIFORMS``) the renderer's
``PassContext`` refuses a variant no row admits and a uniform its variant does not declare, so
what the rows say covers every program that draws.
"""

from __future__ import annotations

import re

import pytest
from render_rig import gl_context

from renderers.illustrative.context import PassContext, UniformError
from renderers.illustrative.renderer import PASSES, SHADERS
from renderers.illustrative.styles import MAX_OBJECTS, HatchStyle, frame_uniforms
from renderers.passes import ANY_COUNT, variants
from renderers.shader_uniforms import active_text, conditions, declared, evaluate, program_uniforms
from renderers.shaders import ShaderError

gl = pytest.fixture(scope="module", name="gl")(gl_context)


def declared_by(spec) -> dict[str, str]:
    found: dict[str, str] = {}
    for defines in variants(spec):
        for file in spec.files:
            found.update(program_uniforms(SHADERS, file, defines))
    return found


@pytest.mark.parametrize("spec", [p for p in PASSES if p.files], ids=lambda p: p.name)
def test_each_pass_lists_exactly_the_uniforms_its_variants_declare(spec):
    listed = set(spec.uniforms)
    assert len(listed) == len(spec.uniforms), f"{spec.name}: a uniform listed twice"
    found = set(declared_by(spec))
    assert not listed - found, f"{spec.name} lists uniforms no variant declares: {sorted(listed - found)}"
    assert not found - listed, f"{spec.name} does not list: {sorted(found - listed)}"


def test_hatching_lists_none_of_the_uniforms_its_shader_lost():
    hatching = next(p for p in PASSES if p.name == "hatching")
    assert not {"u_cross_below", "u_style"} & set(hatching.uniforms)
    assert "u_object" in hatching.uniforms  # where style code and cross_below went


@pytest.mark.parametrize("spec", [p for p in PASSES if p.files], ids=lambda p: p.name)
def test_a_count_define_changes_no_declaration(spec):
    """``ANY_COUNT`` defines are enumerated with one value only: no ``#if`` may read them."""
    for name, values in spec.variants.items():
        if values is ANY_COUNT:
            for file in spec.files:
                assert name not in conditions(SHADERS, file), (spec.name, file, name)


def test_every_admitted_variant_assembles_without_an_error_directive():
    """A variant missing a define its file needs (MAX_OBJECTS) would be an ``#error``."""
    for spec in PASSES:
        for defines in variants(spec):
            for file in spec.files:
                program_uniforms(SHADERS, file, defines)  # raises ShaderError on a live #error


def test_max_objects_has_one_source_python():
    glsl = SHADERS.dirs[0]
    for path in glsl.glob("*.glsl"):
        assert not re.search(r"#\s*define\s+MAX_OBJECTS\b", path.read_text()), path.name
    for spec in PASSES:
        if any(f in ("hatching.glsl", "ssao.glsl") for f in spec.files):
            assert spec.variants["MAX_OBJECTS"] == (MAX_OBJECTS,), spec.name
    with pytest.raises(ShaderError, match="MAX_OBJECTS comes from Python"):
        program_uniforms(SHADERS, "hatching.glsl", {"HATCHED": 1})
    with pytest.raises(ShaderError, match="MAX_OBJECTS comes from Python"):
        program_uniforms(SHADERS, "ssao.glsl", {"STIPPLED": 1})
    program_uniforms(SHADERS, "ssao.glsl", {"STIPPLED": 0})  # no surface stipples: not needed


def test_the_style_bag_is_declared_by_the_programs_it_is_offered_to():
    """``offer`` is not strict per name: every name of the styles' bag must be some variant's."""
    from renderers.view import View
    from touchframe.camera import Camera, Projection

    view = View.from_projection(Projection(Camera(), (0.0, 0.0, 0.0), 80.0, 1.0, 30.0), 64, 64)
    base = HatchStyle()
    bag = frame_uniforms(base, {1: ("cross", base), 2: ("stipple", base)}, (0.0, 0.0, 0.0), 80.0,
                         (1.0, 1.0, 1.0), view, 0.5)
    offered = {u for p in PASSES if p.name in ("ssao", "hatching", "silhouettes") for u in p.uniforms}
    assert set(bag) <= offered, sorted(set(bag) - offered)
    assert bag["u_object"].shape == (MAX_OBJECTS, 4) and bag["u_object"][1, 0] == 2  # cross = code 2


def test_shaded_table_lists_no_undeclared_uniform():
    """The shaded renderer's table lists a subset (its lighting uniforms are not named)."""
    from renderers.shaded.renderer import PASSES as SHADED
    from renderers.shaders import DEFAULT

    for spec in SHADED:
        assert set(spec.uniforms) <= set(program_uniforms(DEFAULT, spec.program)), spec.name


# -- the preprocessor ----------------------------------------------------------------------------


def test_preprocessor_keeps_the_lines_of_the_variant():
    text = "\n".join([
        "#define A 2", "#ifndef B", "#define B 0", "#endif",
        "#if A > 1 && !B", "uniform float u_a, u_b[A * 3];  // two names",
        "#elif defined C", "uniform int u_c;",
        "#else", "uniform int u_else;", "#endif",
        "#if B", "#error not me", "#endif",
        "/* uniform float u_comment; */", "#if UNDEFINED_NAME == 0", "uniform vec3 u_zero;", "#endif",
        "#ifdef A", "#if defined(C) || A == 2", "uniform mat4 u_nested;", "#endif", "#endif",
    ])
    assert declared(text) == {"u_a": "float", "u_b": "float", "u_zero": "vec3", "u_nested": "mat4"}
    assert declared("#define C\n#define A 0\n" + text.split("\n", 1)[1]) == {
        "u_c": "int", "u_zero": "vec3", "u_nested": "mat4"}
    assert "error" not in active_text(text)


def test_preprocessor_is_loud_on_what_it_cannot_read():
    with pytest.raises(ShaderError, match="boom"):
        active_text("#if 1\n#error boom\n#endif\n")
    with pytest.raises(ShaderError, match="cannot read"):
        evaluate("F > 1", {"F": "2.5"})  # a float: GLSL's #if reads integers only
    with pytest.raises(ShaderError, match="not an integer expression"):
        evaluate("R > 1", {"R": "R"})  # a macro that names itself stays a name
    with pytest.raises(ShaderError, match="without #endif"):
        active_text("#if 1\n")
    assert evaluate("defined X && X / 2 == 1", {"X": "3"}) and not evaluate("!defined X", {"X": ""})


# -- the strict context (GL) ----------------------------------------------------------------------


def test_strict_context_refuses_unknown_uniforms_and_variants(gl):
    context = PassContext(gl, SHADERS, PASSES, strict=True)
    try:
        program = context.program("gbuffer.glsl", {"GB_HALF": 0})
        assert "u_gb_eye" not in program  # declared (gbuffer_world.glsl), dropped by the compiler
        context.set(program, u_gb_eye=(0.0, 0.0, 0.0), u_object_id=1.0)  # fine: skipped / set
        with pytest.raises(UniformError, match="u_cross_below"):
            context.set(program, u_cross_below=0.5)
        with pytest.raises(UniformError, match="u_nope"):
            context.bind(program, {"u_nope": "ao"})
        with pytest.raises(UniformError, match="no pass of the table admits"):
            context.program("gbuffer.glsl", {"GB_HALF": 2})
        with pytest.raises(UniformError, match="no pass of the table admits"):
            context.program("hatching.glsl", {"HATCHED": 0, "DISTANCE": 2})  # silhouettes: plane only
    finally:
        context.release()
    lenient = PassContext(gl, SHADERS, PASSES, strict=False)
    try:
        lenient.set(lenient.program("gbuffer.glsl", {"GB_HALF": 0}), u_nope=1.0)  # outside tests: skipped
    finally:
        lenient.release()


def test_tests_run_strict_and_the_style_table_is_max_objects_long(gl):
    from render_rig import BOUNDS, projection, sphere_mesh

    from renderers.base import RenderScene
    from renderers.frame import OffscreenFrame
    from renderers.illustrative import IllustrativeRenderer

    r = IllustrativeRenderer()
    r.prepare(gl, RenderScene(BOUNDS, (sphere_mesh(),)))
    OffscreenFrame(gl).render(r, projection(), (48, 48), 1)
    assert r.pass_context is not None and r.pass_context.strict
    hatching = [k for k in r.pass_context.compiled() if k[0] == "hatching.glsl"]
    assert len(hatching) == 1 and ("MAX_OBJECTS", MAX_OBJECTS) in hatching[0]
    program = r.pass_context.program(hatching[0][0], dict(hatching[0][1:]))
    assert program["u_object"].array_length == MAX_OBJECTS
    r.release()
