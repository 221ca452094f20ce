"""Shortest Dubins paths: the vectorised kernel and the API built on it.

Everything is computed in the normalised frame of Shkel & Lumelsky / Walker: the start is moved
to the origin, the line to the goal is the x axis and lengths are divided by the radius, so a
pair of states becomes (d, alpha, beta). Each word then has a closed-form solution giving the
three normalised segment lengths (t, p, q); the path length is r (t + p + q).

The batch kernel :func:`segment_table` is the single source of truth: the scalar API, the
gradients, the touring solver and the CLI all call it.
"""

from __future__ import annotations

from typing import NamedTuple

import numpy as np

from .motion import TWO_PI, advance
from .validate import as_radius, as_states
from .words import CURVATURE, WORDS, WordsLike, word_mask

_INV_TWO_PI = 1.0 / TWO_PI

#: A segment within this many radians of a full turn is a zero segment (rounding of atan2).
WRAP_SNAP = 1e-10
#: Tolerance on the existence tests (p^2 >= 0 for LSR/RSL, |cos| <= 1 for CCC).
EXIST_TOL = 1e-10

#: Chunk size of the batch kernel: small enough that its temporaries stay in cache.
CHUNK = 4096


def mod2pi(x: np.ndarray) -> np.ndarray:
    """``x`` wrapped into [0, 2 pi), with values a rounding error below 2 pi sent to 0."""
    y = x - TWO_PI * np.floor(x * _INV_TWO_PI)
    y[y >= TWO_PI - WRAP_SNAP] = 0.0
    return y


class Frame(NamedTuple):
    """The normalised description of a batch of pairs, shared by all six word solvers."""

    d: np.ndarray
    a: np.ndarray
    b: np.ndarray
    sa: np.ndarray
    ca: np.ndarray
    sb: np.ndarray
    cb: np.ndarray
    cab: np.ndarray


def frame(q0: np.ndarray, q1: np.ndarray, radius) -> Frame:
    """Normalise pairs of states (arrays of shape (n, 3)) into a :class:`Frame`.

    Sines and cosines of alpha and beta come from those of the headings and of the direction
    to the goal, so the only transcendental calls are four sin/cos and one atan2 per pair.
    """
    dx = q1[:, 0] - q0[:, 0]
    dy = q1[:, 1] - q0[:, 1]
    dist = np.sqrt(dx * dx + dy * dy)
    phi = np.arctan2(dy, dx)
    safe = np.where(dist > 0.0, dist, 1.0)
    cphi = np.where(dist > 0.0, dx / safe, 1.0)
    sphi = dy / safe
    s0, c0 = np.sin(q0[:, 2]), np.cos(q0[:, 2])
    s1, c1 = np.sin(q1[:, 2]), np.cos(q1[:, 2])
    sa = s0 * cphi - c0 * sphi
    ca = c0 * cphi + s0 * sphi
    sb = s1 * cphi - c1 * sphi
    cb = c1 * cphi + s1 * sphi
    cab = ca * cb + sa * sb
    return Frame(dist / radius, q0[:, 2] - phi, q1[:, 2] - phi, sa, ca, sb, cb, cab)


def _csc_same(f: Frame, sign: float) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """LSL (sign = +1) or RSR (sign = -1)."""
    dm = sign * (f.sa - f.sb)
    p2 = 2.0 + f.d * f.d - 2.0 * f.cab + 2.0 * f.d * dm
    theta = np.arctan2(sign * (f.cb - f.ca), f.d + dm)
    p = np.sqrt(np.maximum(p2, 0.0))
    t = mod2pi(sign * (theta - f.a))
    q = mod2pi(sign * (f.b - theta))
    return t, p, q


def _csc_mixed(f: Frame, sign: float) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """LSR (sign = +1) or RSL (sign = -1); NaN where the two circles overlap."""
    ds = sign * (f.sa + f.sb)
    p2 = -2.0 + f.d * f.d + 2.0 * f.cab + 2.0 * f.d * ds
    p = np.sqrt(np.maximum(p2, 0.0))
    theta = np.arctan2(-sign * (f.ca + f.cb), f.d + ds) - np.arctan2(-2.0 * sign, p)
    t = mod2pi(sign * (theta - f.a))
    q = mod2pi(sign * (theta - f.b))
    p[p2 < -EXIST_TOL] = np.nan
    return t, p, q


def _ccc(f: Frame, sign: float) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """RLR (sign = +1) or LRL (sign = -1); NaN where the end circles are too far apart.

    The middle arc is the one longer than pi (Dubins' lemma: a shorter middle arc is never
    optimal), hence 2 pi - acos.
    """
    dm = sign * (f.sa - f.sb)
    c = (6.0 - f.d * f.d + 2.0 * f.cab + 2.0 * f.d * dm) * 0.125
    bad = np.abs(c) > 1.0 + EXIST_TOL
    p = mod2pi(TWO_PI - np.arccos(np.clip(c, -1.0, 1.0)))
    theta = np.arctan2(f.ca - f.cb, f.d - dm)
    t = mod2pi(sign * f.a - theta + 0.5 * p)
    q = mod2pi(sign * (f.a - f.b) - t + p)
    p[bad] = np.nan
    return t, p, q


