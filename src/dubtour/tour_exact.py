"""The exact single-target solver: many problems as arrays, solved by the compiled core.

For a fixed pair of words (one per leg) the tour length is smooth in alpha except at that pair's
own events: an arc of a word wrapping through 0 / 2 pi (its length jumps by 2 pi r) or the word
appearing or disappearing. L(alpha) is the minimum over word pairs, so its global minimum is the
best of (a) the stationary points of every pair on its smooth pieces and (b) the one-sided
limits at every event. For each problem the solver:

1. evaluates both legs on a grid of headings, plus the closed-form headings where a leg's two
   same-side turning circles come closest (there it collapses to one arc) and the ends of a
   heading window: these are the knots;
2. brackets each event between neighbouring knots and refines it by the Illinois method on a
   function that is smooth through it (the signed arc for a wrap, the existence margin of the
   word for an appearance), puts a knot on either side of it, and looks again between the new
   knots, since two events of a word can share a cell;
3. brackets every sign change of the closed-form derivative dL/dalpha of each word pair that is
   best at a knot and at a discrete local minimum there, on a smooth piece, and refines the
   root;
4. takes the best of all knots and roots.

Step 2 leaves unrefined an event whose cell (the interval between its two knots) cannot hold
the optimum: a lower bound of L over the cell for the tours using the event's word is above
the best knot in the heading window (:meth:`TourSet.floors`). The cell is then only marked as
not smooth for that word, so step 3 does not bracket across it. Most events of a problem are
far from its optimum, so this saves most of the refinement; the breakpoint report, which lists
every event, asks for the full search (``keep``).

The solver is C++, compiled ahead of time into ``dubtour._core``: the problem, knot and event
structs and the root finder in ``src/cpp/include/dubtour/tour.hpp``, the pruning bounds in
``tour_floors.hpp``, and the search itself in ``src/cpp/tour_solver.cpp``, one method per phase
(place_knots, search_events with nudge_knots, search_stationary, best_of_all) working in a
``Workspace`` whose stores grow as a problem needs. It is compiled because a problem needs a
couple of hundred evaluations at headings that are known only one refinement step at a time.
:func:`solve_exact` runs it over many problems on threads (``workers``), with the GIL released.
:class:`TourSet` is the NumPy-facing side: many problems as arrays, the evaluation of L and its
derivative at given headings (the paper's method and the breakpoint report use those), and the
drivers that run the compiled solver over every problem.
"""

from __future__ import annotations

from dataclasses import dataclass
from functools import partial

import numpy as np

from . import _core
from .motion import TWO_PI
from .words import WORDS

NW = len(WORDS)

#: First half-width of the bracket kept around a refined event (radians of heading), widened
#: tenfold until the two sides are on either side of the event. Wide enough that the word's
#: existence is decided well away from rounding on both sides, so both one-sided paths close to
#: 1e-9; narrow enough that the one-sided limits are exact to ~1e-9.
EVENT_HALF_WIDTH = _core.EVENT_HALF_WIDTH
#: Knots this far inside an existence event carry the sign of the (square-root) slope there.
NUDGE = _core.NUDGE
#: Knots closer than this are one cluster when looking for a word pair's discrete minimum.
NEIGHBOUR_GAP = _core.NEIGHBOUR_GAP
#: Existence margin (normalised p^2, or 1 - |cos| of a CCC middle arc) at which the side of an
#: appearing word is placed.
EXIST_MARGIN = _core.EXIST_MARGIN
#: Rounds of event search (each looks between the knots the previous one added).
EVENT_ROUNDS = _core.EVENT_ROUNDS

KIND_WRAP, KIND_EXIST = _core.KIND_WRAP, _core.KIND_EXIST
#: Added to the kind of an event left unrefined because its cell cannot hold the optimum: the
#: pairs with its word are not smooth across that cell, and that is all.
PRUNED = _core.PRUNED
#: An event is left unrefined when its cell's floor is above the best knot by more than this
#: (relative to 1 + the best length): room for the rounding of the floors (an acos near -1
#: moves by 1e-8 for a change of 1e-16 in its argument).
FLOOR_SLACK = _core.FLOOR_SLACK


# ---- the NumPy-facing side ----

