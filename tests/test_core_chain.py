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
