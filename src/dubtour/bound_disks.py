"""A tight certified lower bound for a fixed order of disk targets (issue 13), by the
generalised Dubins interval problem (:mod:`dubtour.gdip`) over cells.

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

Refinement. The cells each layer's best path uses are split (the arc in two halves, the heading
interval in two) and the programme solved again; cells whose least tour is above a tour known
(``upper``) are dropped (no tour at or below ``upper`` uses them). Every round's value is a
bound; the largest is kept (at most ``upper``).
"""

from __future__ import annotations

import time
from collections.abc import Sequence
from dataclasses import dataclass, field

import numpy as np

from .gdip import gdip_shortest
from .motion import TWO_PI

ARCS = 8
"""Boundary arcs per free-heading disk in the first programme."""

HEADING_CELLS = 4
"""Heading intervals per arc (over its inward half turn), window or free point target."""

REFINE_GAP = 0.004
"""The refinement stops once the bound is this close (relative) to ``upper``."""

MAX_ROUNDS = 40
SPLIT = 3
"""Cells split per layer and round: those of its least tours."""
TIME_LIMIT = 6.0
_DEBUG = False
"""Seconds the refinement may take (it stops after the round that passes them)."""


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
        k: [] for k in ("x", "y", "rho", "hc", "hw", "target", "phi", "half")})

    def add(self, **values) -> int:
        for k, col in self.cols.items():
            col.append(float(values.get(k, np.nan)))
        return len(self.cols["x"]) - 1

    def __getitem__(self, k: str) -> np.ndarray:
        return np.asarray(self.cols[k])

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
              hw: float) -> int | None:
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
                     half=half)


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


def _split(cells: _Cells, spec: _Spec, i: int, radius: float) -> list[int]:
    """A cell's children, which cover it: an arc in halves x its interval in halves (what is
    still wide enough), a disk or point cell's interval in halves. [] if nothing splits."""
    hc, hw = cells.get(i, "hc"), cells.get(i, "hw")
    t = int(cells.get(i, "target"))
    heads = [(hc - hw / 2, hw / 2), (hc + hw / 2, hw / 2)] if hw > 1e-7 else [(hc, hw)]
    phi, half = cells.get(i, "phi"), cells.get(i, "half")
    if np.isnan(phi):
        if len(heads) == 1:
            return []
        x, y, rho = (cells.get(i, k) for k in ("x", "y", "rho"))
        return [cells.add(x=x, y=y, rho=rho, hc=c, hw=w, target=t) for c, w in heads]
    arcs = [(phi - half / 2, half / 2), (phi + half / 2, half / 2)] if half > 1e-7 else [
        (phi, half)]
    if len(arcs) == 1 and len(heads) == 1:
        return []
    # the wider of the two, in length: the arc's disk radius against the turn's arc r hw
    if len(arcs) == 2 and len(heads) == 2:
        if cells.get(i, "rho") >= radius * hw:
            heads = [(hc, hw)]
        else:
            arcs = [(phi, half)]
    out = [_arc_cell(cells, spec, t, p, h, c, w) for p, h in arcs for c, w in heads]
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
    """GDIP link floors between cells, priced once each (a cache over pairs of ids)."""

    cells: _Cells
    radius: float
    known: dict[tuple[int, int], float] = field(default_factory=dict)

    def matrix(self, a: np.ndarray, b: np.ndarray, own_b: np.ndarray) -> np.ndarray:
        """Floors from each cell of ``a`` to each of ``b`` (columns not ``own_b``: NaN)."""
        cols = np.flatnonzero(own_b)
        want = [(int(i), int(j)) for i in a for j in b[cols] if (int(i), int(j)) not in
                self.known]
        if want:
            self._price(np.array(want, dtype=int))
        out = np.full((len(a), len(b)), np.nan)
        for r, i in enumerate(a):
            out[r, cols] = [self.known[(int(i), int(j))] for j in b[cols]]
        return out

    def _price(self, pairs: np.ndarray) -> None:
        c = self.cells
        i, j = pairs[:, 0], pairs[:, 1]
        q0 = np.column_stack([c["x"][i], c["y"][i], c["hc"][i]])
        q1 = np.column_stack([c["x"][j], c["y"][j], c["hc"][j]])
        g = gdip_shortest(q0, q1, self.radius, c["rho"][i], c["rho"][j],
                          np.minimum(c["hw"][i], np.pi), np.minimum(c["hw"][j], np.pi))
        far = max(float(np.abs(q0[:, :2]).max()), float(np.abs(q1[:, :2]).max()))
        r = self.radius
        length = np.asarray(g.length)
        margin = 1e-7 * np.sqrt(r * (r + far)) + 16e-12 * (length + far)
        floor = np.maximum(length - margin, 0.0)
        for (a, b), v in zip(pairs.tolist(), floor.tolist(), strict=True):
            self.known[(a, b)] = v


