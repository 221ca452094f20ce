"""A pinned reference table, built from first principles rather than from dubtour's output.

Each row below gives a word, its three segment parameters (turn angles t, q in radians and the
middle p: a straight length / r for CSC, a turn angle in (pi, 2 pi) for CCC), a radius and a start
state. The goal is constructed here by flying those segments with a tiny closed-form integrator
(rotation about the turning centre; it shares no code with dubtour.motion). The kernel must then
recover the same (t, p, q) for that word: this catches any slip in a word's formula (a wrong sign,
atan2 argument order, acos versus 2 pi - acos in the CCC middle arc, ...).

A second table pins cases computed by hand, with their expected values written as exact
expressions.
"""

from __future__ import annotations

import math

import numpy as np
import pytest
from oracle import angle_gap, fly

import dubtour
from dubtour import WORDS

PI = math.pi
TAU = 2 * math.pi
# word, t, p, q, radius, start (x, y, heading)
TABLE = [
    ("LSL", 0.5, 2.0, 1.2, 1.0, (0.0, 0.0, 0.0)),
    ("LSL", 3.0, 0.25, 4.5, 0.3, (1.5, -2.0, 2.0)),
    ("LSL", 1.75, 7.0, 0.4, 250.0, (-300.0, 120.0, -1.0)),
    ("LSL", 5.9, 1.1, 2.2, 2.5, (4.0, 4.0, 3.0)),
    ("LSL", 0.05, 12.0, 6.1, 1.0, (0.0, 0.0, -2.5)),
    ("RSR", 0.5, 2.0, 1.2, 1.0, (0.0, 0.0, 0.0)),
    ("RSR", 2.4, 0.8, 5.5, 0.3, (-1.0, 0.5, 1.0)),
    ("RSR", 4.1, 3.3, 0.9, 250.0, (500.0, -250.0, 0.3)),
    ("RSR", 1.0, 0.02, 3.9, 2.5, (2.0, 7.0, -3.0)),
    ("RSR", 6.2, 5.0, 0.07, 1.0, (0.0, 0.0, 1.5)),
    ("LSR", 0.5, 2.0, 1.2, 1.0, (0.0, 0.0, 0.0)),
    ("LSR", 2.8, 0.6, 4.3, 0.3, (0.7, 0.2, -0.4)),
    ("LSR", 5.0, 9.0, 0.3, 250.0, (-1000.0, 0.0, 2.2)),
    ("LSR", 1.3, 0.05, 5.8, 2.5, (3.0, -3.0, 0.9)),
    ("LSR", 3.6, 2.5, 2.6, 1.0, (0.0, 0.0, -1.9)),
    ("RSL", 0.5, 2.0, 1.2, 1.0, (0.0, 0.0, 0.0)),
    ("RSL", 3.3, 1.7, 0.2, 0.3, (-0.3, -0.9, 2.9)),
    ("RSL", 0.9, 15.0, 4.4, 250.0, (0.0, 800.0, -0.7)),
    ("RSL", 5.6, 0.3, 3.1, 2.5, (6.0, 1.0, 0.0)),
    ("RSL", 2.0, 4.0, 6.0, 1.0, (0.0, 0.0, 4.0)),
    ("RLR", 0.5, 4.0, 1.2, 1.0, (0.0, 0.0, 0.0)),
    ("RLR", 2.2, 3.5, 0.3, 0.3, (1.0, 1.0, 1.0)),
    ("RLR", 4.0, 5.5, 2.5, 250.0, (-50.0, 20.0, -2.0)),
    ("RLR", 0.1, 6.0, 5.0, 2.5, (3.0, 0.0, 2.5)),
    ("RLR", 5.8, 3.9, 0.15, 1.0, (0.0, -4.0, -0.2)),
    ("LRL", 0.5, 4.0, 1.2, 1.0, (0.0, 0.0, 0.0)),
    ("LRL", 1.9, 3.6, 3.2, 0.3, (-2.0, 0.4, 0.6)),
    ("LRL", 3.7, 5.2, 0.6, 250.0, (100.0, 100.0, 3.1)),
    ("LRL", 0.2, 4.6, 6.0, 2.5, (0.0, 0.0, -3.1)),
    ("LRL", 6.1, 5.9, 1.4, 1.0, (9.0, -9.0, 1.2)),
]


