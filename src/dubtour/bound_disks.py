"""A tight certified lower bound for disk targets (issue 13), by the generalised Dubins
interval problem (:mod:`dubtour.gdip`) over cells: for a fixed order
(:func:`disk_order_bound`) and over every order of a few targets (:func:`free_disk_bound`).

Why it holds (the first-touch relaxation). Take any tour through the targets in this order,
passing target i at state T_i. Let P_1 be the first state of the tour in disk 1, and P_{i+1}
the first state at or after P_i in disk i+1 (it exists: T_{i+1} comes after T_i, which is not
before P_i). Either P_i is already in disk i+1, and P_{i+1} = P_i, or the tour enters disk i+1
from outside at P_{i+1}: then P_{i+1} is on its boundary, at some angle phi from the centre,
with its heading pointing in or along the edge, cos(h - phi) <= 0. The tour's length is at
least the sum of the shortest paths between consecutive P's. (A target with a heading window
or a fixed heading must be passed with an allowed heading, which the first touch need not
have: its P_i is a pass with an allowed heading, anywhere in the disk.)

The programme covers those states by *cells*, each a disk of positions x an interval of
headings: a free-heading disk's boundary arcs (the small disk round an arc's midpoint that holds
the arc, x headings within pi/2 + half the arc of the inward normal), a windowed disk's whole
disk x its window, a point target's point x its headings, the start and the goal. A layer per
target holds its cells and *copies* of the previous layer's cells that can lie in its disk
(P_{i+1} = P_i: a link of length 0 to the same cell). A link between cells is priced by the
GDIP between them less a rounding margin, at or below every path between states in them. So
the layered programme's value is at or below every tour's length.

Refinement. The cells of each layer's cheapest tours below the *target* (``upper``, a tour
known, less ``gap``) are split: an arc in two halves or its interval in two, a whole disk in
seven disks of half its radius or its interval in two, whichever is wider in length. The
programme is solved again. Cells whose least tour is above the target are dropped: no tour
below the target uses them, so every round's value is a bound as long as it is reported as at
most the target. The largest is kept. Links are priced lazily: a child's links start at its
parent's (a subset's GDIP is no smaller) or the cheap floors of :mod:`dubtour.bound`, and only
the links a tour below the target could use are priced by the GDIP.
"""

from __future__ import annotations

import itertools
import time
from collections.abc import Sequence
from dataclasses import dataclass, field

import numpy as np

from .bound import _link_bound, fixed_order_bound
from .gdip import gdip_shortest
from .motion import TWO_PI

ARCS = 8
"""Boundary arcs per free-heading disk in the first programme."""

HEADING_CELLS = 4
"""Heading intervals per arc (over its inward half turn), window or free point target."""

REFINE_GAP = 0.008
"""The refinement stops once the bound is this close (relative) to ``upper``."""

MAX_ROUNDS = 1000
"""Rounds of refinement at most."""

SPLIT = 6
"""Cells split per layer and round: those of its least tours below the bound wanted."""

SPLIT_RATIO = 0.35
"""A boundary cell is split in its arc where its disk's radius is at least this times r x
its interval's half-width, else in its interval. A cell's spread in position lets a tour
gain about twice its radius wherever it passes; its spread in heading gains r x the
half-width only where the tour turns there. (On the n = 20, delta = 1 instance of
benchmarks/bench_within.py, 0.35 reaches the target with 0.6 x the GDIP links of 1.)"""


def time_budget(n: int) -> float:
    """Seconds the refinement may take for ``n`` targets by default (it stops after the round
    that passes them): 0.5 + n / 4.

    >>> time_budget(20)
    5.5
    """
    return 0.5 + 0.25 * n


def applies(start, targets: Sequence) -> bool:
    """Whether :func:`disk_order_bound` handles this mission: an open or depot tour (a start
    state), with no approach or depart segments.

    >>> from dubtour import Target
    >>> applies((0, 0, 0), [Target(1, 2, within=0.5), Target(3, 0)])
    True
    >>> applies(None, [Target(1, 2, within=0.5)])
    False
    """
    return start is not None and all(t.approach == 0 and t.depart == 0 for t in targets)


def _wrap(x):
    return (x + np.pi) % TWO_PI - np.pi


