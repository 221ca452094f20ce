"""Degenerate geometry, batch shapes, input errors and the ``dubtour path`` command.

Known bugs of the kernel are pinned here as strict xfails (they must fail today; once fixed they
will XPASS and fail the suite, so the marker gets removed with the fix).
"""

from __future__ import annotations

import json
import math

import numpy as np
import pytest
from click.testing import CliRunner
from oracle import angle_gap, fly

import dubtour
from dubtour import WORDS, DubtourError
from dubtour.cli import main

PI = math.pi
TAU = 2 * math.pi
def assert_path_lands(path, goal):
    end = fly(path.start, path.word, path.params, path.radius)
    scale = 1.0 + path.length
    assert math.dist(end[:2], goal[:2]) <= 1e-9 * scale, (end, goal)
    assert angle_gap(end[2], goal[2]) <= 1e-9, (end, goal)
    # and dubtour's own flight agrees
    e2 = path.end
    assert math.dist(e2[:2], goal[:2]) <= 1e-9 * scale and angle_gap(e2[2], goal[2]) <= 1e-9


def random_starts(seed: int, n: int):
    rng = np.random.default_rng(seed)
    r = rng.choice([0.3, 1.0, 7.0], n)
    q0 = np.column_stack([rng.uniform(-5, 5, n), rng.uniform(-5, 5, n), rng.uniform(-7, 7, n)])
    return q0, r


# ---------------------------------------------------------------------------------------------
# start == goal


@pytest.mark.parametrize("state", [(0.0, 0.0, 0.0), (3.0, -2.0, 0.0), (1.0, 1.0, 2 * PI)])
def test_start_equal_to_goal_is_the_empty_path(state):
    assert dubtour.shortest_length(state, state, 1.0) == 0.0
    path = dubtour.shortest_path(state, state, 1.0)
    assert path.length == 0.0
    assert_path_lands(path, state)


def test_start_equal_to_goal_is_the_empty_path_for_every_heading():
    h = np.linspace(-7.0, 7.0, 1401)
    q = np.column_stack([np.full_like(h, 3.0), np.full_like(h, -2.0), h])
    lengths = dubtour.shortest_length(q, q, 1.0)
    bad = np.flatnonzero(lengths != 0.0)
    assert bad.size == 0, f"{bad.size} headings, e.g. {h[bad[:3]].tolist()}: {lengths[bad[:3]]}"


def test_same_position_other_heading_is_a_closed_loop():
    """Same point, different heading: a real manoeuvre, which must still close."""
    q0, r = random_starts(1, 200)
    rng = np.random.default_rng(2)
    for a, rad in zip(q0, r, strict=True):
        b = (a[0], a[1], a[2] + rng.uniform(0.1, TAU - 0.1))
        path = dubtour.shortest_path(a, b, rad)
        assert_path_lands(path, b)
        assert 0 < path.length <= (4 * PI + 2) * rad


# ---------------------------------------------------------------------------------------------
# goal on a turning circle of the start: a single arc


def arc_goals(seed: int, n: int):
    q0, r = random_starts(seed, n)
    rng = np.random.default_rng(seed + 100)
    t = rng.uniform(0.05, 3.0, n)  # under pi: the arc itself is the shortest path
    k = rng.choice([1.0, -1.0], n)
    goals = np.array([fly(a, "L" if kk > 0 else "R", [tt], rad)
                      for a, tt, kk, rad in zip(q0, t, k, r, strict=True)])
    return q0, goals, r, t


def test_goal_on_a_turning_circle_paths_land_roughly():
    """Whatever path is returned reaches the goal (to 1e-6 here; see the xfail below for 1e-9)."""
    q0, goals, r, _t = arc_goals(3, 300)
    for a, b, rad in zip(q0, goals, r, strict=True):
        path = dubtour.shortest_path(a, b, rad)
        end = fly(path.start, path.word, path.params, path.radius)
        assert math.dist(end[:2], b[:2]) <= 1e-6 * (1 + path.length)
        assert angle_gap(end[2], b[2]) <= 1e-6


