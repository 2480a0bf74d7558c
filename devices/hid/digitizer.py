"""Multitouch digitizer reports -> ``Contact`` samples (down/move/up), tracked by contact id.

``DigitizerDecoder.from_descriptor(rdesc)`` compiles the descriptor once (``devices.hid.plan``)
and ``decode(report, t)`` turns one raw input report into contacts.  Frames follow the
Windows/Linux rules for the Contact Count usage:

* parallel mode — every finger of a scan in one report; the report's Contact Count says how
  many slots are valid (slots past it are padding, the kernel's ``CONTACT_CNT_ACCURATE``);
* hybrid mode — a scan with more fingers than the report has slots spans several reports:
  the first carries the Contact Count of the whole frame, the followers carry 0; nothing is
  emitted until the announced number of fingers has arrived, and the frame's contacts carry
  the time of the report that completed it.  This is ``mt_touch_report``: "a non 0 contact
  count always indicates a first packet" (it sets ``num_expected``), a 0 leaves the frame
  open, and the frame is synced once ``num_received >= num_expected``;
* the announced count is trusted up to 250 contacts (``MT_MAX_MAXCONTACT``), not only up to
  the descriptor's Contact Count Maximum or the Contact Count field's logical maximum: real
  devices exceed both (the 3M 0596:0500 declares ``25 0a`` for both and sends 60-finger
  frames in six 10-slot reports; the kernel takes its maximum from the device class, and
  hid-tools writes Contact Count and Contact Max values past their logical range on purpose);
* a report with Contact Count 0 outside a pending frame is an empty frame (all fingers up).
  The kernel keeps ``num_expected`` from the last frame instead and reads such a report as
  the start of a frame of that size; ending the touches is the safer reading of a report
  that announces nobody;
* without a Contact Count usage every report is a whole frame.

When a frame is complete, a finger whose Tip Switch is 1 (and Confidence, if declared, is 1)
is ``down`` if its id is new and ``move`` otherwise; every finger that was down and is not
touching in this frame — tip 0, confidence 0, or simply missing — goes ``up`` at its last
position (the release report's own X/Y are often zeros).  Ups come first in a frame, so a
lift and a new touch in the same scan never look like one finger too many.  A later
duplicate of a contact id in one frame is ignored (kernel ``IGNORE_DUPLICATES``).  Contact
ids are taken as sent, also outside the Contact ID field's logical range (the kernel keys
its slots on the raw value, ``input_mt_get_slot_by_key``).

An id-less finger report beside the multitouch ones (``ReportPlan.single_touch``, e.g. the
SMART board's report 6) is the kernel's separate single-touch node: it is its own stream,
one frame per report, with the contact id ``plan.single_touch_id``; its reports neither end
nor extend the multitouch fingers or a pending hybrid frame, and vice versa.

Bad reports raise ``ReportError`` (one line; the transport warns and skips): an empty report,
an input report id the descriptor does not declare, a report shorter than declared, or one
longer than the device's longest input report.  Reports up to that longest length are
accepted, because hidapi on Windows pads every input report to it.  Declared input reports
that carry no fingers (a mouse or vendor report) decode to ``[]``.  X/Y outside the logical
range are clamped and counted in ``warnings``; so are a Contact Count above 250 and time
going backwards (the sample keeps the last time instead).
"""

from __future__ import annotations

import math
import time
from collections import Counter

from devices.hid.descriptor import DescriptorError
from devices.hid.plan import DigitizerPlan, FieldPlan, ReportPlan, compile_plan
from touchframe.events import DOWN, MOVE, UP, Contact

__all__ = ["DescriptorError", "DigitizerDecoder", "ReportError", "bench_reports", "encode_frame",
           "make_stream"]

_new = tuple.__new__  # Contact(...) without NamedTuple's keyword handling: ~2x faster
MAX_CONTACTS = 250  # Linux MT_MAX_MAXCONTACT


class ReportError(ValueError):
    """An input report that does not match the descriptor; ``str()`` is one line."""


