"""The fixed-order chain solver against an independent oracle and a published instance.

The oracle, written here with the public shortest_length only, is what the solver before the
shrinking-window refinement did, made finer: a dynamic programme over 720 headings per free
target, then a polish of one heading at a time on shrinking grids (every leg recomputed from
the headings). The solver must never end above it (to 1e-9 relative), on random chains with
every kind of target (tactical segments, look-ahead, fixed headings, windows) and on dense
chains (targets 2.5 r apart, where near-equal basins and edges of breakpoints abound).
"""

from __future__ import annotations

import numpy as np
import pytest
from test_mission import chain_length, entry_exit, random_mission

import dubtour
from dubtour import Target, solve_mission
from dubtour.mission import DENSE_TIERS
from dubtour.tour_exact import MARGIN_COST

TWO_PI = 2 * np.pi


def _shortest(q0, q1, r):
    return dubtour.shortest_length(np.asarray(q0, float), np.asarray(q1, float), r)


def _candidates(t: Target, k: int) -> np.ndarray:
    if t.heading is not None:
        return np.array([t.heading % TWO_PI])
    if t.window is not None and (t.window[1] - t.window[0]) % TWO_PI > 1e-9:
        lo, hi = t.window
        return lo + np.linspace(0.0, (hi - lo) % TWO_PI, k // 4)
    return np.arange(k) * TWO_PI / k


def _ends(t: Target, alphas: np.ndarray):
    """Entry and exit states of target t at each heading, (m, 3) each."""
    pairs = [entry_exit(t, a) for a in alphas]
    return np.array([p[0] for p in pairs]), np.array([p[1] for p in pairs])


def oracle_programme(start, goal, targets, r, k=720) -> np.ndarray:
    """The best headings over k per free target (k / 4 over a window), by a programme with
    back pointers over NumPy batches of shortest_length."""
    cands = [_candidates(t, k) for t in targets]
    ends = [_ends(t, c) for t, c in zip(targets, cands, strict=True)]
    cost = _shortest(np.asarray(start, float)[None], ends[0][0], r)
    back = []
    for i in range(1, len(targets)):
        link = _shortest(ends[i - 1][1][:, None, :], ends[i][0][None, :, :], r)
        total = cost[:, None] + link
        back.append(np.argmin(total, axis=0))
        cost = total[back[-1], np.arange(total.shape[1])]
    cost = cost + _shortest(ends[-1][1], np.asarray(goal, float)[None], r)
    choice = [int(np.argmin(cost))]
    for b in reversed(back):
        choice.append(int(b[choice[-1]]))
    choice.reverse()
    return np.array([c[j] for c, j in zip(cands, choice, strict=True)])


def _local(start, goal, targets, r, alpha, i, trial):
    """The two legs touching target i with its heading at each of ``trial``."""
    n = len(targets)
    prev = np.asarray(start, float) if i == 0 else entry_exit(targets[i - 1], alpha[i - 1])[1]
    nxt = np.asarray(goal, float) if i == n - 1 else entry_exit(targets[i + 1],
                                                                 alpha[i + 1])[0]
    a, b = _ends(targets[i], trial)
    return _shortest(prev[None], a, r) + _shortest(b, nxt[None], r)


def _allowed(t: Target, trial: np.ndarray) -> np.ndarray:
    if t.window is None:
        return trial
    lo, hi = t.window
    return trial[(trial - lo) % TWO_PI <= (hi - lo) % TWO_PI]


def oracle_polish(start, goal, targets, r, alpha, k=720) -> np.ndarray:
    """One heading at a time: 41 headings over +-w around it (w from one sample down to
    1e-11 rad, a third each time), the best kept; sweeps until one gains nothing."""
    alpha = np.array(alpha, dtype=float)
    best = chain_length(start, goal, targets, alpha, r)
    for _ in range(100):
        before = best
        for i, t in enumerate(targets):
            if t.heading is not None:
                continue
            w = TWO_PI / k
            while w > 1e-11:
                trial = _allowed(t, alpha[i] + np.linspace(-w, w, 41))
                local = _local(start, goal, targets, r, alpha, i, trial)
                now = _local(start, goal, targets, r, alpha, i, alpha[i:i + 1])[0]
                j = int(np.argmin(local))
                if local[j] < now:
                    alpha[i] = trial[j]
                w /= 3
        best = chain_length(start, goal, targets, alpha, r)
        if before - best <= 1e-14 * best:
            break
    return alpha


def dense_chain(rng, n, spacing=2.5, r=1.0):
    """Targets ``spacing`` radii apart, each turn of the chain random, short segments."""
    p, h, targets = np.zeros(2), 0.0, []
    for _ in range(n):
        h += rng.uniform(-1.5, 1.5)
        p = p + spacing * r * np.array([np.cos(h), np.sin(h)])
        targets.append(Target(float(p[0]), float(p[1]), approach=float(rng.uniform(0, 0.5)),
                              depart=float(rng.uniform(0, 0.5))))
    return (0.0, 0.0, 0.0), (float(p[0]) + 2.0 * r, float(p[1]), 1.0), targets, r


CHAINS = [random_mission(np.random.default_rng(7000 + k), n)
          for k, n in enumerate([3, 4, 5, 6, 7, 8, 9, 10])]
CHAINS += [dense_chain(np.random.default_rng(8000 + k), n)
           for k, n in enumerate([4, 6, 8, 10, 12, 14])]


@pytest.mark.slow
@pytest.mark.parametrize("chain", CHAINS, ids=[f"c{k}-{len(c[2])}" for k, c in
                                               enumerate(CHAINS)])
def test_never_above_a_dense_programme_polished(chain):
    start, goal, targets, r = chain
    alpha = oracle_polish(start, goal, targets, r, oracle_programme(start, goal, targets, r))
    oracle = chain_length(start, goal, targets, alpha, r)
    res = solve_mission(start, goal, targets, r)
    again = chain_length(start, goal, targets, res.headings, r)
    assert res.length == pytest.approx(again, rel=1e-12, abs=1e-9)
    assert again <= oracle * (1 + 1e-9)
    assert res.lower_bound is not None and res.lower_bound <= again * (1 + 1e-12)


# Kaya's Example 4 (C. Y. Kaya, "Markov-Dubins interpolating curves", Computational Optimization
# and Applications 73, 2019): ten points with free headings between two fixed states,
# curvature at most 3 (radius 1/3). Frego, Bevilacqua, Saccon, Palopoli, Fontanelli, "An
# Iterative Dynamic Programming Approach to the Multipoint Markov-Dubins Problem" (IEEE RA-L
# 5(2), 2020) solve it by dynamic programming with iterative refinement; their code (GitHub
# icosac/MPDP, the examples' reference lengths) gives 7.46756219733842652 for it.
KAYA4_START = (0.5, 1.2, 5 * np.pi / 6)
KAYA4_GOAL = (0.0, -0.5, 0.0)
KAYA4_POINTS = [(0.0, 0.5), (0.5, 0.5), (1.0, 0.5), (1.5, 0.5), (2.0, 0.5), (2.0, 0.0),
                (1.5, 0.0), (1.0, 0.0), (0.5, 0.0), (0.0, 0.0)]
KAYA4_PUBLISHED = 7.46756219733842652


def test_the_published_ten_point_instance_reaches_the_published_length():
    targets = [Target(x, y) for x, y in KAYA4_POINTS]
    res = solve_mission(KAYA4_START, KAYA4_GOAL, targets, 1 / 3)
    again = chain_length(KAYA4_START, KAYA4_GOAL, targets, res.headings, 1 / 3)
    assert res.length == pytest.approx(again, rel=1e-12)
    assert again <= KAYA4_PUBLISHED * (1 + 1e-9)
    # the same tour, not a different problem: within the published figure's own accuracy
    assert again >= KAYA4_PUBLISHED * (1 - 1e-7)
    assert res.lower_bound <= again


def test_progress_reports_every_step_and_the_length_never_rises():
    start, goal, targets, r = dense_chain(np.random.default_rng(3), 12)
    lines: list[str] = []
    res = solve_mission(start, goal, targets, r, progress=lines.append)
    assert any("coarse" in s for s in lines) and any("window" in s for s in lines)
    assert any("block descent" in s for s in lines) and any("safeguard" in s for s in lines)
    # every descent ends at or below the programme before it
    lengths = [float(s.rsplit("length ", 1)[1]) for s in lines if "block descent" in s]
    assert all(b <= a * (1 + 1e-12) for a, b in zip(lengths, lengths[1:], strict=False))
    # up to the knife-edge moves (dubtour.tour_exact.MARGIN_COST a target)
    assert res.length <= lengths[-1] + MARGIN_COST * len(targets) * (1 + lengths[-1])


def test_refine_false_is_the_coarse_programme_and_refinement_only_shortens():
    for spacing in (6.0, 3.0, 1.5):
        start, goal, targets, r = dense_chain(np.random.default_rng(4), 8, spacing=spacing)
        coarse = solve_mission(start, goal, targets, r, refine=False, samples=16)
        fine = solve_mission(start, goal, targets, r, samples=16)
        # on the grid of 16 headings, or of a dense tier's for a target close to a neighbour
        xy = np.array([start[:2]] + [(t.x, t.y) for t in targets] + [goal[:2]])
        gap = np.hypot(*np.diff(xy, axis=0).T)
        near = np.minimum(gap[:-1], gap[1:]) / r
        grid = np.full(len(targets), 16)
        for tier, k in sorted(DENSE_TIERS, reverse=True):
            grid[near < tier] = k
        assert np.allclose(np.cos(coarse.headings * grid), 1.0, atol=1e-9)
        assert (grid > 16).any()  # the goal is 2 r past the last target
        assert fine.length <= coarse.length * (1 + 1e-12)
        assert fine.length == pytest.approx(chain_length(start, goal, targets, fine.headings,
                                                         r), rel=1e-12)
