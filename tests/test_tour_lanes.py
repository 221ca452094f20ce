"""The touring solver's lanes kernel against the scalar kernel, and the solver with it against
the solver without it.

The solver's grid of knots comes from the lanes kernel (src/cpp/include/dubtour/simd/
tables.hpp), whose atan2 and acos are the block kernel's polynomials: its arcs may be off
pair_words' (``_core.tables``) by up to the solver's margin (``tour_lanes_arc_margin``), and it
flags (``doubt``) every pair where that error could carry an arc across 0, half a turn or a
full turn. Checked at every AVX level the CPU runs, on 2 x 10^5 random pairs and as many
adversarial ones (zero arcs, half turns, coincident and tangent circles, lattice states,
headings up to 1e4 rad): margins and existence bit for bit; unflagged arcs within the margin
and on the same side of every edge; every pair whose exact arc is near an edge flagged (so the
flags fire where they must, and the check is not vacuous). Then the search itself: the same
answers, bit for bit, with the lanes kernel as with the baseline copy of the search, which
evaluates every knot by pair_words (DUBTOUR_SIMD=baseline, in a second process).
"""

from __future__ import annotations

import os
import subprocess
import sys

import numpy as np
import pytest

from dubtour import _core
from dubtour.tour_exact import TourSet

LEVELS = [lvl for lvl in _core.simd_levels() if lvl in ("avx2", "avx512")]
pytestmark = pytest.mark.skipif(not LEVELS, reason="no AVX2 on this CPU or in this build")
TWO_PI = 2.0 * np.pi
CURVED = np.array([[1, 0, 1]] * 4 + [[1, 1, 1]] * 2, dtype=bool)  # the arcs of each word
N = 200_000


def random_pairs(rng, n):
    q0 = np.c_[rng.uniform(-4, 4, (n, 2)), rng.uniform(-7, 7, n)]
    q1 = np.c_[rng.uniform(-4, 4, (n, 2)), rng.uniform(-7, 7, n)]
    return q0, q1


def adversarial_pairs(rng, n):
    """Groups of pairs at the kernel's edges, each nudged by 0 or by a few ulps to 1e-9."""
    k = n // 8
    h = rng.integers(0, 8, k) * np.pi / 4
    d = rng.choice([0.0, 1e-12, 1.0, 2.0, 4.0, 2.0 + 1e-9, 4.0 - 1e-9], k)
    parts = []
    # straight ahead (LSL/RSR arcs 0), straight back, side by side, turned by a half turn
    for turn, side in ((0.0, 0.0), (np.pi, 0.0), (0.0, np.pi / 2), (np.pi, np.pi / 2)):
        a = h + side
        q0 = np.c_[np.zeros(k), np.zeros(k), h]
        q1 = np.c_[d * np.cos(a), d * np.sin(a), h + turn]
        parts.append((q0, q1))
    # lattice states, headings at multiples of 45 degrees, the start itself
    q0 = np.c_[rng.integers(-2, 3, (k, 2)), rng.integers(0, 8, k) * np.pi / 4].astype(float)
    q1 = np.c_[rng.integers(-2, 3, (k, 2)), rng.integers(0, 8, k) * np.pi / 4].astype(float)
    parts.append((q0, q1))
    parts.append((q0, q0.copy()))
    # the same with headings far from 0 (the arcs round at ulp(1e4)), and random ones there
    big = 2 * np.pi * rng.integers(-1600, 1600, (k, 1))
    parts.append((q0 + [0, 0, 1] * big, q1 - [0, 0, 1] * big))
    r0, r1 = random_pairs(rng, k)
    parts.append((r0 + [0, 0, 1] * big * 1.0001, r1))
    return [(q0, q1 + rng.choice([0.0, 1e-15, -1e-15, 1e-13, 1e-9], q1.shape)
             * rng.integers(0, 2, q1.shape)) for q0, q1 in parts]


