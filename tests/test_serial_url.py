"""``serial://`` device URLs: defaults per protocol, and one-line errors for everything wrong."""

from __future__ import annotations

import pytest

from devices.base import DeviceError
from devices.serial import SerialTransport, parse_url


def test_defaults_per_protocol():
    w = parse_url("serial:///dev/ttyUSB0?protocol=w8001")
    assert (w.port, w.protocol, w.baud, w.baud_given, w.rtscts, w.timeout) == (
        "/dev/ttyUSB0", "w8001", 38400, False, False, 1.0)
    e = parse_url("serial:///dev/ttyS1?protocol=elo")
    assert (e.baud, e.rtscts, e.reconnect, e.limits) == (9600, True, 1.0, {})


def test_explicit_parameters():
    c = parse_url("serial:///dev/ttyS0?protocol=elo&baud=19200&timeout=0.5&rtscts=0&reconnect=0"
                  "&xmin=4000&xmax=96&ymin=100&ymax=3900")
    assert (c.baud, c.baud_given, c.timeout, c.rtscts, c.reconnect) == (19200, True, 0.5, False, 0.0)
    assert c.limits == {"xmin": 4000, "xmax": 96, "ymin": 100, "ymax": 3900}
    assert parse_url("serial://COM3?protocol=w8001&xmax=2047").port == "COM3"
    assert parse_url("serial:///dev/serial/by-id/usb-Wacom%20ISD?protocol=w8001").port == \
        "/dev/serial/by-id/usb-Wacom ISD"


@pytest.mark.parametrize(("url", "message"), [
    ("serial:///dev/ttyUSB0?protocol=smart", "unknown protocol 'smart'"),
    ("serial:///dev/ttyUSB0", "no protocol"),
    ("serial:///dev/ttyUSB0?protocol=w8001&baud=fast", "baud='fast' is not a number"),
    ("serial:///dev/ttyUSB0?protocol=w8001&baud=12345", "bad baud 12345"),
    ("serial:///dev/ttyUSB0?protocol=w8001&baud=-9600", "bad baud"),
    ("serial:///dev/ttyUSB0?protocol=elo&parity=E", "unknown parameter 'parity'"),
    ("serial:///dev/ttyUSB0?protocol=elo&timeout=0", "timeout must be > 0"),
    ("serial:///dev/ttyUSB0?protocol=elo&timeout=nan", "not a number"),
    ("serial:///dev/ttyUSB0?protocol=elo&rtscts=yes", "must be 0 or 1"),
    ("serial:///dev/ttyUSB0?protocol=elo&xmin=5&xmax=5", "empty"),
    ("serial:///dev/ttyUSB0?protocol=w8001&xmin=5", "xmin does not apply to w8001"),
    ("serial:///dev/ttyUSB0?protocol=w8001&xmax=0", "must be positive"),
    ("serial://dev/ttyUSB0?protocol=w8001", "three slashes"),
    ("serial://?protocol=w8001", "names no port"),
    ("hid:056a:00e6", "not a serial URL"),
])
def test_bad_urls_are_one_line_device_errors(url, message):
    with pytest.raises(DeviceError, match=message) as err:
        SerialTransport.from_url(url)
    assert "\n" not in str(err.value)


def test_a_port_that_cannot_be_opened_is_a_device_error(tmp_path):
    transport = SerialTransport.from_url(f"serial://{tmp_path}/ttyNONE?protocol=elo")
    with pytest.raises(DeviceError, match=r"cannot open .*ttyNONE") as err:
        transport.start()
    assert "\n" not in str(err.value)
    with pytest.raises(RuntimeError, match="before start"):
        transport.poll()