@dataclass
class TourSet:
    """P single-target problems: arrays with a leading problem axis."""

    start: np.ndarray  # (P, 3)
    goal: np.ndarray  # (P, 3)
    target: np.ndarray  # (P, 2)
    radius: np.ndarray  # (P,)
    approach: np.ndarray  # (P,)
    depart: np.ndarray  # (P,)
    allowed: np.ndarray  # (P, 6) bool
    evaluations: np.ndarray  # (P,) int, headings evaluated per problem
    window_lo: np.ndarray  # (P,) allowed headings: the CCW arc from window_lo ...
    window_span: np.ndarray  # (P,) ... of this length (2 pi: any heading)

    @classmethod
    def of(cls, start, goal, target, radius, approach, depart, allowed, window_lo=0.0,
           window_span=TWO_PI) -> TourSet:
        p = max(np.asarray(x, dtype=float).reshape(-1, k).shape[0]
                for x, k in ((start, 3), (goal, 3), (target, 2)))

        def arr(x, shape):
            return np.array(np.broadcast_to(np.asarray(x, dtype=float), shape))

        return cls(arr(start, (p, 3)), arr(goal, (p, 3)), arr(target, (p, 2)),
                   arr(radius, (p,)), arr(approach, (p,)), arr(depart, (p,)),
                   np.array(np.broadcast_to(np.asarray(allowed, dtype=bool), (p, NW))),
                   np.zeros(p, dtype=np.int64), arr(window_lo, (p,)) % TWO_PI,
                   np.clip(arr(window_span, (p,)), 0.0, TWO_PI))

    @classmethod
    def one(cls, start, goal, target, radius: float, approach: float, depart: float,
            allowed) -> TourSet:
        """One problem from checked values (:meth:`of` without the broadcasting)."""
        return cls(np.array([start], dtype=float), np.array([goal], dtype=float),
                   np.array([target], dtype=float), np.array([radius], dtype=float),
                   np.array([approach], dtype=float), np.array([depart], dtype=float),
                   np.array([allowed], dtype=bool), np.zeros(1, dtype=np.int64),
                   np.zeros(1), np.full(1, TWO_PI))

    @property
    def size(self) -> int:
        return self.start.shape[0]

    def take(self, rows) -> TourSet:
        """The problems ``rows`` (a slice or index array) as a new set."""
        return TourSet(*(getattr(self, k)[rows].copy() for k in self.__dataclass_fields__))

    def problems(self) -> tuple:
        """The problems as the compiled solver reads them, in place: a tuple of contiguous
        arrays (start, goal, target, radius, approach, depart, allowed, window_lo,
        window_span); the fields themselves where they are contiguous already."""
        def c(x):
            return np.ascontiguousarray(x, dtype=float)

        return (c(self.start), c(self.goal), c(self.target), c(self.radius), c(self.approach),
                c(self.depart), np.ascontiguousarray(self.allowed, dtype=bool),
                c(self.window_lo), c(self.window_span))

    def inside(self, pid, alpha):
        """Is each heading within its problem's window."""
        span = self.window_span[pid]
        off = (alpha - self.window_lo[pid]) % TWO_PI
        return (span >= TWO_PI) | (off <= span + 1e-15) | (off >= TWO_PI - 1e-15)

    def constraint(self, pid, alpha):
        """Entry states A and exit states B, (n, 3) each."""
        alpha = np.ascontiguousarray(alpha, dtype=float)
        a = np.empty(alpha.shape + (3,))
        b = np.empty(alpha.shape + (3,))
        _core.tour_ends(self.problems(), np.ascontiguousarray(pid, dtype=np.int64), alpha, a, b)
        return a, b

    def tables(self, pid, alpha, margins: bool = False):
        """Both legs' segment tables (n, 6, 3) and, if asked, existence margins (n, 6) (else
        None). A word is absent (NaN) where it is not allowed or where the kernel finds it
        absent (margin below -EXIST_TOL)."""
        pid = np.ascontiguousarray(pid, dtype=np.int64)
        alpha = np.ascontiguousarray(alpha, dtype=float)
        n = alpha.shape[0]
        if n == 1:
            self.evaluations[pid[0]] += 1
        else:
            np.add.at(self.evaluations, pid, 1)
        tab = np.empty((n, 2, NW, 3))
        marg = np.empty((n, 2, NW))
        _core.tour_evaluate(self.problems(), pid, alpha, tab, marg)
        if not margins:
            return tab[:, 0], tab[:, 1], None, None
        return tab[:, 0], tab[:, 1], marg[:, 0], marg[:, 1]

    def floors(self, pid, lo, hi):
        """The solver's pruning bounds over the cells [lo, hi] (headings, hi - lo small):
        (word, cell), (n, 2, 6) each, the floor of each word's length and of L over the
        tours using that word (``floors::word_floor`` and ``floors::cell_floors`` in
        ``src/cpp/include/dubtour/tour_floors.hpp``)."""
        pid = np.ascontiguousarray(pid, dtype=np.int64)
        lo = np.ascontiguousarray(lo, dtype=float)
        hi = np.ascontiguousarray(hi, dtype=float)
        t1, t2, m1, m2 = self.tables(pid, lo, margins=True)
        u1, u2, n1, n2 = self.tables(pid, hi, margins=True)
        word = np.empty((lo.shape[0], 2, NW))
        cell = np.empty((lo.shape[0], 2, NW))

        def both(a, b):
            return np.ascontiguousarray(np.stack([a, b], 1))

        _core.tour_floors(self.problems(), pid, lo, hi, both(t1, t2), both(u1, u2),
                          both(m1, m2), both(n1, n2), word, cell)
        return word, cell

    def lengths(self, pid, table):
        total = table.sum(axis=-1) * self.radius[pid, None]
        return np.where(np.isnan(total), np.inf, total)

    def derivatives(self, pid, alpha, t1, t2):
        """d(word length)/d(alpha) of every word of both legs, (n, 6) each (NaN where the
        closed form is undefined)."""
        pid = np.ascontiguousarray(pid, dtype=np.int64)
        alpha = np.ascontiguousarray(alpha, dtype=float)
        out = np.empty((alpha.shape[0], 2, NW))
        _core.tour_slopes(self.problems(), pid, alpha,
                          np.ascontiguousarray(np.stack([t1, t2], 1)), out)
        return out[:, 0], out[:, 1]

    def totals(self, pid, t1, t2):
        const = self.approach[pid] + self.depart[pid]
        return self.lengths(pid, t1).min(axis=1) + self.lengths(pid, t2).min(axis=1) + const


