"""``touchframe bench app``: touch-to-frame latency and frames per second of the explorer.

The explorer replays a recording (the bundled tour) in a real kivy window (SDL's offscreen
driver where there is no display) at real speed, 880x720. For every frame put on screen that
shows a new scene state, the latency is the source time at which it was put on screen minus the
time stamp of the newest sample behind it (``Snapshot.input_t``): the wait for the next tick
(<= 16.7 ms), for the render thread to finish the frame it is busy with, the frame itself, and
the blit. fps counts frames on screen while the scene changes from frame to frame (a finger is
moving); where the time goes: ``pipeline_ms`` (``Driver.advance``: poll, debounce, gestures,
scene, per tick), ``select_ms``, ``render_ms``, ``hints_read_ms`` (overlay + read-back, render
thread), ``blit_ms`` (texture upload, window thread). The same-run baseline is the render
thread's own frame time: latency can be no better than one frame plus half a tick. Latency is
about one frame and a bit (the frame in progress when the touch arrives, then the one that
shows it); on a software rasterizer the picture is nearly all of it, input next to nothing.
The goal on a GPU: at most one frame plus 8 ms.

Trackball turns have no exact 2-D preview: the window shows an approximate one
(``explorer.trackball``), which does not count as a picture of the state; ``trackball_measure``
says how close it comes to the real frame against the stale one, ``trackball_preview_ms`` what
its fit costs per tick, ``overlay_ms_median`` what the window's own overlay costs per tick.

How: ``AppBench`` is the explorer's observer (``touchframe.instrument``), told each tick, its
``input`` / ``scene`` / ``blit`` stages and each frame on screen; it stops the replay after
``--seconds`` and starts it at the first full-detail frame (so the preparation does not count),
both from its marks, so the explorer itself carries nothing of the bench.
"""

from __future__ import annotations

import argparse
import json
import os
import statistics
import threading
import time
from contextlib import AbstractContextManager
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

from touchframe.commands.bench.trackball_measure import TrackballPairs
from touchframe.commands.explorer.frames import PARTS
from touchframe.commands.explorer.hold import FULL_DETAIL
from touchframe.commands.sizes import DEFAULT_SIZE, add_size_argument
from touchframe.console import UserError, print_json
from touchframe.instrument import (
    BLIT,
    FRAME,
    HINTS,
    INPUT,
    OVERLAY,
    PASS_PREFIX,
    PREVIEW,
    READBACK,
    SCENE,
    START,
    TICK,
    TRACKBALL,
    WAIT,
    NullObserver,
)
from touchframe.settings import Settings

DATA = Path(__file__).resolve().parent / "data"
PINNED_TOUR = DATA / "tour_pinned.jsonl"
"""A copy of the tour as it was when the bench's goals were set: a change of the recordings
does not move the bench's numbers."""


def pinned_camera() -> Any:
    """The tour's start camera, pinned beside it (``tour_pinned_camera.json``): a new start view
    of the explorer does not move the numbers either."""
    from touchframe.camera import Camera

    data = json.loads((DATA / "tour_pinned_camera.json").read_text())
    return Camera(tuple(data["rotation"]), tuple(data["pan"]), float(data["zoom"]))


def _median_ms(values: list[float]) -> float | None:
    return round(1000 * statistics.median(values), 2) if values else None


def _p90_ms(values: list[float]) -> float | None:
    return round(1000 * sorted(values)[int(0.9 * (len(values) - 1))], 2) if values else None


def scene_state(scene: Any) -> tuple[Any, ...]:
    """What a frame must show to reflect a sample: its camera, planes and regions (an overlay-only
    change is not a new state)."""
    return scene.camera, scene.planes, scene.boxes, scene.spheres


