"""HID digitizers through hidapi: list them, open one, read its reports in a thread.

hidapi (the ``hidapi`` PyPI package) is imported only here and only when a device is listed
or opened, so the rest of touchframe works without it.  The package ships two modules with
the same API: ``hid`` (on Linux its libusb backend, which detaches the kernel driver while
the board is open and needs access to /dev/bus/usb) and, on Linux, ``hidraw`` (the kernel's
hidraw nodes: the desktop keeps its touchscreen, paths are /dev/hidrawN, and the usual udev
``uaccess`` rule is enough).  ``hid_module()`` prefers ``hidraw`` where it exists.

``HidTransport`` keeps the ``devices.base.Transport`` contract.  ``start()`` opens the
device (``DeviceError``, one line, if it cannot), reads its report descriptor, compiles the
decoder, sets Input Mode to multi-touch where the device declares it (many digitizers report
as a mouse until the host does), and starts a reader thread.  The thread reads with a short
timeout (so ``stop()`` is prompt), stamps each report with ``time.monotonic()`` since start,
hands the raw bytes to ``on_report`` (``touchframe record --raw``), decodes them and queues
the contacts; ``poll()`` drains the queue.  A read error or an unplug ends every active
contact with an ``up`` (``decoder.finish``), then queues ``DeviceStatus("lost", …)``; the
thread then tries to reopen the device every second and queues ``DeviceStatus("back", …)``
when it is there again (Input Mode is sent again: a replugged board starts as a mouse).
"""

from __future__ import annotations

import contextlib
import logging
import math
import os
import queue
import sys
import threading
import time
from collections.abc import Callable
from dataclasses import dataclass
from types import ModuleType
from typing import Any

from devices.base import BACK, LOST, DeviceError, DeviceStatus, due
from touchframe.events import Contact
from touchframe.touch_surface import Surface

log = logging.getLogger(__name__)

DIGITIZER_PAGE = 0x0D
READ_SIZE = 4096
"""Bytes asked for per read: more than any report (hid-tools reads 4096 too)."""
READ_TIMEOUT_MS = 50
RECONNECT_S = 1.0
DEFAULT_PX = (1920, 1080)
LINUX_BUS = {1: 0x03, 2: 0x05, 3: 0x18, 4: 0x1C}
"""hidapi's ``bus_type`` (USB, Bluetooth, I2C, SPI) -> Linux BUS_* (what hid-recorder's I: says)."""
UDEV_HINT = ('on Linux, opening /dev/hidraw* needs permission: add a udev rule such as '
             'KERNEL=="hidraw*", ATTRS{idVendor}=="0b8c", TAG+="uaccess" '
             "(in /etc/udev/rules.d/70-touchframe.rules), then replug the board")

ReportHook = Callable[[float, bytes], None]


def hid_module() -> ModuleType:
    """The hidapi module to use: ``hidraw`` on Linux (see the module docstring), else ``hid``."""
    if sys.platform.startswith("linux"):
        try:
            import hidraw  # type: ignore[import-not-found]

            return hidraw
        except ImportError:
            pass
    try:
        import hid  # type: ignore[import-not-found]
    except ImportError:
        raise DeviceError("HID devices need hidapi: pip install hidapi") from None
    return hid


# ---------------------------------------------------------------------------- listing


@dataclass(frozen=True)
class Digitizer:
    """One attached digitizer as hidapi enumerates it (one entry per path)."""

    path: str
    vendor: int
    product: int
    usages: tuple[int, ...]
    """Top-level usages on the Digitizers page (0x04 Touch Screen, 0x02 Pen, …)."""
    product_string: str
    manufacturer: str
    bus: int


def _text(value: Any) -> str:
    if isinstance(value, bytes):
        return value.decode("utf-8", "replace")
    return "" if value is None else str(value)


