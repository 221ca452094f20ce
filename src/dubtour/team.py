"""Teams: targets split between vehicles, each with its own start, goal, radius, speed and
endurance, then every vehicle's order and headings chosen.

The method (see docs/order.md):

1. every vehicle gets its sampled graph (:func:`dubtour.order.build_graph`, its own radius,
   start and goal, the same heading samples per target);
2. construction: the targets, farthest from every start first, are inserted one at a time
   where they cost the objective least (every vehicle, every position, the new target's best
   sampled heading with its neighbours' held);
3. local search: a target moves to another vehicle's route when that lowers the objective
   (priced with the neighbours' headings held, an upper bound on the true change, so every
   accepted move is a real improvement), and each route's own order is improved by
   :func:`dubtour.order.improve` (or solved exactly when it has at most
   :data:`dubtour.order.EXACT_TARGETS` targets), until neither helps or ``time_limit`` runs
   out;
4. each route's continuous headings by the fixed-order chain solver, kept only where shorter
   than the sampled tour, so endurance found feasible on the samples stays met.

Disk targets (``within > 0``) take part as the free order takes them: a disk's graph nodes
are its sampled boundary points x headings, and step 4 is the disk solver of
:mod:`dubtour.within` on each route (docs/neighbourhoods.md).

The objective is ``"total"`` (the sum of the lengths) or ``"makespan"`` (the longest mission
time, length / speed; then the total time breaks ties). Endurance (a maximum length per
vehicle) is a hard constraint: the search first drives the excess to zero.
"""

from __future__ import annotations

import dataclasses
import time
from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np

from .dubins import shortest_length
from .errors import InvalidParameterError
from .mission import MissionResult, Target, checked_targets
from .order import (
    EXACT_TARGETS,
    Graph,
    _lkh_order,
    build_graph,
    check_search,
    check_targets,
    default_headings,
    exact_order,
    fixed_order_bound,
    improve,
    order_cost,
    with_bound,
)
from .path import shortest_path
from .validate import as_radius, as_state
from .words import parse_words

OBJECTIVES = ("total", "makespan")


@dataclass(frozen=True)
class Vehicle:
    """One vehicle of a team.

    ``goal=None`` returns to the start state. ``speed`` (length per time unit) turns lengths
    into mission times for the makespan; without it a vehicle flies one length unit per time
    unit. ``endurance`` is the longest mission it can fly (a length; None: unlimited).

    >>> Vehicle((0, 0, 0), radius=1.0, endurance=50.0, name="a")
    Vehicle(start=(0, 0, 0), goal=None, radius=1.0, speed=None, endurance=50.0, name='a')
    """

    start: tuple[float, float, float]
    goal: tuple[float, float, float] | None = None
    radius: float = dataclasses.field(default=1.0, kw_only=True)
    speed: float | None = dataclasses.field(default=None, kw_only=True)
    endurance: float | None = dataclasses.field(default=None, kw_only=True)
    name: str = dataclasses.field(default="", kw_only=True)

    def label(self, i: int) -> str:
        return f"vehicles[{i}]" + (f" ({self.name!r})" if self.name else "")


@dataclass(frozen=True)
class TeamResult:
    """The team's missions: ``routes[i]`` is vehicles[i]'s (its ``order`` indexes the targets
    as given), ``length`` their total, ``makespan`` the longest mission time.

    >>> team = solve_team([Vehicle((0, 0, 0), radius=1.0), Vehicle((20, 0, 3.14159), radius=1.0)],
    ...                   [Target(2, 3), Target(18, -2), Target(4, -3)])
    >>> [route.order for route in team.routes], team.length >= team.makespan
    ([(2, 0), (1,)], True)
    """

    routes: list[MissionResult]
    length: float
    makespan: float
    vehicles: list[Vehicle]
    objective: str

    @property
    def times(self) -> list[float]:
        """Each vehicle's mission time (length / speed; length without a speed)."""
        return [r.length / (v.speed or 1.0) for r, v in zip(self.routes, self.vehicles,
                                                             strict=True)]

    def to_dict(self) -> dict:
        """A JSON-ready summary: the totals, and each vehicle with its mission."""
        return {
            "objective": self.objective,
            "length": self.length,
            "makespan": self.makespan,
            "assignment": self.assignment,
            "vehicles": [
                {"name": v.name, "radius": v.radius, "speed": v.speed,
                 "endurance": v.endurance, "time": t, "mission": r.to_dict(speed=v.speed)}
                for v, r, t in zip(self.vehicles, self.routes, self.times, strict=True)],
        }

    @property
    def assignment(self) -> list[int]:
        """For each target as given, the index of the vehicle that visits it."""
        n = sum(len(r.order) for r in self.routes)
        out = [-1] * n
        for v, r in enumerate(self.routes):
            for i in r.order:
                out[i] = v
        return out


