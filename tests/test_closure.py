"""Closure: flying a path's segments (or its control history) must land on the goal state.

Two oracles. (a) The closed-form motion of :mod:`dubtour.motion` applied segment by segment, on
many pairs and on every word, also through the :class:`dubtour.DubinsPath` API. (b) A general
ODE integrator (scipy's ``solve_ivp``) driven only by the control history ``path.controls()``,
which knows nothing of arcs, circles or words.

Positions are compared with a tolerance scaled by (1 + path length); headings are compared through
(cos, sin), never as raw angles (a raw comparison lets a 2 pi wrap hide, or a pi error pass).
"""

from __future__ import annotations

import numpy as np
import pytest

import dubtour
from dubtour.motion import advance
from dubtour.words import CURVATURE, WORDS

TOL = 1e-9
RADII = np.array([0.3, 1.0, 7.5, 250.0])


def random_pairs(rng: np.random.Generator, n: int, radii=RADII):
    """n pairs and radii: positions within +-3r, a few far pairs, headings well outside [0, 2pi)."""
    r = rng.choice(radii, n)
    q0 = np.empty((n, 3))
    q1 = np.empty((n, 3))
    q0[:, :2] = rng.uniform(-3.0, 3.0, (n, 2)) * r[:, None]
    q1[:, :2] = rng.uniform(-3.0, 3.0, (n, 2)) * r[:, None]
    far = rng.random(n) < 0.2
    q1[far, :2] *= rng.uniform(2.0, 15.0, (int(far.sum()), 1))
    q0[:, 2] = rng.uniform(-10.0, 10.0, n)
    q1[:, 2] = rng.uniform(-10.0, 10.0, n)
    return q0, q1, r


def landing_errors(end: np.ndarray, goal: np.ndarray, length: np.ndarray):
    """(position error / (1 + length), heading error as a chord on the unit circle)."""
    pos = np.hypot(end[..., 0] - goal[..., 0], end[..., 1] - goal[..., 1]) / (1.0 + length)
    head = np.hypot(np.cos(end[..., 2]) - np.cos(goal[..., 2]),
                    np.sin(end[..., 2]) - np.sin(goal[..., 2]))
    return pos, head


def fly_table(q0: np.ndarray, word_index: np.ndarray, params: np.ndarray, r: np.ndarray):
    """Fly the normalised segments params (n, 3) of words word_index (n,) with motion.advance."""
    k = CURVATURE[word_index]
    x, y, h = q0[:, 0], q0[:, 1], q0[:, 2]
    for i in range(3):
        x, y, h = advance(x, y, h, k[:, i], params[:, i] * r, r)
    return np.stack([x, y, h], axis=-1)


def assert_lands(end, goal, length, what):
    pos, head = landing_errors(end, goal, length)
    worst = int(np.argmax(np.maximum(pos, head)))
    assert pos[worst] <= TOL and head[worst] <= TOL, (
        f"{what}: pair {worst} ends at {end[worst].tolist()}, goal {goal[worst].tolist()} "
        f"(position error {pos[worst]:.3g}, heading error {head[worst]:.3g})"
    )


# ---------------------------------------------------------------------------------------------
# (a) closed-form motion


def test_shortest_path_lands_on_goal_closed_form():
    rng = np.random.default_rng(20240)
    q0, q1, r = random_pairs(rng, 20_000)
    index, params = dubtour.shortest_table(q0, q1, r)
    assert np.all(index >= 0), "with all six words some word always exists"
    assert np.all(np.isfinite(params)) and np.all(params >= 0)
    ccc = np.isin(index, [4, 5])
    assert np.all(params[:, [0, 2]] < 2 * np.pi), "turn angles are normalised into [0, 2 pi)"
    assert np.all(params[ccc, 1] < 2 * np.pi)
    end = fly_table(q0, index, params, r)
    assert_lands(end, q1, r * params.sum(axis=1), "shortest path")


@pytest.mark.parametrize("word", WORDS)
def test_every_candidate_word_lands_on_goal_closed_form(word):
    rng = np.random.default_rng([7, WORDS.index(word)])
    q0, q1, r = random_pairs(rng, 20_000)
    table = dubtour.segment_table(q0, q1, r)
    i = WORDS.index(word)
    rows = table[:, i, :]
    exists = ~np.isnan(rows).any(axis=1)
    # The same-side CSC words exist for every pair; the others for a good share of the sample.
    assert exists.mean() > (0.999 if word in ("LSL", "RSR") else 0.3)
    end = fly_table(q0[exists], np.full(int(exists.sum()), i), rows[exists], r[exists])
    assert_lands(end, q1[exists], r[exists] * rows[exists].sum(axis=1), word)
    if word in ("RLR", "LRL"):
        # Dubins: the middle arc of an optimal CCC word is longer than pi; the kernel picks it.
        p = rows[exists, 1]
        assert np.all((p >= np.pi - 1e-6) | (p == 0.0))


