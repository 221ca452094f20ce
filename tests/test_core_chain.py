"""The mission programme of the compiled core (chain.hpp) against exhaustive search.

On small chains (up to three targets, a handful of candidate headings each) every combination
of headings is evaluated with the public shortest_length, one leg at a time; the programme
must reach the least total, whatever the pruning by straight-line distances skipped, and the
threaded programme must give the same choice as the one-thread one.
"""

from __future__ import annotations

import itertools

import numpy as np
import pytest

from dubtour import _core
from dubtour.dubins import shortest_length
from dubtour.words import parse_words, word_mask


def _ends(t, alpha):
    u = np.array([np.cos(alpha), np.sin(alpha)])
    a = np.r_[t[:2] - t[2] * u, alpha]
    b = np.r_[t[:2] + t[3] * u, alpha]
    return a, b


def _total(start, goal, targets, radius, words, alphas):
    q = start
    total = 0.0
    for t, alpha in zip(targets, alphas, strict=True):
        a, b = _ends(t, alpha)
        total += shortest_length(q, a, radius, words)
        q = b
    return total + shortest_length(q, goal, radius, words)


def _instance(rng):
    n = int(rng.integers(1, 4))
    targets = np.column_stack([rng.uniform(-4, 4, (n, 2)), rng.uniform(0, 1.5, n),
                               rng.uniform(0, 1.0, n)])
    cands = [rng.uniform(0, 2 * np.pi, int(rng.integers(1, 7))) for _ in range(n)]
    start = np.r_[rng.uniform(-4, 4, 2), rng.uniform(-np.pi, np.pi)]
    goal = np.r_[rng.uniform(-4, 4, 2), rng.uniform(-np.pi, np.pi)]
    return start, goal, targets, float(rng.uniform(0.3, 2.0)), cands


def _programme(start, goal, targets, radius, words, cands, workers):
    flat = np.concatenate(cands)
    offsets = np.concatenate([[0], np.cumsum([len(c) for c in cands])]).astype(np.int64)
    return _core.chain_programme(start, goal, np.ascontiguousarray(targets), radius,
                                 word_mask(words), flat, offsets, workers)


@pytest.mark.slow
@pytest.mark.parametrize("words", ["all", "ccc", "csc", "LSL,RSL"])
def test_programme_reaches_the_exhaustive_optimum(words):
    rng = np.random.default_rng(sum(map(ord, words)))
    for _ in range(60):
        start, goal, targets, radius, cands = _instance(rng)
        w = parse_words(words)
        best = min(_total(start, goal, targets, radius, w, combo)
                   for combo in itertools.product(*cands))
        choice, cost, evaluations = _programme(start, goal, targets, radius, w, cands, 1)
        if not np.isfinite(best):
            assert choice.size == 0 or not np.isfinite(cost)
            continue
        alphas = [c[k] for c, k in zip(cands, choice, strict=True)]
        assert _total(start, goal, targets, radius, w, alphas) == pytest.approx(best, rel=1e-12)
        assert cost == pytest.approx(best, rel=1e-12)
        links = sum(len(a) * len(b) for a, b in zip(cands[:-1], cands[1:], strict=True))
        assert 0 < evaluations <= links + len(cands[0]) + len(cands[-1])


def test_threads_give_the_one_thread_choice():
    rng = np.random.default_rng(7)
    n = 12
    targets = np.column_stack([np.cumsum(rng.normal(0, 2.0, (n, 2)), axis=0), np.zeros(n),
                               np.full(n, 0.5)])
    cands = [np.arange(90) * (2 * np.pi / 90) for _ in range(n)]
    start, goal = np.zeros(3), np.array([1.0, 1.0, 2.0])
    one = _programme(start, goal, targets, 1.0, parse_words("all"), cands, 1)
    two = _programme(start, goal, targets, 1.0, parse_words("all"), cands, 2)
    assert np.array_equal(one[0], two[0]) and one[1] == two[1] and one[2] == two[2]