def enumerate_digitizers(module: Any = None) -> list[Digitizer]:
    """Attached HID devices with a top-level collection on the Digitizers page (0x0D)."""
    module = module or hid_module()
    first: dict[str, dict[str, Any]] = {}
    usages: dict[str, list[int]] = {}
    for entry in module.enumerate():
        if entry.get("usage_page") != DIGITIZER_PAGE:
            continue
        path = _text(entry.get("path"))
        first.setdefault(path, entry)
        seen = usages.setdefault(path, [])
        if int(entry.get("usage") or 0) not in seen:
            seen.append(int(entry.get("usage") or 0))
    return [Digitizer(path=path, vendor=int(e.get("vendor_id") or 0), product=int(e.get("product_id") or 0),
                      usages=tuple(usages[path]), product_string=_text(e.get("product_string")),
                      manufacturer=_text(e.get("manufacturer_string")),
                      bus=LINUX_BUS.get(int(e.get("bus_type") or 0), 0))
            for path, e in sorted(first.items())]


def format_digitizers(digitizers: list[Digitizer]) -> list[str]:
    from devices.hid.usages import usage_name

    rows = [("DEVICE", "USAGE", "PATH", "PRODUCT")]
    for d in digitizers:
        usage = ", ".join(usage_name(DIGITIZER_PAGE << 16 | u) for u in d.usages)
        product = " ".join(p for p in (d.manufacturer, d.product_string) if p) or "?"
        rows.append((f"hid:{d.vendor:04x}:{d.product:04x}", usage, d.path, product))
    widths = [max(len(row[i]) for row in rows) for i in range(3)]
    return ["  ".join(cell.ljust(w) for cell, w in zip(row[:3], widths, strict=True)) + "  " + row[3]
            for row in rows]


# ---------------------------------------------------------------------------- transport


@dataclass(frozen=True)
class HidDeviceInfo:
    """What an open device said about itself: enough for a hid-recorder header."""

    name: str
    bus: int
    vendor: int
    product: int
    path: str
    rdesc: bytes


def read_sysfs_descriptor(path: str) -> bytes | None:
    """The report descriptor of ``/dev/hidrawN`` from sysfs (for hidapi < 0.14)."""
    node = os.path.basename(path)
    if not node.startswith("hidraw"):
        return None
    try:
        with open(f"/sys/class/hidraw/{node}/device/report_descriptor", "rb") as f:
            return f.read()
    except OSError:
        return None


