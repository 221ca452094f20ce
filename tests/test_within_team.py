"""Teams with disk targets (``Target(..., within=delta)`` in :func:`dubtour.solve_team`).

The checks are independent of the solver: every vehicle's flown path is sampled and measured
against each of its disks, the lengths are recomputed from the passes with nothing but
:func:`dubtour.shortest_length`, and on a tiny instance the team is compared with a brute
force over every split whose routes are a Held–Karp programme over dense boundary samples x
headings written here.
"""

from __future__ import annotations

import json

import numpy as np
import pytest
from click.testing import CliRunner

import dubtour
from dubtour import Target, Vehicle, solve_team

TWO_PI = 2.0 * np.pi


def flown_distance(route, t):
    """Closest approach of a route's flown path, sampled every 1/20,000 of its length, to t."""
    s = route.sample(max(route.length, 1e-9) / 20000)
    return float(np.min(np.hypot(s["x"] - t.x, s["y"] - t.y)))


def check_team(res, vehicles, targets):
    """Every target by exactly one vehicle, every disk entered by that vehicle's flown path,
    the lengths recomputed from the passes, endurance met, the totals consistent."""
    seen = sorted(i for r in res.routes for i in r.order)
    assert seen == list(range(len(targets)))
    assert res.assignment == [next(v for v, r in enumerate(res.routes) if i in r.order)
                              for i in range(len(targets))]
    for r, v in zip(res.routes, vehicles, strict=True):
        goal = np.asarray(v.start if v.goal is None else v.goal, float)
        start = np.asarray(v.start, float)
        assert r.radius == v.radius
        assert [targets[i] for i in r.order] == r.targets
        mine = sorted(r.order)
        assert r.passes.shape == (len(mine), 3)
        for k, i in enumerate(mine):
            t = targets[i]
            assert flown_distance(r, t) <= t.within + 1e-9, (i, t)
            assert np.hypot(r.passes[k, 0] - t.x, r.passes[k, 1] - t.y) <= t.within + 1e-9
        # the length is that of the legs between the passes (flight order), recomputed
        flight = r.passes[np.argsort(np.argsort(np.asarray(r.order)))] if mine else \
            np.zeros((0, 3))
        q0 = np.vstack([start[None], flight])
        q1 = np.vstack([flight, goal[None]])
        legs = float(np.sum(np.asarray(dubtour.shortest_length(q0, q1, v.radius), float)))
        assert r.length == pytest.approx(legs, rel=1e-12, abs=1e-12)
        if v.endurance is not None:
            assert r.length <= v.endurance * (1 + 1e-9)
        if r.lower_bound is not None:
            assert r.lower_bound <= r.length + 1e-12
    assert res.length == pytest.approx(sum(r.length for r in res.routes), rel=1e-12)
    assert res.makespan == pytest.approx(max(res.times), rel=1e-12)


def dense_nodes(t, positions, headings):
    """A disk's sampled passes: boundary points x uniform headings, (m, 3)."""
    phi = np.arange(positions) * TWO_PI / positions
    h = np.arange(headings) * TWO_PI / headings
    P, H = np.meshgrid(phi, h, indexing="ij")
    P, H = P.ravel(), H.ravel()
    return np.column_stack([t.x + t.within * np.cos(P), t.y + t.within * np.sin(P), H])


def best_per_subset(vehicle, targets, positions=24, headings=24):
    """For every subset of the targets (a bit mask), the shortest route of ``vehicle`` that
    passes each of them at a sampled node, in the best order: Held–Karp over (subset, last
    node). Every such route is feasible, so each value bounds that subset's optimum above."""
    n = len(targets)
    nodes = [dense_nodes(t, positions, headings) for t in targets]
    m = len(nodes[0])
    allq = np.concatenate(nodes)
    start = np.asarray(vehicle.start, float)
    goal = start if vehicle.goal is None else np.asarray(vehicle.goal, float)
    r = vehicle.radius
    link = np.asarray(dubtour.shortest_length(allq[:, None], allq[None], r), float)
    first = np.asarray(dubtour.shortest_length(start[None], allq, r), float).reshape(n, m)
    last = np.asarray(dubtour.shortest_length(allq, goal[None], r), float).reshape(n, m)
    link = link.reshape(n, m, n, m)
    dp = np.full((1 << n, n, m), np.inf)
    for i in range(n):
        dp[1 << i, i] = first[i]
    for mask in range(1, 1 << n):
        for i in range(n):
            if not mask >> i & 1 or not np.isfinite(dp[mask, i]).any():
                continue
            for j in range(n):
                if mask >> j & 1:
                    continue
                step = np.min(dp[mask, i][:, None] + link[i, :, j, :], axis=0)
                dp[mask | 1 << j, j] = np.minimum(dp[mask | 1 << j, j], step)
    best = np.full(1 << n, np.inf)
    best[0] = float(dubtour.shortest_length(start, goal, r))
    for mask in range(1, 1 << n):
        best[mask] = min(float(np.min(dp[mask, i] + last[i])) for i in range(n)
                         if mask >> i & 1)
    return best


