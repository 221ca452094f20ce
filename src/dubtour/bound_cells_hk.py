"""The first-touch bound over every order of up to :data:`HK_TARGETS` disk targets, by a
Held-Karp recursion over cells (issue 13): :func:`held_karp_disk_bound`.

Why it holds. Take any tour from the start through the targets, in any order t_1, ..., t_n,
passing t_i at state T_i. As for a fixed order (:mod:`dubtour.bound_disks`), let P_1 be the
first state in disk t_1 and P_{i+1} the first state at or after P_i in disk t_{i+1} (for a
windowed or fixed-heading target, its pass). Either P_{i+1} = P_i, which is then a state in
disk t_{i+1} (with a heading it allows), or the tour enters disk t_{i+1} at P_{i+1}, a state
of one of t_{i+1}'s cells. So each P_i lies in a cell c_i of *some* target already visited
(or the start cell): the cell of the latest P that was not a repeat. The recursion's state
is (S, c): S the targets visited, c that cell. Visiting j from (S, c) either keeps c at no
cost, where c can lie in disk j (:func:`dubtour.bound_disks._can_lie_in`, the fixed order's
copy condition), or pays the link from c to a cell c' of j (the GDIP less its margin, at or
below every path between the cells' states) and moves to (S + j, c'). The tour's pieces
between the distinct P's are paths between states of consecutive cells, and the last piece a
path from P_n to the goal. So the tour's first-touch sequence is a path of this recursion of
no greater cost, and the recursion's least value is at or below every tour in every order.
For a fixed set of cells it equals the least, over the orders, of the fixed-order programme
(each order's layered programme is exactly the recursion's paths in that order).

Refinement is the fixed order's: a cell's least tour is min over S of F(S, c) + G(S, c) (from
the start and to the goal); the :data:`HK_SPLIT` cheapest cells per target below the target
(``upper`` less ``gap``) are split, those above it dropped (no tour below the target uses
them, so the value is reported as at most the target). The first round's links are the cheap
floors, a new cell's links its parent's in the last round (:data:`HK_PARENT_FLOORS`; at or
below the GDIP of the parent's states, which hold the child's), and every link whose least
tour, min over S of F(S, c) + link + G(S + j, c'), is below a level between the value and
the target is then priced by the GDIP, and the passes repeated until none is left
(:data:`HK_SLACK`), so the round's value is the recursion's at the GDIP prices wherever that
is below the level. The passes over the subsets are compiled
(``_core.hk_cells_forward``, ``hk_cells_backward``, ``hk_cells_needed``); the NumPy passes
they replaced are kept as their test oracle.

Pruning. Only the states a tour below the target can pass are kept (about 0.5 % of them at
10 targets, delta = 1, once the bound is within a few per cent). Take a tour T below the
target and its first-touch path, choosing in each round the cell of each P_i among the
children (or itself) of the last round's cell of P_i: the children cover their parent, and
that cell's least tour was at most T's, so it was not dropped. Every state (S, c) of the
path has F(S, c) at most T's length up to P_i, and T's rest from P_i is at least H(S, c),
the last round's G at c's cell or its parent (whose state held P_i; G of a pass is at most
the rest of such a tour at the states it kept), or the G of this round's earlier pass. So
F + H < target on T's path: the forward pass drops the states of 1 to n - 1 targets with
F + H >= target, the backward pass keeps only the states with F finite and F + G < target,
and neither drops a state of T's path. The value is then at most T's length, for every T
below the target, and each kept cell's least tour too: reported as at most the target, it
is a bound, and the cells it drops (least tour above the target) no such tour uses.
"""

from __future__ import annotations

import time
from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np

from . import _core
from .bound_disks import (
    REFINE_GAP,
    SPLIT,
    _can_lie_in,
    _Cells,
    _first_cells,
    _Prices,
    _Spec,
    _split,
    applies,
    time_budget,
)

HK_TARGETS = 10
"""Targets up to which :func:`held_karp_disk_bound` runs (2^n subsets of states)."""

