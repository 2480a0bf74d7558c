"""``SerialTransport`` over a real pseudo-terminal: pyserial opens the slave, the test is the device.

The test plays the controller on the master side of ``os.openpty()`` (raw mode, so the
line discipline passes bytes through untouched): it answers the open-time commands it
reads, writes packet bytes (whole, split byte by byte, with garbage and bad checksums
between), and hangs up by closing the master, which the transport sees as a lost port.
Waits poll with short timeouts; nothing sleeps longer than a few milliseconds at a time.
"""

from __future__ import annotations

import os
import select
import threading
import time
from collections.abc import Callable, Iterator

import pytest

from devices.base import BACK, LOST, DeviceStatus
from devices.serial import SerialTransport, elo
from devices.serial import encode as synth
from touchframe.events import DOWN, MOVE, UP, Contact

tty = pytest.importorskip("tty", reason="pseudo-terminals are POSIX-only")

FAST = {"settle_s": 0.01}
TOUCH_QUERY = synth.w8001_touch_query(5, 4095, 4095)
PEN_QUERY = synth.w8001_pen_query(26312, 16520)


class PtyDevice:
    """The controller end of a pty pair: records what the host sends, answers commands."""

    def __init__(self, replies: dict[bytes, list[bytes | None]] | None = None) -> None:
        self.master, self.slave = os.openpty()
        tty.setraw(self.master)
        self.path = os.ttyname(self.slave)
        self.replies = {cmd: list(answers) for cmd, answers in (replies or {}).items()}
        self.received = bytearray()
        self._pending = bytearray()
        self._stop = threading.Event()
        self._lock = threading.Lock()
        self._thread = threading.Thread(target=self._serve, daemon=True)
        self._thread.start()

    def _serve(self) -> None:
        while not self._stop.is_set():
            try:
                ready, _, _ = select.select([self.master], [], [], 0.01)
                data = os.read(self.master, 1024) if ready else b""
            except (OSError, ValueError):
                return
            with self._lock:
                self.received += data
                self._pending += data
                self._answer()

    def _answer(self) -> None:
        while True:
            hits = [(self._pending.find(cmd), cmd) for cmd in self.replies if cmd in self._pending]
            if not hits:
                return
            at, cmd = min(hits)
            del self._pending[:at + len(cmd)]
            answers = self.replies[cmd]
            answer = answers.pop(0) if len(answers) > 1 else answers[0]
            if answer:
                os.write(self.master, answer)

    def send(self, data: bytes, *, byte_delay: float = 0.0) -> None:
        if not byte_delay:
            os.write(self.master, data)
            return
        for i in range(len(data)):
            os.write(self.master, data[i:i + 1])
            time.sleep(byte_delay)

    def wait_received(self, n: int, timeout: float = 2.0) -> bytes:
        deadline = time.monotonic() + timeout
        while len(self.received) < n and time.monotonic() < deadline:
            time.sleep(0.002)
        with self._lock:
            return bytes(self.received)

    def hang_up(self) -> None:
        self._stop.set()
        self._thread.join()
        os.close(self.master)

    def close(self) -> None:
        if not self._stop.is_set():
            self.hang_up()
        os.close(self.slave)


@pytest.fixture
def devices() -> Iterator[Callable[..., PtyDevice]]:
    made: list[PtyDevice] = []

    def make(replies: dict[bytes, list[bytes | None]] | None = None) -> PtyDevice:
        made.append(PtyDevice(replies))
        return made[-1]

    yield make
    for dev in made:
        dev.close()


@pytest.fixture
def transports() -> Iterator[Callable[..., SerialTransport]]:
    made: list[SerialTransport] = []

    def make(url: str) -> SerialTransport:
        made.append(SerialTransport.from_url(url, **FAST))
        made[-1].start()
        return made[-1]

    yield make
    for transport in made:
        transport.stop()


def poll_until(transport: SerialTransport, done: Callable[[list], bool], timeout: float = 2.0) -> list:
    got: list[Contact | DeviceStatus] = []
    deadline = time.monotonic() + timeout
    while not done(got) and time.monotonic() < deadline:
        got += transport.poll()
        time.sleep(0.002)
    return got