def both_kernels(q0, q1, level, allowed):
    """The lanes kernel's tables, margins and flags, pair_words' tables and margins, and the
    solver's arc margin at these headings."""
    n = len(q0) // 8 * 8
    q0, q1 = np.ascontiguousarray(q0[:n]), np.ascontiguousarray(q1[:n])
    m = _core.tour_lanes_arc_margin(np.abs(q0[:, 2]).max(), np.abs(q1[:, 2]).max())
    tab, marg, doubt = np.empty((n, 6, 3)), np.empty((n, 6)), np.empty(n, dtype=bool)
    length, sig = np.empty((n, 6)), np.empty(n, dtype=np.uint32)
    rank, runner_up, tie = np.empty(n, np.int32), np.empty(n), np.empty(n, dtype=bool)
    _core.tour_lanes_tables(q0, q1, 1.0, allowed, m, level, tab, marg, doubt, length, sig,
                            rank, runner_up, tie, TIE * m, True)
    # the solver's layout (a pair's segments and margins as one row, stored transposed from
    # the registers) and the separate columns give the same bits
    cols = [np.empty_like(a) for a in (tab, marg, doubt, length, sig, rank, runner_up, tie)]
    _core.tour_lanes_tables(q0, q1, 1.0, allowed, m, level, *cols[:6], cols[6], cols[7],
                            TIE * m, False)
    for got, want in zip(cols, (tab, marg, doubt, length, sig, rank, runner_up, tie),
                         strict=True):
        np.testing.assert_array_equal(got, want)
    # what the solver's knots take from the registers: each word's length and the signature,
    # the same bits as worked out from the lanes kernel's own tables
    with np.errstate(invalid="ignore"):
        sums = tab[:, :, 0] + tab[:, :, 1] + tab[:, :, 2]
    np.testing.assert_array_equal(length, np.where(np.isnan(sums), np.inf, sums))
    np.testing.assert_array_equal(sig, signature(tab))
    check_ranks(length, rank, runner_up, tie, TIE * m)
    ref, ref_marg = np.empty((n, 6, 3)), np.empty((n, 6))
    _core.tables(q0, q1, np.ones(1), allowed, ref, ref_marg)
    return tab, marg, doubt, ref, ref_marg, m


TIE = 16.0  # the solver's near-tie margin in arc margins (4 len_margin_, len_margin_ 4 r m)
TIES = []  # near ties seen, per group (the check must see some)


def check_ranks(length, rank, runner_up, tie, margin):
    """The shortest word (the first of equals), the next shortest length and the near ties,
    as the solver's rank_words and differs_by_more work them out from the lengths."""
    np.testing.assert_array_equal(rank, np.argmin(length, axis=1))
    np.testing.assert_array_equal(runner_up, np.sort(length, axis=1)[:, 1])
    best = length[np.arange(len(rank)), rank]
    with np.errstate(invalid="ignore"):  # inf - inf where no word exists
        clear = runner_up - best > margin + 8.0 * np.finfo(float).eps * (
            np.abs(runner_up) + np.abs(best))
    np.testing.assert_array_equal(tie, (runner_up < np.inf) & ~clear)
    TIES.append(int(tie.sum()))


def signature(tab):
    """(n,) the solver's signature bits of one leg's tables (n, 6, 3), as tour_solver.cpp's
    signature() lays them out: per word from bit (0, 3, 6, 9, 12, 16), whether it exists, then
    each turning segment past half a turn (t, q for CSC; t, p, q for CCC)."""
    at = (0, 3, 6, 9, 12, 16)
    out = np.zeros(len(tab), dtype=np.uint32)
    with np.errstate(invalid="ignore"):
        for w in range(6):
            t, p, q = tab[:, w, 0], tab[:, w, 1], tab[:, w, 2]
            turns = [t > np.pi, q > np.pi] if w < 4 else [t > np.pi, p > np.pi, q > np.pi]
            bits = [~np.isnan(t)] + turns
            for k, b in enumerate(bits):
                out |= b.astype(np.uint32) << np.uint32(at[w] + k)
    return out