@dataclass
class FrameNumbers:
    """The numbers ``measure`` reports of the frames put on screen, taken as each frame comes.

    Why not keep the frames and count at the end: each ``worker.Rendered`` holds its image
    (1.9 MB at 880x720), so memory would grow with every frame shown; here a frame leaves a few
    floats."""

    size: tuple[int, int] | None = None
    """The window's size: a full-detail frame of this size while still is a still frame."""
    frames: int = 0
    previews: int = 0
    """2-D previews on screen (``explorer.preview``) that reflect a new state."""
    latencies: list[float] = field(default_factory=list)
    """Source seconds from the newest sample behind a new scene state to its first picture on
    screen (a frame, or a 2-D preview of one)."""
    intervals: list[float] = field(default_factory=list)
    """Seconds between pictures of new states while the scene changes from one to the next."""
    frame_s: list[float] = field(default_factory=list)
    still_s: list[float] = field(default_factory=list)
    """Render seconds of each full-detail frame at the window's size."""
    blit_s: list[float] = field(default_factory=list)
    parts: dict[str, list[float]] = field(default_factory=lambda: {key: [] for key in PARTS})
    _last_state: tuple[Any, ...] | None = None
    _last_t: float | None = None
    _changing: bool = False

    def add(self, rendered: Any, shown_t: float, blit_s: float, shows: Any = None) -> None:
        """One frame on screen (``AppBench``'s ``FRAME`` mark): ``rendered`` is not kept;
        ``shows``: the snapshot the screen reflects (default: the frame's own); a reused frame
        (``Rendered.reused``: only the overlay changed) is no frame, nothing was rendered: only a
        2-D preview to a newer state that went up with it counts."""
        if rendered.reused:
            if shows is not None and shows is not rendered.snapshot:
                self.add_preview(shows, shown_t)
            return
        self.shown(shows if shows is not None else rendered.snapshot, shown_t)
        self.frames += 1
        self.frame_s.append(rendered.render_s)
        if rendered.detail == FULL_DETAIL and rendered.snapshot.state == "Idle" \
                and (self.size is None or tuple(rendered.size) == tuple(self.size)):
            self.still_s.append(rendered.render_s)
        self.blit_s.append(blit_s)
        for key in PARTS:
            if key in rendered.parts:
                self.parts[key].append(rendered.parts[key])

    def add_preview(self, snap: Any, shown_t: float) -> None:
        """The frame on screen moved in 2-D to ``snap`` (``PREVIEW`` mark)."""
        if self.shown(snap, shown_t):
            self.previews += 1

    def shown(self, snap: Any, shown_t: float) -> bool:
        """The screen reflects ``snap`` from ``shown_t``; True when that is a new state."""
        state = scene_state(snap.scene)
        new = state != self._last_state
        if new and snap.input_t is not None and self._last_state is not None:
            self.latencies.append(shown_t - snap.input_t)
        if new and self._changing and self._last_t is not None:
            self.intervals.append(shown_t - self._last_t)
        self._changing, self._last_state, self._last_t = new, state, shown_t
        return new


class _Stopwatch:
    """A span that adds its wall seconds to ``AppBench``'s numbers of ``name`` (one per use: the
    render thread and the window thread time their stages at once)."""

    __slots__ = ("bench", "name", "started")

    def __init__(self, bench: AppBench, name: str) -> None:
        self.bench, self.name = bench, name

    def __enter__(self) -> None:
        self.started = time.perf_counter()

    def __exit__(self, *_: object) -> None:
        self.bench.record(self.name, time.perf_counter() - self.started)


def _flood_comparison(args: argparse.Namespace) -> int:
    from touchframe.commands.bench.tuio_flood import compare

    argv = ["--size", args.size, "--seconds", str(args.seconds), "--moving-scale", str(args.moving_scale),
            *(["--replay", args.replay] if args.replay else [])]
    result = compare(argv, args.tuio_flood)
    if args.json:
        print_json(result)
    else:
        base, flood = result["baseline"], result["flood"]
        tuio = flood.get("tuio", {})
        print(f"explorer fps without / with a TUIO flood: {base.get('fps_median')} / "
              f"{flood.get('fps_median')} (ratio {result['fps_ratio']})")
        print(f"  flood: {tuio.get('sent')} packets in {tuio.get('flood_s')} s "
              f"({tuio.get('packets_per_s_sent')}/s), dropped {tuio.get('stats', {}).get('dropped')} "
              f"({tuio.get('stats')}); poll per tick median {tuio.get('poll_ms_median')} ms")
        print(f"  CPU over the flood: reader thread {tuio.get('reader_cpu_s')} s, sender process "
              f"{tuio.get('sender_cpu_s')} s (on this machine too: it competes with the renderer)")
    return 0 if result["rc"] == 0 else 1


