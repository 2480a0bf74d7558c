"""``touchframe scene check SCENE.toml|sample|FILE…``: validate a scene, print what would be loaded.

A scene from TOML or from data files is one ``SceneSpec`` either way, so it is one report.

Why it reads the data and not only the headers: the check exists to catch, before a session
on the wall, what would go wrong during it: truncated voxels, NaN maps, fibers in voxel
coordinates. So it reads every volume (value range, NaN count) and every tractogram (counts,
bounds, the inside-the-volumes check). Output is plain text, one fact per line; any problem
that stops the scene is one line on stderr and exit code 2 (``UserError``).
"""

from __future__ import annotations

import argparse

import numpy as np

from touchframe.data.errors import warning
from touchframe.data.from_toml import load_scene
from touchframe.data.iso import iso_problem
from touchframe.data.spec import SceneSpec


def _num(value: float) -> str:
    """Compact numbers: 1 not 1.0, -98 not -98.000, 0.333 for a third."""
    text = f"{value:.3f}".rstrip("0").rstrip(".")
    return "0" if text in ("-0", "") else text


def _range(bounds) -> str:
    """World bounds to 0.1 mm: finer than that is noise next to 1 mm voxels."""
    return "  ".join(f"{axis} {_num(round(lo, 1))}..{_num(round(hi, 1))}"
                     for axis, (lo, hi) in zip("xyz", bounds, strict=True))


def _affine(affine: np.ndarray) -> str:
    return "[" + ", ".join("[" + ", ".join(_num(round(float(v), 3)) for v in row) + "]"
                           for row in affine[:3]) + "]"


def report(scene: SceneSpec) -> tuple[list[str], list[str]]:
    """(lines to print, warnings) for a scene; raises ``DataError`` on the first bad file."""
    lines = [f"scene {scene.name}: {scene.source}"]
    warnings: list[str] = []
    for role, name, path in scene.volume_entries():
        volume = scene.volume(path)
        lo, hi = volume.value_range()
        oblique = f"oblique {volume.obliquity_deg:.2f} deg" if volume.is_oblique else "not oblique"
        sizes = "x".join(_num(s) for s in volume.voxel_sizes)
        lines.append(f"{role} {name}: {path.name}  {volume.format}  dims "
                     f"{'x'.join(map(str, volume.shape))}  voxels {sizes} mm  {volume.dtype}  "
                     f"{volume.axcodes}  {oblique}  values {_num(lo)}..{_num(hi)}")
        lines.append(f"  affine {_affine(volume.affine)}")
        lines.append(f"  bounds {_range(volume.world_bounds())} mm")
        context = next((c for c in scene.contexts if c.path == path and c.name == name), None)
        if role == "context" and context is not None and context.label is None:
            iso, how = scene.iso_of(context)
            lines.append(f"  iso {_num(round(iso, 3))} ({how})")
            problem = iso_problem(volume.data, iso) if context.iso is not None else None
            if problem:
                warnings.append(warning(str(path), f"context {name}: {problem}"))
    for role, name, path in scene.surface_entries():
        surface = scene.surface_file(path)
        shift = "" if not surface.offset.any() else (
            "  c_ras " + ", ".join(f"{_num(round(float(v), 2))}" for v in surface.offset) + " mm added")
        lines.append(f"{role} {name}: {path.name}  {surface.format} surface  "
                     f"{len(surface.vertices)} vertices  {len(surface.faces)} triangles{shift}")
        lines.append(f"  bounds {_range(surface.world_bounds())} mm")
    tractogram_warnings = scene.tractogram_warnings()
    total = 0
    for spec in scene.tractograms:
        opened = scene.tractogram_file(spec.path)
        facts = opened.facts()  # a big .tck: header counts, bounds of a sample
        total += facts.n_streamlines
        box = facts.bounds
        where = f"bounds {_range(box)} mm" if box is not None else "no points"
        where += "" if facts.exact else " (header counts; bounds of a sample)"
        lines.append(f"tractogram {spec.name}: {spec.path.name}  {opened.format}  "
                     f"{facts.n_streamlines} streamlines  {facts.n_points} points  {where}")
    for opened in [*scene.volumes(), *scene.surfaces()]:
        warnings.extend(opened.warnings)
    warnings.extend(tractogram_warnings)
    surfaces = f"{len(scene.surface_entries())} surfaces, " if scene.surface_entries() else ""
    lines.append(f"total: {len(scene.volume_entries())} volumes, {surfaces}"
                 f"{len(scene.tractograms)} tractograms, {total} streamlines")
    lines.append(f"scene bounds {_range(scene.bounds().ranges)} mm")
    lines.append(f"warnings: {len(warnings)}")
    return lines, warnings


def add_arguments(parser: argparse.ArgumentParser) -> None:
    from touchframe.data.scene_args import add_scene_arguments  # stdlib only

    add_scene_arguments(parser, dest="scene_file", nargs="+")


def run(args: argparse.Namespace) -> int:
    lines, warnings = report(load_scene(args.scene_file))
    for line in lines + warnings:
        print(line)
    return 0