@dataclass
class _Route:
    graph: Graph
    empty: float  # start -> goal directly
    order: list[int]
    nodes: np.ndarray
    length: float

    def price(self, order: list[int]) -> tuple[float, np.ndarray]:
        if not order:
            return self.empty, np.zeros(0, dtype=int)
        return order_cost(self.graph, order)


def plot_team(result: TeamResult, filename, title: str | None = None,
              unit: str | None = None) -> None:
    """Write a picture of a team's missions: one panel per vehicle, as
    :func:`dubtour.plot.plot_mission` draws a mission (``unit`` labels the axes)."""
    from .plot import _draw_mission, _pyplot, save_figure

    plt = _pyplot()
    m = len(result.routes)
    # constrained layout leaves each panel's outside legend room (none covers the next panel)
    fig, axes = plt.subplots(1, m, figsize=(8.5 * m, 6), squeeze=False, layout="constrained")
    for i, (ax, route, v) in enumerate(zip(axes[0], result.routes, result.vehicles,
                                           strict=True)):
        name = v.name or f"vehicle {i}"
        count = len(route.order)
        _draw_mission(ax, route, f"{name}: {count} target{'s' if count != 1 else ''}, L = "
                                 f"{route.length:.6g}, r = {route.radius:g}", unit)
    fig.suptitle(title or f"{result.objective}: total {result.length:.6g}, makespan "
                          f"{result.makespan:.6g}", fontsize=10)
    save_figure(fig, filename)


def _checked(vehicles, targets, objective):
    vehicles = list(vehicles)
    if not vehicles:
        raise InvalidParameterError("vehicles: at least one vehicle is needed")
    if objective not in OBJECTIVES:
        raise InvalidParameterError(f"objective: expected one of {OBJECTIVES}, got "
                                    f"{objective!r}")
    targets = checked_targets(targets)
    check_targets(targets)
    out = []
    for i, v in enumerate(vehicles):
        where = f"vehicles[{i}]"
        if not isinstance(v, Vehicle):
            raise InvalidParameterError(f"{where}: expected a dubtour.Vehicle, got {v!r}")
        q0 = as_state(v.start, f"{where}.start")
        q1 = q0 if v.goal is None else as_state(v.goal, f"{where}.goal")
        r = as_radius(v.radius, f"{where}.radius")
        if not isinstance(r, float):
            raise InvalidParameterError(f"{where}.radius: expected one number")
        for key in ("speed", "endurance"):
            value = getattr(v, key)
            if value is not None and not (np.isfinite(value) and value > 0):
                raise InvalidParameterError(f"{where}.{key}: must be positive and finite, "
                                            f"got {value!r}")
        if not isinstance(v.name, str):
            raise InvalidParameterError(f"{where}.name: expected a string, got {v.name!r}")
        out.append((q0, q1, r))
    return vehicles, targets, out


def _floor(q0, q1, t: Target) -> float:
    """A length no path from q0 through t's segment (or its disk) to q1 can beat (straight
    lines: a disk's pass lies within ``within`` of its centre, and a disk has no segment)."""
    p = np.array([t.x, t.y])
    reach = float(t.within)
    return float(max(0.0, np.hypot(*(q0[:2] - p)) - t.approach - reach)
                 + (t.approach + t.depart)
                 + max(0.0, np.hypot(*(p - q1[:2])) - abs(t.depart) - reach))


