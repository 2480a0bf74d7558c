"""``touchframe explore`` without a display: the bundled demo, offscreen, into PNGs.

On a machine with no window system (a server, CI, a fresh container) the main command must
still show what the explorer does. So it replays a recording (the bundled ``tour.jsonl``, a
16 s wall session, or ``--replay LOG``) through the same path the window uses — the log as a
device (``devices.logreplay``) -> pipeline -> gesture machine -> scene -> renderer — and writes
a frame at a few key moments (near the end of the first stretch of each main gesture, 360 px
high, with the gesture hints) and the final illustration (720 px high, 2x supersampled, 300
dpi, no hints). The images have the recorded surface's aspect (the tour's wall is 16:9:
637x360 and 1274x720), so they show what the wall showed: a pan of 80 mm on a wide wall
would push the brain half out of a narrower image. Every image is rendered before the first
file is written, and each file is written atomically, so a failure leaves no partial output.
"""

from __future__ import annotations

import time
from dataclasses import dataclass
from importlib.resources import files
from pathlib import Path

from devices.logreplay import LogReplay
from renderers import registry
from touchframe.commands.explorer.frames import FrameMaker
from touchframe.commands.explorer.loop import Driver, Snapshot, key_moments
from touchframe.commands.explorer.options import DEFAULT_OUT
from touchframe.commands.people_args import transport_collaborates
from touchframe.console import UserError
from touchframe.gestures import Transition
from touchframe.replay import Session
from touchframe.scene import Scene
from touchframe.settings import Settings
from touchframe.view_framing import start_camera

FRAME_HEIGHT = 360
FINAL_HEIGHT = 720
FINAL_SSAA = 2
FINAL_DPI = 300.0


def bundled_tour() -> Path:
    """The demo recording shipped inside the package (a copy of ``recordings/tour.jsonl``)."""
    return Path(str(files("touchframe.commands.explorer").joinpath("tour.jsonl")))


@dataclass
class HeadlessResult:
    frames: list[tuple[Path, float, str]]
    final: Path
    seconds: float
    samples: int


def _size(height: int, aspect: float) -> tuple[int, int]:
    return max(16, round(height * aspect)), height


def _transitions(source: LogReplay, settings: Settings, scene: Scene) -> list[tuple[float, str]]:
    """(t, state entered) of the whole log: a first, cheap pass that picks the key moments."""
    out: list[tuple[float, str]] = [(0.0, "Idle")]

    def keep(t: float, item: object) -> None:
        if isinstance(item, Transition):
            out.append((t, item.target.value))

    session = Session(settings, source.surface, scene, source.max_contacts, on_item=keep,
                      collaborate=transport_collaborates("auto", source))
    source.start()
    session.feed(source.poll())
    source.stop()
    return out


def run_headless(scene_name: str = "sample", log_path: str | None = None, out_dir: str = DEFAULT_OUT,
                 renderer: str | None = None, frames: int = 5, say=print) -> HeadlessResult:
    """Replay ``log_path`` (default: the bundled tour) offscreen; write frames + final image."""
    from renderers.png import write_png
    from touchframe.data.from_toml import load_scene

    started = time.perf_counter()
    log = Path(log_path) if log_path else bundled_tour()
    out = Path(out_dir)
    if out.exists() and not out.is_dir():
        raise UserError(f"--out {out}: exists and is not a folder")
    settings = Settings()
    spec = load_scene(scene_name)
    bounds = spec.bounds(include_tractograms=False)
    source = LogReplay.from_path(log)
    start_scene = Scene(bounds=bounds, aspect=source.surface.aspect,  # where the log was recorded
                        camera=start_camera(spec, bounds, source.surface.aspect, settings, log=source.log),
                        selection=spec.style.selection)
    aspect = source.surface.aspect
    frame_size, final_size = _size(FRAME_HEIGHT, aspect), _size(FINAL_HEIGHT, aspect)
    moments = key_moments(_transitions(source, settings, start_scene), source.duration, frames)

    driver = Driver(Session(settings, source.surface, start_scene, source.max_contacts,
                            collaborate=transport_collaborates("auto", source)), source)
    maker = FrameMaker(spec, bounds, renderer or registry.DEFAULT, settings, stages=(1,))
    maker.open()
    try:
        maker.prepare_next()
        driver.start()
        images = []
        for t, state in moments:
            driver.advance(t)
            images.append((t, state, maker.frame(driver.snapshot(t), frame_size)))
        driver.advance(source.duration)
        driver.settle()
        final_snap: Snapshot = driver.snapshot(source.duration)
        final = maker.print_image(final_snap, final_size, FINAL_SSAA)
        warnings = maker.warnings()
    finally:
        driver.stop()
        maker.release()

    out.mkdir(parents=True, exist_ok=True)
    written = []
    for i, (t, state, image) in enumerate(images, 1):
        path = out / f"frame{i}-{t:05.2f}s-{state}.png"
        write_png(path, image, dpi=FINAL_DPI)
        written.append((path, t, state))
    final_path = write_png(out / "final.png", final, dpi=FINAL_DPI)
    seconds = time.perf_counter() - started

    say(f"Replayed {log.name} ({len(source.log.contacts)} touch samples, {source.duration:.1f} s on a "
        f"{'x'.join(f'{v:.0f}' for v in source.surface.size_mm())} mm wall) offscreen through the whole "
        f"explorer: log replay -> debounce -> gestures -> scene -> {maker.renderer.name} renderer.")
    for path, t, state in written:
        say(f"  {t:6.2f} s  {state:<10} {path}  ({frame_size[0]}x{frame_size[1]})")
    fs = final_snap.scene
    planes = ", ".join(f"{a}={v:.1f}" for a, v in zip("xyz", fs.planes or (), strict=False))
    say(f"  final      {final_snap.state:<10} {final_path}  ({final_size[0]}x{final_size[1]}, ssaa "
        f"{FINAL_SSAA}, {FINAL_DPI:g} dpi): zoom x{fs.camera.zoom:.2f}, planes {planes} mm")
    for warning in warnings:
        say(f"  note: {warning}")
    say(f"Wrote {len(written) + 1} PNGs to {out}/ in {seconds:.1f} s.")
    return HeadlessResult(written, final_path, seconds, len(source.log.contacts))
