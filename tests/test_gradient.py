"""The analytic gradient of the shortest length against finite differences of the length itself.

The shortest length is smooth only away from breakpoints: where two words tie, where a segment of
the best word is empty (or a full turn) and the word is about to change. Pairs near those are
skipped, by three independent filters: the margin of the best word over the second best, the
best word's segment parameters, and agreement between the left and right difference quotients.
"""

from __future__ import annotations

import numpy as np
import pytest

import dubtour
from dubtour import WORDS

H = 1e-6  # finite-difference step (in units of the radius for positions)
REL = 1e-5
N = 2_000


def random_pairs(seed: int, n: int = N):
    rng = np.random.default_rng(seed)
    r = rng.choice([0.3, 1.0, 4.0, 250.0], n)
    q0 = np.column_stack(
        [rng.uniform(-3, 3, n) * r, rng.uniform(-3, 3, n) * r, rng.uniform(-np.pi, np.pi, n)]
    )
    q1 = np.column_stack(
        [rng.uniform(-3, 3, n) * r, rng.uniform(-3, 3, n) * r, rng.uniform(-np.pi, np.pi, n)]
    )
    far = rng.random(n) < 0.25
    q1[far, :2] = q0[far, :2] + rng.uniform(-12, 12, (int(far.sum()), 2)) * r[far, None]
    return q0, q1, r


def smooth_pairs(q0, q1, r, words):
    """Mask of pairs safely inside a smooth piece of shortest_length (see the module docstring)."""
    lengths = np.sort(dubtour.candidate_lengths(q0, q1, r, words), axis=-1)
    best, second = lengths[:, 0], lengths[:, 1]
    with np.errstate(invalid="ignore"):  # inf - inf where no allowed word exists
        margin_ok = np.isfinite(best) & ((second - best) / r > 1e-5)
    index, params = dubtour.shortest_table(q0, q1, r, words)
    turning = np.array([[c != "S" for c in w] for w in WORDS])[np.maximum(index, 0)]
    inner = (params > 1e-4) & (~turning | (params < 2 * np.pi - 1e-4))
    return margin_ok & (index >= 0) & inner.all(axis=-1)


def finite_differences(q0, q1, r, words):
    """Central, left and right difference quotients, each of shape (2, n, 3): (start, goal)."""
    n = len(q0)
    base = dubtour.shortest_length(q0, q1, r, words)
    central = np.empty((2, n, 3))
    left = np.empty((2, n, 3))
    right = np.empty((2, n, 3))
    for which in range(2):
        for j in range(3):
            step = H * (r if j < 2 else 1.0)  # positions scale with r, headings do not
            plus = [q0.copy(), q1.copy()]
            minus = [q0.copy(), q1.copy()]
            plus[which][:, j] += step
            minus[which][:, j] -= step
            lp = dubtour.shortest_length(plus[0], plus[1], r, words)
            lm = dubtour.shortest_length(minus[0], minus[1], r, words)
            with np.errstate(invalid="ignore"):  # inf - inf: no word (masked out later)
                central[which, :, j] = (lp - lm) / (2 * step)
                right[which, :, j] = (lp - base) / step
                left[which, :, j] = (base - lm) / step
    return central, left, right


@pytest.mark.parametrize(("words", "seed"), [("all", 1), ("csc", 2), ("ccc", 3)])
def test_gradient_matches_finite_differences(words, seed):
    q0, q1, r = random_pairs(seed)
    g0, g1 = dubtour.shortest_length_gradient(q0, q1, r, words)
    assert g0.shape == g1.shape == (N, 3)
    central, left, right = finite_differences(q0, q1, r, words)
    ok = smooth_pairs(q0, q1, r, words)
    # left and right quotients agree (to their O(h) error): no kink or jump within +-h
    scale = 1.0 + np.abs(central)
    one_sided = np.abs(left - right) / scale
    ok &= np.all(one_sided < 1e-3, axis=(0, 2))
    checked = int(ok.sum())
    assert checked >= 0.3 * N, f"only {checked} smooth pairs: the filters are too strict"
    analytic = np.stack([g0, g1])
    err = np.abs(analytic - central) / (1.0 + np.abs(central))
    err = err[:, ok, :]
    worst = np.unravel_index(int(np.argmax(err)), err.shape)
    i = np.flatnonzero(ok)[worst[1]]
    assert err[worst] <= REL, (
        f"{words}: d_{'start' if worst[0] == 0 else 'goal'}[{worst[2]}] of "
        f"{q0[i].tolist()} -> {q1[i].tolist()} r={r[i]}: analytic "
        f"{analytic[worst[0], i].tolist()} vs finite differences {central[worst[0], i].tolist()}"
    )


def test_gradient_is_nan_where_no_allowed_word_exists():
    q0 = np.array([[0.0, 0.0, 0.0], [0.0, 0.0, 0.0]])
    q1 = np.array([[100.0, 0.0, 0.0], [1.0, 1.0, 1.0]])
    g0, g1 = dubtour.shortest_length_gradient(q0, q1, 1.0, "ccc")
    assert np.isinf(dubtour.shortest_length(q0[0], q1[0], 1.0, "ccc"))
    assert np.all(np.isnan(g0[0])) and np.all(np.isnan(g1[0]))
    assert np.all(np.isfinite(g0[1])) and np.all(np.isfinite(g1[1]))


def test_csc_goal_gradient_is_the_unit_direction_of_the_straight():
    """Pontryagin: on a straight segment the costate is the unit direction of flight, and the
    position part of the costate is constant along the path. So for a CSC word with a real straight,
    d length / d goal position is the unit vector along the straight."""
    q0, q1, r = random_pairs(4, 500)
    ok = smooth_pairs(q0, q1, r, "csc")
    index, params = dubtour.shortest_table(q0, q1, r, "csc")
    _, g1 = dubtour.shortest_length_gradient(q0, q1, r, "csc")
    for i in np.flatnonzero(ok):
        path = dubtour.shortest_path(q0[i], q1[i], r[i], "csc")
        assert path.word == WORDS[index[i]]
        heading = path.state_at(path.segment_lengths[0] + 0.5 * path.segment_lengths[1])[2]
        np.testing.assert_allclose(g1[i, :2], [np.cos(heading), np.sin(heading)], atol=1e-9)
    assert ok.sum() > 100


def test_gradient_of_a_straight_line():
    """Hand-computed: along a straight line only the along-track coordinates matter."""
    for r in (0.5, 1.0, 10.0):
        g0, g1 = dubtour.shortest_length_gradient((1.0, 2.0, np.pi / 2), (1.0, 12.0, np.pi / 2), r)
        np.testing.assert_allclose(g1, [0.0, 1.0, 0.0], atol=1e-12)
        np.testing.assert_allclose(g0, [0.0, -1.0, 0.0], atol=1e-12)


def test_gradient_broadcasts_like_the_length():
    q1 = np.array([[3.0, 1.0, 0.5], [-2.0, 4.0, 2.0], [5.0, -5.0, -1.0]])
    g0, g1 = dubtour.shortest_length_gradient((0.0, 0.0, 0.0), q1, 1.0)
    assert g0.shape == g1.shape == (3, 3)
    for i in range(3):
        s0, s1 = dubtour.shortest_length_gradient((0.0, 0.0, 0.0), q1[i], 1.0)
        assert s0.shape == s1.shape == (3,)
        np.testing.assert_allclose(s0, g0[i], rtol=1e-13, atol=1e-15)
        np.testing.assert_allclose(s1, g1[i], rtol=1e-13, atol=1e-15)