def test_goal_on_a_turning_circle_paths_land():
    q0, goals, r, _t = arc_goals(3, 300)
    for a, b, rad in zip(q0, goals, r, strict=True):
        assert_path_lands(dubtour.shortest_path(a, b, rad), b)


def test_quarter_circle_from_heading_zero():
    for r in (0.5, 1.0, 3.0):
        path = dubtour.shortest_path((0, 0, 0), (r, r, PI / 2), r)
        assert path.length == pytest.approx(PI / 2 * r, rel=1e-9)
        assert path.word in ("LSL", "LSR", "LRL")
        assert_path_lands(path, (r, r, PI / 2))


def test_goal_on_a_turning_circle_is_the_arc_length():
    q0, goals, r, t = arc_goals(4, 2000)
    lengths = dubtour.shortest_length(q0, goals, r)
    err = np.abs(lengths - r * t) / (1.0 + r * t)
    assert err.max() <= 1e-6, (int((err > 1e-6).sum()), err.max())


def test_goal_on_a_turning_circle_length_to_1e_9():
    q0, goals, r, t = arc_goals(5, 2000)
    lengths = dubtour.shortest_length(q0, goals, r)
    ok = np.abs(lengths - r * t) < 1e-3  # only the precision, not the 2 pi jumps above
    err = np.abs(lengths - r * t)[ok] / (1.0 + r * t[ok])
    assert err.max() <= 1e-9, (int((err > 1e-9).sum()), err.max())


# ---------------------------------------------------------------------------------------------
# tiny and huge distances


@pytest.mark.parametrize("d", [1e-12, 1e-6, 1e-3])
def test_tiny_step_straight_ahead_from_heading_zero(d):
    assert dubtour.shortest_length((0, 0, 0), (d, 0, 0), 1.0) == pytest.approx(d, abs=1e-9)
    path = dubtour.shortest_path((0, 0, 0), (d, 0, 0), 1.0)
    assert_path_lands(path, (d, 0, 0))


def test_tiny_step_straight_ahead_any_heading():
    q0, r = random_starts(6, 2000)
    d = 1e-12
    q1 = q0 + np.column_stack([d * r * np.cos(q0[:, 2]), d * r * np.sin(q0[:, 2]), 0 * r])
    lengths = dubtour.shortest_length(q0, q1, r)
    assert np.all(np.abs(lengths - d * r) <= 1e-9 * (1 + r)), np.max(lengths)


def test_positions_a_hair_apart_still_land():
    """Regression: the committed kernel (5071f33..0b9ddc5) took the distance from
    sqrt(dx*dx + dy*dy), which underflows to 0 below ~1e-162 while atan2(dy, dx) does not, so
    alpha, beta and their sines described different frames and this path ended near
    (-1.30, 0.38)."""
    goal = (0.0, 1e-200, 1.0)
    path = dubtour.shortest_path((0.0, 0.0, 0.0), goal, 1.0)
    assert_path_lands(path, goal)


def test_tiny_offsets_land():
    """Goals a hair from the start (1e-12 r, in any direction, any heading) are still reached."""
    q0, r = random_starts(7, 300)
    rng = np.random.default_rng(8)
    for a, rad in zip(q0, r, strict=True):
        bearing, turn = rng.uniform(-PI, PI, 2)
        b = (a[0] + 1e-12 * rad * math.cos(bearing), a[1] + 1e-12 * rad * math.sin(bearing),
             a[2] + turn)
        assert_path_lands(dubtour.shortest_path(a, b, rad), b)