def _legs(layers: list[_Layer], prices: _Prices) -> list[np.ndarray]:
    legs = []
    for la, lb in zip(layers[:-1], layers[1:], strict=True):
        own = lb.origin < 0
        m = prices.matrix(la.ids, lb.ids, own)
        for col in np.flatnonzero(~own):  # a copy: 0 from its origin, no other way in
            m[:, col] = np.inf
            m[lb.origin[col], col] = 0.0
        legs.append(m)
    return legs


def _sweep(legs: list[np.ndarray]) -> tuple[float, list[np.ndarray]]:
    """The programme's value and the least tour through each node of every layer."""
    F = [np.zeros(1)]
    for m in legs:
        F.append(np.min(F[-1][:, None] + m, axis=0))
    G = [np.zeros(1)]
    for m in reversed(legs):
        G.append(np.min(m + G[-1][None, :], axis=1))
    G.reverse()
    return float(F[-1][0]), [f + g for f, g in zip(F, G, strict=True)]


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


def disk_order_bound(start, goal, targets: Sequence, radius: float, upper: float, *,
                     gap: float = REFINE_GAP, rounds: int = MAX_ROUNDS,
                     time_limit: float = TIME_LIMIT) -> float | None:
    """A certified lower bound on every tour from ``start`` to ``goal`` (states) through
    ``targets`` in this order (disks, windows and points mixed; no segments), by the
    first-touch programme over GDIP cells (module docstring), refined until it is within
    ``gap`` of ``upper`` (the length of a tour known), ``rounds`` rounds or ``time_limit``
    seconds. None where it does not apply (:func:`applies`).

    >>> from dubtour import Target
    >>> ts = [Target(4, 1, within=0.5), Target(8, -1, within=0.5)]
    >>> lb = disk_order_bound((0, 0, 0), (12, 0, 0), ts, 1.0, upper=12.25)
    >>> 11.9 < lb <= 12.25
    True
    """
    if not applies(start, targets):
        return None
    t0 = time.monotonic()
    spec = _spec(targets)
    cells = _Cells()
    q0, q1 = (np.asarray(q, dtype=float) for q in (start, goal))
    s = cells.add(x=q0[0], y=q0[1], rho=0.0, hc=q0[2], hw=0.0, target=-1)
    g = cells.add(x=q1[0], y=q1[1], rho=0.0, hc=q1[2], hw=0.0, target=-2)
    own = [np.array(_own_cells(cells, spec, t), dtype=int) for t in range(len(targets))]
    prices = _Prices(cells, float(radius))
    best = -np.inf
    for r in range(rounds + 1):
        layers = _layers(cells, spec, own, s, g)
        value, through = _sweep(_legs(layers, prices))
        best = max(best, value)
        if _DEBUG:
            print(f"round {r}: {value:.6f} cells {sum(len(o) for o in own)} priced "
                  f"{len(prices.known)} t {time.monotonic() - t0:.2f}")
        if (r == rounds or best >= upper * (1.0 - gap) or not np.isfinite(value)
                or time.monotonic() - t0 > time_limit):
            break
        own = _refined(cells, spec, layers, own, through, upper, float(radius))
        if own is None:
            break
    value = min(best, upper)
    if not np.isfinite(value):
        return None
    return float(value - 16e-12 * max(1.0, abs(value)))


def _refined(cells: _Cells, spec: _Spec, layers: list[_Layer], own: list[np.ndarray],
             through: list[np.ndarray], upper: float, radius: float
             ) -> list[np.ndarray] | None:
    """Each target's cells after one round: those whose least tour is above ``upper`` dropped,
    the own cell behind each layer's best node replaced by its children. None if no cell
    splits."""
    slack = upper * (1 + 1e-9) + 1e-9
    live = [set(ids.tolist()) for ids in own]
    for j, layer in enumerate(layers[1:-1], start=1):
        cost = through[j]
        for k in np.flatnonzero((cost > slack) & (layer.origin < 0)):
            live[j - 1].discard(int(layer.ids[k]))
    split = False
    for j in range(1, len(layers) - 1):
        for k in np.argsort(through[j])[:SPLIT]:
            if through[j][k] > slack:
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
