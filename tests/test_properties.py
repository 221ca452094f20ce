"""Properties every shortest-path length must have, checked on hypothesis-generated pairs.

None of these needs a reference value: a lower bound (the straight line), optimality over the
candidates, the symmetries of the plane (rigid motions, scaling, reversal of time, reflection)
and the consistency of the word-family filter. Inputs are bounded (coordinates in [-20, 20],
radius in [0.1, 10]) so that every case is numerically meaningful; words are compared only when
the shortest is unique by a clear margin, since at a tie either word is a correct answer.
"""

from __future__ import annotations

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

import dubtour
from dubtour import WORDS

SETTINGS = settings(max_examples=250, deadline=None)
TOL = 1e-9
WORD_MARGIN = 1e-7


def _floats(lo: float, hi: float):
    return st.floats(lo, hi, allow_nan=False, allow_infinity=False, allow_subnormal=False)


coord = _floats(-20.0, 20.0)
heading = _floats(-2 * np.pi, 2 * np.pi)
radius = _floats(0.1, 10.0)
angle = _floats(-np.pi, np.pi)
scale = _floats(0.1, 10.0)


def _distinct(pair) -> bool:
    """Clearly apart, or at one position with clearly different headings.

    (Almost) the same state, and positions a hair apart, are degenerate cases with their own
    tests in test_degenerate_and_errors.py (where known bugs live); without this filter
    hypothesis would find those same cases in every property here.
    """
    (x0, y0, h0), (x1, y1, h1) = pair
    turn = abs(np.angle(np.exp(1j * (h1 - h0))))
    dist = np.hypot(x1 - x0, y1 - y0)
    return dist > 1e-6 or (dist == 0.0 and turn > 1e-6)


pair = st.tuples(st.tuples(coord, coord, heading), st.tuples(coord, coord, heading)).filter(
    _distinct
)

MIRROR = str.maketrans("LR", "RL")


def close(a: float, b: float, length: float, tol: float = TOL) -> bool:
    return abs(a - b) <= tol * (1.0 + abs(length))


def unique_best(q0, q1, r):
    """The shortest word if it beats every other word by WORD_MARGIN (relative), else None."""
    lengths = dubtour.candidate_lengths(q0, q1, r)
    order = np.argsort(lengths)
    best, second = lengths[order[0]], lengths[order[1]]
    if second - best <= WORD_MARGIN * (1.0 + best):
        return None
    return WORDS[order[0]]


def rigid(q, phi: float, tx: float, ty: float):
    """Rotate state q by phi about the origin, then translate by (tx, ty)."""
    x, y, h = q
    c, s = np.cos(phi), np.sin(phi)
    return (c * x - s * y + tx, s * x + c * y + ty, h + phi)


@SETTINGS
@given(pair, radius)
def test_length_is_at_least_the_straight_line(pq, r):
    q0, q1 = pq
    length = dubtour.shortest_length(q0, q1, r)
    dist = np.hypot(q1[0] - q0[0], q1[1] - q0[1])
    assert np.isfinite(length)
    assert length >= dist - TOL * (1.0 + dist)


@SETTINGS
@given(pair, radius)
def test_length_has_an_upper_bound(pq, r):
    q0, q1 = pq
    """LSL is never longer than two arcs under 2 pi each plus the line between the circle
    centres, which is at most d + 2r: so L <= d + (4 pi + 2) r."""
    length = dubtour.shortest_length(q0, q1, r)
    dist = np.hypot(q1[0] - q0[0], q1[1] - q0[1])
    assert length <= dist + (4 * np.pi + 2) * r + TOL * (1.0 + dist)


@SETTINGS
@given(pair, radius)
def test_shortest_is_at_most_every_candidate(pq, r):
    q0, q1 = pq
    length = dubtour.shortest_length(q0, q1, r)
    cands = dubtour.candidate_lengths(q0, q1, r)
    assert cands.shape == (6,)
    assert np.all(length <= cands + TOL * (1.0 + length))
    assert close(length, float(np.min(cands)), length, 1e-12)
    # the path object agrees with the length function
    path = dubtour.shortest_path(q0, q1, r)
    assert close(path.length, length, length, 1e-12)
    assert close(path.length, float(cands[WORDS.index(path.word)]), length, 1e-12)


@SETTINGS
@given(pair, radius, angle, coord, coord)
def test_invariant_under_rotation_and_translation(pq, r, phi, tx, ty):
    q0, q1 = pq
    length = dubtour.shortest_length(q0, q1, r)
    moved = dubtour.shortest_length(rigid(q0, phi, tx, ty), rigid(q1, phi, tx, ty), r)
    assert close(moved, length, length), (length, moved)


@SETTINGS
@given(pair, radius, st.integers(-50, 50), st.integers(-50, 50))
def test_invariant_under_whole_turns_of_the_headings(pq, r, k0, k1):
    q0, q1 = pq
    length = dubtour.shortest_length(q0, q1, r)
    q0b = (q0[0], q0[1], q0[2] + 2 * np.pi * k0)
    q1b = (q1[0], q1[1], q1[2] + 2 * np.pi * k1)
    assert close(dubtour.shortest_length(q0b, q1b, r), length, length)