def test_huge_distances():
    q0, r = random_starts(9, 200)
    rng = np.random.default_rng(10)
    for a, rad in zip(q0, r, strict=True):
        bearing, h = rng.uniform(-PI, PI, 2)
        d = 1e7 * rad
        b = (a[0] + d * math.cos(bearing), a[1] + d * math.sin(bearing), h)
        path = dubtour.shortest_path(a, b, rad)
        assert d * (1 - 1e-12) <= path.length <= d + (4 * PI + 2) * rad
        assert_path_lands(path, b)
    # straight ahead is exactly the distance
    assert dubtour.shortest_length((0, 0, 0.5), (1e7 * math.cos(0.5), 1e7 * math.sin(0.5), 0.5),
                                   1.0) == pytest.approx(1e7, rel=1e-12)


@pytest.mark.parametrize(("q0", "q1", "r"), [
    ((1e300, 0, 0), (-1e300, 0, 0), 1.0),  # the square of the distance overflows
    ((0, 0, 0), (1, 1, 0), 1e-300),  # the same, in radii
    ([(0, 0, 0), (1e200, 0, 0)], (0, 1, 0), 1.0),  # one pair of a batch
    ((0, 0, 0), (1e160, 0, 0), 1e20),  # 1e140 radii, but the square of 1e160 overflows
])
def test_positions_too_far_in_radii_are_refused_by_name(q0, q1, r):
    """Beyond 1e150 radii from the origin the kernel's squares overflow: a named refusal, not
    an answer of "no path" (or 0) the inputs do not deserve."""
    with pytest.raises(DubtourError, match=r"start, goal: positions up to .* from the origin"):
        dubtour.shortest_length(q0, q1, r)
    # just inside the limits still works
    assert dubtour.shortest_length((1e149, 0, 0), (1e149, 0, 0), 1.0) == 0.0
    assert dubtour.shortest_length((0, 0, 0), (1e149, 0, 0), 1e-1) == pytest.approx(1e149)
    assert dubtour.shortest_length((0, 0, 0), (1e-140, 0, 0), 1e-289) == pytest.approx(1e-140)


def test_cli_positions_too_far_exit_2():
    result = CliRunner().invoke(main, ["path", "--start", "1e300,0,0", "--goal", "0,0,0",
                                       "--radius", "1"])
    assert result.exit_code == 2
    assert "from the origin (1e+300 radii) are too far" in result.output
    assert "Traceback" not in result.output


# ---------------------------------------------------------------------------------------------
# segments of exactly zero and of almost a full turn


@pytest.mark.parametrize(
    ("word", "params"),
    [
        ("LSL", (0.0, 2.0, 1.0)),
        ("RSR", (1.0, 2.0, 0.0)),
        ("LSR", (0.0, 3.0, 0.0)),
        ("RSL", (0.0, 1.5, 2.0)),
        ("LSL", (TAU - 1e-6, 2.0, 1.0)),
        ("RSR", (1.0, 2.0, TAU - 1e-6)),
        ("RSL", (TAU - 1e-6, 1.5, TAU - 1e-6)),
        ("RLR", (TAU - 1e-6, 4.0, 1.0)),
        ("LRL", (0.0, 4.5, 0.0)),
        ("LRL", (1.0, TAU - 1e-6, 2.0)),
    ],
)
@pytest.mark.parametrize("radius", [0.3, 1.0, 250.0])
def test_zero_and_nearly_full_segments(word, params, radius):
    start = (1.0, -2.0, 0.7)
    goal = fly(start, word, params, radius)
    row = dubtour.segment_table(start, goal, radius)[WORDS.index(word)]
    assert not np.isnan(row).any()
    for got, want, letter in zip(row, params, word, strict=True):
        if letter == "S":
            assert got == pytest.approx(want, rel=1e-8)
        else:
            assert angle_gap(got, want) <= 1e-8, (row, params)
    # whatever is shortest lands on the goal
    assert_path_lands(dubtour.shortest_path(start, goal, radius), goal)


# ---------------------------------------------------------------------------------------------
# headings far from [0, 2 pi)


