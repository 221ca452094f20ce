"""The generalised Dubins interval problem between disks: the shortest path from any point of
one disk, heading in one interval, to any point of another, heading in another.

The candidate families and the argument that they hold every optimum are in the compiled core
(``src/cpp/include/dubtour/gdip.hpp``; after Váňa & Faigl, Autonomous Robots 2020); this
module checks and broadcasts the inputs. The disk lower bound of :mod:`dubtour.bound_disks`
prices its links with it.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from . import _core
from .errors import InvalidParameterError
from .interval import _half_widths
from .validate import as_lengths, as_radius, as_states, as_workers, check_extent

__all__ = ["GDIP_FAMILIES", "GdipPaths", "gdip_shortest"]

GDIP_FAMILIES = ("point", "empty", "arc_inside", "arc_crossing", "line", "arc_straight", "csc",
                 "arc_arc", "arc_arc_free", "ccc_free", "centred", "centre")
"""The names of the candidate families (``GdipPaths.family`` indexes this; -1: none)."""


@dataclass(frozen=True)
class GdipPaths:
    """Shortest paths between (disk, heading interval) pairs: each pair's length, the start and
    goal states (x, y, heading in [0, 2 pi)) of a path that attains it, and the family of its
    end point (an index into :data:`GDIP_FAMILIES`)."""

    length: np.ndarray | float
    start: np.ndarray
    goal: np.ndarray
    family: np.ndarray | int


def _radii(value, name: str) -> np.ndarray:
    arr = as_lengths(value, name)
    bad = ~np.isfinite(arr) | (arr < 0.0)
    if np.any(bad):
        raise InvalidParameterError(f"{name}: a disk radius must be finite and >= 0, got "
                                    f"{float(arr[bad].ravel()[0])!r}")
    return arr


def gdip_shortest(start, goal, radius, start_within=0.0, goal_within=0.0, start_half_width=0.0,
                  goal_half_width=0.0, *, workers: int | None = None) -> GdipPaths:
    """The shortest path from any point within ``start_within`` of ``start``'s point, heading
    within ``start_half_width`` of its heading, to any point within ``goal_within`` of
    ``goal``'s, heading within ``goal_half_width`` of its (over all six words).

    ``start`` and ``goal`` are (x, y, centre heading), (3,) or (N, 3); the disk radii, the
    half-widths (radians, in [0, pi]; pi: any heading) and ``radius`` broadcast against them.
    Disk radii of 0 give :func:`dubtour.interval.interval_shortest` exactly.

    >>> from math import pi
    >>> p = gdip_shortest([0, 0, 0], [5, 0, 0], 1.0, 0.5, 1.0)  # straight, 1.5 saved
    >>> round(p.length, 9), round(float(p.start[0]), 9), round(float(p.goal[0]), 9)
    (3.5, 0.5, 4.0)
    >>> # the goal heading fixed sideways: a point target needs a turn, the disk much less
    >>> point = gdip_shortest([0, 0, 0], [3, 0, pi / 2], 1.0).length
    >>> disk = gdip_shortest([0, 0, 0], [3, 0, pi / 2], 1.0, 0.0, 1.0).length
    >>> round(point, 4), round(disk, 4)
    (3.8578, 2.8578)
    """
    q0 = as_states(start, "start")
    q1 = as_states(goal, "goal")
    r = np.asarray(as_radius(radius), dtype=float)
    d0 = _radii(start_within, "start_within")
    d1 = _radii(goal_within, "goal_within")
    w0 = _half_widths(start_half_width, "start_half_width")
    w1 = _half_widths(goal_half_width, "goal_half_width")
    try:
        shape = np.broadcast_shapes(q0.shape[:-1], q1.shape[:-1], r.shape, d0.shape, d1.shape,
                                    w0.shape, w1.shape)
    except ValueError:
        raise InvalidParameterError(
            f"start, goal, radius, start_within, goal_within, start_half_width, "
            f"goal_half_width: shapes {q0.shape}, {q1.shape}, {r.shape}, {d0.shape}, "
            f"{d1.shape}, {w0.shape}, {w1.shape} do not broadcast") from None
    check_extent(r[..., None], "start, goal", q0[..., :2], q1[..., :2])
    n = int(np.prod(shape, dtype=np.int64))

    def ends(q, d, w):
        rows = np.empty(shape + (5,))
        rows[..., :2] = q[..., :2]
        rows[..., 2] = d
        rows[..., 3] = q[..., 2]
        rows[..., 4] = w
        return rows.reshape(n, 5)

    length, s0, s1 = np.empty(n), np.empty((n, 3)), np.empty((n, 3))
    family = np.empty(n, dtype=np.int64)
    _core.gdip_shortest(ends(q0, d0, w0), ends(q1, d1, w1),
                        np.ascontiguousarray(np.broadcast_to(r, shape), dtype=float).reshape(n),
                        length, s0, s1, family, as_workers(workers))
    s0[:, 2] %= 2.0 * np.pi
    s1[:, 2] %= 2.0 * np.pi
    if len(shape) == 0:
        return GdipPaths(float(length[0]), s0[0], s1[0], int(family[0]))
    return GdipPaths(length.reshape(shape), s0.reshape(shape + (3,)),
                     s1.reshape(shape + (3,)), family.reshape(shape))
