"""``--device`` specs -> transports: one place that knows every kind of device by its scheme.

    hid:VID:PID       hex vendor and product id, e.g. hid:0b8c:0092 (a SMART Board)
    hid:PATH          a hidapi path, e.g. hid:/dev/hidraw3 (``touchframe devices list`` shows them)
    serial://…        a serial touch controller, e.g. serial:///dev/ttyUSB0?protocol=…&baud=…
    replay:LOG.jsonl  a recorded touch log, played back in real time
    tuio://[BIND][:PORT]  TUIO 1.1 / 2.0 touches over UDP (default 127.0.0.1:3333)

A scheme is looked up first in the entry point group ``touchframe.devices`` (a plugin
package can add a scheme, or replace one) and then in ``BUILTIN``; either names a factory
``factory(spec: str, **options) -> Transport`` that gets the whole spec.  Options are what
the command line says beside ``--device`` (``allow`` = ``--tuio-allow``, ``surface`` =
``--surface``); one is passed only when given, and a factory that takes no such keyword is
told so in one line, so a flag never silently does nothing.  The concrete modules are
imported only when their scheme is asked for, so opening a log never loads hidapi, and a
missing optional library is one line (``DeviceError``), not a traceback.
"""

from __future__ import annotations

import importlib
import inspect
import re
from collections.abc import Callable
from importlib.metadata import entry_points
from typing import Any

from devices.base import DeviceError, Transport

GROUP = "touchframe.devices"
ACCEPTED = ("hid:VID:PID (hex, e.g. hid:0b8c:0092), hid:PATH, "
            "serial:///dev/ttyUSB0?protocol=…&baud=…, replay:LOG.jsonl, tuio://[BIND][:PORT]")
OPTION_FLAGS = {"allow": "--tuio-allow", "surface": "--surface"}
"""The command-line flag of each factory option, for the one-line error."""

BUILTIN: dict[str, str] = {
    "hid": "devices.open:open_hid",
    "serial": "devices.open:open_serial",
    "replay": "devices.open:open_replay",
    "tuio": "devices.tuio:open_tuio",
}
"""The built-in schemes; the same lines are registered as entry points in pyproject.toml."""

_SCHEME = re.compile(r"([A-Za-z][A-Za-z0-9+.-]*):")
_VID_PID = re.compile(r"([0-9A-Fa-f]{1,4}):([0-9A-Fa-f]{1,4})")


def _bad(spec: str, why: str = "unknown device") -> DeviceError:
    return DeviceError(f"{why} {spec!r}; use one of: {ACCEPTED}")


def _load(target: str, scheme: str) -> Callable[[str], Transport]:
    module, _, name = target.partition(":")
    try:
        return getattr(importlib.import_module(module), name)
    except ModuleNotFoundError as exc:
        raise DeviceError(f"{scheme}: devices need the module {exc.name!r}, which is not installed") \
            from None


def factory_for(scheme: str) -> Callable[[str], Transport] | None:
    """The factory for ``scheme``: a registered entry point first, then the built-in table."""
    for ep in entry_points(group=GROUP):
        if ep.name == scheme:
            try:
                return ep.load()
            except ModuleNotFoundError as exc:
                raise DeviceError(f"{scheme}: the device plugin {ep.value!r} cannot be loaded "
                                  f"(missing module {exc.name!r})") from None
    target = BUILTIN.get(scheme)
    return _load(target, scheme) if target is not None else None


def _takes(factory: Callable[..., Transport], name: str) -> bool:
    try:
        params = inspect.signature(factory).parameters.values()
    except (TypeError, ValueError):
        return False
    return any(p.name == name or p.kind is p.VAR_KEYWORD for p in params)


def open_device(spec: str, **options: Any) -> Transport:
    """A transport for ``spec``, not started yet.  Raises ``DeviceError`` (one line) when the
    spec is not one of the accepted forms, an option does not apply to its kind, or its device
    cannot be set up.  Options that are None were not given and are not passed."""
    match = _SCHEME.match(spec.strip())
    if match is None:
        raise _bad(spec)
    scheme = match.group(1).lower()
    factory = factory_for(scheme)
    if factory is None:
        raise _bad(spec)
    given = given_options(options, lambda name: _takes(factory, name), f"{scheme} devices")
    return factory(spec.strip(), **given)


def given_options(options: dict[str, Any], applies: Callable[[str], bool], to: str) -> dict[str, Any]:
    """The ``options`` that were given (not None); a ``DeviceError``, ``FLAG does not apply to
    TO``, for the first (by name) that does not ``apply``.  The one check of it: ``open_device``
    asks it for a device's factory, the explorer for the mouse (no option applies to it), so a
    flag beside any input never silently does nothing, with the same words."""
    given = {name: value for name, value in options.items() if value is not None}
    for name in sorted(given):
        if not applies(name):
            raise DeviceError(f"{OPTION_FLAGS.get(name, name)} does not apply to {to}")
    return given


# --------------------------------------------------------------------- built-in factories


def open_hid(spec: str) -> Transport:
    rest = spec.partition(":")[2]
    if not rest:
        raise _bad(spec, "a hid device needs VID:PID or a path, not")
    from devices.hid.transport import HidTransport

    ids = _VID_PID.fullmatch(rest)
    if ids is not None:
        return HidTransport(vid=int(ids.group(1), 16), pid=int(ids.group(2), 16))
    return HidTransport(path=rest)


def open_serial(spec: str) -> Transport:
    if not spec.lower().startswith("serial://"):
        raise _bad(spec, "a serial device is a URL serial://…, not")
    from devices.serial import SerialTransport

    return SerialTransport.from_url(spec)


def open_replay(spec: str) -> Transport:
    path = spec.partition(":")[2]
    if not path:
        raise _bad(spec, "replay needs a touch log path, not")
    from devices.logreplay import LogReplay

    return LogReplay.from_path(path)  # a bad log is a TouchLogError: file:line: what
