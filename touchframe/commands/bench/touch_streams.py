"""Synthetic, deterministic touch streams for benchmarks (seeded; same bytes every run).

The long log cycles through the gestures a wall session is made of, at 200 Hz, with both
fingers down most of the time (the costly case): an edge translate, a plane drag (edge +
inside), a two-finger RST and a trackball drag, each with a little sensor noise.
"""

from __future__ import annotations

import math
import random

from touchframe.events import DOWN, MOVE, UP, Contact

RATE_HZ = 200.0


def _stroke(t: float, ident: int, path, n: int, rng: random.Random, noise: float,
            out: list[Contact]) -> float:
    """Append a down, n-1 moves and an up along ``path(s)`` for s in [0, 1]."""
    dt = 1.0 / RATE_HZ
    for k in range(n):
        x, y = path(k / (n - 1))
        x = min(max(x + rng.gauss(0.0, noise), 0.0), 1.0)
        y = min(max(y + rng.gauss(0.0, noise), 0.0), 1.0)
        kind = DOWN if k == 0 else UP if k == n - 1 else MOVE
        out.append(Contact(t + k * dt, ident, kind, x, y))
    return t + n * dt


def _two_strokes(t: float, path_a, path_b, n: int, rng: random.Random, noise: float,
                 out: list[Contact]) -> float:
    """Two fingers down together, interleaved samples (as a two-touch board reports)."""
    dt = 1.0 / RATE_HZ
    for k in range(n):
        for ident, path in ((1, path_a), (2, path_b)):
            x, y = path(k / (n - 1))
            x = min(max(x + rng.gauss(0.0, noise), 0.0), 1.0)
            y = min(max(y + rng.gauss(0.0, noise), 0.0), 1.0)
            kind = DOWN if k == 0 else UP if k == n - 1 else MOVE
            out.append(Contact(t + k * dt + (ident - 1) * 1e-4, ident, kind, x, y))
    return t + n * dt


def long_session(events: int, seed: int = 1) -> list[Contact]:
    """At least ``events`` samples, truncated to exactly that many at a gesture boundary
    is not needed: the tail is cut and the pipeline copes with open touches."""
    rng = random.Random(seed)
    out: list[Contact] = []
    t = 0.0
    noise = 0.0004  # ~0.3-0.5 mm on a 1150 x 650 mm board
    while len(out) < events:
        n = 200
        t = _stroke(t, 1, lambda s: (0.5 + 0.1 * s, 0.01 + 0.4 * s), n, rng, noise, out) + 0.3
        t = _two_strokes(t, lambda s: (0.01, 0.5),
                         lambda s: (0.4 + 0.3 * s, 0.5 - 0.05 * s), n, rng, noise, out) + 0.3
        t = _two_strokes(t, lambda s: (0.4 - 0.1 * s, 0.4 + 0.05 * math.sin(3 * s)),
                         lambda s: (0.6 + 0.1 * s, 0.6 - 0.1 * s), n, rng, noise, out) + 0.3
        t = _stroke(t, 1, lambda s: (0.3 + 0.4 * s, 0.5 + 0.2 * math.sin(4 * s)), n, rng,
                    noise, out) + 0.3
    return out[:events]


def labelled_lifts(count: int, seed: int = 2) -> tuple[list[Contact], list[tuple[float, str]]]:
    """Drags with labelled glitches, for the retain-touch trade.

    Each episode is a 1 s drag, broken once by an *accidental lift* whose gap follows a
    log-normal distribution (median 40 ms, 95 % below ~110 ms: the short losses of contact
    of a finger dragged across a wall), then a *real release*, followed after 0.15-1.0 s
    by a new touch within 20 mm (a user starting the next gesture near the same spot).
    Labels: (raw lift time, "accidental" | "release").
    """
    rng = random.Random(seed)
    out: list[Contact] = []
    labels: list[tuple[float, str]] = []
    dt = 1.0 / RATE_HZ
    t = 0.0
    for _ in range(count):
        x, y = 0.3 + 0.4 * rng.random(), 0.3 + 0.4 * rng.random()
        gap = min(max(math.exp(rng.gauss(math.log(0.040), 0.6)), 0.005), 0.3)
        n = int(1.0 * RATE_HZ)
        lift_at = n // 2
        ident = 1
        k = 0
        out.append(Contact(t, ident, DOWN, x, y))
        while k < n:
            k += 1
            t += dt
            x += 0.0015
            if k == lift_at:
                out.append(Contact(t, ident, UP, x, y))
                labels.append((t, "accidental"))
                t += gap
                ident = 2
                out.append(Contact(t, ident, DOWN, x, y))
            else:
                out.append(Contact(t, ident, MOVE, x, y))
        t += dt
        out.append(Contact(t, ident, UP, x, y))
        labels.append((t, "release"))
        t += 0.15 + 0.85 * rng.random()
        x2, y2 = x + 0.01 * rng.random(), y + 0.01 * rng.random()
        out.append(Contact(t, 1, DOWN, x2, y2))
        t += 0.3
        out.append(Contact(t, 1, UP, x2, y2))
        t += 0.5
    return out, labels


def five_people(events: int, seed: int = 3) -> list[Contact]:
    """Five people side by side at a 4 x 1.5 m ten-point wall, two fingers each, at 200 Hz:
    one turns the brain with two fingers (RST, the camera), the others drag planes with an
    edge finger and one inside (some refused: one plane, two asking), over and over."""
    rng = random.Random(seed)
    out: list[Contact] = []
    dt = 1.0 / RATE_HZ
    noise = 0.0002
    t = 0.0
    while len(out) < events:
        n = 200
        for k in range(n):
            s = k / (n - 1)
            kind = DOWN if k == 0 else UP if k == n - 1 else MOVE
            for person in range(5):
                x0 = 0.1 + 0.2 * person
                if person == 0:
                    points = ((x0 - 0.03 + 0.02 * s, 0.5 - 0.1 * s), (x0 + 0.03 + 0.02 * s, 0.5 + 0.1 * s))
                else:
                    points = ((x0, 0.985),
                              (x0 + 0.04 + 0.05 * s * (person % 2), 0.6 - 0.2 * s * (person // 3)))
                for finger, (x, y) in enumerate(points):
                    x = min(max(x + rng.gauss(0.0, noise), 0.0), 1.0)
                    y = min(max(y + rng.gauss(0.0, noise), 0.0), 1.0)
                    out.append(Contact(t + k * dt + (2 * person + finger) * 1e-5, 2 * person + finger + 1,
                                       kind, x, y))
        t += n * dt + 0.4
    return out[:events]
