"""Shortest Dubins paths: the vectorised kernel and the API built on it.

Everything is computed in the normalised frame of Shkel & Lumelsky / Walker: the start is moved
to the origin, the line to the goal is the x axis and lengths are divided by the radius, so a
pair of states becomes (d, alpha, beta). Each word then has a closed-form solution giving the
three normalised segment lengths (t, p, q); the path length is r (t + p + q).

The word formulas live in one place, the solvers below, and both batch entry points run them:
:func:`segment_table` (the truth behind the scalar API, the gradients, the touring solver and
the CLI) keeps every segment, :func:`shortest_length` keeps only the shortest sum. The kernel
works on chunks of :data:`CHUNK` pairs in work arrays allocated once per call, so its memory
does not grow with the batch; ``docs/benchmarks.md`` records what each choice bought.
"""

from __future__ import annotations

from typing import NamedTuple

import numpy as np

from .errors import InvalidStateError
from .motion import TWO_PI, advance
from .validate import as_radius, as_states
from .words import CURVATURE, WORDS, WordsLike, word_mask

_INV_TWO_PI = 1.0 / TWO_PI

#: A segment within this many radians of a full turn is a zero segment (rounding of atan2).
WRAP_SNAP = 1e-10
#: Tolerance on the existence tests (p^2 >= 0 for LSR/RSL, |cos| <= 1 for CCC).
EXIST_TOL = 1e-10
#: Same-side turning circles closer than this many radii coincide: the path is one arc.
COINCIDE = 1e-10
#: Below this p^2 (LSR/RSL), or this close to -1 for the cosine of a CCC middle arc, the
#: straight is empty (the middle arc exactly pi); see _csc_mixed.
TANGENT_CLAMP = 1e-11

#: Chunk size of the batch kernel: large enough to amortise the cost of a NumPy call (about
#: 0.3 us, some 200 calls a chunk), small enough that its 23 work arrays stay near the L2
#: cache; the best of 4096 to 32768 measured in docs/benchmarks.md.
CHUNK = 16384

_LSL, _RSR, _LSR, _RSL, _RLR, _LRL = range(6)
_CCC_MAX = 1.0 + EXIST_TOL  # a CCC word exists where |cos of its middle arc| <= this


def _const(x: float) -> np.ndarray:
    a = np.array(x)
    a.flags.writeable = False
    return a


# Numbers as 0-d arrays: NumPy converts a Python float on every call (~0.1 us, and the kernel
# makes ~100 such calls a chunk).
_0, _HALF, _1, _M1, _2, _M2, _6, _EIGHTH = map(_const, (0.0, 0.5, 1.0, -1.0, 2.0, -2.0, 6.0, 0.125))
_TAU, _INV_TAU, _SNAP, _TOL, _HUGE = map(_const, (TWO_PI, _INV_TWO_PI, WRAP_SNAP, EXIST_TOL, 1e300))


def _wrap(x: np.ndarray, tmp: np.ndarray, out: np.ndarray, low=_0) -> np.ndarray:
    """:func:`mod2pi` of ``x`` into ``out`` (which may be ``x``), with the scratch ``tmp``.

    Counting the turns of x + WRAP_SNAP instead of x does the snap with a clamp instead of a
    masked store: a value within WRAP_SNAP below a full turn gets one turn more, its
    remainder falls in [-WRAP_SNAP, 0) and the clamp sends it to 0. Every other value gets the
    same turn count, hence the same bits, as x - 2 pi floor(x / 2 pi), except that nothing
    comes out negative (x / 2 pi of a tiny negative x rounds to -0, whose floor is -0). It
    costs what the masked store did; its use is that the clamp can carry a mark: a ``low``
    of NaN (instead of 0) marks an absent word on the way.
    """
    np.add(x, _SNAP, tmp)
    np.multiply(tmp, _INV_TAU, tmp)
    np.floor(tmp, tmp)
    np.multiply(tmp, _TAU, tmp)
    np.subtract(x, tmp, out)
    return np.maximum(out, low, out=out)


def mod2pi(x: np.ndarray) -> np.ndarray:
    """``x`` wrapped into [0, 2 pi), with values a rounding error below 2 pi sent to 0."""
    x = np.asarray(x, dtype=float)
    return _wrap(x, np.empty_like(x), np.empty_like(x))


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


