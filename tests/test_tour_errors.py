"""Bad input to the touring solver, and degenerate tours.

Bad input raises a :class:`dubtour.DubtourError` whose message names the field and shows the
value (or, for a wrong shape, the shape received); the CLI turns it into a usage error, never a
traceback. Degenerate tours (target on a turning circle of the start, target at the start
position, approach = 0 with depart < 0) either get a correct answer, checked against an
independent 10^5-heading grid as in test_tour_random.py and against tours built by hand, or a
clear DubtourError; never another exception.
"""

from __future__ import annotations

import math

import numpy as np
import pytest
from click.testing import CliRunner
from oracle import tour_length

import dubtour
from dubtour.cli import main
from dubtour.tour import TourProblem, solve_tour

TWO_PI = 2.0 * np.pi
GOOD = dict(start=(0.0, 0.0, 0.0), goal=(3.0, 1.0, 1.0), target=(1.0, 2.0), radius=1.0)
METHODS = ("exact", "paper", "grid")


def call(method="exact", **changes):
    kw = dict(GOOD, approach=0.0, depart=0.0, words="all", method=method)
    kw.update(changes)
    return solve_tour(kw.pop("start"), kw.pop("goal"), kw.pop("target"), kw.pop("radius"), **kw)


BAD = [
    # (changes, field named in the message, text showing the value)
    (dict(approach=1.0, depart=-2.0), "approach + depart", "-1.0"),
    (dict(approach=0.0, depart=-0.5), "approach + depart", "-0.5"),
    (dict(approach=0.25, depart=-0.75), "approach + depart", "-0.5"),
    (dict(approach=math.nan), "approach", "nan"),
    (dict(depart=math.inf), "depart", "inf"),
    (dict(approach="far"), "approach", "far"),
    (dict(target=(math.nan, 0.0)), "target", "nan"),
    (dict(target=(0.0, math.inf)), "target", "inf"),
    (dict(target=(0.0, -math.inf)), "target", "-inf"),
    (dict(target=(1.0, 2.0, 3.0)), "target", "(3,)"),
    (dict(target=[[1.0, 2.0]]), "target", "(1, 2)"),
    (dict(target=(1.0,)), "target", "(1,)"),
    (dict(target="here"), "target", "here"),
    (dict(radius=0.0), "radius", "0.0"),
    (dict(radius=-1.0), "radius", "-1.0"),
    (dict(radius=math.nan), "radius", "nan"),
    (dict(radius=math.inf), "radius", "inf"),
    (dict(radius="wide"), "radius", "wide"),
    (dict(radius=[1.0, 2.0]), "radius", "(2,)"),
    (dict(start=(0.0, 0.0)), "start", "(2,)"),
    (dict(start=(0.0, 0.0, math.nan)), "start", "nan"),
    (dict(start=(0.0, math.inf, 0.0)), "start", "inf"),
    (dict(start=("a", 0.0, 0.0)), "start", "'a'"),
    (dict(start=[[0.0, 0.0, 0.0], [1.0, 1.0, 1.0]]), "start", "(2, 3)"),
    (dict(start=(0.0, 0.0, 0.0, 0.0)), "start", "(4,)"),
    (dict(goal=(1.0, 2.0)), "goal", "(2,)"),
    (dict(goal=(1.0, math.nan, 0.0)), "goal", "nan"),
    (dict(method="fast"), "method", "'fast'"),
    (dict(method="EXACT"), "method", "'EXACT'"),
    (dict(method=None), "method", "None"),
    (dict(words="xyz"), "words", "xyz"),
]


@pytest.mark.parametrize(("changes", "field", "value"), BAD,
                         ids=[f"{f}={v}" for _, f, v in BAD])
def test_bad_input_names_the_field_and_value(changes, field, value):
    methods = (changes["method"],) if "method" in changes else METHODS
    for method in methods:
        kw = dict(changes, method=method)
        with pytest.raises(dubtour.DubtourError) as err:
            call(**kw)
        message = str(err.value)
        assert message.startswith(field + ":") or f"{field}:" in message, message
        assert value in message, message


