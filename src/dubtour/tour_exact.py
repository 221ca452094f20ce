"""The exact single-target solver, compiled, one problem at a time.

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
the best knot in the heading window (:func:`_word_floor`, :func:`_cell_floors`). The cell is
then only marked as not smooth for that word, so step 3 does not bracket across it. Most
events of a problem are far from its optimum, so this saves most of the refinement; the
breakpoint report, which lists every event, asks for the full search (``keep``).

It is compiled (Numba) because a problem needs a couple of hundred evaluations at headings that
are known only one refinement step at a time: through NumPy each would be a call of ~0.2 ms.
The solver proper (:func:`_solve_in`) allocates nothing and runs without Numba's reference
counting; :func:`_workspace` holds every array it uses.
:class:`TourSet` is the NumPy-facing side: many problems as arrays, the evaluation of L and its
derivative at given headings (the paper's method and the breakpoint report use those), and the
drivers that run the compiled solver over every problem.
"""

from __future__ import annotations

import math
import os
from dataclasses import dataclass
from functools import partial

import numpy as np
from numba import njit

from .kernel import (
    CURVATURE,
    EXIST_TOL,
    NWORDS,
    WRAP_SNAP,
    as_flags,
    costate,
    pair_words_sc,
    store_words,
)
from .motion import TWO_PI
from .words import WORDS

NW = len(WORDS)
assert NW == NWORDS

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
#: Rounds of event search (each looks between the knots the previous one added).
EVENT_ROUNDS = 4

KIND_WRAP, KIND_EXIST = 0, 1
#: Added to the kind of an event left unrefined because its cell cannot hold the optimum (see
#: _cell_floors): the pairs with its word are not smooth across that cell, and that is all.
PRUNED = 2
#: An event is left unrefined when its cell's floor is above the best knot by more than this
#: (relative to 1 + the best length): room for the rounding of the floors (an acos near -1
#: moves by 1e-8 for a change of 1e-16 in its argument).
FLOOR_SLACK = 1e-7

# Columns of a packed problem row (see TourSet.packed).
_XS, _YS, _HS, _XG, _YG, _HG, _TX, _TY, _R, _LA, _LB, _WLO, _WSPAN, _CS, _SS, _CG, _SG = range(17)
_NCOL = 17

_OPTS = {"cache": True, "nogil": True, "error_model": "numpy"}
# Functions that take arrays are inlined: a compiled call increments and decrements the
# reference count of every array it is given (atomic operations), which cost as much as the
# geometry. The problem row and the word selection travel as tuples, which are free to pass,
# and the kernel returns its tables as tuples.
_INLINE = dict(_OPTS, inline="always")
# The solver proper is compiled without the reference-counting runtime: it allocates nothing
# (every array is in the workspace it is given), and an array passed to an inlined helper
# with branches would otherwise cost two atomic operations a call, a seventh of its time.
_BARE = dict(_OPTS, _nrt=False)


@njit(**_INLINE)
def _problem(row):
    """A packed problem row as a tuple (see TourSet.packed)."""
    return (row[0], row[1], row[2], row[3], row[4], row[5], row[6], row[7], row[8], row[9],
            row[10], row[11], row[12], row[13], row[14], row[15], row[16])




# ---- one problem: evaluation of both legs and of the slopes ----

@njit(**_INLINE)
def _ends(pr, c, s):
    """(ax, ay, bx, by): the entry A = T - la u and exit B = T + lb u of the constraint
    segment, u = (c, s) the heading's direction."""
    return (pr[_TX] - pr[_LA] * c, pr[_TY] - pr[_LA] * s, pr[_TX] + pr[_LB] * c,
            pr[_TY] + pr[_LB] * s)


@njit(**_INLINE)
def _evaluate_leg(pr, allowed, alpha, c, s, leg, tab, marg, row):
    """One leg's segment table and existence margins at heading alpha (c, s its cosine and
    sine) into ``tab[row, leg]`` (6, 3) and ``marg[row, leg]`` (6,), for the ``allowed`` words
    only (the others' rows are NaN)."""
    ax, ay, bx, by = _ends(pr, c, s)
    if leg == 0:
        words = pair_words_sc(pr[_XS], pr[_YS], pr[_HS], pr[_CS], pr[_SS], ax, ay, alpha, c, s,
                              pr[_R], allowed)
    else:
        words = pair_words_sc(bx, by, alpha, c, s, pr[_XG], pr[_YG], pr[_HG], pr[_CG], pr[_SG],
                              pr[_R], allowed)
    store_words(words, tab, marg, row, leg)


@njit(**_INLINE)
def _evaluate(pr, allowed, alpha, tab, marg, row):
    """Both legs' segment tables ``tab[row]`` (2, 6, 3) and existence margins ``marg[row]``
    (2, 6) at heading alpha."""
    c = math.cos(alpha)
    s = math.sin(alpha)
    _evaluate_leg(pr, allowed, alpha, c, s, 0, tab, marg, row)
    _evaluate_leg(pr, allowed, alpha, c, s, 1, tab, marg, row)


#: Item w: only word w allowed. A refinement follows one word of one leg (an event) or one
#: word of each leg (a stationary point), so it evaluates just those.
_ONE_WORD = tuple(tuple(bool(i == j) for j in range(NW)) for i in range(NW))
_NO_WORD = (False,) * NW


@njit(**_INLINE)
def _two_words(a, b):
    """Only words a and b allowed (a change of a leg's best word follows those two)."""
    return (a == 0 or b == 0, a == 1 or b == 1, a == 2 or b == 2, a == 3 or b == 3,
            a == 4 or b == 4, a == 5 or b == 5)


@njit(**_INLINE)
def _word_length(tab, row, leg, w):
    """Normalised length t + p + q of word w of a leg (NaN where absent)."""
    return tab[row, leg, w, 0] + tab[row, leg, w, 1] + tab[row, leg, w, 2]


