"""Bounds on what the API accepts: headings, solver parameters, sampling steps, targets.

Every refusal is a :class:`dubtour.DubtourError` whose message names the field (with the row
index for a batch) and shows the value; never an OverflowError, MemoryError, TypeError or a
wrong answer.
"""

from __future__ import annotations

import math

import numpy as np
import pytest

import dubtour
from dubtour import (
    Target,
    candidates,
    segment_table,
    shortest_length,
    shortest_length_gradient,
    shortest_path,
    solve_mission,
    solve_tour,
    solve_tours,
)
from dubtour.validate import MAX_HEADING, as_heading, bad_headings, check_headings

TWO_PI = 2.0 * math.pi
HUGE = 1e15


# ------------------------------------------------------------------------------- headings

def test_huge_heading_missed_the_goal_and_is_now_refused():
    with pytest.raises(dubtour.InvalidStateError) as err:
        shortest_path((0, 0, HUGE), (4, 0, 0), 1.0)
    assert "start.heading" in str(err.value) and "1000000000000000.0" in str(err.value)


@pytest.mark.parametrize("h", [MAX_HEADING, -MAX_HEADING, 0.999 * MAX_HEADING])
def test_headings_up_to_the_bound_land_on_the_goal(h):
    p = shortest_path((0, 0, h), (4, 0, 0), 1.0)
    end = np.array(p.end)
    assert math.hypot(end[0] - 4, end[1]) < 1e-9
    assert min(end[2], TWO_PI - end[2]) < 1e-9


CALLS = {
    "shortest_length": lambda q0, q1: shortest_length(q0, q1, 1.0),
    "shortest_path": lambda q0, q1: shortest_path(q0, q1, 1.0),
    "candidates": lambda q0, q1: candidates(q0, q1, 1.0),
    "segment_table": lambda q0, q1: segment_table(q0, q1, 1.0),
    "gradient": lambda q0, q1: shortest_length_gradient(q0, q1, 1.0),
    "solve_tour": lambda q0, q1: solve_tour(q0, q1, (1, 2), 1.0),
    "solve_tours": lambda q0, q1: solve_tours(q0, q1, (1, 2), 1.0),
    "solve_mission": lambda q0, q1: solve_mission(q0, q1, [Target(1, 2)], 1.0),
}


@pytest.mark.parametrize("call", CALLS.values(), ids=CALLS)
@pytest.mark.parametrize("which", ["start", "goal"])
@pytest.mark.parametrize("h", [HUGE, -1e10, 1.0000001e5])
def test_every_state_input_refuses_huge_headings(call, which, h):
    good, bad = (0.0, 0.0, 0.5), (4.0, 1.0, h)
    q0, q1 = (bad, good) if which == "start" else (good, bad)
    with pytest.raises(dubtour.DubtourError) as err:
        call(q0, q1)
    assert f"{which}.heading" in str(err.value)
    assert repr(float(h)) in str(err.value)


def test_batches_name_the_row():
    q0 = np.zeros((5, 3))
    q0[3, 2] = -HUGE
    with pytest.raises(dubtour.InvalidStateError, match=r"start\[3\]\.heading"):
        shortest_length(q0, (4, 0, 0), 1.0)
    with pytest.raises(dubtour.InvalidStateError, match=r"start\[3\]\.heading"):
        solve_tours(q0, (4, 0, 0), (2, 1), 1.0)


@pytest.mark.parametrize("target, field", [
    (Target(1, 2, heading=HUGE), "targets[0].heading"),
    (Target(1, 2, window=(0.0, HUGE)), "targets[0].window[1]"),
    (Target(1, 2, window=(-HUGE, 0.0)), "targets[0].window[0]"),
])
def test_target_headings_are_bounded(target, field):
    with pytest.raises(dubtour.InvalidParameterError) as err:
        solve_mission((0, 0, 0), (5, 0, 0), [target], 1.0)
    assert field in str(err.value)


def test_helpers_for_batch_rows():
    assert as_heading(MAX_HEADING, "h") == MAX_HEADING
    assert bad_headings([0.0, -2e5, np.nan, 1e5]).tolist() == [False, True, False, False]
    check_headings(np.array([1.0, 2.0]), "col")
    with pytest.raises(dubtour.InvalidStateError, match=r"^col\[1\]: "):
        check_headings(np.array([1.0, 2e5]), "col")
    for bad in ("1", None, True, math.nan, math.inf):
        with pytest.raises(dubtour.InvalidParameterError, match="^h: "):
            as_heading(bad, "h")


# ------------------------------------------------------------------- solver parameters

def test_grid_zero_gave_a_wrong_optimum():
    good = solve_tours([0, 0, 0], [4, 0, 0], [2, 1], 1.0)
    assert good["length"][0] == pytest.approx(solve_tour((0, 0, 0), (4, 0, 0), (2, 1),
                                                         1.0).length)
    with pytest.raises(dubtour.InvalidParameterError, match="^grid: .* got 0"):
        solve_tours([0, 0, 0], [4, 0, 0], [2, 1], 1.0, grid=0)