class DigitizerDecoder:
    """Stateful decoder for one device: the compiled plan plus the fingers currently down."""

    def __init__(self, plan: DigitizerPlan) -> None:
        self.plan = plan
        self.surface_mm: tuple[float, float] | None = plan.surface_mm
        self.max_contacts: int | None = plan.max_contacts
        self.input_mode: tuple[int, bytes] | None = plan.input_mode
        self.report_ids: frozenset[int] = frozenset(r for r, p in plan.reports.items() if not p.single_touch)
        """The multitouch finger reports (with Contact Identifiers)."""
        self.single_touch_ids: frozenset[int] = frozenset(plan.reports) - self.report_ids
        """Id-less finger reports beside them, decoded as a single-touch stream."""
        self.warnings: Counter[str] = Counter()
        self._numbered = plan.numbered
        self._declared = plan.declared
        self._max_length = plan.max_length
        self._reports: dict[int, ReportPlan] = plan.reports
        self._down: dict[int, Contact] = {}
        self._single: dict[int, Contact] = {}  # the single-touch stream's fingers
        self._buffer: list[tuple] = []
        self._expected = 0
        self._t = -math.inf
        # a frame waits for at most 250 fingers (the kernel's MT_MAX_MAXCONTACT), so a garbage
        # count cannot grow the buffer forever; not the descriptor's Contact Count Maximum,
        # which real devices exceed (see the module docstring)
        self._cap = max(MAX_CONTACTS, max(len(r.slots) for r in plan.reports.values()))

    def apply_contact_max(self, feature: bytes) -> int | None:
        """Read the device's Contact Count Maximum from its feature report (as the transport
        got it with get_feature_report) and use it when it is sensible; returns it or None."""
        spec = self.plan.contact_max_feature
        if spec is None:
            return None
        report_id, _, field = spec
        data = bytes(feature)
        if len(data) < field.byte_offset + field.byte_len or (self._numbered and data[0] != report_id):
            return None
        value = field.read(data)
        if not 0 < value <= max(field.logical_max, 1) or value > MAX_CONTACTS:
            return None
        self.max_contacts = value
        return value

    @classmethod
    def from_descriptor(cls, rdesc: bytes) -> DigitizerDecoder:
        """Raises DescriptorError for a bad descriptor or one without an X/Y finger."""
        return cls(compile_plan(bytes(rdesc)))

    def _warn(self, what: str) -> None:
        self.warnings[what] += 1

    def decode(self, report: bytes, t: float) -> list[Contact]:
        """One raw input report (report-id byte first when the descriptor numbers reports)."""
        if not report:
            raise ReportError("empty input report")
        rid = report[0] if self._numbered else 0
        plan = self._reports.get(rid)
        n = len(report)
        if plan is None:
            length = self._declared.get(rid)
            if length is None:
                raise ReportError(f"input report id {rid} is not in the report descriptor")
            self._check_length(rid, n, length)
            return []
        if n != plan.length:
            self._check_length(rid, n, plan.length)
        if t < self._t:
            self._warn("time went backwards")
            t = self._t
        self._t = t
        read_count = plan.read_count
        if read_count is None:
            if plan.single_touch:
                return self._single_touch(plan, report, t)
            return self._frame(plan.extract(report, len(plan.slots), self._warn), t, True)
        count = read_count(report)
        if count > 0:
            out = self._flush(t) if self._expected else []
            if count <= len(plan.slots):
                contacts = self._frame(plan.extract(report, count, self._warn), t, True)
                return out + contacts if out else contacts
            if count > self._cap:
                self._warn(f"contact count above {self._cap}")
                count = self._cap
            self._expected = count
            self._buffer = plan.extract(report, len(plan.slots), self._warn)
            return out
        if not self._expected:
            return self._frame([], t, True)
        self._buffer += plan.extract(report, self._expected - len(self._buffer), self._warn)
        if len(self._buffer) < self._expected:
            return []
        slots, self._buffer, self._expected = self._buffer, [], 0
        return self._frame(slots, t, True)

    def _check_length(self, rid: int, n: int, length: int) -> None:
        if n < length:
            raise ReportError(f"input report {rid} truncated: {n} bytes, the descriptor says {length}")
        if n > self._max_length:
            raise ReportError(f"input report {rid} too long: {n} bytes, the descriptor says {length}")

    def _single_touch(self, plan: ReportPlan, report: bytes, t: float) -> list[Contact]:
        """One frame of the single-touch stream, against that stream's own fingers."""
        self._down, self._single = self._single, self._down
        out = self._frame(plan.extract(report, len(plan.slots), self._warn), t, True)
        self._down, self._single = self._single, self._down
        return out

    def _flush(self, t: float) -> list[Contact]:
        """A new frame began before the last one was complete: keep what came, end nobody."""
        self._warn("hybrid frame incomplete")
        slots, self._buffer, self._expected = self._buffer, [], 0
        return self._frame(slots, t, False)

    def _frame(self, slots: list[tuple], t: float, complete: bool) -> list[Contact]:
        prev = self._down
        new: dict[int, Contact] = {}
        moved = []
        for touching, cid, x, y in slots:
            if touching:
                if cid in new:
                    self._warn("duplicate contact id in one frame")
                    continue
                c = new[cid] = _new(Contact, (t, cid, MOVE if cid in prev else DOWN, x, y, None))
                moved.append(c)
        if not complete:
            self._down = {**prev, **new}
            return moved
        self._down = new
        if new.keys() == prev.keys():
            return moved
        ups = [_new(Contact, (t, cid, UP, c.x, c.y, None)) for cid, c in prev.items() if cid not in new]
        return ups + moved if moved else ups

    def finish(self, t: float) -> list[Contact]:
        """Up for every finger still down (unplug, end of a recording); forgets a partial frame."""
        t = max(t, self._t)
        out = [_new(Contact, (t, cid, UP, c.x, c.y, None)) for down in (self._down, self._single)
               for cid, c in down.items()]
        self._down, self._single, self._buffer, self._expected = {}, {}, [], 0
        return out