@pytest.mark.parametrize("turns", [-1000, -3, 159, 1000])
def test_unwrapped_headings(turns):
    q0 = (0.5, 1.0, 0.3)
    q1 = (4.0, -2.0, 2.0)
    base = dubtour.shortest_length(q0, q1, 1.0)
    far0 = (q0[0], q0[1], q0[2] + TAU * turns)
    far1 = (q1[0], q1[1], q1[2] - TAU * turns)
    assert dubtour.shortest_length(far0, far1, 1.0) == pytest.approx(base, rel=1e-9)
    assert_path_lands(dubtour.shortest_path(far0, far1, 1.0), far1)


def test_heading_1e3_and_negative():
    for h0, h1 in [(1e3, -1e3), (-7.5, 12.25), (-PI, PI)]:
        a, b = (0.0, 0.0, h0), (3.0, 1.0, h1)
        w = (0.0, 0.0, math.remainder(h0, TAU)), (3.0, 1.0, math.remainder(h1, TAU))
        assert dubtour.shortest_length(a, b, 1.0) == pytest.approx(
            dubtour.shortest_length(*w, 1.0), rel=1e-9
        )
        assert_path_lands(dubtour.shortest_path(a, b, 1.0), b)


def test_segments_are_never_negative_for_subnormal_headings():
    """Regression: the committed mod2pi(x) returned a subnormal x < 0 unchanged (x / 2 pi
    underflows to -0.0 and floor(-0.0) = -0.0), so a segment came out as -4.9e-324."""
    table = dubtour.segment_table((0.0, 0.0, 0.0), (0.0, 0.0, 5e-324), 1.0)
    assert np.all(table[~np.isnan(table)] >= 0.0), table


# ---------------------------------------------------------------------------------------------
# batch shapes


def test_scalar_in_scalar_out():
    out = dubtour.shortest_length((0, 0, 0), (3, 0, 0), 1.0)
    assert isinstance(out, float)


def test_broadcasting_shapes():
    rng = np.random.default_rng(11)
    n = 7
    one = np.array([0.5, -1.0, 0.3])
    many = np.column_stack([rng.uniform(-5, 5, n), rng.uniform(-5, 5, n), rng.uniform(-3, 3, n)])
    many2 = many[::-1].copy()
    radii = rng.uniform(0.5, 2.0, n)

    def looped(a, b, r):
        def pick(v, i, batch_ndim):
            return v[i] if np.ndim(v) == batch_ndim else v

        return np.array([dubtour.shortest_length(pick(a, i, 2), pick(b, i, 2), pick(r, i, 1))
                         for i in range(n)])

    cases = [(one, many, 1.0), (many, one, 1.0), (many, many2, 1.0), (many, many2, radii),
             (one, one, radii), (one, many, radii)]
    for a, b, r in cases:
        out = dubtour.shortest_length(a, b, r)
        assert out.shape == (n,)
        np.testing.assert_allclose(out, looped(a, b, r), rtol=1e-13)
        assert dubtour.segment_table(a, b, r).shape == (n, 6, 3)
        assert dubtour.candidate_lengths(a, b, r).shape == (n, 6)
        g0, g1 = dubtour.shortest_length_gradient(a, b, r)
        assert g0.shape == g1.shape == (n, 3)
        index, params = dubtour.shortest_table(a, b, r)
        assert index.shape == (n,) and params.shape == (n, 3)
    # (M, N, 3) against (N, 3)
    grid = np.stack([many, many2, many * 0.5])
    out = dubtour.shortest_length(grid, many, 1.0)
    assert out.shape == (3, n)
    np.testing.assert_allclose(out[1], dubtour.shortest_length(many2, many, 1.0), rtol=1e-13)
    # a batch of one stays a batch
    assert dubtour.shortest_length(one[None], one[None], 1.0).shape == (1,)