def solve_team(vehicles: Sequence[Vehicle], targets: Sequence[Target], *,
               objective: str = "total", seed: int = 0, time_limit: float | None = None,
               words="all", headings: int | None = None, kicks: int | None = None
               ) -> TeamResult:
    """Split ``targets`` between ``vehicles`` and plan every vehicle's mission.

    Every target is visited once, by exactly one vehicle; a vehicle may get none (it then flies
    straight from its start to its goal, or stays at its start), so more vehicles than targets
    is allowed. ``objective="total"`` minimises the sum of the lengths, ``"makespan"`` the
    longest mission time. A target that no vehicle can reach within its endurance, or a split
    the search cannot fit within every endurance, is an error naming the vehicle and the
    shortfall. Deterministic for a given ``seed`` without ``time_limit``.

    >>> team = [Vehicle((0, 0, 0), radius=1.0, name="a"), Vehicle((20, 0, 3.14), radius=1.0)]
    >>> res = solve_team(team, [Target(2, 3), Target(18, 3), Target(17, -4)])
    >>> sorted(res.assignment)
    [0, 1, 1]
    """
    vehicles, targets, ends = _checked(vehicles, targets, objective)
    check_search(seed, time_limit)
    words = parse_words(words)
    deadline = None if time_limit is None else time.monotonic() + float(time_limit)
    n = len(targets)
    k = headings or default_headings(n)
    endurance = np.array([np.inf if v.endurance is None else float(v.endurance)
                          for v in vehicles])
    speed = np.array([float(v.speed or 1.0) for v in vehicles])
    _reachable(vehicles, targets, ends, endurance)
    routes = []
    for q0, q1, r in ends:
        graph = build_graph(q0, q1, targets, r, words, k)
        empty = float(shortest_length(q0, q1, r, words))
        routes.append(_Route(graph, empty, [], np.zeros(0, dtype=int), empty))
    for v, rt in enumerate(routes):
        if rt.empty > endurance[v]:
            raise InvalidParameterError(
                f"{vehicles[v].label(v)}.endurance: {endurance[v]:g} is "
                f"{rt.empty - endurance[v]:.6g} short of even flying from its start to its "
                f"goal ({rt.empty:.6g})")

    def key(lengths):
        lengths = np.asarray(lengths, dtype=float)
        excess = float(np.sum(np.maximum(lengths - endurance, 0.0)))
        times = lengths / speed
        if objective == "total":
            return excess, float(lengths.sum()), 0.0
        return excess, float(times.max()), float(times.sum())

    _construct(routes, targets, key)
    _local_search(routes, key, seed, deadline)
    _perturbed_search(routes, key, seed, deadline, kicks if kicks is not None else
                      (20 if n <= 12 else 5))
    for rt in routes:  # LKH-3 on every long route, once
        if len(rt.order) > EXACT_TARGETS:
            length, order = _reorder(rt, seed, deadline, full=True)
            if length < rt.length - 1e-12 * max(1.0, rt.length):
                rt.order = order
                rt.length, rt.nodes = rt.price(order)
    lengths = np.array([rt.length for rt in routes])
    over = lengths - endurance
    if np.any(over > 1e-9 * np.maximum(1.0, endurance)):
        v = int(np.argmax(over))
        raise InvalidParameterError(
            f"{vehicles[v].label(v)}.endurance: no split found within every endurance; "
            f"this vehicle's route is {lengths[v]:.6g}, {over[v]:.6g} over its endurance "
            f"{endurance[v]:g}")
    results = [_finish(rt, vehicles[v], ends[v], targets, words, endurance[v])
               for v, rt in enumerate(routes)]
    length = float(sum(r.length for r in results))
    makespan = float(max(r.length / s for r, s in zip(results, speed, strict=True)))
    return TeamResult(results, length, makespan, vehicles, objective)


