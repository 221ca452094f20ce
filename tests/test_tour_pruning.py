"""The exact solver's pruning: its bounds hold, and it never changes the optimum.

The solver leaves an event unrefined when a lower bound of L over its cell (between two
neighbouring knots) is above the best knot. These tests check the bounds against dense
sampling of the kernel's word lengths inside random cells (widths of one cell of the default
grid and of much coarser ones), and the pruned search against the search that refines every
event (which test_tour_random checks against a 10^5-heading grid) on thousands of problems.
"""

from __future__ import annotations

import numpy as np
import pytest
from oracle import random_tour_set

from dubtour import _core
from dubtour.tour_exact import TourSet, solve_exact
from dubtour.words import WORDS, word_mask

pytestmark = pytest.mark.slow  # bounds against dense sampling, thousands of problems

TWO_PI = 2.0 * np.pi
SAMPLES = 400  # headings per cell for the dense check


def random_set(n, seed, radius=1.0, words="all"):
    return random_tour_set(n, seed, radius=radius, allowed=word_mask(words))


@pytest.mark.parametrize("cells", [128, 32, 12])
@pytest.mark.parametrize("radius", [1.0, 0.4, 7.0])
def test_floors_are_below_every_sampled_length(cells, radius):
    n = 1500
    ts = random_set(n, seed=cells * 10 + int(radius * 10), radius=radius)
    rng = np.random.default_rng(cells)
    lo = rng.uniform(0, TWO_PI, n)
    hi = lo + TWO_PI / cells
    word, cell = ts.floors(np.arange(n), lo, hi)
    # dense samples across each cell, both ends included
    u = np.linspace(0.0, 1.0, SAMPLES)
    pid = np.repeat(np.arange(n), SAMPLES)
    alpha = (lo[:, None] + np.outer(hi - lo, u)).ravel()
    t1, t2, _, _ = ts.tables(pid, alpha)
    l1 = ts.lengths(pid, t1).reshape(n, SAMPLES, 6)
    l2 = ts.lengths(pid, t2).reshape(n, SAMPLES, 6)
    # The solver, pruned or not, takes a cell to hold no pair of events of one segment or of
    # one word's existence that cancel (the ends would not show them; see the module text of
    # dubtour.tour_exact). Cells where the samples show such a pair are left out, and must
    # be rare.
    tabs = np.stack([t1, t2], 1).reshape(n, SAMPLES, 2, 6, 3)
    exists = np.isfinite(tabs[..., 0])
    flips = (exists[:, 1:] != exists[:, :-1]).sum(axis=1)  # (n, 2, 6)
    jumps = (np.abs(np.diff(tabs, axis=1)) > np.pi).sum(axis=1)  # (n, 2, 6, 3)
    hidden = ((flips >= 2) | (jumps >= 2).any(axis=-1)).any(axis=(1, 2))
    assert hidden.mean() < (0.001 if cells >= 32 else 0.02)
    const = (ts.approach + ts.depart)[:, None]
    tol = 1e-9 * (1 + radius)
    checked = 0
    for leg, (mine, other) in enumerate(((l1, l2), (l2, l1))):
        best_other = other.min(axis=2)
        for w in range(6):
            f = np.where(hidden, np.nan, word[:, leg, w])
            finite = np.isfinite(f)
            low = mine[:, :, w].min(axis=1)
            bad = finite & (low < f - tol)
            assert not bad.any(), (WORDS[w], leg, np.flatnonzero(bad)[:5], (f - low)[bad][:5])
            total = (mine[:, :, w] + best_other).min(axis=1) + const[:, 0]
            g = np.where(hidden, np.nan, cell[:, leg, w])
            bad = np.isfinite(g) & np.isfinite(total) & (total < g - tol)
            assert not bad.any(), (WORDS[w], leg, np.flatnonzero(bad)[:5], (g - total)[bad][:5])
            checked += int((finite & np.isfinite(low)).sum())
    # the bounds are not vacuous: most words get a finite floor
    assert checked > 0.5 * n * 12


@pytest.mark.parametrize("words,radius,seed", [("all", 1.0, 1), ("all", 2.5, 2),
                                               ("ccc", 1.0, 3), ("csc", 0.4, 4)])