def test_per_pair_radius_is_used_pair_by_pair():
    q1 = np.array([[3.0, 1.0, 0.5], [3.0, 1.0, 0.5], [-2.0, 2.0, 3.0]])
    r = np.array([1.0, 2.0, 0.25])
    c = dubtour.candidate_lengths((0, 0, 0), q1, r)
    table = dubtour.segment_table((0, 0, 0), q1, r)
    for i in range(3):
        one = dubtour.candidate_lengths((0, 0, 0), q1[i], r[i])
        np.testing.assert_array_equal(c[i], one)
        np.testing.assert_array_equal(table[i], dubtour.segment_table((0, 0, 0), q1[i], r[i]))
        rows = np.where(np.isnan(table[i]), np.inf, table[i]).sum(axis=-1)
        np.testing.assert_allclose(rows * r[i], one, rtol=1e-13)


@pytest.mark.parametrize(
    ("q0", "q1", "r"),
    [(np.zeros((5, 3)), np.zeros((4, 3)), 1.0), (np.zeros((5, 3)), np.zeros((5, 3)), np.ones(4))],
)
def test_mismatched_batches_raise_dubtour_error(q0, q1, r):
    with pytest.raises(DubtourError):
        dubtour.shortest_length(q0, q1, r)


# ---------------------------------------------------------------------------------------------
# no allowed word


def test_no_allowed_word_gives_inf_and_none():
    far = (100.0, 0.0, 0.0)
    assert dubtour.shortest_length((0, 0, 0), far, 1.0, "ccc") == math.inf
    assert dubtour.shortest_path((0, 0, 0), far, 1.0, "ccc") is None
    assert dubtour.candidates((0, 0, 0), far, 1.0, "ccc") == {"RLR": None, "LRL": None}
    assert np.all(np.isinf(dubtour.candidate_lengths((0, 0, 0), far, 1.0, "ccc")))
    index, params = dubtour.shortest_table((0, 0, 0), far, 1.0, "ccc")
    assert index == -1 and np.all(np.isnan(params))
    # in a batch, only the far pair is inf
    out = dubtour.shortest_length((0, 0, 0), [far, (1.0, 1.0, PI)], 1.0, "ccc")
    assert out[0] == math.inf and np.isfinite(out[1])
    # LSR alone does not exist where its circles overlap
    assert dubtour.shortest_length((0, 0, 0), (0.0, 0.5, PI), 1.0, "LSR") == math.inf


# ---------------------------------------------------------------------------------------------
# input errors: a DubtourError subclass whose message names the field and the value

API = [
    pytest.param(lambda a, b, r, w="all": dubtour.shortest_length(a, b, r, w), id="length"),
    pytest.param(lambda a, b, r, w="all": dubtour.shortest_path(a, b, r, w), id="path"),
    pytest.param(lambda a, b, r, w="all": dubtour.segment_table(a, b, r, w), id="table"),
    pytest.param(lambda a, b, r, w="all": dubtour.candidates(a, b, r, w), id="candidates"),
    pytest.param(lambda a, b, r, w="all": dubtour.candidate_lengths(a, b, r, w), id="cand_len"),
    pytest.param(
        lambda a, b, r, w="all": dubtour.shortest_length_gradient(a, b, r, w), id="gradient"
    ),
]
GOOD0 = (0.0, 0.0, 0.0)
GOOD1 = (3.0, 1.0, 0.5)


@pytest.mark.parametrize("call", API)
@pytest.mark.parametrize(("radius", "shown"), [(0, "0.0"), (-1, "-1.0"), (math.nan, "nan"),
                                               (math.inf, "inf"), ("abc", "abc")])
def test_bad_radius(call, radius, shown):
    with pytest.raises(dubtour.InvalidRadiusError) as err:
        call(GOOD0, GOOD1, radius)
    assert isinstance(err.value, DubtourError) and isinstance(err.value, ValueError)
    assert "radius" in str(err.value) and shown in str(err.value)


def test_bad_radius_in_an_array_is_named():
    with pytest.raises(dubtour.InvalidRadiusError, match=r"radius.*-2\.5"):
        dubtour.shortest_length(GOOD0, [GOOD1, GOOD1, GOOD1], [1.0, -2.5, 3.0])