def _reachable(vehicles, targets, ends, endurance):
    """Refuse a target out of every vehicle's endurance by a straight-line floor."""
    for i, t in enumerate(targets):
        floors = [_floor(q0, q1, t) for q0, q1, _ in ends]
        if all(f > e for f, e in zip(floors, endurance, strict=True)):
            v = int(np.argmin(np.array(floors) - endurance))
            raise InvalidParameterError(
                f"targets[{i}]: out of every vehicle's endurance; the closest, "
                f"{vehicles[v].label(v)}, needs at least {floors[v]:.6g} for it alone, "
                f"{floors[v] - endurance[v]:.6g} more than its endurance {endurance[v]:g}")


def _insertion(rt: _Route, t: int):
    """Best insertion of target t into the route, neighbours' headings held:
    (added length, position)."""
    g = rt.graph
    heads = g.nodes[t]
    nodes = rt.nodes
    m = len(nodes)
    prev = np.empty((m + 1, len(heads)))
    nxt = np.empty((m + 1, len(heads)))
    old = np.empty(m + 1)
    for j in range(m + 1):
        p = nodes[j - 1] if j > 0 else None
        q = nodes[j] if j < m else None
        prev[j] = g.first[heads] if p is None else g.link[p, heads]
        nxt[j] = g.last[heads] if q is None else g.link[heads, q]
        if p is None and q is None:
            old[j] = rt.empty
        elif p is None:
            old[j] = g.first[q]
        elif q is None:
            old[j] = g.last[p]
        else:
            old[j] = g.link[p, q]
    add = np.min(prev + nxt, axis=1) - old
    j = int(np.argmin(add))
    return float(add[j]), j


def _segment(t: Target) -> float:
    return float(t.approach + t.depart)


def _construct(routes: list[_Route], targets, key):
    """Cheapest insertion by the objective, farthest targets first."""
    seg = np.array([_segment(t) for t in targets])
    starts = [rt.graph.first for rt in routes]
    # farthest first: the target whose cheapest first leg from any start is longest
    reach = np.array([min(float(np.min(s[rt.graph.nodes[i]])) for s, rt in
                          zip(starts, routes, strict=True)) for i in range(len(targets))])
    for t in np.argsort(-reach, kind="stable"):
        t = int(t)
        lengths = [rt.length for rt in routes]
        best = None
        for v, rt in enumerate(routes):
            add, j = _insertion(rt, t)
            trial = list(lengths)
            trial[v] = lengths[v] + add + seg[t]
            cand = (key(trial), v, j)
            if best is None or cand[0] < best[0]:
                best = cand
        _, v, j = best
        rt = routes[v]
        rt.order = rt.order[:j] + [t] + rt.order[j:]
        rt.length, rt.nodes = rt.price(rt.order)


def _local_search(routes: list[_Route], key, seed, deadline):
    """Move single targets between routes, swap pairs, reorder the routes that changed, while
    any of it helps."""
    dirty = set(range(len(routes)))
    for _ in range(10_000):
        if deadline is not None and time.monotonic() > deadline:
            return
        changed = _relocate_between(routes, key) or _swap_between(routes, key)
        if changed:
            dirty.update(changed)
            continue
        improved = False
        for v in sorted(dirty):
            rt = routes[v]
            if len(rt.order) < 2:
                continue
            length, order = _reorder(rt, seed, deadline)
            if length < rt.length - 1e-12 * max(1.0, rt.length):
                rt.order = order
                rt.length, rt.nodes = rt.price(order)
                improved = True
        dirty = set()
        if not improved:
            return


def _snapshot(routes: list[_Route]):
    return [(list(rt.order), rt.nodes.copy(), rt.length) for rt in routes]


def _restore(routes: list[_Route], snap) -> None:
    for rt, (order, nodes, length) in zip(routes, snap, strict=True):
        rt.order, rt.nodes, rt.length = list(order), nodes.copy(), length


