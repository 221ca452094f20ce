"""The exact touring solver against an independent dense grid, on hundreds of random problems.

The oracle (tests/oracle.py, shared by the tour tests) never goes through
:class:`dubtour.tour.TourProblem`: for every heading alpha it builds the constraint states itself,

    u = (cos alpha, sin alpha),  A = (T - approach u, alpha),  B = (T + depart u, alpha),
    L(alpha) = D(S, A) + approach + depart + D(B, G),

with D = :func:`dubtour.shortest_length` (the Dubins core, checked against OMPL elsewhere), on
the 10^5 headings k 2 pi / 10^5. The exact solver claims the global minimum, so its length must
be <= the grid minimum (plus rounding), and must equal L recomputed this way at its own heading.

Problems: radius 1 half of the time (0.4, 2.5 and 12 otherwise), start, goal and target in a box
of +-3 radii, headings anywhere in [-pi, 3 pi); the three constraint cases of the paper
(approach = depart = 0; both positive; approach > 0 > depart with approach + depart >= 0), each
with the paper's CCC-only words and with all six. CCC-only problems sometimes have no tour at any
heading (a leg's circles too far apart); then the solver must refuse with a DubtourError and the
grid minimum must be inf. A few problems are built far apart on purpose so that this case is
always exercised.
"""

from __future__ import annotations

import functools

import numpy as np
import pytest
from oracle import CASES, RADII, problem_length, random_tour

import dubtour
from dubtour.tour import TourProblem, solve_tour

TWO_PI = 2.0 * np.pi
GRID = 10**5
ALPHA = np.arange(GRID) * (TWO_PI / GRID)
TOL = 1e-9
PER_CELL = 90  # problems per (case, words) cell: 3 * 2 * 90 = 540 random problems
FAR = 12  # extra CCC-only problems with no tour at all


def _random_problem(rng, case, words, index):
    return random_tour(rng, case, words, index)


def _far_problem(rng, index):
    """CCC-only with the start far from the target: no inbound CCC word at any heading.

    A CCC word needs its end circles within 4 r; the circles are within r of S and of A, and
    |S - A| >= |S - T| - approach > 6 r here.
    """
    r = float(rng.choice(RADII))
    la = float(rng.uniform(0.0, 1.0) * r)
    direction = rng.uniform(0, TWO_PI)
    target = rng.uniform(-r, r, 2)
    start = np.array([*(target + (6.5 * r + la) * np.array([np.cos(direction),
                                                               np.sin(direction)])),
                      rng.uniform(0, TWO_PI)])
    goal = np.array([*rng.uniform(-3 * r, 3 * r, 2), rng.uniform(0, TWO_PI)])
    return dict(id=f"{index}-far-ccc-r{r:g}", start=start, goal=goal, target=target, radius=r,
                approach=la, depart=0.0, words="ccc")


def _problems():
    rng = np.random.default_rng(20041214)
    out = []
    for case in CASES:
        for words in ("ccc", "all"):
            for _ in range(PER_CELL):
                out.append(_random_problem(rng, case, words, len(out)))
    for _ in range(FAR):
        out.append(_far_problem(rng, len(out)))
    return out


PROBLEMS = _problems()


def _solve(p, **kw):
    return solve_tour(p["start"], p["goal"], p["target"], p["radius"], approach=p["approach"],
                      depart=p["depart"], words=p["words"], **kw)


def test_the_problem_set_covers_every_case():
    assert len(PROBLEMS) >= 500
    for case in CASES:
        for words in ("ccc", "all"):
            n = sum(1 for p in PROBLEMS if f"-{case}-{words}-" in p["id"])
            assert n == PER_CELL, (case, words, n)
    look = [p for p in PROBLEMS if "look-ahead" in p["id"]]
    assert all(p["approach"] > 0 > p["depart"] and p["approach"] + p["depart"] >= 0
               for p in look if p["depart"] != 0)
    assert {p["radius"] for p in PROBLEMS} == set(RADII)


