"""Missions report headings that naive Dubins code flies alike (issue 11, knife-edge optima).

At a breakpoint optimum one leg has an arc of exactly 0 (a full turn beside it) or a word just
appearing; solve_mission moves each such heading a margin inside its sub-problem's feasible
side, as solve_tour does. Checked against the naive evaluation written in tests/oracle.py
(angles wrapped with a plain % (2 pi), strict existence): before the move 31 of these 80
missions disagreed with it by a full circle; a few degenerate ones (two events of one leg at
the same heading, where no step within the cost bound clears both) keep the exact heading.
"""

from __future__ import annotations

import numpy as np
from oracle import naive_words

import dubtour
from dubtour import mission
from dubtour.tour_exact import MARGIN_COST


def _missions(count=80, seed=3):
    rng = np.random.default_rng(seed)
    for _ in range(count):
        n = int(rng.integers(2, 6))
        targets = [dubtour.Target(float(x), float(y), approach=float(rng.uniform(0, 1)),
                                  depart=float(rng.uniform(0, 0.5)))
                   for x, y in rng.uniform(-3, 3, (n, 2))]
        start = np.r_[rng.uniform(-3, 3, 2), rng.uniform(0, 6.28)]
        goal = np.r_[rng.uniform(-3, 3, 2), rng.uniform(0, 6.28)]
        yield start, goal, targets


def _naive_length(m) -> float:
    ends0 = [m.start] + [b for _, b in m.segments]
    ends1 = [a for a, _ in m.segments] + [m.goal]
    legs = sum(min(naive_words(p, q, m.radius).values()) for p, q in
               zip(ends0, ends1, strict=True))
    return legs + sum(t.approach + t.depart for t in m.targets)


def test_mission_headings_fly_alike_in_naive_code():
    agree = total = 0
    for start, goal, targets in _missions():
        m = dubtour.solve_mission(start, goal, targets, 1.0)
        total += 1
        agree += abs(_naive_length(m) - m.length) <= 1e-6 * (1 + m.length)
    assert agree >= 0.95 * total, f"{agree} of {total}"


def test_the_move_costs_at_most_its_bound(monkeypatch):
    cases = list(_missions(30, seed=5))
    moved = [dubtour.solve_mission(s, g, t, 1.0) for s, g, t in cases]
    monkeypatch.setattr(mission, "_off_the_edge", lambda chain, targets, alpha, grid: alpha)
    exact = [dubtour.solve_mission(s, g, t, 1.0) for s, g, t in cases]
    changed = 0
    for (_, _, targets), m, e in zip(cases, moved, exact, strict=True):
        bound = MARGIN_COST * len(targets) * (1.0 + e.length)
        assert e.length - 1e-9 <= m.length <= e.length + bound
        changed += not np.array_equal(m.headings, e.headings)
    assert changed > 0  # the sample holds breakpoint optima