def test_table_is_well_formed():
    assert {row[0] for row in TABLE} == set(WORDS)
    for word, t, p, q, r, _start in TABLE:
        assert 0 < t < TAU and 0 < q < TAU and r > 0
        if word[1] == "S":
            assert p > 0
        else:
            assert PI < p < TAU  # the kernel returns the middle arc longer than pi


@pytest.mark.parametrize(("word", "t", "p", "q", "radius", "start"), TABLE)
def test_kernel_recovers_the_segments_of_a_constructed_goal(word, t, p, q, radius, start):
    goal = fly(start, word, (t, p, q), radius)
    row = dubtour.segment_table(start, goal, radius)[WORDS.index(word)]
    assert not np.isnan(row).any(), f"{word} should exist for {start} -> {goal}"
    got_t, got_p, got_q = (float(v) for v in row)
    assert angle_gap(got_t, t) <= 1e-8, (got_t, t)
    assert angle_gap(got_q, q) <= 1e-8, (got_q, q)
    if word[1] == "S":
        assert got_p == pytest.approx(p, rel=1e-8, abs=1e-8)
    else:
        assert angle_gap(got_p, p) <= 1e-8, (got_p, p)
    # the same word alone, through the length API
    length = dubtour.shortest_length(start, goal, radius, word)
    assert length == pytest.approx(radius * (t + p + q), rel=1e-8)
    # the shortest path over all words can only be shorter
    assert dubtour.shortest_length(start, goal, radius) <= length * (1 + 1e-12)


def test_kernel_recovers_the_table_as_one_batch():
    """The whole table at once (per-row radii): the batch path gives the same answers."""
    starts = np.array([row[5] for row in TABLE])
    radii = np.array([row[4] for row in TABLE])
    goals = np.array([fly(s, w, (t, p, q), r) for w, t, p, q, r, s in TABLE])
    table = dubtour.segment_table(starts, goals, radii)
    assert table.shape == (len(TABLE), 6, 3)
    for n, (word, t, p, q, _r, _s) in enumerate(TABLE):
        got = table[n, WORDS.index(word)]
        assert angle_gap(got[0], t) <= 1e-8 and angle_gap(got[2], q) <= 1e-8
        assert angle_gap(got[1], p) <= 1e-8 if word[1] != "S" else abs(got[1] - p) <= 1e-8


# Cases with a straight segment of exactly zero: the kernel's p comes from sqrt(p^2), so rounding
# of ~1e-16 in p^2 moves p (and t, q with it) by ~1e-8; the problem itself is well conditioned in
# the length, which is what is pinned here (with the closure of the returned segments).
TANGENT = [
    ("LSR", 1.25, 0.0, 2.0, 1.0, (0.0, 0.0, 0.0)),
    ("RSL", 2.5, 0.0, 0.75, 2.0, (1.0, -1.0, 0.5)),
    ("LSR", 4.0, 0.0, 3.5, 0.3, (0.0, 2.0, -1.0)),
]


@pytest.mark.parametrize(("word", "t", "p", "q", "radius", "start"), TANGENT)
def test_mixed_words_with_an_empty_straight(word, t, p, q, radius, start):
    goal = fly(start, word, (t, p, q), radius)
    row = dubtour.segment_table(start, goal, radius)[WORDS.index(word)]
    assert not np.isnan(row).any()
    assert row.sum() == pytest.approx(t + p + q, rel=1e-9)
    assert angle_gap(row[0], t) <= 1e-6 and angle_gap(row[2], q) <= 1e-6 and row[1] <= 1e-6
    end = fly(start, word, row, radius)
    assert math.dist(end[:2], goal[:2]) <= 1e-9 * (1 + radius * (t + q))
    assert angle_gap(end[2], goal[2]) <= 1e-9