class _WaitWatch(_Stopwatch):
    """The render thread's ``wait`` span: also tells ``AppBench`` whether that thread draws now
    (the window's ticks are timed against it, ``TickGaps``)."""

    __slots__ = ()

    def __enter__(self) -> None:
        self.bench.ticks_gap.render_busy = False
        super().__enter__()

    def __exit__(self, *_: object) -> None:
        super().__exit__()
        self.bench.ticks_gap.render_busy = True


@dataclass
class TickGaps:
    """The window thread's tick-to-tick gaps (``TICK`` marks, wall seconds) while the replay runs,
    split by what the render thread did meanwhile.

    Why: moderngl holds the GIL through every GL call, and on llvmpipe a call can run for tens of
    ms (a mesh's vertex work, a wait for the rasterizer), so the window thread (60 Hz Clock:
    input, 2-D previews, the blit) may tick slower while the render thread draws. A gap counts as
    ``busy`` when the render thread drew at both of its ends (out of its ``wait`` span)."""

    render_busy: bool = True
    """The render thread is out of its ``wait`` span (set by ``_WaitWatch``)."""
    busy: list[float] = field(default_factory=list)
    idle: list[float] = field(default_factory=list)
    _last: tuple[float, bool] | None = None

    def tick(self, wall: float) -> None:
        busy = self.render_busy
        if self._last is not None:
            (self.busy if busy and self._last[1] else self.idle).append(wall - self._last[0])
        self._last = (wall, busy)

    def numbers(self) -> dict[str, float | None]:
        """``tick_hz_median`` (ticks a second, from the median gap while the render thread draws),
        ``tick_gap_ms_median`` / ``_p90`` of those gaps, ``tick_hz_idle`` (while it waits)."""
        busy, idle = sorted(self.busy), self.idle
        return {"tick_hz_median": round(1.0 / statistics.median(busy), 1) if busy else None,
                "tick_gap_ms_median": _median_ms(busy),
                "tick_gap_ms_p90": round(1000 * busy[int(0.9 * (len(busy) - 1))], 2) if busy else None,
                "tick_hz_idle": round(1.0 / statistics.median(idle), 1) if idle else None}


class AppBench(NullObserver):
    """The observer ``measure`` attaches to the explorer (see the module docstring): every span
    of both threads (``breakdown_ms``), the frames and previews on screen, the window's ticks."""

    def __init__(self, seconds: float, size: tuple[int, int] | None = None) -> None:
        self.seconds = seconds
        self.numbers = FrameNumbers(size)
        self.ticks: list[float] = []
        """Seconds of ``input`` + ``scene`` (``Driver.advance`` and ``snapshot``) per tick."""
        self.ticks_gap = TickGaps()
        self.first_render_s: float | None = None
        """The render thread's seconds for the first frame on screen (``start_ms``)."""
        self.app: Any = None
        self.trackball = TrackballPairs(Settings().fov_deg)
        """Consecutive frames of a trackball turn: how close its previews come (``trackball_measure``)."""
        self.trackball_previews = 0
        """Trackball previews put on screen (``TRACKBALL`` marks): not pictures of their state."""
        self.last: dict[str, float] = {}
        self.spans: dict[str, list[float]] = {}
        """Seconds of each span, by name, once the replay runs (the preparation does not count)."""
        self._lock = threading.Lock()

    def span(self, name: str) -> AbstractContextManager[Any]:
        return _WaitWatch(self, name) if name == WAIT else _Stopwatch(self, name)

    def record(self, name: str, seconds: float) -> None:
        with self._lock:
            self.last[name] = seconds
            if self.app is not None and self.app.explorer.clock is not None:
                self.spans.setdefault(name, []).append(seconds)
            if name == SCENE:  # the tick's input stages are over
                self.ticks.append(self.last.get(INPUT, 0.0) + seconds)

    def breakdown_ms(self) -> dict[str, float | None]:
        """Median milliseconds of each stage per use (a tick's input and scene, a frame's passes,
        read-back, hints and blit, one wait of the render thread), in ``STAGES`` order."""
        with self._lock:
            spans = {k: list(v) for k, v in self.spans.items()}
        names = [INPUT, SCENE, *sorted(n for n in spans if n.startswith(PASS_PREFIX)), READBACK, HINTS,
                 BLIT, WAIT]
        return {name: _median_ms(spans.get(name, [])) for name in names}

    def mark(self, name: str, **values: Any) -> None:
        if name == START:
            self.app = values["app"]
            self._start_replay_at_full_detail(self.app)
        elif name == TICK and values["t"] >= self.seconds:
            self.app.stop()
        elif name == TICK and self.app.explorer.clock is not None:
            self.ticks_gap.tick(time.perf_counter())
        elif name == FRAME and self.first_render_s is None:
            self.first_render_s = values["rendered"].render_s
        elif name == FRAME and values["t"] is not None:
            self.numbers.add(values["rendered"], values["t"], self.last.get(BLIT, 0.0), values.get("shows"))
            self.trackball.add(values["rendered"])
        elif name == PREVIEW:
            self.numbers.add_preview(values["shows"], values["t"])
        elif name == TRACKBALL:  # the latency counts the real frame of a turn, not this
            self.trackball_previews += 1

    @staticmethod
    def _start_replay_at_full_detail(app: Any) -> None:
        """The replay starts with the first full-detail frame on screen, not the first frame."""
        explorer = app.explorer
        start = explorer.start_replay

        def at_full_detail(wall: float) -> None:
            if app.shown_detail == FULL_DETAIL:
                start(wall)

        explorer.start_replay = at_full_detail