@SETTINGS
@given(pair, radius, scale)
def test_scaling_positions_and_radius_scales_the_length(pq, r, c):
    q0, q1 = pq
    length = dubtour.shortest_length(q0, q1, r)
    scaled = dubtour.shortest_length(
        (c * q0[0], c * q0[1], q0[2]), (c * q1[0], c * q1[1], q1[2]), c * r
    )
    assert close(scaled, c * length, c * length), (c * length, scaled)


@SETTINGS
@given(pair, radius)
def test_reversal(pq, r):
    q0, q1 = pq
    """Flown backwards with headings flipped, a path from q0 to q1 goes from q1' to q0'."""
    length = dubtour.shortest_length(q0, q1, r)
    back0 = (q1[0], q1[1], q1[2] + np.pi)
    back1 = (q0[0], q0[1], q0[2] + np.pi)
    assert close(dubtour.shortest_length(back0, back1, r), length, length)
    word = unique_best(q0, q1, r)
    back_word = unique_best(back0, back1, r)
    if word is not None and back_word is not None:
        # reversing the order of the segments and the sense of every turn
        assert back_word == word[::-1].translate(MIRROR)


@SETTINGS
@given(pair, radius)
def test_mirror_swaps_left_and_right(pq, r):
    q0, q1 = pq
    length = dubtour.shortest_length(q0, q1, r)
    m0 = (q0[0], -q0[1], -q0[2])
    m1 = (q1[0], -q1[1], -q1[2])
    assert close(dubtour.shortest_length(m0, m1, r), length, length)
    word = unique_best(q0, q1, r)
    mirrored = unique_best(m0, m1, r)
    if word is not None and mirrored is not None:
        assert mirrored == word.translate(MIRROR)
        assert dubtour.shortest_path(m0, m1, r).word == word.translate(MIRROR)


@SETTINGS
@given(pair, radius)
def test_family_filter(pq, r):
    q0, q1 = pq
    every = dubtour.shortest_length(q0, q1, r, "all")
    csc = dubtour.shortest_length(q0, q1, r, "csc")
    ccc = dubtour.shortest_length(q0, q1, r, "ccc")
    assert np.isfinite(csc), "LSL and RSR exist for every pair"
    slack = 1e-12 * (1.0 + every)  # a word's length must not depend on the other words asked
    assert csc >= every - slack and ccc >= every - slack
    assert close(min(csc, ccc), every, every, 1e-12)
    # a family given as its list of words is the same selection
    assert close(dubtour.shortest_length(q0, q1, r, ["LRL", "rlr"]), ccc, ccc, 1e-12) or (
        ccc == np.inf == dubtour.shortest_length(q0, q1, r, ["LRL", "rlr"])
    )
    assert close(dubtour.shortest_length(q0, q1, r, "LSL,RSR,LSR,RSL"), csc, csc, 1e-12)
    # a single word is its own candidate length
    cands = dubtour.candidate_lengths(q0, q1, r)
    for i, w in enumerate(WORDS):
        assert dubtour.shortest_length(q0, q1, r, w) == pytest.approx(cands[i], rel=1e-12)
    # the path object respects the filter
    path = dubtour.shortest_path(q0, q1, r, "ccc")
    if np.isfinite(ccc):
        assert path.word in ("RLR", "LRL")
        assert close(path.length, ccc, ccc, 1e-12)
    else:
        assert path is None


@SETTINGS
@given(st.lists(st.tuples(pair, radius), min_size=1, max_size=12))
def test_batch_equals_one_by_one(items):
    """The batch kernel and the scalar API give the same numbers, whatever the batch."""
    rows = [(a, b, c) for (a, b), c in items]
    q0 = np.array([a for a, _, _ in rows])
    q1 = np.array([b for _, b, _ in rows])
    r = np.array([c for _, _, c in rows])
    batch = dubtour.shortest_length(q0, q1, r)
    assert batch.shape == (len(rows),)
    single = [dubtour.shortest_length(a, b, c) for a, b, c in rows]
    np.testing.assert_allclose(batch, single, rtol=1e-13, atol=0)


@SETTINGS
@given(pair, radius)
def test_segment_lengths_are_well_formed(pq, r):
    q0, q1 = pq
    table = dubtour.segment_table(q0, q1, r)
    assert table.shape == (6, 3)
    exists = ~np.isnan(table).any(axis=1)
    assert exists[0] and exists[1], "LSL and RSR always exist"
    assert np.all(np.isnan(table[~exists]))  # a missing word is a whole row of NaN
    t = table[exists]
    assert np.all(t >= 0)
    turning = np.array([[c != "S" for c in w] for w in WORDS])[exists]
    assert np.all(t[turning] < 2 * np.pi)
