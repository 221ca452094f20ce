"""Knife-edge optima: a breakpoint optimum is reported where other implementations agree.

Where the single-target optimum is a breakpoint of L (an arc of a leg wrapping through 0, a
word appearing or disappearing), the infimum sits exactly on the discontinuity: an arc of 0
(a full turn just beside it) or a word whose existence quantity is 0. OMPL evaluates it alike,
but code that wraps angles with a plain ``% (2 pi)`` and tests existence strictly (the naive
evaluation of ``oracle.naive_words``, written for the tests) finds a full circle more or no
word. dubtour reports a heading a margin inside the feasible side instead, and keeps the
infimum in ``infimum_heading`` / ``infimum_length``.

On 7,500 random problems (the three constraint cases; all words, and CCC or CSC only), of
which more than 1000 with all words and more than 1000 with CCC or CSC only have a breakpoint
optimum, the length at the reported heading is the length the naive evaluation gives there (to
1e-9 (1 + L)), and with all words OMPL's too (OMPL has no word filter); at the infimum's
heading OMPL agrees as well (it snaps arcs within 1e-7 of 0) but the naive evaluation
disagrees on most of them, which is what the move is for. The move costs at most 1e-4 (1 + L).
"""

from __future__ import annotations

import json

import numpy as np
import pytest
from click.testing import CliRunner
from oracle import angle_gap, naive_tour_length, random_tours

import dubtour
from dubtour.cli import main
from dubtour.words import parse_words

ob = pytest.importorskip("ompl.base")

N = 7500  # problems; breakpoint optima: ~30 % with all words, ~90 % CCC, ~35 % CSC
TOL = 1e-9


def _arrays(problems):
    return {k: np.array([p[k] for p in problems]) for k in
            ("start", "goal", "target", "radius", "approach", "depart")}


@pytest.fixture(scope="module")
def solved():
    problems = random_tours(np.random.default_rng(2004), N,
                            words=("all", "all", "all", "ccc", "csc"))
    a = _arrays(problems)
    out = dubtour.solve_tours(a["start"], a["goal"], a["target"], a["radius"],
                              approach=a["approach"], depart=a["depart"],
                              words=[p["words"] for p in problems])
    return problems, out


def _ompl_length(p, alpha, spaces):
    r = p["radius"]
    if r not in spaces:
        spaces[r] = ob.DubinsStateSpace(r, False)
    space = spaces[r]
    # states from allocState are reused, never freeState'd (that crashes OMPL 2.0.1's bindings)
    s, e = space.allocState(), space.allocState()
    u = np.array([np.cos(alpha), np.sin(alpha)])
    a = p["target"] - p["approach"] * u
    b = p["target"] + p["depart"] * u
    total = p["approach"] + p["depart"]
    for q0, q1 in ((p["start"], (*a, alpha)), ((*b, alpha), p["goal"])):
        s.setX(q0[0])
        s.setY(q0[1])
        s.setYaw(q0[2])
        e.setX(q1[0])
        e.setY(q1[1])
        e.setYaw(q1[2])
        total += space.distance(s, e)
    return total


def _naive(p, alpha):
    return naive_tour_length(p["start"], p["goal"], p["target"], p["radius"], p["approach"],
                             p["depart"], alpha, parse_words(p["words"]))