TOURS_BAD = [
    (dict(grid=7), "grid", "7"),
    (dict(grid=-1), "grid", "-1"),
    (dict(grid=8.0), "grid", "8.0"),
    (dict(grid=True), "grid", "True"),
    (dict(grid=2 ** 63 - 1), "grid", "9223372036854775807"),
    (dict(grid="64"), "grid", "'64'"),
    (dict(words="xyz"), "words", "xyz"),
    (dict(words=["all", "ccc", "csc"]), "words", "3 selections"),
    (dict(words=5), "words", "5"),
    (dict(radius=0.0), "radius", "0.0"),
    (dict(radius=[1.0, -1.0]), "radius", "-1.0"),
    (dict(radius=[1.0, 1.0, 1.0]), "start, radius", "2, 3 problems"),
    (dict(approach=math.nan), "approach", "nan"),
    (dict(approach=[0.0, 1.0], depart=[0.0, -2.0]), "approach + depart[1]", "-1.0"),
    (dict(target=[[1.0, 2.0], [1.0, math.inf]]), "target[1]", "inf"),
    (dict(target="here"), "target", "here"),
    (dict(start=[[[0, 0, 0]]]), "start", "(1, 1, 3)"),
    (dict(goal=[0, 0]), "goal", "(2,)"),
]


@pytest.mark.parametrize(("changes", "field", "value"), TOURS_BAD,
                         ids=[f"{f}={v}" for _, f, v in TOURS_BAD])
def test_solve_tours_checks_every_parameter(changes, field, value):
    kw = dict(start=[[0, 0, 0], [0, 0, 1]], goal=[4, 0, 0], target=[2, 1], radius=1.0)
    kw.update(changes)
    with pytest.raises(dubtour.DubtourError) as err:
        solve_tours(kw.pop("start"), kw.pop("goal"), kw.pop("target"), kw.pop("radius"), **kw)
    message = str(err.value)
    assert message.startswith(field), message
    assert value in message, message


@pytest.mark.parametrize(("changes", "field"), [
    (dict(grid=0), "grid"),
    (dict(grid=65_537), "grid"),
    (dict(grid=5.5), "grid"),
    (dict(method="grid", grid=10 ** 7), "grid"),
    (dict(method="grid", grid=4), "grid"),
])
def test_solve_tour_checks_grid(changes, field):
    with pytest.raises(dubtour.InvalidParameterError, match=f"^{field}: "):
        solve_tour((0, 0, 0), (4, 0, 0), (2, 1), 1.0, **changes)


MISSION_BAD = [
    (dict(samples=3), "samples"),
    (dict(samples=2 ** 63 - 1), "samples"),
    (dict(samples=36.0), "samples"),
    (dict(samples=True), "samples"),
    (dict(grid=0), "grid"),
    (dict(grid=2 ** 40), "grid"),
    (dict(sweeps=-1), "sweeps"),
    (dict(sweeps=1.5), "sweeps"),
    (dict(rounds=-2), "rounds"),
    (dict(rounds=None), "rounds"),
    (dict(refine="yes"), "refine"),
    (dict(refine=1), "refine"),
    (dict(words="LSX"), "words"),
    (dict(targets=None), "targets"),
    (dict(targets=5), "targets"),
    (dict(targets="T1"), "targets"),
    (dict(targets=Target(1, 2)), "targets"),
    (dict(targets=[]), "targets"),
    (dict(targets=[Target(1, 2, window=5)]), "targets[0].window"),
    (dict(targets=[Target(1, 2, window=(1, 2, 3))]), "targets[0].window"),
    (dict(targets=[Target(1, 2, window="ab")]), "targets[0].window"),
    (dict(targets=[Target(1, 2, window=(0.5, 0.5))]), "targets[0].window"),
    (dict(targets=[Target(1, 2, window=(0.5, 0.5 + 1e-12))]), "targets[0].window"),
    (dict(targets=[Target(1, 2, window=("a", 1))]), "targets[0].window[0]"),
    (dict(targets=[Target(1, 2, name=5)]), "targets[0].name"),
    (dict(targets=[Target(1e200, 2)]), "start, goal, targets"),
]


@pytest.mark.parametrize(("changes", "field"), MISSION_BAD,
                         ids=[f"{f}-{i}" for i, (_, f) in enumerate(MISSION_BAD)])
def test_solve_mission_checks_every_parameter(changes, field):
    kw = dict(targets=[Target(1, 2)])
    kw.update(changes)
    with pytest.raises(dubtour.DubtourError) as err:
        solve_mission((0, 0, 0), (5, 0, 0), radius=1.0, **kw)
    assert str(err.value).startswith(field), str(err.value)


# ------------------------------------------------------------------------------ windows

@pytest.mark.parametrize("window", [(0.0, TWO_PI), (1.0, 1.0 + TWO_PI), (0.0, 2 * TWO_PI),
                                    (3.0, 3.0 - TWO_PI), (0.0, TWO_PI - 1e-12)])