class HidTransport:
    """A HID digitizer opened by vendor:product id or by hidapi path.

    ``opener`` makes an unopened hidapi device (default: ``hid_module().device``); tests pass
    a stand-in that plays recorded bytes.  ``on_report(t, data)`` sees every raw report, in
    the reader thread, before decoding.
    """

    def __init__(self, vid: int | None = None, pid: int | None = None, path: str | bytes | None = None,
                 *, opener: Callable[[], Any] | None = None, on_report: ReportHook | None = None,
                 clock: Callable[[], float] = time.monotonic, reconnect_s: float = RECONNECT_S,
                 read_timeout_ms: int = READ_TIMEOUT_MS) -> None:
        if path is None and (vid is None or pid is None):
            raise DeviceError("a HID device needs a vendor and product id, or a path")
        self.vid, self.pid = vid, pid
        self.path = path.decode() if isinstance(path, bytes) else path
        self.on_report = on_report
        self.hook_error: BaseException | None = None
        """The exception that made ``on_report`` fail (it is then no longer called)."""
        self._opener = opener
        self._clock = clock
        self._reconnect_s = reconnect_s
        self._timeout_ms = read_timeout_ms
        self._queue: queue.SimpleQueue[Contact | DeviceStatus] = queue.SimpleQueue()
        self._held: list[Contact | DeviceStatus] = []
        self._stop = threading.Event()
        self._thread: threading.Thread | None = None
        self._device: Any = None
        self._decoder: Any = None
        self._t0 = 0.0
        self.info: HidDeviceInfo | None = None
        self.bad_reports = 0
        self.input_mode_sent: bytes | None = None

    # --- what the device declares (known after start) ---------------------------------------

    @property
    def label(self) -> str:
        if self.path is not None:
            return self.path
        return f"{self.vid:04x}:{self.pid:04x}"

    @property
    def surface(self) -> Surface | None:
        mm = self._decoder.surface_mm if self._decoder is not None else None
        return Surface(*DEFAULT_PX, *mm) if mm else None

    @property
    def max_contacts(self) -> int | None:
        return self._decoder.max_contacts if self._decoder is not None else None

    @property
    def device_info(self) -> dict[str, Any]:
        """For a touch log header's ``device``."""
        info: dict[str, Any] = {"kind": "hid"}
        if self.info is not None:
            info.update(name=self.info.name, vendor=self.info.vendor, product=self.info.product,
                        path=self.info.path)
        return info

    # --- opening ----------------------------------------------------------------------------

    def _new_device(self) -> Any:
        return (self._opener or hid_module().device)()

    def _why_not(self, exc: BaseException) -> str:
        """hidapi says only 'open failed'; find out whether it is absent or forbidden."""
        if self.path is not None and self.path.startswith("/dev/"):
            if not os.path.exists(self.path):
                return "not found (no such device node)"
            if not os.access(self.path, os.R_OK | os.W_OK):
                return f"permission denied; {UDEV_HINT}"
        elif self.path is None:
            try:
                present = hid_module().enumerate(self.vid, self.pid) if self._opener is None else []
            except (DeviceError, OSError):
                present = []
            if not present:
                return "not found (is it plugged in? `touchframe devices list` shows what is)"
            node = _text(present[0].get("path"))
            if node.startswith("/dev/") and not os.access(node, os.R_OK | os.W_OK):
                return f"permission denied on {node}; {UDEV_HINT}"
            return f"present but cannot be opened (permission? {UDEV_HINT})"
        return str(exc) or type(exc).__name__

    def _open(self) -> None:
        """Open, read the descriptor, compile the decoder, set Input Mode."""
        from devices.hid.descriptor import DescriptorError
        from devices.hid.digitizer import DigitizerDecoder

        device = self._new_device()
        try:
            if self.path is not None:
                device.open_path(self.path.encode())
            else:
                device.open(self.vid, self.pid)
        except (OSError, ValueError) as exc:
            raise DeviceError(f"HID device {self.label}: cannot open it: {self._why_not(exc)}") from None
        try:
            rdesc = self._descriptor(device)
            try:
                decoder = DigitizerDecoder.from_descriptor(rdesc)
            except DescriptorError as exc:
                raise DeviceError(f"HID device {self.label}: its report descriptor: {exc}") from None
            self._send_input_mode(device, decoder)
            self._read_contact_max(device, decoder)
            self.info = self._identify(device, rdesc)
        except BaseException:
            _close(device)
            raise
        self._device, self._decoder = device, decoder

    def _descriptor(self, device: Any) -> bytes:
        getter = getattr(device, "get_report_descriptor", None)
        if getter is not None:  # hidapi >= 0.14
            try:
                return bytes(getter())
            except (OSError, ValueError) as exc:
                raise DeviceError(f"HID device {self.label}: cannot read its report descriptor "
                                  f"({exc})") from None
        rdesc = read_sysfs_descriptor(self.path or "")
        if rdesc is None:
            raise DeviceError(f"HID device {self.label}: this hidapi cannot read report descriptors "
                              "(needs hidapi >= 0.14, or open a /dev/hidrawN path)")
        return rdesc

    def _read_contact_max(self, device: Any, decoder: Any) -> None:
        """Ask the device how many contacts it really tracks (the descriptor only gives the
        field's range): the pipeline's ghost rule needs the real number, e.g. 2 on a SMART
        Board whose descriptor allows 10.  Not fatal: the range's maximum stays."""
        spec = decoder.plan.contact_max_feature
        getter = getattr(device, "get_feature_report", None)
        if spec is None or getter is None:
            return
        report_id, length, _ = spec
        try:
            feature = getter(report_id, length)
        except (OSError, ValueError) as exc:
            log.warning("HID device %s: cannot read Contact Count Maximum (%s)", self.label, exc)
            return
        if decoder.apply_contact_max(bytes(feature)) is None:
            log.warning("HID device %s: ignored a Contact Count Maximum feature report %s",
                        self.label, bytes(feature).hex(" "))

    def _send_input_mode(self, device: Any, decoder: Any) -> None:
        if decoder.input_mode is None:
            return
        _, feature = decoder.input_mode
        try:
            result = device.send_feature_report(list(feature))
        except (OSError, ValueError) as exc:
            result, why = -1, str(exc)
        else:
            why = "the device refused it"
        if result is not None and result < 0:  # not fatal: many boards start in multi-touch mode
            log.warning("HID device %s: setting Input Mode failed (%s); it may report as a mouse",
                        self.label, why)
            return
        self.input_mode_sent = bytes(feature)

    def _identify(self, device: Any, rdesc: bytes) -> HidDeviceInfo:
        def ask(name: str) -> str:
            try:
                return _text(getattr(device, name)())
            except (OSError, ValueError, AttributeError):
                return ""

        name = " ".join(p for p in (ask("get_manufacturer_string"), ask("get_product_string")) if p)
        vendor, product, bus, path = self.vid or 0, self.pid or 0, 0x03, self.path or ""
        if self._opener is None:  # the ids and path of a device opened by path, and its bus
            try:
                for entry in hid_module().enumerate(self.vid or 0, self.pid or 0):
                    if self.path is None or _text(entry.get("path")) == self.path:
                        vendor, product = int(entry["vendor_id"]), int(entry["product_id"])
                        bus = LINUX_BUS.get(int(entry.get("bus_type") or 1), 0x03)
                        path = _text(entry.get("path"))
                        break
            except (DeviceError, OSError, KeyError, ValueError):
                pass
        return HidDeviceInfo(name or self.label, bus, vendor, product, path, rdesc)

    # --- the contract -----------------------------------------------------------------------

    def start(self) -> None:
        if self._thread is not None:
            raise RuntimeError("HidTransport.start() twice")
        self._open()
        self._stop.clear()
        self._t0 = self._clock()
        self._thread = threading.Thread(target=self._run, name=f"hid-reader {self.label}", daemon=True)
        self._thread.start()

    def poll(self, until: float = math.inf) -> list[Contact | DeviceStatus]:
        """What the reader queued with ``t <= until``, in time order (later ones wait)."""
        items, self._held = self._held, []
        while True:
            try:
                items.append(self._queue.get_nowait())
            except queue.Empty:
                break
        ready, self._held = due(items, until)
        return ready

    def stop(self) -> None:
        self._stop.set()
        thread, self._thread = self._thread, None
        if thread is not None:
            thread.join(timeout=5.0)
            if thread.is_alive():
                log.error("HID reader thread for %s did not stop", self.label)
                return  # it still owns the device; closing under it could crash hidapi
        _close(self._device)
        self._device = None

    # --- the reader thread ------------------------------------------------------------------

    def _now(self) -> float:
        return self._clock() - self._t0

    def _run(self) -> None:
        while not self._stop.is_set():
            if self._device is None:
                self._reconnect()
                continue
            try:
                data = self._device.read(READ_SIZE, self._timeout_ms)
            except (OSError, ValueError) as exc:
                self._lost(f"read error: {exc}" if str(exc) else "read error")
                continue
            if data:
                self._report(self._now(), bytes(data))

    def _report(self, t: float, data: bytes) -> None:
        from devices.hid.digitizer import ReportError

        hook = self.on_report
        if hook is not None:
            try:
                hook(t, data)
            except Exception as exc:  # a broken recorder must not stop the touches
                log.error("HID device %s: the report hook failed (%s); it is no longer called",
                          self.label, exc)
                self.hook_error, self.on_report = exc, None
        try:  # a declared report without fingers (mouse, pen) decodes to []
            contacts = self._decoder.decode(data, t)
        except ReportError as exc:
            self.bad_reports += 1
            if self.bad_reports <= 10:
                log.warning("HID device %s: report skipped: %s", self.label, exc)
            return
        for contact in contacts:
            self._queue.put(contact)

    def _lost(self, why: str) -> None:
        t = self._now()
        for contact in self._decoder.finish(t):
            self._queue.put(contact)
        _close(self._device)
        self._device = None
        self._queue.put(DeviceStatus(t, LOST, f"HID device {self.label}: {why}"))

    def _reconnect(self) -> None:
        if self._stop.wait(self._reconnect_s):
            return
        try:
            self._open()
        except DeviceError:
            return
        self._queue.put(DeviceStatus(self._now(), BACK, f"HID device {self.label} reopened"))


def _close(device: Any) -> None:
    if device is None:
        return
    with contextlib.suppress(OSError, ValueError):  # closing a device that is already gone
        device.close()