class _Work:
    """The kernel's work arrays for one chunk: the frame, the shared intermediates, scratch.

    Allocated once per call and reused for every chunk (:meth:`head` gives views for a
    shorter last chunk), so the kernel's memory is a constant number of chunks. Arrays that
    go through the same steps are the two rows of one block (alpha and beta, the two turns
    of a CSC word, ...), so each step is one NumPy call, not two: the kernel is ~200 calls a
    chunk, and on a single pair their fixed cost is all there is. A CCC word is solved on the
    pairs where it exists, in the first k entries of the ``*_s`` arrays.
    """

    _FIELDS = ("d", "cab", "ab", "x2", "y2", "p", "two")
    _BLOCKS = {  # name: (first row, second row)
        "angles": ("a", "b"), "sines": ("sa", "sb"), "cosines": ("ca", "cb"),
        "left": ("u_l", "v_l"),  # LSL's t and q before wrapping
        "right": ("u_r", "v_r"),  # RSR's
        "turns": ("t", "q"),  # a CSC word's t and q
        "scratch": ("tmp", "p2"),
        "straights": ("pl", "pr"),  # LSL's and RSR's straights, from the centre distance
        "low": ("zero", "absent"),  # clamps of the wraps of t and q
    }

    def __init__(self, n: int, arrays: dict[str, np.ndarray] | None = None) -> None:
        self.n = n
        if arrays is None:
            arrays = {name: np.empty(n) for name in self._FIELDS}
            arrays["two"].fill(2.0)  # atan2 is twice as fast on two arrays as on a number
            for name, rows in self._BLOCKS.items():
                block = arrays[name] = np.empty((2, n))
                arrays.update(zip(rows, block, strict=True))
            arrays["zero"].fill(0.0)
            # _share writes its sums in the place of the sines and cosines it used up, and a
            # CCC word runs in the arrays the CSC words no longer need: fewer arrays, so a
            # larger chunk stays in cache
            arrays.update(ds=arrays["sa"], cs=arrays["ca"], same=arrays["sb"],
                          mixed=arrays["cb"], ccc=arrays["cab"])
            arrays.update(c=arrays["p2"], c_s=arrays["same"], u_s=arrays["mixed"],
                          ab_s=arrays["ds"], t_s=arrays["t"], p_s=arrays["p"], q_s=arrays["q"])
        self.__dict__.update(arrays)
        self._arrays = arrays

    def head(self, k: int) -> _Work:
        """The same arrays cut to their first ``k`` entries."""
        if k == self.n:
            return self
        return _Work(k, {name: arr[..., :k] for name, arr in self._arrays.items()})

    def frame(self) -> Frame:
        return Frame(self.d, self.a, self.b, self.sa, self.ca, self.sb, self.cb, self.cab)


def _sincos(theta: np.ndarray, s: np.ndarray, c: np.ndarray, tmp: np.ndarray) -> None:
    """sin and cos of ``theta`` into ``s`` and ``c``, through t = tan(theta / 2).

    NumPy's float64 tan is SIMD-vectorised and its sin and cos are not (1.4 against 2 x 9 ns a
    value here). sin = 2t / (1 + t^2) and cos = (1 - t^2) / (1 + t^2) stay within 3 ulp of
    them for every heading, including theta = pi, where t is about 1e16 and t^2 does not
    overflow.
    """
    np.multiply(theta, _HALF, tmp)
    np.tan(tmp, tmp)
    np.multiply(tmp, tmp, c)
    np.add(tmp, tmp, s)
    np.add(c, _1, tmp)
    np.divide(s, tmp, s)
    np.subtract(_1, c, c)
    np.divide(c, tmp, c)


