"""``tuio://``: real TUIO 1.1 / 2.0 bundles (python-osc) through a real UDP socket on the loopback
address, decoded into contacts; the closed defaults, the drop counters and the flood bound."""

from __future__ import annotations

import itertools
import math
import random
import socket
import threading
import time

import pytest

from devices.base import DeviceError
from devices.open import open_device
from devices.tuio import TuioTransport, parse_spec, transport
from devices.tuio.encode import (
    Flood,
    bundle,
    cur_bundle,
    loopback_socket,
    message,
    ptr_bundle,
    send_paced,
)
from touchframe.events import DOWN, MOVE, UP
from touchframe.touch_surface import Surface
from touchframe.touchlog import read_touchlog

DEADLINE_S = 3.0


@pytest.fixture
def tuio():
    """A started listener on 127.0.0.1, any free port; stopped after the test."""
    made = []

    def start(spec: str = "tuio://", **options) -> TuioTransport:
        listener = TuioTransport.from_spec(spec, **options)
        listener.start(port=0)
        made.append(listener)
        return listener

    yield start
    for listener in made:
        listener.stop()


@pytest.fixture
def sender():
    sock = loopback_socket()
    yield sock
    sock.close()


def _collect(listener, until, count=None):
    """Poll until ``until(contacts)`` holds or the deadline passes (no fixed sleeps)."""
    got, deadline = [], time.monotonic() + DEADLINE_S
    while time.monotonic() < deadline:
        got += listener.poll()
        if until(got):
            return got
        time.sleep(0.005)
    return got


def _accepted(listener, n):
    deadline = time.monotonic() + DEADLINE_S
    while time.monotonic() < deadline and listener.stats.accepted + listener.stats.dropped < n:
        time.sleep(0.005)
    return listener.stats


# ---------------------------------------------------------------------- the spec and its defaults

def test_the_default_is_the_loopback_on_tuios_port_and_only_loopback_senders():
    cfg = parse_spec("tuio://")
    assert (cfg.bind, cfg.port) == ("127.0.0.1", 3333)
    assert [str(n) for n in cfg.allow] == ["127.0.0.0/8", "::1/128"]
    assert (parse_spec("tuio://:4000").bind, parse_spec("tuio://:4000").port) == ("127.0.0.1", 4000)
    assert parse_spec("tuio://[::1]:3334").bind == "::1"


@pytest.mark.parametrize("spec", ["tuio://0.0.0.0", "tuio://0.0.0.0:3333", "tuio://192.168.1.5:3333",
                                  "tuio://[::]:3333"])
def test_a_non_loopback_bind_without_an_allow_list_is_refused(spec):
    with pytest.raises(DeviceError, match="needs --tuio-allow"):
        open_device(spec)
    assert [str(n) for n in parse_spec(spec, "10.0.0.0/24,192.168.1.20").allow] == \
        ["10.0.0.0/24", "192.168.1.20/32"]


@pytest.mark.parametrize(("spec", "allow", "why"), [
    ("tuio://localhost", None, "IP address"), ("tuio://:99999", None, "port"),
    ("tuio://:x", None, "port"), ("tuio://127.0.0.1/path", None, "tuio://"),
    ("tuio://", "10.0.0.300", "not an IP"), ("tuio://", "", "not an IP")])
def test_bad_specs_and_allow_lists_are_one_line(spec, allow, why):
    with pytest.raises(DeviceError, match=why) as err:
        open_device(spec, allow=allow)
    assert "\n" not in str(err.value)


def test_the_cli_bad_bind_is_a_usage_error_before_any_file(cli, tmp_path):
    out = tmp_path / "never.jsonl"
    result = cli("record", "--device", "tuio://0.0.0.0:3333", "--out", str(out), "--seconds", "0.1")
    assert result.returncode == 2 and not out.exists()
    assert result.stderr.strip().count("\n") == 0 and "--tuio-allow" in result.stderr
    result = cli("record", "--device", "replay:recordings/tour.jsonl", "--tuio-allow", "10.0.0.1",
                 "--out", str(out))
    assert result.returncode == 2 and "does not apply to replay" in result.stderr


# ---------------------------------------------------------------------- the profiles