_SOLVERS = (
    lambda f: _csc_same(f, 1.0),
    lambda f: _csc_same(f, -1.0),
    lambda f: _csc_mixed(f, 1.0),
    lambda f: _csc_mixed(f, -1.0),
    lambda f: _ccc(f, 1.0),
    lambda f: _ccc(f, -1.0),
)


def _table_chunk(f: Frame, mask: np.ndarray) -> np.ndarray:
    """Normalised (t, p, q) of every word, shape (n, 6, 3); NaN rows for absent words."""
    out = np.full((f.d.shape[0], len(WORDS), 3), np.nan)
    for i, solve in enumerate(_SOLVERS):
        if mask[i]:
            t, p, q = solve(f)
            out[:, i, 0] = t
            out[:, i, 1] = p
            out[:, i, 2] = q
    out[np.isnan(out).any(axis=2)] = np.nan
    return out


def _lengths_chunk(f: Frame, mask: np.ndarray, out: np.ndarray) -> None:
    """Shortest normalised length over the allowed words, written into ``out`` (inf if none)."""
    out.fill(np.inf)
    for i, solve in enumerate(_SOLVERS):
        if mask[i]:
            t, p, q = solve(f)
            t += p
            t += q
            np.fmin(out, t, out=out)


def _prepare(q0, q1, radius):
    q0 = as_states(q0, "start")
    q1 = as_states(q1, "goal")
    r = as_radius(radius)
    shape = np.broadcast_shapes(q0.shape[:-1], q1.shape[:-1], np.shape(r))
    a = np.broadcast_to(q0, shape + (3,)).reshape(-1, 3)
    b = np.broadcast_to(q1, shape + (3,)).reshape(-1, 3)
    rr = np.broadcast_to(np.asarray(r, dtype=float), shape).reshape(-1)
    return a, b, rr, shape


def segment_table(q0, q1, radius, words: WordsLike = "all") -> np.ndarray:
    """Normalised segment lengths (t, p, q) of every word for a batch of pairs.

    Returns an array of shape (..., 6, 3), words in :data:`dubtour.words.WORDS` order; a word that
    does not exist for a pair, or is not among ``words``, has a row of NaN. Multiply by the
    radius to get lengths.

    >>> table = segment_table([0, 0, 0], [4, 0, 0], 1.0)
    >>> table[0].round(6).tolist()  # LSL: straight ahead
    [0.0, 4.0, 0.0]
    """
    a, b, r, shape = _prepare(q0, q1, radius)
    mask = word_mask(words)
    out = np.empty((a.shape[0], len(WORDS), 3))
    for lo in range(0, a.shape[0], CHUNK):
        hi = lo + CHUNK
        out[lo:hi] = _table_chunk(frame(a[lo:hi], b[lo:hi], r[lo:hi]), mask)
    return out.reshape(shape + (len(WORDS), 3))


def candidate_lengths(q0, q1, radius, words: WordsLike = "all") -> np.ndarray:
    """Length of every word for a batch of pairs, shape (..., 6); ``inf`` where absent.

    >>> candidate_lengths([0, 0, 0], [4, 0, 0], 1.0).round(3).tolist()[:2]
    [4.0, 4.0]
    """
    table = segment_table(q0, q1, radius, words)
    total = table.sum(axis=-1) * _radius_like(radius, table.shape[:-2])[..., None]
    return np.where(np.isnan(total), np.inf, total)


def _radius_like(radius, shape) -> np.ndarray:
    return np.broadcast_to(np.asarray(radius, dtype=float), shape)


def shortest_length(q0, q1, radius, words: WordsLike = "all"):
    """Length of the shortest path from ``q0`` to ``q1`` over the allowed words.

    ``q0`` and ``q1`` are (x, y, heading) of shape (3,) or (N, 3) and broadcast against each
    other (and against ``radius``). Returns a float for one pair, an array for a batch, and
    ``inf`` where no allowed word exists.

    >>> round(shortest_length([0, 0, 0], [1, 1, np.pi / 2], 1.0), 6)  # a quarter circle
    1.570796
    >>> shortest_length([0, 0, 0], [[3, 0, 0], [0, 0, np.pi]], 1.0).round(6).tolist()
    [3.0, 7.330383]
    """
    a, b, r, shape = _prepare(q0, q1, radius)
    mask = word_mask(words)
    n = a.shape[0]
    out = np.empty(n)
    for lo in range(0, n, CHUNK):
        hi = min(lo + CHUNK, n)
        _lengths_chunk(frame(a[lo:hi], b[lo:hi], r[lo:hi]), mask, out[lo:hi])
    out *= r
    out = out.reshape(shape)
    return float(out) if out.ndim == 0 else out


