"""Serial touch controllers over pyserial: Wacom W8001/ISDv4 (two fingers) and Elo SmartSet (one).

SMART's own RS-232 protocol is not publicly documented, so this package serves the
documented serial touch protocols; each protocol module says where its facts come from.

* ``w8001`` / ``elo``: framer (bytes → packets, resync, partial reads, checksums),
  decoder (packets → ``Contact``), driver (open handshake + both).
* ``transport``: ``SerialTransport`` (``serial:///dev/ttyUSB0?protocol=w8001``), the
  ``devices.base.Transport`` over pyserial.
* ``encode``: what a controller would send (tests, bench).
"""

from __future__ import annotations

import time

from .elo import EloDecoder, EloFramer
from .transport import SerialConfig, SerialTransport, parse_url
from .w8001 import W8001Decoder, W8001Framer

__all__ = ["EloDecoder", "EloFramer", "SerialConfig", "SerialTransport", "W8001Decoder", "W8001Framer",
           "bench_packets", "parse_url"]

BENCH_READ_BYTES = 64
"""The bench feeds the stream in reads of this size: a busy serial line delivers small chunks."""


def bench_packets(n: int) -> float:
    """Decoded packets per second, framer + decoder, for a two-finger W8001 stream of ``n`` packets.

    One run; the stream is built before the clock starts and fed in ``BENCH_READ_BYTES``
    reads (one ``time`` per read, as the reader thread stamps them).  For scale: a 38400
    baud line carries at most 3840 bytes/s, under 300 two-finger packets per second.
    """
    from .encode import w8001_two_finger_stream

    if n < 1:
        raise ValueError(f"bench_packets needs n >= 1, got {n}")
    stream = w8001_two_finger_stream(n)
    framer, decoder = W8001Framer(), W8001Decoder(4095, 4095)
    feed, decode = framer.feed, decoder.decode
    step = BENCH_READ_BYTES
    start = time.perf_counter()
    for i in range(0, len(stream), step):
        t = i * 1e-4
        for packet in feed(stream[i:i + step]):
            decode(packet, t)
    elapsed = time.perf_counter() - start
    if framer.stats.packets != n:
        raise RuntimeError(f"bench stream framed into {framer.stats.packets} packets, not {n}")
    return n / elapsed
