"""The first-touch lower bound for disk targets (dubtour.bound_disks) against references.

Every value must be at or below every tour: below the solver's length and below the dense
boundary-sampling reference of test_within (both tours, so at or above the optimum), and at
or below the exact optimum where it is known (straight lines through disks). It must also be
tight: within the refinement's gap of a known optimum, and above the old widened bound.
"""

from __future__ import annotations

import itertools

import numpy as np
import pytest
from test_within import random_instance, reference

from dubtour import Target, solve_mission
from dubtour.bound import fixed_order_bound
from dubtour.bound_disks import (
    REFINE_GAP,
    _seven,
    applies,
    disk_bound,
    disk_order_bound,
    free_disk_bound,
)
from dubtour.dubins import shortest_length
from dubtour.order import free_order_bound

TWO_PI = 2.0 * np.pi


def test_below_the_solver_and_the_dense_reference_on_random_instances():
    rng = np.random.default_rng(23)
    for case in range(10):
        start, goal, targets = random_instance(rng, 1 + case % 4)
        if case % 3 == 2:  # a window and a fixed heading among the disks
            t = targets[0]
            targets[0] = Target(t.x, t.y, within=t.within, window=(1.0, 2.5))
        if case % 5 == 4:
            targets.append(Target(3.0, -1.0, heading=np.pi / 3))
        res = solve_mission(start, goal, targets, 1.0, bound=False)
        ref = reference(start, goal, targets, 1.0)
        upper = min(res.length, ref)
        # given a looser tour (the bound stops below the tour it is given, which would hide
        # a bound above the optimum)
        lb = disk_order_bound(start, goal, targets, 1.0, 1.3 * upper, rounds=12,
                              time_limit=60.0)
        assert lb is not None and lb <= upper + 1e-12, (case, lb, upper)


@pytest.mark.parametrize("case", ["chord", "start_inside", "overlap", "goal_inside", "big"])
def test_at_most_and_close_to_a_known_optimum(case):
    """Tours whose optimum is the straight line from start to goal (every disk meets it):
    the bound is at most that length and within the refinement gap of it. These need the
    copies: the start, the goal or the previous cell already in the next disk."""
    start, goal = (0.0, 0.0, 0.0), (10.0, 0.0, 0.0)
    targets = {
        "chord": [Target(3, 0.8, within=1.0), Target(6, -0.9, within=1.0),
                  Target(8, 0.4, within=0.5)],
        "start_inside": [Target(0.3, 0.2, within=1.0), Target(5, 0.3, within=0.5)],
        "overlap": [Target(4, 0.5, within=1.0), Target(4.5, 0.8, within=1.0),
                    Target(4.2, 1.2, within=1.5)],
        "goal_inside": [Target(5, -0.2, within=0.5), Target(9.8, 0.5, within=1.0)],
        "big": [Target(5, 1.5, within=2.0)],
    }[case]
    lb = disk_order_bound(start, goal, targets, 1.0, upper=12.0, rounds=30, time_limit=60.0)
    assert lb <= 10.0
    # within 4 % after 30 rounds (the refinement goes on to REFINE_GAP given time), well
    # above the widened interval bound
    assert lb >= 9.6
    assert lb > fixed_order_bound(start, goal, targets, 1.0) + 0.1


def test_the_start_inside_the_first_disk_needs_its_copy():
    """Start inside disk 1, heading away from disk 2: the first touch of disk 1 never comes
    (the tour is in it from the start); the optimum is the tour to disk 2 alone."""
    start, goal = (0.0, 0.0, np.pi), (8.0, 0.0, 0.0)
    ts = [Target(0.5, 0.0, within=1.0), Target(4.0, 2.0, within=0.5)]
    alone = solve_mission(start, goal, ts[1:], 1.0)
    lb = disk_order_bound(start, goal, ts, 1.0, upper=1.2 * alone.length, rounds=40,
                          time_limit=60.0)
    assert lb <= alone.length + 1e-12
    assert lb >= alone.length * 0.99
    lb = disk_order_bound(start, goal, ts, 1.0, upper=alone.length)
    assert alone.length * (1.0 - REFINE_GAP) - 1e-9 <= lb <= alone.length


