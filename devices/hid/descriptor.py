"""HID report descriptors parsed in layers: bytes -> items -> global/local state -> reports -> fields.

A device describes its own reports; decoding must follow that description, never fixed
offsets, so this module turns the descriptor into plain data (``ReportDescriptor``): every
Input/Output/Feature main item becomes a ``Field`` with its report id, bit offset, size,
count, usages and ranges, and every report id gets its size in bits.  The layering and the
frozen-state-plus-``dataclasses.replace`` habit follow hid-tools' ``hidtools/hid.py``; the
rules for signs, unit exponents and limits follow the Linux kernel's ``drivers/hid/hid-core.c``
(so a descriptor the kernel accepts parses the same way here):

* Logical/Physical Minimum are two's complement for their item size; the matching Maximum is
  read signed only when the minimum is negative (many devices write ``26 ff 00`` or
  ``25 ff`` meaning 255 with a minimum of 0).
* Unit Exponent ``0x0..0xF`` (one nibble, e.g. ``55 0e``) is a 4-bit signed value (-2).
* Usages of 1 or 2 bytes take the Usage Page in effect at the *main* item (HID 1.11 6.2.2.8,
  as Windows and Linux do); 4-byte usages carry their own page.
* Report Size > 256 bits, Report Count > 12288 (the kernel's HID_MAX_USAGES), a report
  longer than 64 KiB, Report ID 0 or > 255, Pop without Push, End Collection without
  Collection, unclosed collections and truncated items are errors.  Long items, Delimiters,
  reserved items and unknown tags are skipped with a warning.

Every problem is one ``DescriptorError(offset, item, message)`` whose ``str()`` is a single
line naming the byte offset, so garbage never escapes as ``IndexError`` or loops forever.
"""

from __future__ import annotations

import dataclasses
import os
import re
from collections.abc import Iterator
from dataclasses import dataclass
from typing import BinaryIO

from devices.hid.usages import (
    APPLICATION,
    COLLECTION_KINDS,
    CONSTANT,
    GLOBAL,
    ITEMS,
    LOCAL,
    LONG_ITEM_PREFIX,
    MAIN,
    MAIN_FLAGS,
    NULL_STATE,
    RELATIVE,
    VARIABLE,
    usage_name,
)

MAX_REPORT_SIZE_BITS = 256  # one field element (kernel: "invalid report_size")
MAX_REPORT_COUNT = 12288  # kernel HID_MAX_USAGES ("invalid report_count")
MAX_REPORT_BYTES = 65536  # a report longer than 64 KiB is not a real device
MAX_PUSH_DEPTH = 16  # the kernel allows 4; real descriptors use 1
MAX_COLLECTION_DEPTH = 64
MAX_DESCRIPTOR_BYTES = 1 << 20

KINDS = ("input", "output", "feature")
_MAIN_KIND = {0x80: "input", 0x90: "output", 0xB0: "feature"}


class DescriptorError(ValueError):
    """A report descriptor that cannot be understood; ``str()`` is one line with the byte offset."""

    def __init__(self, offset: int, item: str, message: str) -> None:
        self.offset = offset
        self.item = item
        self.message = message
        super().__init__(f"report descriptor byte {offset} ({item}): {message}")


# --------------------------------------------------------------------------- layer 1: items


@dataclass(frozen=True, slots=True)
class Item:
    """One short item as it sits in the descriptor."""

    offset: int
    prefix: int
    data: bytes

    @property
    def tag(self) -> int:
        """The prefix with the size bits cleared: the key into ``usages.ITEMS``."""
        return self.prefix & 0xFC

    @property
    def type(self) -> int:
        return (self.prefix >> 2) & 0x3

    @property
    def name(self) -> str:
        entry = ITEMS.get(self.tag)
        return entry[1] if entry else f"item 0x{self.prefix:02x}"

    @property
    def value(self) -> int:
        """Unsigned little-endian data (0 for an empty item)."""
        return int.from_bytes(self.data, "little")

    @property
    def signed(self) -> int:
        """Two's complement data for its own size."""
        return int.from_bytes(self.data, "little", signed=True)

    def __str__(self) -> str:
        raw = " ".join(f"{b:02x}" for b in (self.prefix, *self.data))
        return f"{self.name} [{raw}]"