# Hand-computed cases: start, goal, radius, expected shortest word(s), expected length.
HAND = [
    # straight ahead: any straight-line pair is LSL / RSR with empty arcs
    ((0.0, 0.0, 0.0), (4.0, 0.0, 0.0), 1.0, {"LSL", "RSR"}, 4.0),
    ((1.0, 2.0, PI / 2), (1.0, 9.5, PI / 2), 3.0, {"LSL", "RSR"}, 7.5),
    # turning back on the spot: R by pi/3, L by 5 pi/3, R by pi/3 (or its mirror LRL)
    ((0.0, 0.0, 0.0), (0.0, 0.0, PI), 1.0, {"RLR", "LRL"}, 7 * PI / 3),
    ((5.0, 5.0, PI / 2), (5.0, 5.0, -PI / 2), 2.0, {"RLR", "LRL"}, 2 * 7 * PI / 3),
    # a quarter circle to the left, and a half circle to the right; the left quarter is also
    # RSL and LRL with empty first segments, which tie with LSL and LSR to the last bit
    ((0.0, 0.0, 0.0), (1.0, 1.0, PI / 2), 1.0, {"LSL", "LSR", "RSL", "LRL"}, PI / 2),
    ((0.0, 0.0, PI / 2), (4.0, 0.0, -PI / 2), 2.0, {"RSR", "RSL"}, 2 * PI),
    # the CLI's example: right quarter, 2 straight, right quarter
    ((0.0, 0.0, PI / 2), (4.0, 0.0, -PI / 2), 1.0, {"RSR"}, PI + 2),
    # an S-bend: left by pi/6, straight 2 sqrt(3) on the inner tangent, right by pi/6
    ((0.0, 0.0, 0.0), (4.0, 2.0, 0.0), 1.0, {"LSR"}, PI / 3 + 2 * math.sqrt(3)),
    # start == goal: the empty path
    ((0.0, 0.0, 0.0), (0.0, 0.0, 0.0), 1.0, set(WORDS), 0.0),
]


@pytest.mark.parametrize(("start", "goal", "radius", "words", "length"), HAND)
def test_hand_computed_cases(start, goal, radius, words, length):
    got = dubtour.shortest_length(start, goal, radius)
    assert got == pytest.approx(length, rel=1e-9, abs=1e-9)
    path = dubtour.shortest_path(start, goal, radius)
    assert path.word in words
    assert path.length == pytest.approx(length, rel=1e-9, abs=1e-9)
    end = fly(start, path.word, path.params, radius)
    assert math.dist(end[:2], goal[:2]) <= 1e-9 * (1 + length)
    assert angle_gap(end[2], goal[2]) <= 1e-9


def test_turning_back_on_the_spot_segments():
    """(0,0,0) -> (0,0,pi) at r = 1: RLR with t = q = pi/3 and the middle arc 5 pi/3."""
    row = dubtour.segment_table((0, 0, 0), (0, 0, PI), 1.0)[WORDS.index("RLR")]
    np.testing.assert_allclose(row, [PI / 3, 5 * PI / 3, PI / 3], rtol=0, atol=1e-12)
    # the short middle arc (2 pi - 5 pi/3 = pi/3) would be a shorter but non-closing answer
    assert row[1] > PI


def test_s_bend_segments():
    row = dubtour.segment_table((0, 0, 0), (4, 2, 0), 1.0)[WORDS.index("LSR")]
    np.testing.assert_allclose(row, [PI / 6, 2 * math.sqrt(3), PI / 6], rtol=0, atol=1e-12)


def test_cli_example_segments():
    row = dubtour.segment_table((0, 0, PI / 2), (4, 0, -PI / 2), 1.0)[WORDS.index("RSR")]
    np.testing.assert_allclose(row, [PI / 2, 2.0, PI / 2], rtol=0, atol=1e-12)


def test_straight_line_lengths_are_exact_for_every_radius():
    """A goal straight ahead is the distance, whatever the radius (no turn is needed).

    (Not to 1e-12: for d << r the straight comes from sqrt(2 + d^2 - 2 cos(a - b) + ...), whose
    cancellation costs digits; 1e-9 (1 + d) is the accuracy promised everywhere else.)
    """
    for r in (0.3, 1.0, 250.0, 1e4):
        for d in (0.5, 3.0, 1e3):
            tol = 1e-9 * (1 + d)
            assert dubtour.shortest_length((0, 0, 0), (d, 0, 0), r) == pytest.approx(d, abs=tol)
            assert dubtour.shortest_length((2, -1, PI / 2), (2, -1 + d, PI / 2), r) == (
                pytest.approx(d, abs=tol)
            )
