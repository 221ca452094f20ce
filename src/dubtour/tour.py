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

from dataclasses import dataclass, field

import numpy as np

from .dubins import costate, segment_table
from .errors import InvalidParameterError
from .motion import TWO_PI
from .path import DubinsPath, _path
from .validate import as_choice, as_length, as_point, as_radius, as_states
from .words import WORDS, WordsLike, parse_words, word_mask

METHODS = ("exact", "paper", "grid")
LEGS = ("inbound", "outbound")
SEGMENT_NAMES = ("first arc", "middle", "last arc")


@dataclass(frozen=True)
class Breakpoint:
    """A heading where L(alpha) is not smooth."""

    alpha: float
    """The heading, radians in [0, 2 pi)."""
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
class TourProblem:
    """A single-target touring problem; ``length(alpha)`` is the paper's L(alpha)."""

    start: np.ndarray
    goal: np.ndarray
    target: np.ndarray
    radius: float
    approach: float = 0.0
    depart: float = 0.0
    words: tuple[str, ...] = WORDS
    evaluations: list = field(default_factory=lambda: [0], compare=False, repr=False)

    @classmethod
    def build(cls, start, goal, target, radius, approach=0.0, depart=0.0,
              words: WordsLike = "all") -> TourProblem:
        """Validate the inputs and build the problem."""
        s = as_states(start, "start")
        g = as_states(goal, "goal")
        for name, q in (("start", s), ("goal", g)):
            if q.shape != (3,):
                raise InvalidParameterError(f"{name}: expected one state (x, y, heading), "
                                            f"got shape {q.shape}")
        t = as_point(target, "target")
        r = as_radius(radius)
        if not isinstance(r, float):
            raise InvalidParameterError(f"radius: expected one number, got shape {np.shape(r)}")
        la = as_length(approach, "approach")
        lb = as_length(depart, "depart")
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

    def constraint(self, alpha) -> tuple[np.ndarray, np.ndarray]:
        """Entry state A and exit state B of the constraint segment, each (..., 3)."""
        alpha = np.asarray(alpha, dtype=float)
        u = np.stack([np.cos(alpha), np.sin(alpha)], axis=-1)
        a = self.target - self.approach * u
        b = self.target + self.depart * u
        return (np.concatenate([a, alpha[..., None]], axis=-1),
                np.concatenate([b, alpha[..., None]], axis=-1))

    def tables(self, alpha) -> tuple[np.ndarray, np.ndarray]:
        """Normalised segment tables of both legs at headings ``alpha`` (1-D): (n, 6, 3) each."""
        alpha = np.asarray(alpha, dtype=float).reshape(-1)
        n = alpha.shape[0]
        self.evaluations[0] += n
        a, b = self.constraint(alpha)
        q0 = np.concatenate([np.broadcast_to(self.start, (n, 3)), b])
        q1 = np.concatenate([a, np.broadcast_to(self.goal, (n, 3))])
        table = segment_table(q0, q1, self.radius, self.words)
        return table[:n], table[n:]

    def word_lengths(self, alpha) -> tuple[np.ndarray, np.ndarray]:
        """Length of every word of each leg, (n, 6) each, ``inf`` where absent."""
        t1, t2 = self.tables(alpha)
        return _lengths(t1, self.radius), _lengths(t2, self.radius)

    def length(self, alpha):
        """L(alpha): the total tour length (legs plus constraint segment), vectorised.

        >>> p = TourProblem.build((0, 0, np.pi / 2), (0, -1, -np.pi / 2), (0.5, -0.5), 1.0,
        ...                       approach=1.0, depart=-0.5, words="ccc")
        >>> round(float(p.length(0.3516)), 3)
        12.464
        """
        shape = np.shape(alpha)
        l1, l2 = self.word_lengths(alpha)
        total = l1.min(axis=1) + l2.min(axis=1) + self.segment_length
        return total.reshape(shape) if shape else float(total[0])

    def word_derivatives(self, alpha, t1, t2) -> tuple[np.ndarray, np.ndarray]:
        """d(length)/d(alpha) of every word of each leg, (n, 6) each (NaN where absent)."""
        alpha = np.asarray(alpha, dtype=float).reshape(-1)
        n = alpha.shape[0]
        a, b = self.constraint(alpha)
        index = np.broadcast_to(np.arange(len(WORDS)), (n, len(WORDS)))
        s = np.broadcast_to(self.start, (n, len(WORDS), 3))
        lam1 = costate(s, index, t1, self.radius)
        lam2 = costate(np.broadcast_to(b[:, None, :], (n, len(WORDS), 3)), index, t2,
                       self.radius)
        sa, ca = np.sin(alpha)[:, None], np.cos(alpha)[:, None]
        # Inbound: the end state (A, alpha) moves by (approach * (sin, -cos), 1) per radian.
        d1 = self.approach * (lam1[..., 0] * sa - lam1[..., 1] * ca) + lam1[..., 2]
        # Outbound: the start state (B, alpha) moves by (depart * (-sin, cos), 1); the
        # gradient with respect to a start state follows from rigid-motion invariance.
        dx = self.goal[0] - b[:, 0][:, None]
        dy = self.goal[1] - b[:, 1][:, None]
        g0x, g0y = -lam2[..., 0], -lam2[..., 1]
        g0h = -lam2[..., 2] + lam2[..., 0] * dy - lam2[..., 1] * dx
        d2 = self.depart * (-g0x * sa + g0y * ca) + g0h
        return d1, d2

    def derivative(self, alpha):
        """dL/d(alpha) of the best words (one-sided at breakpoints), vectorised."""
        shape = np.shape(alpha)
        alpha = np.asarray(alpha, dtype=float).reshape(-1)
        t1, t2 = self.tables(alpha)
        d1, d2 = self.word_derivatives(alpha, t1, t2)
        i1 = np.argmin(_lengths(t1, self.radius), axis=1)
        i2 = np.argmin(_lengths(t2, self.radius), axis=1)
        rows = np.arange(alpha.shape[0])
        out = d1[rows, i1] + d2[rows, i2]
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
            g[bad] = (self.length(a + h) - self.length(a - h)) / (2 * h)
        return np.nan_to_num(g, nan=0.0, posinf=0.0, neginf=0.0)

    def legs(self, alpha: float) -> tuple[DubinsPath | None, DubinsPath | None]:
        """The two shortest leg paths at heading ``alpha``."""
        t1, t2 = self.tables(np.array([alpha]))
        a, b = self.constraint(np.array([alpha]))
        out = []
        for q0, table in ((self.start, t1[0]), (b[0], t2[0])):
            lengths = _lengths(table[None], self.radius)[0]
            i = int(np.argmin(lengths))
            out.append(_path(q0, self.radius, i, table[i]) if np.isfinite(lengths[i]) else None)
        return out[0], out[1]