def test_tuio_1_1_cursors_become_contacts_with_session_ids(tuio, sender):
    listener = tuio()
    to = listener.address
    sender.sendto(cur_bundle(1, [(7, 0.25, 0.5), (9, 0.75, 0.5)]), to)
    sender.sendto(cur_bundle(2, [(7, 0.3, 0.5)], alive=[7, 9]), to)  # 9 unchanged: no set
    sender.sendto(cur_bundle(3, [], alive=[7]), to)  # 9 lifted
    got = _collect(listener, lambda c: any(x.type == UP for x in c))
    assert [(c.id, c.type) for c in got] == [(7, DOWN), (9, DOWN), (7, MOVE), (9, UP)]
    assert got[2].x == pytest.approx(0.3, abs=1e-6) and got[3].x == pytest.approx(0.75)
    assert all(c.user is None for c in got)
    assert all(a.t <= b.t for a, b in itertools.pairwise(got))
    assert listener.stats.accepted == 3 and listener.stats.dropped == 0


def test_tuio_2_0_pointers_carry_their_user(tuio, sender):
    listener = tuio()
    to = listener.address
    sender.sendto(ptr_bundle(10, [(537, 0.163, 0.396)], user=2), to)
    sender.sendto(ptr_bundle(11, [(538, 0.5, 0.5)], user=0, alive=[537, 538]), to)
    sender.sendto(ptr_bundle(12, [], alive=[538]), to)
    got = _collect(listener, lambda c: any(x.type == UP for x in c))
    assert [(c.id, c.type, c.user) for c in got] == [(537, DOWN, 2), (538, DOWN, None), (537, UP, 2)]
    assert (got[0].x, got[0].y) == pytest.approx((0.163, 0.396), abs=1e-6)


def test_other_tuio_profiles_are_ignored_not_fingers(tuio, sender):
    listener = tuio()
    objects = bundle([message("/tuio/2Dobj", "alive", 3), message("/tuio/2Dobj", "set", 3, 1, 0.5, 0.5,
                                                                  0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0),
                      message("/tuio/2Dobj", "fseq", 4)])
    sender.sendto(objects, listener.address)
    assert _accepted(listener, 1).accepted == 1 and listener.poll() == []


def test_late_bundles_are_dropped_and_fseq_minus_one_is_not_late(tuio, sender):
    listener = tuio()
    to = listener.address
    sender.sendto(cur_bundle(50, [(1, 0.1, 0.1)]), to)
    sender.sendto(cur_bundle(49, [(1, 0.9, 0.9)]), to)  # reordered by the network: late
    sender.sendto(cur_bundle(-1, [(1, 0.2, 0.2)]), to)
    got = _collect(listener, lambda c: len(c) >= 2)
    assert [(c.type, round(c.x, 3)) for c in got] == [(DOWN, 0.1), (MOVE, 0.2)]
    assert listener.stats.late == 1


# ---------------------------------------------------------------------- the filters

def test_senders_outside_the_allow_list_are_dropped(tuio):
    listener = tuio("tuio://", allow="127.0.0.2")
    outsider, insider = loopback_socket("127.0.0.1"), loopback_socket("127.0.0.2")
    try:
        for _ in range(5):
            outsider.sendto(cur_bundle(1, [(1, 0.5, 0.5)]), listener.address)
        insider.sendto(cur_bundle(1, [(2, 0.5, 0.5)]), listener.address)
        got = _collect(listener, lambda c: bool(c))
    finally:
        outsider.close()
        insider.close()
    assert [(c.id, c.type) for c in got] == [(2, DOWN)]
    assert listener.stats.foreign == 5 and listener.stats.accepted == 1


BAD = {
    "malformed": [b"garbage", b"#bundle\x00\x00\x00", message("/tuio/2Dcur", "alive", 1).dgram,
                  cur_bundle(1, [(1, 0.5, 0.5)])[:-3],
                  bundle([message("/tuio/2Dcur", "alive", 1), message("/tuio/2Dcur", "set", 1, "x", "y"),
                          message("/tuio/2Dcur", "fseq", 1)]),
                  bundle([message("/tuio/2Dcur", "alive", 1), message("/tuio/2Dcur", "set", 1, 0.5, 0.5)]),
                  bundle([message("/tuio/2Dcur", "alive", "one"), message("/tuio/2Dcur", "fseq", 1)]),
                  bundle([message("/tuio2/frm", 1, 0, "s"), message("/tuio2/ptr", 1, 0)])],
    "unknown": [bundle([message("/evil/reboot", 1)]),
                bundle([*(message("/tuio/2Dcur", "fseq", 1),), message("/osc/other", 1.0)])],
    "out_of_range": [cur_bundle(1, [(1, math.nan, 0.5)]), cur_bundle(1, [(1, 0.5, math.inf)]),
                     cur_bundle(1, [(1, 1.5, 0.5)]), cur_bundle(1, [(1, -0.01, 0.5)]),
                     cur_bundle(1, [(-4, 0.5, 0.5)]), cur_bundle(1, [], alive=range(65)),
                     ptr_bundle(1, [(1, math.nan, 0.2)], user=3)],
    "oversized": [cur_bundle(1, [(1, 0.5, 0.5)], source="x" * 9000)],
}