def ups(ids: set[int]) -> Callable[[list], bool]:
    return lambda got: ids <= {c.id for c in got if isinstance(c, Contact) and c.type == UP}


def pinch() -> list[bytes]:
    """Finger 1 down, finger 2 joins, both spread, finger 2 lifts, then finger 1."""
    p = synth.w8001_2fg
    return [p(True, 1000, 1000), p(True, 1000, 1000, True, 3000, 3000), p(True, 900, 900, True, 3100, 3100),
            p(True, 800, 800, False, 0, 0), p(False, 0, 0)]


PINCH = [(0, DOWN), (0, MOVE), (1, DOWN), (0, MOVE), (1, MOVE), (0, MOVE), (1, UP), (0, UP)]


def w8001_device(devices) -> PtyDevice:
    return devices({b"*": [PEN_QUERY], b"%": [TOUCH_QUERY]})


def test_w8001_open_sends_stop_query_touch_query_start(devices, transports):
    dev = w8001_device(devices)
    transport = transports(f"serial://{dev.path}?protocol=w8001&timeout=0.5")
    assert dev.wait_received(4) == b"0*%1"
    assert transport.max_contacts == 2
    assert transport.surface.size_mm() == pytest.approx((263.12, 165.2))
    assert transport.description == f"Wacom Serial Penabled 2FG Touchscreen on {dev.path}"
    assert transport.warnings == []
    assert transport.poll() == []


def test_w8001_two_finger_pinch(devices, transports):
    dev = w8001_device(devices)
    transport = transports(f"serial://{dev.path}?protocol=w8001&timeout=0.5")
    dev.wait_received(4)
    for packet in pinch():
        dev.send(packet)
        time.sleep(0.005)
    got = poll_until(transport, ups({0, 1}))
    assert [(c.id, c.type) for c in got] == PINCH
    assert got[0][3:5] == pytest.approx((1000 / 4095, 1000 / 4095))
    assert got[6] == Contact(got[6].t, 1, UP, 3100 / 4095, 3100 / 4095)
    times = [c.t for c in got]
    assert times == sorted(times) and 0 <= times[0] < 5
    assert transport.stats == {"packets": 5, "dropped_bytes": 0, "bad_packets": 0, "out_of_range": 0}


def test_w8001_garbage_between_packets_and_byte_by_byte_reads(devices, transports):
    dev = w8001_device(devices)
    transport = transports(f"serial://{dev.path}?protocol=w8001&timeout=0.5")
    dev.wait_received(4)
    garbage = [b"\x00\x41\x7f", b"", synth.w8001_2fg(True, 5, 5)[:4], b"noise", b""]
    stream = b"".join(g + p for g, p in zip(garbage, pinch(), strict=True))
    dev.send(stream, byte_delay=0.0005)
    got = poll_until(transport, ups({0, 1}))
    assert [(c.id, c.type) for c in got] == PINCH
    assert transport.stats["dropped_bytes"] == 3 + 4 + 5 and transport.stats["bad_packets"] == 1


def test_w8001_falls_back_to_19200_when_nothing_answers_at_38400(devices, transports):
    dev = devices({b"*": [None, PEN_QUERY], b"%": [None, TOUCH_QUERY]})  # silent the first time
    transport = transports(f"serial://{dev.path}?protocol=w8001&timeout=0.1")
    assert dev.wait_received(8) == b"0*%1" * 2
    assert transport._port.baudrate == 19200
    assert any("answered at 19200 baud" in w for w in transport.warnings)
    assert transport.max_contacts == 2 and transport.surface is not None


def test_w8001_with_no_replies_still_reads_two_fingers(devices, transports):
    dev = devices()
    transport = transports(f"serial://{dev.path}?protocol=w8001&baud=38400&timeout=0.05&xmax=4095&ymax=4095")
    assert dev.wait_received(4) == b"0*%1"  # a given baud is not second-guessed
    assert any("no touch query reply" in w for w in transport.warnings)
    for packet in pinch():
        dev.send(packet)
    assert [(c.id, c.type) for c in poll_until(transport, ups({0, 1}))] == PINCH


