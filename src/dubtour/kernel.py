"""The compiled kernel: every word of one pair of states, and the flight of one segment.

This is the one implementation of the geometry. The scalar functions (``pair_words_sc``,
``pair_shortest``, ``advance``, ``costate``) are compiled by Numba and called per pair, either
from the array drivers below (which :mod:`dubtour.dubins` and :mod:`dubtour.motion` wrap for
NumPy users) or directly from compiled code such as the touring solver, which evaluates a few
hundred headings per problem and cannot afford a NumPy call for each.

Each word is solved in the normalised frame of Shkel & Lumelsky / Walker: the start is moved
to the origin, the line to the goal is the x axis and lengths are divided by the radius, so a
pair of states becomes (d, a, b), and each word has a closed form for its three normalised
segment lengths (t, p, q); the path length is r (t + p + q). Every step of those closed forms
is one small function below (the frame, the straights, the existence margins, each word's
direction and segments), which the full table (:func:`pair_words_sc`) and the pruned shortest
length (:func:`pair_shortest_sc`) both call, so the two give the same bits.

Numba compiles each function on its first call and caches the machine code on disk
(``cache=True``), so only the first run after an install pays for the compilation. Numba
checks only a function's own source file against its cache: after editing this file, delete
the ``*.nbi`` / ``*.nbc`` files in ``__pycache__`` (or the touring solver, which inlines this
code, keeps running the old one).
"""

from __future__ import annotations

import math

import numpy as np
from numba import njit

from .words import CURVATURE

TWO_PI = 2.0 * math.pi
_INV_TWO_PI = 1.0 / TWO_PI

#: A segment within this many radians of a full turn is a zero segment (rounding of atan2).
WRAP_SNAP = 1e-10
#: Tolerance on the existence tests (p^2 >= 0 for LSR/RSL, |cos| <= 1 for CCC).
EXIST_TOL = 1e-10
#: Same-side turning circles closer than this many radii coincide: the path is one arc.
COINCIDE = 1e-10
#: Below this p^2 (LSR/RSL), or this close to -1 for the cosine of a CCC middle arc, the
#: straight is empty (the middle arc exactly pi): near tangency a rounding error e in p^2
#: moves the straight sqrt(p^2) by e / (2 p), while an empty straight misses the goal by only
#: ~p^2 / 4 radii, so the path closes to ~3e-12 r either way.
TANGENT_CLAMP = 1e-11

LSL, RSR, LSR, RSL, RLR, LRL = range(6)
NWORDS = 6

# Lower bounds on a word's normalised length (pair_shortest_sc) are made safe against the
# kernel's own rounding and snapping: a turn sum is bounded by its residue mod 2 pi less
# _SLACK radians (more than the two WRAP_SNAP snaps of t and q plus the rounding of headings
# up to ~1e5 rad), and the bound is shrunk by _SHRINK (more than the rounding of t + p + q).
_SLACK = 1e-9
_SLACK_PER_RAD = 4e-15
_SHRINK = 1.0 - 1e-15
_PI_LOW = math.pi - 1e-9  # a CCC middle arc is 2 pi - acos(c) >= pi (or empty: c = 1)

_OPTS = {"cache": True, "nogil": True, "error_model": "numpy"}
# Functions that take arrays are inlined by Numba into their callers: a compiled call that
# passes an array costs two atomic reference-count updates per array.
_INLINE = dict(_OPTS, inline="always")


@njit(**_OPTS)
def mod2pi(x: float) -> float:
    """``x`` wrapped into [0, 2 pi); a value within WRAP_SNAP below a full turn gives 0.

    The turns are counted on x + WRAP_SNAP, so a value a hair below a full turn gets one turn
    more and its (tiny negative) remainder is clamped to 0. NaN stays NaN.
    """
    out = x - np.floor((x + WRAP_SNAP) * _INV_TWO_PI) * TWO_PI
    if out < 0.0:
        out = 0.0
    return out


# ---- the pieces of the closed forms, shared by the table and the pruned minimum ----