def _descent(start, goal, targets, radius, words, windows, alpha, sweeps=50, width=0.05,
             workers=1):
    alpha = np.array(alpha, dtype=float)
    cost, done, evaluations = _core.chain_descent(
        start, goal, np.ascontiguousarray(targets), radius, word_mask(words),
        np.ascontiguousarray(windows, dtype=float), alpha, 64, 1e-12, sweeps, width, workers)
    return alpha, cost, done, evaluations


def _local(start, goal, targets, radius, words, alpha, i, trial):
    """The two legs touching target i, its heading at each of ``trial``, by shortest_length."""
    n = len(targets)
    prev = start if i == 0 else _ends(targets[i - 1], alpha[i - 1])[1]
    nxt = goal if i == n - 1 else _ends(targets[i + 1], alpha[i + 1])[0]
    ends = [_ends(targets[i], a) for a in trial]
    a = np.array([e[0] for e in ends])
    b = np.array([e[1] for e in ends])
    return shortest_length(prev[None], a, radius, words) + shortest_length(b, nxt[None],
                                                                          radius, words)


@pytest.mark.parametrize("seed", range(6))
def test_descent_never_lengthens_and_ends_where_no_heading_alone_helps(seed):
    """The block descent against brute force: from random headings it returns a chain no
    longer than the start, priced as shortest_length prices it, with fixed headings kept and
    windowed ones inside their windows; and no single heading, its neighbours held, does
    better on a grid of 7,200 headings (the descent's sub-problems are solved exactly)."""
    rng = np.random.default_rng(100 + seed)
    n = int(rng.integers(3, 9))
    targets = np.column_stack([np.cumsum(rng.normal(0, 2.5, (n, 2)), axis=0),
                               rng.uniform(0, 1.0, n), rng.uniform(0, 0.5, n)])
    windows = np.tile([0.0, 2 * np.pi], (n, 1))
    windows[1] = [rng.uniform(0, 2 * np.pi), 0.0]  # fixed
    windows[2 % n] = [rng.uniform(0, 2 * np.pi), rng.uniform(0.5, 2.0)]  # a window
    start, goal = np.r_[rng.normal(0, 2, 2), 0.3], np.r_[targets[-1, :2] + 3.0, -1.0]
    words = parse_words("all")
    alpha0 = rng.uniform(0, 2 * np.pi, n)
    alpha0[1] = windows[1, 0]
    alpha0[2 % n] = windows[2 % n, 0] + 0.5 * windows[2 % n, 1]
    before = _total(start, goal, targets, 1.0, words, alpha0)
    alpha, cost, done, _ = _descent(start, goal, targets, 1.0, words, windows, alpha0)
    after = _total(start, goal, targets, 1.0, words, alpha)
    assert cost == pytest.approx(after, rel=1e-12)
    assert after <= before * (1 + 1e-12) and 1 <= done <= 50
    assert alpha[1] == alpha0[1]
    lo, span = windows[2 % n]
    assert (alpha[2 % n] - lo) % (2 * np.pi) <= span + 1e-9
    grid = np.arange(7200) * (2 * np.pi / 7200)
    for i in range(n):
        if windows[i, 1] == 0.0:
            continue
        trial = grid if windows[i, 1] >= 2 * np.pi else windows[i, 0] + grid * (
            windows[i, 1] / (2 * np.pi))
        now = _local(start, goal, targets, 1.0, words, alpha, i, alpha[i:i + 1])[0]
        assert now <= _local(start, goal, targets, 1.0, words, alpha, i, trial).min() + 1e-9


def test_threaded_descent_gives_the_one_thread_headings():
    rng = np.random.default_rng(9)
    n = 14
    targets = np.column_stack([np.cumsum(rng.normal(0, 2.0, (n, 2)), axis=0), np.zeros(n),
                               np.full(n, 0.3)])
    windows = np.tile([0.0, 2 * np.pi], (n, 1))
    start, goal = np.zeros(3), np.r_[targets[-1, :2] + 2.0, 1.0]
    alpha0 = rng.uniform(0, 2 * np.pi, n)
    one = _descent(start, goal, targets, 1.0, parse_words("all"), windows, alpha0, workers=1)
    two = _descent(start, goal, targets, 1.0, parse_words("all"), windows, alpha0, workers=2)
    assert np.array_equal(one[0], two[0]) and one[1] == two[1] and one[2] == two[2]