@njit(**_INLINE)
def _leg_slope(pr, alpha, tab, row, leg, w):
    """d(length of word w of leg)/d(alpha), from the costate (NaN where it is undefined)."""
    c = math.cos(alpha)
    s = math.sin(alpha)
    r = pr[_R]
    if leg == 0:
        # the end state (A, alpha) moves by (la (sin, -cos), 1) per radian of alpha
        lx, ly, lh = costate(pr[_XS], pr[_YS], pr[_HS], w, tab[row, 0, w, 0],
                             tab[row, 0, w, 1], tab[row, 0, w, 2], r)
        return pr[_LA] * (lx * s - ly * c) + lh
    # the start state (B, alpha) moves by (lb (-sin, cos), 1); the gradient with respect to a
    # start state follows from invariance under rigid motions
    _, _, bx, by = _ends(pr, c, s)
    lx, ly, lh = costate(bx, by, alpha, w, tab[row, 1, w, 0], tab[row, 1, w, 1],
                         tab[row, 1, w, 2], r)
    g0h = -lh + lx * (pr[_YG] - by) - ly * (pr[_XG] - bx)
    return pr[_LB] * (lx * s - ly * c) + g0h


@njit(**_INLINE)
def _total(pr, tab, row, lens, lrow):
    """L at knot ``row`` of ``tab``; every word's length into ``lens[lrow]`` (2, 6), inf
    where absent. Returns (L, best inbound word, best outbound word)."""
    b0 = b1 = math.inf
    a0 = a1 = 0
    for leg in range(2):
        for w in range(NW):
            v = _word_length(tab, row, leg, w) * pr[_R]
            if v != v:
                v = math.inf
            lens[lrow, leg, w] = v
            if leg == 0 and v < b0:
                b0, a0 = v, w
            elif leg == 1 and v < b1:
                b1, a1 = v, w
    return b0 + b1 + (pr[_LA] + pr[_LB]), a0, a1


@njit(**_INLINE)
def _csc_rate(pr, leg):
    """Largest |d length / d alpha| of a CSC word of the leg: |lever| + 2r (the costate's
    position part is a unit vector, its heading part the distance to the straight's line,
    at most 2r on an arc tangent to it)."""
    return (abs(pr[_LA]) if leg == 0 else abs(pr[_LB])) + 2.0 * pr[_R]


@njit(**_INLINE)
def _ccc_gap(p, margin):
    """Distance D (radii) of a CCC word's end circles from its middle arc p and existence
    margin 1 - |cos p| (cos p is positive where p is above 3 pi / 2)."""
    cp = 1.0 - margin if p >= 1.5 * math.pi else margin - 1.0
    return math.sqrt(max(8.0 * (1.0 - cp), 0.0))


@njit(**_INLINE)
def _ccc_middle(d):
    """A CCC word's middle arc 2 pi - acos(1 - D^2 / 8) for end circles D radii apart (pi
    where they are too far apart for the word, the arc it tends to there)."""
    return TWO_PI - math.acos(min(max(1.0 - 0.125 * d * d, -1.0), 1.0))


@njit(**_INLINE)
def _sweep(p, margin, w, dd):
    """How far the first and last arcs of word w can turn, through the term that moves fast
    where the word appears, within a cell where the end circles' centre distance D moves by
    at most ``dd`` radii; ``p`` is the word's middle segment at the end where it exists and
    ``margin`` its existence margin there.

    LSR / RSL: the tangent direction is the line of centres plus atan2(2, p), p the
    straight segment (sqrt(D^2 - 4)), which lies between 0 (as the word disappears) and
    sqrt((D + dd)^2 - 4). RLR / LRL: the first and last arcs carry half the middle arc
    p = 2 pi - acos(1 - D^2 / 8), which lies between pi (as the word disappears) and its
    value at D - dd. The slower turn of the line of centres and of the heading is the
    caller's to add.
    """
    if w < 4:
        d = math.sqrt(p * p + 4.0) + dd
        p_max = math.sqrt(d * d - 4.0)
        return max(math.atan2(p, 2.0), math.atan2(2.0, p) - math.atan2(2.0, p_max))
    p_max = _ccc_middle(max(_ccc_gap(p, margin) - dd, 0.0))
    return 0.5 * max(p - math.pi, p_max - p)


@njit(**_INLINE)
def _word_floor(pr, ktab, kmarg, i0, i1, width, leg, w):
    """A lower bound of the length of word w of a leg for alpha between knots i0 < i1 (one
    cell of ``width`` radians), or -inf where none is known.

    Where a word is smooth in alpha (no event) its length moves at a bounded rate:

    - CSC: at most :func:`_csc_rate` per radian;
    - CCC: the length is r (n + 2 p), n the net turning (its rate is 1) and p the middle arc,
      2 pi - acos(1 - D^2 / 8), which falls as the distance D of the end circles' centres
      grows; D moves by at most |lever| / r + 1 per radian, so p stays above its value at
      the largest D the cell allows.

    With at most one event of the word in the cell every piece reaches an end of the cell, and
    the bound holds from there. Where the word exists at one end only, an arc might still wrap
    before it disappears unless the arcs there are clear of 0 and 2 pi by more than they can
    turn (:func:`_sweep`, plus the turn of the line of centres and of the heading). A word
    present at neither end is taken as absent from the cell, as the event search does.
    """
    e0 = ktab[i0, leg, w, 0] == ktab[i0, leg, w, 0]
    e1 = ktab[i1, leg, w, 0] == ktab[i1, leg, w, 0]
    if not (e0 or e1):
        return math.inf
    r = pr[_R]
    rate = (abs(pr[_LA]) if leg == 0 else abs(pr[_LB])) / r  # the moving end's, in radii
    if e0 and e1:
        n = 0
        for seg in range(3):
            if CURVATURE[w, seg] != 0.0 and \
                    abs(ktab[i1, leg, w, seg] - ktab[i0, leg, w, seg]) > math.pi:
                n += 1
        if n > 1:
            return -math.inf
    else:
        i = i0 if e0 else i1
        clear = _sweep(ktab[i, leg, w, 1], kmarg[i, leg, w], w, (rate + 1.0) * width) + \
            (rate + 2.0) * width + 0.01
        for seg in (0, 2):
            a = ktab[i, leg, w, seg]
            if not (clear <= a <= TWO_PI - clear):
                return -math.inf
    floor = math.inf
    for i in (i0, i1):
        if ktab[i, leg, w, 0] != ktab[i, leg, w, 0]:
            continue
        v = _word_length(ktab, i, leg, w) * r
        if w < 4:
            v -= _csc_rate(pr, leg) * width
        else:
            p = ktab[i, leg, w, 1]
            if p < math.pi - 1e-9:  # the empty middle arc of coincident circles
                return -math.inf
            p_low = _ccc_middle(_ccc_gap(p, kmarg[i, leg, w]) + (rate + 1.0) * width)
            v -= (width + 2.0 * max(p - p_low, 0.0)) * r
        floor = min(floor, v)
    return floor