def start_ms(app: Any, first_render_s: float | None) -> dict[str, float | None]:
    """Where the first frame's time went on the render thread (ms): reading the coarse level's
    inputs (``load``), preparing it (``prepare``: meshes, uploads) and drawing the first frame
    (``render``: its shaders compiled on first use, the slices' volumes uploaded); the rest of
    ``first_frame_s`` is opening EGL and the renderer, and the window's tick that shows it."""
    if app is None:
        return {}
    maker = app.explorer.worker.maker
    stride = maker.stages[0]
    parts = {"load": maker.timings.get(f"load:stride{stride}"),
             "prepare": maker.timings.get(f"prepare:stride{stride}"), "render": first_render_s}
    return {k: round(1000 * v, 1) if v is not None else None for k, v in parts.items()}


def shader_cache_dir() -> str | None:
    """Where Mesa keeps compiled shaders between runs, or None when it keeps none.

    Why the bench says it: on llvmpipe a program is compiled to machine code at its first draw,
    and with Mesa's disk cache cold or off (``MESA_SHADER_CACHE_DISABLE``, or no writable
    ``MESA_SHADER_CACHE_DIR`` / ``XDG_CACHE_HOME`` / ``~/.cache``: a read-only or missing home) the
    explorer's first frame compiles about a dozen programs, ~0.4-0.7 s more on 2 cores (README)."""
    for key in ("MESA_SHADER_CACHE_DISABLE", "MESA_GLSL_CACHE_DISABLE"):
        if os.environ.get(key, "").strip().lower() in ("1", "true", "yes"):
            return None
    base = os.environ.get("MESA_SHADER_CACHE_DIR") or os.environ.get("MESA_GLSL_CACHE_DIR")
    if not base:
        cache = os.environ.get("XDG_CACHE_HOME") or os.path.join(os.path.expanduser("~"), ".cache")
        base = os.path.join(cache, "mesa_shader_cache")
    probe = base
    while not os.path.exists(probe) and os.path.dirname(probe) != probe:
        probe = os.path.dirname(probe)  # Mesa makes the folder: a writable parent will do
    return base if os.access(probe, os.W_OK) else None