def test_full_turn_window_is_a_free_heading(window):
    t = Target(3.0, 2.0, approach=0.5)
    assert Target(3.0, 2.0, approach=0.5, window=window).free
    free = solve_mission((0, 0, 0), (6, 0, math.pi), [t], 1.0)
    full = solve_mission((0, 0, 0), (6, 0, math.pi),
                         [Target(3.0, 2.0, approach=0.5, window=window)], 1.0)
    assert full.length == pytest.approx(free.length, abs=1e-9)
    assert full.headings[0] == pytest.approx(free.headings[0], abs=1e-7)
    fixed0 = solve_mission((0, 0, 0), (6, 0, math.pi),
                           [Target(3.0, 2.0, approach=0.5, heading=window[0])], 1.0)
    assert full.length < fixed0.length - 1e-6  # not the heading fixed at the window's start


def test_narrow_window_is_still_a_window():
    t = Target(3.0, 2.0, window=(0.1, 0.1 + 1e-6))
    assert not t.free
    r = solve_mission((0, 0, 0), (6, 0, math.pi), [t], 1.0)
    assert 0.1 - 1e-12 <= r.headings[0] <= 0.1 + 1e-6 + 1e-12


# ----------------------------------------------------------------------------- sampling

@pytest.mark.parametrize("step", [5e-324, 1e-300, 1e-12, 0.0, -1.0, math.nan, math.inf, "1"])
def test_sampling_steps(step):
    path = shortest_path((0, 0, 0), (4, 0, 1), 1.0)
    mission = solve_mission((0, 0, 0), (5, 0, 0), [Target(2, 1)], 1.0)
    for sample in (path.sample, mission.sample, lambda s: mission.timed(2.0, s)):
        with pytest.raises(dubtour.InvalidParameterError, match="^step: "):
            sample(step)


def test_sampling_at_the_station_bound():
    path = shortest_path((0, 0, 0), (1000, 0, 0), 1.0)
    assert len(path.sample(1e-3)) == 1_000_001
    with pytest.raises(dubtour.InvalidParameterError, match="at least 0.001"):
        path.sample(0.9e-3)


# --------------------------------------------------------------------- more odd values

ODD = [None, "a", b"x", [], {}, object(), True, math.nan, -math.inf, 5e-324, 1e308,
       complex(1, 1), np.array([1.0, 2.0])]


def only_dubtour_errors(call, values=ODD):
    for value in values:
        try:
            call(value)
        except dubtour.DubtourError:
            pass


def test_odd_values_raise_only_dubtour_errors():
    path = shortest_path((0, 0, 0), (4, 0, 1), 1.0)
    mission = solve_mission((0, 0, 0), (5, 0, 0), [Target(2, 1)], 1.0)
    with np.errstate(over="raise", invalid="raise", divide="raise"):  # no overflow either
        for call in (
            lambda v: shortest_length((0, 0, 0), (1, 0, 0), v),
            lambda v: shortest_length_gradient((0, 0, 0), (1, 0, 0), v),
            lambda v: solve_tours((0, 0, 0), (1, 0, 0), (1, 1), 1.0, approach=v),
            lambda v: solve_tours(v, (1, 0, 0), (1, 1), 1.0),
            lambda v: solve_tours((0, 0, 0), (1, 0, 0), (1, 1), v),
            lambda v: mission.timed(v, 0.5),
            lambda v: mission.leg_times(v),
            path.controls, path.state_at, path.curvature_at,
        ):
            only_dubtour_errors(call)


@pytest.mark.parametrize("speed", [5e-324, 1e-320, 1e308])
def test_speeds_whose_times_or_rates_overflow(speed):
    path = shortest_path((0, 0, 0), (4, 0, 1), 1e-3)
    with pytest.raises(dubtour.InvalidParameterError, match="^speed: .* overflow"):
        path.controls(speed)


def test_one_value_or_one_a_problem():
    out = solve_tours((0, 0, 0), (1, 0, 0), (1, 1), 1.0, approach=[1.0, 2.0])
    assert out["length"].shape == (2,)
    with pytest.raises(dubtour.InvalidParameterError, match="^approach: expected one value"):
        solve_tours((0, 0, 0), (1, 0, 0), (1, 1), 1.0, approach=[])


def test_a_full_turn_window_reads_as_free_in_the_plan_summary(tmp_path):
    from dubtour.mission_file import load_mission, summary_rows

    path = tmp_path / "m.toml"
    path.write_text('[vehicle]\nradius = "1 m"\n[start]\nx = "0 m"\ny = "0 m"\n'
                    'heading = "0 deg"\n[goal]\nx = "6 m"\ny = "0 m"\nheading = "0 deg"\n'
                    '[[targets]]\nx = "3 m"\ny = "2 m"\n', encoding="utf-8")
    spec = load_mission(path)
    spec.targets[0] = Target(3.0, 2.0, window=(0.0, TWO_PI), name="T1")
    assert summary_rows(spec, spec.solve())[0]["constraint"] == "free"