@njit(**_OPTS)
def _frame(x0, y0, c0, s0, x1, y1, c1, s1, r):
    """(d, ux, uy, ca, sa, cb, sb): distance in radii, unit vector to the goal, and the
    cosines and sines of the frame's angles a = h0 - th and b = h1 - th (th the direction to
    the goal), from products: no atan2 is spent on th."""
    dx = x1 - x0
    dy = y1 - y0
    dist = math.sqrt(dx * dx + dy * dy)
    if dist > 0.0:
        ux = dx / dist
        uy = dy / dist
    else:  # coincident positions: any frame will do, take th = 0
        ux = 1.0
        uy = 0.0
    return (dist / r, ux, uy, c0 * ux + s0 * uy, s0 * ux - c0 * uy, c1 * ux + s1 * uy,
            s1 * ux - c1 * uy)


@njit(**_OPTS)
def _straights(d, ca, sa, cb, sb):
    """(tl, tr, y, pl, pr): (tl, y) joins the two left turning circles, (tr, -y) the two right
    ones, in radii; their lengths pl and pr are LSL's and RSR's straights, exact to rounding
    even where the circles coincide."""
    dm = sa - sb
    y = cb - ca
    tl = d + dm
    tr = d - dm
    return tl, tr, y, math.sqrt(tl * tl + y * y), math.sqrt(tr * tr + y * y)


@njit(**_OPTS)
def _exist(d, ca, sa, cb, sb):
    """(p^2 of LSR, p^2 of RSL, cos of RLR's middle arc, cos of LRL's): the existence
    quantities, which cost no transcendental call."""
    cab = ca * cb + sa * sb
    d2 = d * d
    y2 = 2.0 * d * (sa + sb)
    mixed = d2 - 2.0 + 2.0 * cab
    ccc = 6.0 - d2 + 2.0 * cab
    x2 = 2.0 * d * (sa - sb)
    return mixed + y2, mixed - y2, (ccc + x2) * 0.125, (ccc - x2) * 0.125


@njit(**_OPTS)
def _rotate(fx, fy, ux, uy):
    """(y, x) of the frame's vector (fx, fy) in the world, for atan2."""
    return fx * uy + fy * ux, fx * ux - fy * uy


@njit(**_OPTS)
def _same_dir(tx, ty, p, h0, ux, uy, atan2):
    """World direction of the straight of LSL ((tx, ty) = (tl, y), p = pl) or RSR ((tr, -y),
    pr), by ``atan2`` (math.atan2, or _atan2_low for a bound). Coincident circles leave it to
    rounding noise: take the start heading (one arc, t = 0)."""
    if p < COINCIDE:
        return h0
    vy, vx = _rotate(tx, ty, ux, uy)
    return atan2(vy, vx)


@njit(**_OPTS)
def _csc(p, theta, sign_t, sign_q, h0, h1):
    """(t, p, q) of a CSC word whose straight has direction ``theta``: t = mod2pi(sign_t
    (theta - h0)), q = mod2pi(sign_q (theta - h1)), with (sign_t, sign_q) = (+1, -1) for LSL,
    (-1, +1) RSR, (+1, +1) LSR, (-1, -1) RSL (a sign flip is exact: the same bits as writing
    h1 - theta)."""
    return mod2pi(sign_t * (theta - h0)), p, mod2pi(sign_q * (theta - h1))


@njit(**_OPTS)
def _mixed_p(p2):
    """The straight of LSR or RSL from its p^2; NaN where the word is absent (the circles
    overlap: no common tangent of this kind)."""
    if p2 + EXIST_TOL < 0.0:
        return math.nan
    pp = p2 if p2 > 0.0 else 0.0
    if pp < TANGENT_CLAMP:
        pp = 0.0
    return math.sqrt(pp)


@njit(**_OPTS)
def _mixed_dir(sign, p, d, ca, sa, cb, sb, ux, uy, atan2):
    """World direction of the straight of LSR (sign = +1) or RSL (sign = -1), whose length
    is ``p`` (not NaN), by ``atan2`` (as in _same_dir).

    In the frame, the direction is atan2(y, x) + sign atan2(2, p) with
    (x, y) = (d + sign (sa + sb), -sign (ca + cb)); the two angles are added as vectors, and
    the frame's rotation (ux, uy) too, so that it costs one atan2 (the slow call here).
    """
    x = d + sign * (sa + sb)
    y = -sign * (ca + cb)
    vy, vx = _rotate(x * p - sign * 2.0 * y, y * p + sign * 2.0 * x, ux, uy)
    return atan2(vy, vx)