def measure(replay: str | None = None, size: tuple[int, int] = DEFAULT_SIZE, seconds: float = 14.0,
            renderer: str | None = None, moving_scale: float = 0.5, flood: float = 0.0) -> dict[str, Any]:
    """One run of the bench; ``flood`` > 0 adds a TUIO flood of that many packets/s
    (``tuio_flood.FloodBench``) and its numbers under ``"tuio"``."""
    from touchframe.commands.explorer.options import ExploreOptions
    from touchframe.commands.explorer.window import run_window

    if not any(os.environ.get(k) for k in ("DISPLAY", "WAYLAND_DISPLAY", "SDL_VIDEODRIVER")):
        os.environ["SDL_VIDEODRIVER"] = "offscreen"
    bench = AppBench(seconds, size)
    observer: Any = bench
    if flood > 0:
        from touchframe.commands.bench.tuio_flood import FloodBench

        observer = FloodBench(bench, flood)
    options = ExploreOptions(replay=str(replay or PINNED_TOUR), size=size, renderer=renderer,
                             quit_after_replay=True, moving_scale=moving_scale, observer=observer,
                             start_camera=None if replay else pinned_camera())
    try:
        rc = run_window(options)
    finally:
        tuio = observer.finish() if flood > 0 else None
    numbers, ticks, app = bench.numbers, bench.ticks, bench.app
    latencies = numbers.latencies
    median_interval = statistics.median(numbers.intervals) if numbers.intervals else None
    return {
        "rc": rc,
        "size": list(size),
        "moving_scale": moving_scale,
        "seconds": seconds,
        "frames": numbers.frames,
        "latency_ms_median": _median_ms(latencies),
        "latency_ms_p90": _p90_ms(latencies),
        "fps_median": round(1.0 / median_interval, 2) if median_interval else None,
        "still_frame_ms": _median_ms(numbers.still_s),
        "breakdown_ms": bench.breakdown_ms(),
        "previews": numbers.previews,
        "overlay_ms_median": _median_ms(bench.spans.get(OVERLAY, [])),
        "overlay_ms_p90": _p90_ms(bench.spans.get(OVERLAY, [])),
        "trackball_previews": bench.trackball_previews,
        "trackball_preview_ms": _median_ms(bench.spans.get(TRACKBALL, [])),
        **bench.trackball.measure(app.explorer.worker.trackball_points if app else None),
        "abandoned": app.explorer.worker.abandoned if app else None,
        "load_1min": round(os.getloadavg()[0], 2),
        "frame_ms_median": _median_ms(numbers.frame_s),
        "pipeline_ms_median": _median_ms(ticks),
        "select_ms_median": _median_ms(numbers.parts["select"]),
        "render_ms_median": _median_ms(numbers.parts["render"]),
        "hints_read_ms_median": _median_ms(numbers.parts["hints+read"]),
        "blit_ms_median": _median_ms(numbers.blit_s),
        "first_frame_s": round(app.first_frame_s, 2) if app and app.first_frame_s else None,
        "start_ms": start_ms(app, bench.first_render_s),
        "mesa_shader_cache": shader_cache_dir(),
        "full_detail_s": round(app.full_detail_s, 2) if app and app.full_detail_s else None,
        **bench.ticks_gap.numbers(),
        "samples": {"latency": len(latencies), "fps_intervals": len(numbers.intervals), "ticks": len(ticks),
                    "tick_gaps_busy": len(bench.ticks_gap.busy)},
        **({"tuio": tuio} if tuio else {}),
    }


GOALS = {
    "latency_median_over_still": 0.5,
    "latency_p90_over_still": 1.0,
    "fps_over_still_rate": 2.0,
    "latency_ms_median": 50.0,
    "fps_median": 20.0,
    "first_frame_s": 1.0,
}
"""Issue 23's goals on a software rasterizer: the latency median at most half a still frame and
the p90 at most one, frames while moving at least twice the still-frame rate; in absolute
terms a median of 50 ms or less, 20 fps or more, and the first frame within 1 s (warm caches).
``fps_median`` and ``fps_over_still_rate`` are floors, the others ceilings."""

FLOORS = frozenset({"fps_over_still_rate", "fps_median"})


def goals(result: dict[str, Any]) -> dict[str, dict[str, Any]]:
    """Each goal of ``GOALS``: its value in ``result`` (ratios against ``still_frame_ms`` of the
    same run), the bound, and whether it is met (None when a number is missing)."""
    still = result.get("still_frame_ms")
    median, p90, fps = result.get("latency_ms_median"), result.get("latency_ms_p90"), result.get("fps_median")
    values = {
        "latency_median_over_still": median / still if median is not None and still else None,
        "latency_p90_over_still": p90 / still if p90 is not None and still else None,
        "fps_over_still_rate": fps * still / 1000.0 if fps is not None and still else None,
        "latency_ms_median": median,
        "fps_median": fps,
        "first_frame_s": result.get("first_frame_s"),
    }
    out = {}
    for key, bound in GOALS.items():
        value = values[key]
        met = None if value is None else (value >= bound if key in FLOORS else value <= bound)
        out[key] = {"value": None if value is None else round(value, 3), "goal": bound, "met": met}
    return out


