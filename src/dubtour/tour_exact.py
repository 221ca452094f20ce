"""The exact single-target solver, vectorised over many problems at once.

For a fixed pair of words (one per leg) the tour length is smooth in alpha except at that pair's
own events: an arc of a word wrapping through 0 / 2 pi (its length jumps by 2 pi r) or the word
appearing or disappearing. L(alpha) is the minimum over word pairs, so its global minimum is the
best of (a) the stationary points of every pair on its smooth pieces and (b) the one-sided
limits at every event. The solver:

1. samples every problem's headings on a grid (one kernel call for all problems);
2. brackets each event between grid points and refines it by the Illinois method on a function
   that is smooth through it (the signed arc for a wrap, the existence margin of the word for an
   appearance), then splits the cells at the events and looks again, since two events of a word
   can share a cell;
3. brackets every sign change of every word pair's closed-form derivative dL/dalpha on the
   smooth pieces and refines the roots, all problems and pairs in lockstep;
4. takes the best of all knots and roots per problem.

Every array below is flat, one row per (problem, heading) item, with ``pid`` naming the
problem; nothing is ragged and nothing loops over problems in Python.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from .dubins import EXIST_TOL, costate, segment_table, word_margins
from .motion import TWO_PI
from .words import WORDS

NW = len(WORDS)
_ARC = np.array([[c != "S" for c in w] for w in WORDS])
_CSC_MIXED = np.array([w in ("LSR", "RSL") for w in WORDS])
_CCC = np.array([w in ("RLR", "LRL") for w in WORDS])

#: First half-width of the bracket kept around a refined event (radians of heading), widened
#: tenfold until the two sides are on either side of the event. Wide enough that the word's
#: existence is decided well away from rounding on both sides, so both one-sided paths close to
#: 1e-9; narrow enough that the one-sided limits are exact to ~1e-9.
EVENT_HALF_WIDTH = 1e-11
#: Knots this far inside an existence event carry the sign of the (square-root) slope there.
NUDGE = 1e-6
#: Knots closer than this are one cluster when looking for a word pair's discrete minimum.
NEIGHBOUR_GAP = 1e-7

#: Existence margin (normalised p^2, or 1 - |cos| of a CCC middle arc) at which the side of an
#: appearing word is placed.
EXIST_MARGIN = 1e-14

KIND_WRAP, KIND_EXIST = 0, 1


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
                   np.zeros(p, dtype=int), arr(window_lo, (p,)) % TWO_PI,
                   np.clip(arr(window_span, (p,)), 0.0, TWO_PI))

    def inside(self, pid, alpha):
        """Is each heading within its problem's window."""
        span = self.window_span[pid]
        off = (alpha - self.window_lo[pid]) % TWO_PI
        return (span >= TWO_PI) | (off <= span + 1e-15) | (off >= TWO_PI - 1e-15)

    @property
    def size(self) -> int:
        return self.start.shape[0]

    def take(self, rows) -> TourSet:
        """The problems ``rows`` (a slice or index array) as a new set."""
        return TourSet(*(getattr(self, k)[rows].copy() for k in self.__dataclass_fields__))

    def constraint(self, pid, alpha):
        """Entry states A and exit states B, (n, 3) each."""
        u = np.stack([np.cos(alpha), np.sin(alpha)], axis=-1)
        t = self.target[pid]
        a = t - self.approach[pid, None] * u
        b = t + self.depart[pid, None] * u
        return np.concatenate([a, alpha[:, None]], 1), np.concatenate([b, alpha[:, None]], 1)

    def tables(self, pid, alpha, margins: bool = False):
        """Both legs' segment tables (n, 6, 3) and, if asked, existence margins (n, 6) (else
        None: only the refinement of an appearance needs them).

        A word is absent (NaN) where it is not allowed or where the kernel finds it absent:
        where its margin is below -EXIST_TOL (the kernel accepts a rounding error's worth of
        overlap, as an empty straight; such a path still closes to ~EXIST_TOL / 4 radii).
        """
        n = alpha.shape[0]
        np.add.at(self.evaluations, pid, 1)
        a, b = self.constraint(pid, alpha)
        q0 = np.concatenate([self.start[pid], b])
        q1 = np.concatenate([a, self.goal[pid]])
        r = np.concatenate([self.radius[pid], self.radius[pid]])
        table = segment_table(q0, q1, r)
        allowed = np.concatenate([self.allowed[pid], self.allowed[pid]])
        table[~allowed] = np.nan
        if not margins:
            return table[:n], table[n:], None, None
        margin = word_margins(q0, q1, r)
        return table[:n], table[n:], margin[:n], margin[n:]

    def lengths(self, pid, table):
        total = table.sum(axis=-1) * self.radius[pid, None]
        return np.where(np.isnan(total), np.inf, total)

    def derivatives(self, pid, alpha, t1, t2, w1=None, w2=None):
        """d(word length)/d(alpha) of both legs: of every word, (n, 6) each, or, given word
        indices ``w1`` and ``w2`` (n,), of just those words, (n,) each."""
        n = alpha.shape[0]
        a, b = self.constraint(pid, alpha)
        r = self.radius[pid]
        if w1 is None:
            index = np.broadcast_to(np.arange(NW), (n, NW))
            s = np.broadcast_to(self.start[pid][:, None, :], (n, NW, 3))
            bb = np.broadcast_to(b[:, None, :], (n, NW, 3))
            p1, p2, r, col = t1, t2, r[:, None], (slice(None), None)
        else:
            rows = np.arange(n)
            index, s, bb = (w1, w2), self.start[pid], b
            p1, p2, col = t1[rows, w1], t2[rows, w2], (slice(None),)
        i1, i2 = (index, index) if w1 is None else index
        lam1 = costate(s, i1, p1, r)
        lam2 = costate(bb, i2, p2, r)
        sa, ca = np.sin(alpha)[col], np.cos(alpha)[col]
        la = self.approach[pid][col]
        lb = self.depart[pid][col]
        # Inbound: the end state (A, alpha) moves by (la (sin, -cos), 1) per radian of alpha.
        d1 = la * (lam1[..., 0] * sa - lam1[..., 1] * ca) + lam1[..., 2]
        # Outbound: the start state (B, alpha) moves by (lb (-sin, cos), 1); the gradient with
        # respect to a start state follows from invariance under rigid motions.
        dx = (self.goal[pid, 0] - b[:, 0])[col]
        dy = (self.goal[pid, 1] - b[:, 1])[col]
        g0h = -lam2[..., 2] + lam2[..., 0] * dy - lam2[..., 1] * dx
        d2 = lb * (lam2[..., 0] * sa - lam2[..., 1] * ca) + g0h
        return d1, d2

    def totals(self, pid, t1, t2):
        const = self.approach[pid] + self.depart[pid]
        return self.lengths(pid, t1).min(axis=1) + self.lengths(pid, t2).min(axis=1) + const