def iter_items(data: bytes, warnings: list[str] | None = None) -> Iterator[Item]:
    """Split a descriptor into short items; long items are skipped (with a warning)."""
    if len(data) > MAX_DESCRIPTOR_BYTES:
        raise DescriptorError(MAX_DESCRIPTOR_BYTES, "descriptor", f"longer than {MAX_DESCRIPTOR_BYTES} bytes")
    pos, end = 0, len(data)
    while pos < end:
        prefix = data[pos]
        if prefix == LONG_ITEM_PREFIX:
            if pos + 3 > end:
                raise DescriptorError(pos, "Long Item [fe]", "truncated long item header")
            size = data[pos + 1]
            if pos + 3 + size > end:
                raise DescriptorError(pos, "Long Item [fe]", f"long item needs {size} data bytes")
            if warnings is not None:
                warnings.append(f"byte {pos}: long item (tag 0x{data[pos + 2]:02x}) skipped")
            pos += 3 + size
            continue
        size = (0, 1, 2, 4)[prefix & 0x3]
        if pos + 1 + size > end:
            name = ITEMS.get(prefix & 0xFC, (0, f"item 0x{prefix:02x}"))[1]
            raise DescriptorError(pos, f"{name} [{prefix:02x}]",
                                  f"truncated: needs {size} data bytes, {end - pos - 1} left")
        yield Item(pos, prefix, bytes(data[pos + 1 : pos + 1 + size]))
        pos += 1 + size


# --------------------------------------------------------------------------- layer 2: state


@dataclass(frozen=True, slots=True)
class GlobalState:
    """Global items in effect; frozen so Push can keep it and ``replace`` makes the next one."""

    usage_page: int = 0
    logical_min: int = 0
    logical_max: int = 0
    physical_min: int = 0
    physical_max: int = 0
    unit_exponent: int = 0
    unit: int = 0
    report_size: int = 0
    report_id: int = 0
    report_count: int = 0
    # the raw Maximum items: their sign depends on the Minimum, which may come later
    logical_max_item: bytes = b""
    physical_max_item: bytes = b""


def _max_value(raw: bytes, minimum: int) -> int:
    """Kernel rule: the Maximum is signed only when the Minimum is negative."""
    return int.from_bytes(raw, "little", signed=minimum < 0)


@dataclass(frozen=True, slots=True)
class Collection:
    kind: int
    usage: int
    offset: int
    parent: Collection | None = None

    @property
    def kind_name(self) -> str:
        return COLLECTION_KINDS.get(self.kind, f"Vendor 0x{self.kind:02x}")

    @property
    def name(self) -> str:
        return f"{self.kind_name} {usage_name(self.usage)}"

    def path(self) -> tuple[Collection, ...]:
        """Outermost first."""
        chain: list[Collection] = []
        node: Collection | None = self
        while node is not None:
            chain.append(node)
            node = node.parent
        return tuple(reversed(chain))

    @property
    def application(self) -> Collection | None:
        for node in self.path():
            if node.kind == APPLICATION:
                return node
        return None


# --------------------------------------------------------------------------- layer 3: fields


