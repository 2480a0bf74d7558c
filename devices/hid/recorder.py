"""hid-recorder files: read, write, and decode them into a touch log.

The format is the text that hid-tools' ``hid-recorder`` writes (man hid-recorder, "FILE
FORMAT"; ``hidtools/hidraw.py`` ``HidrawDevice.dump``), one line per fact::

    # comment                         ignored (hid-recorder writes a decoded copy of each report)
    D: 0                              device index, only when several devices were recorded
    R: 123 05 0d 09 04 a1 01 ...      report descriptor: its length in bytes, then the bytes in hex
    N: SMART Technologies Inc. ...    device name
    P: usb-0000:00:14.0-1/input0      physical path (optional)
    I: 3 0b8c 0092                    bus, vendor id, product id, all hexadecimal
    E: 000001.000123 50 03 01 ...     report: seconds.microseconds, size in bytes, bytes in hex

A recording is test evidence, so the reader is strict: every defect is a
``HidRecordingError`` naming ``file:line``.  The leniencies, each with a warning: an unknown
``X:`` tag (a newer recorder may add one) is skipped; a last line cut short (no newline, does
not parse: the recorder was killed mid-write) is dropped; and nothing about timestamps is
rejected here — backwards timestamps are clamped when the recording is decoded, because a
device's clock is a device fact, not a file defect.

Several devices (``D:`` lines) are all read (``read_recordings``); ``HidRecording.from_stream``
wants exactly one, and ``touchframe devices decode`` decodes the first recorded device whose
descriptor declares a digitizer, saying which on stderr.
"""

from __future__ import annotations

import math
import os
import re
import sys
import threading
from collections.abc import Callable, Iterable
from dataclasses import dataclass, field
from pathlib import Path
from typing import IO, Any, NamedTuple

from touchframe.console import UserError
from touchframe.events import Contact
from touchframe.textlines import utf8_lines
from touchframe.touch_surface import Surface
from touchframe.touchlog import make_header

DEFAULT_SURFACE_PX = (1920, 1080)
MAX_WARNINGS = 10
"""Warning lines printed by ``devices decode`` before the rest are only counted."""

_LINE = re.compile(r"([A-Za-z]):(?: (.*)|)\Z", re.DOTALL)
_EVENT = re.compile(r"(\d{1,12})\.(\d{6}) (\d{1,9})(?: (.*)|)\Z", re.DOTALL)
_INT = re.compile(r"\d{1,9}\Z")
_HEX_ID = re.compile(r"[0-9A-Fa-f]{1,8}\Z")


class HidRecordingError(UserError):
    """A hid-recorder file that cannot be read; ``str()`` is one line: ``file:line: what``."""

    def __init__(self, line: int, message: str, source: str = "<stream>") -> None:
        self.source = source
        self.line = line
        self.message = message
        where = f"{source}:{line}" if line > 0 else source  # line 0: the file as a whole
        super().__init__(f"{where}: {message}")


class HidEvent(NamedTuple):
    """One ``E:`` line: the report bytes (report id first when the device numbers its reports)."""

    t: float
    """Seconds as written (hid-recorder's first event is 0)."""
    data: bytes
    line: int


@dataclass(frozen=True)
class HidRecording:
    """One recorded device: its descriptor, identity and reports."""

    rdesc: bytes
    name: str = ""
    bus: int | None = None
    vendor: int | None = None
    product: int | None = None
    phys: str | None = None
    events: tuple[HidEvent, ...] = ()
    index: int = 0
    """The ``D:`` number (0 when the file records one device)."""
    source: str = "<stream>"
    rdesc_line: int = 0
    warnings: tuple[str, ...] = ()

    @classmethod
    def from_path(cls, path: str | os.PathLike[str]) -> HidRecording:
        return _only(read_recordings_path(path))

    @classmethod
    def from_stream(cls, stream: IO[str], source: str = "<stream>") -> HidRecording:
        return _only(read_recordings(stream, source))


def _only(recordings: list[HidRecording]) -> HidRecording:
    if len(recordings) > 1:
        second = recordings[1]
        raise HidRecordingError(second.rdesc_line, f"{len(recordings)} devices recorded (D: lines); "
                                "read them with read_recordings", second.source)
    return recordings[0]


# ------------------------------------------------------------------------------- reading


