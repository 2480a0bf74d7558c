"""The compiled decode plan of a multitouch digitizer: where every finger value sits in a report.

``compile_plan(rdesc)`` reads the parsed descriptor once and keeps, for each input report
that carries fingers, the slots (one per finger collection) and for each slot value a
``FieldPlan`` — byte offset, bit shift, bit size, signedness, logical range and scale.
From those it generates one small straight-line Python function per report
(``ReportPlan.extract``) that unpacks the report with a single ``struct`` call and builds
``(touching, contact_id, x, y)`` tuples; at ~100 000 reports/s there is no time to walk
fields per report, and generated code with the offsets inlined is the cheapest pure-Python
form (the source is kept in ``ReportPlan.source`` for reading).  Only integers and floats
computed here are written into that source, never text from the device.

Which fields make a finger follows the Linux ``hid-multitouch`` driver rather than the
letter of the Windows spec, because real descriptors bend it: within a Touch Screen (0x0D04)
or Touch Pad (0x0D05) application, the finger usages (Tip Switch, Confidence, In Range,
Contact Identifier, X, Y, Width, Height) are assigned to slots in order, and a usage that
repeats opens the next slot (``mt_store_field``) — so finger collections that forgot their
``Usage (Finger)`` still decode, and Stylus/Puck collections inside a touch application are
left to the pen path.  A second X right after an X in the same main item is the kernel's
``ABS_MT_TOOL_X`` and is skipped.

Which reports are multitouch follows ``mt_allocate_report_data``: a report is an MT collection
when one of its variable fields carries a Contact Identifier.  Its ids are used as the device
sends them, even outside the field's logical range (cheap panels leave a ``25 01`` in force
before the Contact ID and then send ids past 1: the ActionStar 2101:1011 sends 2, the 3M
0596:0500 up to 59); the kernel keys its slots on the raw value through
``input_mt_get_slot_by_key``, and hid-tools' ``fill_values`` exempts Contact Id, Contact Max
and Contact Count from its range check for that reason.  An id is never clamped.

An id-less finger report *beside* multitouch reports (the SMART board's input report 6: Tip,
Confidence, Width, Height, X, Y in a Touch Screen application of its own — the single-input
collection that Input Mode 1 selects, and where a board left out of multi-input mode, e.g.
after a failed Input Mode write, sends its touches) is no MT collection for the kernel:
``mt_input_mapping`` hands its usages to hid-input's generic mapping, which makes a
single-touch pointer (Tip Switch -> ``BTN_TOUCH``, X/Y -> ``ABS_X``/``ABS_Y`` clamped to the
logical range; Confidence is no touch state there) on an input node apart from the
multitouch one: 0b8c:0092 is ``MT_CLS_SMART_TECH`` in ``HID_GROUP_MULTITOUCH``, so
``mt_probe`` sets ``HID_QUIRK_MULTI_INPUT`` (one node per report), and the kernel's SMART test
(``SmartTechDigitizer.match_evdev_rule``) has to pick the multitouch node among several Touch
Screen nodes.  Such a report is kept here as a ``single_touch`` plan: touching is Tip Switch
alone (In Range when there is no tip), any Contact Count in it is ignored, and its contact id
is ``single_touch_id`` (one past the largest value any multitouch Contact ID field can carry,
so the two never collide).  Only when no report has a Contact Identifier are id-less finger
reports read as multitouch, slot number as id (hid-core puts a device in
``HID_GROUP_MULTITOUCH`` only for a Contact Identifier, so the kernel leaves such a device to
hid-generic).

Input Mode is written as 2 for a Touch Screen and 3 for a Touch Pad: the kernel's
``MT_INPUTMODE_TOUCHSCREEN``/``MT_INPUTMODE_TOUCHPAD`` (Windows' "multi-input" device mode;
3 is the precision-touchpad value, and the SMART board's Input Mode field has Logical
Maximum 2).  The kernel does it in ``mt_set_modes`` (at probe, open and resume): for every
feature report ``mt_need_to_apply_feature`` sets the *first* Input Mode field only ("some elan
panels wrongly declare 2 input mode features"), writes Contact Count Maximum only for a class
with a fixed maximum (the smaller of it and the logical maximum: 10 for the 3M 0596:0500,
whose class says 60), and sends the report with a SET_REPORT whose failure nobody sees — a
board that did not take it keeps reporting on its single-input collection, which is why that
collection is decoded too.
"""