def illinois(fun, lo, hi, flo, fhi, iterations: int = 60, xtol: float = 2e-15):
    """Roots of f in brackets [lo, hi] (f(lo) f(hi) < 0), all brackets in lockstep.

    ``fun(x, idx)`` evaluates f for the brackets ``idx`` at ``x``. Illinois-modified regula
    falsi: superlinear, and both ends of every bracket converge. Returns (root, lo, hi, f(lo),
    f(hi)) (the f values of an end kept twice are the halved Illinois ones).
    """
    lo, hi, flo, fhi = (np.array(v, dtype=float) for v in (lo, hi, flo, fhi))
    side = np.zeros(lo.shape, dtype=np.int8)
    for _ in range(iterations):
        active = np.flatnonzero((hi - lo > xtol * np.maximum(1.0, np.abs(hi)))
                                & (flo != 0) & (fhi != 0))
        if active.size == 0:
            break
        a, b, fa, fb = lo[active], hi[active], flo[active], fhi[active]
        with np.errstate(divide="ignore", invalid="ignore"):
            x = b - fb * (b - a) / (fb - fa)
        bad = ~np.isfinite(x) | (x <= a) | (x >= b)
        x[bad] = 0.5 * (a[bad] + b[bad])
        fx = fun(x, active)
        s = side[active]
        right = np.sign(fx) == np.sign(fb)  # the root is left of x: x replaces hi
        left = ~right
        flo[active] = np.where(right & (s == 1), 0.5 * fa, np.where(left, fx, fa))
        fhi[active] = np.where(left & (s == -1), 0.5 * fb, np.where(right, fx, fb))
        lo[active] = np.where(left, x, a)
        hi[active] = np.where(right, x, b)
        side[active] = np.where(right, 1, -1)
    root = np.where(np.abs(flo) <= np.abs(fhi), lo, hi)
    return root, lo, hi, flo, fhi