@dataclass
class _Cells:
    """Every cell made so far (a growing table; a cell's id is its row): its disk (x, y, rho),
    heading interval (hc, hw), target (-1 start, -2 goal) and, for a boundary arc, the arc's
    centre angle and half-width (NaN otherwise)."""

    cols: dict[str, list[float]] = field(default_factory=lambda: {
        k: [] for k in ("x", "y", "rho", "hc", "hw", "target", "phi", "half", "parent",
                        "local")})
    count: dict[int, int] = field(default_factory=dict)  # cells made per target
    arrays: dict[str, np.ndarray] = field(default_factory=dict)  # the columns as arrays

    def add(self, **values) -> int:
        values.setdefault("parent", -1)
        t = int(values["target"])
        values["local"] = self.count.get(t, 0)
        self.count[t] = values["local"] + 1
        for k, col in self.cols.items():
            col.append(float(values.get(k, np.nan)))
        return len(self.cols["x"]) - 1

    def __getitem__(self, k: str) -> np.ndarray:
        col = self.cols[k]
        arr = self.arrays.get(k)
        if arr is None or len(arr) != len(col):
            arr = self.arrays[k] = np.asarray(col)
        return arr

    def get(self, i: int, k: str) -> float:
        return self.cols[k][i]


@dataclass
class _Spec:
    """Per target: centre, disk radius delta, and the heading set (lo, span; 2 pi: free)."""

    xy: np.ndarray
    delta: np.ndarray
    lo: np.ndarray
    span: np.ndarray

    def free(self, t: int) -> bool:
        return self.span[t] >= TWO_PI


def _intersect(c1, w1, c2, w2):
    """The interval common to (c1 +- w1) and (c2 +- w2), both narrower than a half turn
    together with their offset (one piece); None if empty."""
    d = float(_wrap(c2 - c1))
    lo, hi = max(-w1, d - w2), min(w1, d + w2)
    if lo > hi:
        return None
    return c1 + 0.5 * (lo + hi), 0.5 * (hi - lo)


def _arc_cell(cells: _Cells, spec: _Spec, t: int, phi: float, half: float, hc: float,
              hw: float, parent: int = -1) -> int | None:
    """A boundary arc's cell: the disk round its midpoint holding the arc, the headings of
    (hc +- hw) within pi/2 + half of the inward normal (None if none)."""
    inward = _intersect(phi + np.pi, 0.5 * np.pi + half, hc, hw) if hw < np.pi else (
        phi + np.pi, 0.5 * np.pi + half)
    if inward is None:
        return None
    d = spec.delta[t]
    x, y = spec.xy[t] + d * np.array([np.cos(phi), np.sin(phi)])
    # every point of the arc is within 2 delta sin(half / 2) of its midpoint (a chord)
    rho = 2.0 * d * np.sin(0.5 * half) * (1.0 + 1e-12) + 1e-15 * (1.0 + d)
    return cells.add(x=x, y=y, rho=rho, hc=inward[0], hw=inward[1], target=t, phi=phi,
                     half=half, parent=parent)


def _own_cells(cells: _Cells, spec: _Spec, t: int) -> list[int]:
    """Target t's first cells."""
    k = HEADING_CELLS
    if spec.delta[t] > 0 and spec.free(t):
        out = []
        half = np.pi / ARCS
        wide = 0.5 * np.pi + half
        for j in range(ARCS):
            phi = (j + 0.5) * 2.0 * half
            for m in range(k):
                hc = phi + np.pi - wide + (m + 0.5) * 2.0 * wide / k
                out.append(_arc_cell(cells, spec, t, phi, half, hc, wide / k))
        return [i for i in out if i is not None]
    x, y = spec.xy[t]
    if spec.span[t] == 0.0:
        return [cells.add(x=x, y=y, rho=spec.delta[t], hc=spec.lo[t], hw=0.0, target=t)]
    span = min(spec.span[t], TWO_PI)
    return [cells.add(x=x, y=y, rho=spec.delta[t], hc=spec.lo[t] + (m + 0.5) * span / k,
                      hw=0.5 * span / k, target=t) for m in range(k)]