@njit(**_INLINE)
def _chord_floor(pr, lo, hi, c0, s0, c1, s1, leg):
    """A lower bound of the distance between a leg's two ends for alpha in [lo, hi] (c, s the
    cosines and sines at lo and hi): the moving end (A or B) travels |lever| per radian."""
    ax, ay, bx, by = _ends(pr, c0, s0)
    cx, cy, dx, dy = _ends(pr, c1, s1)
    if leg == 0:
        d0 = math.hypot(ax - pr[_XS], ay - pr[_YS])
        d1 = math.hypot(cx - pr[_XS], cy - pr[_YS])
        lever = abs(pr[_LA])
    else:
        d0 = math.hypot(bx - pr[_XG], by - pr[_YG])
        d1 = math.hypot(dx - pr[_XG], dy - pr[_YG])
        lever = abs(pr[_LB])
    return 0.5 * (d0 + d1 - lever * (hi - lo))


@njit(**_INLINE)
def _cell_floors(pr, ktab, kmarg, i0, i1, lo, hi, out):
    """Lower bounds over the cell between knots i0 and i1 (headings lo < hi, no knot
    between) into ``out`` (2, 7): ``out[leg, w]`` of the length of word w of the leg,
    ``out[leg, 6]`` of the leg's shortest length. The tours using word w on one leg are
    then at least ``out[leg, w] + out[1 - leg, 6] + la + lb`` long there."""
    width = hi - lo
    c0, s0, c1, s1 = math.cos(lo), math.sin(lo), math.cos(hi), math.sin(hi)
    for leg in range(2):
        chord = _chord_floor(pr, lo, hi, c0, s0, c1, s1, leg)
        least = math.inf
        for w in range(NW):
            f = max(_word_floor(pr, ktab, kmarg, i0, i1, width, leg, w), chord)
            out[leg, w] = f
            least = min(least, f)
        out[leg, NW] = least


@njit(**_INLINE)
def _inside(pr, alpha):
    span = pr[_WSPAN]
    if span >= TWO_PI:
        return True
    off = (alpha - pr[_WLO]) % TWO_PI
    return off <= span + 1e-15 or off >= TWO_PI - 1e-15


# ---- events ----

@njit(**_INLINE)
def _event_value(kind, leg, w, seg, tab, marg, row):
    """The smooth function whose sign change is the event: signed arc, or existence margin.

    The kernel's existence test is margin >= -EXIST_TOL: the event is where that changes.
    """
    if kind == KIND_EXIST:
        return marg[row, leg, w] + EXIST_TOL
    arc = tab[row, leg, w, seg]
    return arc - TWO_PI if arc > math.pi else arc


@njit(**_INLINE)
def _event_side(kind, leg, w, seg, tab, row):
    """Which side of its event a heading is on: the word exists / the arc is past half a turn."""
    arc = tab[row, leg, w, seg]
    if kind == KIND_EXIST:
        return arc == arc
    return arc > math.pi


@njit(**_OPTS)
def _same_sign(a, b):
    return (a > 0.0 and b > 0.0) or (a < 0.0 and b < 0.0) or (a == 0.0 and b == 0.0)


@njit(**_BARE)
def _illinois(pr, mode, i0, i1, i2, i3, lo, hi, flo, fhi, xtol, tab, marg, count):
    """Root of f in [lo, hi] (f(lo) f(hi) < 0) by Illinois-modified regula falsi.

    ``mode`` 0: f is the event function of (kind i0, leg i1, word i2, segment i3); mode 1: the
    slope of the word pair (i0 inbound, i1 outbound); mode 2: the length of word i1 less that
    of word i2 on leg i0 (a change of the leg's best word). Each step evaluates just the words
    involved (counted in ``count[0]``). Returns the end with the smaller |f|.
    """
    side = 0
    for _ in range(60):
        if not (hi - lo > xtol * max(1.0, abs(hi)) and flo != 0.0 and fhi != 0.0):
            break
        x = hi - fhi * (hi - lo) / (fhi - flo)
        if not (x > lo and x < hi):  # also NaN
            x = 0.5 * (lo + hi)
        c = math.cos(x)
        s = math.sin(x)
        count[0] += 1
        if mode == 0:
            # an appearance needs only the margins, which cost no transcendental call
            words = _NO_WORD if i0 == KIND_EXIST else _ONE_WORD[i2]
            _evaluate_leg(pr, words, x, c, s, i1, tab, marg, 0)
            fx = _event_value(i0, i1, i2, i3, tab, marg, 0)
        elif mode == 1:
            _evaluate_leg(pr, _ONE_WORD[i0], x, c, s, 0, tab, marg, 0)
            _evaluate_leg(pr, _ONE_WORD[i1], x, c, s, 1, tab, marg, 0)
            fx = _leg_slope(pr, x, tab, 0, 0, i0) + _leg_slope(pr, x, tab, 0, 1, i1)
        else:
            _evaluate_leg(pr, _two_words(i1, i2), x, c, s, i0, tab, marg, 0)
            fx = (_word_length(tab, 0, i0, i1) - _word_length(tab, 0, i0, i2)) * pr[_R]
        if _same_sign(fx, fhi):  # the root is left of x: x replaces hi
            if side == 1:
                flo *= 0.5
            fhi = fx
            hi = x
            side = 1
        else:
            if side == -1:
                fhi *= 0.5
            flo = fx
            lo = x
            side = -1
    return lo if abs(flo) <= abs(fhi) else hi