def _lengths(table: np.ndarray, radius: float) -> np.ndarray:
    total = table.sum(axis=-1) * radius
    return np.where(np.isnan(total), np.inf, total)


@dataclass(frozen=True)
class TourResult:
    """The optimal tour of one target."""

    heading: float
    """alpha*, the heading along the constraint segment, radians in [0, 2 pi)."""
    length: float
    """Total length: both legs plus the constraint segment."""
    legs_length: float
    """Length of the two legs only (what the paper prints in Section VI)."""
    inbound: DubinsPath
    """Start to the entry point A of the constraint segment."""
    outbound: DubinsPath
    """Exit point B of the constraint segment to the goal."""
    optimum: str
    """``"stationary"`` (dL/dalpha = 0 inside a smooth piece) or ``"breakpoint"``."""
    breakpoints: list[Breakpoint]
    evaluations: int
    """How many headings L(alpha) was evaluated at (both legs each time)."""
    method: str
    problem: TourProblem

    @property
    def heading_deg(self) -> float:
        return float(np.degrees(self.heading))

    @property
    def segment(self) -> tuple[np.ndarray, np.ndarray]:
        """Entry and exit states (A, B) of the constraint segment."""
        a, b = self.problem.constraint(np.array(self.heading))
        return a, b

    def to_dict(self) -> dict:
        a, b = self.segment
        p = self.problem
        return {
            "method": self.method,
            "heading": self.heading,
            "heading_deg": self.heading_deg,
            "length": self.length,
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


# --------------------------------------------------------------------------------------------
# Events: wraps and existence changes of each word of each leg, bracketed to adjacent floats.


@dataclass
class _Events:
    leg: np.ndarray  # 0 inbound, 1 outbound
    word: np.ndarray
    kind: np.ndarray  # 0 wrap, 1 existence
    seg: np.ndarray
    lo: np.ndarray
    hi: np.ndarray


def _bisect(problem: TourProblem, lo, hi, leg, word, seg, kind) -> tuple[np.ndarray, np.ndarray]:
    """Shrink brackets [lo, hi] of events to adjacent floating-point headings.

    The predicate is the one whose change defines the event: the word exists (existence), or
    the arc is in its upper half (a wrap, since near a wrap the arc is close to 0 or to 2 pi).
    """

    def predicate(alpha):
        t1, t2 = problem.tables(alpha)
        rows = np.arange(alpha.shape[0])
        vals = np.where(leg == 0, t1[rows, word, seg], t2[rows, word, seg])
        return np.where(kind == 1, ~np.isnan(vals), vals > np.pi)

    lo = lo.copy()
    hi = hi.copy()
    plo = predicate(lo)
    for _ in range(80):
        mid = 0.5 * (lo + hi)
        active = (mid > lo) & (mid < hi)
        if not active.any():
            break
        pm = predicate(mid)
        same = (pm == plo) & active
        lo = np.where(same, mid, lo)
        hi = np.where(active & ~same, mid, hi)
    return lo, hi


#: Offset of the knots placed just inside an existence event (radians of heading).
_NUDGE = 1e-9

_ARC = np.array([[c != "S" for c in w] for w in WORDS])


def _detect(alpha: np.ndarray, t1, t2) -> _Events:
    """Brackets [alpha_i, alpha_i+1] in which a word appears, disappears or wraps an arc."""
    legs, words, kinds, segs, js = [], [], [], [], []
    for leg, table in enumerate((t1, t2)):
        exist = ~np.isnan(table[:, :, 0])
        j, w = np.nonzero(exist[1:] != exist[:-1])
        legs.append(np.full(j.shape, leg))
        kinds.append(np.ones_like(j))
        segs.append(np.zeros_like(j))
        words.append(w)
        js.append(j)
        both = exist[1:] & exist[:-1]
        for s in range(3):
            jump = np.abs(table[1:, :, s] - table[:-1, :, s]) > np.pi
            j, w = np.nonzero(jump & both & _ARC[None, :, s])
            legs.append(np.full(j.shape, leg))
            kinds.append(np.zeros_like(j))
            segs.append(np.full(j.shape, s))
            words.append(w)
            js.append(j)
    j = np.concatenate(js).astype(int)
    return _Events(*(np.concatenate(x).astype(int) for x in (legs, words, kinds, segs)),
                   alpha[j], alpha[j + 1])


def _select(ev: _Events, keep: np.ndarray) -> _Events:
    return _Events(ev.leg[keep], ev.word[keep], ev.kind[keep], ev.seg[keep], ev.lo[keep],
                   ev.hi[keep])


def _join(a: _Events, b: _Events) -> _Events:
    return _Events(*(np.concatenate([x, y]) for x, y in zip(vars(a).values(), vars(b).values(),
                                                             strict=True)))


def _find_events(problem: TourProblem, alpha: np.ndarray, t1, t2) -> tuple[np.ndarray, _Events]:
    """All events, each bracketed by adjacent floats, and the knots (grid plus event sides).

    Events found in one cell split it; the pieces are searched again, since two events of a
    word can share a grid cell (an arc wrapping right where the word appears, say).
    """
    knots = alpha
    found = _detect(knots, t1, t2)
    found = _select(found, np.zeros(found.lo.shape, dtype=bool))
    for _ in range(6):
        ev = _detect(knots, t1, t2)
        fresh = ev.hi - ev.lo > 4e-16 * np.maximum(1.0, np.abs(ev.hi))
        ev = _select(ev, fresh)
        if ev.lo.size == 0:
            break
        ev.lo, ev.hi = _bisect(problem, ev.lo, ev.hi, ev.leg, ev.word, ev.seg, ev.kind)
        # A "wrap" whose arc merely crossed pi between grid points is no event: keep true jumps.
        t1l, t2l = problem.tables(ev.lo)
        t1h, t2h = problem.tables(ev.hi)
        rows = np.arange(ev.lo.size)
        vl = np.where(ev.leg == 0, t1l[rows, ev.word, ev.seg], t2l[rows, ev.word, ev.seg])
        vh = np.where(ev.leg == 0, t1h[rows, ev.word, ev.seg], t2h[rows, ev.word, ev.seg])
        real = (ev.kind == 1) | (np.abs(vh - vl) > np.pi)
        found = _join(found, _select(ev, real))
        knots = np.unique(np.concatenate([knots, ev.lo, ev.hi]))
        t1, t2 = problem.tables(knots)
    return knots, found


def _refine_roots(f, lo, hi, flo, fhi, iterations=100):
    """Vectorised Illinois regula falsi for roots of f in [lo, hi] with f(lo) < 0 < f(hi).

    ``f(alpha, mask)`` evaluates the function for the active brackets. Falls back to bisection
    when the secant step leaves the bracket; stops at adjacent floats.
    """
    lo, hi, flo, fhi = (np.array(v, dtype=float) for v in (lo, hi, flo, fhi))
    side = np.zeros(lo.shape, dtype=int)
    for _ in range(iterations):
        width = hi - lo
        active = (width > 4e-16 * np.maximum(1.0, np.abs(hi))) & (flo != 0) & (fhi != 0)
        if not active.any():
            break
        with np.errstate(divide="ignore", invalid="ignore"):
            x = hi - fhi * (hi - lo) / (fhi - flo)
        bad = ~np.isfinite(x) | (x <= lo) | (x >= hi)
        x = np.where(bad, 0.5 * (lo + hi), x)
        fx = f(x)
        go_hi = active & (fx > 0)
        go_lo = active & (fx <= 0)
        # Illinois: halve the stale end's value when the same end is kept twice.
        flo = np.where(go_hi & (side == 1), 0.5 * flo, flo)
        fhi = np.where(go_lo & (side == -1), 0.5 * fhi, fhi)
        hi = np.where(go_hi, x, hi)
        fhi = np.where(go_hi, fx, fhi)
        lo = np.where(go_lo, x, lo)
        flo = np.where(go_lo, fx, flo)
        side = np.where(go_hi, 1, np.where(go_lo, -1, side))
    return np.where(np.abs(flo) < np.abs(fhi), lo, hi)


def _word_change_points(problem, knots, l1, l2, bad1, bad2):
    """Headings where a leg's best word changes continuously (not across an event)."""
    out = []
    for leg, (lengths, bad) in enumerate(((l1, bad1), (l2, bad2))):
        best = np.argmin(lengths, axis=1)
        finite = np.isfinite(lengths.min(axis=1))
        rows = np.arange(len(knots) - 1)
        change = (best[1:] != best[:-1]) & finite[1:] & finite[:-1]
        change &= ~bad[rows, best[:-1]] & ~bad[rows, best[1:]]
        j = np.nonzero(change)[0]
        if j.size == 0:
            continue
        wa, wb = best[j], best[j + 1]

        def diff(alpha, leg=leg, wa=wa, wb=wb):
            ls = problem.word_lengths(alpha)[leg]
            r = np.arange(alpha.shape[0])
            return ls[r, wa] - ls[r, wb]

        la = lengths[j, wa] - lengths[j, wb]
        lb = lengths[j + 1, wa] - lengths[j + 1, wb]
        root = _refine_roots(diff, knots[j], knots[j + 1], la, lb)
        for k in range(j.size):
            out.append((float(root[k]), leg, int(wb[k])))
    return out


def _stationary_points(problem, knots, l1, l2, d1, d2, bad1, bad2):
    """Every stationary minimum of every word pair on its smooth pieces: (alpha, w1, w2)."""
    f = l1[:, :, None] + l2[:, None, :]
    df = d1[:, :, None] + d2[:, None, :]
    smooth = ~(bad1[:, :, None] | bad2[:, None, :])
    smooth &= np.isfinite(f[:-1]) & np.isfinite(f[1:])
    bracket = smooth & (df[:-1] < 0) & (df[1:] >= 0)
    j, w1, w2 = np.nonzero(bracket)
    if j.size == 0:
        return np.empty(0), w1, w2

    def dfun(alpha):
        t1, t2 = problem.tables(alpha)
        e1, e2 = problem.word_derivatives(alpha, t1, t2)
        r = np.arange(alpha.shape[0])
        return e1[r, w1] + e2[r, w2]

    root = _refine_roots(dfun, knots[j], knots[j + 1], df[j, w1, w2], df[j + 1, w1, w2])
    return root, w1, w2


def _interval_flags(knots: np.ndarray, ev: _Events) -> tuple[np.ndarray, np.ndarray]:
    """Per leg, (K-1, 6) flags: does the interval between knots contain an event of the word."""
    flags = [np.zeros((len(knots) - 1, len(WORDS)), dtype=bool) for _ in LEGS]
    for leg, w, lo, hi in zip(ev.leg, ev.word, ev.lo, ev.hi, strict=True):
        i0 = np.searchsorted(knots, lo, side="left")
        i1 = np.searchsorted(knots, hi, side="left")
        flags[leg][max(i0, 0):max(i1, i0 + 1), w] = True
    return flags[0], flags[1]


def _analyse(problem: TourProblem, grid: int):
    """Knots (grid plus both sides of every event), per-word lengths and derivatives there."""
    alpha = np.linspace(0.0, TWO_PI, grid + 1)
    t1, t2 = problem.tables(alpha)
    knots, ev = _find_events(problem, alpha, t1, t2)
    # Where a word appears its length has an infinite slope (a square root), so the closed-form
    # derivative is undefined on the event's sides; knots a hair inside carry its sign.
    exist = ev.kind == 1
    nudge = np.concatenate([ev.lo[exist] - _NUDGE, ev.hi[exist] + _NUDGE])
    knots = np.unique(np.concatenate([knots, nudge[(nudge > 0) & (nudge < TWO_PI)]]))
    t1, t2 = problem.tables(knots)
    l1, l2 = _lengths(t1, problem.radius), _lengths(t2, problem.radius)
    d1, d2 = problem.word_derivatives(knots, t1, t2)
    bad1, bad2 = _interval_flags(knots, ev)
    return knots, ev, l1, l2, d1, d2, bad1, bad2


def _breakpoints(problem, knots, ev, l1, l2, bad1, bad2) -> list[Breakpoint]:
    const = problem.segment_length
    total = l1.min(axis=1) + l2.min(axis=1) + const
    best = (np.argmin(l1, axis=1), np.argmin(l2, axis=1))
    out = []
    for leg, w, kind, seg, lo, hi in zip(ev.leg, ev.word, ev.kind, ev.seg, ev.lo, ev.hi,
                                         strict=True):
        i0 = int(np.searchsorted(knots, lo))
        i1 = int(np.searchsorted(knots, hi))
        if best[leg][i0] != w and best[leg][i1] != w:
            continue  # an event of a word that is not the leg's best on either side
        if kind == 1:
            exists_after = np.isfinite((l1, l2)[leg][i1, w])
            name, detail = ("appear" if exists_after else "disappear"), ""
        else:
            name, detail = "wrap", SEGMENT_NAMES[seg]
        out.append(Breakpoint(float(hi % TWO_PI), LEGS[leg], name, WORDS[w],
                              float(total[i0]), float(total[i1]), detail))
    for alpha, leg, w in _word_change_points(problem, knots, l1, l2, bad1, bad2):
        value = float(problem.length(alpha))
        out.append(Breakpoint(float(alpha % TWO_PI), LEGS[leg], "word-change", WORDS[w],
                              value, value))
    # One event may be seen twice (at alpha = 0 and 2 pi); keep one.
    out.sort(key=lambda b: (b.alpha, b.leg, b.kind, b.word))
    unique: list[Breakpoint] = []
    for b in out:
        if unique and abs(b.alpha - unique[-1].alpha) < 1e-12 and b.leg == unique[-1].leg \
                and b.kind == unique[-1].kind and b.word == unique[-1].word:
            continue
        unique.append(b)
    return unique


def _solve_exact(problem: TourProblem, grid: int):
    knots, ev, l1, l2, d1, d2, bad1, bad2 = _analyse(problem, grid)
    const = problem.segment_length
    total = l1.min(axis=1) + l2.min(axis=1) + const
    roots, _, _ = _stationary_points(problem, knots, l1, l2, d1, d2, bad1, bad2)
    cand_alpha = np.concatenate([knots, roots])
    cand_total = np.concatenate([total, problem.length(roots) if roots.size else []])
    kind = np.concatenate([
        np.where(np.isin(knots, np.concatenate([ev.lo, ev.hi])), 1, 2),
        np.zeros(roots.size, dtype=int),
    ])
    i = int(np.argmin(cand_total))
    # Prefer a stationary point over a knot of equal length (a flat optimum).
    optimum = "breakpoint" if kind[i] == 1 else "stationary"
    return (float(cand_alpha[i]), optimum,
            _breakpoints(problem, knots, ev, l1, l2, bad1, bad2))


def _solve_grid(problem: TourProblem, grid: int):
    alpha = np.arange(grid) * (TWO_PI / grid)
    total = problem.length(alpha)
    i = int(np.argmin(total))
    return float(alpha[i]), "grid", []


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
    knots, ev, l1, l2, d1, d2, bad1, bad2 = _analyse(problem, grid)
    bps = _breakpoints(problem, knots, ev, l1, l2, bad1, bad2)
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
    return float(x[i] % TWO_PI), ("breakpoint" if at_end else "stationary"), bps


_SOLVERS = {"exact": _solve_exact, "paper": _solve_paper, "grid": _solve_grid}


def solve_tour(start, goal, target, radius: float, *, approach: float = 0.0, depart: float = 0.0,
               words: WordsLike = "all", method: str = "exact", grid: int | None = None
               ) -> TourResult:
    """Optimal tour from ``start`` to ``goal`` through ``target`` with the constraint segment.

    ``approach`` (la) and ``depart`` (lb) are the distances of the segment's entry before the
    target and of its exit after it (``depart < 0``: leave before the target; la + lb >= 0).
    ``method`` is ``"exact"`` (global optimum), ``"paper"`` (the paper's hybrid algorithm) or
    ``"grid"`` (dense sampling of ``grid`` headings, default 10,000). For ``exact`` and ``paper``
    ``grid`` is the number of bracketing cells (default 256).

    >>> r = solve_tour((0, 0, 3 * np.pi / 2), (1, 0, 3 * np.pi / 2), (-0.4, 0), 1.0,
    ...                approach=1.0, depart=-0.5, words="ccc")
    >>> round(r.heading, 4), round(r.length, 4), round(r.legs_length, 4), r.optimum
    (0.9843, 11.9603, 11.4603, 'stationary')
    """
    method = as_choice(method, "method", METHODS)
    problem = TourProblem.build(start, goal, target, radius, approach, depart, words)
    if grid is None:
        grid = 10_000 if method == "grid" else 256
    if not isinstance(grid, int | np.integer) or grid < 8:
        raise InvalidParameterError(f"grid: expected an integer >= 8, got {grid!r}")
    if not word_mask(problem.words).any():  # pragma: no cover - parse_words refuses this
        raise InvalidParameterError("words: empty")
    alpha, optimum, bps = _SOLVERS[method](problem, int(grid))
    alpha = alpha % TWO_PI
    if alpha >= TWO_PI:
        alpha = 0.0
    inbound, outbound = problem.legs(alpha)
    if inbound is None or outbound is None:
        raise InvalidParameterError(
            f"words: no tour exists with words {','.join(problem.words)} for these states "
            "at any heading"
        )
    legs = inbound.length + outbound.length
    return TourResult(alpha, legs + problem.segment_length, legs, inbound, outbound, optimum,
                      bps, problem.evaluations[0], method, problem)