@pytest.mark.parametrize("reason", sorted(BAD))
def test_bad_packets_are_dropped_whole_counted_and_harmless(tuio, sender, reason):
    listener = tuio()
    packets = BAD[reason]
    for packet in packets:
        sender.sendto(packet, listener.address)
    stats = _accepted(listener, len(packets))
    assert getattr(stats, reason) == len(packets), stats.as_dict()
    assert stats.accepted == 0 and listener.poll() == []
    sender.sendto(cur_bundle(1, [(3, 0.5, 0.5)]), listener.address)  # still listening
    assert [(c.id, c.type) for c in _collect(listener, bool)] == [(3, DOWN)]


def test_fuzzed_packets_never_crash_and_every_one_is_counted(tuio, sender):
    listener = tuio(rate=1e6)
    rng = random.Random(22)
    seeds = [cur_bundle(5, [(1, 0.5, 0.5), (2, 0.1, 0.9)]), ptr_bundle(5, [(1, 0.5, 0.5)], user=1)]
    n, packets = 400, []
    for i in range(n):
        data = bytearray(seeds[i % 2])
        for _ in range(rng.randint(1, 8)):
            data[rng.randrange(len(data))] = rng.randrange(256)
        packets.append(bytes(data[:rng.randint(1, len(data))] if i % 5 == 0 else data))
    # paced: 400 datagrams back to back overflow the kernel's receive buffer before the reader runs
    assert send_paced(sender, listener.address, packets, rate=4000, seconds=n / 4000) == n
    stats = _accepted(listener, n)
    assert stats.accepted + stats.dropped == n, stats.as_dict()
    listener.poll()
    assert listener._thread is not None and listener._thread.is_alive()
    assert all(0 <= c.x <= 1 and 0 <= c.y <= 1 for c in listener.poll())


# ---------------------------------------------------------------------- ends and floods

def test_stop_and_a_silent_tracker_end_the_touches(tuio, sender, monkeypatch):
    monkeypatch.setattr(transport, "SILENT_S", 0.2)
    listener = tuio()
    sender.sendto(cur_bundle(1, [(4, 0.5, 0.5)]), listener.address)
    got = _collect(listener, lambda c: any(x.type == UP for x in c))  # nothing more is sent
    assert [(c.id, c.type) for c in got] == [(4, DOWN), (4, UP)] and got[1].t - got[0].t >= 0.2

    other = tuio()
    sender.sendto(ptr_bundle(1, [(8, 0.5, 0.5)], user=5), other.address)
    assert _collect(other, bool)
    other.stop()
    assert [(c.id, c.type, c.user) for c in other.poll()] == [(8, UP, 5)]


def test_moves_between_two_polls_coalesce_into_the_newest(tuio, sender):
    listener = tuio(rate=1e6)
    for i in range(60):
        sender.sendto(cur_bundle(i + 1, [(1, 0.01 * i, 0.5), (2, 0.5, 0.01 * i)]), listener.address)
    _accepted(listener, 60)
    got = listener.poll()
    assert [(c.id, c.type) for c in got] == [(1, DOWN), (2, DOWN), (1, MOVE), (2, MOVE)]
    assert got[2].x == pytest.approx(0.59, abs=1e-6) and got[3].y == pytest.approx(0.59, abs=1e-6)


def test_a_short_flood_is_parsed_at_most_at_rate_and_the_rest_counted(tuio):
    rate = 500
    listener = tuio(rate=rate)
    t0 = time.monotonic()
    flood = Flood(listener.address, rate=10_000, seconds=0.4, cursors=1).start()
    sent = flood.join()
    stats = _accepted(listener, sent)
    elapsed = time.monotonic() - t0
    assert sent == 4000
    assert stats.accepted + stats.late <= rate * elapsed + rate / 10 + 1  # the bucket: rate/s + burst
    assert stats.flood > sent / 2  # not read: dropped by the kernel, counted (SO_RXQ_OVFL)
    assert stats.accepted + stats.dropped <= sent, stats.as_dict()  # the rest: still in the buffer
    # one contact: a down, its newest move, and the up of a tracker silent for SILENT_S
    assert [c.type for c in listener.poll()] in ([DOWN, MOVE], [DOWN, MOVE, UP])