def brute_force(vehicles, targets, objective):
    """The best split over every assignment of targets to vehicles, each route the dense
    reference above (two vehicles)."""
    a, b = (best_per_subset(v, targets) for v in vehicles)
    full = (1 << len(targets)) - 1
    out = np.inf
    for mask in range(1 << len(targets)):
        la, lb = a[mask], b[full ^ mask]
        ta, tb = la / (vehicles[0].speed or 1.0), lb / (vehicles[1].speed or 1.0)
        out = min(out, la + lb if objective == "total" else max(ta, tb))
    return out


def tiny_instance(seed, n):
    rng = np.random.default_rng(seed)
    targets = [Target(float(x), float(y), within=float(d)) for (x, y), d in
               zip(rng.uniform(-4, 4, (n, 2)), rng.uniform(0.3, 1.2, n), strict=True)]
    vehicles = [Vehicle((-4.0, 0.0, 0.0), radius=1.0, name="a"),
                Vehicle((4.0, 1.0, np.pi), (4.0, -1.0, 0.0), radius=0.7, speed=1.5)]
    return vehicles, targets


@pytest.mark.parametrize("seed,n,objective", [(1, 3, "total"), (2, 4, "total"),
                                              (3, 4, "makespan")])
def test_tiny_team_at_or_below_every_split_of_a_dense_reference(seed, n, objective):
    vehicles, targets = tiny_instance(seed, n)
    res = solve_team(vehicles, targets, objective=objective)
    check_team(res, vehicles, targets)
    ref = brute_force(vehicles, targets, objective)
    got = res.length if objective == "total" else res.makespan
    assert got <= ref * (1 + 1e-9), (got, ref)


def test_disks_and_points_mixed_in_a_team():
    rng = np.random.default_rng(8)
    targets = [Target(float(x), float(y), within=float(d) if k % 2 else 0.0,
                      window=(0.0, 2.0) if k == 3 else None)
               for k, ((x, y), d) in enumerate(zip(rng.uniform(0, 10, (7, 2)),
                                                    rng.uniform(0.2, 1.0, 7), strict=True))]
    vehicles = [Vehicle((0.0, 0.0, 0.0), radius=1.0), Vehicle((10.0, 10.0, np.pi), radius=0.8),
                Vehicle((10.0, 0.0, 1.5), radius=1.2)]
    res = solve_team(vehicles, targets, objective="makespan")
    check_team(res, vehicles, targets)
    for r in res.routes:  # a point target's pass is the target with its heading
        for k, i in enumerate(sorted(r.order)):
            if targets[i].within == 0:
                assert tuple(r.passes[k, :2]) == (targets[i].x, targets[i].y)
    json.dumps(res.to_dict(), allow_nan=False)


def test_endurance_counts_the_disk():
    # The centre is out of reach (2 x hypot(10, 3) = 20.9 > 20.5 there and back to (20, 0)),
    # the disk is not: the straight line through it, length 20, is the route.
    target = Target(10.0, 3.0, within=3.0)
    vehicles = [Vehicle((0.0, 0.0, 0.0), (20.0, 0.0, 0.0), radius=1.0, endurance=20.5)]
    res = solve_team(vehicles, [target])
    check_team(res, vehicles, [target])
    assert res.length == pytest.approx(20.0, abs=1e-9)
    # out of reach even of the disk: the floor names the shortfall
    far = [Vehicle((0.0, 0.0, 0.0), (20.0, 0.0, 0.0), radius=1.0, endurance=21.0)]
    with pytest.raises(dubtour.InvalidParameterError, match=r"targets\[0\]: out of every"):
        solve_team(far, [Target(10.0, 8.0, within=1.0)])


