"""Disk targets (``Target(..., within=delta)``): the Dubins tour with neighbourhoods, fixed order.

The checks are independent of the solver: the flown path is sampled and measured against each
disk; the reference is a dynamic programme over dense boundary samples x headings written here
with nothing but :func:`dubtour.shortest_length`.
"""

from __future__ import annotations

import numpy as np
import pytest

import dubtour
from dubtour import InvalidParameterError, Target, solve_mission

TWO_PI = 2.0 * np.pi


def reference(start, goal, targets, radius, positions=32, headings=32):
    """Best tour whose every disk pass is a sampled boundary point x a sampled heading (a point
    target: its point), by a layered shortest path. Every such tour is feasible, so this is
    an upper bound on the optimum."""
    layers = []
    for t in targets:
        if t.heading is not None:
            hs = np.array([t.heading])
        elif t.window is not None:
            hs = np.linspace(t.window[0], t.window[1], headings)
        else:
            hs = np.arange(headings) * TWO_PI / headings
        if t.within > 0:
            phi = np.arange(positions) * TWO_PI / positions
            xy = np.column_stack([t.x + t.within * np.cos(phi), t.y + t.within * np.sin(phi)])
        else:
            xy = np.array([[t.x, t.y]])
        # the pass, and the ends of a point target's constraint segment either side of it
        layers.append([np.array([[x - t.approach * np.cos(h), y - t.approach * np.sin(h), h]
                                 for x, y in xy for h in hs]),
                       np.array([[x + t.depart * np.cos(h), y + t.depart * np.sin(h), h]
                                 for x, y in xy for h in hs])])
    cost = np.asarray(dubtour.shortest_length(np.asarray(start, float)[None], layers[0][0],
                                              radius), dtype=float)
    for prev, cur in zip(layers[:-1], layers[1:], strict=True):
        link = np.asarray(dubtour.shortest_length(prev[1][:, None], cur[0][None], radius),
                          dtype=float)
        cost = np.min(cost[:, None] + link, axis=0)
    last = np.asarray(dubtour.shortest_length(layers[-1][1], np.asarray(goal, float)[None],
                                              radius), dtype=float)
    return float(np.min(cost + last)) + sum(t.approach + t.depart for t in targets)


def flown_distance(result, t):
    """Closest approach of the flown path, sampled every 1/20,000 of its length, to t."""
    s = result.sample(max(result.length, 1e-9) / 20000)
    return float(np.min(np.hypot(s["x"] - t.x, s["y"] - t.y)))


def random_instance(rng, n, delta=None):
    start = (0.0, 0.0, rng.uniform(0, TWO_PI))
    goal = (rng.uniform(4, 8), rng.uniform(-2, 2), rng.uniform(0, TWO_PI))
    targets = [Target(float(rng.uniform(-1, 8)), float(rng.uniform(-4, 4)),
                      within=float(rng.uniform(0.1, 1.2) if delta is None else delta))
               for _ in range(n)]
    return start, goal, targets


# --- the target ------------------------------------------------------------------------------


@pytest.mark.parametrize("bad", [-0.5, float("nan"), float("inf"), "300 m", True, None])
def test_within_refused_with_its_field(bad):
    with pytest.raises(InvalidParameterError, match=r"targets\[1\]\.within: .*" +
                       __import__("re").escape(repr(bad))):
        solve_mission((0, 0, 0), (5, 0, 0), [Target(1, 1), Target(2, 2, within=bad)], 1.0)


@pytest.mark.parametrize("key", ["approach", "depart"])
def test_within_with_a_segment_names_the_segment(key):
    with pytest.raises(InvalidParameterError, match=rf"targets\[0\]\.{key}: 0\.5 with "
                                                    r"within=1\.0"):
        solve_mission((0, 0, 0), (5, 0, 0), [Target(1, 1, within=1.0, **{key: 0.5})], 1.0)


def test_repr_shows_within_only_when_set():
    assert "within" not in repr(Target(1, 2))
    assert repr(Target(1, 2, within=0.5)).endswith("name='', within=0.5)")