@njit(**_OPTS)
def _ccc_p(c):
    """The middle arc of RLR or LRL from its cosine ``c``; NaN where the word is absent (end
    circles more than four radii apart).

    It is the arc longer than pi (Dubins: a shorter middle arc is never optimal),
    2 pi - acos(c), in [pi, 2 pi]; a full turn (c = 1) is the empty arc.
    """
    if abs(c) > 1.0 + EXIST_TOL:
        return math.nan
    pc = min(max(c, -1.0), 1.0)
    if pc < TANGENT_CLAMP - 1.0:
        pc = -1.0  # a middle arc of exactly pi, not acos of a rounding error
    return 0.0 if pc >= 1.0 else TWO_PI - math.acos(pc)


@njit(**_OPTS)
def _ccc(p, u, ab):
    """(t, p, q) of RLR or LRL from its middle arc ``p``. ``u`` is the first turn before
    wrapping of the same-side CSC word (RSR for RLR, LSL for LRL: they share the angle),
    ``ab`` is h0 - h1 for RLR and h1 - h0 for LRL."""
    t = mod2pi(u + 0.5 * p)
    return t, p, mod2pi(ab - t + p)


# ---- one pair ----

@njit(**_OPTS)
def pair_margins_sc(x0, y0, c0, s0, x1, y1, c1, s1, r):
    """Each word's existence margin, a 6-tuple in WORDS order: >= 0 where it exists (inf for
    LSL and RSR, p^2 for LSR and RSL, 1 - |cos| of the middle arc for RLR and LRL; the
    kernel accepts down to -EXIST_TOL)."""
    d, ux, uy, ca, sa, cb, sb = _frame(x0, y0, c0, s0, x1, y1, c1, s1, r)
    m_lsr, m_rsl, c_rlr, c_lrl = _exist(d, ca, sa, cb, sb)
    return (math.inf, math.inf, m_lsr, m_rsl, 1.0 - abs(c_rlr), 1.0 - abs(c_lrl))


@njit(**_OPTS)
def pair_words_sc(x0, y0, h0, c0, s0, x1, y1, h1, c1, s1, r, allowed):
    """Normalised (t, p, q) of the six words and their existence margins, for one pair.

    Returns (table, margins): table is an 18-tuple, (t, p, q) of each word in WORDS order,
    NaN for a word that is absent or not ``allowed`` (a 6-tuple of booleans); margins as
    :func:`pair_margins_sc`. Tuples in and out: a compiled call that takes or returns an array
    pays atomic reference-count updates, which cost as much as the geometry in the touring
    solver's loops.

    ``c0, s0`` and ``c1, s1`` are the cosines and sines of the headings ``h0`` and ``h1``:
    a caller that keeps one end fixed (the touring solver) computes them once.
    """
    nan = math.nan
    d, ux, uy, ca, sa, cb, sb = _frame(x0, y0, c0, s0, x1, y1, c1, s1, r)
    tl, tr, y, pl, pr = _straights(d, ca, sa, cb, sb)
    m_lsr, m_rsl, c_rlr, c_lrl = _exist(d, ca, sa, cb, sb)
    lsl = rsr = lsr = rsl = rlr = lrl = (nan, nan, nan)
    if allowed[LSL] or allowed[LRL]:
        thl = _same_dir(tl, y, pl, h0, ux, uy, math.atan2)
        if allowed[LSL]:
            lsl = _csc(pl, thl, 1.0, -1.0, h0, h1)
        p = _ccc_p(c_lrl) if allowed[LRL] else nan
        if not math.isnan(p):
            lrl = _ccc(p, thl - h0, h1 - h0)
    if allowed[RSR] or allowed[RLR]:
        thr = _same_dir(tr, -y, pr, h0, ux, uy, math.atan2)
        if allowed[RSR]:
            rsr = _csc(pr, thr, -1.0, 1.0, h0, h1)
        p = _ccc_p(c_rlr) if allowed[RLR] else nan
        if not math.isnan(p):
            rlr = _ccc(p, h0 - thr, h0 - h1)
    p = _mixed_p(m_lsr) if allowed[LSR] else nan
    if not math.isnan(p):
        theta = _mixed_dir(1.0, p, d, ca, sa, cb, sb, ux, uy, math.atan2)
        lsr = _csc(p, theta, 1.0, 1.0, h0, h1)
    p = _mixed_p(m_rsl) if allowed[RSL] else nan
    if not math.isnan(p):
        theta = _mixed_dir(-1.0, p, d, ca, sa, cb, sb, ux, uy, math.atan2)
        rsl = _csc(p, theta, -1.0, -1.0, h0, h1)
    margins = (math.inf, math.inf, m_lsr, m_rsl, 1.0 - abs(c_rlr), 1.0 - abs(c_lrl))
    return lsl + rsr + lsr + rsl + rlr + lrl, margins