def _perturbed_search(routes: list[_Route], key, seed: int, deadline, kicks: int) -> None:
    """Iterated local search: move a few random targets to random vehicles (cheapest place
    there), search again, keep the best; ``kicks`` times, seeded, so deterministic; with a
    ``deadline``, as many times as fit before it instead."""
    rng = np.random.default_rng(seed)
    best = _snapshot(routes)
    best_key = key([rt.length for rt in routes])
    n = sum(len(rt.order) for rt in routes)
    m = len(routes)
    if n == 0 or m < 2:
        return
    done = 0
    while done < kicks or deadline is not None:  # with a deadline: kick until it passes
        if deadline is not None and time.monotonic() > deadline:
            break
        done += 1
        _restore(routes, best)
        for t in rng.choice(n, size=min(3, n), replace=False):
            t = int(t)
            a = next(v for v, rt in enumerate(routes) if t in rt.order)
            b = int(rng.choice([v for v in range(m) if v != a]))
            ra, rb = routes[a], routes[b]
            ra.order = [u for u in ra.order if u != t]
            ra.length, ra.nodes = ra.price(ra.order)
            _, j = _insertion(rb, t)
            rb.order = rb.order[:j] + [t] + rb.order[j:]
            rb.length, rb.nodes = rb.price(rb.order)
        _local_search(routes, key, seed, deadline)
        k = key([rt.length for rt in routes])
        if k < best_key:
            best, best_key = _snapshot(routes), k
    _restore(routes, best)


def _swap_between(routes: list[_Route], key) -> set[int]:
    """Apply the best exchange of two targets between two routes; the routes changed."""
    lengths = [rt.length for rt in routes]
    current = key(lengths)
    best = None
    for a, ra in enumerate(routes):
        for i, t in enumerate(ra.order):
            without_t = _Route(ra.graph, ra.empty, ra.order[:i] + ra.order[i + 1:],
                               np.zeros(0, dtype=int), 0.0)
            without_t.length, without_t.nodes = without_t.price(without_t.order)
            for b in range(a + 1, len(routes)):
                rb = routes[b]
                for k, u in enumerate(rb.order):
                    without_u = _Route(rb.graph, rb.empty, rb.order[:k] + rb.order[k + 1:],
                                       np.zeros(0, dtype=int), 0.0)
                    without_u.length, without_u.nodes = without_u.price(without_u.order)
                    add_u, ju = _insertion(without_t, u)
                    add_t, jt = _insertion(without_u, t)
                    trial = list(lengths)
                    trial[a] = without_t.length + add_u + float(ra.graph.segment[u])
                    trial[b] = without_u.length + add_t + float(rb.graph.segment[t])
                    kk = key(trial)
                    if kk < current and (best is None or kk < best[0]):
                        best = (kk, a, b, without_t.order, u, ju, without_u.order, t, jt)
    if best is None:
        return set()
    _, a, b, rest_a, u, ju, rest_b, t, jt = best
    ra, rb = routes[a], routes[b]
    ra.order = rest_a[:ju] + [u] + rest_a[ju:]
    ra.length, ra.nodes = ra.price(ra.order)
    rb.order = rest_b[:jt] + [t] + rest_b[jt:]
    rb.length, rb.nodes = rb.price(rb.order)
    return {a, b}


def _reorder(rt: _Route, seed: int, deadline, full: bool = False
             ) -> tuple[float, list[int]]:
    """A better order of the route's own targets over the samples: Held–Karp up to
    EXACT_TARGETS targets; beyond, relocation moves on the current order, after LKH-3 when
    ``full`` (LKH's answer taken only when shorter)."""
    g = rt.graph
    if len(rt.order) > EXACT_TARGETS and not full:
        return improve(g, list(rt.order), deadline)
    sel = np.concatenate([g.nodes[t] for t in rt.order])
    sizes = [len(g.nodes[t]) for t in rt.order]
    edges = np.concatenate([[0], np.cumsum(sizes)])
    sub = Graph(np.repeat(np.arange(len(rt.order)), sizes), g.heading[sel],
                [np.arange(edges[i], edges[i + 1]) for i in range(len(sizes))],
                g.link[np.ix_(sel, sel)], g.first[sel], g.last[sel], g.segment[rt.order],
                g.loop[sel], None if g.position is None else g.position[sel])
    if len(rt.order) <= EXACT_TARGETS:
        local = exact_order(sub)[1]
    else:
        local = _lkh_order(sub, seed, runs=1, time_limit=None)
    order = [rt.order[i] for i in local]
    length = order_cost(g, order)[0]
    if len(rt.order) > EXACT_TARGETS:
        if rt.length < length:
            length, order = rt.length, list(rt.order)
        length, order = improve(g, order, deadline)
    return length, order