@dataclass
class Events:
    """Flat list of events: problem, leg (0 in, 1 out), word, kind, segment, bracket."""

    pid: np.ndarray
    leg: np.ndarray
    word: np.ndarray
    kind: np.ndarray
    seg: np.ndarray
    lo: np.ndarray
    hi: np.ndarray

    def take(self, idx) -> Events:
        return Events(*(getattr(self, k)[idx] for k in self.__dataclass_fields__))

    @staticmethod
    def join(a: Events, b: Events) -> Events:
        return Events(*(np.concatenate([getattr(a, k), getattr(b, k)])
                        for k in a.__dataclass_fields__))

    @staticmethod
    def empty() -> Events:
        z = np.zeros(0, dtype=int)
        return Events(z, z, z, z, z, np.zeros(0), np.zeros(0))


def _detect(pid, alpha, tab) -> Events:
    """Events between consecutive knots of the same problem (knots sorted by pid, alpha).

    ``tab`` is both legs' tables, (K, 2, 6, 3). A word appears or disappears where its
    existence changes; one of its arcs wraps where the arc jumps by more than half a turn.
    """
    same = (pid[1:] == pid[:-1])[:, None, None]
    exist = ~np.isnan(tab[..., 0])  # (K, 2, 6)
    j, leg, w = np.nonzero((exist[1:] != exist[:-1]) & same)
    both = exist[1:] & exist[:-1] & same
    # NaN rows compare False, so only words existing at both knots can jump
    jump = (np.abs(np.diff(tab, axis=0)) > np.pi) & both[..., None] & _ARC[None, None]
    jw, lw, ww, sw = np.nonzero(jump)
    j = np.concatenate([j, jw])
    return Events(pid[j], np.concatenate([leg, lw]), np.concatenate([w, ww]),
                  np.concatenate([np.full(leg.shape, KIND_EXIST), np.full(lw.shape, KIND_WRAP)]),
                  np.concatenate([np.zeros_like(leg), sw]), alpha[j], alpha[j + 1])


def _event_value(ev: Events, idx, t1, t2, m1, m2):
    """The smooth function whose sign change is the event: signed arc, or existence margin."""
    rows = np.arange(idx.shape[0])
    leg, w, s = ev.leg[idx], ev.word[idx], ev.seg[idx]
    arc = np.where(leg == 0, t1[rows, w, s], t2[rows, w, s])
    signed = np.where(arc > np.pi, arc - TWO_PI, arc)
    if m1 is None:  # no appearance among these events
        return signed
    margin = np.where(leg == 0, m1[rows, w], m2[rows, w])
    # The kernel's existence test is margin >= -EXIST_TOL: the event is where that changes.
    return np.where(ev.kind[idx] == KIND_EXIST, margin + EXIST_TOL, signed)