@njit(**_INLINE)
def store_words(words, tab, margin, i, j):
    """Write :func:`pair_words_sc`'s result into ``tab[i, j]`` (6, 3) and ``margin[i, j]``
    (6,) (whole arrays and indices: a view would cost reference counting too)."""
    table, margins = words
    for w in range(NWORDS):
        margin[i, j, w] = margins[w]
        for k in range(3):
            tab[i, j, w, k] = table[3 * w + k]


@njit(**_INLINE)
def as_flags(allowed):
    """Six booleans (an array of allowed words) as a tuple, the form the kernel takes."""
    return (allowed[0], allowed[1], allowed[2], allowed[3], allowed[4], allowed[5])


# ---- lower bounds for the pruned minimum ----
# pair_shortest_sc bounds every word from below by its t + p + q with each angle replaced by a
# cheap approximation less its error bound, solves the word of least bound exactly, and stops
# when no other bound is below the best length: the approximations decide only what is solved,
# never what is returned. Their coefficients are least-squares fits made for this file; the
# errors below are bounds with a margin of five or more over the largest error measured on
# 10^7 points (atan on [0, 1]: 1.7e-6; acos on [0, 1]: 6.4e-7).
_ATAN_ERR = 1e-5
_ACOS_ERR = 5e-6
_HALF_PI = 0.5 * math.pi


@njit(**_OPTS)
def _atan2_low(y, x):
    """atan2(y, x) to within _ATAN_ERR (NaN for the zero vector): odd polynomial of degree 11
    in min/max of |x|, |y|, then the octant."""
    ax = abs(x)
    ay = abs(y)
    a = min(ax, ay) / max(ax, ay)
    s = a * a
    r = a * (0.9999772208550559 + s * (-0.3326228445215216 + s * (0.19354041774325845 + s * (
        -0.11642650559588 + s * (0.05264732635668964 + s * -0.01171911368149939)))))
    r = _HALF_PI - r if ay > ax else r
    r = math.pi - r if x < 0.0 else r
    return -r if y < 0.0 else r


@njit(**_OPTS)
def _acos_low(x):
    """acos(x) to within _ACOS_ERR for x in [-1, 1]: sqrt(1 - |x|) times a quintic."""
    ax = abs(x)
    r = math.sqrt(1.0 - ax) * (1.5707956893999624 + ax * (-0.21454280952951105 + ax * (
        0.08817098356870674 + ax * (-0.04592699918030524 + ax * (0.02061976099289839
                                                                 + ax * -0.004911038860985685)))))
    return math.pi - r if x < 0.0 else r


@njit(**_OPTS)
def _turn_low(x, err):
    """A lower bound on mod2pi(z) for any z within ``err`` of ``x``: 0 where that could wrap
    or snap (or x is NaN), else mod2pi(x) - err."""
    m = mod2pi(x)
    ok = (m >= err) & (m <= TWO_PI - 2.0 * err)  # a select, not a branch
    return m - err if ok else 0.0