from __future__ import annotations

import dataclasses
import functools
import struct
from collections.abc import Callable, Iterable
from dataclasses import dataclass, field

from devices.hid.descriptor import DescriptorError, Field, ReportDescriptor
from devices.hid.usages import (
    DG_CONFIDENCE,
    DG_CONTACT_COUNT,
    DG_CONTACT_ID,
    DG_CONTACT_MAX,
    DG_DEVICE_CONFIGURATION,
    DG_HEIGHT,
    DG_IN_RANGE,
    DG_INPUT_MODE,
    DG_STYLUS,
    DG_TIP_SWITCH,
    DG_TOUCH_PAD,
    DG_TOUCH_SCREEN,
    DG_WIDTH,
    GD_X,
    GD_Y,
)

TOUCH_APPLICATIONS = (DG_TOUCH_SCREEN, DG_TOUCH_PAD)
DG_PUCK = 0x0D0021
INPUT_MODE_TOUCH_SCREEN = 2  # kernel MT_INPUTMODE_TOUCHSCREEN
INPUT_MODE_TOUCH_PAD = 3  # kernel MT_INPUTMODE_TOUCHPAD

#: finger usage -> slot role
ROLES: dict[int, str] = {
    DG_TIP_SWITCH: "tip",
    DG_CONFIDENCE: "confidence",
    DG_IN_RANGE: "in_range",
    DG_CONTACT_ID: "contact_id",
    GD_X: "x",
    GD_Y: "y",
    DG_WIDTH: "width",
    DG_HEIGHT: "height",
}
_WANTED = frozenset(ROLES) | {DG_CONTACT_COUNT}

# (unit system nibble, length exponent nibble) -> (numerator, power of ten) of mm per unit
_LENGTH_UNITS = {1: (10, 0), 3: (254, -1)}  # SI linear: 1 cm = 10 mm; English linear: 1 in = 25.4 mm


@dataclass(frozen=True, slots=True)
class FieldPlan:
    """One value: ``(int.from_bytes(report[o:o+n], 'little') >> bit_shift) & mask``, signed if asked."""

    usage: int
    byte_offset: int  # on the wire, counting the report-id byte
    bit_shift: int  # 0..7 within that byte
    bit_size: int
    signed: bool
    logical_min: int
    logical_max: int
    scale: float  # 1 / (logical_max - logical_min); 0.0 when the range is empty
    physical_min: int
    physical_max: int
    unit: int
    unit_exponent: int

    @classmethod
    def of(cls, f: Field, index: int, numbered: bool) -> FieldPlan:
        pos = f.bit_offset + index * f.size + (8 if numbered else 0)
        span = f.logical_max - f.logical_min
        return cls(f.usage(index) or 0, pos // 8, pos % 8, f.size, f.signed, f.logical_min,
                   f.logical_max, 1.0 / span if span > 0 else 0.0, f.physical_min, f.physical_max,
                   f.unit, f.unit_exponent)

    @property
    def byte_len(self) -> int:
        return (self.bit_shift + self.bit_size + 7) // 8

    @property
    def bit_position(self) -> int:
        return self.byte_offset * 8 + self.bit_shift

    @property
    def mask(self) -> int:
        return (1 << self.bit_size) - 1

    def read(self, report: bytes) -> int:
        """The raw value (slow path, for one-off reads such as the contact count)."""
        raw = int.from_bytes(report[self.byte_offset : self.byte_offset + self.byte_len], "little")
        raw = (raw >> self.bit_shift) & self.mask
        if self.signed and self.bit_size and raw >> (self.bit_size - 1):
            raw -= 1 << self.bit_size
        return raw

    def normalize(self, raw: int) -> float:
        return (min(max(raw, self.logical_min), self.logical_max) - self.logical_min) * self.scale

    @property
    def extent_mm(self) -> float | None:
        """Physical extent in mm: (max - min) x 10^exponent x (10 mm per cm | 25.4 mm per inch).

        Only for a pure length unit (system nibble 1 = SI linear or 3 = English linear, length
        exponent 1, no other dimension); ``None`` when no physical extent is declared.
        """
        if self.physical_min == 0 and self.physical_max == 0:
            return None
        system, length, rest = self.unit & 0xF, (self.unit >> 4) & 0xF, self.unit >> 8
        if length != 1 or rest or system not in _LENGTH_UNITS:
            return None
        num, power = _LENGTH_UNITS[system]
        extent = (self.physical_max - self.physical_min) * num
        power += self.unit_exponent
        # integer arithmetic then one division: 14280 x 10 / 10^2 is exactly 1428.0
        mm = extent * 10**power if power >= 0 else extent / 10 ** (-power)
        return float(mm) if mm > 0 else None


