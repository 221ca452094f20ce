"""Certified lower bounds: below every tour, for a fixed order and over all orders."""

from __future__ import annotations

import numpy as np
import pytest
from test_order import TWO_PI, ends, random_targets, reference

from dubtour import Target, shortest_length, solve_mission
from dubtour.order import fixed_order_bound, free_order_bound


def tour_length(start, goal, flown, alpha, radius=1.0) -> float:
    """Length of the tour through ``flown`` with headings ``alpha`` (closed if start None)."""
    states = [ends(t, np.array([a])) for t, a in zip(flown, alpha, strict=True)]
    pts = [s for e, x in states for s in (e[0], x[0])]
    if start is None:
        path = [pts[0]] + pts + [pts[0]]
    else:
        path = [np.asarray(start, float)] + pts + [np.asarray(goal, float)]
    legs = shortest_length(np.array(path[0::2]), np.array(path[1::2]), radius)
    return float(np.sum(legs) + sum(t.approach + t.depart for t in flown))


def random_headings(rng, flown):
    out = []
    for t in flown:
        if t.heading is not None:
            out.append(t.heading)
        elif t.window is not None:
            lo, hi = t.window
            out.append(lo + rng.uniform(0, (hi - lo) % TWO_PI))
        else:
            out.append(rng.uniform(0, TWO_PI))
    return np.array(out)


@pytest.mark.parametrize("seed", range(4))
@pytest.mark.parametrize("closed", [False, True])
def test_fixed_order_bound_below_every_tour(seed, closed):
    rng = np.random.default_rng(100 + seed)
    flown = random_targets(rng, 6)
    start, goal = (None, None) if closed else ((0.0, 0.0, 0.5), (2.0, -1.0, 3.0))
    res = solve_mission(start, goal, flown, 1.0)
    assert res.lower_bound is not None
    assert res.lower_bound <= res.length
    assert res.gap == pytest.approx((res.length - res.lower_bound) / res.length)
    lows = [tour_length(start, goal, flown, random_headings(rng, flown)) for _ in range(300)]
    assert min(lows) >= res.lower_bound
    # tight cases: a tour near the optimum found, headings perturbed a little
    for _ in range(100):
        alpha = np.asarray(res.headings) + rng.normal(0, 0.02, len(flown))
        for i, t in enumerate(flown):
            if t.heading is not None:
                alpha[i] = t.heading
            elif t.window is not None:
                lo, hi = t.window
                alpha[i] = lo + np.clip((alpha[i] - lo) % TWO_PI, 0, (hi - lo) % TWO_PI)
        assert tour_length(start, goal, flown, alpha) >= res.lower_bound


@pytest.mark.parametrize("closed", [False, True])
def test_free_order_bound_below_every_order(closed):
    rng = np.random.default_rng(9)
    targets = random_targets(rng, 5)
    start, goal = (None, None) if closed else ((0.0, 0.0, 0.0), (0.0, 0.0, 0.0))
    res = solve_mission(start, goal, targets, 1.0, order="optimize")
    bound = free_order_bound(start, goal, targets, 1.0)
    assert res.lower_bound == bound
    assert bound <= reference(start, goal, targets, 1.0)
    for _ in range(200):
        perm = rng.permutation(len(targets))
        flown = [targets[i] for i in perm]
        assert tour_length(start, goal, flown, random_headings(rng, flown)) >= bound
    # the fixed-order bound of any order is at least the free-order one
    assert fixed_order_bound(start, goal, res.targets, 1.0) >= bound - 1e-9


def test_straight_line_bound_is_tight():
    # start, target and goal on one line, headings along it: the bound is the length less
    # what the segment's ends can move within one interval (2 x 2 sin(pi / 128) for
    # 64 intervals and segments of 1)
    res = solve_mission((0, 0, 0), (10, 0, 0), [Target(5, 0, approach=1.0, depart=1.0)], 1.0)
    assert res.length == pytest.approx(10.0)
    assert 10.0 - 4 * np.sin(np.pi / 128) - 1e-9 <= res.lower_bound <= 10.0
    assert res.lower_bound <= res.length


def test_no_bound_beyond_the_exact_size():
    rng = np.random.default_rng(4)
    targets = random_targets(rng, 10, kinds=False)
    res = solve_mission((0, 0, 0), None, targets, 1.0, order="optimize")
    assert res.lower_bound is None and res.gap is None


def test_link_bound_below_dubins_on_random_pairs():
    # point to point, exact headings, and headings/positions anywhere in their interval/disk
    from dubtour.order import _link_bound

    rng = np.random.default_rng(0)
    n = 200_000
    p0 = rng.uniform(-4, 4, (n, 2))
    p1 = p0 + rng.normal(0, 1, (n, 2)) * rng.choice([0.3, 1.0, 3.0, 10.0], (n, 1))
    h0, h1 = rng.uniform(0, TWO_PI, n), rng.uniform(0, TWO_PI, n)
    w0, w1 = rng.uniform(0, 0.3, n) * (rng.random(n) < 0.7), rng.uniform(0, 0.3, n)
    r0, r1 = rng.uniform(0, 0.5, n) * (rng.random(n) < 0.5), rng.uniform(0, 0.5, n)
    radius = 1.0
    bound = _link_bound(radius, p0, h0, w0, r0, p1, h1, w1, r1)
    # an actual leg with headings in the intervals and ends in the disks
    a = h0 + rng.uniform(-1, 1, n) * w0
    b = h1 + rng.uniform(-1, 1, n) * w1
    ang0, ang1 = rng.uniform(0, TWO_PI, n), rng.uniform(0, TWO_PI, n)
    q0 = np.column_stack([p0 + (r0 * rng.random(n))[:, None] * np.column_stack(
        [np.cos(ang0), np.sin(ang0)]), a])
    q1 = np.column_stack([p1 + (r1 * rng.random(n))[:, None] * np.column_stack(
        [np.cos(ang1), np.sin(ang1)]), b])
    length = shortest_length(q0, q1, radius)
    assert np.all(length >= bound - 1e-9)
    # and at the centres with zero widths: the bound is non-trivial beyond the distance
    exact = _link_bound(radius, p0, h0, 0.0, 0.0, p1, h1, 0.0, 0.0)
    d = np.hypot(*(p1 - p0).T)
    assert np.all(shortest_length(np.column_stack([p0, h0]), np.column_stack([p1, h1]),
                                  radius) >= exact - 1e-9)
    assert np.mean(exact > d + 0.1) > 0.3
