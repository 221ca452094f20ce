"""The compiled mission programme (dubtour/chain.hpp) against the NumPy one it replaced.

The NumPy programme below is the one mission.py ran before: every link one batch of
samples x samples Dubins lengths, a min-plus step and an argmin per layer. The compiled one
must choose the same candidates (ties to the first, as argmin) and count the same evaluations,
on random chains with free, windowed and fixed headings, every word subset, on any number of
threads.
"""

from __future__ import annotations

import numpy as np
import pytest

from dubtour import _core
from dubtour.errors import InvalidParameterError
from dubtour.mission import Target, _Chain, _dynamic_programme
from dubtour.words import WORDS

TWO_PI = 2.0 * np.pi


def numpy_programme(chain: _Chain, cands):
    n = len(cands)
    cost = chain.dist(chain.start[None], chain.entry(0, cands[0]))
    back = []
    for i in range(1, n):
        b = chain.exit(i - 1, cands[i - 1])
        a = chain.entry(i, cands[i])
        total = cost[:, None] + chain.dist(b[:, None, :], a[None, :, :])
        k = np.argmin(total, axis=0)
        back.append(k)
        cost = total[k, np.arange(total.shape[1])]
    cost = cost + chain.dist(chain.exit(n - 1, cands[n - 1]), chain.goal[None])
    if not np.isfinite(cost.min()):
        return None
    k = int(np.argmin(cost))
    choice = [k]
    for i in range(n - 1, 0, -1):
        k = int(back[i - 1][k])
        choice.append(k)
    choice.reverse()
    return np.array([cands[i][choice[i]] for i in range(n)])


def random_chain(rng, n, words):
    r = float(rng.choice([0.5, 1.0, 3.0]))
    txy = rng.uniform(-6, 6, (n, 2)) * r
    la = rng.uniform(0, 2, n) * r
    lb = np.maximum(rng.uniform(-1, 2, n) * r, -la)
    start = np.r_[rng.uniform(-8, 8, 2) * r, rng.uniform(0, TWO_PI)]
    goal = np.r_[rng.uniform(-8, 8, 2) * r, rng.uniform(0, TWO_PI)]
    targets = []
    for i in range(n):
        kind = rng.integers(0, 3)
        kw = {}
        if kind == 1:
            kw["heading"] = float(rng.uniform(-7, 7))
        elif kind == 2:
            lo = float(rng.uniform(0, TWO_PI))
            kw["window"] = (lo, lo + float(rng.uniform(0.1, 5.0)))
        targets.append(Target(*txy[i], approach=la[i], depart=lb[i], **kw))

    def chain():
        return _Chain(start, goal, txy, la, lb, r, words)

    return chain, targets


@pytest.mark.parametrize("seed", range(6))
def test_the_compiled_programme_chooses_what_numpy_chose(seed):
    rng = np.random.default_rng(seed)
    subsets = [WORDS, WORDS[:4], WORDS[4:], ("LSL", "RSR"), ("RSL", "LRL")]
    for trial in range(25):
        words = subsets[trial % len(subsets)]
        chain, targets = random_chain(rng, int(rng.integers(1, 7)), words)
        samples = int(rng.choice([8, 24, 60]))
        cands = [t.headings(samples) for t in targets]
        if trial % 3 == 0:  # some repeated candidates: ties go to the first
            cands = [np.concatenate([c, c[:3]]) for c in cands]
        ref_chain, new_chain = chain(), chain()
        want = numpy_programme(ref_chain, cands)
        if want is None:
            with pytest.raises(InvalidParameterError, match="no mission exists"):
                _dynamic_programme(new_chain, cands)
            continue
        got = _dynamic_programme(new_chain, cands)
        np.testing.assert_array_equal(got, want)
        assert new_chain.evaluations[0] == ref_chain.evaluations[0]
        assert new_chain.length(got) == ref_chain.length(want)


def test_every_thread_count_chooses_the_same():
    rng = np.random.default_rng(11)
    chain, targets = random_chain(rng, 5, WORDS)
    cands = [t.headings(200) for t in targets]
    c = chain()
    offsets = np.concatenate([[0], np.cumsum([x.size for x in cands])]).astype(np.int64)
    runs = []
    for workers in (1, 2, 3, 0):
        choice = np.empty(len(cands), np.int64)
        cost = _core.chain_programme(c.start, c.goal, c.radius, np.ones(6, bool), c.txy, c.la,
                                     c.lb, np.concatenate(cands), offsets, choice, workers)
        runs.append((cost, choice.tolist()))
    assert all(run == runs[0] for run in runs)