def _frame(q0: np.ndarray, q1: np.ndarray, radius, w: _Work) -> None:
    """:func:`frame` into the work arrays ``w``."""
    dx, dy, a, b = w.d, w.tmp, w.a, w.b  # dy in the scratch, free until the sines are done
    np.subtract(q1[:, 0], q0[:, 0], dx)
    np.subtract(q1[:, 1], q0[:, 1], dy)
    np.arctan2(dy, dx, a)  # the direction to the goal (0 if the positions coincide)
    np.subtract(q1[:, 2], a, b)
    np.subtract(q0[:, 2], a, a)
    d = np.multiply(dx, dx, dx)
    np.multiply(dy, dy, dy)
    np.add(d, dy, d)
    np.sqrt(d, d)
    _sincos(w.angles, w.sines, w.cosines, w.scratch)
    if not d.all():
        # Coincident positions: there p^2 is a difference of terms near 2, and whether the
        # empty path comes out as 0 or as a full turn (a known weakness, pinned by the tests)
        # hangs on sa^2 + ca^2 rounding to 1. NumPy's sin and cos do so more often than the
        # tan form, so these rare pairs keep them and the results they always had.
        z = np.flatnonzero(d == 0.0)
        for angle, s, c in ((a, w.sa, w.ca), (b, w.sb, w.cb)):
            s[z] = np.sin(angle[z])
            c[z] = np.cos(angle[z])
    np.divide(d, radius, d)
    np.multiply(w.ca, w.cb, w.cab)
    np.multiply(w.sa, w.sb, w.tmp)
    np.add(w.cab, w.tmp, w.cab)


def frame(q0: np.ndarray, q1: np.ndarray, radius) -> Frame:
    """Normalise pairs of states (arrays of shape (n, 3)) into a :class:`Frame`.

    The only transcendental calls are one atan2 (the direction to the goal) and two tan (for
    the sines and cosines of alpha and beta, see :func:`_sincos`) per pair, and sin and cos
    where the two positions coincide.
    """
    w = _Work(q0.shape[0])
    _frame(q0, q1, radius, w)
    return w.frame()


def _hypot(x: np.ndarray, y: np.ndarray, out: np.ndarray, tmp: np.ndarray) -> None:
    """sqrt(x^2 + y^2) into ``out`` (np.hypot is ten times slower here)."""
    np.multiply(x, x, out)
    np.multiply(y, y, tmp)
    np.add(out, tmp, out)
    np.sqrt(out, out)


def _coincide(p: np.ndarray, theta: np.ndarray, a: np.ndarray) -> None:
    """Where two same-side circles coincide (their distance ``p`` < COINCIDE radii) the
    direction ``theta`` between them is rounding noise: take the start heading instead, so
    that the path is the one arc from the start heading to the goal heading (t = 0)."""
    same = p < COINCIDE
    if same.any():
        np.copyto(theta, a, where=same)


def _share(w: _Work, mask: np.ndarray) -> None:
    """The intermediates several words share, for the words in ``mask``.

    LSL, RSR, RLR and LRL use 2 d (sa - sb) (``x2``); LSR and RSL use 2 d (sa + sb) (``y2``).
    The CCC words reuse the angle of the same-side CSC word: RLR's atan2 is RSR's and LRL's is
    minus LSL's (atan2 is odd in y), so RLR's first turn continues RSR's t before wrapping
    (``u_r``) and LRL's continues LSL's (``u_l``).
    """
    left = mask[_LSL] or mask[_LRL]
    right = mask[_RSR] or mask[_RLR]
    d2, cab2, d_2 = w.t, w.p, w.q  # free until the words run
    np.multiply(w.d, w.d, d2)
    np.multiply(w.cab, _2, cab2)
    np.multiply(w.d, _2, d_2)
    if left or right:
        dm = w.tmp
        np.subtract(w.sa, w.sb, dm)
        np.multiply(d_2, dm, w.x2)
        theta_l, theta_r = w.v_l, w.v_r  # the angles of LSL and RSR, until v_l and v_r
        if left:
            np.add(w.d, dm, theta_l)
        if right:
            np.subtract(w.d, dm, theta_r)
        y = w.p2
        np.subtract(w.cb, w.ca, y)
        # (theta_l or theta_r, +-y) joins the two left (right) turning circles, in radii: its
        # length is LSL's (RSR's) straight, exact to rounding even where the circles coincide
        # (the p^2 formula leaves sqrt(rounding) ~ 1e-8 there).
        if left:
            _hypot(theta_l, y, w.pl, w.tmp)
        if right:
            _hypot(theta_r, y, w.pr, w.tmp)
        if left:
            np.arctan2(y, theta_l, theta_l)
            _coincide(w.pl, theta_l, w.a)
            np.subtract(theta_l, w.a, w.u_l)
            np.subtract(w.b, theta_l, w.v_l)
        if right:
            np.negative(y, y)
            np.arctan2(y, theta_r, theta_r)
            _coincide(w.pr, theta_r, w.a)
            np.subtract(w.a, theta_r, w.u_r)
            np.subtract(theta_r, w.b, w.v_r)
    # from here on sa, ca, sb, cb and cab make way for ds, cs, same, mixed and ccc (see _Work)
    if mask[_LSR] or mask[_RSL]:
        np.add(w.sa, w.sb, w.ds)
        np.multiply(d_2, w.ds, w.y2)
        np.add(w.ca, w.cb, w.cs)
    if mask[_LSR] or mask[_RSL]:
        np.add(d2, _M2, w.mixed)
        np.add(w.mixed, cab2, w.mixed)
    if mask[_RLR] or mask[_LRL]:
        np.subtract(_6, d2, w.ccc)
        np.add(w.ccc, cab2, w.ccc)
        np.subtract(w.a, w.b, w.ab)


