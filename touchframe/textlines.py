"""Splitting a line-based UTF-8 file so that a decoding error names its line.

Shared by the touch-log reader and the hid-recorder reader: both promise "one line saying
what and where", and decoding the whole file at once would only ever blame line 1.
"""

from __future__ import annotations

from collections.abc import Callable

TRUNCATED = "\x00"
"""Stands for a last line cut inside a character: unparsable and unterminated, so each
reader's truncated-last-line rule drops it with a warning."""


def utf8_lines(data: bytes, error: Callable[[int, str], Exception]) -> list[str]:
    """``data`` split on newlines and decoded; ``error(line, message)`` builds the exception
    raised for undecodable bytes anywhere but in an unterminated last line."""
    chunks = data.split(b"\n")
    lines: list[str] = []
    for index, chunk in enumerate(chunks):
        try:
            lines.append(chunk.decode("utf-8"))
        except UnicodeDecodeError as exc:
            if index == len(chunks) - 1 and index > 0:
                lines.append(TRUNCATED)
                break
            raise error(index + 1, f"not UTF-8 text ({exc.reason} at byte {exc.start})") from None
    return lines