@dataclass
class _Device:
    """Parse scratch for one ``D:`` device; frozen into a ``HidRecording`` at the end."""

    index: int
    first_line: int
    seen: dict[str, int] = field(default_factory=dict)
    values: dict[str, Any] = field(default_factory=dict)
    events: list[HidEvent] = field(default_factory=list)


class _Parser:
    def __init__(self, source: str) -> None:
        self.source = source
        self.devices: dict[int, _Device] = {}
        self.current: _Device | None = None
        self.warnings: list[str] = []

    def error(self, line: int, message: str) -> HidRecordingError:
        return HidRecordingError(line, message, self.source)

    def device(self, line: int) -> _Device:
        if self.current is None:
            self.current = self.devices.setdefault(0, _Device(0, line))
        return self.current

    def feed(self, text: str, line: int) -> None:
        text = text.rstrip("\r")
        if not text.strip() or text.lstrip().startswith("#"):
            return
        match = _LINE.match(text)
        if match is None:
            raise self.error(line, f"not a hid-recorder line (expected '#' or 'X: …'): {text[:40]!r}")
        tag, rest = match.group(1), match.group(2) or ""
        handler = _HANDLERS.get(tag)
        if handler is None:
            self.warnings.append(f"{self.source}:{line}: unknown line type '{tag}:' skipped")
            return
        handler(self, rest, line)

    def once(self, device: _Device, tag: str, line: int) -> None:
        if tag in device.seen:
            raise self.error(line, f"a second {tag}: line for device {device.index} "
                                   f"(the first is line {device.seen[tag]})")
        device.seen[tag] = line

    def d(self, rest: str, line: int) -> None:
        if not _INT.match(rest.strip()):
            raise self.error(line, f"D: needs a device index (a number), got {rest[:40]!r}")
        index = int(rest)
        self.current = self.devices.setdefault(index, _Device(index, line))

    def r(self, rest: str, line: int) -> None:
        device = self.device(line)
        self.once(device, "R", line)
        size_text, _, hex_text = rest.strip().partition(" ")
        if not _INT.match(size_text):
            raise self.error(line, f"R: needs the descriptor length first, got {size_text[:20]!r}")
        data = self.hex(hex_text, line, "R:")
        if len(data) != int(size_text):
            raise self.error(line, f"R: says {int(size_text)} bytes but has {len(data)}")
        if not data:
            raise self.error(line, "R: the report descriptor is empty")
        device.values["rdesc"] = data

    def n(self, rest: str, line: int) -> None:
        device = self.device(line)
        self.once(device, "N", line)
        device.values["name"] = rest.rstrip()

    def p(self, rest: str, line: int) -> None:
        device = self.device(line)
        self.once(device, "P", line)
        device.values["phys"] = rest.rstrip()

    def i(self, rest: str, line: int) -> None:
        device = self.device(line)
        self.once(device, "I", line)
        parts = rest.split()
        if len(parts) != 3 or not all(_HEX_ID.match(p) for p in parts):
            raise self.error(line, f"I: needs 'bus vendor product' in hex, got {rest[:40]!r}")
        bus, vendor, product = (int(p, 16) for p in parts)
        if vendor > 0xFFFF or product > 0xFFFF:
            raise self.error(line, f"I: vendor and product ids are 16-bit, got {rest[:40]!r}")
        device.values.update(bus=bus, vendor=vendor, product=product)

    def e(self, rest: str, line: int) -> None:
        device = self.device(line)
        if "R" not in device.seen:
            raise self.error(line, f"E: before the R: descriptor of device {device.index}")
        match = _EVENT.match(rest.strip())
        if match is None:
            raise self.error(line, f"E: needs 'SECONDS.MICROSECONDS SIZE BYTES' "
                                   f"(6 digits of microseconds), got {rest[:40]!r}")
        data = self.hex(match.group(4) or "", line, "E:")
        size = int(match.group(3))
        if len(data) != size:
            raise self.error(line, f"E: says {size} bytes but has {len(data)}")
        if not data:
            raise self.error(line, "E: an empty report")
        t = int(match.group(1)) + int(match.group(2)) / 1e6
        device.events.append(HidEvent(t, data, line))

    def hex(self, text: str, line: int, what: str) -> bytes:
        try:
            return bytes.fromhex(text)
        except ValueError:
            bad = next((tok for tok in text.split() if not re.fullmatch(r"[0-9A-Fa-f]{2}", tok)), text)
            raise self.error(line, f"{what} bytes must be two-digit hex, got {bad[:20]!r}") from None

    def finish(self) -> list[HidRecording]:
        if not self.devices:
            raise self.error(0, "no device in this file (no R: line): not a hid-recorder recording")
        out = []
        for index in sorted(self.devices):
            device = self.devices[index]
            if "R" not in device.seen:
                raise self.error(device.first_line, f"device {index} has no R: report descriptor line")
            out.append(HidRecording(
                rdesc=device.values["rdesc"], name=device.values.get("name", ""),
                bus=device.values.get("bus"), vendor=device.values.get("vendor"),
                product=device.values.get("product"), phys=device.values.get("phys"),
                events=tuple(device.events), index=index, source=self.source,
                rdesc_line=device.seen["R"], warnings=tuple(self.warnings)))
        return out