@njit(**_INLINE)
def _lower_bound(a, n, x):
    """The first index of sorted ``a[:n]`` whose item is not below x (np.searchsorted)."""
    lo = 0
    hi = n
    while lo < hi:
        mid = (lo + hi) // 2
        if a[mid] < x:
            lo = mid + 1
        else:
            hi = mid
    return lo


@njit(**_INLINE)
def _insert_knots(alpha, order, n, start, k):
    """Insert the knots stored from ``start`` to ``k`` into ``order[:n]`` (indices of knots
    sorted by heading, each heading once: a heading already there keeps its first knot; the
    knots stay where they were stored, since moving their tables would cost more than
    evaluating them). Returns the new length. A few dozen knots join per round, each by a
    binary search and a shift."""
    for j in range(start, k):
        x = alpha[j]
        lo = 0
        hi = n
        while lo < hi:
            mid = (lo + hi) // 2
            if alpha[order[mid]] < x:
                lo = mid + 1
            else:
                hi = mid
        if lo < n and alpha[order[lo]] == x:
            continue
        for i in range(n, lo, -1):
            order[i] = order[i - 1]
        order[lo] = j
        n += 1
    return n


#: Bits of a knot's signature (see _signature) per word: whether it exists, and for each
#: turning segment whether it is past half a turn. Word w of leg l starts at bit
#: l * _SIG_LEG + _SIG_AT[w] and has _SIG_WIDTH[w] bits.
_SIG_AT = (0, 3, 6, 9, 12, 16)
_SIG_WIDTH = (3, 3, 3, 3, 4, 4)
_SIG_LEG = 20


@njit(**_INLINE)
def _signature(ktab, i):
    """What the event search compares between neighbouring knots, as bits: where two knots'
    signatures agree on a word, it has no event between them (an arc can only wrap between
    knots where it is past half a turn at one and not at the other; a word can only appear
    where it exists at one of them)."""
    sig = 0
    bit = 0
    for leg in range(2):
        for w in range(NW):
            if ktab[i, leg, w, 0] == ktab[i, leg, w, 0]:
                sig |= 1 << bit
            bit += 1
            for seg in range(3):
                if CURVATURE[w, seg] != 0.0:
                    if ktab[i, leg, w, seg] > math.pi:
                        sig |= 1 << bit
                    bit += 1
    return sig


@njit(**_INLINE)
def _put(pr, allowed, x, knots, nk, count):
    """Evaluate at x into slot nk of the knot store ``knots`` (the caller makes room): the
    tables, the signature, every word's length, L and the best word of each leg."""
    kal, ktab, kmarg, ksig, klen, ktot, kbest = knots
    _evaluate(pr, allowed, x, ktab, kmarg, nk)
    count[0] += 1
    kal[nk] = x
    ksig[nk] = _signature(ktab, nk)
    ktot[nk], kbest[0, nk], kbest[1, nk] = _total(pr, ktab, nk, klen, nk)


@njit(**_OPTS)
def _workspace(grid, scale):
    """Every array :func:`_solve_in` works in, for one problem at a time: the knot store
    (headings, tables, margins), the events, the roots, the knots' order and what is worked
    out per knot, and scratch rows. Room for the knots of ~100 events (times ``scale``)."""
    cap = (4 * grid + 64) * scale
    ecap = 64 * scale
    return (np.empty(cap), np.empty((cap, 2, NW, 3)), np.empty((cap, 2, NW)),
            np.empty((ecap, 6)), np.empty(16 * scale), np.empty(cap, dtype=np.int64),
            np.empty(cap), np.empty((cap, 2, NW)), np.empty(cap),
            np.empty((2, cap), dtype=np.int64), np.empty((2, 2, cap + 1, NW), dtype=np.int64),
            np.empty(2 * ecap), np.empty((1, 2, NW, 3)), np.empty((1, 2, NW)),
            np.empty((1, 2, NW)), np.zeros(1, dtype=np.int64), np.empty((2, 3), dtype=np.int64),
            np.empty((2, NW + 1)), np.empty(cap, dtype=np.int64))


@njit(**_INLINE)
def _record(ev, e, kind, leg, w, seg, lo, hi):
    """Event e of the store: kind, leg, word, segment and its two sides."""
    ev[e, 0] = kind
    ev[e, 1] = leg
    ev[e, 2] = w
    ev[e, 3] = seg
    ev[e, 4] = lo
    ev[e, 5] = hi


@njit(**_INLINE)
def _full():
    """What :func:`_solve_in` returns when its stores are full: the caller retries in
    larger ones."""
    return (False, math.nan, math.inf, False, 0, 0, 0)


@njit(**_OPTS)
def _solve(row, allowed_row, grid, keep):
    """Solve one problem (a packed row, its allowed words). Returns (alpha, total, at_event,
    evaluations, and if ``keep``: the knots' headings (K,) and tables (K, 2, 6, 3) in heading
    order, the events (E, 6): kind, leg, word, segment, lo side, hi side)."""
    scale = 1
    while True:
        work = _workspace(grid, scale)
        ok, a, t, e, n, m, ne = _solve_in(row, allowed_row, grid, keep, work)
        if ok:
            break
        scale *= 4
    kal, ktab, _, ev, _, order = work[:6]
    if not keep:
        m = ne = 0
    return a, t, e, n, kal[order[:m]], ktab[order[:m]], ev[:ne].copy()