# ----------------------------------------------------------------------------- encode and bench


def _put(bits: int, p: FieldPlan | None, value: int) -> int:
    if p is None:
        return bits
    return bits | ((value & p.mask) << p.bit_position)


def _raw(p: FieldPlan, v: float) -> int:
    return p.logical_min + round(min(max(v, 0.0), 1.0) * (p.logical_max - p.logical_min))


def encode_frame(plan: ReportPlan, contacts: list[tuple[int, bool, float, float]]) -> list[bytes]:
    """Reports for one frame of ``(contact id, touching, x, y)``, split in hybrid fashion.

    For benchmarks and the mouse/replay side, written from the plan; the tests build their
    reports independently, byte by byte, from the descriptor.
    """
    reports = []
    per = len(plan.slots)
    for first in range(0, max(len(contacts), 1), per):
        chunk = contacts[first : first + per]
        bits = plan.report_id if plan.report_id else 0
        if plan.contact_count is not None:
            bits = _put(bits, plan.contact_count, len(contacts) if first == 0 else 0)
        for slot, (cid, touching, x, y) in zip(plan.slots, chunk, strict=False):
            assert slot.x is not None and slot.y is not None
            for flag in (slot.tip, slot.confidence, slot.in_range):
                bits = _put(bits, flag, 1 if touching else 0)
            bits = _put(bits, slot.contact_id, cid)
            bits = _put(bits, slot.x, _raw(slot.x, x))
            bits = _put(bits, slot.y, _raw(slot.y, y))
        reports.append(bits.to_bytes(plan.length, "little"))
    return reports


def make_stream(rdesc: bytes, n: int = 10_000, fingers: int = 2) -> list[bytes]:
    """``n`` reports of ``fingers`` fingers circling the surface, lifting every 120 frames.

    Two fingers is the SMART board's usual load; 10 fills a parallel 10-finger report.  More
    fingers than the report has slots gives a hybrid stream (several reports per frame).
    """
    plan = compile_plan(bytes(rdesc))
    rplan = max((r for r in plan.reports.values() if not r.single_touch), key=lambda r: len(r.slots))
    id_field = rplan.slots[0].contact_id
    id_span = (id_field.logical_max - id_field.logical_min + 1) if id_field else fingers
    reports: list[bytes] = []
    frame = 0
    while len(reports) < n:
        stroke, step = divmod(frame, 121)
        ids = [(stroke * fingers + k) % max(id_span, fingers) for k in range(fingers)]
        touching = step < 120
        contacts = []
        for k, cid in enumerate(ids):
            angle = 2 * math.pi * (k / fingers + min(step, 119) / 240)
            r = 0.1 + 0.3 * (k + 1) / (fingers + 1)
            contacts.append((cid, touching, 0.5 + r * math.cos(angle), 0.5 + r * math.sin(angle)))
        reports += encode_frame(rplan, contacts)
        frame += 1
    return reports[:n]


def bench_reports(rdesc: bytes, reports: list[bytes]) -> float:
    """Reports decoded per second, one run on one core (the compile is not timed)."""
    decoder = DigitizerDecoder.from_descriptor(rdesc)
    decode = decoder.decode
    dt = 1 / 120
    t = 0.0
    start = time.perf_counter()
    for report in reports:
        decode(report, t)
        t += dt
    elapsed = time.perf_counter() - start
    return len(reports) / elapsed if elapsed > 0 else math.inf