def test_a_tour_too_far_in_radii_is_refused_by_name():
    with pytest.raises(dubtour.DubtourError, match="start, goal, target, approach, depart: "
                                                   "positions up to"):
        solve_tour((0, 0, 0), (1, 1, 0), (1e155, 0), 1.0)
    with pytest.raises(dubtour.DubtourError, match="radii\\) are too far"):
        solve_tour((0, 0, 0), (1, 1, 0), (0.5, 0.5), 1e-300)


def test_a_bad_input_error_is_a_value_error():
    with pytest.raises(ValueError):
        call(radius=-1.0)


def test_method_error_lists_the_choices():
    with pytest.raises(dubtour.DubtourError) as err:
        call(method="fast")
    assert all(m in str(err.value) for m in METHODS)


@pytest.mark.parametrize("args", [
    ["--approach", "0", "--depart", "-1"],
    ["--approach", "1", "--depart", "-2"],
    ["--radius", "0"],
    ["--radius", "-2"],
    ["--radius", "nan"],
    ["--target", "nan,2"],
    ["--target", "1,2,3"],
    ["--start", "0,0"],
    ["--goal", "1,x,0"],
    ["--method", "fast"],
])
def test_cli_bad_input_is_a_usage_error_not_a_traceback(args):
    base = {"--start": "0,0,0", "--goal": "3,1,57", "--target": "1,2", "--radius": "1"}
    for flag, value in zip(args[::2], args[1::2], strict=True):
        base[flag] = value
    argv = ["tour"] + [x for kv in base.items() for x in kv]
    result = CliRunner().invoke(main, argv)
    assert result.exit_code not in (0, 1), (result.exit_code, result.output)
    assert "Traceback" not in result.output
    assert result.exception is None or isinstance(result.exception, SystemExit)
    named = args[0].lstrip("-")
    assert named in result.output.lower() or "approach + depart" in result.output, result.output


# --------------------------------------------------------------------------------------------
# Degenerate tours

N = 10**5
ALPHA = np.arange(N) * (TWO_PI / N)


def check_answer_or_refusal(start, goal, target, r, la, lb, words="all", skip=None):
    """A correct answer (<= the grid, L at its own heading) or a DubtourError; else fail.

    ``skip``: a heading whose 1e-5 neighbourhood is left out of the grid. Returns the result,
    or None after a refusal.
    """
    grid = tour_length(start, goal, target, r, la, lb, ALPHA, words)
    if skip is not None:
        grid = grid[np.abs(np.angle(np.exp(1j * (ALPHA - skip)))) > 1e-5]
    try:
        res = solve_tour(start, goal, target, r, approach=la, depart=lb, words=words)
    except dubtour.DubtourError as err:
        assert str(err)  # a clear message; any other exception fails the test by itself
        return None
    assert 0.0 <= res.heading < TWO_PI
    assert res.infimum_length <= grid.min() + 1e-9, (res.infimum_length, grid.min())
    again = tour_length(start, goal, target, r, la, lb, res.heading, words)[0]
    assert abs(res.length - again) <= 1e-9, (res.length, again)
    # off a breakpoint by a margin (these optima are knife edges: empty arcs and straights)
    assert 0.0 <= res.margin_cost <= 1e-4 * (1 + res.infimum_length)
    assert abs(res.legs_length + la + lb - res.length) <= 1e-12
    return res


def circle_cases(n=24, seed=11):
    """Start, a turning circle of it (k = +1 left, -1 right), and T on it after a turn t."""
    rng = np.random.default_rng(seed)
    out = []
    for i in range(n):
        r = float(rng.choice([1.0, 0.4, 2.5]))
        start = np.array([*rng.uniform(-2, 2, 2) * r, rng.uniform(0, TWO_PI)])
        goal = np.array([*rng.uniform(-3, 3, 2) * r, rng.uniform(0, TWO_PI)])
        k = float(rng.choice([1.0, -1.0]))
        t = float(rng.uniform(0.05, TWO_PI - 0.05))
        lb = 0.0 if i % 2 == 0 else float(rng.uniform(0.1, 1.0) * r)
        centre = start[:2] + k * r * np.array([-np.sin(start[2]), np.cos(start[2])])
        phi = start[2] - k * np.pi / 2 + k * t  # where T is, seen from the centre
        target = centre + r * np.array([np.cos(phi), np.sin(phi)])
        out.append(dict(start=start, goal=goal, target=target, r=r, k=k, t=t, lb=lb,
                        heading=start[2] + k * t))
    return out


