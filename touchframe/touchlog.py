"""Touch logs, format version 1 (see docs/architecture.md): strict reader, appending recorder.

A log is UTF-8 JSON Lines: a header line, then one raw contact sample per line.  The reader
is strict because logs are test evidence: every malformed line is a ``TouchLogError`` that
names the file and line number.  The one exception is a truncated *last* line (the recorder
was killed mid-write), which is dropped with a warning, as the format promises.
"""

from __future__ import annotations

import json
import math
import os
from collections.abc import Iterable
from dataclasses import dataclass, field
from pathlib import Path
from typing import IO, Any

from touchframe.camera import Camera, camera_from_json
from touchframe.console import UserError
from touchframe.events import CONTACT_TYPES, DOWN, MOVE, UP, Contact
from touchframe.textlines import utf8_lines
from touchframe.touch_surface import Surface

FORMAT = "touchframe-touchlog"
VERSION = 1


class TouchLogError(UserError):
    """A touch log that cannot be read; ``str()`` is one line: ``file:line: what``."""

    def __init__(self, source: str, line: int, message: str) -> None:
        self.source = source
        self.line = line
        self.message = message
        where = f"{source}:{line}" if line > 0 else source  # line 0: the file as a whole
        super().__init__(f"{where}: {message}")


@dataclass(frozen=True)
class TouchLog:
    header: dict[str, Any]
    surface: Surface
    contacts: tuple[Contact, ...]
    warnings: tuple[str, ...] = ()

    @property
    def device(self) -> dict[str, Any]:
        return header_device(self.header)

    @property
    def start_camera(self) -> Camera | None:
        """The camera the session was recorded from (header ``camera``; ``parse_header`` has
        checked it), or None: a log without one replays from ``Camera()``, the start view every
        log had before logs recorded theirs."""
        camera = self.header.get("camera")
        return None if camera is None else camera_from_json(camera)

    @property
    def max_contacts(self) -> int | None:
        """The device's contact limit (``parse_header`` has checked it is a positive integer)."""
        max_contacts = self.device.get("max_contacts")
        return max_contacts if isinstance(max_contacts, int) else None


def header_device(header: dict[str, Any]) -> dict[str, Any]:
    """A log header's ``device`` object, or ``{}`` where it has none (or not an object)."""
    device = header.get("device")
    return device if isinstance(device, dict) else {}


def _is_number(value: Any) -> bool:
    return isinstance(value, int | float) and not isinstance(value, bool)


def _load_json(text: str, source: str, line: int, what: str) -> Any:
    try:
        return json.loads(text)
    except json.JSONDecodeError as exc:
        raise TouchLogError(source, line, f"{what}not JSON ({exc.msg})") from None
    except (ValueError, RecursionError) as exc:  # e.g. an integer of more than 4300 digits
        raise TouchLogError(source, line, f"{what}not JSON ({str(exc).splitlines()[0][:80]})") from None


def _finite_float(value: Any, source: str, line: int, what: str) -> float:
    if not _is_number(value):
        raise TouchLogError(source, line, f"{what} must be a number, got {value!r}"[:200])
    try:
        number = float(value)
    except OverflowError:
        raise TouchLogError(source, line, f"{what} is too large to be a number of this log") from None
    if not math.isfinite(number):
        raise TouchLogError(source, line, f"{what} is not finite ({value!r})")
    return number


def _surface_from_header(obj: Any, source: str) -> Surface:
    if not isinstance(obj, dict):
        raise TouchLogError(source, 1, "header 'surface' must be an object")
    kwargs: dict[str, Any] = {}
    for key, required in (("width_px", True), ("height_px", True),
                          ("width_mm", False), ("height_mm", False)):
        if key not in obj or obj[key] is None:
            if required:
                raise TouchLogError(source, 1, f"header surface is missing '{key}'")
            continue
        value = obj[key]
        number = float(value) if _is_number(value) and abs(value) < 1e300 else math.nan
        if not (math.isfinite(number) and number > 0):
            raise TouchLogError(source, 1, f"header surface '{key}' must be a positive finite "
                                           f"number, got {value!r}"[:200])
        kwargs[key] = int(number) if key.endswith("_px") and number == int(number) else number
    if ("width_mm" in kwargs) != ("height_mm" in kwargs):
        raise TouchLogError(source, 1, "header surface needs both width_mm and height_mm, or neither")
    return Surface(**kwargs)


def parse_header(text: str, source: str) -> tuple[dict[str, Any], Surface]:
    header = _load_json(text, source, 1, "header is ")
    if not isinstance(header, dict) or header.get("format") != FORMAT:
        raise TouchLogError(source, 1, f"missing header: line 1 must be a JSON object with "
                                       f"\"format\": \"{FORMAT}\"")
    version = header.get("version")
    if type(version) is not int or version != VERSION:  # (True == 1 in Python)
        raise TouchLogError(source, 1, f"unsupported touch log version {version!r} "
                                       f"(this reader knows version {VERSION})")
    if header.get("camera") is not None:  # checked here: a bad start camera is the header's defect
        try:
            camera_from_json(header["camera"])
        except ValueError as exc:
            raise TouchLogError(source, 1, f"header {exc}") from None
    _check_device(header.get("device"), source)
    users = header.get("users")
    if users is not None and users not in ("1", "auto"):  # 1 or true would be read as "auto"
        raise TouchLogError(source, 1, f"header 'users' must be \"1\" or \"auto\", got {users!r}"[:200])
    return header, _surface_from_header(header.get("surface"), source)