def _refine_events(ts: TourSet, ev: Events) -> Events:
    """Shrink each event's bracket to EVENT_HALF_WIDTH around its root."""

    def value(x, idx):
        need = bool(np.any(ev.kind[idx] == KIND_EXIST))
        t1, t2, m1, m2 = ts.tables(ev.pid[idx], x, margins=need)
        return _event_value(ev, idx, t1, t2, m1, m2)

    n = ev.lo.size
    ends = value(np.concatenate([ev.lo, ev.hi]), np.tile(np.arange(n), 2))
    flo, fhi = ends[:n], ends[n:]
    ok = np.isfinite(flo) & np.isfinite(fhi) & (np.sign(flo) != np.sign(fhi))
    # A wrap bracket whose arc merely crossed pi between grid points has no sign change here.
    ev = ev.take(ok)
    flo, fhi = flo[ok], fhi[ok]
    # The sides end up EVENT_HALF_WIDTH away, so the root is needed to well below that.
    root, lo, hi, _, _ = illinois(value, ev.lo, ev.hi, flo, fhi, xtol=1e-13)
    # Keep a small bracket whose two sides really are on either side of the event: the
    # word's existence, or which half of the turn the arc is in, differs (an arc a hair below
    # a full turn is snapped to zero by the kernel, which the sides must clear).
    start, end = ev.lo.copy(), ev.hi.copy()
    # Where a word appears its length grows like the square root of the margin, so its side
    # is put where the margin is EXIST_MARGIN (the straight is ~1e-7 r: the path still closes
    # to 1e-9 r), not a fixed heading offset away.
    with np.errstate(divide="ignore", invalid="ignore"):
        slope = np.abs((fhi - flo) / (ev.hi - ev.lo))
    exist = ev.kind == KIND_EXIST
    near = np.where(exist, np.clip(EXIST_MARGIN / slope, 1e-15, EVENT_HALF_WIDTH),
                    EVENT_HALF_WIDTH)
    near = np.where(np.isfinite(near), near, EVENT_HALF_WIDTH)
    feasible_right = fhi > 0
    width_l = np.where(exist & ~feasible_right, near, EVENT_HALF_WIDTH)
    width_r = np.where(exist & feasible_right, near, EVENT_HALF_WIDTH)
    # Each side must show the state of its own end of the original bracket (read off the sign
    # of the event function there: margin >= 0 where the word exists, signed arc < 0 past half
    # a turn); a side that does not (it fell in the snap band, or the root is a little off)
    # moves out tenfold on its own. Both sides of every event go in one kernel call a round.
    exist = ev.kind == KIND_EXIST
    want_l = np.where(exist, flo >= 0, flo < 0)
    want_r = np.where(exist, fhi >= 0, fhi < 0)
    todo_l = todo_r = np.arange(root.size)
    for _ in range(10):
        if todo_l.size == 0 and todo_r.size == 0:
            break
        xl = np.maximum(root[todo_l] - width_l[todo_l], start[todo_l])
        xr = np.minimum(root[todo_r] + width_r[todo_r], end[todo_r])
        ev.lo[todo_l] = xl
        ev.hi[todo_r] = xr
        both = np.concatenate([todo_l, todo_r])
        side = _side(ev, both, *ts.tables(ev.pid[both], np.concatenate([xl, xr])))
        good_l = side[:todo_l.size] == want_l[todo_l]
        good_r = side[todo_l.size:] == want_r[todo_r]
        width_l[todo_l] *= 10.0
        width_r[todo_r] *= 10.0
        todo_l, todo_r = todo_l[~good_l], todo_r[~good_r]
    return ev


def _side(ev: Events, idx, t1, t2, m1, m2):
    """Which side of its event an item is on: the word exists / the arc is past half a turn."""
    rows = np.arange(idx.shape[0])
    leg, w, s = ev.leg[idx], ev.word[idx], ev.seg[idx]
    arc = np.where(leg == 0, t1[rows, w, s], t2[rows, w, s])
    return np.where(ev.kind[idx] == KIND_EXIST, ~np.isnan(arc), arc > np.pi)


