"""Neighbourhoods: targets seen from within sensor range (the Dubins TSP with neighbourhoods).

A target with ``within = delta > 0`` is a disk: the tour must pass at some state (x, y, h) with
(x, y) on or inside the disk of radius delta round the target, h in the target's heading
freedom. This module chooses those *pass states* for a fixed order; :func:`dubtour.solve_mission`
calls it whenever a target has ``within > 0`` and then flies the legs between the passes.

Why the boundary suffices (with two exceptions). Any path that enters a disk from outside
first touches it on its boundary, and that first touch is a pass of the same path. So a pass
can be taken on the boundary, unless the path is already inside the disk when it is due there:
the previous pass (or the start) lies in the disk, and the pass is free at that very state.
A leg between neighbours that crosses the disk anyway is the other free case.

The method, in the order it runs:

1. **Candidates.** Each disk gets ``positions`` points on its boundary x its candidate headings
   (``headings`` uniform when free, a grid over its window, its one heading when fixed), plus
   the goal state when it lies in the disk. A point target (``within = 0``) keeps its point.
2. **Dynamic programme** over the candidates (a layered shortest path, one batch of Dubins
   lengths per link). A disk's layer also holds *copies* of the previous layer's candidates
   (and of the start) that lie in it: the pass at that same state, at no extra length, which
   is how overlapping disks and a disk round the start are solved exactly over the samples.
3. **Continuous refinement**, block coordinate descent: with its neighbours' passes fixed, each
   target's pass is improved by (a) the free pass: when the shortest path between the
   neighbours already enters the disk (sampled finely, with an allowed heading there), the pass
   moves to the point of it nearest the centre, at the length of that one leg, which no pass
   can beat (the triangle inequality); (b) otherwise a pattern search on the boundary angle and
   heading, evaluated with the exact shortest Dubins length. Every step is kept only if it
   shortens the tour, so the length never increases.
4. **Rounds**: a programme over the samples plus the refined passes (and their copies) can
   only find a better basin, which is refined in turn, while it helps.

Nothing here is certified optimal. The lower bound that :func:`dubtour.solve_mission` reports
with disks in a fixed order is the first-touch bound of :mod:`dubtour.bound_disks` (cells
priced by the generalised Dubins interval problem); in a free order, for teams and closed
tours it is the interval relaxation of :mod:`dubtour.order` with every position widened by
its disk (see docs/neighbourhoods.md).
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np

from . import _core as kernel
from .dubins import shortest_length
from .errors import InvalidParameterError
from .motion import TWO_PI
from .path import shortest_path
from .words import word_mask

#: Boundary positions per disk in the dynamic programme.
POSITIONS = 24
#: Headings per free target in the dynamic programme.
HEADINGS = 32


def has_disks(targets: Sequence) -> bool:
    """Does any target have ``within > 0``?

    >>> from dubtour import Target
    >>> has_disks([Target(0, 0), Target(1, 0, within=0.5)])
    True
    """
    return any(float(t.within) > 0 for t in targets)


def _allowed(t, h: np.ndarray) -> np.ndarray:
    """Is each heading in ``h`` inside the target's heading freedom?"""
    lo, span = t.span()
    if span >= TWO_PI:
        return np.ones(np.shape(h), dtype=bool)
    off = (np.asarray(h, dtype=float) - lo) % TWO_PI
    tol = 1e-12
    return (off <= span + tol) | (off >= TWO_PI - tol)