def test_the_paced_sender_only_talks_to_the_loopback():
    sock = loopback_socket()
    try:
        with pytest.raises(ValueError, match="loopback"):
            send_paced(sock, ("192.0.2.1", 3333), [b"x"], 10, 0.1)
        with pytest.raises(ValueError, match="rate"):
            send_paced(sock, ("127.0.0.1", 9), [b"x"], 10, 3600)
    finally:
        sock.close()
    with pytest.raises(ValueError, match="loopback"):
        loopback_socket("192.0.2.1")


# ---------------------------------------------------------------------- record

def _free_port() -> int:
    with socket.socket(socket.AF_INET, socket.SOCK_DGRAM) as probe:
        probe.bind(("127.0.0.1", 0))
        return probe.getsockname()[1]


def test_record_writes_tuio_touches_and_the_surface_in_mm(tmp_path):
    """``record --device tuio://127.0.0.1:PORT --surface 1650x930`` in this process, fed by a
    tracker thread that sends a short drag and a lift (bounded, loopback)."""
    from touchframe.commands.record import record_log
    from touchframe.commands.sizes import parse_surface

    port, out, stop = _free_port(), tmp_path / "tuio.jsonl", threading.Event()

    def tracker():
        with loopback_socket() as sock:
            for i in range(40):
                if stop.wait(0.02):
                    return
                points = [(11, 0.2 + 0.01 * i, 0.5)] if i < 30 else []
                sock.sendto(cur_bundle(i + 1, points, alive=[p[0] for p in points]), ("127.0.0.1", port))

    thread = threading.Thread(target=tracker, daemon=True)
    thread.start()
    try:
        recorder, ended = record_log(f"tuio://127.0.0.1:{port}", out, 1.2,
                                     device={"allow": None, "surface": parse_surface("1650x930")})
    finally:
        stop.set()
        thread.join()
    log = read_touchlog(out)
    assert ended == "done" and recorder.samples == len(log.contacts)
    assert log.surface == Surface(1920, 1080, 1650.0, 930.0)
    assert log.header["device"]["kind"] == "tuio" and log.header["device"]["spec"] == f"tuio://127.0.0.1:{port}"
    kinds = [(c.id, c.type) for c in log.contacts]
    assert kinds[0] == (11, DOWN) and kinds[-1] == (11, UP) and (11, MOVE) in kinds


def test_one_surface_flag_opens_a_tuio_listener_and_sizes_any_other_device_after_it_opens():
    """``--surface`` is one flag for both uses: a ``tuio://`` listener is opened with it (its
    positions are normalized); any other device gets the millimetres after it opens, where it
    declares none, so ``hid:`` with ``--surface`` is no error."""
    import argparse

    from touchframe.commands.device_args import device_options
    from touchframe.commands.people_args import parse_surface_mm, surface_of
    from touchframe.console import UserError

    def args(device):
        return argparse.Namespace(device=device, tuio_allow=None, surface="1650x930")

    assert device_options(args("tuio://127.0.0.1:3333"))["surface"] == Surface(1920, 1080, 1650.0, 930.0)
    assert device_options(args("hid:0b8c:0092"))["surface"] is None
    sized = surface_of(Surface(1920, 1080), parse_surface_mm("1650x930"), Surface(880, 720))
    assert (sized.width_mm, sized.height_mm) == (1650.0, 930.0)
    with pytest.raises(UserError, match="--surface"):
        device_options(argparse.Namespace(device="hid:1:2", tuio_allow=None, surface="big"))


def test_users_auto_shares_a_tuio_wall():
    """A TUIO tracker reports every finger (up to its 64 alive), so ``--users auto`` turns
    collaboration on for it, and its 2.0 user ids can say who touched."""
    from touchframe.commands.people_args import transport_collaborates

    transport = TuioTransport.from_spec("tuio://127.0.0.1:0")
    assert transport.max_contacts == 64
    assert transport_collaborates("auto", transport) and not transport_collaborates("1", transport)