@dataclass
class Knots:
    """Headings at which both legs have been evaluated, sorted by problem then heading.

    ``tab`` holds both legs' segment tables, (K, 2, 6, 3), so that a merge moves one array.
    """

    pid: np.ndarray
    alpha: np.ndarray
    tab: np.ndarray

    @property
    def t1(self) -> np.ndarray:
        return self.tab[:, 0]

    @property
    def t2(self) -> np.ndarray:
        return self.tab[:, 1]

    @staticmethod
    def at(ts: TourSet, pid, alpha) -> Knots:
        """Evaluate at (pid, alpha), sorted and each heading once."""
        order = np.lexsort((alpha, pid))
        pid, alpha = pid[order], alpha[order]
        keep = np.ones(pid.shape, dtype=bool)
        keep[1:] = (pid[1:] != pid[:-1]) | (alpha[1:] != alpha[:-1])
        pid, alpha = pid[keep], alpha[keep]
        t1, t2, _, _ = ts.tables(pid, alpha)
        return Knots(pid, alpha, np.stack([t1, t2], axis=1))

    @property
    def key(self) -> np.ndarray:
        """pid * 8 + alpha: sorts like (pid, alpha) since headings are in [0, 2 pi] < 8, and
        with at most CHUNK_PROBLEMS problems it resolves headings to ~4e-12."""
        return self.pid * 8.0 + self.alpha

    def merge(self, ts: TourSet, pid, alpha) -> Knots:
        """These knots and new ones at (pid, alpha), in order, each heading once."""
        order = np.lexsort((alpha, pid))
        pid, alpha = pid[order], alpha[order]
        okey = pid * 8.0 + alpha
        fresh = np.ones(okey.shape, dtype=bool)
        fresh[1:] = okey[1:] != okey[:-1]
        key = self.key
        at = np.searchsorted(key, okey)
        fresh &= ~((at < key.size) & (key[np.minimum(at, key.size - 1)] == okey))
        at, pid, alpha = at[fresh], pid[fresh], alpha[fresh]
        t1, t2, _, _ = ts.tables(pid, alpha)
        return Knots(np.insert(self.pid, at, pid), np.insert(self.alpha, at, alpha),
                     np.insert(self.tab, at, np.stack([t1, t2], axis=1), axis=0))


def coincidence_headings(ts: TourSet):
    """Headings where a leg's two turning circles of one side come closest (both knots).

    The fixed end's circle (around S, or around G) and the moving end's circle (around A or
    B, whose centre turns with alpha on a circle about the target) coincide at most at one
    heading per side and leg: there the leg collapses to a single arc (the paper's "collapse
    to C") and its length jumps. It is found in closed form, with a knot on either side.
    """
    p = ts.size
    out_pid, out_alpha = [], []
    for side in (1.0, -1.0):  # left circles, right circles
        for fixed, lever in ((ts.start, -ts.approach), (ts.goal, ts.depart)):
            h = fixed[:, 2]
            centre = fixed[:, :2] + side * ts.radius[:, None] * np.stack([-np.sin(h), np.cos(h)],
                                                                         axis=1)
            w = centre - ts.target
            # moving centre - T = rot(alpha) (lever, side r)
            alpha = (np.arctan2(w[:, 1], w[:, 0]) - np.arctan2(side * ts.radius, lever)) % TWO_PI
            for off in (-10 * NEIGHBOUR_GAP, 0.0, 10 * NEIGHBOUR_GAP):
                out_pid.append(np.arange(p))
                out_alpha.append((alpha + off) % TWO_PI)
    return np.concatenate(out_pid), np.concatenate(out_alpha)