def test_tighter_than_the_widened_interval_bound():
    rng = np.random.default_rng(0)
    xy = np.column_stack([rng.uniform(0, 16, 5), rng.uniform(0, 10, 5)])
    for delta in (0.25, 1.0):
        ts = [Target(float(x), float(y), within=delta) for x, y in xy]
        res = solve_mission((0, 0, 0), None, ts, 1.0)
        old = fixed_order_bound((0, 0, 0), (0, 0, 0), ts, 1.0)
        assert res.lower_bound <= res.length
        assert res.lower_bound > old
        assert res.gap <= 0.01, (delta, res.gap)


def test_solve_mission_reports_the_larger_bound_and_skips_it_on_request():
    ts = [Target(4, 1, within=0.5), Target(8, -1, within=0.5)]
    res = solve_mission((0, 0, 0), (12, 0, 0), ts, 1.0)
    assert res.lower_bound == disk_bound((0, 0, 0), (12, 0, 0), ts, 1.0, res.length)
    assert res.lower_bound <= res.length and res.gap < 0.01
    assert solve_mission((0, 0, 0), (12, 0, 0), ts, 1.0, bound=False).lower_bound is None


def test_where_it_does_not_apply():
    seg = [Target(4, 1, within=0.5), Target(8, -1, approach=0.5)]
    assert not applies((0, 0, 0), seg)
    assert disk_order_bound((0, 0, 0), (12, 0, 0), seg, 1.0, upper=20.0) is None
    # the widened interval bound is still reported there, and for closed tours
    assert disk_bound((0, 0, 0), (12, 0, 0), seg, 1.0, 20.0) == fixed_order_bound(
        (0, 0, 0), (12, 0, 0), seg, 1.0)
    assert not applies(None, [Target(4, 1, within=0.5)])


def test_seven_half_disks_cover_a_disk():
    rng = np.random.default_rng(1)
    p = rng.uniform(-1, 1, (100_000, 2))
    p = p[np.hypot(*p.T) <= 1.0]
    a = np.linspace(0.0, TWO_PI, 20_001)
    p = 3.0 * np.vstack([p, np.column_stack([np.cos(a), np.sin(a)])]) + [2.0, -1.0]
    gaps = [np.hypot(p[:, 0] - x, p[:, 1] - y) - r for x, y, r in _seven(2.0, -1.0, 3.0)]
    assert np.all(np.min(gaps, axis=0) <= 0.0)


def test_a_windowed_disk_is_refined_in_position_too():
    """A window containing the straight line's heading: the optimum is the line (10); the
    disk's whole-disk cells must be split in position for the bound to come near it."""
    ts = [Target(5, 0.7, within=1.0, window=(-0.5, 0.5))]
    lb = disk_order_bound((0, 0, 0), (10, 0, 0), ts, 1.0, upper=12.0, rounds=40,
                          time_limit=60.0)
    assert 9.6 <= lb <= 10.0


def test_free_order_below_every_order_of_the_reference():
    """Over every order: at or below the best, over every order, of the dense reference and
    the solver's tour (given a looser tour, so that the cap cannot hide a bound too high)."""
    rng = np.random.default_rng(29)
    for n in (2, 3, 4):
        start, goal, targets = random_instance(rng, n)
        res = solve_mission(start, goal, targets, 1.0, order="optimize", bound=False)
        best = min(reference(start, goal, [targets[i] for i in perm], 1.0, 16, 16)
                   for perm in itertools.permutations(range(n)))
        upper = min(res.length, best)
        lb = free_disk_bound(start, goal, targets, 1.0, 1.3 * upper, time_limit=1.5)
        assert lb is not None and lb <= upper + 1e-12, (n, lb, upper)


def test_free_order_tighter_than_the_interval_bound():
    rng = np.random.default_rng(3)
    xy = np.column_stack([rng.uniform(0, 16, 5), rng.uniform(0, 10, 5)])
    ts = [Target(float(x), float(y), within=0.5) for x, y in xy]
    res = solve_mission((0, 0, 0), None, ts, 1.0, order="optimize")
    old = free_order_bound((0, 0, 0), (0, 0, 0), ts, 1.0)
    assert res.lower_bound <= res.length
    assert res.length - res.lower_bound < 0.5 * (res.length - old)
    assert free_disk_bound(None, None, ts, 1.0, res.length) is None  # closed: not built
    assert free_disk_bound((0, 0, 0), None, ts, 1.0, res.length) == pytest.approx(
        res.lower_bound, rel=0.01)  # goal None: back to the start
    assert free_disk_bound((0, 0, 0), (0, 0, 0), ts * 2, 1.0, res.length) is None  # 10 > 6


