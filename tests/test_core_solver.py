"""The compiled touring solver (src/cpp/tour_solver.cpp), through its Python bindings.

- Reference: on random problems (heading windows, word subsets, every sign of approach and
  depart) the reported length is what the kernel gives at the reported heading, and no heading
  of a dense grid over the window does better (an oracle built here from
  :func:`dubtour.dubins.candidate_lengths`, which knows nothing of events or knots).
- Closure: flying the best words' segments at the reported heading goes from the start to the
  entry state A and from the exit state B to the goal.
- Pruning: the pruned search (solve_many) finds the optimum of the full search, which refines
  every event (solve_one with keep), on thousands of problems.
- Threads: every worker count gives the same bits; bad counts and indices are refused.
"""

from __future__ import annotations

import os
import pathlib
import subprocess
import sys

import numpy as np
import pytest
from oracle import random_tour_set

from dubtour import _core, solve_tours
from dubtour.dubins import candidate_lengths
from dubtour.errors import InvalidParameterError
from dubtour.motion import advance
from dubtour.tour_exact import TourSet, solve_exact
from dubtour.words import CURVATURE, WORDS

TWO_PI = 2.0 * np.pi


def random_set(n, seed, windows=True):
    """Problems with radii from 0.3 to 5, a third with heading windows, mixed word subsets."""
    return random_tour_set(n, seed, radius=(0.3, 1.0, 5.0), subsets=(0.6, 0.1, 0.1, 0.1, 0.1),
                           windows=windows)


def tour_lengths(ts, pid, alpha):
    """L at the headings, from candidate_lengths alone: (n,), inf where no tour exists."""
    u = np.column_stack([np.cos(alpha), np.sin(alpha)])
    t = ts.target[pid]
    a = np.column_stack([t - ts.approach[pid, None] * u, alpha])
    b = np.column_stack([t + ts.depart[pid, None] * u, alpha])
    best = np.full(pid.shape, np.inf)
    for mask in np.unique(ts.allowed[pid], axis=0):
        sel = np.all(ts.allowed[pid] == mask, axis=1)
        words = ",".join(w for w, on in zip(WORDS, mask, strict=True) if on)
        r = ts.radius[pid[sel]]
        l1 = candidate_lengths(ts.start[pid[sel]], a[sel], r, words).min(axis=1)
        l2 = candidate_lengths(b[sel], ts.goal[pid[sel]], r, words).min(axis=1)
        best[sel] = l1 + l2
    return best + ts.approach[pid] + ts.depart[pid]


@pytest.mark.slow
def test_the_optimum_is_no_worse_than_a_dense_grid_and_is_what_the_kernel_gives_there():
    n, samples = 400, 8192
    ts = random_set(n, seed=101)
    alpha, total, _, _ = solve_exact(ts, 128)
    ok = np.isfinite(alpha)
    assert ok.mean() > 0.8
    # the length reported is L at the heading reported
    pid = np.flatnonzero(ok)
    again = tour_lengths(ts, pid, alpha[ok])
    np.testing.assert_allclose(again, total[ok], rtol=1e-12, atol=1e-12)
    assert np.all(ts.inside(pid, alpha[ok]))
    # and no heading of a dense grid over the window beats it
    u = np.linspace(0.0, 1.0, samples)
    grid_pid = np.repeat(np.arange(n), samples)
    heading = ((ts.window_lo[:, None] + np.outer(ts.window_span, u)) % TWO_PI).ravel()
    dense = tour_lengths(ts, grid_pid, heading).reshape(n, samples).min(axis=1)
    assert np.array_equal(np.isfinite(dense), ok)
    assert np.all(total[ok] <= dense[ok] + 1e-9 * (1.0 + dense[ok]))
    # the grid comes close (the check is not vacuous): a step of the grid is 8e-4 rad, and
    # next to a word appearing L rises like the square root of the distance
    gap = (dense[ok] - total[ok]) / (1.0 + dense[ok])
    assert np.median(gap) < 1e-6 and np.mean(gap < 1e-3) > 0.9 and gap.max() < 1e-2