# --- delta = 0 is the point target ------------------------------------------------------------


def test_zero_within_reproduces_point_targets_exactly():
    rng = np.random.default_rng(3)
    for _ in range(3):
        start, goal, disks = random_instance(rng, 3, delta=0.0)
        points = [Target(t.x, t.y) for t in disks]
        a = solve_mission(start, goal, disks, 1.0)
        b = solve_mission(start, goal, points, 1.0)
        assert a.length == b.length
        assert np.array_equal(a.headings, b.headings)
        assert a.lower_bound == b.lower_bound
        assert np.array_equal(a.passes[:, :2], [[t.x, t.y] for t in points])
        assert np.array_equal(a.passes[:, 2], a.headings)


# --- feasibility, consistency, bound ----------------------------------------------------------


def check_result(start, goal, targets, radius, res):
    n = len(targets)
    assert res.passes.shape == (n, 3)
    for i, t in enumerate(targets):
        # the independent check: the flown path enters every disk
        assert flown_distance(res, t) <= t.within + 1e-9, i
        assert np.hypot(res.passes[i, 0] - t.x, res.passes[i, 1] - t.y) <= t.within + 1e-9
    # the length is that of the legs between the passes, and the legs join them
    q0 = np.vstack([np.asarray(start, float)[None], res.passes])
    q1 = np.vstack([res.passes, np.asarray(goal, float)[None]])
    legs = np.asarray(dubtour.shortest_length(q0, q1, radius), dtype=float)
    assert res.length == pytest.approx(float(legs.sum()), rel=1e-12, abs=1e-12)
    for leg, p in zip(res.legs[1:], res.passes, strict=True):
        assert np.allclose(leg.start, p, atol=1e-12)
    assert res.lower_bound is None or res.lower_bound <= res.length + 1e-12


def test_random_instances_are_feasible_and_at_or_below_the_reference():
    rng = np.random.default_rng(7)
    for case in range(8):
        n = 1 + case % 5
        start, goal, targets = random_instance(rng, n)
        radius = float(rng.uniform(0.5, 1.5))
        res = solve_mission(start, goal, targets, radius)
        check_result(start, goal, targets, radius, res)
        ref = reference(start, goal, targets, radius)
        assert res.length <= ref + 1e-9 * max(1.0, ref), (case, res.length, ref)
        assert res.lower_bound <= ref


def test_growing_within_never_lengthens_the_tour():
    rng = np.random.default_rng(11)
    for n in (4, 3):
        start, goal, base = random_instance(rng, n, delta=0.0)
        lengths = []
        for delta in np.linspace(0.0, 2.0, 7):
            ts = [Target(t.x, t.y, within=float(delta)) for t in base]
            res = solve_mission(start, goal, ts, 1.0)
            check_result(start, goal, ts, 1.0, res)
            lengths.append(res.length)
        assert all(b <= a + 1e-9 * a for a, b in zip(lengths, lengths[1:], strict=False)), \
            lengths


# --- degenerate cases ---------------------------------------------------------------------


def test_a_straight_line_through_a_large_disk_is_found():
    res = solve_mission((0, 0, 0), (10, 0, 0), [Target(5, 1.5, within=2.0)], 1.0)
    assert res.length == pytest.approx(10.0, abs=1e-12)
    check_result((0, 0, 0), (10, 0, 0), [Target(5, 1.5, within=2.0)], 1.0, res)


def test_straight_chord_between_disks():
    ts = [Target(3, 0.8, within=1.0), Target(6, -0.9, within=1.0), Target(9, 0.5, within=1.0)]
    res = solve_mission((0, 0, 0), (12, 0, 0), ts, 1.0)
    assert res.length == pytest.approx(12.0, abs=1e-10)