@pytest.mark.slow
def test_breakpoint_optima_survive_ompl_and_naive_code(solved):
    problems, out = solved
    at = np.flatnonzero(out["optimum"] == "breakpoint")
    every = np.array([problems[i]["words"] == "all" for i in at])
    assert every.sum() >= 1000 and (~every).sum() >= 1000, (every.sum(), (~every).sum())
    spaces: dict = {}
    naive_off_at_infimum = 0
    for i in at:
        p = problems[i]
        h, length, inf_h, inf_l = (float(out[k][i]) for k in
                                   ("heading", "length", "infimum_heading", "infimum_length"))
        scale = 1.0 + length
        # the move: small, into the feasible side, and cheap
        assert 0 < angle_gap(h, inf_h) < 1e-3, p["id"]
        assert inf_l <= length <= inf_l + 1e-4 * (1 + inf_l), p["id"]
        # others evaluate the reported heading alike
        naive = _naive(p, h)
        assert abs(naive - length) <= TOL * scale, (p["id"], naive, length)
        if p["words"] == "all":
            ompl = _ompl_length(p, h, spaces)
            assert abs(ompl - length) <= TOL * scale, (p["id"], ompl, length)
            # OMPL snaps rounding-sized arcs, so it agrees at the infimum too
            assert abs(_ompl_length(p, inf_h, spaces) - inf_l) <= TOL * (1 + inf_l), p["id"]
        # naive code does not
        naive_off_at_infimum += not abs(_naive(p, inf_h) - inf_l) <= TOL * (1 + inf_l)
    # what the move is for: measured 1,600 of 2,000 (seed 2004) at the infimum
    assert naive_off_at_infimum >= at.size // 4, (naive_off_at_infimum, at.size)


@pytest.mark.slow
def test_stationary_optima_are_not_moved(solved):
    problems, out = solved
    st = out["optimum"] == "stationary"
    assert st.sum() >= 1000
    assert np.array_equal(out["heading"][st], out["infimum_heading"][st])
    np.testing.assert_allclose(out["length"][st], out["infimum_length"][st], rtol=1e-14)


@pytest.mark.slow
def test_solve_tour_reports_the_same_move(solved):
    problems, out = solved
    at = np.flatnonzero(out["optimum"] == "breakpoint")[:40]
    for i in at:
        p = problems[i]
        r = dubtour.solve_tour(p["start"], p["goal"], p["target"], p["radius"],
                               approach=p["approach"], depart=p["depart"], words=p["words"])
        assert r.optimum == "breakpoint"
        assert r.heading == pytest.approx(out["heading"][i], abs=1e-12)
        assert r.infimum_heading == pytest.approx(out["infimum_heading"][i], abs=1e-12)
        assert r.infimum_length == pytest.approx(out["infimum_length"][i], abs=1e-12)
        assert r.margin == pytest.approx(angle_gap(r.heading, r.infimum_heading), abs=1e-15)
        assert r.margin_cost == pytest.approx(r.length - r.infimum_length, abs=1e-15)
        assert abs(r.length - _naive(p, r.heading)) <= TOL * (1 + r.length)
        d = r.to_dict()
        assert d["heading"] == r.heading and d["infimum_heading"] == r.infimum_heading
        assert d["margin"] == r.margin and d["margin_cost"] == r.margin_cost


def test_stationary_result_keeps_its_meaning():
    r = dubtour.solve_tour((0, 0, 3 * np.pi / 2), (1, 0, 3 * np.pi / 2), (-0.4, 0), 1.0,
                           approach=1.0, depart=-0.5, words="ccc")
    assert r.optimum == "stationary"
    assert r.heading == r.infimum_heading and r.length == r.infimum_length
    assert r.margin == 0.0 and r.margin_cost == 0.0


E3 = ["--start", "0,0,90", "--goal", "0,-1,-90", "--target", "0.5,-0.5", "--radius", "1",
      "--approach", "1", "--depart", "-0.5", "--words", "ccc"]


def test_cli_tour_reports_the_margin():
    run = CliRunner().invoke(main, ["tour", *E3, "--json"])
    assert run.exit_code == 0, run.output
    doc = json.loads(run.output)
    assert doc["optimum"] == "breakpoint"
    assert 0 < doc["margin"] < 1e-4 and 0 <= doc["margin_cost"] < 1e-4
    assert abs(doc["infimum_length"] - 12.4636) < 1e-4
    assert doc["length"] - doc["infimum_length"] == pytest.approx(doc["margin_cost"], abs=1e-15)
    assert doc["infimum_heading_deg"] == pytest.approx(np.degrees(doc["infimum_heading"]))
    text = CliRunner().invoke(main, ["tour", *E3])
    assert text.exit_code == 0, text.output
    assert "infimum" in text.output and "margin" in text.output
