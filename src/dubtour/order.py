"""Choosing the order: the Dubins travelling salesman problem with tactical targets.

:func:`solve_mission` with ``order="optimize"`` (or a closed tour without a depot) comes here.
The method, in the order it runs:

1. **Heading sets.** Every target gets a set of candidate headings: ``k`` uniform ones when its
   heading is free, a ``k``-point grid over its window (ends included), its one heading when
   fixed. A *node* is a (target, heading) pair; it has an entry state A and an exit state B.
2. **Link costs.** The shortest Dubins length from every node's exit to every other target's
   node entries, in one batch (plus the start row and the goal column).
3. **The order over the nodes** (a generalised TSP: one node per target). Up to
   :data:`EXACT_OPEN_TARGETS` targets (:data:`EXACT_TARGETS` for a closed tour), an exact
   Held–Karp programme over (subset, last node) in the compiled core, so the
   order and headings are optimal *over the sampled headings*; beyond, LKH-3 (through
   ``elkai``) on the Noon–Bean transformation of the GTSP into an asymmetric TSP, then
   relocation moves of one to three consecutive targets, each move priced exactly on the
   sampled graph (the best heading of every moved target, neighbours fixed) and every accepted
   move followed by a programme over the sampled headings of the whole new order.
4. **Continuous headings.** The fixed-order chain solver (``solve_mission(..., order="given")``)
   on the order found. The sampled tour is kept if it is shorter still, so the answer is never
   above the best tour over the sampled headings that step 3 found.
5. **Rounds.** The chain's headings join the samples (so the current tour is a tour of the new
   graph), relocation moves run again there, and the chain solves any shorter order found; up
   to 3 rounds while they help.
6. **Lower bound.** :func:`bound_graph`: heading intervals and link floors that no flyable
   leg beats; over all orders (Held–Karp) where step 3 is exact, else None;
   every fixed order always (:func:`fixed_order_bound`).

Deterministic for a given ``seed`` when ``time_limit`` is None (LKH-3 runs with that seed and a
fixed number of trials). ``time_limit`` (seconds) bounds the order search: LKH-3 runs (its
own TIME_LIMIT, 30 % of what is left, which leaves out its set-up) from seed, seed + 1, ...
while half the limit is left, the best kept; the moves stop at the first check past it; the
chain solve itself is not interrupted, so the whole call can run past the limit (by about one
chain solve). With a limit the answer depends
on the machine's speed.
"""

from __future__ import annotations

import dataclasses
import time
from collections.abc import Callable, Sequence
from dataclasses import dataclass

import numpy as np

from . import _core
from .bound import (  # noqa: F401 (the bound's parts, used here and by the tests)
    BOUND_INTERVALS,
    _certified,
    _intervals,
    _legs,
    _link_bound,
    fixed_order_bound,
)
from .bound_cells_hk import free_order_disk_bound
from .dubins import shortest_length
from .errors import InvalidParameterError
from .motion import TWO_PI
from .validate import as_workers
from .words import parse_words

EXACT_TARGETS = 8
"""Up to this many targets the order is searched exhaustively (Held–Karp) over the samples."""
EXACT_OPEN_TARGETS = 10
"""With a depot (a start), up to this many: a closed tour without depot runs Held–Karp from
every heading of its first target at once, which costs that many times more time and memory,
so it stops at :data:`EXACT_TARGETS`."""


def exact_search(n: int, closed: bool) -> bool:
    """Whether the order of ``n`` targets is searched exhaustively over the samples."""
    return n <= (EXACT_TARGETS if closed else EXACT_OPEN_TARGETS)

ORDER_MODES = ("given", "optimize")


def heading_set(target, k: int) -> np.ndarray:
    """Candidate headings of ``target``: ``k`` uniform, a ``k``-point grid over its window, or
    its fixed heading.

    >>> from dubtour import Target
    >>> heading_set(Target(0, 0), 4).round(4).tolist()
    [0.0, 1.5708, 3.1416, 4.7124]
    >>> heading_set(Target(0, 0, window=(0.0, 1.0)), 3).tolist()
    [0.0, 0.5, 1.0]
    """
    lo, span = target.span()
    if target.heading is not None or span == 0.0:
        return np.array([lo % TWO_PI])
    if span >= TWO_PI:
        return np.arange(k) * (TWO_PI / k)
    return (lo + np.linspace(0.0, span, k)) % TWO_PI


@dataclass
class Graph:
    """The sampled problem: nodes (target, heading) and the Dubins lengths between them.

    ``link[u, v]`` is the leg from node u's exit to node v's entry (inf within one target);
    ``first[v]`` the leg from the start to v's entry, ``last[u]`` from u's exit to the goal
    (both None for a closed tour without depot); ``segment[i]`` target i's constraint
    segment (approach + depart), flown whatever the headings.
    """

    target: np.ndarray
    heading: np.ndarray
    nodes: list[np.ndarray]
    link: np.ndarray
    first: np.ndarray | None
    last: np.ndarray | None
    segment: np.ndarray
    loop: np.ndarray
    """``loop[v]``: from v's exit back to its own entry (a closed tour of one target)."""
    position: np.ndarray | None = None
    """(N, 2): where node v passes its target (its point; a disk's sampled boundary point)."""

    @property
    def n(self) -> int:
        return len(self.nodes)

    @property
    def fixed(self) -> float:
        """The constraint segments of all the targets."""
        return float(np.sum(self.segment))