@dataclass
class Events:
    """Events of one problem: problem, leg (0 in, 1 out), word, kind, segment, and the two
    sides of each (headings just before and just after it)."""

    pid: np.ndarray
    leg: np.ndarray
    word: np.ndarray
    kind: np.ndarray
    seg: np.ndarray
    lo: np.ndarray
    hi: np.ndarray


def interval_flags(pid, alpha, ev: Events):
    """Per leg, (K-1, 6): the interval between items k and k+1 straddles an event of the word."""
    flags = np.zeros((2, pid.shape[0] - 1, NW), dtype=bool)
    if ev.lo.size:
        key = pid * 8.0 + alpha  # sorts like (pid, alpha): see Knots.key
        i0 = np.searchsorted(key, ev.pid * 8.0 + ev.lo, side="left")
        i1 = np.searchsorted(key, ev.pid * 8.0 + ev.hi, side="left")
        for k in np.flatnonzero(i1 > i0):  # events are few; each spans a handful of intervals
            flags[ev.leg[k], i0[k]:i1[k], ev.word[k]] = True
    return flags



def word_changes(ts: TourSet, pid, alpha, l1, l2, flags):
    """Headings where a leg's best word changes without an event: (pid, leg, word, alpha).

    Each crossing is refined by the compiled Illinois on the difference of the two words'
    lengths.
    """
    same = pid[1:] == pid[:-1]
    k = np.arange(pid.shape[0] - 1)
    js, legs, was, wbs = [], [], [], []
    for leg, lengths in enumerate((l1, l2)):
        best = np.argmin(lengths, axis=1)
        finite = np.isfinite(lengths.min(axis=1))
        change = (best[1:] != best[:-1]) & finite[1:] & finite[:-1] & same
        change &= ~flags[leg][k, best[:-1]] & ~flags[leg][k, best[1:]]
        j = np.flatnonzero(change)
        js.append(j)
        legs.append(np.full(j.shape, leg))
        was.append(best[j])
        wbs.append(best[j + 1])
    j, leg, wa, wb = (np.concatenate(x) for x in (js, legs, was, wbs))
    if j.size == 0:
        z = np.zeros(0, dtype=int)
        return z, z, z, np.zeros(0)
    lengths = np.stack([l1, l2], axis=1)  # (K, 2, 6)
    root = np.empty(j.size)
    count = np.zeros(j.size, dtype=np.int64)
    _core.tour_word_changes(ts.problems(), np.ascontiguousarray(pid[j], dtype=np.int64),
                            *(np.ascontiguousarray(x, dtype=np.int64) for x in (leg, wa, wb)),
                            *(np.ascontiguousarray(x, dtype=float) for x in (
                                alpha[j], alpha[j + 1],
                                lengths[j, leg, wa] - lengths[j, leg, wb],
                                lengths[j + 1, leg, wa] - lengths[j + 1, leg, wb])),
                            root, count)
    np.add.at(ts.evaluations, pid[j], count)
    return pid[j], leg, wb, root