def _csc_same(w: _Work, sign: float) -> None:
    """LSL (sign = +1) or RSR (sign = -1) into w.t, w.p, w.q; p joins the turning circles."""
    np.copyto(w.p, w.pl if sign > 0 else w.pr)
    _wrap(w.left if sign > 0 else w.right, w.scratch, w.turns)


def _csc_mixed(w: _Work, sign: float) -> None:
    """LSR (sign = +1) or RSL (sign = -1) into w.t, w.p, w.q; NaN where the circles overlap."""
    p2, tmp, t, p, q = w.p2, w.tmp, w.t, w.p, w.q
    if sign > 0:
        np.add(w.mixed, w.y2, p2)
        np.negative(w.cs, tmp)
        np.add(w.d, w.ds, q)
    else:
        np.subtract(w.mixed, w.y2, p2)
        np.subtract(w.d, w.ds, q)
    np.maximum(p2, _0, out=p)
    # Near tangency the straight is sqrt(p^2), and a rounding error e in p^2 moves it by
    # e / (2 p), while an empty straight misses the goal by only ~p^2 / 4 radii: below
    # TANGENT_CLAMP the straight is empty, and the path closes to ~3e-12 r either way.
    np.copyto(p, _0, where=p < TANGENT_CLAMP)
    np.sqrt(p, p)
    # Absent where p^2 < -EXIST_TOL, i.e. where p^2 + EXIST_TOL < 0 (a rounded sum of two
    # doubles has the sign of the exact sum, so the test is the same): there
    # sqrt(min(p^2 + EXIST_TOL, 0)) is NaN, elsewhere 0, and it becomes the clamp of q's
    # wrap. This marks the word without a masked store, and after the atan2 calls, which
    # are slow on NaN.
    absent = w.absent
    np.add(p2, _TOL, absent)
    np.minimum(absent, _0, out=absent)
    np.sqrt(absent, absent)
    np.arctan2(tmp if sign > 0 else w.cs, q, t)
    np.arctan2(w.two, p, q)  # atan2(-2 sign, p) = -sign atan2(2, p): atan2 is odd in y
    if sign > 0:
        np.add(t, q, t)  # theta
        np.subtract(t, w.b, q)
        np.subtract(t, w.a, t)
    else:
        np.subtract(t, q, t)
        np.subtract(w.b, t, q)
        np.subtract(w.a, t, t)
    _wrap(w.turns, w.scratch, w.turns, w.low)


def _ccc_cos(w: _Work, sign: float, out: np.ndarray) -> np.ndarray:
    """cos of the middle arc of RLR (sign = +1) or LRL (sign = -1) into ``out``.

    The word exists where |cos| <= 1 + EXIST_TOL: where its end circles are at most four
    radii apart.
    """
    if sign > 0:
        np.add(w.ccc, w.x2, out)
    else:
        np.subtract(w.ccc, w.x2, out)
    return np.multiply(out, _EIGHTH, out)