@njit(**_BARE)
def _solve_in(row, allowed_row, grid, keep, work):
    """:func:`_solve` in the arrays of ``work`` (see :func:`_workspace`). Returns (ok, alpha,
    total, at_event, evaluations, knots, events): ok is False if the stores were too small;
    the first ``knots`` of the order and ``events`` of the event store are the analysis."""
    kal, ktab, kmarg, ev, roots, order, ka, l_all, total, bw, cover, sides, tab, marg, lens, \
        count, pw, cf, ksig = work
    knots = (kal, ktab, kmarg, ksig, l_all, total, bw)  # the knot store, by slot
    pr = _problem(row)
    allowed = as_flags(allowed_row)
    count[0] = 0
    nk = 0
    # 1. grid, window ends, closest approaches of same-side circles
    for i in range(grid + 1):
        if nk == kal.shape[0]:
            return _full()
        _put(pr, allowed, TWO_PI * i / grid, knots, nk, count)
        nk += 1
    if pr[_WSPAN] < TWO_PI:
        for x in (pr[_WLO], (pr[_WLO] + pr[_WSPAN]) % TWO_PI):
            if nk == kal.shape[0]:
                return _full()
            _put(pr, allowed, x, knots, nk, count)
            nk += 1
    r = pr[_R]
    for side in (1.0, -1.0):  # left circles, right circles
        for end in range(2):
            if end == 0:
                fx, fy, h, lever = pr[_XS], pr[_YS], pr[_HS], -pr[_LA]
            else:
                fx, fy, h, lever = pr[_XG], pr[_YG], pr[_HG], pr[_LB]
            # fixed centre - T = rot(alpha) (lever, side r) at the closest approach
            wx = fx - side * r * math.sin(h) - pr[_TX]
            wy = fy + side * r * math.cos(h) - pr[_TY]
            a0 = (math.atan2(wy, wx) - math.atan2(side * r, lever)) % TWO_PI
            for off in (-10 * NEIGHBOUR_GAP, 0.0, 10 * NEIGHBOUR_GAP):
                if nk == kal.shape[0]:
                    return _full()
                _put(pr, allowed, (a0 + off) % TWO_PI, knots, nk, count)
                nk += 1
    no = _insert_knots(kal, order, 0, 0, nk)
    # the best knot so far bounds the optimum: an event whose cell cannot go below it is
    # not refined unless the caller keeps the events (the breakpoint report needs them all)
    prune = not keep
    best = math.inf
    for k in range(nk):
        if _inside(pr, kal[k]):
            best = min(best, total[k])
    # 2. events, in rounds
    ne = 0
    fresh = 0  # knots stored from here on are new since the last search
    for _ in range(EVENT_ROUNDS):
        known = ne
        since = fresh
        fresh = nk
        for j in range(no - 1):
            i0 = order[j]
            i1 = order[j + 1]
            if i0 < since and i1 < since:
                continue  # searched in an earlier round, and nothing new came between
            differ = ksig[i0] ^ ksig[i1]
            if differ == 0:
                continue  # no event of any word here
            floors = False  # the cell's floors, worked out for its first event
            for leg in range(2):
                for w in range(NW):
                    bits = (differ >> (leg * _SIG_LEG + _SIG_AT[w])) & ((1 << _SIG_WIDTH[w]) - 1)
                    if bits == 0:
                        continue
                    e0 = ktab[i0, leg, w, 0] == ktab[i0, leg, w, 0]
                    e1 = ktab[i1, leg, w, 0] == ktab[i1, leg, w, 0]
                    for seg in range(3):
                        if e0 != e1:
                            if seg > 0:
                                break
                            kind = KIND_EXIST
                        elif e0 and CURVATURE[w, seg] != 0.0 and \
                                abs(ktab[i1, leg, w, seg] - ktab[i0, leg, w, seg]) > math.pi:
                            kind = KIND_WRAP
                        else:
                            continue
                        lo = kal[i0]
                        hi = kal[i1]
                        # brackets already refined are found again between their two sides
                        seen_lo = False
                        seen_hi = False
                        for e in range(known):
                            seen_lo = seen_lo or ev[e, 4] == lo
                            seen_hi = seen_hi or ev[e, 5] == hi
                        if seen_lo and seen_hi:
                            continue
                        flo = _event_value(kind, leg, w, seg, ktab, kmarg, i0)
                        fhi = _event_value(kind, leg, w, seg, ktab, kmarg, i1)
                        # a wrap bracket whose arc merely crossed pi has no sign change here
                        if not (math.isfinite(flo) and math.isfinite(fhi)) or \
                                (flo > 0) == (fhi > 0) and (flo < 0) == (fhi < 0):
                            continue
                        if prune and not floors:
                            _cell_floors(pr, ktab, kmarg, i0, i1, lo, hi, cf)
                            floors = True
                        if prune and cf[leg, w] + cf[1 - leg, NW] + (pr[_LA] + pr[_LB]) > \
                                best + FLOOR_SLACK * (1.0 + abs(best)):
                            if ne == ev.shape[0]:
                                return _full()
                            _record(ev, ne, kind + PRUNED, leg, w, seg, lo, hi)
                            ne += 1
                            continue
                        root = _illinois(pr, 0, kind, leg, w, seg, lo, hi, flo, fhi,
                                         1e-13, tab, marg, count)
                        # Sides: where a word appears its length grows like the square root
                        # of the margin, so its side goes where the margin is EXIST_MARGIN,
                        # not a fixed heading offset away. Each side must show the state of
                        # its own end of the bracket; one that does not (it fell in the snap
                        # band, or the root is a little off) moves out tenfold.
                        near = EVENT_HALF_WIDTH
                        slope = abs((fhi - flo) / (hi - lo))
                        if kind == KIND_EXIST:
                            near = min(max(EXIST_MARGIN / slope, 1e-15), EVENT_HALF_WIDTH)
                        else:
                            # an arc within WRAP_SNAP below a full turn is snapped to 0:
                            # the side below the wrap starts out of that band
                            near = max(EVENT_HALF_WIDTH, 2.0 * WRAP_SNAP / slope)
                        if not math.isfinite(near):
                            near = EVENT_HALF_WIDTH
                        side_lo = lo
                        side_hi = hi
                        for which in range(2):
                            fend = flo if which == 0 else fhi
                            if kind == KIND_EXIST:
                                want = fend >= 0
                                width = near if (fhi > 0) == (which == 1) else EVENT_HALF_WIDTH
                            else:
                                want = fend < 0
                                width = near if want else EVENT_HALF_WIDTH
                            for _try in range(10):
                                x = max(root - width, lo) if which == 0 else \
                                    min(root + width, hi)
                                if nk == kal.shape[0]:
                                    return _full()
                                _put(pr, allowed, x, knots, nk, count)
                                if _event_side(kind, leg, w, seg, ktab, nk) == want:
                                    break
                                width *= 10.0
                            if _inside(pr, x):
                                best = min(best, total[nk])
                            nk += 1  # the last side tried is the knot kept
                            if which == 0:
                                side_lo = x
                            else:
                                side_hi = x
                        if ne == ev.shape[0]:
                            return _full()
                        _record(ev, ne, kind, leg, w, seg, side_lo, side_hi)
                        ne += 1
        no = _insert_knots(kal, order, no, fresh, nk)
        if ne == known:
            break
    # knots just inside every existence event
    start = nk
    for e in range(ne):
        if ev[e, 0] != KIND_EXIST:
            continue
        for x in (ev[e, 4] - NUDGE, ev[e, 5] + NUDGE):
            if 0.0 < x < TWO_PI:
                if nk == kal.shape[0]:
                    return _full()
                _put(pr, allowed, x, knots, nk, count)
                nk += 1
    no = _insert_knots(kal, order, no, start, nk)
    # 3. stationary points; from here on knots are addressed by rank
    m = no
    for k in range(m):
        ka[k] = kal[order[k]]
    # lengths, L and best words are stored by knot: o_* below are the stores' indices
    b1 = bw[0]
    b2 = bw[1]
    best = math.inf  # the best knot in the window: the optimum is at most this long
    for k in range(m):
        if _inside(pr, ka[k]):
            best = min(best, total[order[k]])
    # Per leg and word, cum[k] counts the (interval, event) pairs before knot k where the
    # interval between two knots lies within an event's sides: a pair of words is smooth
    # between knots k0 < k1 where neither word's count changes.
    cum = cover[1]
    cover = cover[0]
    for leg in range(2):
        for k in range(m + 1):
            for w in range(NW):
                cover[leg, k, w] = 0
                cum[leg, k, w] = 0
    ns = 0
    for e in range(ne):
        leg = int(ev[e, 1])
        w = int(ev[e, 2])
        cover[leg, _lower_bound(ka, m, ev[e, 4]), w] += 1
        cover[leg, _lower_bound(ka, m, ev[e, 5]), w] -= 1
        if ev[e, 0] < PRUNED:  # the ends of a pruned event's cell are ordinary knots
            for x in (ev[e, 4], ev[e, 5]):  # kept sorted (they are few)
                i = ns
                while i > 0 and sides[i - 1] > x:
                    sides[i] = sides[i - 1]
                    i -= 1
                sides[i] = x
                ns += 1
    for leg in range(2):
        for w in range(NW):
            run = 0
            for k in range(m):
                run += cover[leg, k, w]
                cum[leg, k + 1, w] = cum[leg, k, w] + run
    bound = best + 1e-9 * (1.0 + abs(best))
    nr = 0
    pw1 = pw[0]
    pw2 = pw[1]
    n_left = 0
    kr = 0
    pair_rate = _csc_rate(pr, 0) + _csc_rate(pr, 1)
    for k in range(m):
        # the word pairs best at this knot and its two neighbours
        npair = 0
        for n in (max(k - 1, 0), k, min(k + 1, m - 1)):
            o_n = order[n]
            new = True
            for q in range(npair):
                new = new and not (pw1[q] == b1[o_n] and pw2[q] == b2[o_n])
            if new:
                pw1[npair] = b1[o_n]
                pw2[npair] = b2[o_n]
                npair += 1
        # neighbours: the nearest knots at least NEIGHBOUR_GAP away (closer ones, such as
        # the two sides of an event, differ by rounding only, which must not fake a minimum)
        # (two pointers moving up with k: a library search call costs reference counting)
        while n_left < m and ka[n_left] <= ka[k] - NEIGHBOUR_GAP:
            n_left += 1
        while kr < m and ka[kr] < ka[k] + NEIGHBOUR_GAP:
            kr += 1
        kl = n_left - 1
        o_k = order[k]
        o_kl = order[max(kl, 0)]
        o_kr = order[min(kr, m - 1)]
        for q in range(npair):
            w1 = pw1[q]
            w2 = pw2[q]
            f = l_all[o_k, 0, w1] + l_all[o_k, 1, w2]
            if not math.isfinite(f):
                continue
            left = math.inf
            right = math.inf
            # is the pair smooth all the way to the neighbour: no event of either word?
            if kl >= 0 and cum[0, k, w1] == cum[0, kl, w1] and cum[1, k, w2] == cum[1, kl, w2]:
                left = l_all[o_kl, 0, w1] + l_all[o_kl, 1, w2]
            if kr < m and cum[0, kr, w1] == cum[0, k, w1] and cum[1, kr, w2] == cum[1, k, w2]:
                right = l_all[o_kr, 0, w1] + l_all[o_kr, 1, w2]
            if not (f <= left and f <= right and (left < math.inf or right < math.inf)):
                continue
            # a CSC pair's slope is at most pair_rate: drop the pairs that cannot come down
            # to the best knot between the neighbours
            if w1 < 4 and w2 < 4:
                low = math.inf
                if left < math.inf:
                    low = 0.5 * (f + left - pair_rate * (ka[k] - ka[kl]))
                if right < math.inf:
                    low = min(low, 0.5 * (f + right - pair_rate * (ka[kr] - ka[k])))
                if low > bound:
                    continue
            # the parabola through the three knots bounds the dip: drop pairs that cannot
            # come near the best knot even allowing twice that dip
            if left < math.inf and right < math.inf:
                ha = ka[k] - ka[kl]
                hb = ka[kr] - ka[k]
                sa = (f - left) / ha
                sb = (right - f) / hb
                curv = 2.0 * (sb - sa) / (ha + hb)
                if math.isfinite(curv) and curv > 0 and \
                        f - max(sa * sa, sb * sb) / curv > bound:
                    continue
            kl2 = kl if left < math.inf else k
            kr2 = kr if right < math.inf else k
            dm = _leg_slope(pr, ka[k], ktab, o_k, 0, w1) + _leg_slope(pr, ka[k], ktab, o_k, 1, w2)
            o_r = order[kr2]
            dr = _leg_slope(pr, ka[kr2], ktab, o_r, 0, w1) + \
                _leg_slope(pr, ka[kr2], ktab, o_r, 1, w2)
            if dm < 0 and dr > 0 and kr2 > k:
                lo, hi, flo, fhi = ka[k], ka[kr2], dm, dr
            else:
                o_l = order[kl2]
                dl = _leg_slope(pr, ka[kl2], ktab, o_l, 0, w1) + \
                    _leg_slope(pr, ka[kl2], ktab, o_l, 1, w2)
                if dm > 0 and dl < 0 and kl2 < k:
                    lo, hi, flo, fhi = ka[kl2], ka[k], dl, dm
                else:
                    continue
            if nr == roots.shape[0]:
                return _full()
            # a heading error e costs ~L'' e^2 / 2 in length: 1e-12 is far below the last digit
            roots[nr] = _illinois(pr, 1, w1, w2, 0, 0, lo, hi, flo, fhi, 1e-12, tab,
                                  marg, count)
            nr += 1
    # 4. the best knot or root; among equals a stationary root
    best_alpha = math.nan
    best_total = math.inf
    best_event = False
    at = 0
    for k in range(m):
        if not _inside(pr, ka[k]):
            continue
        while at < ns and sides[at] < ka[k]:
            at += 1
        side = at < ns and sides[at] == ka[k]
        v = total[order[k]]
        if v < best_total or (v == best_total and best_event and not side):
            best_alpha, best_total, best_event = ka[k], v, side
    for i in range(nr):
        x = roots[i]
        _evaluate(pr, allowed, x, tab, marg, 0)
        count[0] += 1
        v = _total(pr, tab, 0, lens, 0)[0]
        if not _inside(pr, x):
            continue
        if v < best_total or (v == best_total and best_event):
            best_alpha, best_total, best_event = x, v, False
    return (True, best_alpha % TWO_PI, best_total, best_event, count[0], m, ne)