def test_elo_id_query_then_single_touch_with_a_bad_checksum_between(devices, transports):
    ident = synth.elo_ident(2, 0x80, (2, 1)) + synth.elo_ack()
    dev = devices({elo.command(b"i"): [ident]})
    transport = transports(f"serial://{dev.path}?protocol=elo&timeout=0.5")
    assert dev.wait_received(10) == bytes.fromhex("55 69 00 00 00 00 00 00 00 68")
    assert transport.description == f"Elo IntelliTouch, firmware 02.01 on {dev.path}"
    assert (transport.max_contacts, transport.surface, transport.warnings) == (1, None, [])
    bad = bytearray(synth.elo_touch(0x02, 3000, 3000))
    bad[9] ^= 0x5A
    dev.send(synth.elo_touch(0x01, 96, 4000) + b"\xff\x00" + synth.elo_touch(0x02, 2048, 2048) + bytes(bad)
             + synth.elo_touch(0x04, 0, 0), byte_delay=0.0003)
    got = poll_until(transport, ups({0}))
    assert got == [Contact(got[0].t, 0, DOWN, 0.0, 1.0),
                   Contact(got[1].t, 0, MOVE, (2048 - 96) / 3904, (2048 - 96) / 3904),
                   Contact(got[2].t, 0, UP, (2048 - 96) / 3904, (2048 - 96) / 3904)]
    assert transport.stats["bad_packets"] == 1 and transport.stats["dropped_bytes"] == 2 + 10


def test_hang_up_ends_active_contacts_then_reports_lost(devices, transports):
    dev = w8001_device(devices)
    transport = transports(f"serial://{dev.path}?protocol=w8001&timeout=0.5&reconnect=0")
    dev.wait_received(4)
    dev.send(synth.w8001_2fg(True, 100, 100, True, 200, 200))
    assert len(poll_until(transport, lambda got: len(got) == 2)) == 2
    dev.hang_up()
    got = poll_until(transport, lambda got: any(isinstance(c, DeviceStatus) for c in got))
    assert [(c.id, c.type) for c in got[:2]] == [(0, UP), (1, UP)]
    status = got[2]
    assert isinstance(status, DeviceStatus) and status.kind == LOST and status.t >= got[1].t
    assert dev.path in status.message and "\n" not in status.message
    transport.stop()
    assert transport._thread is None and transport._port is None


def test_reconnects_when_the_port_comes_back(devices, transports, tmp_path):
    """A USB adapter replugged: the same path (here a symlink) opens again and says so."""
    first = w8001_device(devices)
    link = tmp_path / "ttyWACOM"
    link.symlink_to(first.path)
    transport = transports(f"serial://{link}?protocol=w8001&timeout=0.2&reconnect=0.05")
    first.wait_received(4)
    first.hang_up()
    lost = poll_until(transport, lambda got: any(isinstance(c, DeviceStatus) for c in got))
    assert lost[-1].kind == LOST
    second = w8001_device(devices)
    (tmp_path / "next").symlink_to(second.path)
    os.replace(tmp_path / "next", link)
    back = poll_until(transport, lambda got: any(isinstance(c, DeviceStatus) for c in got), timeout=3.0)
    assert back[-1].kind == BACK and "back" in back[-1].message
    assert second.wait_received(4).endswith(b"0*%1")
    second.send(synth.w8001_2fg(True, 4095, 0))
    [c] = poll_until(transport, lambda got: len(got) == 1)
    assert (c.id, c.type, c.x, c.y) == (0, DOWN, 1.0, 0.0) and c.t > back[-1].t


def test_stop_is_prompt_and_poll_until_holds_back_later_samples(devices, transports):
    dev = w8001_device(devices)
    transport = transports(f"serial://{dev.path}?protocol=w8001&timeout=0.5")
    dev.wait_received(4)
    dev.send(synth.w8001_2fg(True, 1, 1))
    time.sleep(0.05)
    assert transport.poll(until=-1.0) == []  # arrived after t = -1: kept for later
    [c] = poll_until(transport, lambda got: len(got) == 1)
    assert c.type == DOWN
    start = time.monotonic()
    transport.stop()
    assert time.monotonic() - start < 0.5