@njit(**_OPTS)
def _csc_low(p, theta, sign_t, sign_q, h0, h1, err):
    """Lower bound on t + p + q of a CSC word whose straight has direction ~``theta``: t is
    mod2pi(sign_t (theta - h0)), q is mod2pi(sign_q (theta - h1))."""
    return (p + _turn_low(sign_t * (theta - h0), err)
            + _turn_low(sign_q * (theta - h1), err)) * _SHRINK


@njit(**_INLINE)
def _ccc_low(c, u, ab, err):
    """Lower bound on t + p + q of a CCC word from the cosine ``c`` of its middle arc (inf
    where the word is absent, as in _ccc_p) and ``u``, its first turn before wrapping, to
    within ``err``."""
    if abs(c) > 1.0 + EXIST_TOL:
        return math.inf
    pc = min(max(c, -1.0), 1.0)
    if pc < TANGENT_CLAMP - 1.0:
        pc = -1.0
    p = 0.0 if pc >= 1.0 else TWO_PI - _acos_low(pc)
    e = err + 0.5 * _ACOS_ERR
    return (p - _ACOS_ERR + _turn_low(u + 0.5 * p, e) + _turn_low(ab - u + 0.5 * p, e)) * _SHRINK


@njit(**_INLINE)
def pair_shortest_sc(x0, y0, h0, c0, s0, x1, y1, h1, c1, s1, r, allowed, bound):
    """Shortest normalised length over the ``allowed`` words (inf if none): the minimum of the
    sums t + p + q of :func:`pair_words_sc`, bit for bit, at a fraction of its cost.

    Each word first gets a lower bound (into ``bound``, 6 floats of scratch), its t + p + q
    with the atan2 and acos replaced by cheap approximations (_atan2_low, _acos_low) less
    their error bounds, and less the slack of the kernel's rounding and snapping (_SLACK).
    The words are then solved exactly in increasing order of their bounds, until the next
    bound is no less than the best length found: the words left cannot be shorter. So a
    skipped word is never shorter than the result, which is the table's minimum exactly;
    since the bounds are within ~1e-5 of the lengths, nearly always one word is solved.
    """
    d, ux, uy, ca, sa, cb, sb = _frame(x0, y0, c0, s0, x1, y1, c1, s1, r)
    tl, tr, y, pl, pr = _straights(d, ca, sa, cb, sb)
    m_lsr, m_rsl, c_rlr, c_lrl = _exist(d, ca, sa, cb, sb)
    err = _ATAN_ERR + _SLACK + _SLACK_PER_RAD * (abs(h0) + abs(h1))
    inf = math.inf
    # the straights' directions, approximately (the same vectors as in _same_dir, _mixed)
    al = _same_dir(tl, y, pl, h0, ux, uy, _atan2_low)
    ar = _same_dir(tr, -y, pr, h0, ux, uy, _atan2_low)
    bound[LSL] = _csc_low(pl, al, 1.0, -1.0, h0, h1, err) if allowed[LSL] else inf
    bound[RSR] = _csc_low(pr, ar, -1.0, 1.0, h0, h1, err) if allowed[RSR] else inf
    p_lsr = _mixed_p(m_lsr) if allowed[LSR] else math.nan
    if math.isnan(p_lsr):
        bound[LSR] = inf
    else:
        theta = _mixed_dir(1.0, p_lsr, d, ca, sa, cb, sb, ux, uy, _atan2_low)
        bound[LSR] = _csc_low(p_lsr, theta, 1.0, 1.0, h0, h1, err)
    p_rsl = _mixed_p(m_rsl) if allowed[RSL] else math.nan
    if math.isnan(p_rsl):
        bound[RSL] = inf
    else:
        theta = _mixed_dir(-1.0, p_rsl, d, ca, sa, cb, sb, ux, uy, _atan2_low)
        bound[RSL] = _csc_low(p_rsl, theta, -1.0, -1.0, h0, h1, err)
    bound[RLR] = _ccc_low(c_rlr, h0 - ar, h0 - h1, err) if allowed[RLR] else inf
    bound[LRL] = _ccc_low(c_lrl, al - h0, h1 - h0, err) if allowed[LRL] else inf
    best = inf
    while True:
        w = 0
        low = bound[0]
        for i in range(1, NWORDS):  # selects, not branches
            less = bound[i] < low
            w = i if less else w
            low = bound[i] if less else low
        if not low < best:  # the words left cannot win (inf: none left)
            break
        bound[w] = inf
        if w == LSL:
            t, p, q = _csc(pl, _same_dir(tl, y, pl, h0, ux, uy, math.atan2), 1.0, -1.0, h0, h1)
        elif w == RSR:
            t, p, q = _csc(pr, _same_dir(tr, -y, pr, h0, ux, uy, math.atan2), -1.0, 1.0, h0, h1)
        elif w == LSR:
            theta = _mixed_dir(1.0, p_lsr, d, ca, sa, cb, sb, ux, uy, math.atan2)
            t, p, q = _csc(p_lsr, theta, 1.0, 1.0, h0, h1)
        elif w == RSL:
            theta = _mixed_dir(-1.0, p_rsl, d, ca, sa, cb, sb, ux, uy, math.atan2)
            t, p, q = _csc(p_rsl, theta, -1.0, -1.0, h0, h1)
        elif w == RLR:
            thr = _same_dir(tr, -y, pr, h0, ux, uy, math.atan2)
            t, p, q = _ccc(_ccc_p(c_rlr), h0 - thr, h0 - h1)
        else:
            thl = _same_dir(tl, y, pl, h0, ux, uy, math.atan2)
            t, p, q = _ccc(_ccc_p(c_lrl), thl - h0, h1 - h0)
        s = t + p + q
        best = s if s < best else best
    return best