def near_edge(arc, m):
    """(n, 6, 3): the arcs within m of a place where the solver's decisions change: 0, half a
    turn and mod2pi's wrap for the outer arcs, half a turn for a CCC word's middle arc."""
    with np.errstate(invalid="ignore"):
        half = np.abs(arc - np.pi) <= m
        ends = (arc < m) | (arc > TWO_PI - _core.WRAP_SNAP - m)
    ends[:, :, 1] = False
    return half | ends


def check_group(q0, q1, level, allowed):
    """Assert the kernel's properties on one group; return (pairs, flagged, near an edge)."""
    tab, marg, doubt, ref, ref_marg, m = both_kernels(q0, q1, level, allowed)
    # margins, and so which words exist, are the same bits everywhere
    np.testing.assert_array_equal(marg, ref_marg)
    ok = ~doubt
    np.testing.assert_array_equal(np.isnan(tab[ok]), np.isnan(ref[ok]))
    with np.errstate(invalid="ignore"):
        err = np.where(np.isnan(ref), 0.0, np.abs(tab - ref))
        # on the same side of every edge: half a turn (the signature), 0 and a full turn
        side = (tab > np.pi) == (ref > np.pi)
    assert err[ok].max() <= m, (err[ok].max(), m)
    arcs = CURVED[None] & ~np.isnan(ref)
    assert side[ok][arcs[ok]].all()
    # every pair with an exact arc near an edge is flagged (the lanes arc is within ~1e-14)
    near = (near_edge(ref, 0.5 * m) & arcs).any((1, 2))
    assert doubt[near].all()
    return len(tab), int(doubt.sum()), int(near.sum())


@pytest.mark.parametrize("level", LEVELS)
@pytest.mark.parametrize("kind", ["random", "adversarial"])
@pytest.mark.parametrize("words", ["all", "some"])
def test_lanes_tables_within_their_margin_of_pair_words(level, kind, words):
    rng = np.random.default_rng(["random", "adversarial"].index(kind) + 7 * len(words))
    groups = [random_pairs(rng, N)] if kind == "random" else adversarial_pairs(rng, N)
    allowed = np.ones(6, bool) if words == "all" else np.array([1, 0, 1, 0, 0, 1], bool)
    counts = np.array([check_group(q0, q1, level, allowed) for q0, q1 in groups])
    pairs, flagged, near = counts.sum(0)
    assert pairs >= N - 8 * len(groups)
    if kind == "random":
        assert flagged < 1e-3 * pairs  # the grid stays approximate: flags are rare
    else:
        assert near > 1000 and flagged > 1000  # the edges are reached, and flagged
        assert sum(TIES[-len(groups):]) > 100  # and near ties (equal words on the lattice)


SOLVE = """
import sys
import numpy as np
sys.path.insert(0, {tests!r})
from test_tour_lanes import problems
from dubtour.tour_exact import clear_headings, solve_exact
ts = problems()
alpha, total, at_event, _ = solve_exact(ts, 128, workers=1)
heading, length = clear_headings(ts, alpha, total, at_event)
np.savez({out!r}, alpha=alpha, total=total, at_event=at_event, evals=ts.evaluations,
         heading=heading, length=length)
"""