HK_SPLIT = 4 * SPLIT
"""Cells split per target and round: four times a fixed order's, as a round costs more (at
8 and 10 targets, delta = 1, on benchmarks/bench_within.py's instances, 24 reaches further in
the budget than 12 or 45)."""

HK_SLACK = 0.5
"""Links are GDIP-priced where a tour through them could be below the value plus this
fraction of its distance to the target, and the passes repeated until none is left (less:
fewer GDIP calls, more passes of the recursion). Since the passes skip the states no tour
below the target passes, they cost little, and the GDIP is most of a round: at n = 10,
delta = 1 on benchmarks/bench_within.py's instance the rounds' values are those at 1 with
0.6 x the GDIP links (870,000 against 1.44 million to reach the target; 0.35: 670,000, but
the rounds gain less)."""

HK_PARENT_FLOORS = True
"""A new cell's links start at its parent's in the last round's net (taken as they are,
GDIP or floor), not at the cheap floors looked up pair by pair. Every link a tour below the
target could use is GDIP-priced either way (up to :data:`HK_SLACK`'s level), so the rounds'
values are the same up to rounding (a GDIP below the parent's floor is raised to it: both hold).
Looking up fewer pairs makes a round cheaper, though more links are GDIP-priced: at n = 8,
delta = 1 on benchmarks/bench_within.py's instance, 15 rounds in 3.6 s against 4.3-4.6 s,
load 2."""


def _minplus(x: np.ndarray, y: np.ndarray) -> np.ndarray:
    """min over k of x[i, k] + y[k, j] (the compiled core's loop: a row of x that is inf
    adds nothing, and no (i, k, j) temporary is made)."""
    out = np.empty((x.shape[0], y.shape[1]))
    _core.min_plus(np.ascontiguousarray(x, dtype=float), np.ascontiguousarray(y, dtype=float),
                   out)
    return out


