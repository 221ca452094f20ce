"""Teams: every target once by exactly one vehicle, endurance held, objectives that differ."""

from __future__ import annotations

import itertools

import numpy as np
import pytest
from test_order import random_targets, recompute, reference

from dubtour import InvalidParameterError, Target, Vehicle, shortest_length, solve_team


def check(res, vehicles, targets):
    """Every target once, lengths recomputed, endurance met, totals consistent."""
    seen = sorted(i for r in res.routes for i in r.order)
    assert seen == list(range(len(targets)))
    assert len(res.routes) == len(vehicles)
    for r, v in zip(res.routes, vehicles, strict=True):
        assert r.radius == v.radius
        assert [targets[i] for i in r.order] == r.targets
        goal = v.start if v.goal is None else v.goal
        if r.order:
            assert r.length == pytest.approx(recompute(r, v.start, goal), rel=1e-9)
        else:
            assert r.length == pytest.approx(shortest_length(v.start, goal, v.radius), abs=1e-9)
        if v.endurance is not None:
            assert r.length <= v.endurance * (1 + 1e-9)
    assert res.length == pytest.approx(sum(r.length for r in res.routes))
    assert res.makespan == pytest.approx(max(res.times))


def brute_force(vehicles, targets, objective):
    """Every split of the targets, each route the exact sampled optimum (test_order's)."""
    best = np.inf
    m = len(vehicles)
    for split in itertools.product(range(m), repeat=len(targets)):
        lengths, times = [], []
        for v, veh in enumerate(vehicles):
            mine = [t for t, s in zip(targets, split, strict=True) if s == v]
            goal = veh.start if veh.goal is None else veh.goal
            if mine:
                length = reference(veh.start, goal, mine, veh.radius)
            else:
                length = float(shortest_length(veh.start, goal, veh.radius))
            if veh.endurance is not None and length > veh.endurance:
                break
            lengths.append(length)
            times.append(length / (veh.speed or 1.0))
        else:
            best = min(best, sum(lengths) if objective == "total" else max(times))
    return best


@pytest.mark.parametrize("objective", ["total", "makespan"])
def test_small_team_at_or_below_brute_force(objective):
    rng = np.random.default_rng(5)
    targets = [Target(*rng.uniform(-4, 4, 2), approach=float(rng.uniform(0, 0.5)))
               for _ in range(4)]
    vehicles = [Vehicle((-3.0, 0.0, 0.0), radius=1.0, name="a"),
                Vehicle((3.0, 1.0, np.pi), (3.0, -1.0, 0.0), radius=0.6, speed=1.5)]
    res = solve_team(vehicles, targets, objective=objective)
    check(res, vehicles, targets)
    ref = brute_force(vehicles, targets, objective)
    got = res.length if objective == "total" else res.makespan
    assert got <= ref * (1 + 1e-9)


def ring_case():
    targets = [Target(8 * np.cos(a), 8 * np.sin(a)) for a in np.arange(8) * np.pi / 4]
    vehicles = [Vehicle((0.0, 0.0, 0.0), radius=1.0, name="a"),
                Vehicle((0.0, 0.0, 0.0), radius=1.0, name="b")]
    return vehicles, targets


def test_min_sum_and_min_max_differ_where_they_should():
    # A ring of targets around a shared depot: one vehicle flying out, round and back is the
    # shortest total (about 2 r_ring + 2 pi r_ring); two vehicles, each out, round half of it
    # and back, fly more in all but nearly halve the longest mission.
    vehicles, targets = ring_case()
    total = solve_team(vehicles, targets, objective="total")
    span = solve_team(vehicles, targets, objective="makespan")
    check(total, vehicles, targets)
    check(span, vehicles, targets)
    assert sorted(len(r.order) for r in total.routes) == [0, 8]
    assert min(len(r.order) for r in span.routes) >= 1
    assert total.length < span.length
    assert span.makespan < 0.7 * total.makespan


def test_small_endurance_gets_fewer_targets():
    rng = np.random.default_rng(2)
    targets = [Target(*rng.uniform(-6, 6, 2)) for _ in range(8)]
    free = [Vehicle((0.0, 0.0, 0.0), radius=1.0, name="long"),
            Vehicle((0.0, 0.0, np.pi), radius=1.0, name="short")]
    even = solve_team(free, targets, objective="makespan")
    check(even, free, targets)
    limit = 0.5 * even.routes[1].length
    tight = [free[0], Vehicle((0.0, 0.0, np.pi), radius=1.0, endurance=limit, name="short")]
    res = solve_team(tight, targets, objective="makespan")
    check(res, tight, targets)
    assert len(res.routes[1].order) < len(res.routes[0].order)
    assert len(res.routes[1].order) < len(even.routes[1].order)