@dataclass
class _Problem:
    start: np.ndarray
    goal: np.ndarray
    targets: list
    radius: float
    words: tuple[str, ...]
    evaluations: int = 0

    def __post_init__(self) -> None:
        self.mask = word_mask(self.words)
        self.r = np.array([self.radius])

    def dist(self, q0, q1) -> np.ndarray:
        """Shortest lengths, broadcasting; the inputs come from checked targets and states,
        so the kernel is called without :func:`dubtour.shortest_length`'s checks (a third
        of the time of a small batch)."""
        q0 = np.asarray(q0, dtype=float)
        q1 = np.asarray(q1, dtype=float)
        shape = np.broadcast_shapes(q0.shape[:-1], q1.shape[:-1])
        n = int(np.prod(shape, dtype=np.int64))
        self.evaluations += n
        if n >= 32768:  # big batches: the public call, split between the cores
            return np.asarray(shortest_length(q0, q1, self.radius, self.words), dtype=float)

        def rows(q):
            if q.size == 3:
                return np.ascontiguousarray(q.reshape(1, 3))
            return np.ascontiguousarray(np.broadcast_to(q, shape + (3,))).reshape(n, 3)

        out = np.empty(n)
        kernel.shortest(rows(q0), rows(q1), self.r, self.mask, out, 1)
        return out.reshape(shape)

    def ends(self, i: int, pas: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """Entry and exit states of target i passed at ``pas`` (..., 3)."""
        t = self.targets[i]
        if t.approach == 0 and t.depart == 0:  # every disk, and a point without a segment
            return pas, pas
        h = pas[..., 2]
        u = np.stack([np.cos(h), np.sin(h)], axis=-1)
        entry = np.concatenate([pas[..., :2] - t.approach * u, h[..., None]], axis=-1)
        exit_ = np.concatenate([pas[..., :2] + t.depart * u, h[..., None]], axis=-1)
        return entry, exit_

    def length(self, passes: np.ndarray) -> float:
        n = len(self.targets)
        ends = [self.ends(i, passes[i]) for i in range(n)]
        q0 = np.array([self.start] + [e[1] for e in ends])
        q1 = np.array([e[0] for e in ends] + [self.goal])
        seg = sum(t.approach + t.depart for t in self.targets)
        return float(np.sum(self.dist(q0, q1)) + seg)


def _candidates(pb: _Problem, i: int, positions: int, headings: int) -> np.ndarray:
    """Target i's own candidate passes, (m, 3)."""
    from .order import heading_set

    t = pb.targets[i]
    hs = heading_set(t, headings)
    delta = float(t.within)
    if delta == 0:
        xy = np.array([[t.x, t.y]], dtype=float)
    else:
        phi = np.arange(positions) * (TWO_PI / positions)
        xy = np.column_stack([t.x + delta * np.cos(phi), t.y + delta * np.sin(phi)])
    cands = np.column_stack([np.repeat(xy, len(hs), axis=0), np.tile(hs, len(xy))])
    if delta > 0 and np.hypot(pb.goal[0] - t.x, pb.goal[1] - t.y) <= delta \
            and _allowed(t, pb.goal[2]):
        cands = np.vstack([cands, pb.goal[None]])
    return cands


def _inside(t, xy: np.ndarray) -> np.ndarray:
    return np.hypot(xy[..., 0] - t.x, xy[..., 1] - t.y) <= float(t.within)


def _programme(pb: _Problem, own: list[np.ndarray]) -> tuple[float, np.ndarray]:
    """The best passes over the candidates ``own[i]`` plus the copies (module docstring)."""
    n = len(pb.targets)
    exits = pb.start[None]  # the previous layer's exits (the start: a layer of one)
    cost = np.zeros(1)
    layers, backs = [], []
    for i in range(n):
        t = pb.targets[i]
        entry, exit_ = pb.ends(i, own[i])
        total = cost[:, None] + pb.dist(exits[:, None, :], entry[None, :, :])
        back = np.argmin(total, axis=0)
        new_cost = total[back, np.arange(len(own[i]))]
        new_states, new_exits = own[i], exit_
        if float(t.within) > 0:
            # copies: the pass at a previous exit inside this disk, with an allowed heading
            keep = np.flatnonzero(_inside(t, exits[:, :2]) & _allowed(t, exits[:, 2])
                                  & np.isfinite(cost))
            if keep.size:
                new_states = np.vstack([new_states, exits[keep]])
                new_exits = np.vstack([new_exits, exits[keep]])
                new_cost = np.concatenate([new_cost, cost[keep]])
                back = np.concatenate([back, keep])
        layers.append(new_states)
        backs.append(back)
        exits, cost = new_exits, new_cost
    total = cost + pb.dist(exits, pb.goal[None])
    k = int(np.argmin(total))
    best = float(total[k])
    if not np.isfinite(best):
        raise InvalidParameterError(
            f"words: no mission exists with words {','.join(pb.words)} through these "
            "targets in this order")
    picks = [k]
    for i in range(n - 1, 0, -1):
        picks.append(int(backs[i][picks[-1]]))
    picks.reverse()
    passes = np.array([layers[i][picks[i]] for i in range(n)])
    return best + sum(t.approach + t.depart for t in pb.targets), passes


def _free_pass(pb: _Problem, i: int, a: np.ndarray, b: np.ndarray) -> np.ndarray | None:
    """A pass of disk i on the shortest path from ``a`` to ``b``, or None if it misses."""
    t = pb.targets[i]
    delta = float(t.within)
    if delta <= 0:
        return None
    path = shortest_path(a, b, pb.radius, pb.words)
    if path is None:
        return None
    length = path.length
    far = np.hypot(a[0] - t.x, a[1] - t.y)
    if far - length > delta:
        return None
    count = int(min(4096, max(64, np.ceil(length / (0.02 * min(delta, pb.radius))))))
    s = np.linspace(0.0, length, count + 1)
    st = path.state_at(s)
    d = np.hypot(st[:, 0] - t.x, st[:, 1] - t.y)
    ok = (d <= delta) & _allowed(t, st[:, 2] % TWO_PI)
    if not ok.any():
        return None
    j = int(np.flatnonzero(ok)[np.argmin(d[ok])])
    out = st[j].copy()
    out[2] %= TWO_PI
    return out


def _pattern(pb: _Problem, i: int, a: np.ndarray, b: np.ndarray, pas: np.ndarray,
             step_phi: float, step_h: float) -> tuple[float, np.ndarray]:
    """Pattern search on (boundary angle, heading) of target i's pass between a and b."""
    t = pb.targets[i]
    delta = float(t.within)
    lo, span = t.span()
    phi = float(np.arctan2(pas[1] - t.y, pas[0] - t.x)) if delta > 0 else 0.0
    h = float(pas[2])
    if delta == 0:
        step_phi = 0.0
    if span == 0.0:
        step_h = 0.0

    def cost(ph, hh):
        st = np.column_stack([t.x + delta * np.cos(ph), t.y + delta * np.sin(ph),
                              hh % TWO_PI])
        entry, exit_ = pb.ends(i, st)
        m = len(st)
        both = pb.dist(np.vstack([np.broadcast_to(a, (m, 3)), exit_]),
                       np.vstack([entry, np.broadcast_to(b, (m, 3))]))
        c = both[:m] + both[m:]
        c = np.where(_allowed(t, st[:, 2]), c, np.inf)
        return c, st

    grid = np.array([-3.0, -1.0, 0.0, 1.0, 3.0])
    dp, dh = np.meshgrid(grid, grid, indexing="ij")
    dp, dh = dp.ravel(), dh.ravel()
    c0, st0 = cost(np.array([phi]), np.array([h]))
    best, best_state = float(c0[0]), st0[0]
    for _ in range(400):
        if step_phi < 1e-8 and step_h < 1e-8:
            break
        c, st = cost(phi + step_phi * dp, h + step_h * dh)
        k = int(np.argmin(c))
        if c[k] < best - 1e-15 * max(1.0, best):
            best, best_state = float(c[k]), st[k]
            phi += step_phi * dp[k]
            h += step_h * dh[k]
        else:
            step_phi *= 0.5
            step_h *= 0.5
    return best, best_state


def _dense(pb: _Problem, i: int, a: np.ndarray, b: np.ndarray, positions: int,
           headings: int) -> np.ndarray | None:
    """The best pass of target i between a and b over a dense grid of boundary x heading."""
    own = _candidates(pb, i, positions, headings)
    entry, exit_ = pb.ends(i, own)
    m = len(own)
    both = pb.dist(np.vstack([np.broadcast_to(a, (m, 3)), exit_]),
                   np.vstack([entry, np.broadcast_to(b, (m, 3))]))
    c = both[:m] + both[m:]
    k = int(np.argmin(c))
    return own[k] if np.isfinite(c[k]) else None


def _refine(pb: _Problem, passes: np.ndarray, sweeps: int, step_phi: float,
            step_h: float) -> np.ndarray:
    """Block coordinate descent over the passes (module docstring, step 3). A target is
    solved again only after a neighbour's pass has gained more than ``1e-9`` of the length
    (its sub-problem is otherwise the one it has just solved); then up to 3 sweeps in which
    any gain counts, so that chains of small gains (passes settling onto one straight line)
    finish."""
    n = len(pb.targets)
    passes = passes.copy()
    best = pb.length(passes)
    for threshold, limit in ((1e-9, sweeps), (1e-14, min(sweeps, 3))):
        dirty = np.ones(n, dtype=bool)
        for _ in range(limit):
            before = best
            for i in range(n):
                if not dirty[i]:
                    continue
                dirty[i] = False
                if _block(pb, i, passes, step_phi, step_h) > threshold * max(1.0, best):
                    dirty[max(i - 1, 0)] = dirty[min(i + 1, n - 1)] = True
            best = pb.length(passes)
            if not dirty.any() or before - best <= 1e-14 * max(1.0, abs(best)):
                break
    return passes


def _block(pb: _Problem, i: int, passes: np.ndarray, step_phi: float, step_h: float
           ) -> float:
    """Improve target i's pass in place with its neighbours' passes held; the gain."""
    n = len(pb.targets)
    t = pb.targets[i]
    a = pb.start if i == 0 else pb.ends(i - 1, passes[i - 1])[1]
    b = pb.goal if i == n - 1 else pb.ends(i + 1, passes[i + 1])[0]
    entry, exit_ = pb.ends(i, passes[i])
    current = start = float(pb.dist(a, entry) + pb.dist(exit_, b))
    tol = 1e-13 * max(1.0, current)
    free = _free_pass(pb, i, a, b)
    if free is not None:
        c = float(pb.dist(a, free) + pb.dist(free, b))
        if c < current - tol:
            passes[i] = free
            return start - c
        if c <= current + tol:
            return 0.0  # already as short as the leg between the neighbours
    if float(t.within) == 0 and t.span()[1] == 0.0:
        return 0.0
    # the block's sub-problem over a dense grid first (one batch), then a pattern
    # search from the grid's best and from the current pass
    starts = [passes[i]]
    grid = _dense(pb, i, a, b, 4 * round(TWO_PI / step_phi),
                  4 * round(TWO_PI / step_h))
    if grid is not None:
        starts.append(grid)
    for st0 in starts:
        c, st = _pattern(pb, i, a, b, st0, 0.25 * step_phi, 0.25 * step_h)
        if c < current - tol:
            passes[i], current = st, c
    return start - current


def _near(pb: _Problem, i: int, pas: np.ndarray, step_phi: float, step_h: float
          ) -> np.ndarray:
    """``pas`` and boundary passes a fraction of a sample from it (allowed headings only)."""
    t = pb.targets[i]
    delta = float(t.within)
    f = np.array([-0.5, -0.25, 0.0, 0.25, 0.5])
    phi0 = float(np.arctan2(pas[1] - t.y, pas[0] - t.x))
    dphi, dh = np.meshgrid(f * step_phi if delta > 0 else [0.0],
                           f * step_h if t.span()[1] > 0 else [0.0], indexing="ij")
    phi = phi0 + dphi.ravel()
    h = (pas[2] + dh.ravel()) % TWO_PI
    out = np.column_stack([t.x + delta * np.cos(phi), t.y + delta * np.sin(phi), h])
    return np.vstack([pas[None], out[_allowed(t, h)]])


def solve_passes(start, goal, targets: Sequence, radius: float, words, *,
                 positions: int | None = None, headings: int | None = None, sweeps: int = 30,
                 rounds: int = 2) -> tuple[np.ndarray, int]:
    """The pass state of every target of a fixed order: ((n, 3) passes, Dubins evaluations).

    ``start`` and ``goal`` are validated states, ``targets`` checked :class:`dubtour.Target`
    (any mix of disks and points), ``words`` parsed. ``positions`` and ``headings`` per disk
    in the programme default to :data:`POSITIONS` and :data:`HEADINGS` as they are at the
    call (benchmarks/bench_within.py raises them for its longer runs).

    >>> from dubtour import Target
    >>> passes, _ = solve_passes(np.array([0.0, 0, 0]), np.array([10.0, 0, 0]),
    ...                          [Target(5, 1, within=2.0)], 1.0, ("LSL", "RSR", "LSR",
    ...                          "RSL", "RLR", "LRL"))
    >>> bool(abs(passes[0, 1]) < 1e-9 and abs(passes[0, 2]) < 1e-9)  # straight through
    True
    """
    positions = POSITIONS if positions is None else positions
    headings = HEADINGS if headings is None else headings
    pb = _Problem(np.asarray(start, dtype=float), np.asarray(goal, dtype=float), list(targets),
                  float(radius), tuple(words))
    own = [_candidates(pb, i, positions, headings) for i in range(len(pb.targets))]
    _, passes = _programme(pb, own)
    step_phi, step_h = TWO_PI / positions, TWO_PI / headings
    passes = _refine(pb, passes, sweeps, step_phi, step_h)
    best = pb.length(passes)
    for _ in range(rounds):
        trial_own = [np.vstack([c, _near(pb, i, p, step_phi, step_h)])
                     for i, (c, p) in enumerate(zip(own, passes, strict=True))]
        _, trial = _programme(pb, trial_own)
        trial = _refine(pb, trial, sweeps, step_phi, step_h)
        length = pb.length(trial)
        if length >= best - 1e-12 * max(1.0, best):
            break
        passes, best = trial, length
    return passes, pb.evaluations
