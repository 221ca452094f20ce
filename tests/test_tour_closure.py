"""The three pieces of an optimal tour connect, and its control history flies S -> A -> B -> G.

Two checks on random problems (all three constraint cases, CCC-only and all words):

- Geometry: inbound starts at S and ends at the entry state A = (T - approach u, alpha); the
  constraint segment from A to B = (T + depart u, alpha) has heading alpha, length
  approach + depart and passes through T at signed distance ``approach`` from A; outbound starts
  at B and ends at G. A and B are built here from the reported heading, not taken from dubtour.
- Flight: the whole control history (inbound controls, a straight piece of duration
  (approach + depart) / v, outbound controls) is integrated with scipy's ``solve_ivp`` from S,
  piece by piece; the integrator knows nothing of words or circles. It must pass through A at
  t = |inbound| / v, through B at t = (|inbound| + approach + depart) / v, and land on G.

Headings are compared through (cos, sin), never as raw angles, to 1e-9; positions to 1e-9 in
units of max(1, r). The radius scale is needed: the Dubins kernel snaps an arc within
WRAP_SNAP = 1e-10 rad of a full turn to 0, and an optimum at a "wrap" breakpoint sits exactly at
that snap threshold (the wrap is bracketed on the snapped values), so the leg's end can miss A by
up to 1e-10 rad of heading, i.e. 1e-10 r of position (seen: 1.2e-9 with r = 12, problem 7).
"""

from __future__ import annotations

import functools

import numpy as np
import pytest
from oracle import CASES, SHORT, random_tour
from scipy.integrate import solve_ivp

import dubtour
from dubtour.tour import solve_tour

TWO_PI = 2.0 * np.pi
TOL = 1e-9


N = 50  # problems with a tour (made when first asked for, not at import)


@functools.cache
def _problems(n=N):
    rng = np.random.default_rng(31)
    out = []
    while len(out) < n:
        i = len(out)
        case = CASES[i % 3]
        words = "ccc" if (i // 3) % 2 == 0 else "all"
        p = random_tour(rng, case, words, i)
        p["speed"] = speed = float(rng.choice([1.0, 0.7, 3.0]))
        try:
            p["result"] = solve_tour(p["start"], p["goal"], p["target"], p["radius"],
                                     approach=p["approach"], depart=p["depart"], words=words)
        except dubtour.DubtourError:
            continue  # a CCC-only problem with no tour: covered in test_tour_random.py
        p["id"] = f"{i}-{SHORT[case]}-{words}-r{p['radius']:g}-v{speed:g}"
        out.append(p)
    return out




def _entry_exit(p):
    alpha = p["result"].heading
    u = np.array([np.cos(alpha), np.sin(alpha)])
    a = np.array([*(p["target"] - p["approach"] * u), alpha])
    b = np.array([*(p["target"] + p["depart"] * u), alpha])
    return a, b, u


def assert_same_state(got, want, what, scale):
    got = np.asarray(got, dtype=float)
    want = np.asarray(want, dtype=float)
    pos = float(np.hypot(got[0] - want[0], got[1] - want[1]))
    head = float(np.hypot(np.cos(got[2]) - np.cos(want[2]), np.sin(got[2]) - np.sin(want[2])))
    assert pos <= TOL * scale and head <= TOL, (
        f"{what}: got {got.tolist()}, want {want.tolist()} (position error {pos:.3g}, "
        f"heading chord {head:.3g})"
    )


@pytest.mark.parametrize("k", range(N))
def test_pieces_connect(k):
    p = _problems()[k]
    res = p["result"]
    a, b, u = _entry_exit(p)
    la, lb = p["approach"], p["depart"]
    k = max(1.0, p["radius"])
    assert_same_state(res.inbound.start, p["start"], "inbound start", k)
    assert_same_state(res.inbound.end, a, "inbound end vs entry A", k)
    assert_same_state(res.outbound.start, b, "outbound start vs exit B", k)
    assert_same_state(res.outbound.end, p["goal"], "outbound end", k)
    # The reported segment is the one built here.
    sa, sb = res.segment
    assert_same_state(np.ravel(sa), a, "reported entry", k)
    assert_same_state(np.ravel(sb), b, "reported exit", k)
    # A -> B is straight along u with length approach + depart, and passes through T.
    ab = b[:2] - a[:2]
    assert abs(float(np.dot(ab, u)) - (la + lb)) <= TOL
    assert abs(float(u[0] * ab[1] - u[1] * ab[0])) <= TOL
    at = p["target"] - a[:2]
    assert abs(float(u[0] * at[1] - u[1] * at[0])) <= TOL  # T on the line through A along u
    assert abs(float(np.dot(u, at)) - la) <= TOL  # at signed distance approach from A
    assert abs(float(np.hypot(*ab)) - res.problem.segment_length) <= TOL


def _fly(state, controls, speed):
    """Integrate x' = v cos th, y' = v sin th, th' = omega piece by piece; states after each."""
    out = [np.asarray(state, dtype=float)]
    for c in controls:
        if c.duration == 0.0:
            out.append(out[-1])
            continue

        def rhs(_t, q, w=c.turn_rate):
            return [speed * np.cos(q[2]), speed * np.sin(q[2]), w]

        sol = solve_ivp(rhs, (0.0, c.duration), out[-1], method="DOP853", rtol=1e-12,
                        atol=1e-12)
        assert sol.success, sol.message
        out.append(sol.y[:, -1])
    return out


@pytest.mark.parametrize("k", range(N))
def test_control_history_flies_start_to_goal(k):
    p = _problems()[k]
    res = p["result"]
    v = p["speed"]
    a, b, _ = _entry_exit(p)
    inbound = res.inbound.controls(v)
    straight = [dubtour.Control(0.0, (p["approach"] + p["depart"]) / v)]
    outbound = res.outbound.controls(v)
    controls = inbound + straight + outbound
    # Durations are lengths / v, turn rates are +-v / r or 0.
    assert sum(c.duration for c in controls) == pytest.approx(res.length / v, abs=TOL)
    for c in controls:
        assert c.turn_rate * p["radius"] / v == pytest.approx(round(c.turn_rate * p["radius"] / v),
                                                               abs=1e-12)
    states = _fly(p["start"], controls, v)
    t_a = sum(c.duration for c in inbound)
    assert t_a == pytest.approx(res.inbound.length / v, abs=TOL)
    k = max(1.0, p["radius"])
    assert_same_state(states[len(inbound)], a, f"flown state at t={t_a:.6g} vs A", k)
    assert_same_state(states[len(inbound) + 1], b, "flown state after the segment vs B", k)
    assert_same_state(states[-1], p["goal"], "flown end vs goal", k)