def _seven(x: float, y: float, rho: float) -> list[tuple[float, float, float]]:
    """Seven disks of half the radius that cover the disk (x, y, rho): one at its centre and
    six at sqrt(3)/2 rho round it (the least radius for seven, Kershner / Bezdek); the
    radius is raised a little for rounding."""
    half = 0.5 * rho * (1.0 + 1e-9) + 1e-15 * (1.0 + abs(x) + abs(y))
    ring = [(x + 0.5 * np.sqrt(3.0) * rho * np.cos(k * np.pi / 3),
             y + 0.5 * np.sqrt(3.0) * rho * np.sin(k * np.pi / 3), half) for k in range(6)]
    return [(x, y, half), *ring]


def _split(cells: _Cells, spec: _Spec, i: int, radius: float) -> list[int]:
    """A cell's children, which cover it: an arc in halves or its interval in halves (the
    arc where its disk's radius is at least :data:`SPLIT_RATIO` x r x the interval's
    half-width), a disk cell's disk in seven or its interval in halves, whichever is wider in
    length (the disk's radius against r times the half-width). [] if nothing splits."""
    hc, hw = cells.get(i, "hc"), cells.get(i, "hw")
    t = int(cells.get(i, "target"))
    heads = [(hc - hw / 2, hw / 2), (hc + hw / 2, hw / 2)] if hw > 1e-7 else [(hc, hw)]
    phi, half = cells.get(i, "phi"), cells.get(i, "half")
    if np.isnan(phi):
        x, y, rho = (cells.get(i, k) for k in ("x", "y", "rho"))
        if rho > 1e-7 and (len(heads) == 1 or rho >= radius * hw):
            return [cells.add(x=cx, y=cy, rho=r, hc=hc, hw=hw, target=t, parent=i)
                    for cx, cy, r in _seven(x, y, rho)]
        if len(heads) == 1:
            return []
        return [cells.add(x=x, y=y, rho=rho, hc=c, hw=w, target=t, parent=i) for c, w in heads]
    arcs = [(phi - half / 2, half / 2), (phi + half / 2, half / 2)] if half > 1e-7 else [
        (phi, half)]
    if len(arcs) == 1 and len(heads) == 1:
        return []
    # the arc's disk radius against the turn's arc r hw, weighted (SPLIT_RATIO)
    if len(arcs) == 2 and len(heads) == 2:
        if cells.get(i, "rho") >= SPLIT_RATIO * radius * hw:
            heads = [(hc, hw)]
        else:
            arcs = [(phi, half)]
    out = [_arc_cell(cells, spec, t, p, h, c, w, i) for p, h in arcs for c, w in heads]
    return [j for j in out if j is not None]


@dataclass
class _Layer:
    ids: np.ndarray  # cell ids
    origin: np.ndarray  # for a copy, its position in the previous layer; -1 for own cells


def _can_lie_in(cells: _Cells, spec: _Spec, ids: np.ndarray, t: int) -> np.ndarray:
    """Can a state of each cell be in disk t, with a heading target t allows?"""
    dx = cells["x"][ids] - spec.xy[t, 0]
    dy = cells["y"][ids] - spec.xy[t, 1]
    near = np.hypot(dx, dy) <= cells["rho"][ids] + spec.delta[t] + 1e-12 * (1 + spec.delta[t])
    if spec.free(t):
        return near
    centre = spec.lo[t] + 0.5 * spec.span[t]
    off = np.abs(_wrap(cells["hc"][ids] - centre))
    return near & (off <= cells["hw"][ids] + 0.5 * spec.span[t] + 1e-12)


def _layers(cells: _Cells, spec: _Spec, own: list[np.ndarray], start: int, goal: int
            ) -> list[_Layer]:
    layers = [_Layer(np.array([start]), np.array([-1]))]
    for t, ids in enumerate(own):
        prev = layers[-1].ids
        copies = np.flatnonzero(_can_lie_in(cells, spec, prev, t)) if spec.delta[t] > 0 else \
            np.zeros(0, dtype=int)
        layers.append(_Layer(np.concatenate([ids, prev[copies]]).astype(int),
                             np.concatenate([np.full(len(ids), -1), copies]).astype(int)))
    layers.append(_Layer(np.array([goal]), np.array([-1])))
    return layers