def find_events(ts: TourSet, grid: int) -> tuple[Knots, Events]:
    """Knots (grid and both sides of every event) with their tables, and the events."""
    base = np.linspace(0.0, TWO_PI, grid + 1)
    pids = [np.repeat(np.arange(ts.size), grid + 1)]
    alphas = [np.tile(base, ts.size)]
    windowed = np.flatnonzero(ts.window_span < TWO_PI)
    if windowed.size:  # the ends of a heading window are candidates too
        pids.append(np.concatenate([windowed, windowed]))
        alphas.append(np.concatenate([ts.window_lo[windowed], (ts.window_lo[windowed]
                                      + ts.window_span[windowed]) % TWO_PI]))
    pid_c, alpha_c = coincidence_headings(ts)
    knots = Knots.at(ts, np.concatenate(pids + [pid_c]), np.concatenate(alphas + [alpha_c]))
    events = Events.empty()
    for _ in range(4):
        ev = _detect(knots.pid, knots.alpha, knots.tab)
        # Brackets already refined are found again between their own two sides: skip them.
        known = np.isin(ev.pid * 8.0 + ev.lo, events.pid * 8.0 + events.lo) & \
            np.isin(ev.pid * 8.0 + ev.hi, events.pid * 8.0 + events.hi)
        ev = ev.take(~known)
        if ev.lo.size == 0:
            break
        ev = _refine_events(ts, ev)
        events = Events.join(events, ev)
        knots = knots.merge(ts, np.concatenate([ev.pid, ev.pid]), np.concatenate([ev.lo, ev.hi]))
    exist = events.kind == KIND_EXIST
    npid = np.concatenate([events.pid[exist]] * 2)
    nudge = np.concatenate([events.lo[exist] - NUDGE, events.hi[exist] + NUDGE])
    inside = (nudge > 0) & (nudge < TWO_PI)
    if inside.any():
        knots = knots.merge(ts, npid[inside], nudge[inside])
    return knots, events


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