class _LinkBuffers:
    """Two pairs of flat buffers for the nets' links and flags, used in turn (a new net's
    are gathered from the last one's): the pages of a fresh (N, N) array cost about as much
    as the gather itself at thousands of cells."""

    def __init__(self) -> None:
        self.flat = [[np.empty(0), np.empty(0, dtype=bool)] for _ in range(2)]

    def take(self, N: int, prev: _Net) -> tuple[np.ndarray, np.ndarray]:
        """(N, N) arrays for links and flags on the buffers ``prev``'s are not on."""
        k = 1 if prev.L.base is self.flat[0][0] else 0
        pair = self.flat[k]
        if pair[0].size < N * N:  # room for growth: a round adds up to a tenth of the cells
            pair[:] = [np.empty(3 * N * N // 2), np.empty(3 * N * N // 2, dtype=bool)]
        return pair[0][:N * N].reshape(N, N), pair[1][:N * N].reshape(N, N)


@dataclass
class _Net:
    """One round's cells as nodes: 0 the start, then each target's live cells, last the
    goal; link floors ``L`` (inf where no link), which are GDIP-priced (``exact``), each
    target's node columns (``cols``; target t's are the run ``off[t]`` to ``off[t + 1]``)
    and which nodes can lie in its disk (``copy``); ``prev_at``: each node's position, or
    its parent's, in the last round's net (-1: none)."""

    ids: np.ndarray
    cols: list[np.ndarray]
    L: np.ndarray
    exact: np.ndarray
    copy: np.ndarray
    off: np.ndarray
    prev_at: np.ndarray | None = None

    def rows(self, t: int) -> np.ndarray:
        """Target t's nodes (-1: the start's)."""
        return self.cols[t] if t >= 0 else np.zeros(1, dtype=int)


def _net(cells: _Cells, spec: _Spec, live: list[np.ndarray], s: int, g: int,
         prices: _Prices, prev: _Net | None = None,
         buffers: _LinkBuffers | None = None) -> _Net:
    """The round's net over the live cells; the links of pairs in ``prev`` (the last round's
    net, whose links are the prices' at its end) are taken from it, the others looked up."""
    ids = np.concatenate([[s], *live, [g]]).astype(int)
    owner = np.concatenate([[-1], *[np.full(len(c), t) for t, c in enumerate(live)], [-2]])
    if prev is not None:
        pos = np.full(len(cells.cols["x"]), -1)
        pos[prev.ids] = np.arange(len(prev.ids))
        at = pos[ids]
        fresh = at < 0  # nodes not in the last round's net
        # a new node is a child of a cell split in the last round (of its net)
        src = np.where(fresh, pos[cells["parent"][ids].astype(int)], at)
        if HK_PARENT_FLOORS and np.all(src >= 0):
            return _inherited(cells, spec, live, ids, owner, prev, src, fresh, buffers)
    L = np.full((len(ids), len(ids)), np.inf)
    exact = np.ones(L.shape, dtype=bool)
    prev_at = None
    pair = owner[:, None] != owner[None, :]  # the links: of two targets, not from the goal
    pair[-1], pair[:, 0] = False, False  # nor into the start
    if prev is not None:
        old, was = np.flatnonzero(~fresh), at[~fresh]
        L[np.ix_(old, old)] = prev.L[np.ix_(was, was)]
        exact[np.ix_(old, old)] = prev.exact[np.ix_(was, was)]
        prev_at = src
        if HK_PARENT_FLOORS:
            # a new cell's links start at its parent's (a cell of the last net): the child's
            # states are the parent's, so every path from them is at least the parent's link
            child = (fresh[:, None] | fresh[None, :]) & pair & (src[:, None] >= 0) & \
                (src[None, :] >= 0)
            a, b = np.nonzero(child)
            L[a, b], exact[a, b] = prev.L[src[a], src[b]], False
            fresh_pair = (fresh[:, None] | fresh[None, :]) & pair & ~child
        else:
            fresh_pair = (fresh[:, None] | fresh[None, :]) & pair
    else:
        fresh_pair = pair
    a, b = np.nonzero(fresh_pair)
    L[a, b], exact[a, b] = prices.lookup(ids[a], ids[b])
    return _assembled(cells, spec, live, ids, owner, L, exact, prev_at)


def _inherited(cells: _Cells, spec: _Spec, live: list[np.ndarray], ids: np.ndarray,
               owner: np.ndarray, prev: _Net, src: np.ndarray, fresh: np.ndarray,
               buffers: _LinkBuffers | None = None) -> _Net:
    """:func:`_net` where every node is in ``prev`` or a child of one of its nodes (at
    ``src``) and the children inherit their parents' links (:data:`HK_PARENT_FLOORS`): one
    gather of the last net's links (between two cells of one target, into the start and
    out of the goal they are inf there too), not GDIP-priced where a child is an end."""
    shape = (len(ids), len(ids))
    L, exact = buffers.take(len(ids), prev) if buffers else (np.empty(shape),
                                                             np.empty(shape, dtype=bool))
    _core.hk_cells_inherit(prev.L, prev.exact, src.astype(np.int64), fresh, L, exact)
    return _assembled(cells, spec, live, ids, owner, L, exact, src)


def _assembled(cells: _Cells, spec: _Spec, live: list[np.ndarray], ids: np.ndarray,
               owner: np.ndarray, L: np.ndarray, exact: np.ndarray,
               prev_at: np.ndarray | None) -> _Net:
    """The net of these nodes and links: each target's columns, the copies and offsets."""
    cols = [np.flatnonzero(owner == t) for t in range(len(live))]
    copy = np.zeros((len(ids), len(live)), dtype=bool)
    for t in range(len(live)):
        if spec.delta[t] > 0:  # a point target's pass is its point: no copies, as in _layers
            rows = np.flatnonzero((owner != t) & (owner != -2))
            copy[rows, t] = _can_lie_in(cells, spec, ids[rows], t)
    off = np.cumsum([1] + [len(c) for c in live]).astype(np.int64)
    return _Net(ids, cols, L, exact, copy, off, prev_at)


@dataclass
class _Step:
    """Visiting target ``j`` from the subsets of one size without it (``m``); ``by``: for
    the start cell (-1) and each target t, the subsets whose states can be at t's cells."""

    j: int
    m: np.ndarray
    by: list[tuple[int, np.ndarray]]


def _steps(n: int) -> list[list[_Step]]:
    """The recursion's steps, by the size of the subset they leave (bit masks)."""
    masks = np.arange(1 << n)
    pop = np.array([bin(m).count("1") for m in masks])
    out = []
    for k in range(n):
        row = []
        for j in range(n):
            m = masks[(pop == k) & ((masks >> j) & 1 == 0)]
            by = [(-1, m)] + [(t, m[(m >> t) & 1 == 1]) for t in range(n) if t != j]
            row.append(_Step(j, m, [(t, sub) for t, sub in by if len(sub)]))
        out.append(row)
    return out


def _sizes(n: int) -> np.ndarray:
    """The number of targets in each subset (bit mask)."""
    return np.array([bin(m).count("1") for m in range(1 << n)])


def _forward_np(net: _Net, n: int, steps: list[list[_Step]], hint: np.ndarray,
                target: float) -> np.ndarray:
    """The NumPy pass the compiled :func:`_forward` replaced, kept as its test oracle."""
    F = np.full((1 << n, len(net.ids)), np.inf)
    F[0, 0] = 0.0
    pop = _sizes(n)
    for k, row in enumerate(steps):
        if k:  # the subsets of size k are final: their states that no tour needs pruned
            m = pop == k
            F[m] = np.where(F[m] + hint[m] < target, F[m], np.inf)
        for st in row:
            cj, bit = net.cols[st.j], 1 << st.j
            for t, m in st.by:
                rows = net.rows(t)
                T = (m | bit)[:, None]
                F[T, cj] = np.minimum(F[T, cj], _minplus(F[m[:, None], rows],
                                                         net.L[np.ix_(rows, cj)]))
            cp, T = np.flatnonzero(net.copy[:, st.j]), (st.m | bit)[:, None]
            F[T, cp] = np.minimum(F[T, cp], F[st.m[:, None], cp])
    return F


def _backward_np(net: _Net, n: int, steps: list[list[_Step]], F: np.ndarray,
                 target: float) -> np.ndarray:
    """The NumPy pass the compiled :func:`_backward` replaced, kept as its test oracle."""
    G = np.full((1 << n, len(net.ids)), np.inf)
    G[-1] = net.L[:, -1]
    pop = _sizes(n)
    for k in reversed(range(len(steps))):
        m = pop == k + 1  # final: the states the forward pass left, below the target
        G[m] = np.where(np.isfinite(F[m]) & (F[m] + G[m] < target), G[m], np.inf)
        for st in steps[k]:
            cj, bit = net.cols[st.j], 1 << st.j
            for t, m in st.by:
                rows = net.rows(t)
                G[m[:, None], rows] = np.minimum(G[m[:, None], rows], _minplus(
                    G[(m | bit)[:, None], cj], net.L[np.ix_(rows, cj)].T))
            cp, m = np.flatnonzero(net.copy[:, st.j]), st.m[:, None]
            G[m, cp] = np.minimum(G[m, cp], G[m | bit, cp])
    return G


def _needed_np(net: _Net, steps: list[list[_Step]], F: np.ndarray, G: np.ndarray,
               level: float) -> np.ndarray:
    """The NumPy version of :func:`_needed`, kept as its test oracle."""
    need = np.zeros(net.L.shape, dtype=bool)
    need[:, -1] = ~net.exact[:, -1] & (F[-1] + net.L[:, -1] < level)  # no state at the goal
    subsets: dict[tuple[int, int], list[np.ndarray]] = {}  # (t, j): every S of every size
    for row in steps:
        for st in row:
            for t, m in st.by:
                subsets.setdefault((t, st.j), []).append(m)
    for (t, j), ms in subsets.items():
        a, b, m = net.rows(t), net.cols[j], np.concatenate(ms)
        through = _minplus(F[m[:, None], a].T, G[(m | 1 << j)[:, None], b]) + \
            net.L[np.ix_(a, b)]
        need[np.ix_(a, b)] |= ~net.exact[np.ix_(a, b)] & (through < level)
    return need


def _forward(net: _Net, n: int, hint: np.ndarray, target: float) -> np.ndarray:
    """F[S, c]: the least cost from the start to the state (S, c) (inf where c is not the
    start's or a cell of S's), in one compiled pass over the subsets, over the states with
    F + ``hint`` below ``target`` (the others inf: module docstring, "Pruning")."""
    F = np.empty((1 << n, len(net.ids)))
    _core.hk_cells_forward(net.L, net.off, net.copy, hint, float(target), F)
    return F


def _backward(net: _Net, n: int, F: np.ndarray, target: float) -> np.ndarray:
    """G[S, c]: the least cost from the state (S, c) to the goal, in one compiled pass over
    the states the forward pass ``F`` left with F + G below ``target`` (G[0, 0] the value;
    inf at every other state)."""
    G = np.empty((1 << n, len(net.ids)))
    _core.hk_cells_backward(net.L, net.off, net.copy, F, float(target), G)
    return G


def _needed(net: _Net, F: np.ndarray, G: np.ndarray, level: float
            ) -> tuple[np.ndarray, np.ndarray]:
    """The unpriced links (a, b), in row order, whose least tour, min over the subsets S of
    F(S, a) + G(S + j, b) plus the link, is below ``level`` (compiled: each node's row of
    sums from the subsets where its F is finite)."""
    return _core.hk_cells_needed(F, G, net.off, net.L, net.exact, float(level))


@dataclass
class _Round:
    """One round's value, each node's least tour through it and the backward costs (the
    next round's hint)."""

    value: float
    through: np.ndarray
    G: np.ndarray


def _hint(net: _Net, n: int, last: _Round | None) -> np.ndarray:
    """Each state's floor on the rest of a tour below the target from there: the last
    round's G at the node's cell or its parent (0 where there is none)."""
    if last is None or net.prev_at is None:
        return np.zeros((1 << n, len(net.ids)))
    at = net.prev_at
    H = np.take(last.G, np.maximum(at, 0), axis=1)
    H[:, at < 0] = 0.0
    return H


def _solve(net: _Net, n: int, prices: _Prices, target: float,
           hint: np.ndarray | None = None) -> _Round:
    """The recursion's value once every link a tour below the level (:data:`HK_SLACK`)
    could use is priced by the GDIP (the floors are below it, so the others cannot bring it
    under the level), over the states a tour below ``target`` can pass (``hint``:
    :func:`_hint`; None: every state)."""
    goal, settled, own_hint = len(net.ids) - 1, False, hint is None
    hint = np.zeros((1 << n, len(net.ids))) if hint is None else hint
    while True:
        F = _forward(net, n, hint, target)
        value = float(np.min(F[-1] + net.L[:, goal]))
        G = _backward(net, n, F, target)
        level = min(target, value + HK_SLACK * (target - value))
        # once the links below the target were priced, none is left: pricing only raises
        # links, so every other link's least tour stays at or above the target
        a, b = (np.zeros(0, dtype=int),) * 2 if settled else _needed(net, F, G, level)
        if not len(a):
            through = np.empty(len(net.ids))
            _core.hk_cells_least(F, G, through)
            return _Round(float(G[0, 0]), through, G)
        # this pass's G holds too, at the states it kept (the hint is this call's own)
        hint = np.maximum(hint, G, out=hint if own_hint else None)
        own_hint = True
        settled = level >= target
        prices.make_exact(net.ids[a], net.ids[b])
        priced, net.exact[a, b] = prices.lookup(net.ids[a], net.ids[b])
        # a link from a parent's floor (HK_PARENT_FLOORS) can be above the child's GDIP
        # (the child's disk reaches outside the parent's): both hold, so the larger is kept
        net.L[a, b] = np.maximum(net.L[a, b], priced)


def _refine(cells: _Cells, spec: _Spec, net: _Net, live: list[np.ndarray],
            through: np.ndarray, target: float, radius: float) -> list[np.ndarray] | None:
    """Each target's cells after a round: those whose least tour is above ``target``
    dropped, the ``HK_SPLIT`` cheapest below it replaced by their children. None if none
    splits."""
    out, split = [], False
    for cols in net.cols:
        cost = through[cols]
        keep = set(net.ids[cols][cost <= target].tolist())
        for k in np.argsort(cost)[:HK_SPLIT]:
            if cost[k] > target:
                break
            children = _split(cells, spec, int(net.ids[cols][k]), radius)
            if children:
                keep.discard(int(net.ids[cols][k]))
                keep.update(children)
                split = True
        out.append(np.array(sorted(keep), dtype=int))
    return out if split else None


def held_karp_disk_bound(start, goal, targets: Sequence, radius: float, upper: float, *,
                         gap: float = REFINE_GAP, rounds: int = 1000,
                         time_limit: float | None = None) -> float | None:
    """A certified lower bound on every tour from ``start`` to ``goal`` (``None``: back to
    the start) through ``targets`` in *any* order, by the Held-Karp recursion over
    first-touch cells (module docstring), refined until within ``gap`` of ``upper`` (the
    length of a tour in some order), ``rounds`` rounds or ``time_limit`` seconds (None:
    twice :func:`dubtour.bound_disks.time_budget`; no round is begun that would end past it
    if it took as long as the last). None where
    :func:`dubtour.bound_disks.applies` says no, or beyond :data:`HK_TARGETS` targets.

    >>> from dubtour import Target
    >>> ts = [Target(8, -1, within=0.5), Target(4, 1, within=0.5)]  # the best order is 1, 0
    >>> lb = held_karp_disk_bound((0, 0, 0), (12, 0, 0), ts, 1.0, upper=12.25)
    >>> 11.9 < lb <= 12.25
    True
    """
    n = len(targets)
    if not applies(start, targets) or n > HK_TARGETS or n == 0:
        return None
    t0 = time.monotonic()
    if time_limit is None:
        time_limit = 2.0 * time_budget(n)
    target = upper * (1.0 - gap)
    spec, cells, s, g, live = _first_cells(start, goal, targets)
    prices = _Prices(cells, float(radius))
    best, net, res, buffers = -np.inf, None, None, _LinkBuffers()
    for r in range(rounds + 1):
        t1 = time.monotonic()
        net = _net(cells, spec, live, s, g, prices, net, buffers)
        res = _solve(net, n, prices, target, _hint(net, n, res))
        best = max(best, res.value)
        now = time.monotonic()
        # a round costs more than the last one (more cells): stop if it would overrun
        if (r == rounds or best >= target or not np.isfinite(res.value)
                or now + (now - t1) - t0 > time_limit):
            break
        live = _refine(cells, spec, net, live, res.through, target, float(radius))
        if live is None:
            break
    value = min(best, target)
    if not np.isfinite(value):
        return None
    return float(value - 16e-12 * max(1.0, abs(value)))


def free_order_disk_bound(start, goal, targets: Sequence, radius: float, upper: float
                          ) -> float | None:
    """The first-touch bound over every order that :func:`dubtour.solve_mission` reports:
    :func:`held_karp_disk_bound`, up to :data:`HK_TARGETS` targets. (It is at least as tight
    as enumerating the orders, :func:`dubtour.bound_disks.free_disk_bound`, in the same
    budget on benchmarks/bench_within.py's instances of 4 to 6 targets, and tighter at
    delta = 1: 0.80 % against 1.5 % at 6.) None where it does not apply.

    >>> from dubtour import Target
    >>> ts = [Target(8, -1, within=0.5), Target(4, 1, within=0.5)]
    >>> lb = free_order_disk_bound((0, 0, 0), (12, 0, 0), ts, 1.0, upper=12.25)
    >>> 11.9 < lb <= 12.25
    True
    """
    return held_karp_disk_bound(start, goal, targets, radius, upper)