@dataclass(frozen=True, slots=True)
class SlotPlan:
    index: int
    tip: FieldPlan | None = None
    confidence: FieldPlan | None = None
    in_range: FieldPlan | None = None
    contact_id: FieldPlan | None = None
    x: FieldPlan | None = None
    y: FieldPlan | None = None
    width: FieldPlan | None = None
    height: FieldPlan | None = None


Extract = Callable[[bytes, int, Callable[[str], None]], list[tuple]]


@dataclass(frozen=True)
class ReportPlan:
    report_id: int
    length: int
    application: int
    slots: tuple[SlotPlan, ...]
    contact_count: FieldPlan | None
    source: str = field(repr=False)
    extract: Extract = field(repr=False, compare=False)
    read_count: Callable[[bytes], int] | None = field(repr=False, compare=False)
    single_touch: bool = False
    """An id-less finger report beside multitouch reports: the kernel's generic single-touch
    node (see the module docstring); decoded as its own stream, one frame per report."""


@dataclass(frozen=True)
class DigitizerPlan:
    reports: dict[int, ReportPlan]
    declared: dict[int, int]  # every input report id -> its length on the wire
    numbered: bool
    max_length: int
    surface_mm: tuple[float, float] | None
    max_contacts: int | None
    input_mode: tuple[int, bytes] | None
    warnings: tuple[str, ...]
    contact_max_feature: tuple[int, int, FieldPlan] | None = None
    """(report id, feature report length incl. id, field) of Contact Count Maximum: the
    descriptor only bounds it (SMART: 0..10), the device says the real value (SMART: 2)."""
    single_touch_id: int | None = None
    """Contact id of the first slot of the ``single_touch`` reports (None when there are none)."""


# ------------------------------------------------------------------------- finding the fingers


def _eligible(f: Field) -> bool:
    app = f.application
    if app is None or app.usage not in TOUCH_APPLICATIONS or f.is_constant or not f.is_variable:
        return False
    if f.size == 0:
        return False
    return f.in_collection(DG_STYLUS) is None and f.in_collection(DG_PUCK) is None


def _wanted_elements(f: Field) -> list[tuple[int, int, bool]]:
    """(element index, usage, same usage as the previous element) for the finger usages of f.

    Walks the usage ranges arithmetically, so a range of 2^32 usages costs nothing; elements
    past the declared usages repeat the last one and are never a new finger value.
    """
    out: list[tuple[int, int, bool]] = []
    index, prev = 0, None
    for lo, hi in f.usage_ranges:
        if index >= f.count:
            break
        if lo == hi:
            if lo in _WANTED:
                out.append((index, lo, prev == lo))
            prev = lo
        else:
            out.extend((index + u - lo, u, False) for u in sorted(_WANTED) if lo <= u <= hi
                       and index + u - lo < f.count)
            prev = hi
        index += hi - lo + 1
    return out


def _slots_of(fields: tuple[Field, ...], numbered: bool, warnings: list[str]):
    slots: list[dict[str, FieldPlan]] = []
    current: dict[str, FieldPlan] = {}
    count: FieldPlan | None = None
    application = 0
    for f in fields:
        if not _eligible(f):
            continue
        for index, usage, repeat in _wanted_elements(f):
            if usage == DG_CONTACT_COUNT:
                if count is None:
                    count = FieldPlan.of(f, index, numbered)
                continue
            role = ROLES[usage]
            if role in current:
                if repeat:  # X, X in one main item: the second is a tool/centre value
                    continue
                slots.append(current)
                current = {}
            current[role] = FieldPlan.of(f, index, numbered)
            application = application or f.application.usage  # type: ignore[union-attr]
    if current:
        slots.append(current)
    usable = []
    for roles in slots:
        x, y = roles.get("x"), roles.get("y")
        if x is None or y is None:
            warnings.append(f"finger slot without {'X' if x is None else 'Y'} ignored")
        elif x.scale == 0.0 or y.scale == 0.0:
            warnings.append("finger slot with an empty X/Y logical range ignored")
        else:
            usable.append(SlotPlan(len(usable), **roles))
    return tuple(usable), count, application