def test_a_layer_emptied_by_refinement_has_no_way_through():
    """Refinement drops the cells every tour through which is above the target, and with them
    the copies they gave the next layer: a layer can be left empty. Its programme then has no
    tour (inf), not an error (found by a fuzz of solve_mission: two disks of 3 radii round a
    start that two smaller targets sit beside, in free order)."""
    from dubtour.bound_disks import _costs

    F, G = _costs([np.zeros((1, 2)), np.zeros((2, 0)), np.zeros((0, 1))])
    assert F[-1][0] == np.inf and G[0][0] == np.inf
    ts = [Target(3.562607479697033, -0.7308562398449379),
          Target(0.13078537353205366, -0.6522520991071259, within=0.5),
          Target(-1.998958187636184, 3.662005892248101, within=3.0),
          Target(-1.6652062709794073, 2.474605133120898, within=3.0)]
    res = solve_mission((0.0, 0.0, 4.970055169568659), (3.0, 1.0, 0.5), ts, 1.0,
                        order="optimize")
    assert res.lower_bound is not None and res.lower_bound <= res.length


def _arc_states(cells, ids, k=4):
    """k x k states of each boundary cell: points of its arc x headings of its interval."""
    u = np.linspace(-1.0, 1.0, k)
    phi = cells["phi"][ids][:, None, None] + cells["half"][ids][:, None, None] * u[:, None]
    h = cells["hc"][ids][:, None, None] + cells["hw"][ids][:, None, None] * u[None, :]
    t = cells["target"][ids].astype(int)
    return t, phi, h


def test_a_link_taken_from_its_parents_path_is_the_childs_gdip():
    """Children whose parents' GDIP path lies in them take its value without a GDIP call
    (_Prices._reuse). Every link must be at or below every path between states of its cells
    (points of their arcs x headings of their intervals, priced by the kernel), and as high
    as a fresh GDIP of the pair (the path is in the child, so its GDIP is no longer)."""
    from dubtour.bound_disks import _first_cells, _Prices, _split
    from dubtour.gdip import gdip_shortest

    ts = [Target(4, 1, within=1.0), Target(7, -1, within=0.7), Target(9, 2, within=1.0)]
    spec, cells, _, _, own = _first_cells((0, 0, 0), (12, 0, 0), ts)
    prices = _Prices(cells, 1.0)
    c = cells
    for generation in range(5):
        pairs = [np.meshgrid(own[t], own[t + 1], indexing="ij") for t in range(len(ts) - 1)]
        a = np.concatenate([p[0].ravel() for p in pairs])
        b = np.concatenate([p[1].ravel() for p in pairs])
        prices.lookup(a, b)
        prices.make_exact(a, b)
        value, exact = prices.lookup(a, b)
        assert exact.all()
        fresh = gdip_shortest(np.column_stack([c["x"][a], c["y"][a], c["hc"][a]]),
                              np.column_stack([c["x"][b], c["y"][b], c["hc"][b]]), 1.0,
                              c["rho"][a], c["rho"][b], np.minimum(c["hw"][a], np.pi),
                              np.minimum(c["hw"][b], np.pi)).length
        assert np.all(value >= fresh - 1e-5), np.max(fresh - value)
        ends = []
        for ids in (a, b):
            t, phi, h = _arc_states(c, ids)
            ends.append(np.stack(np.broadcast_arrays(
                spec.xy[t, 0][:, None, None] + spec.delta[t][:, None, None] * np.cos(phi),
                spec.xy[t, 1][:, None, None] + spec.delta[t][:, None, None] * np.sin(phi),
                h), axis=-1).reshape(len(ids), -1, 3))
        dense = shortest_length(ends[0][:, :, None, :], ends[1][:, None, :, :], 1.0)
        assert np.all(value <= dense.min(axis=(1, 2)) + 1e-9)
        rng = np.random.default_rng(generation)  # split a random third of each target's
        own = [np.array([j for i in ids for j in (
            _split(cells, spec, int(i), 1.0) if rng.random() < 0.3 else [int(i)])], dtype=int)
               for ids in own]
    assert prices.reused_pairs > 0.1 * prices.gdip_pairs, (prices.reused_pairs,
                                                           prices.gdip_pairs)