@njit(**_INLINE)
def pair_shortest(x0, y0, h0, x1, y1, h1, r, allowed, bound):
    """:func:`pair_shortest_sc` for headings given as angles only."""
    return pair_shortest_sc(x0, y0, h0, math.cos(h0), math.sin(h0), x1, y1, h1, math.cos(h1),
                            math.sin(h1), r, allowed, bound)


@njit(**_OPTS)
def advance(x, y, h, k, s, r):
    """State after flying arc length ``s`` with curvature sign ``k`` from (x, y, h).

    Turns and straights share one formula: the chord is s sinc(turn / 2) long and points
    along the mean heading; exact, and accurate for arcs of any size down to zero.
    """
    turn = k * s / r
    half = 0.5 * abs(turn)
    chord = s if half == 0.0 else s * math.sin(half) / half
    mid = h + 0.5 * turn
    return x + chord * math.cos(mid), y + chord * math.sin(mid), h + turn


@njit(**_OPTS)
def costate(x0, y0, h0, w, t, p, q, r):
    """Gradient (lx, ly, lh) of the length of word ``w`` (segments t, p, q normalised) with
    respect to its end state.

    Lengthening segment i moves the end state rigidly with the state at the end of that
    segment, so the gradient solves lambda_xy . u_i + (k_i / r) lambda_h(e_i) = 1 at every
    segment end e_i, with lambda_h(e) = lambda_h(end) - lambda_xy x (end - e) (Pontryagin's
    costate). At both junctions the turn rate changes while H stays 1, so lambda_h vanishes
    there: lambda_xy is parallel to the chord c = e_2 - e_1 and H = 1 at e_1 scales it,
    lambda_xy = c / (c . u_1); for CSC words, the straight's unit direction. NaN where the
    chord is degenerate (an empty straight between tangent circles, a CCC middle arc of
    exactly pi: there the length has an infinite slope).

    For a CSC word this is closed: lambda_xy is the straight's direction h1 = h0 + k_0 t,
    and lambda_h(end) is lambda_xy x (end - e_1), the last arc's offset from the straight's
    line, k_2 r (1 - cos q).
    """
    if CURVATURE[w, 1] == 0.0:
        if not p > 1e-12:
            return math.nan, math.nan, math.nan
        h1 = h0 + CURVATURE[w, 0] * t
        return math.cos(h1), math.sin(h1), CURVATURE[w, 2] * r * (1.0 - math.cos(q))
    x1, y1, h1 = advance(x0, y0, h0, CURVATURE[w, 0], t * r, r)
    x2, y2, h2 = advance(x1, y1, h1, CURVATURE[w, 1], p * r, r)
    x3, y3, _ = advance(x2, y2, h2, CURVATURE[w, 2], q * r, r)
    cx = x2 - x1
    cy = y2 - y1
    dot = cx * math.cos(h1) + cy * math.sin(h1)
    if not abs(dot) > 1e-12 * r:
        return math.nan, math.nan, math.nan
    lx = cx / dot
    ly = cy / dot
    return lx, ly, lx * (y3 - y1) - ly * (x3 - x1)


