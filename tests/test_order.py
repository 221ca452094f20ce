"""Order search: never above an independent exact search over orders and sampled headings.

The reference here is written from scratch and does not call dubtour.order: a Held–Karp
programme over (set of targets visited, last target, its heading) with 32 sampled headings per
free target (a 32-point grid over a window, the one heading of a fixed target), for open tours,
tours back to the start and closed tours without depot.
"""

from __future__ import annotations

import itertools

import numpy as np
import pytest

from dubtour import InvalidParameterError, Target, shortest_length, solve_mission
from dubtour.order import exact_search

K = 32
TWO_PI = 2 * np.pi


def samples(t: Target, k: int = K) -> np.ndarray:
    if t.heading is not None:
        return np.array([t.heading % TWO_PI])
    if t.window is not None:
        lo, hi = t.window
        return (lo + np.linspace(0.0, (hi - lo) % TWO_PI, k)) % TWO_PI
    return np.arange(k) * TWO_PI / k


def ends(t: Target, a: np.ndarray):
    u = np.stack([np.cos(a), np.sin(a)], axis=-1)
    entry = np.column_stack([np.array([t.x, t.y]) - t.approach * u, a])
    exit_ = np.column_stack([np.array([t.x, t.y]) + t.depart * u, a])
    return entry, exit_


def reference(start, goal, targets, radius, k: int = K) -> float:
    """Held–Karp over (visited set, last target, heading index); closed when start is None."""
    n = len(targets)
    heads = [samples(t, k) for t in targets]
    entry, exit_ = zip(*(ends(t, h) for t, h in zip(targets, heads, strict=True)), strict=True)
    link = {(i, j): shortest_length(exit_[i][:, None], entry[j][None], radius)
            for i in range(n) for j in range(n) if i != j}
    fixed = sum(t.approach + t.depart for t in targets)
    if start is None and n == 1:
        return float(np.min(shortest_length(exit_[0], entry[0], radius))) + fixed
    if start is None:
        # a cycle: begin at target 0 with each of its headings in turn
        best = np.inf
        for s in range(len(heads[0])):
            cost = {(1, 0): np.full(len(heads[0]), np.inf)}
            cost[(1, 0)][s] = 0.0
            best = min(best, _held_karp(cost, link, n, lambda i, s=s: link[(i, 0)][:, s],
                                        first=1))
        return best + fixed
    cost = {(1 << i, i): shortest_length(np.asarray(start, float)[None], entry[i], radius)
            for i in range(n)}
    g = np.asarray(goal, float)
    return _held_karp(cost, link, n, lambda i: shortest_length(exit_[i], g[None], radius),
                      first=0) + fixed


def _held_karp(cost, link, n, close, first):
    full = (1 << n) - 1
    for size in range(1, n):
        for subset in itertools.combinations(range(first, n), size - first if first else size):
            mask = sum(1 << i for i in subset) | (1 if first else 0)
            members = list(subset) + ([0] if first else [])
            for last in members:
                c = cost.get((mask, last))
                if c is None:
                    continue
                for j in range(n):
                    if mask >> j & 1:
                        continue
                    new = np.min(c[:, None] + link[(last, j)], axis=0)
                    key = (mask | 1 << j, j)
                    cost[key] = new if key not in cost else np.minimum(cost[key], new)
    return min(float(np.min(cost[(full, i)] + close(i))) for i in range(n)
               if (full, i) in cost and (not first or i != 0 or n == 1))


