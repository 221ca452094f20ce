"""Motion of the vehicle along one segment: the only place the kinematics are integrated.

The vehicle model is x' = cos(theta), y' = sin(theta), theta' = k / r per unit arc length,
where k is the curvature sign of the segment (+1 left, 0 straight, -1 right) and r the radius.
Everything here works on arrays and broadcasts; the formula itself is compiled, in
the compiled core (``kernel.hpp``).
"""

from __future__ import annotations

import numpy as np

from . import _core as kernel
from ._core import TWO_PI  # noqa: F401 (re-exported)


def advance(
    x: np.ndarray, y: np.ndarray, heading: np.ndarray, k: np.ndarray, s: np.ndarray, radius
) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """State after flying arc length ``s`` with curvature sign ``k`` from (x, y, heading).

    Turns and straight lines share one formula (the kernel's ``advance``): the chord has
    length s * sinc(h) with h = |k| s / (2 r), and points along the mean heading. It is exact
    and stays accurate for arcs of any size, down to zero. The arguments broadcast against
    each other, and so do the three results.

    >>> [round(float(v), 12) for v in advance(0.0, 0.0, 0.0, 1.0, np.pi / 2, 1.0)]
    [1.0, 1.0, 1.570796326795]
    """
    args = np.broadcast_arrays(*(np.asarray(v, dtype=float)
                                 for v in (x, y, heading, k, s, radius)))
    shape = args[0].shape
    flat = [np.ascontiguousarray(v).reshape(-1) for v in args]
    out = [np.empty(flat[0].shape) for _ in range(3)]
    kernel.advance_many(*flat, *out)
    if not shape:
        return out[0][0], out[1][0], out[2][0]  # NumPy scalars, as NumPy arithmetic gives
    return tuple(o.reshape(shape) for o in out)


def wrap_heading(theta):
    """Heading wrapped into [0, 2 pi)."""
    out = np.mod(theta, TWO_PI)
    return np.where(out >= TWO_PI, 0.0, out)