def test_more_vehicles_than_targets_is_fine():
    targets = [Target(3.0, 0.0), Target(-3.0, 1.0)]
    vehicles = [Vehicle((0.0, 0.0, 0.0), radius=1.0),
                Vehicle((0.0, 5.0, 0.0), (4.0, 5.0, 0.0), radius=1.0),
                Vehicle((0.0, -5.0, 0.0), radius=1.0)]
    res = solve_team(vehicles, targets)
    check(res, vehicles, targets)
    empty = [r for r in res.routes if not r.order]
    assert empty and all(len(r.legs) == 1 for r in empty)
    import json

    json.dumps(res.to_dict(), allow_nan=False)


def test_endurance_errors_name_the_vehicle_and_shortfall():
    targets = [Target(10.0, 0.0), Target(-10.0, 0.0)]
    with pytest.raises(InvalidParameterError, match=r"targets\[0\].*vehicles\[0\] \('a'\)"):
        solve_team([Vehicle((0, 0, 0), radius=1.0, endurance=5.0, name="a")], targets)
    with pytest.raises(InvalidParameterError, match=r"vehicles\[0\] \('a'\)\.endurance.*over"):
        solve_team([Vehicle((0, 0, 0), radius=1.0, endurance=30.0, name="a")], targets)
    with pytest.raises(InvalidParameterError, match=r"vehicles\[1\]\.endurance.*short"):
        solve_team([Vehicle((0, 0, 0), radius=1.0),
                    Vehicle((0, 0, 0), (50, 0, 0), radius=1.0, endurance=10.0)], targets)


def test_bad_input_names_the_field():
    t = [Target(1, 1), Target(2, 2)]
    v = [Vehicle((0, 0, 0), radius=1.0)]
    with pytest.raises(InvalidParameterError, match="objective"):
        solve_team(v, t, objective="fastest")
    with pytest.raises(InvalidParameterError, match=r"targets\[2\]"):
        solve_team(v, t + [Target(1, 1)])
    with pytest.raises(InvalidParameterError, match=r"vehicles\[0\]\.speed"):
        solve_team([Vehicle((0, 0, 0), radius=1.0, speed=-1.0)], t)
    with pytest.raises(InvalidParameterError, match="vehicles"):
        solve_team([], t)


@pytest.mark.parametrize("objective", ["total", "makespan"])
def test_tactical_targets_in_a_team(objective):
    # windows, fixed headings and segments, three vehicles with different radii and goals
    rng = np.random.default_rng(21)
    targets = random_targets(rng, 5)
    vehicles = [Vehicle((-3.0, -3.0, 0.5), radius=1.0, name="a"),
                Vehicle((3.0, 3.0, 4.0), (3.0, -3.0, 1.0), radius=0.7, speed=1.2, name="b"),
                Vehicle((0.0, 4.0, 3.0), radius=1.3, endurance=25.0, name="c")]
    res = solve_team(vehicles, targets, objective=objective)
    check(res, vehicles, targets)
    for route in res.routes:
        for t, a in zip(route.targets, route.headings, strict=True):
            if t.heading is not None:
                assert np.isclose(np.cos(a - t.heading), 1.0)
            if t.window is not None:
                lo, hi = t.window
                assert (a - lo) % (2 * np.pi) <= (hi - lo) % (2 * np.pi) + 1e-9
        if route.order:
            assert route.lower_bound is not None and route.lower_bound <= route.length
    got = res.length if objective == "total" else res.makespan
    assert got <= brute_force(vehicles, targets, objective) * (1 + 1e-9)


@pytest.mark.parametrize("seed", [300, 301, 302])
@pytest.mark.parametrize("objective", ["total", "makespan"])
def test_random_teams_at_or_below_brute_force(seed, objective):
    rng = np.random.default_rng(seed)
    targets = random_targets(rng, 5)
    vehicles = [Vehicle(tuple(rng.uniform(-3, 3, 2)) + (1.0,), radius=1.0),
                Vehicle(tuple(rng.uniform(-3, 3, 2)) + (2.0,), radius=0.6, speed=1.5)]
    res = solve_team(vehicles, targets, objective=objective, seed=seed)
    check(res, vehicles, targets)
    got = res.length if objective == "total" else res.makespan
    assert got <= brute_force(vehicles, targets, objective) * (1 + 1e-9)
    again = solve_team(vehicles, targets, objective=objective, seed=seed)
    assert again.length == res.length and again.assignment == res.assignment


def test_to_dict_is_json():
    import json

    vehicles, targets = ring_case()
    res = solve_team(vehicles, targets, objective="makespan")
    doc = json.loads(json.dumps(res.to_dict(), allow_nan=False))
    assert doc["makespan"] == pytest.approx(res.makespan)
    assert [v["name"] for v in doc["vehicles"]] == ["a", "b"]
    assert sorted(i for v in doc["vehicles"] for i in v["mission"]["order"]) == list(range(8))
