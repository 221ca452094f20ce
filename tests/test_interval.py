"""The Dubins interval problem against dense sampling of the headings by the kernel.

The DIP value must be at most the kernel's shortest length at every pair of headings in the
intervals (so a bound built on it is certified), and it must be attained: the kernel's length
at the headings it returns (inside the intervals) is the value (so it is tight).
"""

from __future__ import annotations

import numpy as np
import pytest

from dubtour import InvalidParameterError, shortest_length
from dubtour.interval import INTERVAL_TOL, interval_shortest

TWO_PI = 2.0 * np.pi


def random_pairs(rng, n):
    """Pairs at distances 0 to 10 r (some tiny, some zero), half-widths 0 to pi (some 0,
    some full circles)."""
    scale = rng.choice([0.0, 1e-7, 1e-3, 0.3, 1.0, 2.0, 4.0, 10.0], n)
    d = scale * rng.random(n)
    ang = rng.uniform(0, TWO_PI, n)
    p0 = rng.uniform(-3, 3, (n, 2))
    q0 = np.column_stack([p0, rng.uniform(0, TWO_PI, n)])
    q1 = np.column_stack([p0 + d[:, None] * np.column_stack([np.cos(ang), np.sin(ang)]),
                          rng.uniform(0, TWO_PI, n)])
    w0, w1 = (rng.uniform(0, np.pi, n) * (rng.random(n) < 0.85) for _ in range(2))
    w0[rng.random(n) < 0.08] = np.pi
    w1[rng.random(n) < 0.08] = np.pi
    return q0, w0, q1, w1, d


def grid_min(q0, w0, q1, w1, m, radius=1.0):
    """Least kernel length over an m x m grid of heading pairs (ends of the intervals
    included), with the argmin's headings."""
    s = np.linspace(-1.0, 1.0, m)
    a = q0[2] + s * w0
    b = q1[2] + s * w1
    A, B = (g.ravel() for g in np.meshgrid(a, b, indexing="ij"))
    lengths = shortest_length(np.column_stack([np.broadcast_to(q0[:2], (m * m, 2)), A]),
                              np.column_stack([np.broadcast_to(q1[:2], (m * m, 2)), B]), radius)
    k = int(np.argmin(lengths))
    return float(lengths[k]), A[k], B[k]


def inside(h, c, w):
    return np.abs((h - c + np.pi) % TWO_PI - np.pi) <= w + 2 * INTERVAL_TOL


def test_below_every_sampled_pair_and_attained():
    rng = np.random.default_rng(12)
    n = 10_000
    q0, w0, q1, w1, d = random_pairs(rng, n)
    dip = interval_shortest(q0, q1, 1.0, w0, w1)
    # attained: the returned headings are in the intervals and the kernel flies that length
    assert np.all(inside(dip.start_heading, q0[:, 2], w0))
    assert np.all(inside(dip.goal_heading, q1[:, 2], w1))
    flown = shortest_length(np.column_stack([q0[:, :2], dip.start_heading]),
                            np.column_stack([q1[:, :2], dip.goal_heading]), 1.0)
    apart = d > 1e-3  # nearer, the Dubins length jumps with the heading's last bit
    assert np.all(flown[apart] <= dip.length[apart] + 1e-9)
    assert np.all(np.abs(flown[apart] - dip.length[apart]) <= 1e-9)
    # below every pair of a 40 x 40 grid, and of a fine grid around the grid's best pair
    for i in range(n):
        best, a, b = grid_min(q0[i], w0[i], q1[i], w1[i], 40)
        assert dip.length[i] <= best + 1e-9, i
        step0, step1 = w0[i] / 19.5, w1[i] / 19.5
        fine, _, _ = grid_min(np.array([*q0[i, :2], a]), step0, np.array([*q1[i, :2], b]),
                              step1, 15)
        # the fine grid may step outside the interval by at most one coarse step at its ends
        if abs((a - q0[i, 2] + np.pi) % TWO_PI - np.pi) + step0 <= w0[i] and \
                abs((b - q1[i, 2] + np.pi) % TWO_PI - np.pi) + step1 <= w1[i]:
            assert dip.length[i] <= fine + 1e-9, i


