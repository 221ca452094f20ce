"""Certified lower bounds on tours through targets: heading intervals and link bounds.

Every target's allowed headings are covered by intervals; a link from an interval at one target
to one at the next is priced by a bound that holds for every pair of headings in them (the
floors of :func:`_link_bound`, and the Dubins interval problem of :func:`_interval_link`); a
shortest path through the intervals (fixed order, :func:`fixed_order_bound`) or Held–Karp over
them (any order, :func:`dubtour.order.free_order_bound`) is then at or below every tour.

The fixed order refines its intervals where the programme's optimum lies: each round splits
the interval each target's best path uses in two, prices the new links, and drops the
intervals whose best tour through them is longer than a tour flown (the shortest over the
centres of the live intervals: they cannot hold the optimum); every round's value is a bound.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass, fields

import numpy as np

from .dubins import shortest_length
from .interval import interval_shortest
from .motion import TWO_PI

BOUND_INTERVALS = 64
"""Heading intervals per free target (or window) in :func:`dubtour.order.bound_graph`."""


def _turn(h0, h1):
    return np.abs((h1 - h0 + np.pi) % TWO_PI - np.pi)


def _link_bound(radius, p0, h0, w0, r0, p1, h1, w1, r1):
    """The bound of :func:`bound_graph` for legs from (p0, h0 +- w0, position within r0) to
    (p1, h1 +- w1, within r1), broadcasting.

    With d the distance between the actual ends, phi the direction from one to the other, and
    a (b) how far the start (end) heading is from phi (wrapped to [0, pi]): the heading is at
    least a - s / r from phi at arc length s (curvature at most 1 / r), so
    d = integral of cos(heading - phi) ds <= r sin a + (L - r a) once L >= r a, and
    <= r sin a before. Hence L >= d + r (a - sin a) when d > r sin a; and with both ends,
    L >= d + r (a - sin a) + r (b - sin b) when d > r min(sin a + b, sin b + a) (which rules
    out L < r (a + b)). The lower ends of d, a and b over the intervals and disks go in
    (every step holds for any a' <= a): d >= |p1 - p0| - r0 - r1; phi is within
    asin((r0 + r1) / |p1 - p0|) of the centres' direction; a >= |h0 - phi| - w0 - that.
    """
    vx = p1[..., 0] - p0[..., 0]
    vy = p1[..., 1] - p0[..., 1]
    dc = np.hypot(vx, vy)
    spread = r0 + r1
    d = np.maximum(dc - spread, 0.0)
    with np.errstate(divide="ignore", invalid="ignore"):
        dphi = np.where(dc > spread, np.arcsin(np.clip(spread / np.where(dc > 0, dc, 1.0),
                                                       0.0, 1.0)), np.pi)
    phi = np.arctan2(vy, vx)
    a = np.clip(_turn(h0, phi) - w0 - dphi, 0.0, np.pi)
    b = np.clip(_turn(phi, h1) - w1 - dphi, 0.0, np.pi)
    r = radius
    ea = r * (a - np.sin(a))
    eb = r * (b - np.sin(b))
    rot = r * (_turn(h0, h1) - w0 - w1)
    one_a = np.where(d > r * np.sin(a), d + ea, 0.0)
    one_b = np.where(d > r * np.sin(b), d + eb, 0.0)
    both = np.where(d > r * np.minimum(np.sin(a) + b, np.sin(b) + a), d + ea + eb, 0.0)
    out = np.maximum(np.maximum(d, rot), np.maximum(np.maximum(one_a, one_b), both))
    return np.maximum(out, 0.0)


@dataclass
class _Intervals:
    """The bound's heading intervals as nodes: per node its target, centre c and half-width w;
    its entry A and exit B at c and how far they move over the interval (rho_a, rho_b); the
    target's point, approach la, depart lb and whether it is a disk. The start and goal, when
    given, are nodes of two more targets after the real ones (one heading each, no segment).
    ``nodes[i]``: target i's first intervals; ``spec`` the per-target data that prices more."""

    target: np.ndarray
    c: np.ndarray
    w: np.ndarray
    A: np.ndarray
    B: np.ndarray
    rho_a: np.ndarray
    rho_b: np.ndarray
    point: np.ndarray
    la: np.ndarray
    lb: np.ndarray
    disk: np.ndarray
    nodes: list[np.ndarray]
    spec: tuple
    start: np.ndarray | None = None
    goal: np.ndarray | None = None

    def grown(self, target: np.ndarray, c: np.ndarray, w: np.ndarray) -> _Intervals:
        """These nodes and more (targets, centres and half-widths), appended."""
        more = _node_table(self.spec, target, c, w)
        per_node = {f.name for f in fields(self)} - {"nodes", "spec", "start", "goal"}
        grown = {n: np.concatenate([getattr(self, n), getattr(more, n)]) for n in per_node}
        return _Intervals(**grown, nodes=self.nodes, spec=self.spec, start=self.start,
                          goal=self.goal)


def _node_table(spec, target, c, w) -> _Intervals:
    xy, la, lb, within = (a[target] for a in spec)
    u = np.stack([np.cos(c), np.sin(c)], axis=-1)
    chord = 2.0 * np.sin(np.minimum(w, np.pi / 2) / 2.0)
    # a disk target (within > 0, no segment) is passed anywhere within its radius
    return _Intervals(target, c, w, xy - la[:, None] * u, xy + lb[:, None] * u,
                      np.abs(la) * chord + within, np.abs(lb) * chord + within, xy, la, lb,
                      within > 0, [], spec)


def _intervals(targets: Sequence, k: int, start=None, goal=None) -> _Intervals:
    cs, ws = [], []
    for t in targets:
        lo, span = t.span()
        if t.heading is not None or span == 0.0:
            cs.append(np.array([lo % TWO_PI]))
            ws.append(np.zeros(1))
        else:
            span = min(span, TWO_PI)
            cs.append((lo + (np.arange(k) + 0.5) * span / k) % TWO_PI)
            ws.append(np.full(k, 0.5 * span / k))
    ends = [np.asarray(s, dtype=float) for s in (start, goal) if s is not None]
    cs += [s[2:3] for s in ends]
    ws += [np.zeros(1) for _ in ends]
    pad = [0.0] * len(ends)
    spec = (np.array([[t.x, t.y] for t in targets] + [s[:2] for s in ends], dtype=float)
            .reshape(-1, 2),
            np.array([t.approach for t in targets] + pad, dtype=float),
            np.array([t.depart for t in targets] + pad, dtype=float),
            np.array([float(t.within) for t in targets] + pad, dtype=float))
    target = np.concatenate([np.full(len(c), i) for i, c in enumerate(cs)])
    iv = _node_table(spec, target, np.concatenate(cs), np.concatenate(ws))
    nodes, at = [], 0
    for cc in cs:
        nodes.append(np.arange(at, at + len(cc)))
        at += len(cc)
    iv.nodes = nodes[:len(targets)]
    if ends:
        iv.start, iv.goal = nodes[len(targets)], nodes[len(targets) + 1]
    return iv


def _interval_link(radius, p0, c0, w0, p1, c1, w1, cut, skip):
    """The interval problem's bound of legs, broadcasting: the shortest path from point p0
    (heading within w0 of c0) to p1 (within w1 of c1), less ``cut`` and a margin for rounding;
    0 where ``skip``.

    The leg from the exit B(a) = p0 + depart u(a) to the entry A(b) = p1 - approach u(b),
    with the depart and approach segments before and after it, is a path from (p0, a) to
    (p1, b): so leg >= DIP - depart - approach (``cut``), for every a and b in the intervals.
    Not where the target is not on its segment (a look-ahead, depart < 0: the exit is before
    the target point, so the path does not pass it) nor for a disk: the floors alone there.
    The margin covers the rounding of the closed forms, whose worst case (square roots near
    tangencies) loses about the square root of the rounding unit times the scale.
    """
    shape = np.broadcast_shapes(p0.shape[:-1], np.shape(c0), np.shape(w0), p1.shape[:-1],
                                np.shape(c1), np.shape(w1))
    q0, q1 = np.empty(shape + (3,)), np.empty(shape + (3,))
    q0[..., :2], q0[..., 2] = p0, c0
    q1[..., :2], q1[..., 2] = p1, c1
    length = np.asarray(interval_shortest(q0, q1, radius, np.broadcast_to(w0, shape),
                                          np.broadcast_to(w1, shape)).length)
    far = max(float(np.max(np.abs(q0[..., :2]), initial=0.0)),
              float(np.max(np.abs(q1[..., :2]), initial=0.0)))
    margin = 1e-7 * np.sqrt(radius * (radius + far)) + 16e-12 * (length + far)
    return np.where(skip, 0.0, np.maximum(length - cut - margin, 0.0))


def _legs(radius, iv: _Intervals, a, b, interval_links: bool = True) -> np.ndarray:
    """Bounds of the legs from the exits of nodes ``a`` to the entries of nodes ``b`` (index
    arrays, broadcasting: (m, 1) and (1, m') give a matrix): the largest of the floors of
    :func:`_link_bound` and, with ``interval_links``, :func:`_interval_link`."""
    out = _link_bound(radius, iv.B[a], iv.c[a], iv.w[a], iv.rho_b[a], iv.A[b], iv.c[b],
                      iv.w[b], iv.rho_a[b])
    if interval_links:
        out = np.maximum(out, _interval_link(radius, iv.point[a], iv.c[a], iv.w[a],
                                             iv.point[b], iv.c[b], iv.w[b],
                                             iv.lb[a] + iv.la[b],
                                             iv.disk[a] | iv.disk[b] | (iv.lb[a] < 0)
                                             | (iv.la[b] < 0)))
    return out


def _certified(value: float) -> float | None:
    """A bound from floating-point sums, moved down by a margin for rounding."""
    if not np.isfinite(value):
        return None
    return float(value - 1e-12 * max(1.0, abs(value)) * 16)


FIXED_INTERVALS = 16
"""Heading intervals per free target (or window) that the fixed-order bound starts from."""


def refine_rounds(n: int) -> int:
    """Rounds of refinement of the fixed-order bound for ``n`` targets: 12 up to 100 targets,
    fewer beyond (at least 2), so that its cost grows no faster than n.

    >>> refine_rounds(50), refine_rounds(700)
    (12, 2)
    """
    return 12 if n <= 100 else max(2, 1200 // n)


SPLIT = 1
"""Nodes split per target and round: its best ones (by their least tour) that survive."""

REFINE_GAP = 1e-3
"""The refinement stops once the bound is this close (relative) to the tour it flies."""


@dataclass
class _Chain:
    """The fixed order's programme over intervals: layers of node ids (the start, each target's
    intervals, the goal; for a closed tour the first target's again at the end, the same
    nodes) and the link bounds between consecutive layers."""

    iv: _Intervals
    order: list[int]  # the target of each layer (-1: start, -2: goal)
    active: dict[int, np.ndarray]  # a target's live node ids, ascending
    legs: list[np.ndarray]
    closed: bool

    def layer(self, j: int) -> np.ndarray:
        t = self.order[j]
        return self.iv.start if t == -1 else self.iv.goal if t == -2 else self.active[t]

    def reprice(self, old: list[np.ndarray], radius: float, interval_links: bool) -> None:
        """Links between the layers as they are now: those of nodes that were there before
        (``old``: the layers' ids then) kept, the new ones priced in one batch."""
        ids = [self.layer(j) for j in range(len(self.order))]
        new_legs, wanted, slots = [], [], []
        for j, prev in enumerate(self.legs):
            rows, cols = ids[j], ids[j + 1]
            ri, ci = _positions(old[j], rows), _positions(old[j + 1], cols)
            m = np.full((len(rows), len(cols)), np.nan)
            kr, kc = ri >= 0, ci >= 0
            m[np.ix_(kr, kc)] = prev[np.ix_(ri[kr], ci[kc])]
            missing = np.argwhere(np.isnan(m))
            wanted.append((rows[missing[:, 0]], cols[missing[:, 1]]))
            slots.append(missing)
            new_legs.append(m)
        a = np.concatenate([w[0] for w in wanted])
        b = np.concatenate([w[1] for w in wanted])
        priced = _legs(radius, self.iv, a, b, interval_links) if len(a) else np.zeros(0)
        at = 0
        for m, missing in zip(new_legs, slots, strict=True):
            m[missing[:, 0], missing[:, 1]] = priced[at:at + len(missing)]
            at += len(missing)
        self.legs = new_legs

    def sweep(self) -> tuple[float, list[np.ndarray]]:
        """The programme's value and, per layer, the least tour through each of its nodes
        (forward and backward costs; a cycle has one source per node of its first layer)."""
        F = _forward(self.legs, self.closed)
        G = _forward([m.T for m in reversed(self.legs)], self.closed)[::-1]
        through = [np.min(f + g, axis=0) for f, g in zip(F, G, strict=True)]
        return float(np.min(through[0])), through

    def flown(self, radius: float) -> float:
        """The legs of the shortest tour flown at the centres of the live nodes (the kernel's
        lengths between them): a tour, so at or above the optimum."""
        iv = self.iv
        ids = [self.layer(j) for j in range(len(self.order))]
        a = np.concatenate([np.repeat(x, len(y)) for x, y in zip(ids[:-1], ids[1:], strict=True)])
        b = np.concatenate([np.tile(y, len(x)) for x, y in zip(ids[:-1], ids[1:], strict=True)])
        flat = shortest_length(np.column_stack([iv.B[a], iv.c[a]]),
                               np.column_stack([iv.A[b], iv.c[b]]), radius)
        legs = _split(flat, [(len(x), len(y)) for x, y in zip(ids[:-1], ids[1:], strict=True)])
        last = _forward(legs, self.closed)[-1]
        return float(np.min(np.diagonal(last)) if self.closed else last[0, 0])


def _forward(legs: list[np.ndarray], closed: bool) -> list[np.ndarray]:
    """Least costs from the first layer to each node of every layer, (sources, nodes): one
    source per node of the first layer for a cycle (which must come back to it), else one."""
    k0 = legs[0].shape[0]
    F = [np.where(np.eye(k0, dtype=bool), 0.0, np.inf) if closed else np.zeros((1, 1))]
    for m in legs:
        F.append(np.min(F[-1][:, :, None] + m[None], axis=1))
    return F


def _split(flat: np.ndarray, shapes: list[tuple[int, int]]) -> list[np.ndarray]:
    """``flat`` cut into consecutive matrices of these shapes."""
    ends = np.cumsum([0] + [r * c for r, c in shapes])
    return [flat[ends[i]:ends[i + 1]].reshape(shape) for i, shape in enumerate(shapes)]


def _positions(old: np.ndarray, new: np.ndarray) -> np.ndarray:
    """Where each of ``new`` is in ``old`` (both ascending), -1 where it is not."""
    at = np.minimum(np.searchsorted(old, new), len(old) - 1)
    return np.where(old[at] == new, at, -1)


def _chain(start, goal, flown: Sequence, radius: float, k: int, interval_links: bool) -> _Chain:
    iv = _intervals(flown, k, start, goal)
    n = len(flown)
    order = list(range(n)) + [0] if start is None else [-1, *range(n), -2]
    chain = _Chain(iv, order, {i: iv.nodes[i] for i in range(n)}, [], start is None)
    ids = [chain.layer(j) for j in range(len(order))]
    a = np.concatenate([np.repeat(x, len(y)) for x, y in zip(ids[:-1], ids[1:], strict=True)])
    b = np.concatenate([np.tile(y, len(x)) for x, y in zip(ids[:-1], ids[1:], strict=True)])
    chain.legs = _split(_legs(radius, iv, a, b, interval_links),
                        [(len(x), len(y)) for x, y in zip(ids[:-1], ids[1:], strict=True)])
    return chain


def _refine(chain: _Chain, through: list[np.ndarray], upper: float, radius: float,
            interval_links: bool) -> bool:
    """One round: drop every node whose least tour is above ``upper`` (the legs of a tour
    flown; it cannot hold the optimum), split in two each target's best node; False when no
    node can be split."""
    old = [chain.layer(j) for j in range(len(chain.order))]
    targets, centres, halves = [], [], []
    for j, t in enumerate(chain.order[:len(chain.order) - chain.closed]):
        if t < 0:
            continue
        ids, cost = old[j], through[j]
        keep = cost <= upper * (1 + 1e-9) + 1e-9
        keep[np.argmin(cost)] = True
        for v in np.argsort(cost)[:SPLIT]:
            w = chain.iv.w[ids[v]]
            if keep[v] and w > 1e-6:
                keep[v] = False
                targets += [t, t]
                centres += [chain.iv.c[ids[v]] - w / 2, chain.iv.c[ids[v]] + w / 2]
                halves += [w / 2, w / 2]
        chain.active[t] = ids[keep]
    if not targets:
        return False
    at = len(chain.iv.c)
    chain.iv = chain.iv.grown(np.array(targets), np.array(centres), np.array(halves))
    born = np.arange(at, at + len(targets))
    for t in sorted(set(targets)):
        chain.active[t] = np.concatenate([chain.active[t], born[np.array(targets) == t]])
    chain.reprice(old, radius, interval_links)
    return True


def fixed_order_bound(start, goal, flown: Sequence, radius: float, k: int = FIXED_INTERVALS,
                      *, interval_links: bool = True, rounds: int | None = None,
                      gap: float = REFINE_GAP) -> float | None:
    """A certified lower bound on every tour through ``flown`` in this order; ``start=None``
    for a closed tour.

    A shortest path through ``k`` heading intervals per free target, its links priced as in
    :func:`dubtour.order.bound_graph` (``interval_links=False``: the floors alone), then up
    to ``rounds`` rounds of refinement (module docstring; None: :func:`refine_rounds`) until
    the bound is within ``gap`` of a tour flown at the centres of its intervals.

    >>> from dubtour import Target
    >>> lb = fixed_order_bound((0, 0, 0), (10, 0, 0), [Target(5, 0)], 1.0)
    >>> 9.99 < lb <= 10.0
    True
    >>> # a U-turn through a point 1 r ahead (flown in 7.9278): the interval links see it,
    >>> # the floors (64 intervals, no refinement: the bound before the interval problem) not
    >>> args = ((0, 0, 0), (0, 0, np.pi), [Target(1, 0)], 1.0)
    >>> old = fixed_order_bound(*args, 64, interval_links=False, rounds=0)
    >>> f"{fixed_order_bound(*args):.2f}", f"{old:.2f}"
    ('7.91', '3.05')
    """
    seg = float(sum(t.approach + t.depart for t in flown))
    if start is None and len(flown) == 1:
        iv = _intervals(flown, k)
        a = iv.nodes[0]
        return _certified(float(np.min(_legs(radius, iv, a, a, interval_links))) + seg)
    chain = _chain(start, goal, flown, radius, k, interval_links)
    rounds = refine_rounds(len(flown)) if rounds is None else rounds
    best, upper = -np.inf, np.inf
    for r in range(rounds + 1):
        value, through = chain.sweep()
        best = max(best, value)
        if r == rounds or not np.isfinite(value):
            break
        upper = min(upper, chain.flown(radius))
        if upper - best <= gap * (upper + seg) or not _refine(chain, through, upper, radius,
                                                             interval_links):
            break
    return _certified(min(best, upper) + seg)  # (best <= upper unless a link bound is wrong)