def add_arguments(parser: argparse.ArgumentParser) -> None:
    parser.add_argument("--replay", default=None, help="touch log to replay (default: the bundled tour)")
    add_size_argument(parser, "window size")
    parser.add_argument("--seconds", type=float, default=14.0, help="source seconds to replay (default 14)")
    parser.add_argument("--moving-scale", type=float, default=0.5,
                        help="render size during a gesture, fraction of the window (default 0.5)")
    parser.add_argument("--tuio-flood", type=float, default=0.0, metavar="PPS",
                        help="also run with a loopback TUIO flood of PPS packets/s and compare the fps "
                             "(two runs, same arguments; e.g. 10000)")
    parser.add_argument("--tuio-flood-phase", type=float, default=None, help=argparse.SUPPRESS)
    parser.add_argument("--json", action="store_true", help="print one JSON object")


def run(args: argparse.Namespace) -> int:
    from touchframe.commands.sizes import parse_size

    if not (args.seconds > 0 and 0.1 <= args.moving_scale <= 1):
        raise UserError(f"--seconds must be > 0 and --moving-scale in 0.1..1, got {args.seconds}, "
                        f"{args.moving_scale}")
    if args.replay and not os.path.isfile(args.replay):
        raise UserError(f"--replay {args.replay}: no such file")
    if not 0 <= args.tuio_flood <= 100_000:
        raise UserError(f"--tuio-flood must be 0..100000 packets/s, got {args.tuio_flood}")
    if args.tuio_flood > 0 and args.tuio_flood_phase is None:
        return _flood_comparison(args)
    result = measure(args.replay, parse_size(args.size), args.seconds, moving_scale=args.moving_scale,
                     flood=args.tuio_flood_phase or 0.0)
    result["goals"] = goals(result)
    if args.json:
        print_json(result)
        return 0 if result["rc"] == 0 else 1
    w, h = result["size"]
    print(f"explorer replay, {w}x{h} (x{result['moving_scale']:g} during gestures), "
          f"{result['seconds']:g} s of the log, "
          f"{result['frames']} frames on screen")
    print(f"  touch-to-frame latency  median {result['latency_ms_median']} ms, p90 "
          f"{result['latency_ms_p90']} ms ({result['samples']['latency']} frames)")
    print(f"  frames per second       median {result['fps_median']} (while the scene changes)")
    print(f"  where the time goes (median ms): frame {result['frame_ms_median']} = select "
          f"{result['select_ms_median']} + render {result['render_ms_median']} + hints/read-back "
          f"{result['hints_read_ms_median']} (render thread); blit {result['blit_ms_median']}, pipeline "
          f"{result['pipeline_ms_median']} per tick (window thread)")
    print(f"  still frame (full detail, window size, same run) {result['still_frame_ms']} ms; "
          f"{result['previews']} 2-D previews, {result['abandoned']} still frames abandoned for a gesture; "
          f"load {result['load_1min']}")
    print(f"  window overlay {result['overlay_ms_median']} ms per tick (p90 {result['overlay_ms_p90']}); "
          f"trackball previews "
          f"{result['trackball_previews']} (fit {result['trackball_preview_ms']} ms; ink IoU with the real "
          f"frame {result['trackball_preview_iou']} against {result['trackball_stale_iou']} for the stale "
          f"frame, mean abs {result['trackball_preview_mae']} / {result['trackball_stale_mae']} levels, "
          f"{result['trackball_pairs']} pairs; not counted in the latency)")
    stages = ", ".join(f"{k} {v}" for k, v in result["breakdown_ms"].items())
    print(f"  per stage (median ms per use): {stages}")
    print(f"  window ticks while the render thread draws: {result['tick_hz_median']} Hz (gap median "
          f"{result['tick_gap_ms_median']} ms, p90 {result['tick_gap_ms_p90']} ms); while it waits "
          f"{result['tick_hz_idle']} Hz")
    print(f"  start: first frame (preview) after {result['first_frame_s']} s ({result['start_ms']} ms on "
          f"the render thread; Mesa shader cache {result['mesa_shader_cache'] or 'off'}), full detail after "
          f"{result['full_detail_s']} s")
    said = ", ".join(f"{k} {g['value']} ({'ok' if g['met'] else 'MISSED' if g['met'] is False else 'n/a'})"
                     for k, g in result["goals"].items())
    print(f"  goals: {said}")
    print("  baseline: latency >= one frame + half a 60 Hz tick "
          f"= {(result['frame_ms_median'] or 0) + 8.3:.1f} ms")
    return 0 if result["rc"] == 0 else 1