@dataclass(frozen=True, slots=True)
class Field:
    """One Input/Output/Feature main item: ``count`` elements of ``size`` bits each.

    ``bit_offset`` counts from the first data bit of the report, after the report-id byte.
    ``usage_ranges`` keeps the local usages as inclusive ranges (a single Usage is a range of
    one) so a ``Usage Minimum (0) Usage Maximum (0xffffffff)`` costs nothing; ``usage(i)``
    gives the usage of element ``i`` of a variable field (the last usage repeats, HID 1.11
    6.2.2.8).
    """

    kind: str
    report_id: int
    bit_offset: int
    size: int
    count: int
    flags: int
    usage_ranges: tuple[tuple[int, int], ...]
    logical_min: int
    logical_max: int
    physical_min: int
    physical_max: int
    unit: int
    unit_exponent: int
    collection: Collection | None
    offset: int

    @property
    def is_constant(self) -> bool:
        return bool(self.flags & CONSTANT)

    @property
    def is_variable(self) -> bool:
        return bool(self.flags & VARIABLE)

    @property
    def is_array(self) -> bool:
        return not self.flags & VARIABLE

    @property
    def is_relative(self) -> bool:
        return bool(self.flags & RELATIVE)

    @property
    def has_null_state(self) -> bool:
        return bool(self.flags & NULL_STATE)

    @property
    def signed(self) -> bool:
        return self.logical_min < 0

    @property
    def bits(self) -> int:
        return self.size * self.count

    @property
    def usage_count(self) -> int:
        return sum(hi - lo + 1 for lo, hi in self.usage_ranges)

    def usage(self, index: int) -> int | None:
        """Usage of element ``index`` (variable fields), or ``None`` when none was declared."""
        if not self.usage_ranges:
            return None
        for lo, hi in self.usage_ranges:
            if index <= hi - lo:
                return lo + index
            index -= hi - lo + 1
        return self.usage_ranges[-1][1]

    def index_of(self, usage: int) -> int | None:
        """The first element declared with ``usage``, walking the ranges arithmetically."""
        index = 0
        for lo, hi in self.usage_ranges:
            if index >= self.count:
                return None
            if lo <= usage <= hi:
                found = index + usage - lo
                return found if found < self.count else None
            index += hi - lo + 1
        return None

    @property
    def physical_range(self) -> tuple[int, int]:
        """Physical extent; both 0 means 'same as logical' (HID 1.11, 6.2.2.7)."""
        if self.physical_min == 0 and self.physical_max == 0:
            return self.logical_min, self.logical_max
        return self.physical_min, self.physical_max

    @property
    def application(self) -> Collection | None:
        return self.collection.application if self.collection else None

    def in_collection(self, usage: int) -> Collection | None:
        """The nearest enclosing collection with this usage, if any."""
        node = self.collection
        while node is not None:
            if node.usage == usage:
                return node
            node = node.parent
        return None

    @property
    def flag_names(self) -> str:
        return ",".join(on if self.flags & bit else off for bit, off, on in MAIN_FLAGS[:3])


@dataclass(frozen=True, slots=True)
class Report:
    kind: str
    report_id: int
    fields: tuple[Field, ...]
    bits: int
    numbered: bool

    @property
    def data_bytes(self) -> int:
        return (self.bits + 7) // 8

    @property
    def length(self) -> int:
        """Bytes on the wire, including the report-id byte when the descriptor numbers reports."""
        return self.data_bytes + (1 if self.numbered else 0)


@dataclass(frozen=True)
class ReportDescriptor:
    data: bytes
    fields: tuple[Field, ...]
    collections: tuple[Collection, ...]
    reports: dict[tuple[str, int], Report]
    numbered: bool
    warnings: tuple[str, ...]

    @classmethod
    def from_bytes(cls, data: bytes) -> ReportDescriptor:
        return _Parser(bytes(data)).parse()

    @classmethod
    def from_hex(cls, text: str) -> ReportDescriptor:
        return cls.from_bytes(parse_hex(text))

    @classmethod
    def from_stream(cls, stream: BinaryIO) -> ReportDescriptor:
        """A binary stream of raw descriptor bytes (as in sysfs ``report_descriptor``)."""
        return cls.from_bytes(stream.read(MAX_DESCRIPTOR_BYTES + 1))

    @classmethod
    def from_path(cls, path: str | os.PathLike[str]) -> ReportDescriptor:
        """Raw bytes, or space-separated hex when the name ends in ``.hex``."""
        if os.fspath(path).endswith(".hex"):
            with open(path, encoding="utf-8") as f:
                return cls.from_hex(f.read())
        with open(path, "rb") as f:
            return cls.from_stream(f)

    def report(self, kind: str, report_id: int) -> Report | None:
        return self.reports.get((kind, report_id))

    def reports_of(self, kind: str) -> dict[int, Report]:
        return {rid: r for (k, rid), r in self.reports.items() if k == kind}

    def max_length(self, kind: str = "input") -> int:
        return max((r.length for (k, _), r in self.reports.items() if k == kind), default=0)