@njit(**_OPTS)
def _solve_many(rows, allowed, grid, alpha, total, at_event, evals):
    # a run-time False (not the literal), so that this calls the very overload of _solve_in
    # that a single problem uses: one compilation (and one cache entry) serves both
    keep = rows.shape[0] < 0
    scale = 1
    work = _workspace(grid, scale)
    for i in range(rows.shape[0]):
        while True:  # one set of stores for all the problems, made larger when one needs it
            ok, a, t, e, n, _, _ = _solve_in(rows[i], allowed[i], grid, keep, work)
            if ok:
                break
            scale *= 4
            work = _workspace(grid, scale)
        alpha[i] = a
        total[i] = t
        at_event[i] = e
        evals[i] += n


@njit(**_OPTS)
def _evaluate_many(rows, allowed, pid, alpha, tab, marg):
    for i in range(alpha.shape[0]):
        _evaluate(_problem(rows[pid[i]]), as_flags(allowed[pid[i]]), alpha[i], tab, marg, i)


@njit(**_OPTS)
def _slopes_many(rows, pid, alpha, tab, out):
    for i in range(alpha.shape[0]):
        for leg in range(2):
            for w in range(NW):
                out[i, leg, w] = _leg_slope(_problem(rows[pid[i]]), alpha[i], tab, i, leg, w)