# ---- array drivers: one loop over the pairs, for the NumPy-facing API ----
# q0 and q1 are (n, 3) or (1, 3), r is (n,) or (1,): an array of one row is used for every
# pair (broadcasting without a copy). Results go straight into the caller's arrays.

@njit(**_OPTS)
def _step(a):
    return 0 if a.shape[0] == 1 else 1


@njit(**_OPTS)
def tables(q0, q1, r, allowed, out, margins):
    """:func:`pair_words_sc` of every pair into out (n, 6, 3) and margins (n, 6)."""
    a, b, c = _step(q0), _step(q1), _step(r)
    n = out.shape[0]
    out4 = out.reshape((n, 1, NWORDS, 3))
    marg3 = margins.reshape((n, 1, NWORDS))
    flags = as_flags(allowed)
    for i in range(n):
        j, k = a * i, b * i
        h0, h1 = q0[j, 2], q1[k, 2]
        store_words(pair_words_sc(q0[j, 0], q0[j, 1], h0, math.cos(h0), math.sin(h0),
                                  q1[k, 0], q1[k, 1], h1, math.cos(h1), math.sin(h1),
                                  r[c * i], flags), out4, marg3, i, 0)


@njit(**_OPTS)
def shortest(q0, q1, r, allowed, out):
    """Shortest length over the allowed words of every pair into ``out`` (n,) (inf if none):
    :func:`pair_shortest` times the radius."""
    a, b, c = _step(q0), _step(q1), _step(r)
    bound = np.empty(NWORDS)
    for i in range(out.shape[0]):
        j, k = a * i, b * i
        ri = r[c * i]
        out[i] = pair_shortest(q0[j, 0], q0[j, 1], q0[j, 2], q1[k, 0], q1[k, 1], q1[k, 2], ri,
                               allowed, bound) * ri


@njit(**_OPTS)
def margins_many(q0, q1, r, out):
    """:func:`pair_margins_sc` of every pair into out (n, 6)."""
    a, b, c = _step(q0), _step(q1), _step(r)
    for i in range(out.shape[0]):
        j, k = a * i, b * i
        h0, h1 = q0[j, 2], q1[k, 2]
        m = pair_margins_sc(q0[j, 0], q0[j, 1], math.cos(h0), math.sin(h0), q1[k, 0],
                            q1[k, 1], math.cos(h1), math.sin(h1), r[c * i])
        for w in range(NWORDS):
            out[i, w] = m[w]


@njit(**_OPTS)
def mod2pi_many(x, out):
    """:func:`mod2pi` of every element of the flat array ``x`` into ``out``."""
    for i in range(x.shape[0]):
        out[i] = mod2pi(x[i])


@njit(**_OPTS)
def advance_many(x, y, h, k, s, r, ox, oy, oh):
    """:func:`advance` of every element of the (flat, equally long) arrays."""
    for i in range(x.shape[0]):
        ox[i], oy[i], oh[i] = advance(x[i], y[i], h[i], k[i], s[i], r[i])


@njit(**_OPTS)
def costate_many(q0, w, params, r, out):
    """:func:`costate` of every pair: q0 (n, 3), w (n,) int, params (n, 3), r (n,)."""
    for i in range(q0.shape[0]):
        out[i, 0], out[i, 1], out[i, 2] = costate(q0[i, 0], q0[i, 1], q0[i, 2], w[i],
                                                  params[i, 0], params[i, 1], params[i, 2],
                                                  r[i])