def stationary_points(ts: TourSet, pid, alpha, l1, l2, flags, total):
    """Stationary minima of L on its smooth pieces: (pid, alpha) of each.

    At any heading L is the sum of the two legs' best words, so a stationary minimum of L is
    one of the word pair that is best around it; the pairs best at a knot or at its two
    neighbours are tried there. Such a minimum shows on the knots as a discrete local minimum
    of the pair (the far side of an event counts as higher than anything). Candidates that
    cannot come near the best knot of their problem, even allowing twice the dip of the
    parabola through the three knots, are dropped. For the rest, the closed-form derivative at
    the knot and its neighbours gives a bracket with a sign change, refined by Illinois.
    """
    k_n = pid.shape[0]
    kk = np.arange(k_n)
    b1, b2 = np.argmin(l1, axis=1), np.argmin(l2, axis=1)
    nb = np.stack([np.maximum(kk - 1, 0), kk, np.minimum(kk + 1, k_n - 1)], axis=1)
    k = np.repeat(kk, 3)
    w1, w2 = b1[nb].ravel(), b2[nb].ravel()
    key = np.unique((k * NW + w1) * NW + w2)
    k, w1, w2 = key // (NW * NW), (key // NW) % NW, key % NW
    f = l1[k, w1] + l2[k, w2]
    # Neighbours are the nearest knots at least NEIGHBOUR_GAP away: knots closer than that (the
    # two sides of an event, say) differ by rounding only, which must not fake a minimum.
    key = pid * 8.0 + alpha
    kl_ = np.searchsorted(key, key[k] - NEIGHBOUR_GAP, side="right") - 1
    kr_ = np.searchsorted(key, key[k] + NEIGHBOUR_GAP, side="left")
    has_l = (kl_ >= 0) & (pid[np.maximum(kl_, 0)] == pid[k])
    has_r = (kr_ < k_n) & (pid[np.minimum(kr_, k_n - 1)] == pid[k])
    kl_, kr_ = np.clip(kl_, 0, k_n - 1), np.clip(kr_, 0, k_n - 1)
    # Is the pair smooth all the way to the neighbour: no event of either word in between?
    c1 = np.concatenate([np.zeros((1, NW), dtype=int), np.cumsum(flags[0], axis=0)])
    c2 = np.concatenate([np.zeros((1, NW), dtype=int), np.cumsum(flags[1], axis=0)])
    ok_l = has_l & (c1[k, w1] == c1[kl_, w1]) & (c2[k, w2] == c2[kl_, w2])
    ok_r = has_r & (c1[kr_, w1] == c1[k, w1]) & (c2[kr_, w2] == c2[k, w2])
    left = np.where(ok_l, l1[kl_, w1] + l2[kl_, w2], np.inf)
    right = np.where(ok_r, l1[kr_, w1] + l2[kr_, w2], np.inf)
    cand = np.isfinite(f) & (f <= left) & (f <= right) & (np.isfinite(left) | np.isfinite(right))
    # The parabola through the three knots (where both neighbours exist) bounds the dip.
    ha = alpha[k] - alpha[kl_]
    hb = alpha[kr_] - alpha[k]
    with np.errstate(invalid="ignore", divide="ignore", over="ignore"):
        sa = (f - left) / ha  # slope on the left (<= 0)
        sb = (right - f) / hb  # slope on the right (>= 0)
        curv = 2.0 * (sb - sa) / (ha + hb)
        dip = np.where(np.isfinite(curv) & (curv > 0), np.maximum(sa * sa, sb * sb) / (2 * curv),
                       np.inf)
    best = np.full(ts.size, np.inf)
    np.minimum.at(best, pid, total)
    bound = best[pid[k]]
    with np.errstate(invalid="ignore"):
        cand &= f - 2.0 * dip <= bound + 1e-9 * (1.0 + np.abs(bound))
    sel = np.flatnonzero(cand)
    k, w1, w2, left, right = k[sel], w1[sel], w2[sel], left[sel], right[sel]
    if k.size == 0:
        return np.zeros(0, dtype=int), np.zeros(0)
    kl = np.where(np.isfinite(left), kl_[sel], k)
    kr = np.where(np.isfinite(right), kr_[sel], k)
    bpid = pid[k]

    def dfun(x, idx):
        t1, t2, _, _ = ts.tables(bpid[idx], x)
        e1, e2 = ts.derivatives(bpid[idx], x, t1, t2, w1[idx], w2[idx])
        return e1 + e2

    m = k.size
    three = dfun(np.concatenate([alpha[kl], alpha[k], alpha[kr]]), np.tile(np.arange(m), 3))
    dl, dm, dr = three[:m], three[m:2 * m], three[2 * m:]
    go_right = (dm < 0) & (dr > 0) & (kr > k)
    go_left = ~go_right & (dm > 0) & (dl < 0) & (kl < k)
    lo = np.where(go_right, alpha[k], alpha[kl])
    hi = np.where(go_right, alpha[kr], alpha[k])
    flo = np.where(go_right, dm, dl)
    fhi = np.where(go_right, dr, dm)
    use = go_right | go_left
    if not use.any():
        return np.zeros(0, dtype=int), np.zeros(0)
    sel = np.flatnonzero(use)
    w1, w2, bpid = w1[sel], w2[sel], bpid[sel]
    # A heading error e costs ~L'' e^2 / 2 in length: 1e-12 is far below the last digit.
    root = illinois(dfun, lo[sel], hi[sel], flo[sel], fhi[sel], xtol=1e-12)[0]
    return bpid, root