@dataclass
class _Prices:
    """Link floors between cells: first the cheap floors of :func:`dubtour.bound._link_bound`
    (raised to the parents' links), then, for the pairs that a tour below the target could
    use, the GDIP (``exact``). Both are at or below every path between the cells, so a
    programme over any mix of them is a bound. Kept per pair of targets, as a matrix over the
    cells' indices within their targets, with a state (0: not priced yet, 1: a cheap floor,
    2: the GDIP) and the path each GDIP value was found on (1 + an index into ``ends``; 0:
    none). The blocks start at zero (memory the system hands out untouched: a block's rows
    and columns are all the cells ever made, most of whose pairs are never priced).

    A child's link is its parent's GDIP value, found without the GDIP, where the parent's path
    starts and ends in the child's cells (:meth:`_reuse`): the child's GDIP is at least its
    parent's (its states are the parent's) and at most that path's length."""

    cells: _Cells
    radius: float
    blocks: dict[tuple[int, int], list[np.ndarray]] = field(default_factory=dict)
    gdip_pairs: int = 0
    reused_pairs: int = 0
    # x0 y0 h0 x1 y1 h1 of each path, in single precision (only for :meth:`_reuse`'s test)
    ends: np.ndarray = field(default_factory=lambda: np.empty((0, 6), dtype=np.float32))
    n_ends: int = 0

    def _groups(self, a: np.ndarray, b: np.ndarray):
        """(block, rows, columns, positions) of the pairs (a[i], b[i]), per pair of targets,
        each block grown to hold them."""
        c = self.cells
        ta, tb = c["target"][a].astype(int), c["target"][b].astype(int)
        ia, ib = c["local"][a].astype(int), c["local"][b].astype(int)
        pair = ta * 65536 + tb
        order = np.argsort(pair, kind="stable")
        cuts = np.flatnonzero(np.diff(pair[order])) + 1
        for at in np.split(order, cuts) if len(order) else []:
            block = self._block((int(ta[at[0]]), int(tb[at[0]])), ia[at].max() + 1,
                                ib[at].max() + 1)
            yield block, ia[at], ib[at], at

    def _block(self, key: tuple[int, int], rows: int, cols: int) -> list[np.ndarray]:
        """The block of a pair of targets: floors, states and path indices."""
        block = self.blocks.get(key)
        if block is None or block[0].shape[0] < rows or block[0].shape[1] < cols:
            old = block
            have = old[0].shape if old else (0, 0)
            # each side doubled only where it is too small (both at once grew blocks to
            # hundreds of MB in a free order, and their first touch dominated its time)
            shape = tuple(h if n <= h else max(n, 2 * h) for n, h in zip((rows, cols), have,
                                                                          strict=True))
            block = [np.zeros(shape), np.zeros(shape, dtype=np.uint8),
                     np.zeros(shape, dtype=np.int32)]
            if old:
                r, k = old[0].shape
                for new, was in zip(block, old, strict=True):
                    new[:r, :k] = was
            self.blocks[key] = block
        return block

    def lookup(self, a: np.ndarray, b: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """Floors and exact flags of pairs (a[i], b[i]), pricing the new ones cheaply."""
        vals, exact = np.empty(len(a)), np.empty(len(a), dtype=bool)
        for block, r, k, at in self._groups(a, b):
            v, state = block[0][r, k], block[1][r, k]
            new = state == 0
            if np.any(new):
                v[new] = self._floors(a[at[new]], b[at[new]])
                block[0][r[new], k[new]] = v[new]
                block[1][r[new], k[new]] = 1
            vals[at], exact[at] = v, state == 2
        return vals, exact

    def known(self, a: np.ndarray, b: np.ndarray) -> np.ndarray:
        """The values of pairs priced already (NaN for the others)."""
        out = np.full(len(a), np.nan)
        for block, r, k, at in self._groups(a, b):
            out[at] = np.where(block[1][r, k] > 0, block[0][r, k], np.nan)
        return out

    def make_exact(self, a: np.ndarray, b: np.ndarray) -> None:
        """Price the pairs (a[i], b[i]) by the GDIP (or a parent's path, :meth:`_reuse`), the
        GDIP in one batch."""
        todo = []
        for block, r, k, at in self._groups(a, b):
            new = block[1][r, k] != 2
            if not np.any(new):
                continue
            r, k, at = r[new], k[new], at[new]
            block[0][r, k] = np.where(block[1][r, k] > 0, block[0][r, k], 0.0)
            block[1][r, k] = 2
            new = ~self._reuse(block, r, k, a[at], b[at])
            if np.any(new):
                todo.append((block, r[new], k[new], at[new]))
        if not todo:
            return
        at = np.concatenate([t[3] for t in todo])
        value, ends = self._gdip(a[at], b[at])
        index = self._store(ends)
        lo = 0
        for block, r, k, _ in todo:
            hi = lo + len(r)
            block[0][r, k] = np.fmax(block[0][r, k], value[lo:hi])
            block[2][r, k] = index[lo:hi] + 1
            lo = hi
        self.gdip_pairs += len(at)

    def _store(self, ends: np.ndarray) -> np.ndarray:
        """Keep paths' end states; their indices into ``ends``."""
        m = self.n_ends + len(ends)
        if m > len(self.ends):
            grown = np.empty((max(m, 2 * len(self.ends), 1 << 14), 6), dtype=np.float32)
            grown[:self.n_ends] = self.ends[:self.n_ends]
            self.ends = grown
        self.ends[self.n_ends:m] = ends
        self.n_ends = m
        return np.arange(m - len(ends), m, dtype=np.int32)

    def _reuse(self, block: list[np.ndarray], r: np.ndarray, k: np.ndarray, a: np.ndarray,
               b: np.ndarray) -> np.ndarray:
        """Price the pairs whose parents' pair (either or both ends the parent) was priced on
        a path that starts in a's cell and ends in b's: the child's GDIP is that path's
        length, at least the parent's value (taken). Which were priced so."""
        c = self.cells
        parent = c["parent"][np.concatenate([a, b])].astype(int)
        pa, pb = parent[:len(a)], parent[len(a):]
        la = np.where(pa >= 0, c["local"][np.maximum(pa, 0)], -1).astype(int)
        lb = np.where(pb >= 0, c["local"][np.maximum(pb, 0)], -1).astype(int)
        done = np.zeros(len(a), dtype=bool)
        for u, v in ((la, k), (r, lb), (la, lb)):
            try_ = ~done & (u >= 0) & (v >= 0)
            if not np.any(try_):
                continue
            idx = np.full(len(a), -1, dtype=np.int32)
            idx[try_] = block[2][u[try_], v[try_]] - 1
            hit = idx >= 0
            ends = self.ends[idx[hit]]
            ok = _holds(c, a[hit], ends[:, :3]) & _holds(c, b[hit], ends[:, 3:])
            hit[hit] = ok
            block[0][r[hit], k[hit]] = np.fmax(block[0][r[hit], k[hit]],
                                               block[0][u[hit], v[hit]])
            block[2][r[hit], k[hit]] = idx[hit] + 1
            done |= hit
        self.reused_pairs += int(done.sum())
        return done

    def _ends(self, i: np.ndarray, j: np.ndarray):
        c = self.cells
        return [np.column_stack([c["x"][k], c["y"][k], c["hc"][k]]) for k in (i, j)] + [
            c["rho"][i], c["rho"][j], np.minimum(c["hw"][i], np.pi),
            np.minimum(c["hw"][j], np.pi)]

    def _floors(self, i: np.ndarray, j: np.ndarray) -> np.ndarray:
        """The cheap floors, raised to the links of the cells' parents where those are
        known: a cell is inside its parent, so a link from it is at least the parent's."""
        q0, q1, d0, d1, w0, w1 = self._ends(i, j)
        out = _link_bound(self.radius, q0[:, :2], q0[:, 2], w0, d0, q1[:, :2], q1[:, 2], w1, d1)
        out = np.maximum(out * (1.0 - 1e-12) - 1e-12, 0.0)
        parent = self.cells["parent"].astype(int)
        pi, pj = np.where(parent[i] >= 0, parent[i], i), np.where(parent[j] >= 0, parent[j], j)
        for u, v in ((pi, j), (i, pj), (pi, pj)):
            out = np.fmax(out, self.known(u, v))
        return out

    def _gdip(self, i: np.ndarray, j: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """The GDIP values of the pairs less a rounding margin, and the end states (x0, y0,
        h0, x1, y1, h1) of the paths that attain them."""
        if len(i) == 0:
            return np.zeros(0), np.zeros((0, 6))
        q0, q1, d0, d1, w0, w1 = self._ends(i, j)
        g = gdip_shortest(q0, q1, self.radius, d0, d1, w0, w1)
        far = max(float(np.abs(q0[:, :2]).max()), float(np.abs(q1[:, :2]).max()))
        r = self.radius
        length = np.asarray(g.length)
        margin = 1e-7 * np.sqrt(r * (r + far)) + 16e-12 * (length + far)
        return np.maximum(length - margin, 0.0), np.hstack([g.start, g.goal])


def _holds(cells: _Cells, ids: np.ndarray, states: np.ndarray) -> np.ndarray:
    """Whether each state (x, y, heading; single precision) is in its cell's disk and
    interval, to 1e-6 (a state a little outside only makes a link a little lower than it
    could be: its value is still the parent's, at or below the child's GDIP)."""
    x, y = cells["x"][ids], cells["y"][ids]
    near = np.hypot(states[:, 0] - x, states[:, 1] - y) <= \
        cells["rho"][ids] * (1.0 + 1e-9) + 1e-6 * (1.0 + np.abs(x) + np.abs(y))
    hw = cells["hw"][ids]
    return near & ((hw >= np.pi) | (np.abs(_wrap(states[:, 2] - cells["hc"][ids])) <=
                                    hw + 1e-6))


@dataclass
class _Programme:
    """The layers' link matrices and which of their entries are GDIP-priced."""

    layers: list[_Layer]
    legs: list[np.ndarray]
    exact: list[np.ndarray]


def _programme(layers: list[_Layer], prices: _Prices) -> _Programme:
    legs, exact = [], []
    for la, lb in zip(layers[:-1], layers[1:], strict=True):
        own = lb.origin < 0
        m = np.full((len(la.ids), len(lb.ids)), np.inf)
        e = np.ones(m.shape, dtype=bool)
        cols = np.flatnonzero(own)
        A, B = np.meshgrid(la.ids, lb.ids[cols], indexing="ij")
        v, x = prices.lookup(A.ravel(), B.ravel())
        m[:, cols] = v.reshape(A.shape)
        e[:, cols] = x.reshape(A.shape)
        for col in np.flatnonzero(~own):  # a copy: 0 from its origin, no other way in
            m[lb.origin[col], col] = 0.0
        legs.append(m)
        exact.append(e)
    return _Programme(layers, legs, exact)


def _solve(prog: _Programme, prices: _Prices, target: float) -> tuple[float, list[np.ndarray]]:
    """The programme's value and through-costs once every link a tour below ``target`` could
    use is GDIP-priced (the cheap floors only raise to it, so the others stay above)."""
    while True:
        F, G = _costs(prog.legs)
        a_all, b_all, where = [], [], []
        for j, (m, e) in enumerate(zip(prog.legs, prog.exact, strict=True)):
            need = ~e & (F[j][:, None] + m + G[j + 1][None, :] < target)
            r, c = np.nonzero(need)
            if len(r):
                a_all.append(prog.layers[j].ids[r])
                b_all.append(prog.layers[j + 1].ids[c])
                where.append((j, r, c))
        if not where:
            return float(F[-1][0]), [f + g for f, g in zip(F, G, strict=True)]
        prices.make_exact(np.concatenate(a_all), np.concatenate(b_all))
        for (j, r, c), a, b in zip(where, a_all, b_all, strict=True):
            v, _ = prices.lookup(a, b)
            prog.legs[j][r, c] = v
            prog.exact[j][r, c] = True


def _costs(legs: list[np.ndarray]) -> tuple[list[np.ndarray], list[np.ndarray]]:
    """Least costs from the start to each node (F) and from each node to the goal (G). A layer
    can be empty (refinement drops the cells every tour through which is above the target,
    and with them the copies they gave): then no node has a way through (inf)."""
    F = [np.zeros(1)]
    for m in legs:
        F.append(np.min(F[-1][:, None] + m, axis=0, initial=np.inf))
    G = [np.zeros(1)]
    for m in reversed(legs):
        G.append(np.min(m + G[-1][None, :], axis=1, initial=np.inf))
    G.reverse()
    return F, G


def _spec(targets: Sequence) -> _Spec:
    spans = [t.span() for t in targets]
    return _Spec(np.array([[t.x, t.y] for t in targets], dtype=float).reshape(-1, 2),
                 np.array([float(t.within) for t in targets]),
                 np.array([s[0] for s in spans]), np.array([s[1] for s in spans]))


def _own_of(layers: list[_Layer], j: int, k: int) -> tuple[int, int]:
    """The own cell behind node k of layer j (a copy's origin, followed back): (layer, id)."""
    while layers[j].origin[k] >= 0:
        k = int(layers[j].origin[k])
        j -= 1
    return j, int(layers[j].ids[k])


def _first_cells(start, goal, targets: Sequence
                 ) -> tuple[_Spec, _Cells, int, int, list[np.ndarray]]:
    """What every first-touch programme starts from: the targets' spec, the cells, the ids of
    the start's and the goal's cells (radius 0, their one heading; the goal is the start for a
    tour back to it) and each target's own first cells."""
    spec = _spec(targets)
    cells = _Cells()
    q0, q1 = (np.asarray(q, dtype=float) for q in (start, start if goal is None else goal))
    s = cells.add(x=q0[0], y=q0[1], rho=0.0, hc=q0[2], hw=0.0, target=-1)
    g = cells.add(x=q1[0], y=q1[1], rho=0.0, hc=q1[2], hw=0.0, target=-2)
    own = [np.array(_own_cells(cells, spec, t), dtype=int) for t in range(len(targets))]
    return spec, cells, s, g, own


def disk_order_bound(start, goal, targets: Sequence, radius: float, upper: float, *,
                     gap: float = REFINE_GAP, rounds: int = MAX_ROUNDS,
                     time_limit: float | None = None) -> float | None:
    """A certified lower bound on every tour from ``start`` to ``goal`` (states) through
    ``targets`` in this order (disks, windows and points mixed; no segments; ``goal=None``:
    back to the start), by the
    first-touch programme over GDIP cells (module docstring), refined until it is within
    ``gap`` of ``upper`` (the length of a tour known), ``rounds`` rounds or ``time_limit``
    seconds (None: :func:`time_budget`). None where it does not apply (:func:`applies`).

    >>> from dubtour import Target
    >>> ts = [Target(4, 1, within=0.5), Target(8, -1, within=0.5)]
    >>> lb = disk_order_bound((0, 0, 0), (12, 0, 0), ts, 1.0, upper=12.25)
    >>> 11.9 < lb <= 12.25
    True
    """
    if not applies(start, targets):
        return None
    t0 = time.monotonic()
    if time_limit is None:
        time_limit = time_budget(len(targets))
    spec, cells, s, g, own = _first_cells(start, goal, targets)
    prices = _Prices(cells, float(radius))
    best = -np.inf
    for r in range(rounds + 1):
        layers = _layers(cells, spec, own, s, g)
        value, through = _solve(_programme(layers, prices), prices, upper * (1.0 - gap))
        best = max(best, value)
        if (r == rounds or best >= upper * (1.0 - gap) or not np.isfinite(value)
                or time.monotonic() - t0 > time_limit):
            break
        own = _refined(cells, spec, layers, own, through, upper, float(radius), gap)
        if own is None:
            break
    value = min(best, upper * (1.0 - gap))
    if not np.isfinite(value):
        return None
    return float(value - 16e-12 * max(1.0, abs(value)))


def _refined(cells: _Cells, spec: _Spec, layers: list[_Layer], own: list[np.ndarray],
             through: list[np.ndarray], upper: float, radius: float, gap: float
             ) -> list[np.ndarray] | None:
    """Each target's cells after one round: those whose least tour is above ``upper`` dropped,
    the own cell behind each layer's best node replaced by its children. None if no cell
    splits."""
    # every cell whose least tour is below the bound wanted must be split for the bound to
    # reach it (the cheapest SPLIT of them per layer); the others are dropped (module
    # docstring: the bound stops at target)
    target = upper * (1.0 - gap)
    live = [set(ids.tolist()) for ids in own]
    for j, layer in enumerate(layers[1:-1], start=1):
        cost = through[j]
        for k in np.flatnonzero((cost > target) & (layer.origin < 0)):
            live[j - 1].discard(int(layer.ids[k]))
    split = False
    for j in range(1, len(layers) - 1):
        for k in np.argsort(through[j])[:SPLIT]:
            if through[j][k] > target:
                break
            lj, cid = _own_of(layers, j, int(k))
            t = lj - 1
            if t < 0 or cid not in live[t]:
                continue
            children = _split(cells, spec, cid, radius)
            if children:
                live[t].discard(cid)
                live[t].update(children)
                split = True
    if not split:
        return None
    return [np.array(sorted(ids), dtype=int) for ids in live]


def disk_bound(start, goal, targets: Sequence, radius: float, upper: float) -> float | None:
    """The certified lower bound :func:`dubtour.solve_mission` reports for a fixed order with
    disk targets: the larger of :func:`disk_order_bound` (where it applies) and the interval
    relaxation widened by the disks (:func:`dubtour.bound.fixed_order_bound`; closed tours
    and segments), both bounds.

    >>> from dubtour import Target
    >>> ts = [Target(4, 1, within=0.5), Target(8, -1, within=0.5)]
    >>> old = fixed_order_bound((0, 0, 0), (12, 0, 0), ts, 1.0)
    >>> new = disk_bound((0, 0, 0), (12, 0, 0), ts, 1.0, upper=12.25)
    >>> bool(old <= new <= 12.25)
    True
    """
    old = fixed_order_bound(start, goal, targets, radius)
    new = disk_order_bound(start, goal, targets, radius, upper) if applies(start, targets) \
        else None
    found = [v for v in (old, new) if v is not None]
    return max(found) if found else None


FREE_TARGETS = 6
"""Targets up to which :func:`free_disk_bound` enumerates every order (6! = 720)."""


@dataclass
class _OrderState:
    """One order's programme in :func:`free_disk_bound`: its targets' data in that order, its
    cells per position, and the best value its rounds reached."""

    order: tuple[int, ...]
    spec: _Spec
    own: list[np.ndarray]
    best: float = -np.inf
    layers: list[_Layer] | None = None
    through: list[np.ndarray] | None = None
    done: bool = False


def free_disk_bound(start, goal, targets: Sequence, radius: float, upper: float, *,
                    gap: float = REFINE_GAP, time_limit: float | None = None) -> float | None:
    """A certified lower bound on every tour from ``start`` to ``goal`` through ``targets``
    in *any* order: the least over every order of its first-touch bound
    (:func:`disk_order_bound`), for at most :data:`FREE_TARGETS` targets (None beyond, or
    where :func:`applies` says no). ``upper`` is the length of a tour in some order.

    Every order starts from the same cells, and the links between cells (one pair of targets
    each, whatever the order) are priced once for all of them. The order with the least
    bound is refined, one round at a time, until every order's bound reaches the target
    (``upper`` less ``gap``), or ``time_limit`` seconds (None: twice :func:`time_budget`).

    >>> from dubtour import Target
    >>> ts = [Target(8, -1, within=0.5), Target(4, 1, within=0.5)]  # the best order is 1, 0
    >>> lb = free_disk_bound((0, 0, 0), (12, 0, 0), ts, 1.0, upper=12.25)
    >>> 11.9 < lb <= 12.25
    True
    """
    n = len(targets)
    if not applies(start, targets) or n > FREE_TARGETS or n == 0:
        return None
    t0 = time.monotonic()
    if time_limit is None:
        time_limit = 2.0 * time_budget(n)
    target = upper * (1.0 - gap)
    spec, cells, s, g, first = _first_cells(start, goal, targets)
    prices = _Prices(cells, float(radius))

    def solve(st: _OrderState) -> None:
        st.layers = _layers(cells, st.spec, st.own, s, g)
        value, st.through = _solve(_programme(st.layers, prices), prices, target)
        st.best = max(st.best, value)

    states = []
    for order in itertools.permutations(range(n)):
        idx = np.array(order)
        st = _OrderState(order, _Spec(spec.xy[idx], spec.delta[idx], spec.lo[idx],
                                      spec.span[idx]), [first[t] for t in order])
        solve(st)
        states.append(st)
    while time.monotonic() - t0 <= time_limit:
        st = min(states, key=lambda x: x.best)
        if st.best >= target or st.done or not np.isfinite(st.best):
            break
        own = _refined(cells, spec, st.layers, st.own, st.through, upper, float(radius), gap)
        if own is None:
            st.done = True
            continue
        st.own = own
        solve(st)
    value = min(min(x.best for x in states), target)
    if not np.isfinite(value):
        return None
    return float(value - 16e-12 * max(1.0, abs(value)))