@dataclass
class Analysis:
    """Everything the breakpoint report needs, for one problem: the knots with both legs'
    tables and lengths, the events, and which knot intervals straddle an event of a word."""

    pid: np.ndarray
    alpha: np.ndarray
    events: Events
    t1: np.ndarray
    t2: np.ndarray
    l1: np.ndarray
    l2: np.ndarray
    flags: np.ndarray
    total: np.ndarray


def _analysis(ts: TourSet, kal, ktab, ev) -> Analysis:
    pid = np.zeros(kal.shape[0], dtype=np.int64)
    t1, t2 = ktab[:, 0], ktab[:, 1]
    l1, l2 = ts.lengths(pid, t1), ts.lengths(pid, t2)
    events = Events(np.zeros(ev.shape[0], dtype=np.int64), *(ev[:, i].astype(np.int64)
                    for i in (1, 2, 0, 3)), ev[:, 4].copy(), ev[:, 5].copy())
    flags = interval_flags(pid, kal, events)
    total = l1.min(axis=1) + l2.min(axis=1) + (ts.approach[0] + ts.depart[0])
    return Analysis(pid, kal, events, t1, t2, l1, l2, flags, total)


def solve_exact(ts: TourSet, grid: int = 128, analysis: bool = False, workers: int = 0):
    """Best heading of every problem: (alpha, total length, is_breakpoint, analysis).

    ``alpha`` is NaN (and the total inf) where no tour exists. For a one-problem set, when
    asked, ``analysis`` is a function giving the :class:`Analysis` (knots and events, for the
    breakpoint report), else None; the search then refines every event (no pruning) and
    keeps its knots, which costs about twice as much. ``workers``: threads (0: every core).
    """
    if analysis:
        if ts.size != 1:
            raise ValueError("analysis is for a one-problem set")
        a, t, e, n, kal, ktab, ev = _core.tour_solve_one(ts.problems(), 0, int(grid), True)
        ts.evaluations[0] += n
        return (np.array([a]), np.array([t]), np.array([e]),
                partial(_analysis, ts, kal, ktab, ev))
    alpha = np.empty(ts.size)
    total = np.empty(ts.size)
    at_event = np.zeros(ts.size, dtype=np.bool_)
    evals = np.ascontiguousarray(ts.evaluations, dtype=np.int64)
    _core.tour_solve_many(ts.problems(), int(grid), alpha, total, at_event, evals, int(workers))
    ts.evaluations = evals
    return alpha, total, at_event, None


def analyse(ts: TourSet, grid: int) -> Analysis:
    """Knots and events of a one-problem set (see :func:`solve_exact`)."""
    return solve_exact(ts, grid, analysis=True)[3]()


# ---- knife-edge optima: a heading that other implementations evaluate alike ----

#: Where the optimum is a breakpoint (an arc of a leg's word exactly 0, a word just appearing),
#: the heading reported is moved a little inside the feasible side, so that code that wraps
#: angles naively or tests existence with another tolerance (pydubins, much autopilot code,
#: OMPL) evaluates the same tour: every turn of the best word at least ARC_MARGIN rad from 0
#: and from a full turn, every allowed word existing with a margin of at least EXIST_CLEARANCE
#: (1 + d^2) or absent by ABSENT_MARGIN, at a cost of at most MARGIN_COST (1 + L). The rule and
#: the step search are the core's (``src/cpp/include/dubtour/tour_margin.hpp``).
ARC_MARGIN = _core.ARC_MARGIN
EXIST_CLEARANCE = _core.EXIST_CLEARANCE
ABSENT_MARGIN = _core.ABSENT_MARGIN
MARGIN_COST = _core.MARGIN_COST


def clear_headings(ts: TourSet, alpha, total, at_event, workers: int = 1):
    """Move each breakpoint optimum a margin inside its feasible side.

    ``alpha``, ``total``: the solver's headings and lengths (NaN / inf where no tour exists);
    ``at_event``: which are breakpoints (one-sided limits). Returns (heading, length): the same
    for a stationary optimum and for a breakpoint whose legs already clear the margins, else
    the smallest move that does (see ARC_MARGIN), which costs at most MARGIN_COST (1 + total).
    The headings evaluated are counted in ``ts.evaluations``.
    """
    heading = np.array(alpha, dtype=float)
    length = np.array(total, dtype=float)
    evals = np.ascontiguousarray(ts.evaluations, dtype=np.int64)
    _core.tour_clear_many(ts.problems(), heading, length,
                          np.ascontiguousarray(at_event, dtype=bool), evals, int(workers))
    ts.evaluations = evals
    return heading, length