def recompute(result, start, goal) -> float:
    """The length from the result's own headings, legs recomputed from scratch."""
    flown = result.targets
    states = []
    for t, a in zip(flown, result.headings, strict=True):
        e, x = ends(t, np.array([a]))
        states.append((e[0], x[0]))
    if start is None:
        first = states[0][0]
        path = [first] + [s for pair in states for s in pair] + [first]
    else:
        path = [np.asarray(start, float)] + [s for pair in states for s in pair] + \
            [np.asarray(goal if goal is not None else start, float)]
    legs = sum(shortest_length(path[2 * i], path[2 * i + 1], result.radius)
               for i in range(len(path) // 2))
    return float(legs + sum(t.approach + t.depart for t in flown))


def random_targets(rng, n, kinds=True):
    out = []
    for i in range(n):
        x, y = rng.uniform(-3, 3, 2)
        la, lb = (float(v) for v in rng.uniform(0, 0.8, 2)) if kinds else (0.0, 0.0)
        kind = i % 4 if kinds else 0
        if kind == 1:
            lo = float(rng.uniform(0, TWO_PI))
            out.append(Target(x, y, approach=la, depart=lb, window=(lo, lo + 1.5)))
        elif kind == 2:
            out.append(Target(x, y, approach=la, heading=float(rng.uniform(0, TWO_PI))))
        else:
            out.append(Target(x, y, approach=la, depart=lb))
    return out


CASES = [
    # (seed, n, start, goal)
    (0, 5, (0.0, 0.0, 0.0), (4.0, 0.0, 0.0)),
    (1, 6, (0.0, -4.0, 1.0), None),
    (2, 5, None, None),
    (3, 7, (1.0, 1.0, 2.0), (-1.0, 2.0, 0.5)),
    (4, 4, None, None),
]


@pytest.mark.parametrize("seed,n,start,goal", CASES)
def test_at_or_below_the_exact_sampled_optimum(seed, n, start, goal):
    rng = np.random.default_rng(seed)
    targets = random_targets(rng, n)
    res = solve_mission(start, goal, targets, 1.0, order="optimize", seed=seed)
    assert sorted(res.order) == list(range(n))
    assert [targets[i] for i in res.order] == res.targets
    ref = reference(start, goal if start is None or goal is not None else start, targets, 1.0)
    assert res.length <= ref + 1e-9 * ref
    assert res.length == pytest.approx(recompute(res, start, goal), rel=1e-9, abs=1e-9)
    for t, a in zip(res.targets, res.headings, strict=True):
        if t.heading is not None:
            assert np.isclose(np.cos(a - t.heading), 1.0)
        if t.window is not None:
            lo, hi = t.window
            assert (a - lo) % TWO_PI <= (hi - lo) % TWO_PI + 1e-9
    # certified over all orders and headings, so below the sampled optimum too
    assert res.lower_bound is not None and res.lower_bound <= ref
    assert res.gap == pytest.approx((res.length - res.lower_bound) / res.length)


def same(p, q) -> bool:
    p, q = np.asarray(p, float), np.asarray(q, float)
    return bool(np.allclose(p[:2], q[:2], atol=1e-7) and np.cos(p[2] - q[2]) > 1 - 1e-12)


def test_legs_join_the_constraint_segments():
    rng = np.random.default_rng(7)
    targets = random_targets(rng, 5)
    for start, goal in [((0.0, 0.0, 0.0), None), (None, None)]:
        res = solve_mission(start, goal, targets, 1.0, order="optimize")
        assert len(res.legs) == len(targets) + 1
        for i, (a, b) in enumerate(res.segments):
            assert same(res.legs[i].end, a)
            assert same(res.legs[i + 1].start, b)
        if start is None:
            assert res.legs[0].length == 0.0
            assert np.allclose(res.start, res.goal)


def test_given_order_reports_the_identity_and_closes_tours():
    targets = [Target(2, 0), Target(2, 3, approach=0.5), Target(-1, 2)]
    res = solve_mission((0, 0, 0), None, targets, 1.0)
    assert res.order == (0, 1, 2)
    assert np.allclose(res.goal, res.start)
    closed = solve_mission(None, None, targets, 1.0)
    assert closed.order == (0, 1, 2)
    assert closed.length == pytest.approx(recompute(closed, None, None), rel=1e-9)
    assert closed.length <= reference(None, None, targets, 1.0) + 1e-9


def test_one_target_closed_and_open():
    t = Target(1.0, 1.0, approach=1.0)
    closed = solve_mission(None, None, [t], 1.0, order="optimize")
    assert closed.length == pytest.approx(reference(None, None, [t], 1.0), rel=1e-9)
    open_ = solve_mission((0, 0, 0), (3, 0, 0), [t], 1.0, order="optimize")
    assert open_.order == (0,)
    assert open_.length <= reference((0, 0, 0), (3, 0, 0), [t], 1.0) + 1e-9


def test_more_targets_is_deterministic_and_a_permutation():
    rng = np.random.default_rng(11)
    targets = random_targets(rng, 12, kinds=False)
    a = solve_mission((0, 0, 0), None, targets, 1.0, order="optimize", seed=3)
    b = solve_mission((0, 0, 0), None, targets, 1.0, order="optimize", seed=3)
    assert a.order == b.order and a.length == b.length
    assert sorted(a.order) == list(range(12))
    given = solve_mission((0, 0, 0), None, targets, 1.0)
    assert a.length <= given.length + 1e-9
    assert a.length == pytest.approx(recompute(a, (0, 0, 0), None), rel=1e-9)


def test_bad_input_names_the_field():
    t = [Target(1, 1), Target(2, 2)]
    with pytest.raises(InvalidParameterError, match="order"):
        solve_mission((0, 0, 0), None, t, 1.0, order="best")
    with pytest.raises(InvalidParameterError, match="start"):
        solve_mission(None, (0, 0, 0), t, 1.0)
    with pytest.raises(InvalidParameterError, match="seed"):
        solve_mission((0, 0, 0), None, t, 1.0, order="optimize", seed=-1)
    with pytest.raises(InvalidParameterError, match="time_limit"):
        solve_mission((0, 0, 0), None, t, 1.0, order="optimize", time_limit=0)
    with pytest.raises(InvalidParameterError, match=r"targets\[2\].*targets\[0\]"):
        solve_mission((0, 0, 0), None, t + [Target(1, 1)], 1.0, order="optimize")


def test_unreachable_target_is_named():
    # CCC words exist only within 4 r: the far target cannot be reached with them
    targets = [Target(1.0, 0.5), Target(30.0, 0.0, window=(0.0, 1.0)), Target(0.5, -1.0)]
    with pytest.raises(InvalidParameterError, match=r"targets\[1\].*window"):
        solve_mission((0, 0, 0), None, targets, 1.0, words="ccc", order="optimize")


def wide_random_case(seed):
    rng = np.random.default_rng(1000 + seed)
    n = int(rng.integers(2, 7))
    out = []
    for _ in range(n):
        x, y = rng.uniform(-2.5, 2.5, 2) * rng.choice([0.5, 1.0, 2.0])
        la = float(rng.uniform(0, 1.0)) * (rng.random() < 0.6)
        lb = float(rng.uniform(-la, 1.0)) * (rng.random() < 0.6)  # look-ahead: lb < 0
        kind = rng.integers(0, 4)
        if kind == 1:
            lo = float(rng.uniform(-np.pi, np.pi))
            out.append(Target(x, y, approach=la, depart=lb,
                              window=(lo, lo + float(rng.uniform(0.2, 4.0)))))
        elif kind == 2:
            out.append(Target(x, y, approach=la, depart=lb,
                              heading=float(rng.uniform(-np.pi, np.pi))))
        else:
            out.append(Target(x, y, approach=la, depart=lb))
    shape = rng.integers(0, 3)
    start = None if shape == 2 else tuple(rng.uniform(-3, 3, 2)) + (float(rng.uniform(0, 6)),)
    goal = None if shape != 0 else tuple(rng.uniform(-3, 3, 2)) + (float(rng.uniform(0, 6)),)
    radius = float(rng.choice([0.5, 1.0, 1.5]))
    return out, start, goal, radius


@pytest.mark.parametrize("seed", range(12))
def test_wide_random_instances(seed):
    """Two to six targets, look-ahead segments, windows, fixed headings, three radii, open,
    back-to-start and closed: at or below the reference, recomputed, bounded below."""
    targets, start, goal, radius = wide_random_case(seed)
    res = solve_mission(start, goal, targets, radius, order="optimize", seed=seed)
    assert sorted(res.order) == list(range(len(targets)))
    back = goal if start is None or goal is not None else start
    ref = reference(start, back, targets, radius)
    assert res.length <= ref + 1e-9 * ref
    assert res.length == pytest.approx(recompute(res, start, goal), rel=1e-9, abs=1e-9)
    assert res.lower_bound is not None and res.lower_bound <= res.length


@pytest.mark.parametrize("seed,n,closed", [(0, 9, False), (1, 10, True), (2, 11, False)])
def test_lkh_path_near_the_exact_sampled_optimum(seed, n, closed):
    # beyond the exhaustive size the order comes from LKH-3 (9 and 10 targets: only closed
    # tours; with a depot Held–Karp): within 0.5 % of the exact optimum over orders x 32
    # headings (the target; on these it is below it), and a bound where it is exact
    rng = np.random.default_rng(500 + seed)
    targets = random_targets(rng, n)
    start = None if closed else (0.0, 0.0, 0.0)
    res = solve_mission(start, None, targets, 1.0, order="optimize", seed=seed)
    assert sorted(res.order) == list(range(n))
    assert res.length <= 1.005 * reference(start, start, targets, 1.0)
    if exact_search(n, closed):
        assert res.lower_bound is not None and res.lower_bound <= res.length
    else:
        assert res.lower_bound is None


@pytest.mark.parametrize("seed", range(4))
def test_dense_targets_at_or_below_the_finer_sampled_optimum(seed):
    # 8 free targets about 2 r apart (uniform in a square of side 2 r sqrt(8)): close targets
    # are where coarse heading samples misprice the legs and choose a wrong order
    rng = np.random.default_rng(100 + seed)
    targets = [Target(*rng.uniform(0.0, 2.0 * np.sqrt(8.0), 2)) for _ in range(8)]
    start, goal = (0.0, 0.0, 0.0), (0.0, 0.0, np.pi)
    result = solve_mission(start, goal, targets, 1.0, order="optimize")
    assert result.length <= reference(start, goal, targets, 1.0, k=64) + 1e-9
    assert abs(result.length - recompute(result, start, goal)) <= 1e-9 * result.length


def test_a_time_limit_still_gives_a_checked_tour():
    # anytime: a short limit cuts the search, never the answer's validity
    rng = np.random.default_rng(9)
    targets = random_targets(rng, 30, kinds=True)
    start = (0.0, 0.0, 0.0)
    res = solve_mission(start, None, targets, 1.0, order="optimize", time_limit=0.2)
    assert sorted(res.order) == list(range(30))
    assert res.length == pytest.approx(recompute(res, start, None), rel=1e-9)