CIRCLE = circle_cases()


@pytest.mark.parametrize("c", CIRCLE, ids=[f"circle-{i}" for i in range(len(CIRCLE))])
def test_target_on_a_turning_circle_of_the_start(c):
    # With approach 0 the tour flying the arc to T is an isolated heading, which the exact solver
    # misses (xfail below); a grid point can land within 1e-5 of it (in circle-13 one does, at
    # 2.2e-6, where the kernel still accepts LSR within its existence tolerance), so that
    # neighbourhood is left out of the grid here and tested on its own below.
    check_answer_or_refusal(c["start"], c["goal"], c["target"], c["r"], 0.0, c["lb"],
                            skip=c["heading"])
    for la, lb in ((0.3 * c["r"], 0.2 * c["r"]), (0.5 * c["r"], -0.5 * c["r"])):
        check_answer_or_refusal(c["start"], c["goal"], c["target"], c["r"], la, lb)


def arc_tour_length(c):
    """Length of a tour built by hand: the arc of the circle to T (r t, heading start + k t),
    then the constraint segment (approach 0) and the shortest path to the goal."""
    h = c["heading"]
    b = np.array([c["target"][0] + c["lb"] * np.cos(h), c["target"][1] + c["lb"] * np.sin(h), h])
    return c["r"] * c["t"] + c["lb"] + dubtour.shortest_length(b, c["goal"], c["r"])


def test_the_hand_built_arc_tour_is_real():
    """The upper bound used below is sound: the kernel's L at the arc's heading is that tour."""
    for c in CIRCLE:
        a = np.array([*c["target"], c["heading"]])
        assert dubtour.shortest_length(c["start"], a, c["r"]) <= c["r"] * c["t"] + 1e-7 * c["r"]
        path = dubtour.shortest_path(c["start"], a, c["r"])
        assert math.dist(path.end[:2], a[:2]) <= 1e-7 * c["r"]


def test_exact_finds_the_arc_tour_on_a_turning_circle():
    worse = []
    for i, c in enumerate(CIRCLE):
        res = solve_tour(c["start"], c["goal"], c["target"], c["r"], approach=0.0, depart=c["lb"])
        bound = arc_tour_length(c)
        if res.infimum_length > bound + 1e-7 * max(1.0, c["r"]):
            worse.append((i, res.infimum_length - bound))
    assert not worse


#: Reproducer of the bug above: T after a left turn of t = 1.7305 rad; flying that arc
#: (1.7305) and then the shortest path to G (6.8524) is a tour of 8.5829.
CIRCLE_REPRO = dict(start=(-0.5366258832779316, -1.7663102015047936, 4.021304936461429),
                    goal=(-2.7208007875508455, -2.589542186749666, 0.5022935766560542),
                    target=(-0.2727960786625293, -3.2657904001161535), heading=5.7518027670432685)


def test_circle_reproducer_the_arc_tour_exists():
    s, g, t, h = (CIRCLE_REPRO[k] for k in ("start", "goal", "target", "heading"))
    inbound = dubtour.shortest_path(s, (*t, h), 1.0)
    # T is on the start's left turning circle, so the path is that one arc: LSR with empty
    # S and R, or LSL (an empty straight), RSL and LRL (empty first segments), which all tie
    # to the last bit; which of them is returned is rounding.
    arcs = [i for i, c in enumerate(inbound.word) if c == "L" and inbound.params[i] > 1e-9]
    assert len(arcs) == 1 and sum(inbound.params) - inbound.params[arcs[0]] <= 1e-15
    assert inbound.params[arcs[0]] == pytest.approx(1.7305, abs=1e-4)
    assert math.dist(inbound.end[:2], t) <= 1e-12
    assert tour_length(s, g, t, 1.0, 0.0, 0.0, h)[0] == pytest.approx(8.5829, abs=1e-4)


def test_circle_reproducer_exact_finds_it():
    s, g, t, h = (CIRCLE_REPRO[k] for k in ("start", "goal", "target", "heading"))
    res = solve_tour(s, g, t, 1.0)
    assert res.infimum_length <= tour_length(s, g, t, 1.0, 0.0, 0.0, h)[0] + 1e-9