def test_overlapping_disks_and_a_disk_round_a_start():
    targets = [Target(0.5, 0.0, within=1.0), Target(5.0, 0.0, within=1.0),
               Target(5.5, 0.5, within=1.0), Target(12.0, 3.0, within=0.5)]
    vehicles = [Vehicle((0.0, 0.0, 0.0), (8.0, 0.0, 0.0), radius=1.0),
                Vehicle((14.0, 3.0, np.pi), radius=1.0)]
    res = solve_team(vehicles, targets)
    check_team(res, vehicles, targets)
    # vehicle 0 flies its straight line (8, the distance to its goal, so no route of it is
    # shorter): that line passes the start's disk where it begins and the two overlapping
    # disks on the way. Disk 3 costs vehicle 0 a detour of more than 2 x 4.7 (out to within
    # 0.5 of (12, 3) from the line and back), vehicle 1 less than that (its loop).
    assert res.assignment == [0, 0, 0, 1]
    assert res.routes[0].length == pytest.approx(8.0, abs=1e-9)
    assert res.routes[1].length < 9.4


TEAM = """\
[origin]
lat = 47.37
lon = 8.54

[[vehicle]]
name = "alpha"
radius = "100 m"
speed = "20 m/s"
altitude = "100 m"
start = { x = "0 m", y = "0 m", heading = "0 deg" }

[[vehicle]]
name = "bravo"
radius = "80 m"
speed = "25 m/s"
altitude = "120 m"
start = { x = "2000 m", y = "0 m", heading = "180 deg" }

[[targets]]
name = "west"
x = "300 m"
y = "200 m"
within = "150 m"

[[targets]]
name = "west2"
x = "500 m"
y = "-300 m"
within = "100 m"

[[targets]]
name = "east"
x = "1700 m"
y = "200 m"

[[targets]]
name = "east2"
x = "1800 m"
y = "-250 m"
within = "0.2 km"
"""


def test_team_mission_file_with_disks_exports_one_route_per_vehicle(tmp_path):
    from dubtour.cli import main
    from dubtour.mission_file import load_mission

    path = tmp_path / "mission.toml"
    path.write_text(TEAM)
    spec = load_mission(path)
    team = spec.solve()
    members = [Vehicle(v.start, v.goal, radius=v.vehicle.radius) for v in spec.vehicles]
    check_team(team, members, spec.targets)
    out = tmp_path / "out"
    result = CliRunner().invoke(main, ["plan", str(path), "--out", str(out)])
    assert result.exit_code == 0, result.output
    names = {p.name for p in out.iterdir()}
    for vehicle in ("alpha", "bravo"):
        for suffix in (".plan", ".csv", ".json"):
            assert f"mission-{vehicle}{suffix}" in names
    # each vehicle's summary: its own targets, each disk's waypoint its pass point
    seen = []
    for v, name in enumerate(("alpha", "bravo")):
        doc = json.loads((out / f"mission-{name}.json").read_text())
        seen += doc["order"]
        route = team.routes[v]
        assert doc["order"] == list(route.order)
        for row, i in zip(doc["per_target"], doc["order"], strict=True):
            t = spec.targets[i]
            assert row["name"] == t.name and row["within_m"] == pytest.approx(t.within)
            pas = route.passes[sorted(route.order).index(i)]
            assert (row["pass_x_m"], row["pass_y_m"]) == pytest.approx(tuple(pas[:2]))
            assert np.hypot(row["pass_x_m"] - t.x, row["pass_y_m"] - t.y) <= t.within + 1e-6
    assert sorted(seen) == [0, 1, 2, 3]
    features = json.loads((out / "mission.geojson").read_text())["features"]
    tracks = [f for f in features if f["properties"]["kind"] == "track"]
    assert sorted(f["properties"]["vehicle"] for f in tracks) == ["alpha", "bravo"]


def test_brute_force_reference_is_a_real_upper_bound():
    # the reference itself, checked once against a tour flown through its own best nodes: a
    # single disk, one vehicle, is the best of all boundary x heading pairs
    t = Target(3.0, 1.0, within=0.5)
    v = Vehicle((0.0, 0.0, 0.0), (6.0, 0.0, 0.0), radius=1.0)
    best = best_per_subset(v, [t], 24, 24)
    nodes = dense_nodes(t, 24, 24)
    direct = np.asarray(dubtour.shortest_length(np.asarray(v.start, float)[None], nodes, 1.0))
    back = np.asarray(dubtour.shortest_length(nodes, np.asarray(v.goal, float)[None], 1.0))
    assert best[1] == pytest.approx(float(np.min(direct + back)), rel=1e-12)
    assert best[0] == pytest.approx(6.0)