def problems(seed: int = 11, n: int = 6000) -> TourSet:
    """Random problems, a third of them degenerate (lattice states, headings at multiples of 45
    degrees, goal = start, target on the start), some with word subsets and windows."""
    rng = np.random.default_rng(seed)
    start = np.c_[rng.uniform(-3, 3, (n, 2)), rng.uniform(-7, 7, n)]
    goal = np.c_[rng.uniform(-3, 3, (n, 2)), rng.uniform(-7, 7, n)]
    target = rng.uniform(-3, 3, (n, 2))
    lat = rng.random(n) < 1 / 3
    k = int(lat.sum())
    start[lat] = np.c_[rng.integers(-2, 3, (k, 2)), rng.integers(0, 8, k) * np.pi / 4]
    goal[lat] = np.c_[rng.integers(-2, 3, (k, 2)), rng.integers(0, 8, k) * np.pi / 4]
    target[lat] = np.round(target[lat])
    same = lat & (rng.random(n) < 0.2)
    goal[same] = start[same]
    on = lat & (rng.random(n) < 0.2)
    target[on] = start[on, :2]
    la = np.where(rng.random(n) < 0.2, 0.0, rng.uniform(0, 1.5, n))
    lb = np.maximum(rng.uniform(-0.5, 1.5, n), -la)
    allowed = np.where((rng.random(n) < 0.2)[:, None], rng.random((n, 6)) < 0.5, True)
    allowed[~allowed.any(1), 0] = True
    lo = rng.uniform(0, TWO_PI, n)
    span = np.where(rng.random(n) < 0.2, rng.uniform(0, TWO_PI, n), TWO_PI)
    return TourSet.of(start, goal, target, rng.choice([0.5, 1.0, 2.0], n), la, lb, allowed, lo,
                      span)


def solve_at(level: str, path) -> dict[str, np.ndarray]:
    """solve_exact on problems() in a process whose SIMD level is `level`."""
    env = dict(os.environ, DUBTOUR_SIMD=level)
    code = SOLVE.format(tests=os.path.dirname(__file__), out=str(path))
    subprocess.run([sys.executable, "-c", code], env=env, check=True)
    return dict(np.load(path))


@pytest.mark.parametrize("level", LEVELS)
def test_search_same_bits_with_and_without_the_lanes_kernel(level, tmp_path):
    ref = solve_at("baseline", tmp_path / "baseline.npz")  # every knot by pair_words
    got = solve_at(level, tmp_path / f"{level}.npz")
    for key in ("alpha", "total", "at_event", "evals", "heading", "length"):
        np.testing.assert_array_equal(got[key], ref[key])
    total, at_event = got["total"], got["at_event"]
    assert np.isfinite(total).mean() > 0.9 and at_event.any() and not at_event.all()
    assert (got["heading"] != got["alpha"]).sum() > 500  # breakpoints moved off


def ladder_cases() -> list[TourSet]:
    """problems() and the benchmark's kind (heading-free boxes, la in [0, 1], lb >= -la)."""
    rng = np.random.default_rng(5)
    n = 6000
    la = rng.uniform(0, 1, n)
    lb = np.maximum(rng.uniform(-0.3, 1, n), -la)
    plain = TourSet.of(np.c_[rng.uniform(-3, 3, (n, 2)), rng.uniform(0, TWO_PI, n)],
                       np.c_[rng.uniform(-3, 3, (n, 2)), rng.uniform(0, TWO_PI, n)],
                       rng.uniform(-3, 3, (n, 2)), np.ones(n), la, lb,
                       np.ones((n, 6), dtype=bool))
    return [problems(), plain]


@pytest.mark.parametrize("case", [0, 1])
def test_clear_ladder_same_bits_with_and_without_the_lanes_kernel(case):
    """clear_heading (four steps of both directions a call of the lanes kernel) against
    clear_heading_exact (pair_words at every heading of the ladder): the same headings,
    lengths and evaluation counts, on ladders short and long."""
    ts = ladder_cases()[case]
    from dubtour.tour_exact import solve_exact

    alpha, total, at_event, _ = solve_exact(ts, 128, workers=1)
    out = {}
    for exact in (True, False):
        h, length, evals = alpha.copy(), total.copy(), np.zeros(ts.size, dtype=np.int64)
        _core.tour_clear_many(ts.problems(), h, length, at_event, evals, 1, exact)
        out[exact] = (h, length, evals)
    for ref, got in zip(out[True], out[False], strict=True):
        np.testing.assert_array_equal(got, ref)
    h, _, evals = out[True]
    moved = h != alpha
    assert moved.sum() > 500  # breakpoints moved off their knife edge
    assert (evals >= 30).sum() > 100 and ((evals > 1) & (evals < 10)).sum() > 500  # long, short