@njit(**_OPTS)
def _word_changes_many(rows, pid, leg, wa, wb, lo, hi, flo, fhi, root, count):
    tab = np.empty((1, 2, NW, 3))
    marg = np.empty((1, 2, NW))
    n = np.zeros(1, dtype=np.int64)
    for i in range(root.shape[0]):
        n[0] = 0
        root[i] = _illinois(_problem(rows[pid[i]]), 2, leg[i], wa[i], wb[i], 0, lo[i], hi[i],
                            flo[i], fhi[i], 1e-12, tab, marg, n)
        count[i] = n[0]


@njit(**_OPTS)
def _floors_many(rows, pid, lo, hi, tab_lo, tab_hi, marg_lo, marg_hi, word, cell):
    """The pruning bounds of cells [lo, hi] from both legs' tables at their ends: each word's
    floor (:func:`_word_floor`) into ``word`` (n, 2, 6) and the floor of L over the tours
    using it (:func:`_cell_floors`) into ``cell`` (n, 2, 6). For the tests."""
    ktab = np.empty((2, 2, NW, 3))
    kmarg = np.empty((2, 2, NW))
    cf = np.empty((2, NW + 1))
    for i in range(lo.shape[0]):
        pr = _problem(rows[pid[i]])
        ktab[0] = tab_lo[i]
        ktab[1] = tab_hi[i]
        kmarg[0] = marg_lo[i]
        kmarg[1] = marg_hi[i]
        _cell_floors(pr, ktab, kmarg, 0, 1, lo[i], hi[i], cf)
        for leg in range(2):
            for w in range(NW):
                word[i, leg, w] = _word_floor(pr, ktab, kmarg, 0, 1, hi[i] - lo[i], leg, w)
                cell[i, leg, w] = cf[leg, w] + cf[1 - leg, NW] + (pr[_LA] + pr[_LB])