def test_a_disk_containing_the_start():
    ts = [Target(0.3, 0.2, within=1.0), Target(5, 3, within=0.5)]
    res = solve_mission((0, 0, np.pi / 2), (8, 0, 0), ts, 1.0)
    check_result((0, 0, np.pi / 2), (8, 0, 0), ts, 1.0, res)
    alone = solve_mission((0, 0, np.pi / 2), (8, 0, 0), ts[1:], 1.0)
    assert res.length == pytest.approx(alone.length, rel=1e-9)


def test_overlapping_disks_share_a_pass():
    ts = [Target(3, 2, within=1.0), Target(3.5, 2.3, within=1.0), Target(3.2, 2.8, within=1.0)]
    res = solve_mission((0, 0, 0), (6, 0, 0), ts, 1.0)
    check_result((0, 0, 0), (6, 0, 0), ts, 1.0, res)
    one = solve_mission((0, 0, 0), (6, 0, 0), [Target(3.2, 2.4, within=0.5)], 1.0)
    assert res.length <= one.length + 1e-9  # the small disk lies in all three


def test_a_disk_containing_the_goal():
    ts = [Target(4, 3, within=0.5), Target(8.2, 0.1, within=1.0)]
    res = solve_mission((0, 0, 0), (8, 0, 0), ts, 1.0)
    check_result((0, 0, 0), (8, 0, 0), ts, 1.0, res)
    alone = solve_mission((0, 0, 0), (8, 0, 0), ts[:1], 1.0)
    assert res.length == pytest.approx(alone.length, rel=1e-9)


def test_heading_and_window_constrain_the_pass():
    fixed = [Target(4, 2, within=1.0, heading=np.pi / 2)]
    res = solve_mission((0, 0, 0), (8, 0, 0), fixed, 1.0)
    assert res.passes[0, 2] == pytest.approx(np.pi / 2, abs=1e-12)
    check_result((0, 0, 0), (8, 0, 0), fixed, 1.0, res)
    window = [Target(4, 2, within=1.0, window=(2.0, 3.0))]
    res = solve_mission((0, 0, 0), (8, 0, 0), window, 1.0)
    assert 2.0 - 1e-12 <= res.passes[0, 2] <= 3.0 + 1e-12
    check_result((0, 0, 0), (8, 0, 0), window, 1.0, res)
    assert res.length <= reference((0, 0, 0), (8, 0, 0), window, 1.0) + 1e-9


def test_mixed_points_disks_and_segments():
    ts = [Target(2, 2, approach=0.5), Target(5, -1, within=0.7), Target(8, 2, heading=0.0)]
    res = solve_mission((0, 0, 0), (10, 0, 0), ts, 1.0)
    assert res.length <= reference((0, 0, 0), (10, 0, 0), ts, 1.0) + 1e-9
    assert np.allclose(res.passes[0, :2], [2, 2]) and np.allclose(res.passes[2], [8, 2, 0])
    assert flown_distance(res, ts[1]) <= 0.7 + 1e-9


def test_sample_and_to_dict_work_with_disks():
    res = solve_mission((0, 0, 0), (10, 0, 0), [Target(3, 2, within=0.5)], 1.0)
    s = res.sample(0.05)
    assert s["s"][-1] == pytest.approx(res.length, rel=1e-12)
    doc = res.to_dict(speed=20.0)
    assert doc["length"] == res.length


# --- free order ------------------------------------------------------------------------------


def test_free_order_at_or_below_every_order_of_the_reference():
    import itertools

    rng = np.random.default_rng(19)
    for case, n in enumerate((3, 4)):
        start, goal, targets = random_instance(rng, n)
        res = solve_mission(start, goal, targets, 1.0, order="optimize")
        assert sorted(res.order) == list(range(n))
        check_result(start, goal, [targets[i] for i in res.order], 1.0,
                     _in_flight_order(res))
        for i, t in enumerate(targets):  # passes in the targets' given order
            assert np.hypot(res.passes[i, 0] - t.x, res.passes[i, 1] - t.y) <= t.within + 1e-9
        best = min(reference(start, goal, [targets[i] for i in perm], 1.0, 16, 16)
                   for perm in itertools.permutations(range(n)))
        assert res.length <= best + 1e-9 * best, (case, res.length, best)
        assert res.lower_bound is not None and res.lower_bound <= res.length


