"""HID item codes and usage names as data tables, so the parser stays a loop over lookups.

The numbers come from the USB HID 1.11 specification (section 6.2.2, item tags) and the HID
Usage Tables (pages 0x01 Generic Desktop, 0x09 Button, 0x0D Digitizers).  Only the names this
project prints or matches on are listed; an unknown usage prints as hex.
"""

from __future__ import annotations

MAIN, GLOBAL, LOCAL, RESERVED = 0, 1, 2, 3
ITEM_TYPES = ("Main", "Global", "Local", "Reserved")

#: short-item prefix with the size bits cleared (``prefix & 0xFC``) -> (type, name)
ITEMS: dict[int, tuple[int, str]] = {
    0x80: (MAIN, "Input"),
    0x90: (MAIN, "Output"),
    0xB0: (MAIN, "Feature"),
    0xA0: (MAIN, "Collection"),
    0xC0: (MAIN, "End Collection"),
    0x04: (GLOBAL, "Usage Page"),
    0x14: (GLOBAL, "Logical Minimum"),
    0x24: (GLOBAL, "Logical Maximum"),
    0x34: (GLOBAL, "Physical Minimum"),
    0x44: (GLOBAL, "Physical Maximum"),
    0x54: (GLOBAL, "Unit Exponent"),
    0x64: (GLOBAL, "Unit"),
    0x74: (GLOBAL, "Report Size"),
    0x84: (GLOBAL, "Report ID"),
    0x94: (GLOBAL, "Report Count"),
    0xA4: (GLOBAL, "Push"),
    0xB4: (GLOBAL, "Pop"),
    0x08: (LOCAL, "Usage"),
    0x18: (LOCAL, "Usage Minimum"),
    0x28: (LOCAL, "Usage Maximum"),
    0x38: (LOCAL, "Designator Index"),
    0x48: (LOCAL, "Designator Minimum"),
    0x58: (LOCAL, "Designator Maximum"),
    0x78: (LOCAL, "String Index"),
    0x88: (LOCAL, "String Minimum"),
    0x98: (LOCAL, "String Maximum"),
    0xA8: (LOCAL, "Delimiter"),
}

LONG_ITEM_PREFIX = 0xFE

#: Collection item data -> name (HID 1.11, 6.2.2.6)
COLLECTION_KINDS: dict[int, str] = {
    0x00: "Physical",
    0x01: "Application",
    0x02: "Logical",
    0x03: "Report",
    0x04: "Named Array",
    0x05: "Usage Switch",
    0x06: "Usage Modifier",
}
PHYSICAL, APPLICATION, LOGICAL = 0x00, 0x01, 0x02

#: Input/Output/Feature flag bits (HID 1.11, 6.2.2.5); name of the bit when it is set
MAIN_FLAGS: tuple[tuple[int, str, str], ...] = (
    (0x001, "Data", "Cnst"),
    (0x002, "Arr", "Var"),
    (0x004, "Abs", "Rel"),
    (0x008, "NoWrap", "Wrap"),
    (0x010, "Lin", "NonLin"),
    (0x020, "Pref", "NoPref"),
    (0x040, "NoNull", "Null"),
    (0x080, "NonVol", "Vol"),
    (0x100, "Bit", "Buff"),
)
CONSTANT, VARIABLE, RELATIVE, NULL_STATE = 0x001, 0x002, 0x004, 0x040

USAGE_PAGES: dict[int, str] = {
    0x01: "Generic Desktop",
    0x02: "Simulation",
    0x06: "Generic Device",
    0x07: "Keyboard",
    0x08: "LED",
    0x09: "Button",
    0x0C: "Consumer",
    0x0D: "Digitizers",
    0x0F: "Physical Input Device",
    0x20: "Sensors",
}

GD_POINTER, GD_MOUSE = 0x010001, 0x010002
GD_X, GD_Y = 0x010030, 0x010031

DG_DIGITIZER = 0x0D0001
DG_PEN = 0x0D0002
DG_TOUCH_SCREEN = 0x0D0004
DG_TOUCH_PAD = 0x0D0005
DG_DEVICE_CONFIGURATION = 0x0D000E
DG_STYLUS = 0x0D0020
DG_FINGER = 0x0D0022
DG_DEVICE_SETTINGS = 0x0D0023
DG_TIP_PRESSURE = 0x0D0030
DG_IN_RANGE = 0x0D0032
DG_TIP_SWITCH = 0x0D0042
DG_CONFIDENCE = 0x0D0047
DG_WIDTH = 0x0D0048
DG_HEIGHT = 0x0D0049
DG_CONTACT_ID = 0x0D0051
DG_INPUT_MODE = 0x0D0052
DG_DEVICE_INDEX = 0x0D0053
DG_CONTACT_COUNT = 0x0D0054
DG_CONTACT_MAX = 0x0D0055
DG_SCAN_TIME = 0x0D0056

USAGES: dict[int, str] = {
    GD_POINTER: "Pointer",
    GD_MOUSE: "Mouse",
    GD_X: "X",
    GD_Y: "Y",
    0x010038: "Wheel",
    DG_DIGITIZER: "Digitizer",
    DG_PEN: "Pen",
    DG_TOUCH_SCREEN: "Touch Screen",
    DG_TOUCH_PAD: "Touch Pad",
    0x0D0006: "White Board",
    DG_DEVICE_CONFIGURATION: "Device Configuration",
    DG_STYLUS: "Stylus",
    DG_FINGER: "Finger",
    DG_DEVICE_SETTINGS: "Device Settings",
    DG_TIP_PRESSURE: "Tip Pressure",
    DG_IN_RANGE: "In Range",
    0x0D003C: "Invert",
    0x0D003F: "Azimuth",
    DG_TIP_SWITCH: "Tip Switch",
    0x0D0044: "Barrel Switch",
    0x0D0045: "Eraser",
    DG_CONFIDENCE: "Confidence",
    DG_WIDTH: "Width",
    DG_HEIGHT: "Height",
    DG_CONTACT_ID: "Contact Identifier",
    DG_INPUT_MODE: "Input Mode",
    DG_DEVICE_INDEX: "Device Index",
    DG_CONTACT_COUNT: "Contact Count",
    DG_CONTACT_MAX: "Contact Count Maximum",
    DG_SCAN_TIME: "Scan Time",
    0x0D0038: "Transducer Index",
}


def page_name(page: int) -> str:
    if page in USAGE_PAGES:
        return USAGE_PAGES[page]
    if 0xFF00 <= page <= 0xFFFF:
        return f"Vendor 0x{page:04x}"
    return f"0x{page:04x}"


def usage_name(usage: int) -> str:
    """``Digitizers/Tip Switch`` style name for a 32-bit usage (page << 16 | id)."""
    name = USAGES.get(usage)
    if name is not None:
        return name
    return f"{page_name(usage >> 16)}/0x{usage & 0xFFFF:04x}"
