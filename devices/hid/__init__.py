"""HID digitizers: report-descriptor parsing, the compiled finger decoder, recordings, hidapi.

``descriptor`` parses a report descriptor into fields; ``plan`` compiles the finger fields of
a digitizer into a decode plan; ``digitizer`` turns input reports into contact samples.  The
hidapi transport and the hid-recorder format live beside them and import hidapi only there,
so decoding (tests, replay, benchmarks) never needs the library or a device.

``FIXTURES`` holds real devices' descriptors (see ``fixtures/README.md`` for where each
comes from); ``fixture(name)`` returns one as bytes.
"""

from __future__ import annotations

from pathlib import Path

FIXTURES = Path(__file__).resolve().parent / "fixtures"

#: short names used by the benchmark and tests -> fixture file stem
FIXTURE_NAMES = {
    "smart": "smart_0b8c_0092",  # SMART board: fingers in report 3, 4 slots, up to 10 contacts
    "parallel10": "ilitek_222a_0015",  # 10 fingers in one report
    "hybrid": "3m_0596_051c",  # 6 slots per report, up to 20 contacts
    "ntrig": "ntrig_1b96_0c03",  # 2 slots per report, up to 11 contacts, Push/Pop
}


def fixture(name: str) -> bytes:
    """A fixture descriptor by short name (``smart``, ``parallel10``, …) or file stem."""
    from devices.hid.descriptor import parse_hex

    stem = FIXTURE_NAMES.get(name, name)
    return parse_hex((FIXTURES / f"{stem}.rdesc.hex").read_text(encoding="utf-8"))