def build_graph(start, goal, targets: Sequence, radius: float, words, k: int,
                extra: Sequence[np.ndarray] | None = None) -> Graph:
    """Sample headings (``k`` per free target, plus ``extra[i]`` for target i) and price every
    link in one batch. A disk target (``within > 0``) gets :func:`disk_positions` boundary
    points x ``max(8, k // 4)`` headings (plus its extra headings at every point)."""
    n = len(targets)
    heads = [heading_set(t, k if t.within == 0 else max(8, k // 4)) for t in targets]
    if extra is not None:
        heads = [np.concatenate([h, np.asarray(e, dtype=float) % TWO_PI])
                 for h, e in zip(heads, extra, strict=True)]
    places = []
    for t in targets:
        if t.within > 0:
            phi = np.arange(disk_positions(n)) * (TWO_PI / disk_positions(n))
            places.append(np.column_stack([t.x + t.within * np.cos(phi),
                                           t.y + t.within * np.sin(phi)]))
        else:
            places.append(np.array([[t.x, t.y]], dtype=float))
    position = np.concatenate([np.repeat(p, len(h), axis=0) for p, h in
                               zip(places, heads, strict=True)])
    heads = [np.tile(h, len(p)) for p, h in zip(places, heads, strict=True)]
    target = np.concatenate([np.full(len(h), i) for i, h in enumerate(heads)])
    heading = np.concatenate(heads)
    nodes, at = [], 0
    for h in heads:
        nodes.append(np.arange(at, at + len(h)))
        at += len(h)
    la = np.array([t.approach for t in targets], dtype=float)
    lb = np.array([t.depart for t in targets], dtype=float)
    u = np.stack([np.cos(heading), np.sin(heading)], axis=-1)
    entry = np.column_stack([position - la[target, None] * u, heading])
    exit_ = np.column_stack([position + lb[target, None] * u, heading])
    link = np.asarray(shortest_length(exit_[:, None, :], entry[None, :, :], radius, words),
                      dtype=float).reshape(len(heading), len(heading))
    link[target[:, None] == target[None, :]] = np.inf
    first = last = None
    if start is not None:
        first = np.asarray(shortest_length(np.asarray(start, dtype=float)[None], entry,
                                           radius, words), dtype=float).reshape(-1)
        last = np.asarray(shortest_length(exit_, np.asarray(goal, dtype=float)[None], radius,
                                          words), dtype=float).reshape(-1)
    loop = np.asarray(shortest_length(exit_, entry, radius, words), dtype=float).reshape(-1)
    return Graph(target, heading, nodes, link, first, last, la + lb, loop, position)


def disk_positions(n: int) -> int:
    """Boundary points per disk target in the order search's graph, for ``n`` targets."""
    return 8 if n <= 12 else (6 if n <= 50 else 4)


# --- certified lower bounds ----------------------------------------------------------------


def bound_graph(start, goal, targets: Sequence, radius: float, k: int = BOUND_INTERVALS, *,
                interval_links: bool = True) -> Graph:
    """A graph whose tours are lower bounds: nodes are heading *intervals*, links bounds.

    Every target's allowed headings are covered by ``k`` intervals (its fixed heading by one
    of width 0). For a leg from heading interval I (centre c, half-width w) at target i to
    J (c', w') at target j, every Dubins path is at least as long as

    - the Dubins interval problem (with ``interval_links``, the default): the shortest path
      from target i's point, heading in I, to target j's point, heading in J, less the depart
      and approach segments between them (:func:`_interval_link`; not for disk targets);
    - the straight-line distance between its ends: the exit B_i(a) lies within
      2 |depart_i| sin(w / 2) of B_i(c) for a in I, the entry A_j(b) within
      2 approach_j sin(w' / 2) of A_j(c'), so |A_j(c') - B_i(c)| less both radii;
    - r times the heading change it must make (its curvature is at most 1 / r): at least
      r (|c' - c| wrapped to [0, pi] - w - w');
    - the distance plus what turning onto the line between the ends costs:
      d + r (a - sin a) + r (b - sin b), where a and b are how far the end headings are from
      that line's direction (conditions and proof in :func:`_link_bound`).

    The largest, clipped at 0, is the link's bound, valid for every pair of headings in
    I x J; so any programme over the intervals (fixed order: a layered shortest path; free
    order: Held–Karp) is at or below the length of every tour with those targets, in that
    order or any, over all continuous headings and with any word set. The intervals are what
    is left loose (a link's bound holds for the worst pair of headings in I x J, the tour
    needs the same heading on both sides of a target), and the segments where they are long.
    The full graph has (n k)^2 links: for a fixed order use :func:`fixed_order_bound`, which
    prices only consecutive targets.
    """
    iv = _intervals(targets, k, start, goal)
    m = sum(len(x) for x in iv.nodes)
    every = np.arange(m)
    link = _legs(radius, iv, every[:, None], every[None], interval_links)
    link[iv.target[:m, None] == iv.target[None, :m]] = np.inf
    loop = _legs(radius, iv, every, every, interval_links)  # back to its own entry
    first = last = None
    if start is not None:
        first = _legs(radius, iv, iv.start, every, interval_links)
        last = _legs(radius, iv, every, iv.goal, interval_links)
    seg = np.array([t.approach + t.depart for t in targets], dtype=float)
    return Graph(iv.target[:m], iv.c[:m], iv.nodes, link, first, last, seg, loop)


def free_order_bound(start, goal, targets: Sequence, radius: float, k: int = 64, *,
                     interval_links: bool = True) -> float | None:
    """A certified lower bound over every order (Held–Karp over the interval graph), for at
    most :data:`EXACT_OPEN_TARGETS` targets (:data:`EXACT_TARGETS` for a closed tour);
    None beyond.

    ``k`` intervals per free target: 64 by default (``python
    benchmarks/bench_order_choices.py --studies bound``). On two 10-target instances (targets 1 and
    2 r apart, benchmarks/bench_order.py's end to end) 32 left gaps of 4.0 % and 13.3 %, 64
    1.8 % and 0.8 % (0.35 s, against 0.09 s), 128 0.7 % and 0.4 % (about 2 s)."""
    if not exact_search(len(targets), start is None):
        return None
    graph = bound_graph(start, goal, targets, radius, k, interval_links=interval_links)
    if len(targets) == 1:
        return _certified(order_cost(graph, [0])[0])
    return _certified(exact_order(graph)[0])


def with_bound(result, bound: float | None):
    """``result`` with ``lower_bound`` and ``gap`` = (length - bound) / length set."""
    if bound is None:
        return result
    gap = (result.length - bound) / result.length if result.length > 0 else 0.0
    return dataclasses.replace(result, lower_bound=bound, gap=float(gap))


# --- pricing a fixed order on the graph ---------------------------------------------------


def order_cost(graph: Graph, order: Sequence[int]) -> tuple[float, np.ndarray]:
    """Best tour over the sampled headings for a fixed order: (length, node per position).

    A shortest path through the layers of the order (for a closed tour, one per node of the
    first target, closing on that node).
    """
    order = list(order)
    layers = [graph.nodes[i] for i in order]
    if graph.first is not None:
        sources = [None]
    else:
        sources = list(layers[0])
    best, best_nodes = np.inf, None
    for s in sources:
        if s is None:
            cost = graph.first[layers[0]]
            rest = layers
            head = []
        else:
            cost = np.array([0.0])
            rest = [np.array([s])] + layers[1:]
            head = []
        back = []
        for a, b in zip(rest[:-1], rest[1:], strict=True):
            total = cost[:, None] + graph.link[np.ix_(a, b)]
            k = np.argmin(total, axis=0)
            back.append(k)
            cost = total[k, np.arange(len(b))]
        end = graph.last[rest[-1]] if s is None else graph.link[rest[-1], s]
        if len(rest) == 1 and s is not None:
            end = graph.loop[[s]]
        cost = cost + end
        j = int(np.argmin(cost))
        if cost[j] < best:
            picks = [j]
            for k in reversed(back):
                picks.append(int(k[picks[-1]]))
            picks.reverse()
            best = float(cost[j])
            best_nodes = np.array(head + [int(r[p]) for r, p in zip(rest, picks, strict=True)])
    return best + float(np.sum(graph.segment[order])), best_nodes


# --- exact search over orders (small n) -----------------------------------------------------


def exact_order(graph: Graph, workers: int | None = None) -> tuple[float, list[int]]:
    """Held–Karp over (subset of targets, source, last node): the optimal order over the
    samples, as (length, order of the targets); (inf, []) when no tour exists.

    For a closed tour the first target is fixed (a cycle has no start) and every one of its
    nodes is a source, the tour closing to the same node. The programme is the compiled
    core's (``dubtour/held_karp.hpp``); ``workers``: its threads (None: every core). Up to
    :data:`EXACT_OPEN_TARGETS` targets with a depot, :data:`EXACT_TARGETS` closed.

    >>> from dubtour import Target
    >>> ts = [Target(4, 0), Target(-4, 0), Target(0, 4)]
    >>> g = build_graph((0, 0, 0), (0, 0, 0), ts, 1.0, "all", 8)
    >>> length, order = exact_order(g)
    >>> sorted(order), bool(abs(length - order_cost(g, order)[0]) < 1e-9)
    ([0, 1, 2], True)
    """
    n, closed = graph.n, graph.first is None
    cap = EXACT_TARGETS if closed else EXACT_OPEN_TARGETS
    if not 1 <= n <= cap:
        kind = "a closed tour" if closed else "a tour with a depot"
        raise InvalidParameterError(f"targets: {n} targets in {kind}; Held–Karp takes 1 to {cap}")
    if closed and n == 1:
        return order_cost(graph, [0])[0], [0]
    perm = np.concatenate(graph.nodes)  # the core wants each target's nodes contiguous
    offsets = np.concatenate([[0], np.cumsum([len(v) for v in graph.nodes])]).astype(np.int64)
    link = np.ascontiguousarray(graph.link[np.ix_(perm, perm)], dtype=float)
    ends = [None, None] if closed else [np.ascontiguousarray(e[perm], dtype=float)
                                        for e in (graph.first, graph.last)]
    length, order, _ = _core.held_karp_order(link, offsets, *ends, as_workers(workers))
    if not np.isfinite(length):
        return np.inf, []
    return float(length) + graph.fixed, [int(i) for i in order]


# --- LKH-3 on the Noon-Bean transformation --------------------------------------------------


def _lkh_order(graph: Graph, seed: int, runs: int, time_limit: float | None) -> list[int]:
    """A GTSP order from LKH-3 (elkai) on the Noon–Bean asymmetric TSP."""
    from elkai import _elkai  # elkai's DistanceMatrix has no seed; its core takes LKH params

    n, N = graph.n, len(graph.target)
    depot = graph.first is not None
    big = graph.link[np.isfinite(graph.link)]
    if depot:
        big = np.concatenate([big, graph.first[np.isfinite(graph.first)],
                              graph.last[np.isfinite(graph.last)]])
    cmax = float(big.max()) if big.size else 1.0
    clusters = n + int(depot)
    # Integer costs for LKH: every arc below 2e7 so that LKH's precision factor (100) fits
    # in 32 bits. Resolution: cmax / scale_max of one link.
    scale_max = max(1000.0, 2e7 / (4.0 * (clusters + 1)))
    scale = scale_max / max(cmax, 1e-300)
    M = int(scale_max * (clusters + 1)) + 1
    inf = 3 * M
    dim = N + int(depot)
    succ = np.empty(N, dtype=np.int64)  # successor of a node in its cluster's cycle
    for nodes in graph.nodes:
        succ[nodes] = np.roll(nodes, -1)

    def scaled(c):
        return np.where(np.isfinite(c), np.rint(c * scale), inf).astype(np.int64)

    W = np.full((dim, dim), inf, dtype=np.int64)
    W[:N, :N] = scaled(graph.link[succ, :]) + M  # leave node's cluster via succ's costs
    same = graph.target[:, None] == graph.target[None, :]
    W[:N, :N][same] = inf
    W[np.arange(N), succ] = np.where(succ != np.arange(N), 0, inf)
    if depot:
        W[N, :N] = scaled(graph.first) + M
        W[:N, N] = scaled(graph.last[succ]) + M
    W = np.minimum(W, inf)
    np.fill_diagonal(W, 0)
    params = f"RUNS = {runs}\nPROBLEM_FILE = :stdin:\nSEED = {int(seed) + 1}\n"
    if dim > 500 or time_limit is not None:
        # LKH's defaults (an ascent of dimension/2 periods, dimension trials) cost 8.6 s at
        # 50 targets x 16 headings; a short ascent and 4 trials a target, 1.6 s, 0.8 % longer
        # on that instance (measured while tuning, one run)
        params += f"INITIAL_PERIOD = 100\nMAX_TRIALS = {4 * n}\n"
    if time_limit is not None:
        params += f"TIME_LIMIT = {max(time_limit, 0.01):.3f}\n"
    if dim < 3:
        tour = list(range(dim))
    else:
        body = "\n".join(" ".join(map(str, row)) for row in W.tolist())
        problem = (f"TYPE : ATSP\nDIMENSION : {dim}\nEDGE_WEIGHT_TYPE : EXPLICIT\n"
                   f"EDGE_WEIGHT_FORMAT : FULL_MATRIX\nEDGE_WEIGHT_SECTION\n{body}\nEOF\n")
        tour = [i - 1 for i in _elkai.solve_problem(params, problem)]
    if depot:
        at = tour.index(N)
        tour = tour[at + 1:] + tour[:at]
    seen: list[int] = []
    for node in tour:  # a cluster's entry node is its first one on the tour
        t = int(graph.target[node])
        if t not in seen:
            seen.append(t)
    if not depot:
        at = seen.index(0)
        seen = seen[at:] + seen[:at]
    return seen


#: A straight-line order is flown by the chain when its sampled tour is within this factor of
#: the best tour so far.
LINE_SLACK = 1.10


def straight_line_order(start, goal, targets: Sequence, seed: int = 0) -> list[int]:
    """The order of the shortest straight-line tour through the targets' points (LKH-3):
    from ``start`` to ``goal`` (an asymmetric TSP with the two as one depot), or closed when
    both are None.

    >>> from dubtour import Target
    >>> straight_line_order((0, 0, 0), (6, 0, 0), [Target(5, 0), Target(1, 0), Target(3, 0)])
    [1, 2, 0]
    """
    from elkai import _elkai

    pts = np.array([[t.x, t.y] for t in targets], dtype=float)
    n = len(pts)
    d = np.hypot(*(pts[:, None] - pts[None]).transpose(2, 0, 1))
    if start is not None:
        to = np.hypot(*(pts - np.asarray(start, dtype=float)[:2]).T)
        back = np.hypot(*(pts - np.asarray(goal, dtype=float)[:2]).T)
        full = np.zeros((n + 1, n + 1))
        full[:n, :n], full[n, :n], full[:n, n] = d, to, back
        d = full
    if len(d) < 3:
        tour = list(range(len(d)))
    else:
        scale = 1e7 / max(float(d.max()), 1e-300)
        body = "\n".join(" ".join(map(str, row)) for row in np.rint(d * scale).astype(
            np.int64).tolist())
        problem = (f"TYPE : ATSP\nDIMENSION : {len(d)}\nEDGE_WEIGHT_TYPE : EXPLICIT\n"
                   f"EDGE_WEIGHT_FORMAT : FULL_MATRIX\nEDGE_WEIGHT_SECTION\n{body}\nEOF\n")
        params = f"RUNS = 1\nPROBLEM_FILE = :stdin:\nSEED = {int(seed) + 1}\n"
        tour = [i - 1 for i in _elkai.solve_problem(params, problem)]
    at = tour.index(n) if start is not None else tour.index(0)
    tour = tour[at:] + tour[:at]
    return [i for i in tour if i != n] if start is not None else tour


# --- relocation moves priced on the graph --------------------------------------------------


def improve(graph: Graph, order: list[int], deadline: float | None, max_moves: int = 10_000
            ) -> tuple[float, list[int]]:
    """Move blocks of 1 to 3 consecutive targets elsewhere while that shortens the tour.

    Each candidate move is priced exactly on the sampled graph with the headings of the
    untouched targets fixed (the moved block keeps its internal headings, its ends are joined
    by the best sampled leg); the best move is taken, and the whole order is then priced by the
    layered programme (which can only do better than the priced move).
    """
    best, nodes = order_cost(graph, order)
    n = len(order)
    if n < 3:
        return best, order
    X = _extended(graph)
    for _ in range(max_moves):
        if deadline is not None and time.monotonic() > deadline:
            break
        found = None
        for size in (1, 2, 3):
            trial = _best_relocation(graph, order, nodes, size, X)
            if trial is not None and (found is None or trial[0] < found[0]):
                found = trial
        if found is None or found[0] >= -1e-12 * max(1.0, best):
            break
        _, i, size, j = found
        block = order[i:i + size]
        rest = order[:i] + order[i + size:]
        new_order = rest[:j] + block + rest[j:]
        length, new_nodes = order_cost(graph, new_order)
        if length >= best - 1e-12 * max(1.0, best):
            break
        best, order, nodes = length, new_order, new_nodes
    return best, order


def _extended(graph: Graph) -> np.ndarray:
    """The link matrix with the depot as one more node (index N): its row is the start's
    legs, its column the goal's (a closed tour has no depot: the extra row stays inf)."""
    N = len(graph.target)
    X = np.full((N + 1, N + 1), np.inf)
    X[:N, :N] = graph.link
    if graph.first is not None:
        X[N, :N] = graph.first
        X[:N, N] = graph.last
        X[N, N] = 0.0
    return X


def _best_relocation(graph: Graph, order, nodes, size, X=None):
    """(gain, i, size, j): move order[i:i+size] to position j of the remaining order."""
    if X is None:
        X = _extended(graph)
    n = len(order)
    D = len(graph.target)
    closed = graph.first is None
    nodes = np.asarray(nodes)
    best = None
    for i in range(n - size + 1):
        if closed and i == 0:
            continue  # the closed tour keeps target order[0] first (rotation)
        a = nodes[i]
        b = nodes[i + size - 1]
        p_i = nodes[i - 1] if i > 0 else D
        q_i = nodes[i + size] if i + size < n else (nodes[0] if closed else D)
        # removal: prev -> a ... b -> next becomes prev -> next, neighbours keep headings
        removed = X[p_i, q_i] - X[p_i, a] - X[b, q_i]
        if not np.isfinite(removed):
            continue
        rest = np.concatenate([nodes[:i], nodes[i + size:]])
        # insertion between P[j] and Q[j], j = 0..m (0: after the start)
        P = np.concatenate([[rest[-1] if closed else D], rest])
        Q = np.concatenate([rest, [rest[0] if closed else D]])
        if size == 1:
            heads = graph.nodes[int(graph.target[a])]
            cost = X[np.ix_(P, heads)] + X[np.ix_(heads, Q)].T
            add = np.min(cost, axis=1) - X[P, Q]
        else:
            add = X[P, a] + X[b, Q] - X[P, Q]
        if closed:
            add[0] = np.inf  # equivalent to j = m in a cycle
        add[i] = np.inf  # back where it was
        j = int(np.argmin(add))
        gain = removed + add[j]
        if np.isfinite(gain) and (best is None or gain < best[0]):
            best = (float(gain), i, size, j)
    return best


# --- the driver -----------------------------------------------------------------------------


def default_headings(n: int, closed: bool = False) -> int:
    """Sampled headings per free target for ``n`` targets: 64 where Held–Karp solves the
    order exactly (:func:`exact_search`), 32 up to 12, 16 up to 50, 8 beyond (the LKH-3 graph
    has n x headings nodes).

    Why (``python benchmarks/bench_order_choices.py --studies headings``): with targets
    about 2 r apart, 32 headings misprice the legs enough to choose a wrong order (8
    targets, one instance of four: 13.8 % above the order that 64 headings find, after the
    chain; 64 and 128 agreed on all four, for twice the time of 32). LKH-3 does the
    opposite: on the Noon–Bean graph of 10–12 targets, 64 and 128 headings led it to orders
    up to 5 % and 22 % longer than 32 did (eight instances). At 10 targets, 16 headings led
    LKH-3 to an order 3.7 % above the exact optimum over 32 (one closed instance of four)."""
    if exact_search(n, closed):
        return 64
    return 32 if n <= 12 else (16 if n <= 50 else 8)


def choose_order(start, goal, targets: Sequence, radius: float, words, *, seed: int = 0,
                 time_limit: float | None = None, headings: int | None = None
                 ) -> tuple[list[int], float, np.ndarray]:
    """The order search: (order, length over the samples, the sampled heading per position).

    ``start=None`` (and so ``goal=None``) asks for a closed tour without depot.
    """
    words = parse_words(words)
    t0 = time.monotonic()
    deadline = None if time_limit is None else t0 + float(time_limit)
    n = len(targets)
    if headings is None:
        headings = default_headings(n, start is None)
    graph = build_graph(start, goal, targets, radius, words, headings)
    check_reachable(graph, targets, words)
    if n == 1:
        length, nodes = order_cost(graph, [0])
        return [0], length, graph.heading[nodes]
    if exact_search(n, start is None):
        length, order = exact_order(graph)
        if not np.isfinite(length):
            raise InvalidParameterError("words: no tour exists with these words through "
                                        "these targets")
    else:
        left = None if deadline is None else max(0.05, 0.3 * (deadline - time.monotonic()))
        order = _lkh_order(graph, seed, runs=1, time_limit=left)
        length, order = improve(graph, order, deadline)
        # anytime: while half the limit is left, more LKH-3 runs from other seeds
        run = 1
        while deadline is not None and deadline - time.monotonic() > 0.5 * float(time_limit):
            left = 0.3 * (deadline - time.monotonic())
            trial_length, trial = improve(graph, _lkh_order(graph, seed + run, runs=1,
                                                            time_limit=left), deadline)
            run += 1
            if trial_length < length:
                length, order = trial_length, trial
    length, nodes = order_cost(graph, order)
    return order, length, graph.heading[nodes]


def check_reachable(graph: Graph, targets: Sequence, words) -> None:
    """Refuse a target that no sampled leg reaches or leaves (only with restricted words)."""
    for i, nodes in enumerate(graph.nodes):
        into = graph.link[:, nodes]
        out = graph.link[nodes, :]
        if graph.first is not None:
            into = np.vstack([into, graph.first[None, nodes]])
            out = np.hstack([out, graph.last[nodes, None]])
        elif graph.n == 1:
            into = out = graph.loop[nodes]
        for what, costs in (("reaches", into), ("leaves", out)):
            if not np.isfinite(costs).any():
                t = targets[i]
                how = ("its heading" if t.heading is not None else
                       "its window" if t.window is not None else "any heading")
                raise InvalidParameterError(
                    f"targets[{i}]: no path with words {','.join(words)} {what} it with "
                    f"{how} (from the start, the goal or any other target)")


def check_search(seed, time_limit) -> None:
    """``seed`` an integer >= 0, ``time_limit`` None or a positive number of seconds."""
    if isinstance(seed, bool) or not isinstance(seed, int | np.integer) or seed < 0:
        raise InvalidParameterError(f"seed: expected an integer >= 0, got {seed!r}")
    if time_limit is not None:
        ok = isinstance(time_limit, int | float | np.integer | np.floating) and not isinstance(
            time_limit, bool) and np.isfinite(time_limit) and time_limit > 0
        if not ok:
            raise InvalidParameterError(f"time_limit: expected a positive number of seconds "
                                        f"or None, got {time_limit!r}")


def check_targets(targets: Sequence) -> None:
    """Refuse two targets that are the same (same point, segment and heading freedom)."""
    seen: dict[tuple, int] = {}
    for i, t in enumerate(targets):
        key = (float(t.x), float(t.y), float(t.within), float(t.approach), float(t.depart),
               t.heading,
               None if t.window is None else tuple(float(v) for v in t.window))
        if key in seen:
            raise InvalidParameterError(
                f"targets[{i}]: the same target as targets[{seen[key]}] ({t.x!r}, {t.y!r}); "
                "give each target once")
        seen[key] = i


def solve_ordered(start, goal, targets: Sequence, radius: float, *, order: str, seed: int,
                  time_limit: float | None, words, chain_options: dict, rounds: int = 3,
                  progress: Callable[[str], None] | None = None, bound: bool = True):
    """:func:`dubtour.solve_mission` for ``order="optimize"`` and for closed tours.

    ``start`` and ``goal`` are states or None (validated by the caller; ``goal=None`` with a
    start has already become the start). Returns a :class:`dubtour.MissionResult` whose
    ``targets``, ``headings`` and ``segments`` are in flight order and ``order`` maps them to
    the targets as given. ``progress``, if given, gets a line of text at each step.
    """
    def say(text: str) -> None:
        if progress is not None:
            progress(text)

    targets = list(targets)
    words = parse_words(words)
    check_search(seed, time_limit)
    deadline = None if time_limit is None else time.monotonic() + float(time_limit)
    if order == "optimize":
        check_targets(targets)
        closed = start is None
        say(f"order: {len(targets)} targets, {default_headings(len(targets), closed)} headings "
            "each; " + ("Held-Karp" if exact_search(len(targets), closed) else "LKH-3")
            + " on the samples")
        seq, sampled, alpha = choose_order(start, goal, targets, radius, words, seed=seed,
                                           time_limit=time_limit)
        say(f"order: {sampled:.9g} on the samples; continuous headings on that order")
        places = None
        if start is None and any(t.within > 0 for t in targets):
            graph = build_graph(start, goal, targets, radius, words, default_headings(
                len(targets), True))
            nodes = order_cost(graph, seq)[1]
            places, alpha = graph.position[nodes], graph.heading[nodes]
    else:
        seq = list(range(len(targets)))
        graph = build_graph(start, goal, targets, radius, words, 32)
        sampled, nodes = order_cost(graph, seq)
        alpha = graph.heading[nodes]
        places = graph.position[nodes]
    result = _chain(start, goal, [targets[i] for i in seq], radius, words, alpha,
                    chain_options, places)
    say(f"order: tour {result.length:.9g}")
    if order == "optimize" and len(targets) >= 3:
        # Where the targets are far apart for the radius, the Dubins order is nearly the
        # straight-line one, and the sampled graph (8 headings a target beyond 50) can miss
        # it: the best straight-line order, flown by the chain, is a candidate too.
        line = straight_line_order(start, goal, targets, seed)
        if line != seq:
            graph = build_graph(start, goal, targets, radius, words,
                                default_headings(len(targets), start is None))
            sampled_line, nodes = order_cost(graph, line)
            # the chain shortens a sampled tour by several per cent at most: an order whose
            # sampled tour is further off than that is not worth a chain solve
            if sampled_line < LINE_SLACK * result.length:
                candidate = _chain(start, goal, [targets[i] for i in line], radius, words,
                                   graph.heading[nodes], chain_options, graph.position[nodes])
                say(f"order: the best straight-line order: tour {candidate.length:.9g}")
                if candidate.length < result.length:
                    result, seq = candidate, line
        # The chain's continuous headings join the samples: the current tour is then a tour
        # of the graph, and moves priced there can only find shorter orders, which the chain
        # solves in turn while that helps.
        k = default_headings(len(targets), start is None)
        for _ in range(rounds):
            if deadline is not None and time.monotonic() > deadline:
                break
            extra = [np.zeros(0)] * len(targets)
            for pos, i in enumerate(seq):
                extra[i] = np.array([result.headings[pos]])
            graph = build_graph(start, goal, targets, radius, words, k, extra)
            length, trial = improve(graph, list(seq), deadline)
            tol = 1e-9 * max(1.0, result.length)
            if length >= result.length - tol or trial == seq:
                break
            nodes = order_cost(graph, trial)[1]
            candidate = _chain(start, goal, [targets[i] for i in trial], radius, words,
                               graph.heading[nodes], chain_options, graph.position[nodes])
            if candidate.length >= result.length - tol:
                break
            result, seq = candidate, trial
            say(f"order: moves on the chain's headings: tour {result.length:.9g}")
    # a bound carried by a sub-result holds for its sub-problem only (an order, or headings)
    result = dataclasses.replace(result, order=tuple(int(i) for i in seq), lower_bound=None,
                                 gap=None)
    if not bound:
        return result
    say("order: lower bound")
    if order == "optimize":
        return with_bound(result, _free_bound(start, goal, targets, radius, result.length))
    return with_bound(result, fixed_order_bound(start, goal, [targets[i] for i in seq],
                                                radius))


def _free_bound(start, goal, targets: Sequence, radius: float, length: float) -> float | None:
    """The bound over every order: the interval relaxation (:func:`free_order_bound`) and,
    with disk targets, the first-touch bound over every order
    (:func:`dubtour.bound_cells_hk.free_order_disk_bound`: Held-Karp over cells up to 10
    targets), the larger."""
    found = [free_order_bound(start, goal, targets, radius)]
    if any(float(t.within) > 0 for t in targets):
        found.append(free_order_disk_bound(start, goal, targets, radius, length))
    found = [v for v in found if v is not None]
    return max(found) if found else None


def _chain(start, goal, flown, radius, words, alpha, chain_options, places=None):
    """The chain solver on a fixed order, or the tour with headings ``alpha`` if shorter.
    ``places``: the sampled pass positions (used for a closed tour with disk targets)."""
    if start is None and any(t.within > 0 for t in flown):
        from .mission import closed_disks

        return closed_disks(flown, radius, words, np.column_stack([places, alpha]),
                            chain_options)
    if start is not None:
        result = _given(start, goal, flown, radius, words, chain_options)
        sampled_result = _fixed_headings(start, goal, flown, radius, words, alpha)
    else:
        result = _closed_chain(flown, radius, words, alpha, chain_options)
        sampled_result = _closed_fixed(flown, radius, words, alpha)
    if sampled_result is not None and sampled_result.length < result.length:
        result = sampled_result
    return result


def _given(start, goal, flown, radius, words, chain_options):
    from .mission import solve_mission

    return solve_mission(start, goal, flown, radius, words=words, bound=False, **chain_options)


def _fixed(t, alpha):
    return dataclasses.replace(t, heading=float(alpha), window=None)


def _fixed_headings(start, goal, flown, radius, words, alpha):
    """The mission with every heading fixed at ``alpha`` (the sampled tour itself)."""
    from .mission import solve_mission

    try:
        res = solve_mission(start, goal, [_fixed(t, a) for t, a in
                                          zip(flown, alpha, strict=True)], radius,
                            words=words, refine=False, bound=False)
    except InvalidParameterError:
        return None
    return dataclasses.replace(res, targets=list(flown))


def _closed_chain(flown, radius, words, alpha, chain_options):
    """A closed tour in a fixed order: the chain from the first target back to it.

    The first target's heading is held (the chain's start is its exit, the goal its entry)
    while the chain solver chooses the others; then the anchor moves to the middle of the
    tour, whose heading is held in turn, so the first target's heading is chosen too. Each
    step solves its sub-problem by the chain solver and keeps the tour if it is shorter.
    """
    from .mission import solve_mission

    n = len(flown)
    alpha = np.asarray(alpha, dtype=float).copy()
    best = None
    anchors = [0] if n == 1 else [0, n // 2]
    for anchor in anchors:
        rot = [(anchor + j) % n for j in range(n)]
        a = alpha[anchor]
        t = flown[anchor]
        u = np.array([np.cos(a), np.sin(a)])
        entry = np.array([t.x - t.approach * u[0], t.y - t.approach * u[1], a])
        exit_ = np.array([t.x + t.depart * u[0], t.y + t.depart * u[1], a])
        if n == 1:
            res = _closed_one(flown[0], radius, words, a)
        else:
            rest = [flown[i] for i in rot[1:]]
            part = solve_mission(exit_, entry, rest, radius, words=words, bound=False,
                                 **chain_options)
            res = _as_closed(flown, rot, [a] + list(part.headings), radius, words)
        if res is None:
            continue
        if best is None or res.length < best.length - 1e-12 * max(1.0, best.length):
            best = res
            alpha = np.asarray(best.headings, dtype=float).copy()
    if best is None:
        raise InvalidParameterError("words: no closed tour exists with these words through "
                                    "these targets")
    return best


def _closed_fixed(flown, radius, words, alpha):
    return _as_closed(flown, list(range(len(flown))), list(alpha), radius, words)


def _closed_one(t, radius, words, a):
    return _as_closed([t], [0], [a], radius, words)


def _as_closed(flown, rot, alpha_rot, radius, words):
    """The closed tour in flight order (from flown[0]) with headings given in ``rot`` order.

    Represented as a mission whose start and goal are both the first target's entry state:
    legs[0] is the empty path there, legs[-1] closes the tour.
    """
    from .mission import solve_mission

    n = len(flown)
    alpha = np.empty(n)
    for pos, i in enumerate(rot):
        alpha[i] = alpha_rot[pos]
    fixed = [_fixed(t, a) for t, a in zip(flown, alpha, strict=True)]
    t = flown[0]
    a = alpha[0] % TWO_PI
    entry = (t.x - t.approach * np.cos(a), t.y - t.approach * np.sin(a), a)
    try:
        res = solve_mission(entry, entry, fixed, radius, words=words, refine=False, bound=False)
    except InvalidParameterError:
        return None
    return dataclasses.replace(res, targets=list(flown))