@pytest.mark.slow
@pytest.mark.parametrize("p", PROBLEMS, ids=[p["id"] for p in PROBLEMS])
def test_exact_is_at_most_the_grid_minimum(p):
    grid = problem_length(p, ALPHA)
    best = float(grid.min())
    la, lb = p["approach"], p["depart"]
    if not np.isfinite(best):
        # No allowed word connects a leg at any heading: a clear refusal, not a bogus tour.
        with pytest.raises(dubtour.DubtourError, match="words"):
            _solve(p)
        return
    try:
        res = _solve(p)
    except dubtour.DubtourError as err:  # pragma: no cover - a failure, shown with context
        pytest.fail(f"solver refused ({err}) but the grid has a tour of length {best}")
    assert 0.0 <= res.heading < TWO_PI
    assert res.method == "exact"
    assert res.optimum in ("stationary", "breakpoint")
    # Globally optimal: never worse than any of the 10^5 sampled headings.
    assert res.infimum_length <= best + TOL, (
        f"exact {res.infimum_length!r} at alpha={res.infimum_heading!r} is worse than the "
        f"grid minimum "
        f"{best!r} at alpha={ALPHA[int(np.argmin(grid))]!r}"
    )
    # The reported length is L at the reported heading, recomputed independently.
    again = float(problem_length(p, res.heading)[0])
    assert abs(res.length - again) <= TOL, (res.length, again, res.heading)
    again = float(problem_length(p, res.infimum_heading)[0])
    assert abs(res.infimum_length - again) <= TOL, (res.infimum_length, again)
    # A breakpoint optimum is reported a margin inside its good side, at a bounded cost.
    assert 0 <= res.margin_cost <= 1e-4 * (1 + res.infimum_length)
    if res.optimum == "stationary":
        assert res.margin == 0.0 and res.heading == res.infimum_heading
    assert abs(res.legs_length - (res.length - (la + lb))) <= TOL
    assert abs(res.inbound.length + res.outbound.length - res.legs_length) <= TOL
    allowed = dubtour.parse_words(p["words"])
    assert res.inbound.word in allowed and res.outbound.word in allowed
    if p["words"] == "all":
        # The tour is a path from S to G: never shorter than the shortest path itself.
        direct = dubtour.shortest_length(p["start"], p["goal"], p["radius"])
        assert res.length >= direct - TOL


@pytest.mark.slow
@pytest.mark.parametrize("p", PROBLEMS[::6], ids=[p["id"] for p in PROBLEMS[::6]])
def test_solver_L_is_the_independent_L(p):
    """TourProblem.length (what the solvers minimise) is L as computed here, heading by heading."""
    problem = TourProblem.build(p["start"], p["goal"], p["target"], p["radius"], p["approach"],
                                p["depart"], p["words"])
    alpha = ALPHA[::10]
    ours = problem_length(p, alpha)
    theirs = np.asarray(problem.length(alpha))
    assert np.array_equal(np.isfinite(ours), np.isfinite(theirs))
    fin = np.isfinite(ours)
    err = np.abs(ours[fin] - theirs[fin])
    assert err.size == 0 or err.max() <= TOL, (float(err.max()), alpha[fin][np.argmax(err)])


def test_some_ccc_problems_have_no_tour():
    """The refusal branch above is really exercised (and only for CCC-only problems)."""
    none = [p["id"] for p in PROBLEMS if not np.isfinite(problem_length(p, ALPHA[::50]).min())]
    assert len(none) >= FAR
    assert all("-ccc-" in i for i in none)


@functools.cache
def _on_path_problems(where):
    """Target on the shortest path S -> G: the best tour is that path, L* = D(S, G).

    ``where``: "straight" (approach = depart = 0, T inside the path's straight segment),
    "segment" (the whole constraint segment inside the straight segment, approach and depart
    > 0) or "arc" (approach = depart = 0, T inside the first or the last arc, i.e. on a turning
    circle of the start or of the goal: a degenerate tour, where L* sits at an isolated heading).
    """
    rng = np.random.default_rng({"straight": 7, "segment": 8, "arc": 9}[where])
    out = []
    while len(out) < ON_PATH:
        r = float(rng.choice(RADII))
        start = np.array([*rng.uniform(-3 * r, 3 * r, 2), rng.uniform(0, TWO_PI)])
        goal = np.array([*rng.uniform(-3 * r, 3 * r, 2), rng.uniform(0, TWO_PI)])
        path = dubtour.shortest_path(start, goal, r)
        t, p, q = path.segment_lengths
        la = lb = 0.0
        if where == "arc":
            first = len(out) % 2 == 0
            arc = t if first else q
            if arc < 0.2 * r:
                continue
            s = rng.uniform(0.1, 0.9) * arc + (0.0 if first else t + p)
        else:
            if path.word[1] != "S" or p < 0.5 * r:
                continue
            if where == "segment":
                la, lb = (float(v) for v in rng.uniform(0.05, 0.45, 2) * p)
            s = t + la + rng.uniform(0.05, 0.95) * (p - la - lb)
        x, y, h = path.state_at(s)
        out.append(dict(id=f"on-{where}-{len(out)}-{path.word}", start=start, goal=goal,
                        target=np.array([x, y]), radius=r, approach=la, depart=lb,
                        words="all", direct=path.length))
    return out


ON_PATH = 20  # problems of each kind (made when first asked for, not at import)


@pytest.mark.parametrize("k", range(ON_PATH))
@pytest.mark.parametrize("where", ["straight", "segment"])
def test_target_on_the_shortest_path_costs_nothing_extra(where, k):
    p = _on_path_problems(where)[k]
    res = _solve(p)
    # Lower bound: any tour is a path S -> G. Upper bound: the shortest path itself is a tour.
    assert abs(res.infimum_length - p["direct"]) <= 1e-8 * (1 + p["direct"]), (
        res.infimum_length, p["direct"])


def test_target_on_an_arc_of_the_shortest_path_costs_nothing_extra():
    worse = []
    for p in _on_path_problems("arc"):
        res = _solve(p)
        if abs(res.infimum_length - p["direct"]) > 1e-8 * (1 + p["direct"]):
            worse.append((p["id"], res.infimum_length, p["direct"]))
    assert not worse