def word_changes(ts: TourSet, pid, alpha, l1, l2, flags):
    """Headings where a leg's best word changes without an event: (pid, leg, word, alpha).

    Both legs' crossings are refined together, in one lockstep Illinois.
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

    def diff(x, idx):
        t1, t2, _, _ = ts.tables(pid[j][idx], x)
        ls = np.stack([ts.lengths(pid[j][idx], t1), ts.lengths(pid[j][idx], t2)], axis=1)
        r = np.arange(idx.shape[0])
        return ls[r, leg[idx], wa[idx]] - ls[r, leg[idx], wb[idx]]

    root = illinois(diff, alpha[j], alpha[j + 1],
                    lengths[j, leg, wa] - lengths[j, leg, wb],
                    lengths[j + 1, leg, wa] - lengths[j + 1, leg, wb], xtol=1e-12)[0]
    return pid[j], leg, wb, root


@dataclass
class Analysis:
    """Everything the solvers and the breakpoint report need, for all problems."""

    pid: np.ndarray
    alpha: np.ndarray
    events: Events
    t1: np.ndarray
    t2: np.ndarray
    l1: np.ndarray
    l2: np.ndarray
    flags: np.ndarray
    total: np.ndarray


def analyse(ts: TourSet, grid: int) -> Analysis:
    knots, ev = find_events(ts, grid)
    pid, alpha, t1, t2 = knots.pid, knots.alpha, knots.t1, knots.t2
    l1, l2 = ts.lengths(pid, t1), ts.lengths(pid, t2)
    flags = interval_flags(pid, alpha, ev)
    total = l1.min(axis=1) + l2.min(axis=1) + ts.approach[pid] + ts.depart[pid]
    return Analysis(pid, alpha, ev, t1, t2, l1, l2, flags, total)


#: Problems solved together by :func:`solve_exact` (the knot keys rely on this bound).
CHUNK_PROBLEMS = 256


def solve_exact(ts: TourSet, grid: int = 128):
    """Best heading of every problem: (alpha, total length, is_breakpoint, analysis).

    Problems are solved CHUNK_PROBLEMS at a time (the analysis returned is the last chunk's).
    """
    if ts.size <= CHUNK_PROBLEMS:
        return _solve_exact_chunk(ts, grid)
    parts = []
    for lo in range(0, ts.size, CHUNK_PROBLEMS):
        sub = ts.take(slice(lo, lo + CHUNK_PROBLEMS))
        parts.append(_solve_exact_chunk(sub, grid))
        ts.evaluations[lo:lo + CHUNK_PROBLEMS] = sub.evaluations
    return (np.concatenate([p[0] for p in parts]), np.concatenate([p[1] for p in parts]),
            np.concatenate([p[2] for p in parts]), parts[-1][3])


def _solve_exact_chunk(ts: TourSet, grid: int):
    an = analyse(ts, grid)
    rpid, roots = stationary_points(ts, an.pid, an.alpha, an.l1, an.l2, an.flags, an.total)
    if roots.size:
        t1, t2, _, _ = ts.tables(rpid, roots)
        rtotal = ts.totals(rpid, t1, t2)
    else:
        rtotal = np.zeros(0)
    is_event_side = np.zeros(an.alpha.shape, dtype=bool)
    if an.events.lo.size:
        key = an.pid * 8.0 + an.alpha
        sides = np.concatenate([an.events.pid * 8.0 + an.events.lo,
                                an.events.pid * 8.0 + an.events.hi])
        is_event_side = np.isin(key, sides)
    cpid = np.concatenate([an.pid, rpid])
    calpha = np.concatenate([an.alpha, roots])
    ctotal = np.concatenate([an.total, rtotal])
    ckind = np.concatenate([is_event_side, np.zeros(roots.shape, dtype=bool)])
    ctotal = np.where(ts.inside(cpid, calpha), ctotal, np.inf)
    # Per problem, the smallest total; among equals prefer a stationary root.
    order = np.lexsort((ckind, ctotal, cpid))
    first = np.ones(order.shape, dtype=bool)
    first[1:] = cpid[order][1:] != cpid[order][:-1]
    best = order[first]
    alpha = np.full(ts.size, np.nan)
    total = np.full(ts.size, np.inf)
    kind = np.zeros(ts.size, dtype=bool)
    alpha[cpid[best]] = calpha[best] % TWO_PI
    total[cpid[best]] = ctotal[best]
    kind[cpid[best]] = ckind[best]
    return alpha, total, kind, an