def test_pruned_search_finds_the_optimum_of_the_full_search(words, radius, seed):
    n = 1500
    ts = random_set(n, seed, radius=radius, words=words)
    alpha, total, at_event, _ = solve_exact(ts, 128)
    problems = ts.problems()
    runs = [_core.tour_solve_one(problems, i, 128, True) for i in range(n)]
    full = np.array([f[1] for f in runs])
    both = np.isfinite(full)
    assert np.array_equal(both, np.isfinite(total))
    np.testing.assert_allclose(total[both], full[both], rtol=0, atol=1e-9 * radius)
    # the same optimum: heading and kind (random problems have no ties)
    heading = np.array([f[0] for f in runs])
    gap = np.abs((alpha - heading + np.pi) % TWO_PI - np.pi)
    assert np.all(gap[both] < 1e-8)
    assert np.array_equal(at_event[both], np.array([f[2] for f in runs])[both])
    # the pruned search evaluates fewer headings
    pruned_evals = ts.evaluations.copy()
    ts.evaluations[:] = 0
    for i in range(n):
        ts.evaluations[i] = _core.tour_solve_one(problems, i, 128, True)[3]
    assert pruned_evals.sum() < 0.9 * ts.evaluations.sum()


def test_one_problem_and_many_give_the_same_answers_in_reused_stores():
    """solve_many reuses one Workspace per thread, its stores grown by earlier problems; each
    problem's answer is the one a fresh workspace gives it, on one thread or two."""
    ts = random_set(200, seed=9)
    problems = ts.problems()
    fresh = [_core.tour_solve_one(problems, i, 128, False)[:4] for i in range(ts.size)]
    want = [np.array([f[k] for f in fresh]) for k in range(4)]
    for workers in (1, 2):
        alpha = np.empty(ts.size)
        total = np.empty(ts.size)
        at_event = np.zeros(ts.size, bool)
        evals = np.zeros(ts.size, np.int64)
        _core.tour_solve_many(problems, 128, alpha, total, at_event, evals, workers)
        for got, ref in zip((alpha, total, at_event, evals), want, strict=True):
            np.testing.assert_array_equal(got, ref)


def test_the_stores_grow_for_a_finer_grid():
    """The stores grow as a problem needs (no fixed room to run out of): a grid of 4096 cells
    after ones of 1 and 8 gives the same optimum as on its own, up to the grid's effect."""
    ts = random_set(20, seed=9)
    problems = ts.problems()
    for i in range(20):
        coarse = _core.tour_solve_one(problems, i, 1, True)
        fine = _core.tour_solve_one(problems, i, 4096, True)
        assert fine[4].shape[0] > 4096 > coarse[4].shape[0]
        assert fine[4].shape[0] == fine[5].shape[0]
        assert np.all(np.diff(fine[4]) > 0)  # knots in heading order, each heading once
        if np.isfinite(fine[1]):
            assert fine[1] <= _core.tour_solve_one(problems, i, 128, True)[1] + 1e-9


def test_a_heading_window_keeps_the_minimum_inside_it():
    """With a window, the optimum is the best heading inside it, found against a dense
    sampling of L over the window (the search once bounded its stationary points by the best
    knot anywhere, outside the window too, and dropped the minima inside)."""
    n = 300
    rng = np.random.default_rng(21)
    la = rng.uniform(0, 1.5, n)
    lb = np.maximum(rng.uniform(-0.5, 1.5, n), -la)
    start = np.column_stack([rng.uniform(-3, 3, (n, 2)), rng.uniform(0, 7, n)])
    goal = np.column_stack([rng.uniform(-3, 3, (n, 2)), rng.uniform(0, 7, n)])
    ts = TourSet.of(start, goal, rng.uniform(-3, 3, (n, 2)), 1.0, la, lb, np.ones(6, bool),
                    window_lo=rng.uniform(0, 7, n), window_span=rng.uniform(0.01, 6, n))
    alpha, total, _, _ = solve_exact(ts, 128)
    assert np.all(ts.inside(np.arange(n), alpha[np.isfinite(alpha)]) | ~np.isfinite(alpha))
    samples = 4001
    u = np.linspace(0.0, 1.0, samples)
    pid = np.repeat(np.arange(n), samples)
    heading = ((ts.window_lo[:, None] + np.outer(ts.window_span, u)) % TWO_PI).ravel()
    t1, t2, _, _ = ts.tables(pid, heading)
    dense = (ts.lengths(pid, t1).min(axis=1) + ts.lengths(pid, t2).min(axis=1)).reshape(
        n, samples).min(axis=1) + ts.approach + ts.depart
    assert np.all(total <= dense + 1e-9)
