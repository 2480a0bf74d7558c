"""Every command in one table: its words, its one-line help, and the module that is the command.

A command module declares both halves of itself: ``add_arguments(parser)`` (its flags) and
``run(args) -> int`` (its handler). The table holds only the words and the help, so
``touchframe --help`` lists every command without importing one, and a run imports just the
module it runs (``touchframe.commands.main``). Adding a command is one module and one row.
"""

from __future__ import annotations

from dataclasses import dataclass


@dataclass(frozen=True)
class Command:
    words: tuple[str, ...]
    """What the user types: ``("bench", "input")`` is ``touchframe bench input``."""
    help: str
    module: str
    """Dotted name of the module with ``add_arguments`` and ``run``."""


GROUPS: dict[str, str] = {
    "bench": "measure performance",
    "scene": "scene files",
    "cache": "the on-disk caches: meshes and packed tractograms",
    "devices": "list digitizers, decode hid-recorder files",
}
"""Commands of two words: the first word's help."""

COMMANDS: tuple[Command, ...] = (
    Command(("explore",), "the explorer: a window, or offscreen PNGs where there is no display",
            "touchframe.commands.explore"),
    Command(("render",), "render a scene offscreen (EGL) into a PNG", "touchframe.commands.render"),
    Command(("batch",), "render every subject of a cohort manifest on a Dask cluster (local by default)",
            "touchframe.commands.batch"),
    Command(("replay",), "replay a touch log through pipeline, gestures and scene",
            "touchframe.commands.replay"),
    Command(("record",), "record a device's contacts (touch log v1) or raw reports",
            "touchframe.commands.record"),
    Command(("scene", "check"), "validate a scene (or data files) and print what would be loaded",
            "touchframe.commands.scene.check"),
    Command(("scene", "new"), "write the scene TOML that data files make, for editing",
            "touchframe.commands.scene.new"),
    Command(("cache", "list"), "what the caches hold: meshes, tractogram entries (size, last use)",
            "touchframe.commands.cache.list"),
    Command(("cache", "clear"), "remove cached meshes and tractograms (entries in use stay)",
            "touchframe.commands.cache.clear"),
    Command(("devices", "list"), "attached HID digitizers (vendor, product, path, usage)",
            "touchframe.commands.devices.list"),
    Command(("devices", "decode"), "print the touch log v1 of a hid-recorder file",
            "touchframe.commands.devices.decode"),
    Command(("bench", "input"), "events/s through pipeline + gesture machine, and the retain-touch trade",
            "touchframe.commands.bench.input"),
    Command(("bench", "devices"), "decoded HID reports/s and serial packets/s",
            "touchframe.commands.bench.devices"),
    Command(("bench", "select"), "two-box fiber selection: index build, query vs brute force",
            "touchframe.commands.bench.select"),
    Command(("bench", "scale"), "a whole-brain .tck from file to frame: load, memory, index, frames, "
                                "query, next to nibabel and the sample alone",
            "touchframe.commands.bench.scale"),
    Command(("bench", "app"), "touch-to-frame latency and fps of the explorer replaying a log",
            "touchframe.commands.bench.app"),
    Command(("bench", "batch"), "subjects/min of touchframe batch on a local Dask cluster, per worker "
                                "count, and a 2000-subject model",
            "touchframe.commands.bench.batch"),
    Command(("bench", "tradeoffs"), "every speed/accuracy knob: report.md, tradeoffs.json, plots",
            "touchframe.commands.bench.tradeoffs"),
    Command(("bench", "render"), "ms per frame and per pass, next to same-run floors",
            "touchframe.commands.bench.render"),
    # needs the optional extra (pip install -e '.[vtk]'); without it, one line and exit code 2
    Command(("bench", "vtk"), "our illustrative frame vs VTK's SSAO frame, same mesh, same run",
            "touchframe.commands.bench.vtk"),
)


def find(words: tuple[str, ...]) -> Command | None:
    """The command these leading words name, or None."""
    return next((c for c in COMMANDS if c.words == words[:len(c.words)]), None)
