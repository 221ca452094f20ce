"""The paper's Section VI scenarios (SPEC section 3), reproduced to 4 digits.

Reference values are the independently checked ones of SPEC section 3 (la = 1, lb = -0.5, r = 1,
CCC-only legs as in the paper): the paper printed the legs-only lengths and attached them to the
wrong scenarios. Everything else here is checked against an independent evaluation of L(alpha)
built from :func:`dubtour.shortest_length` on constraint states made by the test.
"""

from __future__ import annotations

import numpy as np
import pytest
from oracle import tour_length as oracle_length

from dubtour.tour import solve_tour

TWO_PI = 2.0 * np.pi
LA, LB, R = 1.0, -0.5, 1.0
DIGITS = 5e-5  # "to 4 digits": the value rounds to the reference

SCENARIOS = {
    # Fig. 1(d) geometry: a smooth (stationary) minimum.
    "d": dict(start=(0.0, 0.0, 3 * np.pi / 2), goal=(1.0, 0.0, 3 * np.pi / 2),
              target=(-0.4, 0.0), alpha=0.9843, total=11.9603, legs=11.4603,
              optimum="stationary"),
    # Fig. 1(e3) geometry: the minimum is a one-sided limit at a discontinuity of L.
    "e3": dict(start=(0.0, 0.0, np.pi / 2), goal=(0.0, -1.0, -np.pi / 2),
               target=(0.5, -0.5), alpha=0.3516, total=12.4636, legs=11.9636,
               optimum="breakpoint"),
}


def solve(name, words="ccc", method="exact", **kw):
    s = SCENARIOS[name]
    return solve_tour(s["start"], s["goal"], s["target"], R, approach=LA, depart=LB,
                      words=words, method=method, **kw)


def tour_length(name, alpha, words="ccc"):
    """Independent L(alpha) of a scenario (tests/oracle.py: legs by dubtour.shortest_length)."""
    s = SCENARIOS[name]
    return oracle_length(s["start"], s["goal"], s["target"], R, LA, LB, alpha, words)


GRID = np.arange(10**5) * (TWO_PI / 10**5)


def angle_gap(a, b):
    return abs(float(np.angle(np.exp(1j * (a - b)))))


@pytest.mark.parametrize("name", SCENARIOS)
def test_reproduces_spec_values(name):
    s = SCENARIOS[name]
    res = solve(name)
    assert abs(res.heading - s["alpha"]) < DIGITS, res.heading
    assert abs(res.length - s["total"]) < DIGITS, res.length
    assert abs(res.legs_length - s["legs"]) < DIGITS, res.legs_length
    assert res.length - res.legs_length == pytest.approx(LA + LB, abs=1e-12)
    assert res.optimum == s["optimum"]
    assert res.inbound.word in ("RLR", "LRL") and res.outbound.word in ("RLR", "LRL")
    # The reported length is L at the reported heading, and no sampled heading does better.
    assert abs(res.length - tour_length(name, res.heading)[0]) <= 1e-9
    assert res.length <= tour_length(name, GRID).min() + 1e-9


def test_smooth_minimum_is_stationary():
    """Scenario (d): L is smooth around alpha* and its slope vanishes there."""
    res = solve("d")
    a = res.heading
    assert all(angle_gap(b.alpha, a) > 1e-3 for b in res.breakpoints)
    h = 1e-5
    left, mid, right = tour_length("d", [a - h, a, a + h])
    assert abs((right - left) / (2 * h)) < 1e-4
    assert left > mid and right > mid  # a strict local minimum
    curvature = (left - 2 * mid + right) / h**2
    assert curvature > 0


def test_breakpoint_minimum_is_a_one_sided_limit():
    """Scenario (e3): alpha* is a reported breakpoint, L jumps there, and alpha* is its low side."""
    res = solve("e3")
    near = [b for b in res.breakpoints if angle_gap(b.alpha, res.infimum_heading) <= 1e-9]
    assert near, [(b.alpha, b.kind) for b in res.breakpoints]
    bp = min(near, key=lambda b: min(b.left, b.right))
    assert bp.kind in ("wrap", "appear", "disappear")
    assert min(bp.left, bp.right) == pytest.approx(res.infimum_length, abs=1e-9)
    assert abs(bp.right - bp.left) > 1.0  # a real discontinuity, not a kink
    # Independently: approaching from the good side L decreases to L*, the other side is higher.
    h = 1e-6
    good, bad = (-1, 1) if bp.left < bp.right else (1, -1)
    l_good = tour_length("e3", res.infimum_heading + good * np.array([1e-3, h]))
    assert l_good[0] > l_good[1] > res.infimum_length - 1e-9
    assert tour_length("e3", res.infimum_heading + bad * h)[0] > res.infimum_length + 1.0
    # The reported heading is a little inside the good side, at a small cost.
    assert 0 < res.margin < 1e-4
    assert angle_gap(res.heading, res.infimum_heading + good * res.margin) < 1e-15
    assert 0 <= res.margin_cost <= 1e-5 * res.infimum_length


@pytest.mark.parametrize("name", SCENARIOS)
def test_all_words_never_worse_than_ccc(name):
    ccc = solve(name, "ccc")
    full = solve(name, "all")
    assert full.length <= ccc.length + 1e-9
    assert full.length <= tour_length(name, GRID, "all").min() + 1e-9
    assert abs(full.length - tour_length(name, full.heading, "all")[0]) <= 1e-9


@pytest.mark.parametrize("words", ["ccc", "all"])
@pytest.mark.parametrize("name", SCENARIOS)
def test_paper_method_reaches_the_exact_optimum(name, words):
    exact = solve(name, words)
    paper = solve(name, words, method="paper")
    assert paper.method == "paper"
    assert angle_gap(paper.heading, exact.heading) <= 1e-6, (paper.heading, exact.heading)
    assert abs(paper.length - exact.length) <= 1e-9, (paper.length, exact.length)
    assert paper.optimum == exact.optimum
    assert abs(paper.length - tour_length(name, paper.heading, words)[0]) <= 1e-9


@pytest.mark.parametrize("words", ["ccc", "all"])
@pytest.mark.parametrize("name", SCENARIOS)
def test_grid_method_is_within_grid_resolution(name, words):
    n = 10_000
    step = TWO_PI / n
    exact = solve(name, words)
    grid = solve(name, words, method="grid", grid=n)
    assert grid.method == "grid"
    # It is the best of its own samples (recomputed independently) ...
    own = tour_length(name, np.arange(n) * step, words)
    assert abs(grid.length - own.min()) <= 1e-9
    # ... never better than the exact optimum, and one grid step from it.
    assert grid.length >= exact.length - 1e-9
    assert angle_gap(grid.heading, exact.heading) <= step
    assert grid.length - exact.length <= 1e-3
