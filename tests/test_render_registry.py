"""Renderer registry and pass plans: no GL needed."""

from __future__ import annotations

import pytest
from render_rig import fiber, scene, sphere_mesh

from renderers import registry
from renderers.base import RendererError
from renderers.frame import plan_tiles
from renderers.passes import PassSpec, plan, targets_of
from renderers.shaded import PASSES, ShadedRenderer

TRANSLUCENT = (0.8, 0.8, 0.8, 0.4)


def test_builtin_and_entry_point_names():
    assert "shaded" in registry.available()
    assert registry.DEFAULT in registry.available()
    renderer = registry.create("shaded")
    assert isinstance(renderer, ShadedRenderer) and renderer.name == "shaded"
    with pytest.raises(RendererError, match=r"unknown renderer 'nope' \(known: .*shaded"):
        registry.create("nope")


def test_entry_point_overrides_and_missing_module(monkeypatch):
    class EntryPoint:
        name, value = "shaded", "not_a_module:Thing"

        def load(self):
            raise ModuleNotFoundError("no", name="not_a_module")

    monkeypatch.setattr(registry, "entry_points",
                        lambda group: [EntryPoint()] if group == registry.GROUP else [])
    assert registry.available()["shaded"] == "not_a_module:Thing"
    with pytest.raises(RendererError, match="missing module 'not_a_module'"):
        registry.create("shaded")


def test_not_a_renderer_is_refused(monkeypatch):
    monkeypatch.setitem(registry.BUILTIN, "bogus", "builtins:dict")
    with pytest.raises(RendererError, match="does not implement"):
        registry.create("bogus")


def names(s) -> list[str]:
    return [p.name for p in plan(PASSES, s, given=("color", "depth"))]


def test_plan_has_only_what_the_scene_needs():
    assert names(scene()) == []
    assert names(scene([sphere_mesh()])) == ["surfaces"]
    assert names(scene(fibers=[fiber([[[0, 0, 0], [1, 1, 1]]])])) == ["fibers"]
    assert names(scene([sphere_mesh(TRANSLUCENT)], [fiber([[[0, 0, 0], [1, 1, 1]]])])) == ["fibers",
                                                                                          "translucent"]


def test_plan_checks_producers():
    reads = PassSpec("ao", "x.glsl", lambda s: True, reads=("depth",), writes=("color",))
    with pytest.raises(RendererError, match="reads depth that no earlier pass writes"):
        plan((reads,), scene())
    assert targets_of(plan((reads,), scene(), given=("depth",))) == ("depth", "color")
    with pytest.raises(RendererError, match="unknown target 'gbuffer'"):
        plan((PassSpec("g", "g.glsl", lambda s: True, writes=("gbuffer",)),), scene())


def test_tile_plans():
    one = plan_tiles(800, 600, 2, 16384, 8)
    assert one.origins() == [(0, 0)] and one.overlap == 0  # fits: no tiles, no overlap
    tiles = plan_tiles(1000, 300, 2, 256, 9)
    assert tiles.overlap == 5 and tiles.buffer_size == (128, 128) and tiles.tile_w == 118
    assert len(tiles.origins()) == 9 * 3
    assert max(x for x, _ in tiles.origins()) < 1000 <= max(x for x, _ in tiles.origins()) + tiles.tile_w
    with pytest.raises(RendererError, match="cannot hold an overlap"):
        plan_tiles(1000, 1000, 4, 64, 40)


def test_one_default_renderer_for_every_command():
    """``render``, the explorer and ``bench render`` draw with the registry's default, the
    pen-and-ink one, unless ``--renderer`` names another (no command keeps a default of its own)."""
    import argparse

    from touchframe.commands.bench import render as bench_render
    from touchframe.commands.render import request_of

    assert registry.DEFAULT == "illustrative"
    assert registry.create().name == "illustrative"
    parser = argparse.ArgumentParser()
    bench_render.add_arguments(parser)
    assert parser.parse_args([]).renderer is None
    assert request_of(argparse.Namespace(out="x.png", scene=None, size="8x8", ssaa=1, dpi=300.0, bw=False,
                                         renderer=None, camera=None, replay=None, tile=None,
                                         anaglyph=False)).renderer is None
