"""The compiled kernel: every word of one pair of states, and the flight of one segment.

This is the one implementation of the geometry. The scalar functions (``pair_table``,
``advance``, ``costate``) are compiled by Numba and called per pair, either from the array
drivers below (which :mod:`dubtour.dubins` and :mod:`dubtour.motion` wrap for NumPy users) or
directly from the compiled touring solver (:mod:`dubtour.tour_exact`), which evaluates a few
hundred headings per problem and cannot afford a NumPy call for each.

Each word is solved in the normalised frame of Shkel & Lumelsky / Walker: the start is moved
to the origin, the line to the goal is the x axis and lengths are divided by the radius, so a
pair of states becomes (d, a, b), and each word has a closed form for its three normalised
segment lengths (t, p, q); the path length is r (t + p + q).

Numba compiles each function on its first call and caches the machine code on disk
(``cache=True``), so only the first run after an install pays for the compilation.
"""

from __future__ import annotations

import math

import numpy as np
from numba import njit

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
#: Curvature sign of each segment of each word (+1 left, 0 straight, -1 right).
CURVATURE = np.array([[1, 0, 1], [-1, 0, -1], [1, 0, -1], [-1, 0, 1], [-1, 1, -1], [1, -1, 1]],
                     dtype=np.float64)

_OPTS = {"cache": True, "nogil": True, "error_model": "numpy"}


@njit(**_OPTS)
def mod2pi(x: float) -> float:
    """``x`` wrapped into [0, 2 pi); a value within WRAP_SNAP below a full turn gives 0.

    The turns are counted on x + WRAP_SNAP, so a value a hair below a full turn gets one turn
    more and its (tiny negative) remainder is clamped to 0. NaN stays NaN.
    """
    out = x - math.floor((x + WRAP_SNAP) * _INV_TWO_PI) * TWO_PI
    if out < 0.0:
        out = 0.0
    return out


@njit(**_OPTS)
def _nan_row(tab, w):
    tab[w, 0] = tab[w, 1] = tab[w, 2] = math.nan


@njit(**_OPTS)
def _mixed(sign, p2, h0, h1, x, y, ux, uy, tab, w):
    """LSR (sign = +1) or RSL (sign = -1) from its p^2 into row ``w`` of ``tab``.

    In the frame, the straight's direction is atan2(y, x) + sign atan2(2, p) with
    (x, y) = (d + sign ds, -sign cs); the two angles are added as vectors, and the frame's
    rotation (ux, uy) too, so that it costs one atan2 (the slow call here), not three.
    """
    if p2 + EXIST_TOL < 0.0:  # the circles overlap: no common tangent of this kind
        _nan_row(tab, w)
        return
    pp = p2 if p2 > 0.0 else 0.0
    if pp < TANGENT_CLAMP:
        pp = 0.0
    p = math.sqrt(pp)
    fx = x * p - sign * 2.0 * y
    fy = y * p + sign * 2.0 * x
    theta = math.atan2(fx * uy + fy * ux, fx * ux - fy * uy)
    if sign > 0:
        tab[w, 0] = mod2pi(theta - h0)
        tab[w, 2] = mod2pi(theta - h1)
    else:
        tab[w, 0] = mod2pi(h0 - theta)
        tab[w, 2] = mod2pi(h1 - theta)
    tab[w, 1] = p


@njit(**_OPTS)
def _ccc(c, u, ab, tab, w):
    """RLR or LRL into row ``w`` of ``tab`` from the cosine ``c`` of its middle arc.

    ``u`` is the first turn before wrapping of the same-side CSC word (RSR for RLR, LSL for
    LRL: they share the angle), ``ab`` is h0 - h1 for RLR and h1 - h0 for LRL. The middle arc
    is the one longer than pi (Dubins: a shorter middle arc is never optimal), 2 pi - acos(c).
    """
    if abs(c) > 1.0 + EXIST_TOL:  # end circles more than four radii apart
        _nan_row(tab, w)
        return
    pc = min(max(c, -1.0), 1.0)
    if pc < TANGENT_CLAMP - 1.0:
        pc = -1.0  # a middle arc of exactly pi, not acos of a rounding error
    # 2 pi - acos lies in [pi, 2 pi]; a full turn (c = 1) is the empty arc
    p = 0.0 if pc >= 1.0 else TWO_PI - math.acos(pc)
    t = mod2pi(u + 0.5 * p)
    tab[w, 0] = t
    tab[w, 1] = p
    tab[w, 2] = mod2pi(ab - t + p)