def _in_flight_order(res):
    import dataclasses

    return dataclasses.replace(res, order=tuple(range(len(res.order))))


def test_free_order_refuses_duplicate_disks_only_when_equal():
    ts = [Target(1, 1, within=0.5), Target(1, 1, within=0.8)]
    solve_mission((0, 0, 0), (5, 0, 0), ts, 1.0, order="optimize")
    with pytest.raises(InvalidParameterError,
                       match=r"targets\[2\]: the same target as targets\[1\]"):
        solve_mission((0, 0, 0), (5, 0, 0), ts + [Target(1, 1, within=0.8)], 1.0,
                      order="optimize")


# --- the mission file ------------------------------------------------------------------------

MISSION = """
[vehicle]
radius = "100 m"
speed = "20 m/s"
[origin]
lat = 45.0
lon = 7.0
[start]
x = "0 m"
y = "0 m"
heading = "0 deg"
[goal]
x = "1 km"
y = "0 m"
heading = "0 deg"
[[targets]]
x = "300 m"
y = "200 m"
within = "{within}"
[[targets]]
x = "700 m"
y = "-300 m"
"""


def test_mission_file_within_and_the_pass_as_waypoint():
    from dubtour.mission_file import parse_mission

    spec = parse_mission(MISSION.format(within="0.15 km"))
    assert spec.targets[0].within == pytest.approx(150.0)
    assert spec.targets[1].within == 0.0
    res = spec.solve()
    check_result(res.start, res.goal, spec.targets, 100.0, res)
    track = spec.track(res, 25.0)
    assert (track.targets[0].x, track.targets[0].y) == (res.passes[0, 0], res.passes[0, 1])
    assert (track.targets[1].x, track.targets[1].y) == (700.0, -300.0)
    assert spec.to_dict()["targets"][0]["within_m"] == pytest.approx(150.0)
    from dubtour.mission_file import summary_rows

    rows = summary_rows(spec, res)
    assert (rows[0]["pass_x_m"], rows[0]["pass_y_m"]) == tuple(res.passes[0, :2])
    assert rows[1]["within_m"] == 0.0 and rows[1]["pass_x_m"] == 700.0
    doc = res.to_dict()
    assert doc["targets"][0]["pass"] == res.passes[0].tolist()
    assert doc["targets"][0]["within"] == pytest.approx(150.0)


def test_mission_file_within_needs_a_length():
    from dubtour.errors import MissionFileError
    from dubtour.mission_file import parse_mission

    with pytest.raises(MissionFileError, match=r"targets\[0\]\.within: .*unit"):
        parse_mission(MISSION.format(within="300"))
    with pytest.raises(MissionFileError, match=r"targets\[0\]\.within: .*-300"):
        parse_mission(MISSION.format(within="-300 m"))


# --- closed tours without a depot --------------------------------------------------------------


def closed_reference(targets, radius, positions=16, headings=16):
    """The shortest closed tour over sampled boundary passes (disks and free-heading points
    only), all cycles through the first target's candidates at once."""
    layers = []
    for t in targets:
        hs = np.arange(headings) * TWO_PI / headings
        phi = np.arange(positions if t.within > 0 else 1) * TWO_PI / positions
        xy = np.column_stack([t.x + t.within * np.cos(phi), t.y + t.within * np.sin(phi)])
        layers.append(np.array([[x, y, h] for x, y in xy for h in hs]))

    def link(a, b):
        return np.asarray(dubtour.shortest_length(a[:, None], b[None], radius), dtype=float)

    cost = link(layers[0], layers[1])  # (source, current)
    for prev, cur in zip(layers[1:-1], layers[2:], strict=True):
        cost = np.min(cost[:, :, None] + link(prev, cur)[None], axis=1)
    close = link(layers[-1], layers[0])
    return float(np.min(np.diagonal(np.min(cost[:, :, None] + close[None], axis=1))))