@pytest.mark.slow
def test_path_object_end_and_state_at_land_on_goal():
    rng = np.random.default_rng(5)
    q0, q1, r = random_pairs(rng, 1_500)
    for a, b, rad in zip(q0, q1, r, strict=True):
        path = dubtour.shortest_path(a, b, rad)
        for end in (np.array(path.end), path.state_at(path.length), path.sample(rad)[-1]):
            assert_lands(end[None], b[None], np.array([path.length]), f"{a} -> {b} r={rad}")
        # segments and params agree, and the length is their sum
        assert sum(s.length for s in path.segments) == pytest.approx(path.length, rel=1e-12)
        assert np.allclose(path.segment_lengths, np.array(path.params) * rad, rtol=1e-12)


def test_candidates_land_on_goal_through_path_api():
    rng = np.random.default_rng(6)
    q0, q1, r = random_pairs(rng, 300)
    for a, b, rad in zip(q0, q1, r, strict=True):
        paths = dubtour.candidates(a, b, rad)
        assert set(paths) == set(WORDS)
        best = dubtour.shortest_path(a, b, rad)
        lengths = [p.length for p in paths.values() if p is not None]
        assert best.length == pytest.approx(min(lengths), rel=1e-12, abs=1e-12)
        for word, path in paths.items():
            if path is None:
                continue
            assert path.word == word
            assert_lands(np.array(path.end)[None], b[None], np.array([path.length]), word)


def test_state_at_is_continuous_across_segment_junctions():
    """Just before and just after each junction the states agree (no jump between segments)."""
    rng = np.random.default_rng(8)
    q0, q1, r = random_pairs(rng, 400)
    for a, b, rad in zip(q0, q1, r, strict=True):
        path = dubtour.shortest_path(a, b, rad)
        bounds = np.cumsum(path.segment_lengths)[:2]
        eps = 1e-7 * rad
        before = path.state_at(bounds - eps)
        after = path.state_at(bounds + eps)
        # over 2 eps of arc the position moves <= 2 eps and the heading turns <= 2 eps / r
        step = np.abs(after - before)
        slack = 1e-12 * (1.0 + np.abs(before))
        assert np.all(step[:, :2] <= 2.0 * eps * (1 + 1e-6) + slack[:, :2])
        assert np.all(step[:, 2] <= 2.0 * eps / rad * (1 + 1e-6) + slack[:, 2])


# ---------------------------------------------------------------------------------------------
# (b) an independent integrator driven by the control history


def integrate_controls(q0, controls, speed: float) -> np.ndarray:
    """x' = v cos th, y' = v sin th, th' = omega, one solve_ivp per constant-control piece."""
    scipy_integrate = pytest.importorskip("scipy.integrate")
    state = np.array(q0, dtype=float)
    for piece in controls:
        if piece.duration == 0.0:
            continue
        omega = piece.turn_rate

        def rhs(_t, s, omega=omega):
            return [speed * np.cos(s[2]), speed * np.sin(s[2]), omega]

        sol = scipy_integrate.solve_ivp(
            rhs, (0.0, piece.duration), state, method="DOP853", rtol=1e-12, atol=1e-12
        )
        assert sol.success, sol.message
        state = sol.y[:, -1]
    return state


def test_control_history_integrates_to_goal():
    rng = np.random.default_rng(99)
    q0, q1, r = random_pairs(rng, 50, radii=np.array([0.5, 1.0, 3.0]))
    checked = 0
    for n, (a, b, rad) in enumerate(zip(q0, q1, r, strict=True)):
        speed = (0.7, 1.0, 23.0)[n % 3]  # time != length: the controls must scale with speed
        best = dubtour.shortest_path(a, b, rad)
        paths = dubtour.candidates(a, b, rad)
        assert paths[best.word] is not None
        assert paths[best.word].length == pytest.approx(best.length, rel=1e-12, abs=1e-12)
        for word, path in paths.items():
            if path is None:
                continue
            controls = path.controls(speed)
            assert len(controls) == 3
            # |omega| <= v / r, and the letter decides the sign of the turn rate
            for letter, piece in zip(word, controls, strict=True):
                expected = {"L": 1.0, "S": 0.0, "R": -1.0}[letter] * speed / rad
                assert piece.turn_rate == pytest.approx(expected, rel=1e-12, abs=0.0)
                assert piece.duration >= 0.0
            total_time = sum(c.duration for c in controls)
            assert total_time * speed == pytest.approx(path.length, rel=1e-12, abs=1e-15)
            end = integrate_controls(a, controls, speed)
            assert_lands(end[None], b[None], np.array([path.length]), f"{word} {a}->{b} r={rad}")
            checked += 1
    assert checked >= 50 * 3