@pytest.mark.parametrize("call", API)
@pytest.mark.parametrize("which", ["start", "goal"])
@pytest.mark.parametrize(("bad", "shown"), [((0.0, math.nan, 0.0), "nan"),
                                             ((math.inf, 0.0, 0.0), "inf"),
                                             ((0.0, 0.0, -math.inf), "inf")])
def test_non_finite_state(call, which, bad, shown):
    a, b = (bad, GOOD1) if which == "start" else (GOOD0, bad)
    with pytest.raises(dubtour.InvalidStateError) as err:
        call(a, b, 1.0)
    assert str(err.value).startswith(which) and shown in str(err.value)


@pytest.mark.parametrize("call", API)
@pytest.mark.parametrize("which", ["start", "goal"])
@pytest.mark.parametrize(("bad", "shown"), [((1.0, 2.0), "(2,)"), (np.zeros((5, 4)), "(5, 4)"),
                                             (7.0, "()"), ("xyz", "xyz"),
                                             ([[1, 2, 3], [4, 5]], "[4, 5]")])
def test_wrong_state_shape_or_type(call, which, bad, shown):
    a, b = (bad, GOOD1) if which == "start" else (GOOD0, bad)
    with pytest.raises(dubtour.InvalidStateError) as err:
        call(a, b, 1.0)
    assert str(err.value).startswith(which) and shown in str(err.value)


def test_non_finite_state_in_a_batch_is_named():
    batch = np.zeros((4, 3))
    batch[2, 1] = math.nan
    with pytest.raises(dubtour.InvalidStateError, match="goal.*nan"):
        dubtour.shortest_length(GOOD0, batch, 1.0)


@pytest.mark.parametrize("call", API)
@pytest.mark.parametrize("words", ["LSX", "csc,ABC", ["LSL", "XYZ"], "", "SSS"])
def test_unknown_word(call, words):
    with pytest.raises(dubtour.UnknownWordError) as err:
        call(GOOD0, GOOD1, 1.0, words)
    assert isinstance(err.value, DubtourError)
    assert str(err.value).startswith("words")
    if isinstance(words, str) and words:
        assert words.split(",")[-1] in str(err.value)


def test_scalar_api_refuses_batches_with_a_dubtour_error():
    with pytest.raises(DubtourError, match="start"):
        dubtour.shortest_path(np.zeros((2, 3)), GOOD1, 1.0)
    with pytest.raises(DubtourError, match="radius"):
        dubtour.shortest_path(GOOD0, GOOD1, [1.0, 2.0])


# ---------------------------------------------------------------------------------------------
# the command line

RUN = CliRunner()


def cli(*args):
    return RUN.invoke(main, list(args))


def test_cli_path_json():
    res = cli("path", "--start", "0,0,90", "--goal", "4,0,-90", "--radius", "1", "--json")
    assert res.exit_code == 0, res.output
    doc = json.loads(res.output)
    assert {"word", "length", "segments", "start", "goal", "radius", "candidates"} <= set(doc)
    # hand-computed: right quarter, straight 2, right quarter
    assert doc["word"] == "RSR"
    assert doc["length"] == pytest.approx(PI + 2, rel=1e-12)
    assert [s["type"] for s in doc["segments"]] == ["R", "S", "R"]
    assert [s["length"] for s in doc["segments"]] == pytest.approx([PI / 2, 2.0, PI / 2])
    assert doc["start"] == pytest.approx([0.0, 0.0, PI / 2])
    assert doc["goal"] == pytest.approx([4.0, 0.0, -PI / 2])
    assert doc["radius"] == 1.0
    assert set(doc["candidates"]) == set(WORDS)
    assert doc["candidates"]["RSR"] == pytest.approx(doc["length"])
    finite = [v for v in doc["candidates"].values() if v is not None]
    assert min(finite) == pytest.approx(doc["length"])