def shortest_table(q0, q1, radius, words: WordsLike = "all"):
    """Best word index and its normalised (t, p, q) for a batch of pairs.

    Returns ``(index, params)`` of shapes (...,) and (..., 3); index is -1 (and params NaN)
    where no allowed word exists. Ties go to the first word in :data:`WORDS` order.
    """
    table = segment_table(q0, q1, radius, words)
    total = table.sum(axis=-1)
    total = np.where(np.isnan(total), np.inf, total)
    index = np.argmin(total, axis=-1)
    params = np.take_along_axis(table, index[..., None, None], axis=-2)[..., 0, :]
    none = ~np.isfinite(np.take_along_axis(total, index[..., None], axis=-1)[..., 0])
    index = np.where(none, -1, index)
    return index, params


def flight_states(q0: np.ndarray, index: np.ndarray, params: np.ndarray, radius):
    """States at the start and after each segment, shape (..., 4, 3), for words ``index``."""
    q0 = np.asarray(q0, dtype=float)
    r = np.asarray(radius, dtype=float)
    k = CURVATURE[np.maximum(index, 0)]
    states = [q0]
    x, y, h = q0[..., 0], q0[..., 1], q0[..., 2]
    for i in range(3):
        x, y, h = advance(x, y, h, k[..., i], params[..., i] * r, r)
        states.append(np.stack([x, y, h], axis=-1))
    return np.stack(states, axis=-2)


def costate(q0: np.ndarray, index: np.ndarray, params: np.ndarray, radius) -> np.ndarray:
    """Gradient of a word's length with respect to its end state, shape (..., 3).

    Lengthening segment i by ds moves the end state rigidly with the state at the end of that
    segment: by (u_i + w_i perp(p_end - e_i), w_i) ds, where e_i and u_i are that point and its
    direction and w_i = k_i / r. The length grows by ds for each segment, so the gradient lambda
    solves v_i . lambda = 1 for the three rows v_i (Pontryagin's costate at the end). NaN where the
    rows are dependent (e.g. the empty path).
    """
    states = flight_states(q0, index, params, radius)
    r = np.asarray(radius, dtype=float)
    k = CURVATURE[np.maximum(index, 0)]
    end = states[..., 3, :]
    rows = []
    for i in range(3):
        e = states[..., i + 1, :]
        w = k[..., i] / r
        rows.append(
            np.stack(
                [
                    np.cos(e[..., 2]) - w * (end[..., 1] - e[..., 1]),
                    np.sin(e[..., 2]) + w * (end[..., 0] - e[..., 0]),
                    w * np.ones_like(e[..., 0]),
                ],
                axis=-1,
            )
        )
    v1, v2, v3 = rows
    c23, c31, c12 = np.cross(v2, v3), np.cross(v3, v1), np.cross(v1, v2)
    det = np.sum(v1 * c23, axis=-1)
    ok = np.abs(det) * r > 1e-12  # det scales as 1 / r
    with np.errstate(divide="ignore", invalid="ignore"):
        lam = (c23 + c31 + c12) / det[..., None]
    return np.where(ok[..., None], lam, np.nan)


def shortest_length_gradient(q0, q1, radius, words: WordsLike = "all"):
    """Gradient of :func:`shortest_length` with respect to the start and to the goal.

    Returns ``(d_start, d_goal)``, each of shape (..., 3): the partial derivatives with respect
    to (x, y, heading). They are those of the shortest word, valid wherever that word is the
    unique shortest one and none of its segments is empty (elsewhere they are one-sided).
    Derived in :func:`costate`; the start gradient follows from invariance under translation
    and rotation.

    >>> g0, g1 = shortest_length_gradient([0, 0, 0], [5, 0, 0], 1.0)
    >>> (g1.round(6) + 0.0).tolist(), (g0.round(6) + 0.0).tolist()
    ([1.0, 0.0, 0.0], [-1.0, 0.0, 0.0])
    """
    a, b, r, shape = _prepare(q0, q1, radius)
    index, params = shortest_table(a, b, r, words)
    lam = costate(a, index, params, r)
    lam = np.where((index >= 0)[:, None], lam, np.nan)
    g1 = lam
    dx = b[:, 0] - a[:, 0]
    dy = b[:, 1] - a[:, 1]
    g0 = np.stack(
        [-lam[:, 0], -lam[:, 1], -lam[:, 2] + lam[:, 0] * dy - lam[:, 1] * dx], axis=-1
    )
    return g0.reshape(shape + (3,)), g1.reshape(shape + (3,))
