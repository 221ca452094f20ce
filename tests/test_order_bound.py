"""Certified lower bounds: below every tour, for a fixed order and over all orders."""

from __future__ import annotations

import numpy as np
import pytest
from test_order import TWO_PI, ends, random_targets, reference

from dubtour import InvalidParameterError, Target, shortest_length, solve_mission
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



def perturbed(headings, flown, rng, sigma: float) -> np.ndarray:
    """``headings`` moved by N(0, sigma) each, kept in each target's allowed headings."""
    alpha = np.asarray(headings) + rng.normal(0, sigma, len(flown))
    for i, t in enumerate(flown):
        if t.heading is not None:
            alpha[i] = t.heading
        elif t.window is not None:
            lo, hi = t.window
            alpha[i] = lo + np.clip((alpha[i] - lo) % TWO_PI, 0, (hi - lo) % TWO_PI)
    return alpha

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
        alpha = perturbed(res.headings, flown, rng, 0.02)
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
    from dubtour.order import EXACT_OPEN_TARGETS, EXACT_TARGETS

    rng = np.random.default_rng(4)
    for start, n in (((0, 0, 0), EXACT_OPEN_TARGETS + 1), (None, EXACT_TARGETS + 1)):
        targets = random_targets(rng, n, kinds=False)
        res = solve_mission(start, None, targets, 1.0, order="optimize")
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


# --- dense instances: targets ~2 r apart, where the interval links matter ----------------


def dense_targets(rng, n, kinds=True):
    """n targets in a square of side 2 r sqrt(n) (about 2 r apart); with ``kinds``, short
    segments (look-ahead ones too: depart < 0), windows and fixed headings among them."""
    side = 2.0 * np.sqrt(n)
    out = []
    for i in range(n):
        x, y = (float(v) for v in rng.uniform(0, side, 2))
        la = float(rng.uniform(0, 0.4)) if kinds else 0.0
        lb = float(rng.uniform(-la if i % 3 == 0 else 0.0, 0.4)) if kinds else 0.0
        kind = i % 4 if kinds else 0
        if kind == 1:
            lo = float(rng.uniform(0, TWO_PI))
            out.append(Target(x, y, approach=la, depart=lb, window=(lo, lo + 2.0)))
        elif kind == 2:
            out.append(Target(x, y, approach=la, heading=float(rng.uniform(0, TWO_PI))))
        else:
            out.append(Target(x, y, approach=la, depart=lb))
    return out


def sampled_chain(start, goal, flown, m=48, radius=1.0) -> float:
    """The shortest tour through ``flown`` in this order over m sampled headings per target
    (a layered programme written here; closed when start is None): a length some tour
    reaches, so no lower bound may exceed it."""
    heads = []
    for t in flown:
        if t.heading is not None:
            heads.append(np.array([t.heading]))
        elif t.window is not None:
            lo, hi = t.window
            heads.append(lo + np.linspace(0.0, (hi - lo) % TWO_PI, m))
        else:
            heads.append(np.arange(m) * TWO_PI / m)
    states = [ends(t, h) for t, h in zip(flown, heads, strict=True)]
    seg = sum(t.approach + t.depart for t in flown)

    def leg(i, j):
        return shortest_length(states[i][1][:, None], states[j][0][None], radius)

    n = len(flown)
    if start is None:
        cost = np.where(np.eye(len(heads[0]), dtype=bool), 0.0, np.inf)
        for i in range(n - 1):
            cost = np.min(cost[:, :, None] + leg(i, i + 1)[None], axis=1)
        total = np.min(cost[:, :, None] + leg(n - 1, 0)[None], axis=1)
        return float(np.min(np.diagonal(total))) + seg
    cost = shortest_length(np.asarray(start, float)[None], states[0][0], radius)
    for i in range(n - 1):
        cost = np.min(cost[:, None] + leg(i, i + 1), axis=0)
    cost = cost + shortest_length(states[-1][1], np.asarray(goal, float)[None], radius)
    return float(np.min(cost)) + seg


@pytest.mark.parametrize("seed", range(3))
@pytest.mark.parametrize("closed", [False, True])
@pytest.mark.parametrize("kinds", [False, True])
def test_dense_fixed_order_bound_below_every_tour(seed, closed, kinds):
    rng = np.random.default_rng(500 + seed)
    flown = dense_targets(rng, 7, kinds)
    start, goal = (None, None) if closed else ((0.0, 0.0, 0.5), (3.0, 1.0, 2.0))
    res = solve_mission(start, goal, flown, 1.0)
    bound = res.lower_bound
    assert bound is not None and bound <= res.length
    assert bound <= sampled_chain(start, goal, flown)
    old = fixed_order_bound(start, goal, flown, 1.0, interval_links=False)
    assert bound >= old  # the largest of both bounds, link by link
    lows = [tour_length(start, goal, flown, random_headings(rng, flown)) for _ in range(300)]
    assert min(lows) >= bound
    for _ in range(200):  # near the tour found: where a loose link would show
        alpha = perturbed(res.headings, flown, rng, 0.01)
        assert tour_length(start, goal, flown, alpha) >= bound