def test_cli_path_text_and_radian_heading():
    res = cli("path", "--start", "0,0,1.5708rad", "--goal", "4,0,-90deg", "--radius", "1")
    assert res.exit_code == 0, res.output
    assert res.output.startswith("RSR")
    res = cli("path", "-s", "0,0,1.5708rad", "-g", "4,0,-90", "-r", "1", "--json")
    doc = json.loads(res.output)
    assert doc["start"][2] == pytest.approx(1.5708, abs=1e-12)


def test_cli_words_filter():
    res = cli("path", "-s", "0,0,0", "-g", "1,1,180", "-r", "1", "--words", "ccc", "--json")
    assert res.exit_code == 0, res.output
    doc = json.loads(res.output)
    assert doc["word"] in ("RLR", "LRL") and set(doc["candidates"]) == {"RLR", "LRL"}


def test_cli_no_allowed_word():
    res = cli("path", "-s", "0,0,0", "-g", "100,0,0", "-r", "1", "--words", "ccc")
    assert res.exit_code != 0 and isinstance(res.exception, SystemExit)
    assert "Error" in res.output and "Traceback" not in res.output
    res = cli("path", "-s", "0,0,0", "-g", "100,0,0", "-r", "1", "--words", "ccc", "--json")
    assert res.exit_code != 0
    doc = json.loads(res.output)
    assert doc["word"] is None and doc["length"] is None and "error" in doc


@pytest.mark.parametrize(
    ("args", "names"),
    [
        (["--start", "0,0,0", "--goal", "4,0", "--radius", "1"], ["--goal", "4,0"]),
        (["--start", "a,b,c", "--goal", "4,0,0", "--radius", "1"], ["--start", "a"]),
        (["--start", "0,0,nan", "--goal", "4,0,0", "--radius", "1"], ["--start", "nan"]),
        (["--start", "0,0,0", "--goal", "inf,0,0", "--radius", "1"], ["--goal", "inf"]),
        (["--start", "0,0,0", "--goal", "4,0,0,1", "--radius", "1"], ["--goal", "4,0,0,1"]),
        (["--start", "0,0,0", "--goal", "4,0,0", "--radius", "0"], ["--radius", "0"]),
        (["--start", "0,0,0", "--goal", "4,0,0", "--radius", "-1"], ["--radius", "-1"]),
        (["--start", "0,0,0", "--goal", "4,0,0", "--radius", "nan"], ["--radius", "nan"]),
        (["--start", "0,0,0", "--goal", "4,0,0", "--radius", "1", "--words", "LSX"],
         ["--words", "LSX"]),
        (["--start", "0,0,0", "--goal", "4,0,0", "--radius", "1", "--plot", "{tmp}/no/p.png"],
         ["--plot", "no"]),
        (["--start", "0,0,0", "--goal", "4,0,0", "--radius", "1", "--plot", "{tmp}/p.txt"],
         ["--plot", ".txt"]),
    ],
)
def test_cli_malformed_input(args, names, tmp_path):
    args = [a.replace("{tmp}", str(tmp_path)) for a in args]
    res = cli("path", *args)
    assert res.exit_code != 0
    assert isinstance(res.exception, SystemExit), res.exception
    assert "Traceback" not in res.output
    assert "Error" in res.output
    for name in names:
        assert name in res.output, (name, res.output)
    assert list(tmp_path.iterdir()) == []  # nothing written


@pytest.mark.parametrize("extra", [[], ["--json"]])
def test_cli_plot_writes_one_png(tmp_path, extra):
    target = tmp_path / "path.png"
    res = cli("path", "-s", "0,0,90", "-g", "4,0,-90", "-r", "1", "--plot", str(target), *extra)
    assert res.exit_code == 0, res.output
    assert target.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
    assert [p.name for p in tmp_path.iterdir()] == ["path.png"]  # no temporary files left
    if extra:
        json.loads(res.output)  # the picture does not pollute the JSON on stdout
