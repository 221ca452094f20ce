"""Shortest Dubins paths: the NumPy-facing API over the compiled kernel.

The geometry itself lives in one place, the compiled core's kernel
(``src/cpp/include/dubtour/kernel.hpp``, C++ built by ``pip install .``, one pair at a
time): the six words' closed forms in the normalised frame of Shkel & Lumelsky / Walker,
their existence margins, the flight of a segment and the costate. The functions here check
and broadcast their inputs, call one of the kernel's array drivers, which writes straight
into the output arrays (so memory does not grow with the batch beyond input and output), and
shape the answers: :func:`segment_table` (the truth behind the scalar API, the gradients, the
touring solver and the CLI) keeps every segment, :func:`shortest_length` only the shortest
sum, which the kernel finds without solving the words that cannot win.
"""

from __future__ import annotations

import numpy as np

from . import _core as kernel
from ._core import COINCIDE, EXIST_TOL, TANGENT_CLAMP, WRAP_SNAP
from .errors import InvalidStateError
from .motion import advance
from .validate import MAX_EXTENT, as_radius, as_states, as_workers, batch_extent, check_extent
from .words import CURVATURE, WORDS, WordsLike, word_mask

__all__ = ["COINCIDE", "EXIST_TOL", "TANGENT_CLAMP", "WRAP_SNAP", "candidate_lengths",
           "costate", "flight_states", "mod2pi", "segment_table", "shortest_length",
           "shortest_length_gradient", "shortest_table", "word_margins"]


def mod2pi(x: np.ndarray) -> np.ndarray:
    """``x`` wrapped into [0, 2 pi), with values a rounding error below 2 pi sent to 0."""
    x = np.asarray(x, dtype=float)
    flat = np.ascontiguousarray(x).reshape(-1)
    out = np.empty(flat.shape)
    kernel.mod2pi_many(flat, out)
    return out.reshape(x.shape)


def _prepare(q0, q1, radius):
    """Checked inputs as the kernel's drivers take them: states (n, 3) or (1, 3), radii (n,)
    or (1,), C-contiguous float64; a batch of one is used for every pair without a copy, any
    other broadcasting is materialised. Also the batch shape and its size n."""
    (q0, far0), (q1, far1) = _states(q0, "start"), _states(q1, "goal")
    r = np.asarray(as_radius(radius), dtype=float)
    try:
        shape = np.broadcast_shapes(q0.shape[:-1], q1.shape[:-1], r.shape)
    except ValueError:
        raise InvalidStateError(
            f"start, goal, radius: batches of shapes {q0.shape}, {q1.shape} and "
            f"{r.shape} do not broadcast against each other"
        ) from None
    if far0 is None or far1 is None or \
            max(far0, far1) > MAX_EXTENT * min(1.0, float(np.min(r, initial=np.inf))):
        check_extent(r[..., None], "start, goal", q0[..., :2], q1[..., :2])
    n = int(np.prod(shape, dtype=np.int64))
    return (_rows(q0, shape, n, (3,)), _rows(q1, shape, n, (3,)), _rows(r, shape, n, ()),
            shape, n)


def _states(value, name: str) -> tuple[np.ndarray, float | None]:
    """Checked states and, for a large batch checked by the core in one pass, its largest
    |x| or |y| (None otherwise: the extent is then checked by NumPy)."""
    if isinstance(value, np.ndarray):
        far = batch_extent(value)
        if far is not None:
            return value, far
    return as_states(value, name), None


def _rows(a: np.ndarray, shape: tuple, n: int, tail: tuple) -> np.ndarray:
    """``a`` (batch shape broadcastable to ``shape``) as (n, *tail) or, if it holds one batch
    entry, (1, *tail); C-contiguous float64."""
    if a.size == int(np.prod(tail, dtype=np.int64)):
        return np.ascontiguousarray(a.reshape((1,) + tail))
    if a.shape[:a.ndim - len(tail)] != shape:
        a = np.broadcast_to(a, shape + tail)
    return np.ascontiguousarray(a).reshape((n,) + tail)


def segment_table(q0, q1, radius, words: WordsLike = "all") -> np.ndarray:
    """Normalised segment lengths (t, p, q) of every word for a batch of pairs.

    Returns an array of shape (..., 6, 3), words in :data:`dubtour.words.WORDS` order; a word that
    does not exist for a pair, or is not among ``words``, has a row of NaN. Multiply by the
    radius to get lengths.

    >>> table = segment_table([0, 0, 0], [4, 0, 0], 1.0)
    >>> table[0].round(6).tolist()  # LSL: straight ahead
    [0.0, 4.0, 0.0]
    """
    a, b, r, shape, n = _prepare(q0, q1, radius)
    out = np.empty((n, len(WORDS), 3))
    kernel.tables(a, b, r, word_mask(words), out, np.empty((n, len(WORDS))))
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


