"""The Dubins interval problem: the shortest path between two points whose headings may lie
anywhere in an interval each.

The closed forms and the argument that they cover every optimum are in the compiled core
(``src/cpp/include/dubtour/interval.hpp``); this module checks and broadcasts the inputs. The
lower bounds of :mod:`dubtour.order` price their links with it.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from . import _core
from .errors import InvalidParameterError
from .validate import as_lengths, as_radius, as_states, as_workers, check_extent

__all__ = ["INTERVAL_TOL", "IntervalPaths", "interval_shortest"]

INTERVAL_TOL: float = _core.INTERVAL_TOL
"""Radians by which a candidate's heading may fall outside its interval (rounding)."""


@dataclass(frozen=True)
class IntervalPaths:
    """Shortest paths between heading intervals: each pair's length and the start and goal
    headings (in [0, 2 pi)) of a path that attains it (floats for one pair, arrays for a
    batch)."""

    length: np.ndarray | float
    start_heading: np.ndarray | float
    goal_heading: np.ndarray | float


def _half_widths(value, name: str) -> np.ndarray:
    arr = as_lengths(value, name)
    bad = (arr < 0.0) | (arr > np.pi)
    if np.any(bad):
        raise InvalidParameterError(f"{name}: a half-width must be in [0, pi], got "
                                    f"{float(arr[bad].ravel()[0])!r}")
    return arr


def interval_shortest(start, goal, radius, start_half_width=0.0, goal_half_width=0.0, *,
                      workers: int | None = None) -> IntervalPaths:
    """The shortest path from ``start`` to ``goal`` when each heading may be anywhere within
    its half-width of the heading given (the Dubins interval problem, over all six words).

    ``start`` and ``goal`` are (x, y, centre heading), (3,) or (N, 3); the half-widths (radians,
    in [0, pi]; pi: any heading) and ``radius`` broadcast against them. Half-widths of 0 give
    the Dubins shortest length.

    >>> from math import pi
    >>> p = interval_shortest([0, 0, pi / 2], [4, 0, pi / 2], 1.0, pi / 2, pi / 2)
    >>> round(p.length, 9), round(p.start_heading, 9)  # a straight line, heading 0 allowed
    (4.0, 0.0)
    >>> round(interval_shortest([0, 0, 0], [0, 2, pi], 1.0).length, 6)  # a half circle
    3.141593
    """
    q0 = as_states(start, "start")
    q1 = as_states(goal, "goal")
    r = np.asarray(as_radius(radius), dtype=float)
    w0 = _half_widths(start_half_width, "start_half_width")
    w1 = _half_widths(goal_half_width, "goal_half_width")
    try:
        shape = np.broadcast_shapes(q0.shape[:-1], q1.shape[:-1], r.shape, w0.shape, w1.shape)
    except ValueError:
        raise InvalidParameterError(
            f"start, goal, radius, start_half_width, goal_half_width: shapes {q0.shape}, "
            f"{q1.shape}, {r.shape}, {w0.shape}, {w1.shape} do not broadcast") from None
    check_extent(r[..., None], "start, goal", q0[..., :2], q1[..., :2])
    n = int(np.prod(shape, dtype=np.int64))

    def rows(a, tail):
        if a.size == int(np.prod(tail, dtype=np.int64)):
            return np.ascontiguousarray(a, dtype=float).reshape((1,) + tail)
        return np.ascontiguousarray(np.broadcast_to(a, shape + tail), dtype=float).reshape(
            (n,) + tail)

    out = [np.empty(n) for _ in range(3)]
    _core.interval_shortest(rows(q0, (3,)), rows(w0, ()), rows(q1, (3,)), rows(w1, ()),
                            rows(r, ()), *out, as_workers(workers))
    length = out[0].reshape(shape)
    h0, h1 = (np.mod(o, 2.0 * np.pi).reshape(shape) for o in out[1:])
    if length.ndim == 0:
        return IntervalPaths(float(length), float(h0), float(h1))
    return IntervalPaths(length, h0, h1)
