"""Touring one target under tactical constraints (Wong, Kapila & Vaidyanathan, CDC 2004).

The vehicle flies from ``start`` to the entry point A of a straight constraint segment through
the target, along the segment with heading alpha, and from its exit point B to ``goal``::

    u = (cos alpha, sin alpha),  A = T - approach * u,  B = T + depart * u
    L(alpha) = D(start, (A, alpha)) + (approach + depart) + D((B, alpha), goal)

where D is the shortest Dubins length over the allowed words. ``approach = depart = 0`` is the
paper's Fig. 1(e1) (pass through T), both positive is Fig. 1(e2), ``depart < 0`` is the
look-ahead sensor of Fig. 1(e3).

L is smooth except at finitely many breakpoints: where a leg's best word changes, where a word
appears or disappears, and where an arc of a word wraps through 0 / 2 pi (the word's length
jumps by 2 pi r; the paper's "collapse to CC or C"). For a fixed pair of words (one per leg) the
sum of the two word lengths is smooth between that pair's own wrap and existence events, and
the minimum of L is the minimum over word pairs. So the exact solver brackets every such event
and refines it to adjacent floating-point headings, then finds every stationary point of every
word pair on its smooth pieces from the sign changes of the closed-form derivative; the optimum
is the best of all stationary points and all one-sided event limits.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass, field
from functools import cached_property

import numpy as np

from . import _core
from .errors import InvalidParameterError, InvalidRadiusError
from .motion import TWO_PI
from .path import DubinsPath, _path
from .tour_exact import (
    KIND_EXIST,
    Analysis,
    TourSet,
    analyse,
    clear_headings,
    solve_exact,
    word_changes,
)
from .validate import (
    as_choice,
    as_count,
    as_length,
    as_lengths,
    as_point,
    as_points,
    as_positive,
    as_radius,
    as_state,
    as_states,
    as_workers,
    check_extent,
)
from .words import WORDS, WordsLike, parse_words, word_mask

METHODS = ("exact", "paper", "grid")

#: Most bracketing cells of the exact (and the paper's) search: its store of knots grows as
#: about 3 kB a cell (65,536 cells: some 200 MB); the default, 128, already brackets every
#: event. The grid method samples at most MAX_GRID_HEADINGS headings (each costs two tables
#: of six words, ~300 bytes, held at once).
MAX_GRID = 65_536
MAX_GRID_HEADINGS = 1_000_000
LEGS = ("inbound", "outbound")
SEGMENT_NAMES = ("first arc", "middle", "last arc")


@dataclass(frozen=True)
class Breakpoint:
    """A heading where L(alpha) is not smooth.

    >>> r = solve_tour((0, 0, np.pi / 2), (0, -1, -np.pi / 2), (0.5, -0.5), 1.0,
    ...                approach=1.0, depart=-0.5, words="ccc")
    >>> b = r.breakpoints[0]
    >>> round(b.alpha, 4), b.leg, b.kind, b.word, round(b.left, 4), round(b.right, 4)
    (0.3516, 'inbound', 'wrap', 'RLR', 12.4636, 18.2736)
    """

    alpha: float
    """The heading, radians in [0, 2 pi); for a jump, on the side where L is lower (within
    ~1e-10 of the event), so that L(alpha) is the lower one-sided limit."""
    leg: str
    """``"inbound"`` (start to the segment) or ``"outbound"`` (segment to goal)."""
    kind: str
    """``"word-change"``, ``"wrap"`` (an arc of the word passes 0 / 2 pi), ``"appear"`` or
    ``"disappear"`` (the word starts or stops existing as alpha increases)."""
    word: str
    """The word concerned (for a word change, the best word after the breakpoint)."""
    left: float
    """Limit of L as alpha approaches from below."""
    right: float
    """Limit of L as alpha approaches from above."""
    detail: str = ""

    def to_dict(self) -> dict:
        return {
            "alpha": self.alpha,
            "alpha_deg": float(np.degrees(self.alpha)),
            "leg": self.leg,
            "kind": self.kind,
            "word": self.word,
            "detail": self.detail,
            "left": self.left,
            "right": self.right,
        }


@dataclass(frozen=True)
class _AtHeading:
    """L at one heading and both legs' shortest paths there (None where a leg has no word)."""

    total: float
    inbound: DubinsPath | None
    outbound: DubinsPath | None