def at_start_cases():
    rng = np.random.default_rng(12)
    out = []
    for _ in range(12):
        r = float(rng.choice([1.0, 0.4, 2.5]))
        start = np.array([*rng.uniform(-2, 2, 2) * r, rng.uniform(0, TWO_PI)])
        goal = np.array([*rng.uniform(-3, 3, 2) * r, rng.uniform(0, TWO_PI)])
        out.append((start, goal, r))
    out.append((np.array([0.0, 0.0, 0.0]), np.array([3.0, 0.0, 0.0]), 1.0))
    return out


@pytest.mark.parametrize("case", at_start_cases(), ids=lambda c: f"r{c[2]:g}-h{c[0][2]:.2f}")
def test_target_at_the_start_position(case):
    start, goal, r = case
    for la, lb in ((0.0, 0.0), (0.5 * r, 0.5 * r), (r, -0.4 * r)):
        check_answer_or_refusal(start, goal, start[:2], r, la, lb)
        check_answer_or_refusal(start, goal, start[:2], r, la, lb, words="ccc")


@pytest.mark.parametrize(("start", "goal"), [((0.0, 0.0, 1.0), (3.0, 0.0, 0.0)),
                                             ((0.0, 0.0, 0.0), (3.0, -1.0, 2.0)),
                                             ((0.0, 0.0, 1.0), (2.0, 2.0, 1.0))])
def test_target_at_the_start_costs_the_direct_path(start, goal):
    """approach = depart = 0, T = start position: alpha = start heading empties the inbound leg,
    so L* = D(S, G), which is also a lower bound (any tour is a path S -> G). An isolated
    heading: L is a loop longer on both sides."""
    direct = dubtour.shortest_length(start, goal, 1.0)
    res = solve_tour(start, goal, start[:2], 1.0)
    assert abs(res.infimum_length - direct) <= 1e-9, (res.infimum_length, direct)
    assert abs(np.angle(np.exp(1j * (res.infimum_heading - start[2])))) <= 1e-6
    # reported a margin off the empty inbound leg (a knife edge: its arcs wrap there)
    assert res.inbound.length <= 1e-4 * (1 + direct)


AT_START = [((0.5, -0.2, 0.3), (2.0, 1.0, 1.0), 1.0)] + [
    (tuple(s), tuple(g), r) for s, g, r in at_start_cases()]


def test_target_at_the_start_costs_the_direct_path_for_any_start():
    worse = []
    for start, goal, r in AT_START:
        direct = dubtour.shortest_length(start, goal, r)
        res = solve_tour(start, goal, start[:2], r)
        if abs(res.infimum_length - direct) > 1e-9 * max(1.0, r):
            worse.append((start, r, res.infimum_length, direct))
    assert not worse


def test_solver_L_is_the_kernel_L_at_degenerate_headings():
    bad = []
    cases = [(s, g, s[:2], r, s[2]) for s, g, r in AT_START]
    cases += [(c["start"], c["goal"], c["target"], c["r"], c["heading"]) for c in CIRCLE]
    for start, goal, target, r, h in cases:
        problem = TourProblem.build(start, goal, target, r)
        ours = tour_length(start, goal, target, r, 0.0, 0.0, h)[0]
        theirs = float(problem.length(h % TWO_PI))
        if not abs(ours - theirs) <= 1e-9 * max(1.0, r):
            bad.append((tuple(np.round(start, 4)), r, theirs, ours))
    assert not bad


@pytest.mark.parametrize("depart", [-1e-12, -0.1, -1.0])
def test_approach_zero_with_negative_depart_is_refused(depart):
    with pytest.raises(dubtour.DubtourError, match=r"approach \+ depart"):
        call(approach=0.0, depart=depart)


def test_zero_length_segment_with_look_ahead_is_a_tour():
    """approach = -depart > 0: the segment has length 0 but sits before the target."""
    res = check_answer_or_refusal(GOOD["start"], GOOD["goal"], GOOD["target"], 1.0, 0.7, -0.7)
    assert res is not None
    a, b = (np.ravel(x) for x in res.segment)
    assert np.allclose(a, b)
    assert math.dist(a[:2], GOOD["target"]) == pytest.approx(0.7, abs=1e-12)