@njit(**_OPTS)
def _ends_many(rows, pid, alpha, a, b):
    for i in range(alpha.shape[0]):
        a[i, 0], a[i, 1], b[i, 0], b[i, 1] = _ends(_problem(rows[pid[i]]), math.cos(alpha[i]),
                                                   math.sin(alpha[i]))
        a[i, 2] = b[i, 2] = alpha[i]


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

    def packed(self) -> np.ndarray:
        """One row of floats per problem, the compiled solver's input (columns ``_XS``...)."""
        rows = np.empty((self.size, _NCOL))
        rows[:, _XS:_HS + 1] = self.start
        rows[:, _XG:_HG + 1] = self.goal
        rows[:, _TX:_TY + 1] = self.target
        rows[:, _R] = self.radius
        rows[:, _LA] = self.approach
        rows[:, _LB] = self.depart
        rows[:, _WLO] = self.window_lo
        rows[:, _WSPAN] = self.window_span
        rows[:, _CS] = np.cos(self.start[:, 2])
        rows[:, _SS] = np.sin(self.start[:, 2])
        rows[:, _CG] = np.cos(self.goal[:, 2])
        rows[:, _SG] = np.sin(self.goal[:, 2])
        return rows

    def _rows(self) -> np.ndarray:
        if getattr(self, "_packed", None) is None or self._packed.shape[0] != self.size:
            self._packed = self.packed()
        return self._packed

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
        _ends_many(self._rows(), np.asarray(pid, dtype=np.int64), alpha, a, b)
        return a, b

    def tables(self, pid, alpha, margins: bool = False):
        """Both legs' segment tables (n, 6, 3) and, if asked, existence margins (n, 6) (else
        None). A word is absent (NaN) where it is not allowed or where the kernel finds it
        absent (margin below -EXIST_TOL)."""
        pid = np.asarray(pid, dtype=np.int64)
        alpha = np.ascontiguousarray(alpha, dtype=float)
        n = alpha.shape[0]
        np.add.at(self.evaluations, pid, 1)
        tab = np.empty((n, 2, NW, 3))
        marg = np.empty((n, 2, NW))
        _evaluate_many(self._rows(), self.allowed, pid, alpha, tab, marg)
        if not margins:
            return tab[:, 0], tab[:, 1], None, None
        return tab[:, 0], tab[:, 1], marg[:, 0], marg[:, 1]

    def floors(self, pid, lo, hi):
        """The solver's pruning bounds over the cells [lo, hi] (headings, hi - lo small):
        (word, cell), (n, 2, 6) each, the floor of each word's length and of L over the
        tours using that word (see _word_floor and _cell_floors)."""
        pid = np.asarray(pid, dtype=np.int64)
        lo = np.ascontiguousarray(lo, dtype=float)
        hi = np.ascontiguousarray(hi, dtype=float)
        t1, t2, m1, m2 = self.tables(pid, lo, margins=True)
        u1, u2, n1, n2 = self.tables(pid, hi, margins=True)
        word = np.empty((lo.shape[0], 2, NW))
        cell = np.empty((lo.shape[0], 2, NW))

        def both(a, b):
            return np.ascontiguousarray(np.stack([a, b], 1))

        _floors_many(self._rows(), pid, lo, hi, both(t1, t2), both(u1, u2), both(m1, m2),
                     both(n1, n2), word, cell)
        return word, cell

    def lengths(self, pid, table):
        total = table.sum(axis=-1) * self.radius[pid, None]
        return np.where(np.isnan(total), np.inf, total)

    def derivatives(self, pid, alpha, t1, t2):
        """d(word length)/d(alpha) of every word of both legs, (n, 6) each (NaN where the
        closed form is undefined)."""
        pid = np.asarray(pid, dtype=np.int64)
        alpha = np.ascontiguousarray(alpha, dtype=float)
        out = np.empty((alpha.shape[0], 2, NW))
        _slopes_many(self._rows(), pid, alpha, np.ascontiguousarray(np.stack([t1, t2], 1)), out)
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
    _word_changes_many(ts._rows(), pid[j], leg, wa, wb,
                       alpha[j], alpha[j + 1], lengths[j, leg, wa] - lengths[j, leg, wb],
                       lengths[j + 1, leg, wa] - lengths[j + 1, leg, wb], root, count)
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


def solve_exact(ts: TourSet, grid: int = 128, analysis: bool = False):
    """Best heading of every problem: (alpha, total length, is_breakpoint, analysis).

    ``alpha`` is NaN (and the total inf) where no tour exists. For a one-problem set, when
    asked, ``analysis`` is a function giving the :class:`Analysis` (knots and events, for the
    breakpoint report), else None; the search then refines every event (no pruning) and
    keeps its knots, which costs about twice as much.
    """
    rows = ts._rows()
    if analysis:
        if ts.size != 1:
            raise ValueError("analysis is for a one-problem set")
        a, t, e, n, kal, ktab, ev = _solve(rows[0], ts.allowed[0], int(grid), True)
        ts.evaluations[0] += n
        return (np.array([a]), np.array([t]), np.array([e]),
                partial(_analysis, ts, kal, ktab, ev))
    alpha = np.empty(ts.size)
    total = np.empty(ts.size)
    at_event = np.zeros(ts.size, dtype=np.bool_)
    _solve_many(rows, np.ascontiguousarray(ts.allowed), int(grid), alpha, total, at_event,
                ts.evaluations)
    return alpha, total, at_event, None


def analyse(ts: TourSet, grid: int) -> Analysis:
    """Knots and events of a one-problem set (see :func:`solve_exact`)."""
    return solve_exact(ts, grid, analysis=True)[3]()


def compiled_on_disk() -> bool:
    """Is the compiled solver cached on this machine? If not, its first call compiles it
    (about half a minute; later runs load it in a fraction of a second)."""
    try:
        return os.path.exists(_solve._cache._cache_file._index_path)
    except AttributeError:  # a Numba whose cache is laid out otherwise: say nothing
        return True