@dataclass(frozen=True)
class TourProblem:
    """A single-target touring problem; ``length(alpha)`` is the paper's L(alpha).

    >>> p = TourProblem.build((0, 0, np.pi / 2), (0, -1, -np.pi / 2), (0.5, -0.5), 1.0,
    ...                       approach=1.0, depart=-0.5, words="ccc")
    >>> round(p.length(0.3516), 4)
    12.4636
    """

    start: np.ndarray
    goal: np.ndarray
    target: np.ndarray
    radius: float
    approach: float = 0.0
    depart: float = 0.0
    words: tuple[str, ...] = WORDS
    cache: list = field(default_factory=list, compare=False, repr=False)

    @classmethod
    def build(cls, start, goal, target, radius, approach=0.0, depart=0.0,
              words: WordsLike = "all") -> TourProblem:
        """Validate the inputs and build the problem."""
        s = as_state(start, "start")
        g = as_state(goal, "goal")
        t = as_point(target, "target")
        r = as_radius(radius)
        if not isinstance(r, float):
            raise InvalidParameterError(f"radius: expected one number, got shape {np.shape(r)}")
        la = as_length(approach, "approach")
        lb = as_length(depart, "depart")
        check_extent(r, "start, goal, target, approach, depart", s[:2], g[:2],
                     np.abs(t) + max(abs(la), abs(lb)))
        if la + lb < 0:
            raise InvalidParameterError(
                f"approach + depart: the constraint segment length must be >= 0, got "
                f"approach={la!r} + depart={lb!r} = {la + lb!r}"
            )
        return cls(s, g, t, r, la, lb, parse_words(words))

    @property
    def segment_length(self) -> float:
        """Length of the straight constraint segment, approach + depart."""
        return self.approach + self.depart

    @property
    def tours(self) -> TourSet:
        """This problem as a one-problem :class:`TourSet` (built once; counts evaluations)."""
        if not self.cache:
            self.cache.append(TourSet.one(self.start, self.goal, self.target, self.radius,
                                          self.approach, self.depart, word_mask(self.words)))
        return self.cache[0]

    @property
    def evaluations(self) -> int:
        return int(self.tours.evaluations[0])

    def _items(self, alpha):
        alpha = np.asarray(alpha, dtype=float)
        flat = alpha.reshape(-1)
        return alpha.shape, np.zeros(flat.shape, dtype=int), flat

    def constraint(self, alpha) -> tuple[np.ndarray, np.ndarray]:
        """Entry state A and exit state B of the constraint segment, each (..., 3)."""
        shape, pid, flat = self._items(alpha)
        a, b = self.tours.constraint(pid, flat)
        return a.reshape(shape + (3,)), b.reshape(shape + (3,))

    def word_lengths(self, alpha) -> tuple[np.ndarray, np.ndarray]:
        """Length of every word of each leg, (n, 6) each, ``inf`` where absent."""
        _, pid, flat = self._items(alpha)
        t1, t2, _, _ = self.tours.tables(pid, flat)
        return self.tours.lengths(pid, t1), self.tours.lengths(pid, t2)

    def length(self, alpha):
        """L(alpha): the total tour length (legs plus constraint segment), vectorised.

        >>> p = TourProblem.build((0, 0, np.pi / 2), (0, -1, -np.pi / 2), (0.5, -0.5), 1.0,
        ...                       approach=1.0, depart=-0.5, words="ccc")
        >>> round(float(p.length(0.3516)), 3)
        12.464
        """
        shape, pid, flat = self._items(alpha)
        t1, t2, _, _ = self.tours.tables(pid, flat)
        total = self.tours.totals(pid, t1, t2)
        return total.reshape(shape) if shape else float(total[0])

    def derivative(self, alpha):
        """dL/d(alpha) of the best words (one-sided at breakpoints), vectorised; NaN where
        the closed form is undefined (where a word just appears, its slope is infinite)."""
        shape, pid, flat = self._items(alpha)
        ts = self.tours
        t1, t2, _, _ = ts.tables(pid, flat)
        d1, d2 = ts.derivatives(pid, flat, t1, t2)
        rows = np.arange(flat.shape[0])
        out = (d1[rows, np.argmin(ts.lengths(pid, t1), axis=1)]
               + d2[rows, np.argmin(ts.lengths(pid, t2), axis=1)])
        return out.reshape(shape) if shape else float(out[0])

    def slope(self, alpha):
        """dL/dalpha where the closed form is defined, else a central difference of L."""
        alpha = np.asarray(alpha, dtype=float)
        g = np.asarray(self.derivative(alpha), dtype=float)
        bad = ~np.isfinite(g)
        if bad.any():
            h = 1e-7
            a = alpha[bad]
            g = g.copy()
            with np.errstate(invalid="ignore"):  # inf - inf where no word exists nearby
                g[bad] = (self.length(a + h) - self.length(a - h)) / (2 * h)
        return np.nan_to_num(g, nan=0.0, posinf=0.0, neginf=0.0)

    def _at(self, alpha: float) -> _AtHeading:
        """L and both legs' shortest paths at one heading, in one call of the core: the same
        numbers as :meth:`length` and :meth:`legs` give (and counted as one evaluation)."""
        ts = self.tours
        t1, t2, bx, by = _core.tour_at(ts.problems(), 0, alpha)
        ts.evaluations[0] += 1
        r = self.radius
        least, paths = [], []
        for q0, tab in ((self.start, t1), ((bx, by, alpha), t2)):
            best, i, low = np.inf, -1, np.inf
            for k in range(0, 18, 3):
                s = tab[k] + tab[k + 1] + tab[k + 2]
                if s < best:  # the first shortest word, as legs() picks it (NaN never below)
                    best, i = s, k
                if s * r < low:  # the least length, as lengths() and totals() find it
                    low = s * r
            least.append(low)
            paths.append(_path(q0, r, i // 3, tab[i:i + 3]) if i >= 0 else None)
        return _AtHeading(least[0] + least[1] + (self.approach + self.depart), paths[0],
                          paths[1])

    def legs(self, alpha: float) -> tuple[DubinsPath | None, DubinsPath | None]:
        """The two shortest leg paths at heading ``alpha``."""
        pid, flat = np.zeros(1, dtype=np.int64), np.array([alpha], dtype=float)
        ts = self.tours
        t1, t2, _, _ = ts.tables(pid, flat)
        _, b = ts.constraint(pid, flat)
        out = []
        for q0, table in ((self.start, t1[0]), (b[0], t2[0])):
            # the first shortest word; a NaN sum (absent) is never below
            best, i = np.inf, -1
            for k, (t, p, q) in enumerate(table.tolist()):
                if t + p + q < best:
                    best, i = t + p + q, k
            out.append(_path(q0, self.radius, i, table[i]) if i >= 0 else None)
        return out[0], out[1]


@dataclass(frozen=True)
class TourResult:
    """The optimal tour of one target.

    >>> r = solve_tour((0, 0, 3 * np.pi / 2), (1, 0, 3 * np.pi / 2), (-0.4, 0), 1.0,
    ...                approach=1.0, depart=-0.5, words="ccc")
    >>> round(r.heading, 4), round(r.length, 4), round(r.legs_length, 4), r.optimum
    (0.9843, 11.9603, 11.4603, 'stationary')
    """

    heading: float
    """alpha*, the heading along the constraint segment, radians in [0, 2 pi). Where the
    optimum is a breakpoint this is a heading a stated margin inside the feasible side of it,
    not the infimum itself (see :attr:`infimum_heading` and :attr:`margin`); at a stationary
    optimum the two are the same."""
    length: float
    """Total length at :attr:`heading`: both legs plus the constraint segment."""
    legs_length: float
    """Length of the two legs only (what the paper prints in Section VI)."""
    inbound: DubinsPath
    """Start to the entry point A of the constraint segment."""
    outbound: DubinsPath
    """Exit point B of the constraint segment to the goal."""
    optimum: str
    """``"stationary"`` (dL/dalpha = 0 inside a smooth piece) or ``"breakpoint"``."""
    report: Callable[[], list[Breakpoint]] = field(repr=False, compare=False)
    evaluations: int
    """How many headings L(alpha) was evaluated at (both legs each time) to find the optimum."""
    method: str
    problem: TourProblem
    infimum_heading: float
    """The heading of the exact optimum, radians in [0, 2 pi). At a breakpoint L there is a
    one-sided limit: an arc of a leg is exactly 0 there (a full turn on the other side) or a
    word is just appearing. OMPL evaluates it alike, but code that wraps angles with a plain
    ``% (2 pi)`` (pydubins, much autopilot code) flies a full circle more, and code with a
    stricter existence test finds no such word; so :attr:`heading` is moved off it."""
    infimum_length: float
    """The exact optimum's length, L at :attr:`infimum_heading` (<= :attr:`length`)."""

    @property
    def margin(self) -> float:
        """How far (radians) :attr:`heading` was moved from :attr:`infimum_heading`: 0 where
        the optimum is stationary; at a breakpoint, the smallest move (on a doubling ladder
        from 1e-11 rad) after which every turn of both legs' words is at least
        ``dubtour.tour_exact.ARC_MARGIN`` (1e-6 rad) from 0 and a full turn and every allowed
        word exists or is absent by a clear margin (the rule in full: ``ARC_MARGIN``'s
        comment in ``dubtour/tour_exact.py``); typically 1e-10 to 1e-5 rad."""
        d = (self.heading - self.infimum_heading) % TWO_PI
        return float(min(d, TWO_PI - d))

    @property
    def margin_cost(self) -> float:
        """What the move costs: :attr:`length` - :attr:`infimum_length`, never more than
        ``MARGIN_COST`` (1e-4) times 1 + the length (measured: at most 3e-5 of it, on
        thousands of random problems)."""
        return float(max(self.length - self.infimum_length, 0.0))

    @cached_property
    def breakpoints(self) -> list[Breakpoint]:
        """Headings where L is not smooth, with their kind and both one-sided limits of L.

        Worked out on first access from the solver's knots and events (the word changes are
        refined then), so a caller that only wants the optimum does not pay for the report.
        """
        return self.report()

    @property
    def heading_deg(self) -> float:
        return float(np.degrees(self.heading))

    @property
    def segment(self) -> tuple[np.ndarray, np.ndarray]:
        """Entry and exit states (A, B) of the constraint segment."""
        a, b = self.problem.constraint(np.array(self.heading))
        return a, b

    def _repr_svg_(self) -> str:
        """A picture of this tour for Jupyter's rich display (see :mod:`dubtour.svg`)."""
        from .svg import tour_svg

        return tour_svg(self)

    def to_dict(self) -> dict:
        a, b = self.segment
        p = self.problem
        return {
            "method": self.method,
            "heading": self.heading,
            "heading_deg": self.heading_deg,
            "length": self.length,
            "infimum_heading": self.infimum_heading,
            "infimum_heading_deg": float(np.degrees(self.infimum_heading)),
            "infimum_length": self.infimum_length,
            "margin": self.margin,
            "margin_cost": self.margin_cost,
            "legs_length": self.legs_length,
            "segment_length": p.segment_length,
            "optimum": self.optimum,
            "evaluations": self.evaluations,
            "start": p.start.tolist(),
            "goal": p.goal.tolist(),
            "target": p.target.tolist(),
            "radius": p.radius,
            "approach": p.approach,
            "depart": p.depart,
            "words": list(p.words),
            "entry": a.tolist(),
            "exit": b.tolist(),
            "legs": {"inbound": self.inbound.to_dict(), "outbound": self.outbound.to_dict()},
            "breakpoints": [bp.to_dict() for bp in self.breakpoints],
        }


def _breakpoints(problem: TourProblem, an: Analysis) -> list[Breakpoint]:
    """Headings where L itself is not smooth, from the analysis of a one-problem set."""
    ts = problem.tours
    ev = an.events
    best = (np.argmin(an.l1, axis=1), np.argmin(an.l2, axis=1))
    out = []
    # Events at one heading (two words wrapping together, say) share the widest pair of sides,
    # so that every one of them reports the limits of L itself.
    mid = 0.5 * (ev.lo + ev.hi)
    lo_side, hi_side = ev.lo.copy(), ev.hi.copy()
    for k in range(ev.lo.size):
        together = np.abs(mid - mid[k]) < 1e-7
        lo_side[k], hi_side[k] = ev.lo[together].min(), ev.hi[together].max()
    for k in range(ev.lo.size):
        i0 = int(np.searchsorted(an.alpha, lo_side[k]))
        i1 = int(np.searchsorted(an.alpha, hi_side[k]))
        leg, w = int(ev.leg[k]), int(ev.word[k])
        if best[leg][i0] != w and best[leg][i1] != w:
            continue  # an event of a word that is not the leg's best on either side
        if ev.kind[k] == KIND_EXIST:
            exists_after = np.isfinite((an.l1, an.l2)[leg][i1, w])
            name, detail = ("appear" if exists_after else "disappear"), ""
        else:
            name, detail = "wrap", SEGMENT_NAMES[int(ev.seg[k])]
        # Located on the side where L is lower: that one-sided limit is attained there.
        at = lo_side[k] if an.total[i0] <= an.total[i1] else hi_side[k]
        out.append(Breakpoint(float(at % TWO_PI), LEGS[leg], name, WORDS[w],
                              float(an.total[i0]), float(an.total[i1]), detail))
    cpid, cleg, cword, calpha = word_changes(ts, an.pid, an.alpha, an.l1, an.l2, an.flags)
    if calpha.size:
        values = problem.length(calpha)
        for leg, w, alpha, value in zip(cleg, cword, calpha, values, strict=True):
            out.append(Breakpoint(float(alpha % TWO_PI), LEGS[int(leg)], "word-change",
                                  WORDS[int(w)], float(value), float(value)))
    # An event at alpha = 0 is also seen at 2 pi; keep one.
    out.sort(key=lambda b: (b.alpha, b.leg, b.kind, b.word, b.detail))
    unique: list[Breakpoint] = []
    for b in out:
        same = [u for u in unique[-4:] + unique[:2]
                if (u.leg, u.kind, u.word, u.detail) == (b.leg, b.kind, b.word, b.detail)
                and min(abs(b.alpha - u.alpha), TWO_PI - abs(b.alpha - u.alpha)) < 1e-7]
        if not same:
            unique.append(b)
    return unique


def _solve_exact(problem: TourProblem, grid: int):
    # the optimum by the pruned search (as solve_tours finds it); the breakpoint report, if
    # asked for, by a second search that refines every event
    alpha, _, at_event, _ = solve_exact(problem.tours, grid)
    return float(alpha[0]), ("breakpoint" if at_event[0] else "stationary"), \
        lambda: _breakpoints(problem, analyse(problem.tours, grid))

def _solve_grid(problem: TourProblem, grid: int):
    alpha = np.arange(grid) * (TWO_PI / grid)
    total = problem.length(alpha)
    i = int(np.argmin(total))
    return float(alpha[i]), "grid", lambda: []


def _solve_paper(problem: TourProblem, grid: int):
    """The paper's hybrid algorithm, on each smooth piece of L between its breakpoints.

    Reading of the "simulated dynamics" (Yang & Kapila, CDC 2002), which the paper does not
    spell out: alpha moves like a damped particle driven by -dL/dalpha,
    alpha'' = -c alpha' - k dL/dalpha, stepped with semi-implicit Euler and kept inside the
    piece (velocity zeroed on hitting an end); it stops when both |alpha'| and |dL/dalpha|
    vanish. If the particle comes to rest against an end with the slope pushing outwards, the
    piece has no interior stationary point and the second stage runs: bisection on the sign of
    dL/dalpha, which converges to the end of the piece with the smaller length. Then the best
    piece wins.
    """
    bps = _breakpoints(problem, analyse(problem.tours, grid))
    edges = sorted({b.alpha for b in bps})
    eps = 1e-12
    if edges:
        a = np.array(edges)
        b = np.append(a[1:], a[0] + TWO_PI)
        lo, hi = a + eps, b - eps
    else:
        lo, hi = np.array([0.0]), np.array([TWO_PI])
    lo, hi = lo[hi > lo], hi[hi > lo]
    scale = max(problem.radius, abs(problem.approach), abs(problem.depart),
                float(np.hypot(*(problem.target - problem.start[:2]))),
                float(np.hypot(*(problem.target - problem.goal[:2]))))
    k, c, dt = 1.0 / scale, 2.0, 0.2
    x = 0.5 * (lo + hi)
    v = np.zeros_like(x)
    at_rest = np.zeros(x.shape, dtype=bool)
    for _ in range(3000):
        g = problem.slope(x)
        done = (np.abs(v) < 1e-10) & (np.abs(g) < 1e-9 * scale)
        at_rest |= done
        if at_rest.all():
            break
        v = np.where(at_rest, 0.0, v + dt * (-c * v - k * g))
        nx = x + dt * v
        hit = (nx <= lo) | (nx >= hi)
        x = np.where(at_rest, x, np.clip(nx, lo, hi))
        v = np.where(hit, 0.0, v)
        # Resting against an end with the slope pushing out: no interior minimum here.
        pushed = ((x <= lo) & (g > 0)) | ((x >= hi) & (g < 0))
        at_rest |= pushed & hit
    g = problem.slope(x)
    boundary = ~((np.abs(g) < 1e-6 * scale) & (x > lo) & (x < hi))
    if boundary.any():
        blo, bhi = lo[boundary].copy(), hi[boundary].copy()
        for _ in range(60):
            mid = 0.5 * (blo + bhi)
            up = problem.slope(mid) > 0
            bhi = np.where(up, mid, bhi)
            blo = np.where(up, blo, mid)
        ends = np.where(problem.length(blo) <= problem.length(bhi), blo, bhi)
        x = x.copy()
        x[boundary] = ends
    values = problem.length(x % TWO_PI)
    i = int(np.argmin(values))
    # Bisection on the slope's sign also lands on an interior stationary point when there is one.
    at_end = min(x[i] - lo[i], hi[i] - x[i]) < 1e-9
    return float(x[i] % TWO_PI), ("breakpoint" if at_end else "stationary"), lambda: bps


_SOLVERS = {"exact": _solve_exact, "paper": _solve_paper, "grid": _solve_grid}


def solve_tour(start, goal, target, radius: float, *, approach: float = 0.0, depart: float = 0.0,
               words: WordsLike = "all", method: str = "exact", grid: int | None = None
               ) -> TourResult:
    """Optimal tour from ``start`` to ``goal`` through ``target`` with the constraint segment.

    ``approach`` (la) and ``depart`` (lb) are the distances of the segment's entry before the
    target and of its exit after it (``depart < 0``: leave before the target; la + lb >= 0).
    ``method`` is ``"exact"`` (global optimum), ``"paper"`` (the paper's hybrid algorithm) or
    ``"grid"`` (dense sampling of ``grid`` headings, default 10,000). For ``exact`` and ``paper``
    ``grid`` is the number of bracketing cells (default 128).

    >>> r = solve_tour((0, 0, 3 * np.pi / 2), (1, 0, 3 * np.pi / 2), (-0.4, 0), 1.0,
    ...                approach=1.0, depart=-0.5, words="ccc")
    >>> round(r.heading, 4), round(r.length, 4), round(r.legs_length, 4), r.optimum
    (0.9843, 11.9603, 11.4603, 'stationary')
    """
    method = as_choice(method, "method", METHODS)
    problem = TourProblem.build(start, goal, target, radius, approach, depart, words)
    if grid is None:
        grid = 10_000 if method == "grid" else 128
    grid = as_count(grid, "grid", 8, MAX_GRID_HEADINGS if method == "grid" else MAX_GRID,
                    "sampled headings" if method == "grid" else "bracketing cells")
    if not word_mask(problem.words).any():  # pragma: no cover - parse_words refuses this
        raise InvalidParameterError("words: empty")
    infimum, optimum, report = _SOLVERS[method](problem, int(grid))
    infimum = _wrap(infimum)
    counted = problem.tours.evaluations.copy()  # the search's count; the move is not in it
    # L at the infimum; for a stationary optimum of the exact search it is the legs' sum
    # worked out below (no heading from that search: no tour)
    stationary = method == "exact" and optimum == "stationary"
    at = None if stationary else problem._at(infimum)
    inf_length = np.inf if at is None else at.total
    if not np.isfinite(infimum if stationary else inf_length):
        raise _no_tour(problem)
    alpha = infimum
    if optimum == "breakpoint":  # a one-sided limit, knife-edge: step inside it
        h, _ = clear_headings(problem.tours, np.array([infimum]), np.array([inf_length]),
                              np.array([optimum == "breakpoint"]))
        alpha = _wrap(float(h[0]))
    problem.tours.evaluations[:] = counted
    if at is None or alpha != infimum:
        at = problem._at(alpha)
    else:  # the same heading again: the same legs (counted as legs() would count them)
        problem.tours.evaluations[0] += 1
    inbound, outbound = at.inbound, at.outbound
    if inbound is None or outbound is None:
        raise _no_tour(problem)
    legs = inbound.length + outbound.length
    length = legs + problem.segment_length
    if alpha == infimum:
        inf_length = length  # the same number, not another sum of it
    return TourResult(alpha, length, legs, inbound, outbound, optimum, report,
                      problem.evaluations, method, problem, infimum, float(inf_length))


def _no_tour(problem: TourProblem) -> InvalidParameterError:
    return InvalidParameterError(f"words: no tour exists with words {','.join(problem.words)} "
                                 "for these states at any heading")


def _wrap(alpha: float) -> float:
    """A heading in [0, 2 pi) (a value a hair below 0 wraps to 2 pi itself: that is 0)."""
    alpha = float(alpha) % TWO_PI
    return 0.0 if alpha >= TWO_PI else alpha


def _rows(value: np.ndarray, name: str, tail: tuple[int, ...]) -> np.ndarray:
    """A checked input as a batch: (N, *tail) for N >= 1 problems, or raise naming it."""
    if value.ndim > 1 + len(tail):
        raise InvalidParameterError(f"{name}: expected one value or a batch of shape "
                                    f"(N{''.join(f', {k}' for k in tail)}), got shape "
                                    f"{value.shape}")
    return value.reshape((-1, *tail))


def _tour_set(start, goal, target, radius, approach, depart, words) -> tuple[TourSet, int]:
    """The checked inputs of :func:`solve_tours` as a problem set, and its size."""
    arrays = {
        "start": _rows(as_states(start, "start"), "start", (3,)),
        "goal": _rows(as_states(goal, "goal"), "goal", (3,)),
        "target": _rows(as_points(target, "target"), "target", (2,)),
        "radius": _rows(as_positive(radius, "radius", InvalidRadiusError), "radius", ()),
        "approach": _rows(as_lengths(approach, "approach"), "approach", ()),
        "depart": _rows(as_lengths(depart, "depart"), "depart", ()),
    }
    n = max(a.shape[0] for a in arrays.values())
    batches = {k: a.shape[0] for k, a in arrays.items() if a.shape[0] != 1}
    if len(set(batches.values())) > 1:
        raise InvalidParameterError(
            f"{', '.join(batches)}: batches of {', '.join(map(str, batches.values()))} "
            f"problems do not match; give one value or N of each")
    if isinstance(words, str):
        allowed = word_mask(words)
    else:
        try:
            selections = list(words)
        except TypeError:
            raise InvalidParameterError(f"words: expected a selection such as 'all' or a "
                                        f"sequence of N of them, got {words!r}") from None
        if len(selections) not in (1, n):
            raise InvalidParameterError(f"words: {len(selections)} selections for {n} "
                                        f"problems; give one or N of them")
        allowed = np.array([word_mask(w) for w in selections])
    if any(a.shape[0] not in (1, n) for a in arrays.values()):
        raise InvalidParameterError(
            f"{', '.join(k for k, a in arrays.items() if a.shape[0] not in (1, n))}: "
            f"expected one value or {n} (one a problem)")
    arrays = {k: np.broadcast_to(a, (n, *a.shape[1:])) for k, a in arrays.items()}
    la, lb = arrays["approach"], arrays["depart"]
    short = np.flatnonzero(la + lb < 0)
    if short.size:
        i = int(short[0])
        raise InvalidParameterError(
            f"approach + depart[{i}]: the constraint segment length must be >= 0, got "
            f"approach={la[i]!r} + depart={lb[i]!r} = {la[i] + lb[i]!r}")
    reach = np.maximum(np.abs(la), np.abs(lb))
    t = arrays["target"]
    check_extent(arrays["radius"], "start, goal, target, approach, depart",
                 arrays["start"][:, 0], arrays["start"][:, 1], arrays["goal"][:, 0],
                 arrays["goal"][:, 1], np.abs(t[:, 0]) + reach, np.abs(t[:, 1]) + reach)
    return TourSet.of(arrays["start"], arrays["goal"], t, arrays["radius"], la, lb,
                      allowed), n


def solve_tours(start, goal, target, radius, *, approach=0.0, depart=0.0, words="all",
                grid: int = 128, workers: int | None = None) -> dict[str, np.ndarray]:
    """The exact solver on many problems at once; the same answers as :func:`solve_tour`.

    Arguments broadcast to N problems: ``start``/``goal`` (N, 3), ``target`` (N, 2),
    ``radius``/``approach``/``depart`` (N,). ``words`` is one selection for all problems or a
    sequence of N selections. Every input is checked as :func:`solve_tour` checks it, and the
    first bad one is named with its index (``start[4].heading: ...``); ``dubtour batch``
    checks every row first and reports bad ones instead of solving them. Returns arrays:
    ``heading``, ``length``, ``legs_length``, ``inbound_word`` and ``outbound_word`` (word
    strings, "" where no tour exists), ``optimum`` ("stationary", "breakpoint" or "" where no
    tour exists), and ``infimum_heading``, ``infimum_length``: as in :class:`TourResult`,
    ``heading`` and the rest are a margin inside a breakpoint optimum, these are the exact
    infimum (the same at a stationary optimum). ``workers``: threads of the compiled solver
    (None: every core; the GIL is released while it runs).

    >>> out = solve_tours([[0, 0, 3 * np.pi / 2], [0, 0, np.pi / 2]],
    ...                   [[1, 0, 3 * np.pi / 2], [0, -1, -np.pi / 2]],
    ...                   [[-0.4, 0], [0.5, -0.5]], 1.0, approach=1.0, depart=-0.5, words="ccc")
    >>> out["heading"].round(4).tolist(), out["length"].round(4).tolist()
    ([0.9843, 0.3516], [11.9603, 12.4636])
    """
    out = solve_tours_coded(start, goal, target, radius, approach=approach, depart=depart,
                            words=words, grid=grid, workers=workers)
    for key, names in CODED.items():
        out[key] = np.array(names)[out[key]]
    return out


#: The columns that :func:`solve_tours_coded` gives as indices into these names.
CODED = {"inbound_word": WORDS + ("",), "outbound_word": WORDS + ("",),
         "optimum": ("stationary", "breakpoint", "")}


def solve_tours_coded(start, goal, target, radius, *, approach=0.0, depart=0.0, words="all",
                      grid: int = 128, workers: int | None = None) -> dict[str, np.ndarray]:
    """:func:`solve_tours` with its text columns as indices into :data:`CODED`'s names
    (what ``dubtour batch`` writes from, without building strings a row).

    >>> out = solve_tours_coded([0, 0, 0], [4, 0, 0], [2, 1], 1.0, words="csc")
    >>> [CODED[k][out[k][0]] for k in ("inbound_word", "outbound_word", "optimum")]
    ['LSR', 'RSL', 'stationary']
    """
    threads = as_workers(workers)
    ts, n = _tour_set(start, goal, target, radius, approach, depart, words)
    grid = as_count(grid, "grid", 8, MAX_GRID, "bracketing cells")
    # the search, the move off a breakpoint (clear_headings) and the tour at the heading
    # reported, in one compiled pass a problem
    infimum, inf_length, alpha, legs = np.empty(n), np.empty(n), np.empty(n), np.empty(n)
    at_event = np.zeros(n, dtype=np.bool_)
    w1, w2 = np.empty(n, dtype=np.int64), np.empty(n, dtype=np.int64)
    evals = np.ascontiguousarray(ts.evaluations, dtype=np.int64)
    _core.tour_report_many(ts.problems(), grid, infimum, inf_length, at_event, alpha,
                           np.empty(n), legs, w1, w2, evals, threads)
    ts.evaluations = evals
    ok = np.isfinite(alpha)
    heading = np.where(ok, alpha, np.nan)
    return {
        "heading": heading,
        "length": legs + ts.approach + ts.depart,
        "legs_length": legs,
        "inbound_word": w1,
        "outbound_word": w2,
        "optimum": np.where(ok, at_event.astype(np.int64), 2),
        "infimum_heading": np.where(ok, infimum, np.nan),
        # not moved: the same number as ``length`` (not the solver's own sum of it)
        "infimum_length": np.where(alpha == infimum, legs + ts.approach + ts.depart,
                                   np.where(ok, inf_length, np.inf)),
    }