def _check_device(device: Any, source: str) -> None:
    """A header ``device`` whose ``max_contacts`` is not a positive integer is refused, not
    skipped: with 0 the ghost filter would drop every contact without a word, and ``true``
    (an int to Python) would read as a limit of 1."""
    if device is None:
        return
    if not isinstance(device, dict):
        raise TouchLogError(source, 1, f"header 'device' must be an object, got {device!r}"[:200])
    value = device.get("max_contacts")
    if value is not None and (type(value) is not int or value < 1):
        raise TouchLogError(source, 1, f"header device.max_contacts must be a positive integer, "
                                       f"got {value!r}"[:200])


def parse_contact(text: str, source: str, line: int, last_t: float) -> Contact:
    """One event line -> Contact; raises TouchLogError naming the line on any defect."""
    obj = _load_json(text, source, line, "")
    if not isinstance(obj, dict):
        raise TouchLogError(source, line, "an event must be a JSON object")
    for key in ("t", "id", "type", "x", "y"):
        if key not in obj:
            raise TouchLogError(source, line, f"event is missing '{key}'")
    kind = obj["type"]
    if not isinstance(kind, str) or kind not in CONTACT_TYPES:
        raise TouchLogError(source, line, f"unknown event type {kind!r} "
                                          f"(expected one of {', '.join(CONTACT_TYPES)})")
    ident = obj["id"]
    if not isinstance(ident, int) or isinstance(ident, bool):
        raise TouchLogError(source, line, f"'id' must be an integer, got {ident!r}")
    t, x, y = (_finite_float(obj[key], source, line, f"'{key}'") for key in ("t", "x", "y"))
    if not (0.0 <= x <= 1.0 and 0.0 <= y <= 1.0):
        raise TouchLogError(source, line, f"position ({x}, {y}) lies outside the surface [0, 1]")
    if t < last_t:
        raise TouchLogError(source, line, f"time goes backwards: t={t} after t={last_t}")
    user = obj.get("user")
    if user is not None and (not isinstance(user, int) or isinstance(user, bool)):
        raise TouchLogError(source, line, f"'user' must be an integer, got {user!r}"[:200])
    return Contact(t, ident, kind, x, y, user)


def parse_touchlog(stream: IO[str], source: str = "<stream>") -> TouchLog:
    return _parse_lines(stream.read().split("\n"), source)


def parse_touchlog_bytes(data: bytes, source: str = "<bytes>") -> TouchLog:
    """Decode line by line, so invalid UTF-8 is reported on the line where it is."""
    return _parse_lines(utf8_lines(data, lambda line, msg: TouchLogError(source, line, msg)), source)


def _parse_lines(lines: list[str], source: str) -> TouchLog:
    # json.loads accepts NaN/Infinity literals; parse_contact rejects them as non-finite.
    ends_with_newline = lines[-1] == ""
    if ends_with_newline:
        lines.pop()
    if not lines or not lines[0].strip():
        raise TouchLogError(source, 1, "missing header: the log is empty")
    header, surface = parse_header(lines[0], source)
    contacts: list[Contact] = []
    warnings: list[str] = []
    last_t = -math.inf
    last_index = len(lines) - 1
    for index in range(1, len(lines)):
        text = lines[index]
        line = index + 1
        if not text.strip():
            raise TouchLogError(source, line, "empty line")
        try:
            contact = parse_contact(text, source, line, last_t)
        except TouchLogError as exc:
            if index == last_index and not ends_with_newline and exc.message.startswith("not JSON"):
                warnings.append(f"{source}:{line}: truncated last line ignored")
                break
            raise
        contacts.append(contact)
        last_t = contact.t
    return TouchLog(header, surface, tuple(contacts), tuple(warnings))


def read_touchlog(path: str | os.PathLike[str]) -> TouchLog:
    source = str(path)
    try:
        with open(path, "rb") as stream:
            data = stream.read()
    except OSError as exc:
        raise TouchLogError(source, 0, exc.strerror or str(exc)) from None
    return parse_touchlog_bytes(data, source)


def make_header(surface: Surface, **extra: Any) -> dict[str, Any]:
    surf: dict[str, Any] = {"width_px": surface.width_px, "height_px": surface.height_px}
    if surface.has_mm:
        surf["width_mm"] = surface.width_mm
        surf["height_mm"] = surface.height_mm
    return {"format": FORMAT, "version": VERSION, "surface": surf, **extra}


