"""Multi-target missions: optimality against a dense dynamic programme, monotone refinement,
constraints honoured, a flyable chain, and the flight samples."""

from __future__ import annotations

import numpy as np
import pytest

import dubtour
from dubtour import Target, solve_mission

TWO_PI = 2 * np.pi


def shortest(q0, q1, r, words="all"):
    return dubtour.shortest_length(np.asarray(q0, float), np.asarray(q1, float), r, words)


def entry_exit(t: Target, alpha):
    u = np.array([np.cos(alpha), np.sin(alpha)])
    a = np.r_[np.array([t.x, t.y]) - t.approach * u, alpha]
    b = np.r_[np.array([t.x, t.y]) + t.depart * u, alpha]
    return a, b


def chain_length(start, goal, targets, headings, r, words="all"):
    """The mission length recomputed here from the headings, independently of the solver."""
    ends = [np.asarray(start, float)]
    starts = []
    for t, h in zip(targets, headings, strict=True):
        a, b = entry_exit(t, h)
        starts.append(a)
        ends.append(b)
    starts.append(np.asarray(goal, float))
    legs = sum(float(shortest(q0, q1, r, words)) for q0, q1 in zip(ends, starts, strict=True))
    return legs + sum(t.approach + t.depart for t in targets)


def dense_programme(start, goal, targets, r, k=360, words="all"):
    """An independent dynamic programme over k headings per free target."""
    cands = []
    for t in targets:
        if t.heading is not None:
            cands.append(np.array([t.heading]))
        elif t.window is not None:
            lo, hi = t.window
            cands.append(lo + np.linspace(0, (hi - lo) % TWO_PI, k // 4))
        else:
            cands.append(np.arange(k) * TWO_PI / k)
    ex = [np.array([entry_exit(t, h) for h in c]) for t, c in zip(targets, cands, strict=True)]
    cost = shortest(np.asarray(start, float)[None], ex[0][:, 0], r, words)
    for i in range(1, len(targets)):
        link = shortest(ex[i - 1][:, 1][:, None, :], ex[i][:, 0][None, :, :], r, words)
        cost = np.min(cost[:, None] + link, axis=0)
    cost = cost + shortest(ex[-1][:, 1], np.asarray(goal, float)[None], r, words)
    return float(cost.min()) + sum(t.approach + t.depart for t in targets)


def random_mission(rng, n, r=1.0):
    side = 4.0 * r * np.sqrt(n)
    targets = []
    for i in range(n):
        kind = i % 4
        la, lb = (float(v) for v in rng.uniform(0, 1.0, 2) * r)
        if kind == 3:
            lb = -float(rng.uniform(0, 1)) * la
        heading = float(rng.uniform(0, TWO_PI)) if kind == 1 else None
        window = None
        if kind == 2:
            lo = float(rng.uniform(0, TWO_PI))
            window = (lo, lo + float(rng.uniform(0.3, 2.5)))
        targets.append(Target(*rng.uniform(-side, side, 2), approach=la, depart=lb,
                              heading=heading, window=window))
    start = (*rng.uniform(-side, side, 2), float(rng.uniform(0, TWO_PI)))
    goal = (*rng.uniform(-side, side, 2), float(rng.uniform(0, TWO_PI)))
    return start, goal, targets, r


MISSIONS = [random_mission(np.random.default_rng(100 + k), n)
            for k, n in enumerate([2, 3, 3, 4, 5, 5, 6, 7, 8, 8, 10, 12])]
MISSIONS += [random_mission(rng, int(rng.integers(2, 15)))
             for rng in (np.random.default_rng(1000 + k) for k in range(24))]


@pytest.mark.slow
@pytest.mark.parametrize("mission", MISSIONS, ids=[f"m{k}-{len(m[2])}" for k, m in
                                                   enumerate(MISSIONS)])
def test_at_most_the_dense_programme_and_refinement_never_worse(mission):
    start, goal, targets, r = mission
    fine = dense_programme(start, goal, targets, r, k=720)  # finer than the solver's own
    res = solve_mission(start, goal, targets, r)
    raw = solve_mission(start, goal, targets, r, refine=False)
    assert res.length <= fine + 1e-9 * (1 + fine)
    assert res.length <= raw.length + 1e-9 * (1 + raw.length)
    # The reported length is the chain flown at the reported headings.
    again = chain_length(start, goal, targets, res.headings, r)
    assert res.length == pytest.approx(again, rel=1e-12, abs=1e-9)
    assert res.legs_length == pytest.approx(
        res.length - sum(t.approach + t.depart for t in targets), abs=1e-9)


@pytest.mark.parametrize("mission", MISSIONS[:6], ids=lambda m: f"n{len(m[2])}")
def test_constraints_are_honoured_and_the_chain_connects(mission):
    start, goal, targets, r = mission
    res = solve_mission(start, goal, targets, r)
    for t, h, (a, b) in zip(targets, res.headings, res.segments, strict=True):
        if t.heading is not None:
            assert np.cos(h - t.heading) == pytest.approx(1.0, abs=1e-12)
        if t.window is not None:
            lo, hi = t.window
            assert (h - lo) % TWO_PI <= (hi - lo) % TWO_PI + 1e-9
        ea, eb = entry_exit(t, h)
        np.testing.assert_allclose(a, ea, atol=1e-12)
        np.testing.assert_allclose(b, eb, atol=1e-12)
    # leg i ends where segment i starts; leg i + 1 starts where segment i ends
    ends = [leg.end for leg in res.legs]
    for i, (a, b) in enumerate(res.segments):
        end = np.array(ends[i])
        assert np.hypot(*(end[:2] - a[:2])) < 1e-9 * (1 + res.length)
        assert abs(np.sin(end[2] - a[2])) < 1e-9 and np.cos(end[2] - a[2]) > 0
        np.testing.assert_allclose(res.legs[i + 1].start, b, atol=1e-12)
    last = np.array(ends[-1])
    assert np.hypot(*(last[:2] - np.asarray(goal[:2]))) < 1e-9 * (1 + res.length)


def test_flight_samples_are_continuous_and_timed():
    start, goal, targets, r = MISSIONS[5]
    res = solve_mission(start, goal, targets, r)
    s = res.sample(0.05)
    assert s["s"][0] == 0.0 and s["s"][-1] == pytest.approx(res.length, abs=1e-9)
    assert np.all(np.diff(s["s"]) > 0) and np.all(np.diff(s["s"]) <= 0.05 + 1e-9)
    np.testing.assert_allclose([s["x"][0], s["y"][0]], start[:2], atol=1e-12)
    np.testing.assert_allclose([s["x"][-1], s["y"][-1]], goal[:2], atol=1e-8)
    steps = np.hypot(np.diff(s["x"]), np.diff(s["y"]))
    assert np.all(steps <= np.diff(s["s"]) + 1e-9)  # never faster than the arc length
    assert np.max(np.abs(np.diff(s["heading"]))) <= 0.05 / r + 1e-9  # unwrapped, continuous
    assert set(np.unique(np.round(s["turn_rate_per_length"] * r, 12))) <= {-1.0, 0.0, 1.0}
    timed = res.timed(20.0, 0.05)
    np.testing.assert_allclose(timed["t"], s["s"] / 20.0)
    assert res.leg_times(20.0).sum() == pytest.approx(res.length / 20.0)


def test_ccc_only_missions_exist_or_are_refused():
    rng = np.random.default_rng(5)
    far = [Target(100.0, 0.0), Target(200.0, 0.0)]
    with pytest.raises(dubtour.DubtourError, match="words"):
        solve_mission((0, 0, 0), (300, 0, 0), far, 1.0, words="ccc")
    start, goal, targets, r = random_mission(rng, 3)
    near = [Target(0.5, 0.5), Target(1.0, -0.5)]
    res = solve_mission((0, 0, 0), (1.5, 0, 0), near, 1.0, words="ccc")
    assert all(leg.word in ("RLR", "LRL") for leg in res.legs)


@pytest.mark.parametrize(
    ("kwargs", "field"),
    [
        (dict(targets=[]), "targets"),
        (dict(targets=[Target(1, 1, approach=1.0, depart=-2.0)]), "targets[0]"),
        (dict(targets=[Target(1, 1, heading=0.3, window=(0, 1))]), "targets[0]"),
        (dict(targets=[(1, 1)]), "targets[0]"),
        (dict(radius=0.0), "radius"),
        (dict(start=(0, 0)), "start"),
        (dict(samples=2), "samples"),
    ],
)
def test_bad_input_names_the_field(kwargs, field):
    args = dict(start=(0, 0, 0), goal=(5, 0, 0), targets=[Target(2, 2)], radius=1.0)
    args.update(kwargs)
    with pytest.raises(dubtour.DubtourError) as err:
        solve_mission(args.pop("start"), args.pop("goal"), args.pop("targets"),
                      args.pop("radius"), **args)
    assert field in str(err.value)