def _relocate_between(routes: list[_Route], key) -> set[int]:
    """Apply the best single-target move from one route to another; the routes changed."""
    lengths = [rt.length for rt in routes]
    current = key(lengths)
    best = None
    for a, ra in enumerate(routes):
        for i, t in enumerate(ra.order):
            rest = ra.order[:i] + ra.order[i + 1:]
            removed_upper = _removal(ra, i)
            for b, rb in enumerate(routes):
                if b == a:
                    continue
                add, j = _insertion(rb, t)
                trial = list(lengths)
                trial[a] = removed_upper
                trial[b] = lengths[b] + add + float(rb.graph.segment[t])
                k = key(trial)
                if k < current and (best is None or k < best[0]):
                    best = (k, a, b, t, rest, j)
    if best is None:
        return set()
    _, a, b, t, rest, j = best
    ra, rb = routes[a], routes[b]
    ra.order = rest
    ra.length, ra.nodes = ra.price(rest)
    rb.order = rb.order[:j] + [t] + rb.order[j:]
    rb.length, rb.nodes = rb.price(rb.order)
    return {a, b}


def _removal(rt: _Route, i: int) -> float:
    """The route's length without its i-th target, the other headings held (an upper bound)."""
    g = rt.graph
    nodes = rt.nodes
    a = nodes[i]
    p = nodes[i - 1] if i > 0 else None
    q = nodes[i + 1] if i + 1 < len(nodes) else None
    c_in = g.first[a] if p is None else g.link[p, a]
    c_out = g.last[a] if q is None else g.link[a, q]
    if p is None and q is None:
        join = rt.empty
    elif p is None:
        join = g.first[q]
    elif q is None:
        join = g.last[p]
    else:
        join = g.link[p, q]
    return float(rt.length - c_in - c_out + join - g.segment[g.target[a]])


def _finish(rt: _Route, vehicle: Vehicle, ends, targets, words, endurance) -> MissionResult:
    """The route as a mission: continuous headings where shorter than the sampled tour."""
    from .mission import solve_mission
    from .order import _fixed_headings

    q0, q1, r = ends
    if not rt.order:
        leg = shortest_path(q0, q1, r, words)
        return MissionResult(float(leg.length), np.zeros(0), [leg], [], [], r, q0, q1, 0,
                             words, order=())
    flown = [targets[i] for i in rt.order]
    chain = solve_mission(q0, q1, flown, r, words=words)
    if any(t.within > 0 for t in flown):
        sampled = _sampled_disks(q0, q1, flown, r, words, rt.graph.position[rt.nodes],
                                 rt.graph.heading[rt.nodes])
    else:
        sampled = _fixed_headings(q0, q1, flown, r, words, rt.graph.heading[rt.nodes])
    best = chain if sampled is None or chain.length <= sampled.length else sampled
    best = dataclasses.replace(best, order=tuple(rt.order), lower_bound=None, gap=None)
    return with_bound(best, fixed_order_bound(q0, q1, flown, r))


def _sampled_disks(q0, q1, flown, r, words, places, headings) -> MissionResult | None:
    """The sampled tour itself for a route with disk targets: every pass fixed at its sampled
    point ``places[k]`` and heading ``headings[k]`` (flight order), flown as a point target
    there, then reported with the route's own targets and those passes."""
    from .mission import solve_mission

    points = [Target(float(p[0]), float(p[1]), t.approach, t.depart, heading=float(h),
                     name=t.name) for t, p, h in zip(flown, places, headings, strict=True)]
    try:
        res = solve_mission(q0, q1, points, r, words=words, refine=False)
    except InvalidParameterError:
        return None
    passes = np.column_stack([places, res.headings])
    return dataclasses.replace(res, targets=list(flown), flight_passes=passes)