def shortest_length(q0, q1, radius, words: WordsLike = "all", *, workers: int | None = None):
    """Length of the shortest path from ``q0`` to ``q1`` over the allowed words.

    ``q0`` and ``q1`` are (x, y, heading) of shape (3,) or (N, 3) and broadcast against each
    other (and against ``radius``). Returns a float for one pair, an array for a batch, and
    ``inf`` where no allowed word exists. A large batch is split between ``workers`` threads
    (None: every core; batches under 32,768 pairs use one).

    >>> round(shortest_length([0, 0, 0], [1, 1, np.pi / 2], 1.0), 6)  # a quarter circle
    1.570796
    >>> shortest_length([0, 0, 0], [[3, 0, 0], [0, 0, np.pi]], 1.0).round(6).tolist()
    [3.0, 7.330383]
    """
    a, b, r, shape, n = _prepare(q0, q1, radius)
    out = np.empty(n)
    kernel.shortest(a, b, r, word_mask(words), out, as_workers(workers))
    out = out.reshape(shape)
    return float(out) if out.ndim == 0 else out


def shortest_table(q0, q1, radius, words: WordsLike = "all"):
    """Best word index and its normalised (t, p, q) for a batch of pairs.

    Returns ``(index, params)`` of shapes (...,) and (..., 3); index is -1 (and params NaN)
    where no allowed word exists. Ties go to the first word in :data:`WORDS` order.

    >>> index, params = shortest_table([0, 0, 0], [4, 0, 0], 1.0)
    >>> WORDS[int(index)], params.tolist()
    ('LSL', [0.0, 4.0, 0.0])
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

    ``q0`` (..., 3), ``index`` (...) (-1, no word, is taken as word 0), ``params`` (..., 3)
    and ``radius`` broadcast against each other. Derived in the kernel's ``costate``:
    lengthening segment i by ds moves the end state rigidly with the state at the end of that
    segment, so the gradient lambda solves H_i = lambda_xy . u_i + w_i lambda_theta(e_i) = 1 at
    the end e_i of every segment (u_i its direction, w_i = k_i / r), where
    lambda_theta(p) = lambda_theta(end) - lambda_xy x (p_end - p) (Pontryagin's costate). At
    both junctions the turn rate changes and H stays 1, so lambda_theta vanishes there:
    lambda_xy is parallel to the chord c = e_2 - e_1 between the junctions, and H = 1 at e_1
    scales it, lambda_xy = c / (c . u_1). For CSC words that is the straight's unit direction.
    NaN where the chord is degenerate (an empty straight between tangent circles, or a CCC
    middle arc of exactly pi: there the length has an infinite slope).
    """
    q0 = np.asarray(q0, dtype=float)
    index = np.asarray(index)
    params = np.asarray(params, dtype=float)
    r = np.asarray(radius, dtype=float)
    shape = np.broadcast_shapes(q0.shape[:-1], index.shape, params.shape[:-1], r.shape)
    n = int(np.prod(shape, dtype=np.int64))

    def flat(a, tail, dtype=float):
        return np.ascontiguousarray(np.broadcast_to(a, shape + tail), dtype=dtype).reshape(
            (n,) + tail)

    out = np.empty((n, 3))
    kernel.costate_many(flat(q0, (3,)), flat(np.maximum(index, 0), (), np.int64),
                        flat(params, (3,)), flat(r, ()), out)
    return out.reshape(shape + (3,))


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
    a, b, r, shape, n = _prepare(q0, q1, radius)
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


def word_margins(q0, q1, radius) -> np.ndarray:
    """How far inside its existence region every word is, shape (..., 6); >= 0 where it exists.

    LSL and RSR always exist (``inf``); LSR and RSL exist where p^2 >= 0 (their circles do
    not overlap), RLR and LRL where the cosine of the middle arc is in [-1, 1] (end circles at
    most four radii apart). The values are the kernel's own intermediates, without its rounding
    tolerance: the touring solver uses them to locate where a word appears.

    >>> word_margins([0, 0, 0], [10, 0, 0], 1.0)[[0, 2, 4]].round(3).tolist()
    [inf, 100.0, -10.5]
    """
    a, b, r, shape, n = _prepare(q0, q1, radius)
    out = np.empty((n, len(WORDS)))
    kernel.margins_many(a, b, r, out)
    return out.reshape(shape + (len(WORDS),))