def test_dense_point_targets_gap_closes():
    # free-heading points ~2 r apart: the floors leave a gap of tens of per cent, the
    # interval links a few (measured against the tour the solver finds)
    rng = np.random.default_rng(77)
    gaps_old, gaps_new = [], []
    for _ in range(3):
        flown = dense_targets(rng, 8, kinds=False)
        res = solve_mission((0.0, 0.0, 0.0), (0.0, 0.0, np.pi), flown, 1.0)
        old = fixed_order_bound((0.0, 0.0, 0.0), (0.0, 0.0, np.pi), flown, 1.0,
                                interval_links=False)
        gaps_old.append(1 - old / res.length)
        gaps_new.append(1 - res.lower_bound / res.length)
    assert max(gaps_new) < 0.5 * min(gaps_old)


@pytest.mark.parametrize("closed", [False, True])
def test_dense_free_order_bound_below_every_order(closed):
    rng = np.random.default_rng(31)
    targets = dense_targets(rng, 5)
    start, goal = (None, None) if closed else ((0.0, 0.0, 0.0), (1.0, 0.0, 0.0))
    res = solve_mission(start, goal, targets, 1.0, order="optimize")
    bound = free_order_bound(start, goal, targets, 1.0)
    assert res.lower_bound == bound <= res.length
    assert bound <= reference(start, goal, targets, 1.0)
    assert bound >= free_order_bound(start, goal, targets, 1.0, interval_links=False)
    for _ in range(200):
        perm = rng.permutation(len(targets))
        flown = [targets[i] for i in perm]
        assert tour_length(start, goal, flown, random_headings(rng, flown)) >= bound


@pytest.mark.parametrize("seed", range(8))
def test_look_ahead_segments(seed):
    # depart < 0: the exit is before the target point, which the path then never passes; the
    # interval problem from the point would overstate the leg, so those links keep the floors
    rng = np.random.default_rng(900 + seed)
    flown = []
    for _ in range(5):
        x, y = (float(v) for v in rng.uniform(-2.5, 2.5, 2))
        la = float(rng.uniform(0.3, 1.0))
        flown.append(Target(x, y, approach=la, depart=-float(rng.uniform(0.2, 1.0)) * la))
    start, goal = (0.0, 0.0, 0.0), (1.0, 1.0, 2.0)
    res = solve_mission(start, goal, flown, 1.0)
    assert res.lower_bound <= res.length
    assert res.lower_bound <= sampled_chain(start, goal, flown)


def test_far_from_the_origin():
    # coordinates of 1e4 r: the rounding margins grow with the extent; still below every tour
    rng = np.random.default_rng(61)
    near = dense_targets(rng, 6, kinds=False)
    off = np.array([1e4, -1e4])
    flown = [Target(t.x + off[0], t.y + off[1]) for t in near]
    start, goal = (off[0], off[1], 0.3), (off[0] + 2.0, off[1], 1.0)
    bound = fixed_order_bound(start, goal, flown, 1.0)
    assert bound <= sampled_chain(start, goal, flown)
    near_bound = fixed_order_bound((0.0, 0.0, 0.3), (2.0, 0.0, 1.0), near, 1.0)
    # less the margins (1e-7 sqrt(r extent) a link): within 1e-5 relative here
    assert near_bound - 1e-5 * near_bound <= bound <= near_bound


@pytest.mark.parametrize("order", ["given", "optimize"])
def test_bound_false_skips_only_the_bound(order):
    rng = np.random.default_rng(11)
    targets = random_targets(rng, 5, kinds=True)
    with_it = solve_mission((0, 0, 0), None, targets, 1.0, order=order)
    without = solve_mission((0, 0, 0), None, targets, 1.0, order=order, bound=False)
    assert with_it.lower_bound is not None and with_it.lower_bound <= with_it.length
    assert without.lower_bound is None and without.gap is None
    assert without.length == with_it.length and without.order == with_it.order
    with pytest.raises(InvalidParameterError, match="bound"):
        solve_mission((0, 0, 0), None, targets, 1.0, bound="no")
