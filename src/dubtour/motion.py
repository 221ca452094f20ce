"""Motion of the vehicle along one segment: the only place the kinematics are integrated.

The vehicle model is x' = cos(theta), y' = sin(theta), theta' = k / r per unit arc length,
where k is the curvature sign of the segment (+1 left, 0 straight, -1 right) and r the radius.
Everything here works on arrays and broadcasts.
"""

from __future__ import annotations

import numpy as np

TWO_PI = 2.0 * np.pi


def advance(
    x: np.ndarray, y: np.ndarray, heading: np.ndarray, k: np.ndarray, s: np.ndarray, radius
) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """State after flying arc length ``s`` with curvature sign ``k`` from (x, y, heading).

    Turns and straight lines share one formula: the chord has length s * sinc(h) with
    h = |k| s / (2 r), and points along the mean heading. It is exact and stays accurate for
    arcs of any size, down to zero.

    >>> [round(float(v), 12) for v in advance(0.0, 0.0, 0.0, 1.0, np.pi / 2, 1.0)]
    [1.0, 1.0, 1.570796326795]
    """
    k = np.asarray(k, dtype=float)
    s = np.asarray(s, dtype=float)
    turn = k * s / radius
    chord = s * np.sinc(np.abs(turn) / TWO_PI)  # np.sinc(x) = sin(pi x) / (pi x)
    mid = heading + 0.5 * turn
    return x + chord * np.cos(mid), y + chord * np.sin(mid), heading + turn


def wrap_heading(theta):
    """Heading wrapped into [0, 2 pi)."""
    out = np.mod(theta, TWO_PI)
    return np.where(out >= TWO_PI, 0.0, out)