@njit(**_OPTS)
def pair_table_sc(x0, y0, h0, c0, s0, x1, y1, h1, c1, s1, r, allowed, tab, margin):
    """Normalised (t, p, q) of the six words into ``tab`` (6, 3), NaN rows for absent words
    or words not ``allowed`` (6 booleans), and each word's existence margin into ``margin``
    (6,): >= 0 where it exists (inf for LSL and RSR, p^2 for LSR and RSL, 1 - |cos| of the
    middle arc for RLR and LRL; the kernel accepts down to -EXIST_TOL).

    ``c0, s0`` and ``c1, s1`` are the cosines and sines of the headings ``h0`` and ``h1``:
    a caller that keeps one end fixed (the touring solver) computes them once. The frame's
    angles a = h0 - th and b = h1 - th (th the direction to the goal) are never formed:
    their sines and cosines come from products, and every direction is found directly in
    the world, so no atan2 is spent on th.
    """
    dx = x1 - x0
    dy = y1 - y0
    dist = math.sqrt(dx * dx + dy * dy)
    if dist > 0.0:
        ux = dx / dist
        uy = dy / dist
    else:  # coincident positions: any frame will do, take th = 0
        ux = 1.0
        uy = 0.0
    d = dist / r
    ca = c0 * ux + s0 * uy
    sa = s0 * ux - c0 * uy
    cb = c1 * ux + s1 * uy
    sb = s1 * ux - c1 * uy
    cab = ca * cb + sa * sb
    d2 = d * d
    dm = sa - sb
    y = cb - ca
    # LSL and RSR: (d +- dm, +-y) joins the two left (right) circles, in radii; its length is
    # the straight, exact to rounding even where the circles coincide. Coincident circles
    # leave the direction to rounding noise: take the start heading (one arc, t = 0).
    tl = d + dm
    pl = math.sqrt(tl * tl + y * y)
    thl = h0 if pl < COINCIDE else math.atan2(tl * uy + y * ux, tl * ux - y * uy)
    tr = d - dm
    pr = math.sqrt(tr * tr + y * y)
    thr = h0 if pr < COINCIDE else math.atan2(tr * uy - y * ux, tr * ux + y * uy)
    u_l = thl - h0
    u_r = h0 - thr
    if allowed[LSL]:
        tab[LSL, 0] = mod2pi(u_l)
        tab[LSL, 1] = pl
        tab[LSL, 2] = mod2pi(h1 - thl)
    else:
        _nan_row(tab, LSL)
    if allowed[RSR]:
        tab[RSR, 0] = mod2pi(u_r)
        tab[RSR, 1] = pr
        tab[RSR, 2] = mod2pi(thr - h1)
    else:
        _nan_row(tab, RSR)
    ds = sa + sb
    cs = ca + cb
    y2 = 2.0 * d * ds
    mixed = d2 - 2.0 + 2.0 * cab
    margin[LSL] = margin[RSR] = math.inf
    margin[LSR] = mixed + y2
    margin[RSL] = mixed - y2
    if allowed[LSR]:
        _mixed(1.0, margin[LSR], h0, h1, d + ds, -cs, ux, uy, tab, LSR)
    else:
        _nan_row(tab, LSR)
    if allowed[RSL]:
        _mixed(-1.0, margin[RSL], h0, h1, d - ds, cs, ux, uy, tab, RSL)
    else:
        _nan_row(tab, RSL)
    ccc = 6.0 - d2 + 2.0 * cab
    x2 = 2.0 * d * dm
    c_rlr = (ccc + x2) * 0.125
    c_lrl = (ccc - x2) * 0.125
    margin[RLR] = 1.0 - abs(c_rlr)
    margin[LRL] = 1.0 - abs(c_lrl)
    if allowed[RLR]:
        _ccc(c_rlr, u_r, h0 - h1, tab, RLR)
    else:
        _nan_row(tab, RLR)
    if allowed[LRL]:
        _ccc(c_lrl, u_l, h1 - h0, tab, LRL)
    else:
        _nan_row(tab, LRL)


@njit(**_OPTS)
def pair_table(x0, y0, h0, x1, y1, h1, r, allowed, tab, margin):
    """:func:`pair_table_sc` for headings given as angles only."""
    pair_table_sc(x0, y0, h0, math.cos(h0), math.sin(h0), x1, y1, h1, math.cos(h1),
                  math.sin(h1), r, allowed, tab, margin)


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
    """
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

@njit(**_OPTS)
def tables(q0, q1, r, allowed, out, margins):
    """:func:`pair_table` of every pair: q0, q1 (n, 3), r (n,), allowed (6,); out (n, 6, 3),
    margins (n, 6)."""
    for i in range(q0.shape[0]):
        pair_table(q0[i, 0], q0[i, 1], q0[i, 2], q1[i, 0], q1[i, 1], q1[i, 2], r[i], allowed,
                   out[i], margins[i])


@njit(**_OPTS)
def shortest(q0, q1, r, allowed, out):
    """Shortest length over the allowed words of every pair into ``out`` (inf if none)."""
    tab = np.empty((NWORDS, 3))
    margin = np.empty(NWORDS)
    for i in range(q0.shape[0]):
        pair_table(q0[i, 0], q0[i, 1], q0[i, 2], q1[i, 0], q1[i, 1], q1[i, 2], r[i], allowed,
                   tab, margin)
        best = math.inf
        for w in range(NWORDS):
            s = tab[w, 0] + tab[w, 1] + tab[w, 2]
            if s < best:  # NaN never is
                best = s
        out[i] = best * r[i]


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