_HANDLERS: dict[str, Callable[[_Parser, str, int], None]] = {
    "D": _Parser.d, "R": _Parser.r, "N": _Parser.n, "P": _Parser.p, "I": _Parser.i, "E": _Parser.e,
}


def read_recordings(stream: IO[str], source: str = "<stream>") -> list[HidRecording]:
    """Every device of a recording, in ``D:`` order; raises ``HidRecordingError``."""
    return _parse_lines(stream.read().split("\n"), source)


def read_recordings_bytes(data: bytes, source: str = "<bytes>") -> list[HidRecording]:
    """Decode line by line, so invalid UTF-8 is reported on the line where it is."""
    lines = utf8_lines(data, lambda line, msg: HidRecordingError(line, msg, source))
    return _parse_lines(lines, source)


def _parse_lines(lines: list[str], source: str) -> list[HidRecording]:
    """The one leniency for a file cut short: a last line without its newline (the recorder
    was killed while writing it) that does not parse is dropped, with a warning."""
    parser = _Parser(source)
    last = len(lines) - 1
    for index, text in enumerate(lines):
        try:
            parser.feed(text, index + 1)
        except HidRecordingError:
            if index != last or index == 0 or not text:
                raise
            parser.warnings.append(f"{source}:{index + 1}: truncated last line ignored")
    return parser.finish()


def read_recordings_path(path: str | os.PathLike[str]) -> list[HidRecording]:
    try:
        data = Path(path).read_bytes()
    except OSError as exc:
        raise HidRecordingError(0, exc.strerror or str(exc), str(path)) from None
    return read_recordings_bytes(data, str(path))


# ------------------------------------------------------------------------------- writing


def format_event(t: float, data: bytes) -> str:
    """One ``E:`` line (microsecond resolution, as hid-recorder writes it)."""
    if not (math.isfinite(t) and t >= 0):
        raise ValueError(f"an E: timestamp must be a finite number of seconds >= 0, got {t!r}")
    if not data:
        raise ValueError("refusing to record an empty report")
    sec, usec = divmod(round(t * 1_000_000), 1_000_000)
    return f"E: {sec:06d}.{usec:06d} {len(data)} {data.hex(' ')}"


def format_header(rdesc: bytes, name: str = "", bus: int = 0, vendor: int = 0, product: int = 0,
                  phys: str | None = None) -> list[str]:
    """The ``R:``/``N:``/``P:``/``I:`` lines of one device."""
    one_line = " ".join(name.split())  # a name with a newline would end the line early
    lines = [f"R: {len(rdesc)} {rdesc.hex(' ')}", f"N: {one_line}"]
    if phys:
        lines.append(f"P: {' '.join(phys.split())}")
    lines.append(f"I: {bus:x} {vendor:04x} {product:04x}")
    return lines