def _ccc(c, u, ab, t, p, q, tmp) -> None:
    """RLR or LRL into t, p, q, for pairs where the word exists.

    ``c`` is :func:`_ccc_cos`, ``u`` the t before wrapping of the same-side CSC word (RSR for
    RLR, LSL for LRL; see :func:`_share`) and ``ab`` is a - b for RLR, b - a for LRL. The
    middle arc is the one longer than pi (Dubins' lemma: a shorter middle arc is never
    optimal), hence 2 pi - acos.
    """
    np.minimum(c, _1, out=p)
    np.maximum(p, _M1, out=p)
    # As for LSR/RSL near tangency: a middle arc of exactly pi (end circles four radii apart)
    # rather than acos of a rounding error away from -1.
    np.copyto(p, _M1, where=p < TANGENT_CLAMP - 1.0)
    # mod2pi of 2 pi - acos, in [pi, 2 pi]: itself, except 2 pi (acos = 0: c = 1 after the
    # clip) snaps to 0, since below that acos >= 1.5e-8 > WRAP_SNAP. min(., 1e300 (1 - c))
    # does just that.
    np.subtract(_1, p, t)
    np.multiply(t, _HUGE, t)
    np.arccos(p, tmp)
    np.subtract(_TAU, tmp, p)
    np.minimum(p, t, out=p)
    np.multiply(p, _HALF, t)
    np.add(u, t, t)
    _wrap(t, tmp, t)
    np.subtract(ab, t, q)
    np.add(q, p, q)
    _wrap(q, tmp, q)


def _ccc_where(w: _Work, sign: float):
    """Indices where RLR (sign = +1) or LRL exists, and its (t, p, q) there.

    Solving only there is exact: elsewhere the word is absent, which neither the table nor the
    minimum keeps. Far apart pairs (d > 6) never have one, so this skips most of the work.
    """
    c = _ccc_cos(w, sign, w.c)
    np.abs(c, w.tmp)
    idx = np.flatnonzero(w.tmp <= _CCC_MAX)
    k = idx.shape[0]
    c_s, u_s, ab_s = w.c_s[:k], w.u_s[:k], w.ab_s[:k]
    c.take(idx, out=c_s)
    (w.u_r if sign > 0 else w.u_l).take(idx, out=u_s)
    w.ab.take(idx, out=ab_s)
    if sign < 0:
        np.negative(ab_s, ab_s)
    t, p, q = w.t_s[:k], w.p_s[:k], w.q_s[:k]
    _ccc(c_s, u_s, ab_s, t, p, q, w.tmp[:k])
    return idx, t, p, q


_CSC = ((_LSL, 1.0, _csc_same), (_RSR, -1.0, _csc_same),
        (_LSR, 1.0, _csc_mixed), (_RSL, -1.0, _csc_mixed))  # fmt: skip
_CCC = ((_RLR, 1.0), (_LRL, -1.0))


def _table_chunk(w: _Work, mask: np.ndarray, out: np.ndarray) -> None:
    """Normalised (t, p, q) of every word into ``out``, shape (6, 3, n), word-major so that
    every store is contiguous; NaN rows for absent words."""
    _share(w, mask)
    for i, sign, solve in _CSC:
        if not mask[i]:
            out[i].fill(np.nan)
            continue
        solve(w, sign)
        out[i, 0] = w.t
        out[i, 1] = w.p
        out[i, 2] = w.q
        if solve is _csc_mixed:
            # an absent LSR/RSL has q = NaN (see _csc_mixed): q - q carries it to t and p
            np.subtract(w.q, w.q, w.tmp)
            out[i, 0] += w.tmp
            out[i, 1] += w.tmp
    for i, sign in _CCC:
        out[i].fill(np.nan)
        if mask[i]:
            idx, t, p, q = _ccc_where(w, sign)
            out[i, 0, idx] = t
            out[i, 1, idx] = p
            out[i, 2, idx] = q


def _lengths_chunk(w: _Work, mask: np.ndarray, out: np.ndarray) -> None:
    """Shortest normalised length over the allowed words into ``out`` (inf if none)."""
    out.fill(np.inf)
    _share(w, mask)
    t, p, q = w.t, w.p, w.q
    for i, sign, solve in _CSC:
        if mask[i]:
            solve(w, sign)
            np.add(t, p, t)
            np.add(t, q, t)
            np.fmin(out, t, out)
    for i, sign in _CCC:
        if mask[i]:
            idx, t, p, q = _ccc_where(w, sign)
            np.add(t, p, t)
            np.add(t, q, t)
            best = out.take(idx, out=p)
            np.fmin(best, t, best)
            out[idx] = best


