"""Independent flight of a Dubins word for the tests: closed-form rotation about the turning
centres, written here and sharing no code with dubtour."""

from __future__ import annotations

import math

TAU = 2 * math.pi
SIGN = {"L": 1.0, "S": 0.0, "R": -1.0}


def fly(start, word: str, params, radius: float):
    """Fly ``word`` with normalised segment lengths ``params`` from ``start``."""
    x, y, h = (float(v) for v in start)
    for letter, s in zip(word, params, strict=True):
        k = SIGN[letter]
        if k == 0.0:
            x += radius * s * math.cos(h)
            y += radius * s * math.sin(h)
            continue
        # centre of the turning circle: one radius to the left (k = +1) or right (k = -1)
        cx = x - k * radius * math.sin(h)
        cy = y + k * radius * math.cos(h)
        h += k * s
        x = cx + k * radius * math.sin(h)
        y = cy - k * radius * math.cos(h)
    return (x, y, h)


def angle_gap(a: float, b: float) -> float:
    """|a - b| modulo 2 pi, in [0, pi]."""
    d = (a - b) % TAU
    return min(d, TAU - d)