def test_closed_tours_with_disks():
    rng = np.random.default_rng(29)
    for n in (2, 3, 4):
        _, _, targets = random_instance(rng, n)
        for order in ("given", "optimize"):
            res = solve_mission(None, None, targets, 1.0, order=order)
            flown = [targets[i] for i in res.order]
            for t in targets:
                assert flown_distance(res, t) <= t.within + 1e-9
            q = np.vstack([res.passes[list(res.order)], res.passes[res.order[0]][None]])
            legs = np.asarray(dubtour.shortest_length(q[:-1], q[1:], 1.0), dtype=float)
            assert res.length == pytest.approx(float(legs.sum()), rel=1e-12, abs=1e-12)
            assert np.allclose(res.start, res.goal)
            assert res.lower_bound is not None and res.lower_bound <= res.length
            if order == "given":
                ref = closed_reference(flown, 1.0)
                assert res.length <= ref + 1e-9 * ref, (n, res.length, ref)


# --- pictures ---------------------------------------------------------------------------------


def _drawing_case():
    targets = [Target(3, 2, within=0.5, name="a"), Target(6, -2, within=1.0, name="b"),
               Target(9, 1, name="c"), Target(11, 3, within=0.8, name="d")]
    return targets, solve_mission((0, 0, 0), (12, 0, 0), targets, 1.0)


def test_svg_draws_each_disk_and_its_pass_point():
    import xml.etree.ElementTree as ET

    targets, res = _drawing_case()
    root = ET.fromstring(res._repr_svg_())
    ns = "{http://www.w3.org/2000/svg}"
    circles = list(root.iter(f"{ns}circle"))
    disks = [c for c in circles if c.get("class") == "disk"]
    passes = [c for c in circles if c.get("class") == "pass"]
    turning = [c for c in circles if c.get("stroke-dasharray")]
    assert len(disks) == len(passes) == 3  # the point target "c" has neither
    # the picture's scale, from a turning circle (radius 1): each disk is drawn at within
    scale = float(turning[0].get("r")) / res.radius
    # each disk round a target's diamond mark (path "M x y-6 ..."), its pass point inside it
    marks = [tuple(float(v) for v in p.get("d")[1:].split("l")[0].split())
             for p in root.iter(f"{ns}path") if p.get("fill") == "#f1c40f"]
    for disk, pas, t in zip(disks, passes, [t for t in targets if t.within > 0], strict=True):
        cx, cy, r = (float(disk.get(k)) for k in ("cx", "cy", "r"))
        assert r == pytest.approx(t.within * scale, abs=0.02)
        assert any(abs(cx - mx) < 0.02 and abs(cy - (my + 6)) < 0.02 for mx, my in marks)
        px, py = float(pas.get("cx")), float(pas.get("cy"))
        assert np.hypot(px - cx, py - cy) <= r + 0.03


def test_plot_draws_each_disk_and_its_pass_point():
    plt = pytest.importorskip("matplotlib.pyplot")
    from matplotlib.patches import Circle

    from dubtour.plot import _draw_mission

    targets, res = _drawing_case()
    fig, ax = plt.subplots()
    try:
        _draw_mission(ax, res)
        rings = [p for p in ax.patches if isinstance(p, Circle) and not p.get_fill()]
        got = sorted((p.center[0], p.center[1], p.radius) for p in rings)
        assert got == sorted((t.x, t.y, t.within) for t in targets if t.within > 0)
        dots = [ln for ln in ax.lines
                if ln.get_marker() == "o" and ln.get_markerfacecolor() == "white"]
        xy = sorted((float(ln.get_xdata()[0]), float(ln.get_ydata()[0])) for ln in dots)
        assert xy == sorted((float(p[0]), float(p[1])) for p, t in zip(res.passes, targets,
                                                                       strict=True)
                            if t.within > 0)
        legend = [t.get_text() for t in ax.get_legend().get_texts()]
        assert "disk targets (seen from within)" in legend and "pass points" in legend
    finally:
        plt.close(fig)