def test_dense_grid_on_some_pairs():
    # a 200 x 200 grid: the value is below it and within the grid's resolution of its least
    rng = np.random.default_rng(3)
    q0, w0, q1, w1, d = random_pairs(rng, 150)
    dip = interval_shortest(q0, q1, 1.0, w0, w1)
    for i in range(len(d)):
        best, _, _ = grid_min(q0[i], w0[i], q1[i], w1[i], 200)
        assert dip.length[i] <= best + 1e-9
        if d[i] > 1e-3:
            # a heading step h moves a leg's length by at most h (|lever| + 2 r) near its
            # optimum's word, far less in practice; the realised path proves the rest
            assert best - dip.length[i] <= (w0[i] + w1[i]) / 199 * (d[i] + 2.0) + 1e-9


def test_batch_corners_match_the_scalar_reference():
    # the array driver prices the corners by the batch kernel; interval.hpp's own function by
    # the scalar one: the same value
    from dubtour import _core

    rng = np.random.default_rng(21)
    q0, w0, q1, w1, _ = random_pairs(rng, 5000)
    out = [[np.empty(len(w0)) for _ in range(3)] for _ in range(2)]
    for o, scalar in zip(out, (False, True), strict=True):
        _core.interval_shortest(q0, w0, q1, w1, np.ones(1), *o, 1, scalar)
    assert np.all(np.abs(out[0][0] - out[1][0]) <= 1e-9)


def test_zero_widths_are_the_dubins_length():
    rng = np.random.default_rng(5)
    q0, _, q1, _, _ = random_pairs(rng, 20_000)
    dip = interval_shortest(q0, q1, 1.0)
    assert np.all(np.abs(dip.length - shortest_length(q0, q1, 1.0)) <= 1e-9)


def test_one_end_free():
    # one width 0: the value is the least over the other end's headings (fine 1-d sampling)
    rng = np.random.default_rng(8)
    q0, w0, q1, _, _ = random_pairs(rng, 3000)
    dip = interval_shortest(q0, q1, 1.0, w0, 0.0)
    s = np.linspace(-1, 1, 2001)
    for i in range(len(w0)):
        lengths = shortest_length(
            np.column_stack([np.broadcast_to(q0[i, :2], (len(s), 2)), q0[i, 2] + s * w0[i]]),
            q1[i], 1.0)
        assert dip.length[i] <= np.min(lengths) + 1e-9


def test_known_values():
    # a straight line allowed by both intervals: the distance
    p = interval_shortest([0, 0, 0.3], [5, 0, -0.2], 1.0, 0.3, 0.2)
    assert p.length == pytest.approx(5.0) and p.start_heading == pytest.approx(0.0)
    # same point, overlapping intervals: the empty path
    assert interval_shortest([1, 1, 0], [1, 1, 0.5], 1.0, 0.3, 0.3).length == 0.0
    # two points 2 r apart, both headings free: half a circle is not needed, the chord is
    assert interval_shortest([0, 0, 0], [2, 0, 0], 1.0, np.pi, np.pi).length == pytest.approx(2)
    # headings forced across the chord (start up, end down, within 0.1 each): longer than the
    # chord, no longer than the half circle the exact headings give
    p = interval_shortest([0, 0, np.pi / 2], [2, 0, -np.pi / 2], 1.0, 0.1, 0.1)
    assert 2.0 < p.length < np.pi
    # radius scales lengths
    a = interval_shortest([0, 0, 1], [3, 1, 2], 1.0, 0.4, 0.7).length
    b = interval_shortest([0, 0, 1], [6, 2, 2], 2.0, 0.4, 0.7).length
    assert b == pytest.approx(2 * a)


def test_bad_input():
    with pytest.raises(InvalidParameterError, match="start_half_width"):
        interval_shortest([0, 0, 0], [1, 0, 0], 1.0, -0.1)
    with pytest.raises(InvalidParameterError, match="goal_half_width"):
        interval_shortest([0, 0, 0], [1, 0, 0], 1.0, 0.0, 4.0)
    with pytest.raises(InvalidParameterError, match="do not broadcast"):
        interval_shortest(np.zeros((3, 3)), np.zeros((2, 3)), 1.0)