def _prepare(q0, q1, radius):
    q0 = as_states(q0, "start")
    q1 = as_states(q1, "goal")
    r = as_radius(radius)
    try:
        shape = np.broadcast_shapes(q0.shape[:-1], q1.shape[:-1], np.shape(r))
    except ValueError:
        raise InvalidStateError(
            f"start, goal, radius: batches of shapes {q0.shape}, {q1.shape} and "
            f"{np.shape(r)} do not broadcast against each other"
        ) from None
    a = np.broadcast_to(q0, shape + (3,)).reshape(-1, 3)
    b = np.broadcast_to(q1, shape + (3,)).reshape(-1, 3)
    rr = np.broadcast_to(np.asarray(r, dtype=float), shape).reshape(-1)
    return a, b, rr, shape


def _chunks(a: np.ndarray, b: np.ndarray, r: np.ndarray):
    """(lo, hi, work) for each chunk, with the chunk's frame computed in ``work``.

    Callers run it under ``np.errstate(invalid="ignore")``: the kernel marks absent words
    with the NaN of sqrt(-1).
    """
    n = a.shape[0]
    work = _Work(min(n, CHUNK))
    for lo in range(0, n, CHUNK):
        hi = min(lo + CHUNK, n)
        w = work.head(hi - lo)
        _frame(a[lo:hi], b[lo:hi], r[lo:hi], w)
        yield lo, hi, w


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
    n = a.shape[0]
    out = np.empty((n, len(WORDS), 3))
    buf = np.empty((len(WORDS), 3, min(n, CHUNK)))
    with np.errstate(invalid="ignore"):
        for lo, hi, w in _chunks(a, b, r):
            chunk = buf[:, :, : hi - lo]
            _table_chunk(w, mask, chunk)
            out[lo:hi] = chunk.transpose(2, 0, 1)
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
    out = np.empty(a.shape[0])
    with np.errstate(invalid="ignore"):
        for lo, hi, w in _chunks(a, b, r):
            _lengths_chunk(w, mask, out[lo:hi])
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
    r = np.asarray(radius, dtype=float)
    k = CURVATURE[np.maximum(index, 0)]
    x0, y0, h0 = q0[..., 0], q0[..., 1], q0[..., 2]
    x1, y1, h1 = advance(x0, y0, h0, k[..., 0], params[..., 0] * r, r)
    x2, y2, h2 = advance(x1, y1, h1, k[..., 1], params[..., 1] * r, r)
    x3, y3, _ = advance(x2, y2, h2, k[..., 2], params[..., 2] * r, r)
    cx = x2 - x1
    cy = y2 - y1
    dot = cx * np.cos(h1) + cy * np.sin(h1)
    ok = np.abs(dot) > 1e-12 * r
    with np.errstate(divide="ignore", invalid="ignore"):
        lx = np.where(ok, cx / dot, np.nan)
        ly = np.where(ok, cy / dot, np.nan)
    lt = lx * (y3 - y1) - ly * (x3 - x1)
    return np.stack([lx, ly, lt], axis=-1)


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


def word_margins(q0, q1, radius) -> np.ndarray:
    """How far inside its existence region every word is, shape (..., 6); >= 0 where it exists.

    LSL and RSR always exist (``inf``); LSR and RSL exist where p^2 >= 0 (their circles do
    not overlap), RLR and LRL where the cosine of the middle arc is in [-1, 1] (end circles at
    most four radii apart). The values are the kernel's own intermediates, without its rounding
    tolerance: the touring solver uses them to locate where a word appears.

    >>> word_margins([0, 0, 0], [10, 0, 0], 1.0)[[0, 2, 4]].round(3).tolist()
    [inf, 100.0, -10.5]
    """
    a, b, r, shape = _prepare(q0, q1, radius)
    n = a.shape[0]
    out = np.full((n, len(WORDS)), np.inf)
    mask = np.ones(len(WORDS), dtype=bool)
    for lo, hi, w in _chunks(a, b, r):
        _share(w, mask)
        out[lo:hi, _LSR] = w.mixed + w.y2
        out[lo:hi, _RSL] = w.mixed - w.y2
        for i, sign in _CCC:
            out[lo:hi, i] = 1.0 - np.abs(_ccc_cos(w, sign, w.c))
    return out.reshape(shape + (len(WORDS),))