class HidRecordingWriter:
    """Writes a hid-recorder file: the header once, then one flushed ``E:`` line per report.

    Flushing per line means a crash (or Ctrl-C, or an unplug) loses at most the line being
    written, which the reader then drops with a warning.  ``write`` is thread-safe because a
    transport calls it from its reader thread.
    """

    def __init__(self, stream: IO[str], close_stream: bool = False) -> None:
        self._stream: IO[str] | None = stream
        self._close_stream = close_stream
        self._lock = threading.Lock()
        self._has_header = False
        self._last_t = 0.0
        self.count = 0

    @classmethod
    def create(cls, path: str | os.PathLike[str]) -> HidRecordingWriter:
        return cls(open(path, "w", encoding="utf-8", newline="\n"), close_stream=True)

    def __enter__(self) -> HidRecordingWriter:
        return self

    def __exit__(self, *exc: object) -> None:
        self.close()

    @property
    def has_header(self) -> bool:
        return self._has_header

    def write_header(self, rdesc: bytes, name: str = "", bus: int = 0, vendor: int = 0,
                     product: int = 0, phys: str | None = None, comments: Iterable[str] = ()) -> None:
        with self._lock:
            if self._has_header:
                raise RuntimeError("the header of this recording is already written")
            lines = [f"# {' '.join(c.split())}" for c in comments]
            self._emit(lines + format_header(rdesc, name, bus, vendor, product, phys))
            self._has_header = True

    def write(self, t: float, report: bytes) -> None:
        """Append one report at ``t`` seconds; times must not go backwards."""
        with self._lock:
            if not self._has_header:
                raise RuntimeError("HidRecordingWriter.write before write_header()")
            if t < self._last_t:
                raise ValueError(f"reports out of time order: {t} after {self._last_t}")
            self._emit([format_event(t, bytes(report))])
            self._last_t = t
            self.count += 1

    def _emit(self, lines: list[str]) -> None:
        if self._stream is None:
            raise RuntimeError("HidRecordingWriter is closed")
        self._stream.write("".join(line + "\n" for line in lines))
        self._stream.flush()

    def close(self) -> None:
        with self._lock:
            if self._stream is not None and self._close_stream:
                self._stream.close()
            self._stream = None


# ------------------------------------------------------------------------------ decoding


@dataclass
class Decoded:
    """A recording turned into samples: what ``devices decode`` prints, and why it skipped."""

    header: dict[str, Any]
    contacts: list[Contact]
    warnings: list[str]
    reports: int = 0
    skipped: int = 0
    """Bad reports (``ReportError``): warned about and skipped."""
    decoder_warnings: dict[str, int] = field(default_factory=dict)
    """What the decoder clamped or tolerated (values outside the logical range, …): count."""


def _clamped(c: Contact, warn: Callable[[str], None]) -> Contact:
    """A log may only hold positions in [0, 1]; a decoder that gives more is reported."""
    if 0.0 <= c.x <= 1.0 and 0.0 <= c.y <= 1.0:
        return c
    warn(f"contact {c.id} at ({c.x}, {c.y}) lies outside [0, 1]: clamped")
    x = min(max(c.x, 0.0), 1.0) if math.isfinite(c.x) else 0.5
    y = min(max(c.y, 0.0), 1.0) if math.isfinite(c.y) else 0.5
    return c._replace(x=x, y=y)


def decode_recording(recording: HidRecording, surface_px: tuple[int, int] = DEFAULT_SURFACE_PX,
                     decoder: Any = None) -> Decoded:
    """Decode every report of ``recording`` into contacts with t relative to its first report.

    Raises ``DescriptorError`` for a descriptor without a digitizer.  Bad reports and
    timestamps that go backwards become warnings (``file:line: what``), never a bad log.
    """
    from devices.hid.digitizer import DigitizerDecoder, ReportError

    if decoder is None:
        decoder = DigitizerDecoder.from_descriptor(recording.rdesc)
    w_px, h_px = surface_px
    mm = decoder.surface_mm
    surface = Surface(w_px, h_px, *mm) if mm else Surface(w_px, h_px)
    device = {"kind": "hid", "name": recording.name, "vendor": recording.vendor,
              "product": recording.product, "max_contacts": decoder.max_contacts}
    out = Decoded(make_header(surface, device=device), [], list(recording.warnings))
    t0 = recording.events[0].t if recording.events else 0.0
    last_t = 0.0
    for event in recording.events:
        where = f"{recording.source}:{event.line}"
        warn = lambda text, where=where: out.warnings.append(f"{where}: {text}")  # noqa: E731
        out.reports += 1
        t = event.t - t0
        if t < last_t:
            warn(f"E: time goes backwards ({t:.6f} s after {last_t:.6f} s): clamped")
            t = last_t
        last_t = t
        try:  # a declared report without fingers (mouse, pen) decodes to []
            contacts = decoder.decode(event.data, t)
        except ReportError as exc:
            out.skipped += 1
            warn(f"report skipped: {exc}")
            continue
        out.contacts.extend(_clamped(c, warn) for c in contacts)
    out.contacts.extend(decoder.finish(last_t))
    out.decoder_warnings = dict(getattr(decoder, "warnings", None) or {})
    return out