# ------------------------------------------------------------------------------ code generation


def _cells(plans: list[FieldPlan]) -> list[list[int]]:
    """Merge the byte spans of the needed values into non-overlapping [start, end] cells."""
    spans = sorted({(p.byte_offset, p.byte_offset + p.byte_len - 1) for p in plans})
    cells: list[list[int]] = []
    for start, end in spans:
        if cells and start <= cells[-1][1]:
            cells[-1][1] = max(cells[-1][1], end)
        else:
            cells.append([start, end])
    return cells


class _Gen:
    """Source text for one report's ``extract``; one instance per report, thrown away after."""

    def __init__(self, plans: list[FieldPlan]) -> None:
        self.cells = _cells(plans)
        self.fmt = "<"
        self.names: list[str] = []
        self.direct: set[tuple[int, int]] = set()
        self.post: list[str] = []
        pos = 0
        for k, (start, end) in enumerate(self.cells):
            n = end - start + 1
            if start > pos:
                self.fmt += f"{start - pos}x"
            inside = [p for p in plans if start <= p.byte_offset <= end]
            code = {1: "B", 2: "H", 4: "I", 8: "Q"}.get(n)
            exact = len({(p.byte_offset, p.bit_shift, p.bit_size) for p in inside}) == 1 and \
                inside[0].bit_shift == 0 and inside[0].bit_size == n * 8
            if code is None:
                code = f"{n}s"
                self.post.append(f"    c{k} = _from(c{k}, 'little')")
            elif exact:
                self.direct.add((start, n))
                if inside[0].signed:
                    code = code.lower()
            self.fmt += code
            self.names.append(f"c{k}")
            pos = end + 1

    def _cell(self, p: FieldPlan) -> tuple[str, int, int, int]:
        for k, (start, end) in enumerate(self.cells):
            if start <= p.byte_offset <= end:
                return self.names[k], (p.byte_offset - start) * 8 + p.bit_shift, (end - start + 1) * 8, start
        raise AssertionError("value outside every cell")

    def value(self, p: FieldPlan) -> str:
        name, shift, width, start = self._cell(p)
        if (start, width // 8) in self.direct:
            return name
        expr = f"({name} >> {shift})" if shift else name
        if shift + p.bit_size < width:
            expr = f"({expr} & {p.mask:#x})"
        if p.signed and p.bit_size:
            sign = 1 << (p.bit_size - 1)
            expr = f"(({expr} ^ {sign:#x}) - {sign:#x})"
        return expr

    def all_nonzero(self, plans: list[FieldPlan]) -> str:
        """Truth of 'every value nonzero'; 1-bit values in one cell become one mask test."""
        bits: dict[str, int] = {}
        terms = []
        for p in plans:
            name, shift, _, _ = self._cell(p)
            if p.bit_size == 1:
                bits[name] = bits.get(name, 0) | (1 << shift)
            else:
                terms.append(f"({name} & {p.mask << shift:#x}) != 0")
        terms = [f"({name} & {m:#x}) == {m:#x}" for name, m in bits.items()] + terms
        return " and ".join(terms) or "True"


def _clamped(gen: _Gen, p: FieldPlan, var: str, what: str) -> list[str]:
    lines = [f"    {var} = {gen.value(p)}"]
    lo_raw, hi_raw = ((-(1 << (p.bit_size - 1)), (1 << (p.bit_size - 1)) - 1) if p.signed
                      else (0, p.mask))
    if hi_raw > p.logical_max:
        lines.append(f"    if {var} > {p.logical_max}: {var} = {p.logical_max}; "
                     f"warn('{what} above logical maximum')")
    if lo_raw < p.logical_min:
        lines.append(f"    if {var} < {p.logical_min}: {var} = {p.logical_min}; "
                     f"warn('{what} below logical minimum')")
    return lines


def _norm(var: str, p: FieldPlan) -> str:
    return f"{var} * {p.scale!r}" if p.logical_min == 0 else f"({var} - {p.logical_min}) * {p.scale!r}"


def generate(slots: tuple[SlotPlan, ...], contact_count: FieldPlan | None,
             id_base: int = 0) -> tuple[str, str]:
    """Source of ``extract(report, n, warn)`` (and ``read_count(report)``), and its struct format.

    A slot without a Contact Identifier gets ``id_base`` + its slot number as id.
    """
    plans: list[FieldPlan] = []
    for s in slots:
        touch = [s.tip, s.confidence] if s.tip else [s.in_range, s.confidence]
        plans += [p for p in (*touch, s.contact_id, s.x, s.y) if p is not None]
    gen = _Gen(plans)
    names = ", ".join(gen.names)
    lines = ["def extract(report, n, warn, _unpack=_unpack, _from=_from):",
             "    if n <= 0: return []",
             f"    ({names},) = _unpack(report)", *gen.post, "    out = []"]
    for k, s in enumerate(slots):
        touch = [p for p in ((s.tip, s.confidence) if s.tip else (s.in_range, s.confidence)) if p]
        touching = gen.all_nonzero(touch)
        cid = gen.value(s.contact_id) if s.contact_id else str(id_base + k)
        assert s.x is not None and s.y is not None
        lines += _clamped(gen, s.x, f"x{k}", "X") + _clamped(gen, s.y, f"y{k}", "Y")
        lines.append(f"    out.append(({touching}, {cid}, {_norm(f'x{k}', s.x)}, "
                     f"{_norm(f'y{k}', s.y)}))")
        if k < len(slots) - 1:
            lines.append(f"    if n == {k + 1}: return out")
    lines.append("    return out")
    if contact_count is not None:
        p = contact_count
        if p.bit_shift == 0 and p.bit_size == 8 and not p.signed:
            expr = f"report[{p.byte_offset}]"
        else:
            expr = "_read(report)"
        lines += ["", "def read_count(report, _read=_read):", f"    return {expr}"]
    return "\n".join(lines) + "\n", gen.fmt


def _compile(rid: int, slots: tuple[SlotPlan, ...], count: FieldPlan | None, id_base: int = 0):
    source, fmt = generate(slots, count, id_base)
    namespace: dict[str, object] = {
        "_unpack": struct.Struct(fmt).unpack_from,
        "_from": int.from_bytes,
        "_read": count.read if count else None,
    }
    exec(compile(source, f"<hid input report {rid} plan>", "exec"), namespace)
    return source, namespace["extract"], namespace.get("read_count")


# ----------------------------------------------------------------------------------- the plan


def _input_mode(desc: ReportDescriptor, touch_app: int) -> tuple[int, bytes] | None:
    """(report id, feature bytes incl. id) with Input Mode set and every other field 0."""
    candidates = [(f, i) for f in desc.fields if f.kind == "feature" and f.is_variable and f.size
                  and (i := f.index_of(DG_INPUT_MODE)) is not None]
    if not candidates:
        return None
    candidates.sort(key=lambda fi: fi[0].application is None
                    or fi[0].application.usage != DG_DEVICE_CONFIGURATION)  # type: ignore[union-attr]
    f, i = candidates[0]
    report = desc.report("feature", f.report_id)
    assert report is not None
    value = INPUT_MODE_TOUCH_PAD if touch_app == DG_TOUCH_PAD else INPUT_MODE_TOUCH_SCREEN
    p = FieldPlan.of(f, i, desc.numbered)
    data = bytearray(report.length if desc.numbered else report.length + 1)
    data[0] = f.report_id
    shift = p.bit_position + (0 if desc.numbered else 8)  # unnumbered: data after a 0 id byte
    bits = int.from_bytes(data, "little") | ((value & p.mask) << shift)
    return f.report_id, bits.to_bytes(len(data), "little")


def _contact_max_field(desc: ReportDescriptor, touch_app_collections: set[int]) -> Field | None:
    """The Contact Count Maximum feature field, preferring the fingers' own application."""
    best: Field | None = None
    for f in desc.fields:
        if f.kind != "feature" or not f.is_variable:
            continue
        if f.index_of(DG_CONTACT_MAX) is not None:
            app = f.application
            mine = app is not None and app.offset in touch_app_collections
            if mine or best is None:
                best = f
                if mine:
                    break
    return best


def _max_contacts(field: Field | None, slots: int) -> int | None:
    best = field.logical_max if field is not None else None
    return best if best is not None and best > 0 else (slots or None)


def _contact_max_feature(desc: ReportDescriptor, field: Field | None) -> tuple[int, int, FieldPlan] | None:
    if field is None:
        return None
    report = desc.report("feature", field.report_id)
    if report is None:
        return None
    index = field.index_of(DG_CONTACT_MAX)
    assert index is not None
    length = report.length if desc.numbered else report.length + 1
    return field.report_id, length, FieldPlan.of(field, index, desc.numbered)


@functools.lru_cache(maxsize=32)
def compile_plan(rdesc: bytes) -> DigitizerPlan:
    """Parse and compile a descriptor once; raises DescriptorError when it has no usable fingers."""
    desc = ReportDescriptor.from_bytes(rdesc)
    warnings = list(desc.warnings)
    found: dict[int, tuple[tuple[SlotPlan, ...], FieldPlan | None, int]] = {}
    apps: dict[int, int] = {}
    for rid, report in sorted(desc.reports_of("input").items()):
        slots, count, app = _slots_of(report.fields, desc.numbered, warnings)
        if slots:
            found[rid] = (slots, count, app)
            first = next(f for f in report.fields if _eligible(f))
            apps[rid] = first.application.offset  # type: ignore[union-attr]
    with_ids = {rid: v for rid, v in found.items() if any(s.contact_id for s in v[0])}
    multi = with_ids or found
    if not multi:
        touch = [c for c in desc.collections if c.usage in TOUCH_APPLICATIONS]
        raise DescriptorError(touch[0].offset if touch else len(rdesc),
                              "Collection" if touch else "descriptor",
                              "no finger with X and Y in a Touch Screen or Touch Pad application")
    reports = {}
    for rid, (slots, count, app) in multi.items():
        source, extract, read_count = _compile(rid, slots, count)
        length = desc.report("input", rid).length  # type: ignore[union-attr]
        reports[rid] = ReportPlan(rid, length, app, slots, count, source, extract, read_count)
    single = {rid: v for rid, v in found.items() if rid not in multi}
    single_id = _single_touch_id(reports.values()) if single else None
    for rid, (slots, _, app) in single.items():
        reports[rid] = _single_touch_plan(rid, desc.report("input", rid).length,  # type: ignore[union-attr]
                                          app, slots, single_id)  # type: ignore[arg-type]
    first = reports[min(multi)]
    x, y = first.slots[0].x, first.slots[0].y
    assert x is not None and y is not None
    wx, hy = x.extent_mm, y.extent_mm
    declared = {rid: r.length for rid, r in desc.reports_of("input").items()}
    contact_max = _contact_max_field(desc, {apps[r] for r in multi})
    return DigitizerPlan(
        reports=reports,
        declared=declared,
        numbered=desc.numbered,
        max_length=max(declared.values()),
        surface_mm=(wx, hy) if wx and hy else None,
        max_contacts=_max_contacts(contact_max, max(len(reports[r].slots) for r in multi)),
        input_mode=_input_mode(desc, first.application),
        warnings=tuple(warnings),
        contact_max_feature=_contact_max_feature(desc, contact_max),
        single_touch_id=single_id,
    )


def _single_touch_id(multi: Iterable[ReportPlan]) -> int:
    """One past the largest raw value of any multitouch Contact ID field (2^bits: an unsigned
    field reads below it, a signed one below half of it), so no device id can equal it."""
    bits = max((s.contact_id.bit_size for r in multi for s in r.slots if s.contact_id), default=0)
    return 1 << bits


def _single_touch_plan(rid: int, length: int, app: int, slots: tuple[SlotPlan, ...],
                       id_base: int) -> ReportPlan:
    """The kernel's generic single-touch reading of an id-less finger report: Tip Switch is
    the touch (hid-input maps Confidence to no touch state), no Contact Count, fixed ids."""
    slots = tuple(dataclasses.replace(s, confidence=None) for s in slots)
    source, extract, _ = _compile(rid, slots, None, id_base)
    return ReportPlan(rid, length, app, slots, None, source, extract, None, single_touch=True)