def format_contact(c: Contact) -> str:
    """One log line.  Rounded to 1 µs and 1e-6 of the surface (a micrometre on a wall):
    far below any sensor's resolution, and it keeps logs small and diffable."""
    who = {} if c.user is None else {"user": c.user}  # only devices that know say who touched
    try:
        return json.dumps({"t": round(c.t, 6), "id": c.id, "type": c.type,
                           "x": round(c.x, 6), "y": round(c.y, 6), **who})
    except (OverflowError, ValueError, TypeError):  # inf/nan cannot be rounded
        return json.dumps({"t": c.t, "id": c.id, "type": c.type, "x": c.x, "y": c.y, **who})


@dataclass
class TouchLogWriter:
    """Records a session: header first, then one flushed line per sample.

    Appending and flushing per line means a crash loses at most the line being written,
    which the reader then drops with a warning.  Samples must come in time order; the writer
    checks so that what it writes is always readable.
    """

    path: Path
    header: dict[str, Any]
    _stream: IO[str] | None = field(default=None, init=False, repr=False)
    _last_t: float = field(default=-math.inf, init=False, repr=False)

    def __enter__(self) -> TouchLogWriter:
        self.open()
        return self

    def __exit__(self, *exc: object) -> None:
        self.close()

    def open(self) -> None:
        self._stream = open(self.path, "w", encoding="utf-8", newline="\n")  # noqa: SIM115
        self._stream.write(json.dumps(self.header) + "\n")
        self._stream.flush()

    def write(self, contact: Contact) -> None:
        if self._stream is None:
            raise RuntimeError("TouchLogWriter.write before open()")
        text = format_contact(contact)
        if contact.t < self._last_t:
            raise ValueError(f"samples out of time order: {contact.t} after {self._last_t}")
        if not all(math.isfinite(v) for v in (contact.t, contact.x, contact.y)):
            raise ValueError(f"refusing to record a non-finite sample {contact}")
        try:  # the reader's own checks: what is written is always readable
            parse_contact(text, str(self.path), 0, self._last_t)
        except TouchLogError as exc:
            raise ValueError(f"refusing to record {contact}: {exc.message}") from None
        self._last_t = contact.t
        self._stream.write(text + "\n")
        self._stream.flush()

    def fileno(self) -> int:
        if self._stream is None:
            raise RuntimeError("TouchLogWriter is not open")
        return self._stream.fileno()

    def close(self) -> None:
        if self._stream is not None:
            self._stream.close()
            self._stream = None


def write_touchlog(path: str | os.PathLike[str], header: dict[str, Any],
                   contacts: Iterable[Contact]) -> None:
    """Write a whole log at once, atomically (temp file, then rename)."""
    target = Path(path)
    tmp = target.with_name(f".{target.name}.tmp")
    try:
        with TouchLogWriter(tmp, header) as writer:
            for contact in contacts:
                writer.write(contact)
            os.fsync(writer.fileno())
        os.replace(tmp, target)
    except BaseException:
        tmp.unlink(missing_ok=True)
        raise




class LogRecorder:
    """Writes live samples in order and remembers which touches are down, to close them at the end.

    Used by ``touchframe record`` and the explorer's record key. Samples that a log line cannot
    hold (non-finite) are dropped (the pipeline drops them too), a clock that steps back is
    held (the log's times never go backwards), positions are clamped into [0, 1]. ``t0`` shifts
    times so the log starts at 0; ``new_touches_only`` skips touches already down at the start
    (the app starts recording mid-gesture: half a touch would replay as a phantom ``move``).
    """

    def __init__(self, writer: TouchLogWriter, t0: float = 0.0, new_touches_only: bool = False) -> None:
        self.writer = writer
        self.t0 = t0
        self.new_touches_only = new_touches_only
        self.down: dict[int, tuple[float, float]] = {}
        self.samples = 0
        self.last_t = -math.inf
        self.closed_touches = 0
        self.elapsed = 0.0
        """Seconds the recording ran (set by whoever ends it)."""

    def write(self, c: Contact) -> None:
        if not all(math.isfinite(v) for v in (c.t, c.x, c.y)):
            return
        if self.new_touches_only and c.type != DOWN and c.id not in self.down:
            return
        t = max(c.t - self.t0, self.last_t)
        x, y = min(max(c.x, 0.0), 1.0), min(max(c.y, 0.0), 1.0)
        self.writer.write(Contact(t, c.id, c.type, x, y, c.user))
        self.samples += 1
        self.last_t = t
        if c.type in (DOWN, MOVE):
            self.down[c.id] = (x, y)
        elif c.type == UP:
            self.down.pop(c.id, None)

    def close_touches(self, t: float) -> float:
        """``up`` for every touch still down, at ``t`` (device time); returns the log time used."""
        end = max(t - self.t0, self.last_t)
        for ident, (x, y) in list(self.down.items()):
            self.writer.write(Contact(end, ident, UP, x, y))
            self.samples += 1
            self.closed_touches += 1
        self.down.clear()
        return end