# ----------------------------------------------------------------------------------- CLI


def parse_surface(text: str) -> tuple[int, int]:
    """``WxH`` in pixels -> (W, H); raises ``UserError`` in one line."""
    match = re.fullmatch(r"\s*(\d{1,6})\s*[xX×]\s*(\d{1,6})\s*", text or "")
    if match is None or int(match.group(1)) == 0 or int(match.group(2)) == 0:
        raise UserError(f"--surface must be WIDTHxHEIGHT in pixels, e.g. 1920x1080, got {text!r}")
    return int(match.group(1)), int(match.group(2))


def choose_device(recordings: list[HidRecording]) -> tuple[HidRecording, Any]:
    """The device to decode, with its decoder: the only one, or the first digitizer."""
    from devices.hid.descriptor import DescriptorError
    from devices.hid.digitizer import DigitizerDecoder

    errors = []
    for recording in recordings:
        try:
            return recording, DigitizerDecoder.from_descriptor(recording.rdesc)
        except DescriptorError as exc:
            errors.append(f"{recording.source}:{recording.rdesc_line}: report descriptor: {exc}")
    if len(errors) == 1:
        raise UserError(errors[0])
    raise UserError(f"none of the {len(recordings)} recorded devices is a digitizer ({errors[0]})")


# ------------------------------------------------------------------------ raw recording


def record_hid(transport: Any, out: Path, until: float | None,
               clock: Callable[[], float] | None = None,
               sleep: Callable[[float], None] | None = None) -> tuple[int, float, str]:
    """``touchframe record --raw``: every raw report of a started ``HidTransport`` to ``out``.

    Returns (reports written, seconds, how it ended: ``done`` / ``interrupted`` / ``lost``).
    The file exists only once the device is open, so a device that cannot be opened leaves
    nothing behind; a lost device ends the recording (what came before is kept, flushed).
    """
    import time

    from touchframe.live import status_line

    clock = clock or time.monotonic
    sleep = sleep or time.sleep
    holder: dict[str, HidRecordingWriter] = {}
    pending: list[tuple[float, bytes]] = []
    first: list[float] = []
    lock = threading.Lock()

    def sink(t: float, data: bytes) -> None:
        with lock:
            if not first:
                first.append(t)  # hid-recorder's first event is at 0
            writer = holder.get("w")
            if writer is not None and writer.has_header and not pending:
                writer.write(t - first[0], data)
            else:  # between the reader's first report and the header: keep it
                pending.append((t - first[0], bytes(data)))

    transport.on_report = sink
    transport.start()  # raises DeviceError before any file exists
    ended, t0 = "done", clock()
    try:
        try:
            writer = HidRecordingWriter.create(out)
            holder["w"] = writer
            info = transport.info
            writer.write_header(info.rdesc, info.name, info.bus, info.vendor, info.product,
                                info.path, comments=[info.name, "recorded by touchframe record --raw"])
            with lock:
                for t, data in pending:
                    writer.write(t, data)
                pending.clear()
        except OSError as exc:
            raise UserError(f"cannot write {out}: {exc.strerror or exc}") from None
        while until is None or clock() - t0 < until:
            batch = transport.poll()
            failed = getattr(transport, "hook_error", None)
            if failed is not None:
                raise UserError(f"cannot write {out}: {getattr(failed, 'strerror', None) or failed}")
            lost = next((item for item in batch if getattr(item, "kind", None) == "lost"), None)
            if lost is not None:
                print(status_line(lost), file=sys.stderr, flush=True)
                ended = "lost"
                break
            sleep(0.01)
    except KeyboardInterrupt:
        ended = "interrupted"
    finally:
        elapsed = clock() - t0
        transport.stop()
        if "w" in holder:
            holder["w"].close()
    return (holder["w"].count if "w" in holder else 0), elapsed, ended


__all__ = ["Decoded", "HidEvent", "HidRecording", "HidRecordingError", "HidRecordingWriter",
           "decode_recording", "format_event", "format_header", "read_recordings",
           "read_recordings_bytes", "read_recordings_path", "record_hid"]