_HEX_TOKEN = re.compile(r"(?:0x)?([0-9a-fA-F]{2})")


def parse_hex(text: str) -> bytes:
    """Space-separated hex bytes; ``#`` starts a comment that runs to the end of the line."""
    out = bytearray()
    for line in text.splitlines():
        for token in line.split("#", 1)[0].split():
            m = _HEX_TOKEN.fullmatch(token)
            if m is None:
                raise DescriptorError(len(out), "hex", f"not a hex byte: {token[:20]!r}")
            out.append(int(m.group(1), 16))
    return bytes(out)


class _Parser:
    """Scratch state for one parse; the result holds none of it."""

    def __init__(self, data: bytes) -> None:
        self.data = data
        self.warnings: list[str] = []
        self.state = GlobalState()
        self.stack: list[GlobalState] = []
        self.collection: Collection | None = None
        self.depth = 0
        self.collections: list[Collection] = []
        self.fields: list[Field] = []
        self.bits: dict[tuple[str, int], int] = {}
        self.fields_of: dict[tuple[str, int], list[Field]] = {}
        self._reset_local()

    def _reset_local(self) -> None:
        # (value, item size): short usages get their page at the main item
        self.usages: list[tuple[int, int, int, int]] = []  # (lo, hi, lo_size, hi_size)
        self.usage_min: tuple[int, int] | None = None

    def parse(self) -> ReportDescriptor:
        for item in iter_items(self.data, self.warnings):
            kind = ITEMS.get(item.tag, (None, ""))[0]
            if kind == MAIN:
                self._main(item)
            elif kind == GLOBAL:
                self._global(item)
            elif kind == LOCAL:
                self._local(item)
            else:
                self.warnings.append(f"byte {item.offset}: unknown item 0x{item.prefix:02x} skipped")
        if self.collection is not None:
            raise DescriptorError(self.collection.offset, "Collection",
                                  f"{self.depth} collection(s) never closed")
        numbered = any(rid for _, rid in self.bits)
        if numbered and any(rid == 0 for _, rid in self.bits):
            self.warnings.append("fields before the first Report ID in a numbered descriptor")
        reports = {
            key: Report(key[0], key[1], tuple(self.fields_of[key]), bits, numbered)
            for key, bits in self.bits.items()
        }
        return ReportDescriptor(self.data, tuple(self.fields), tuple(self.collections), reports,
                                numbered, tuple(self.warnings))

    # ---- global items

    def _global(self, item: Item) -> None:
        s = self.state
        name = item.name
        if name == "Usage Page":
            s = dataclasses.replace(s, usage_page=item.value & 0xFFFF)
        elif name == "Logical Minimum":
            lo = item.signed
            s = dataclasses.replace(s, logical_min=lo, logical_max=_max_value(s.logical_max_item, lo))
        elif name == "Logical Maximum":
            s = dataclasses.replace(s, logical_max_item=item.data,
                                    logical_max=_max_value(item.data, s.logical_min))
        elif name == "Physical Minimum":
            lo = item.signed
            s = dataclasses.replace(s, physical_min=lo, physical_max=_max_value(s.physical_max_item, lo))
        elif name == "Physical Maximum":
            s = dataclasses.replace(s, physical_max_item=item.data,
                                    physical_max=_max_value(item.data, s.physical_min))
        elif name == "Unit Exponent":
            raw = item.signed
            exp = (raw ^ 0x8) - 0x8 if 0 <= raw <= 0xF else raw
            s = dataclasses.replace(s, unit_exponent=exp)
        elif name == "Unit":
            s = dataclasses.replace(s, unit=item.value)
        elif name == "Report Size":
            if item.value > MAX_REPORT_SIZE_BITS:
                raise DescriptorError(item.offset, str(item), f"Report Size {item.value} > "
                                      f"{MAX_REPORT_SIZE_BITS} bits")
            s = dataclasses.replace(s, report_size=item.value)
        elif name == "Report Count":
            if item.value > MAX_REPORT_COUNT:
                raise DescriptorError(item.offset, str(item), f"Report Count {item.value} > "
                                      f"{MAX_REPORT_COUNT}")
            s = dataclasses.replace(s, report_count=item.value)
        elif name == "Report ID":
            if not 1 <= item.value <= 255:
                raise DescriptorError(item.offset, str(item), f"Report ID {item.value} outside 1..255")
            s = dataclasses.replace(s, report_id=item.value)
        elif name == "Push":
            if len(self.stack) >= MAX_PUSH_DEPTH:
                raise DescriptorError(item.offset, str(item), f"more than {MAX_PUSH_DEPTH} nested Push")
            self.stack.append(s)
        elif name == "Pop":
            if not self.stack:
                raise DescriptorError(item.offset, str(item), "Pop without Push")
            s = self.stack.pop()
        self.state = s

    # ---- local items

    def _local(self, item: Item) -> None:
        name = item.name
        if name == "Usage":
            self.usages.append((item.value, item.value, len(item.data), len(item.data)))
        elif name == "Usage Minimum":
            if self.usage_min is not None:
                self._single_min()
            self.usage_min = (item.value, len(item.data))
        elif name == "Usage Maximum":
            if self.usage_min is None:
                self.warnings.append(f"byte {item.offset}: Usage Maximum without Usage Minimum")
                self.usages.append((item.value, item.value, len(item.data), len(item.data)))
                return
            lo, lo_size = self.usage_min
            self.usage_min = None
            self.usages.append((lo, item.value, lo_size, len(item.data)))
        elif name == "Delimiter":
            self.warnings.append(f"byte {item.offset}: Delimiter ignored (alternate usages)")
        # designator and string indices do not change how a report decodes

    def _single_min(self) -> None:
        assert self.usage_min is not None
        value, size = self.usage_min
        self.warnings.append("Usage Minimum without Usage Maximum used as a single usage")
        self.usages.append((value, value, size, size))
        self.usage_min = None

    def _resolved_usages(self, offset: int) -> tuple[tuple[int, int], ...]:
        if self.usage_min is not None:
            self._single_min()
        page = self.state.usage_page << 16
        out = []
        for lo, hi, lo_size, hi_size in self.usages:
            lo = lo if lo_size == 4 else page | (lo & 0xFFFF)
            hi = hi if hi_size == 4 else page | (hi & 0xFFFF)
            if hi < lo:
                self.warnings.append(f"byte {offset}: usage range 0x{lo:x}..0x{hi:x} is empty")
                continue
            out.append((lo, hi))
        return tuple(out)

    # ---- main items

    def _main(self, item: Item) -> None:
        name = item.name
        if name == "Collection":
            if self.depth >= MAX_COLLECTION_DEPTH:
                raise DescriptorError(item.offset, str(item), f"collections nested deeper than "
                                      f"{MAX_COLLECTION_DEPTH}")
            usages = self._resolved_usages(item.offset)
            usage = usages[0][0] if usages else 0
            self.collection = Collection(item.value & 0xFF, usage, item.offset, self.collection)
            self.collections.append(self.collection)
            self.depth += 1
        elif name == "End Collection":
            if self.collection is None:
                raise DescriptorError(item.offset, str(item), "End Collection without Collection")
            self.collection = self.collection.parent
            self.depth -= 1
        else:
            self._field(item, _MAIN_KIND[item.tag])
        self._reset_local()

    def _field(self, item: Item, kind: str) -> None:
        s = self.state
        key = (kind, s.report_id)
        start = self.bits.get(key, 0)
        end = start + s.report_size * s.report_count
        if end > MAX_REPORT_BYTES * 8:
            raise DescriptorError(item.offset, str(item), f"{kind} report {s.report_id} longer than "
                                  f"{MAX_REPORT_BYTES} bytes")
        self.bits[key] = end
        field = Field(kind, s.report_id, start, s.report_size, s.report_count, item.value,
                      self._resolved_usages(item.offset), s.logical_min, s.logical_max,
                      s.physical_min, s.physical_max, s.unit, s.unit_exponent, self.collection,
                      item.offset)
        self.fields.append(field)
        self.fields_of.setdefault(key, []).append(field)