def test_the_optimal_tour_closes():
    n = 500
    ts = random_set(n, seed=202)
    alpha, total, _, _ = solve_exact(ts, 128)
    pid = np.flatnonzero(np.isfinite(alpha))
    a, b = ts.constraint(pid, alpha[pid])
    t1, t2, _, _ = ts.tables(pid, alpha[pid])
    r = ts.radius[pid]
    for table, begin, end in ((t1, ts.start[pid], a), (t2, b, ts.goal[pid])):
        w = np.argmin(ts.lengths(pid, table), axis=1)
        seg = table[np.arange(pid.size), w]  # (n, 3) normalised
        x, y, h = begin[:, 0], begin[:, 1], begin[:, 2]
        for k in range(3):
            x, y, h = advance(x, y, h, CURVATURE[w, k], seg[:, k] * r, r)
        scale = np.maximum(1.0, r)
        assert np.all(np.hypot(x - end[:, 0], y - end[:, 1]) < 1e-9 * scale)
        assert np.all(np.hypot(np.cos(h) - np.cos(end[:, 2]), np.sin(h) - np.sin(end[:, 2]))
                      < 1e-9)
    legs = ts.totals(pid, t1, t2)
    np.testing.assert_allclose(legs, total[pid], rtol=1e-12, atol=1e-12)


@pytest.mark.parametrize("seed", [1, 2])
def test_the_pruned_search_agrees_with_the_full_search(seed):
    n = 2000
    ts = random_set(n, seed=300 + seed)
    alpha, total, at_event, _ = solve_exact(ts, 128)
    problems = ts.problems()
    full = [_core.tour_solve_one(problems, i, 128, True) for i in range(n)]
    f_total = np.array([f[1] for f in full])
    both = np.isfinite(f_total)
    assert np.array_equal(both, np.isfinite(total))
    # breakpoints: the two searches place an event's sides a little differently (their knots
    # differ), and L can have an infinite slope there (a word appearing)
    assert np.all(np.abs(total[both] - f_total[both]) <= 1e-9 * ts.radius[both])
    gap = np.abs((alpha - np.array([f[0] for f in full]) + np.pi) % TWO_PI - np.pi)
    assert np.all(gap[both] < 1e-8)
    assert np.array_equal(at_event[both], np.array([f[2] for f in full])[both])
    # the full search keeps its knots in heading order and every event it refined
    for f in full[:50]:
        kal, ktab, ev = f[4], f[5], f[6]
        assert np.all(np.diff(kal) > 0) and ktab.shape == (kal.size, 2, 6, 3)
        assert ev.shape[1] == 6 and np.all(ev[:, 0] < _core.PRUNED)
        assert np.all(ev[:, 4] <= ev[:, 5])


def test_every_worker_count_gives_the_same_bits():
    ts = random_set(300, seed=404)
    kw = dict(approach=ts.approach, depart=ts.depart, words="all")
    runs = [solve_tours(ts.start, ts.goal, ts.target, ts.radius, workers=w, **kw)
            for w in (None, 1, 2, 3)]
    for other in runs[1:]:
        for key, value in runs[0].items():
            np.testing.assert_array_equal(other[key], value)


def test_legs_and_words_are_those_of_the_tables_at_the_heading():
    """solve_tours' legs length and words (from _core.tour_report_many) against the kernel's
    tables at the reported heading, summed and ranked here: the same bits."""
    ts = random_set(2000, seed=505, windows=False)
    out = solve_tours(ts.start, ts.goal, ts.target, ts.radius, approach=ts.approach,
                      depart=ts.depart, words="all")
    ok = np.flatnonzero(np.isfinite(out["heading"]))
    assert ok.size > 1900
    every = TourSet.of(ts.start, ts.goal, ts.target, ts.radius, ts.approach, ts.depart,
                       np.ones((ts.size, 6), dtype=bool))  # words="all"
    t1, t2, _, _ = every.tables(ok, out["heading"][ok])
    l1, l2 = every.lengths(ok, t1), every.lengths(ok, t2)
    i1, i2 = np.argmin(l1, axis=1), np.argmin(l2, axis=1)
    rows = np.arange(ok.size)
    np.testing.assert_array_equal(out["legs_length"][ok], l1[rows, i1] + l2[rows, i2])
    np.testing.assert_array_equal(out["inbound_word"][ok], np.array(WORDS)[i1])
    np.testing.assert_array_equal(out["outbound_word"][ok], np.array(WORDS)[i2])


@pytest.mark.parametrize("case", ["random", "degenerate"])
def test_the_one_pass_report_is_the_three_passes(case):
    """_core.tour_report_many (what solve_tours calls) against tour_solve_many, then
    tour_clear_many, then tour_legs_many at the reported heading: the same bits in every
    field. The tour at the heading is reused from the search or the ladder wherever either
    evaluated that heading, so the one pass counts fewer evaluations, never more."""
    if case == "random":
        ts = random_set(3000, seed=606)
    else:
        sys.path.insert(0, str(pathlib.Path(__file__).parent))
        from test_tour_lanes import problems

        ts = problems(seed=12, n=3000)
    n = ts.size
    pr = ts.problems()
    alpha, total, at_event = np.empty(n), np.empty(n), np.zeros(n, dtype=bool)
    evals3 = np.zeros(n, dtype=np.int64)
    _core.tour_solve_many(pr, 128, alpha, total, at_event, evals3, 1)
    heading, length = alpha.copy(), total.copy()
    _core.tour_clear_many(pr, heading, length, at_event, evals3, 1)
    legs, w1, w2 = np.empty(n), np.empty(n, dtype=np.int64), np.empty(n, dtype=np.int64)
    _core.tour_legs_many(pr, heading, legs, w1, w2, evals3, 1)
    got = [np.empty(n), np.empty(n), np.zeros(n, dtype=bool), np.empty(n), np.empty(n),
           np.empty(n), np.empty(n, dtype=np.int64), np.empty(n, dtype=np.int64)]
    evals1 = np.zeros(n, dtype=np.int64)
    _core.tour_report_many(pr, 128, *got[:8], evals1, 1)
    for g, want in zip(got, (alpha, total, at_event, heading, length, legs, w1, w2),
                       strict=True):
        np.testing.assert_array_equal(g, want)
    assert (heading != alpha).sum() > 300  # breakpoints moved: the ladder's tours are used
    assert np.all(evals1 <= evals3) and (evals1 < evals3).mean() > 0.9


@pytest.mark.parametrize("workers", [0, -1, 1.5, True, "2"])
def test_bad_worker_counts_are_refused(workers):
    with pytest.raises(InvalidParameterError, match="workers"):
        solve_tours([0, 0, 0], [4, 0, 0], [2, 1], 1.0, workers=workers)


def test_the_bindings_refuse_bad_indices_and_grids():
    ts = random_set(3, seed=5)
    with pytest.raises(IndexError):
        ts.tables(np.array([3]), np.array([0.1]))
    with pytest.raises(ValueError, match="grid"):
        _core.tour_solve_one(ts.problems(), 0, 0, False)
    with pytest.raises(ValueError, match="range"):
        _core.tour_solve_one(ts.problems(), 3, 128, False)


def test_python_threads_can_solve_at_once():
    """The drivers release the GIL and share no state: two Python threads solving the same
    problems at once get the answers of one solve."""
    from concurrent.futures import ThreadPoolExecutor

    ts = random_set(200, seed=505)
    want = solve_exact(ts.take(slice(None)), 128, workers=1)[:3]

    def run(_):
        return solve_exact(ts.take(slice(None)), 128, workers=1)[:3]

    with ThreadPoolExecutor(2) as pool:
        for got in pool.map(run, range(4)):
            for g, w in zip(got, want, strict=True):
                np.testing.assert_array_equal(g, w)


def test_the_baseline_and_avx2_copies_give_the_same_bits():
    """solve() runs an AVX2 copy of the search where the CPU has it (its grid of knots by the
    lanes kernel); DUBTOUR_SIMD=baseline picks the baseline copy. Both must give the same bits
    (FMA stays off in the AVX2 copy): the answers, the evaluation counts, and the knots' tables
    and events of the full search on a hundred of the problems."""
    here = pathlib.Path(__file__).resolve()
    code = (f"import sys; sys.path.insert(0, {str(here.parent)!r}); "
            "import numpy as np, test_core_solver as t; "
            "from dubtour.tour_exact import solve_exact; "
            "from dubtour import _core; "
            "ts = t.random_set(3000, 41); a, tot, e, _ = solve_exact(ts, 128, workers=1); "
            "keep = [np.concatenate([k[4], k[5].ravel(), k[6].ravel()]) for k in "
            "(_core.tour_solve_one(ts.problems(), i, 128, True) for i in range(0, 3000, 30))]; "
            "sys.stdout.write(np.concatenate([a, tot, e, ts.evaluations, *keep]).tobytes().hex())")
    out = []
    for level in ("baseline", "avx512"):  # avx512 falls back to the best level the CPU has
        env = dict(os.environ, DUBTOUR_SIMD=level)
        done = subprocess.run([sys.executable, "-c", code], env=env, capture_output=True,
                              text=True, check=True)
        out.append(done.stdout.strip())
    assert out[0] == out[1]
