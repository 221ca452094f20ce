"""Missions: several targets in a fixed order, every free heading chosen jointly.

The tour is a chain: start -> (A_1, alpha_1) -segment- (B_1, alpha_1) -> (A_2, alpha_2) ... ->
(B_n, alpha_n) -> goal, where A_i = T_i - approach_i u(alpha_i) and B_i = T_i + depart_i u(alpha_i).
Each leg depends on two neighbouring headings only. The solver (docs/order.md, "The fixed-order
chain solver"):

1. global quality: a coarse dynamic programme over ``samples`` headings per free target (more
   where targets are close), every link one batch of Dubins lengths in the compiled core;
2. refinement: joint programmes over windows that halve around the incumbent, alternating with
   exact block coordinate descent (with its neighbours fixed, the choice of alpha_i is exactly
   a single-target tour, which the exact solver answers globally; even targets, then odd ones,
   in C++: ``chain_descent.hpp``), until a pass gains nothing (1e-12 relative). Every step
   contains the incumbent or moves only to a shorter chain, so the length never increases
   (but for the knife-edge moves of step 3, at most 1e-6 of it each);
3. a safeguard programme over other coarse headings plus the incumbent's neighbourhood, against
   a wrong basin; then knife-edge headings moved off the edge.
"""

from __future__ import annotations

from collections.abc import Callable, Iterable, Mapping
from dataclasses import dataclass, field

import numpy as np

from . import _core
from .bound_disks import disk_bound
from .dubins import shortest_length
from .errors import InvalidParameterError
from .motion import TWO_PI, advance, wrap_heading
from .path import DubinsPath, shortest_path
from .tour import MAX_GRID
from .tour_exact import TourSet, clear_headings, solve_exact
from .validate import (
    as_count,
    as_flag,
    as_heading,
    as_length,
    as_radius,
    as_speed,
    as_state,
    as_states,
    as_step,
    check_extent,
)
from .within import has_disks, solve_passes
from .words import WordsLike, parse_words, word_mask


@dataclass(frozen=True)
class Target:
    """A target to fly over, with its straight constraint segment and heading freedom.

    ``heading`` fixes the heading along the segment (radians, counter-clockwise from +x);
    ``window = (lo, hi)`` restricts it to the counter-clockwise arc from lo to hi (a whole
    turn, such as (0, 2 pi), leaves it free; an empty one, lo = hi, is refused); neither
    leaves it free. Headings are at most :data:`dubtour.validate.MAX_HEADING` in magnitude.

    ``within = delta`` (keyword only, >= 0) makes the target a disk: the tour must pass within
    ``delta`` of (x, y) (on or inside the disk; a sensor footprint), at a point and heading the
    solver chooses; ``heading`` and ``window`` then constrain the heading of that pass.
    ``within=0`` is the point target. A disk's pass point is free, so it does not compose with
    ``approach``/``depart``, which fix the pass to a line through the centre.

    >>> Target(100.0, 50.0, approach=30.0)
    Target(x=100.0, y=50.0, approach=30.0, depart=0.0, heading=None, window=None, name='')
    >>> Target(100.0, 50.0, within=20.0).within
    20.0
    """

    x: float
    y: float
    approach: float = 0.0
    depart: float = 0.0
    heading: float | None = None
    window: tuple[float, float] | None = None
    name: str = ""
    within: float = field(default=0.0, kw_only=True, repr=False)

    def __repr__(self) -> str:
        body = (f"x={self.x!r}, y={self.y!r}, approach={self.approach!r}, "
                f"depart={self.depart!r}, heading={self.heading!r}, window={self.window!r}, "
                f"name={self.name!r}")
        if self.within != 0:
            body += f", within={self.within!r}"
        return f"Target({body})"

    def check(self, where: str) -> None:
        for key in ("x", "y", "approach", "depart"):
            as_length(getattr(self, key), f"{where}.{key}")
        within = self.within
        if isinstance(within, bool) or not isinstance(within, int | float | np.integer
                                                      | np.floating):
            raise InvalidParameterError(f"{where}.within: expected a distance >= 0, got "
                                        f"{within!r}")
        if not np.isfinite(within) or within < 0:
            raise InvalidParameterError(f"{where}.within: expected a finite distance >= 0, "
                                        f"got {within!r}")
        as_length(within, f"{where}.within")
        if within > 0:
            for key in ("approach", "depart"):
                if getattr(self, key) != 0:
                    raise InvalidParameterError(
                        f"{where}.{key}: {getattr(self, key)!r} with within={within!r}; a "
                        f"disk target's pass point is free, while {key} fixes it to a line "
                        f"through the centre (give one or the other)")
        if not isinstance(self.name, str):
            raise InvalidParameterError(f"{where}.name: expected a string, got {self.name!r}")
        if self.approach + self.depart < 0:
            raise InvalidParameterError(
                f"{where}: approach + depart must be >= 0, got {self.approach!r} + "
                f"{self.depart!r}"
            )
        if self.heading is not None:
            as_heading(self.heading, f"{where}.heading")
            if self.window is not None:
                raise InvalidParameterError(f"{where}: give a heading or a window, not both")
        if self.window is not None:
            window = self.window
            if isinstance(window, str | bytes) or not hasattr(window, "__len__") \
                    or len(window) != 2:
                raise InvalidParameterError(f"{where}.window: expected (lo, hi) in radians, "
                                            f"got {window!r}")
            lo, hi = (as_heading(v, f"{where}.window[{i}]") for i, v in enumerate(window))
            if _window_kind(lo, hi) == "empty":
                raise InvalidParameterError(
                    f"{where}.window: the window from {lo!r} to {hi!r} rad is empty; a window "
                    f"must be wider than nothing (fix the heading with heading=, or give "
                    f"(lo, lo + 2 pi) to leave it free)")

    @property
    def free(self) -> bool:
        """Is the heading free: neither fixed nor restricted (a full-turn window is free)?"""
        return self.heading is None and (self.window is None
                                         or _window_kind(*self.window) == "full")

    def headings(self, samples: int, offset: float = 0.0) -> np.ndarray:
        """The candidate headings of the dynamic programme: ``samples`` evenly spread over a
        free heading (a quarter as many, at least 2, over a window, its ends included), each
        moved ``offset`` of a step (0 <= offset < 1; a window then keeps its ends out)."""
        if self.heading is not None:
            return np.array([float(self.heading) % TWO_PI])
        if not self.free:
            lo, span = self.span()
            m = max(samples // 4, 2)
            if offset == 0.0:
                return (lo + np.linspace(0.0, span, m)) % TWO_PI
            return (lo + (np.arange(m) + offset) * (span / m)) % TWO_PI
        return (np.arange(samples) + offset) * (TWO_PI / samples)

    def span(self) -> tuple[float, float]:
        """(lo, span) of the allowed arc; span = 2 pi when the heading is free."""
        if self.heading is not None:
            return float(self.heading) % TWO_PI, 0.0
        if not self.free:
            lo, hi = (float(v) for v in self.window)
            return lo % TWO_PI, (hi - lo) % TWO_PI
        return 0.0, TWO_PI


#: Windows narrower than this (rad) are empty; within this of a full turn, full.
_WINDOW_TOLERANCE = 1e-9


def _window_kind(lo: float, hi: float) -> str:
    """``"full"`` (the counter-clockwise arc from lo to hi is a whole turn: hi - lo a nonzero
    multiple of 2 pi, to rounding), ``"empty"`` (hi = lo, to rounding) or ``"arc"``."""
    d = float(hi) - float(lo)
    width = d % TWO_PI
    if width > TWO_PI - _WINDOW_TOLERANCE:
        return "full"
    if width < _WINDOW_TOLERANCE:
        return "full" if abs(d) >= _WINDOW_TOLERANCE else "empty"
    return "arc"


@dataclass
class _Chain:
    start: np.ndarray
    goal: np.ndarray
    txy: np.ndarray  # (n, 2)
    la: np.ndarray
    lb: np.ndarray
    radius: float
    words: tuple[str, ...]
    evaluations: list = field(default_factory=lambda: [0])
    progress: Callable[[str], None] | None = None
    windows: np.ndarray | None = None  # (n, 2): lo, span of each target's headings
    grid: int = 64  # the exact single-target solver's grid
    window_counts: np.ndarray | None = None  # (n,): headings of each windowed programme

    @property
    def segments(self) -> float:
        """The constraint segments' total length (the same for every choice of headings)."""
        return float(np.sum(self.la + self.lb))

    def table(self) -> np.ndarray:
        """The targets as the core reads them: (n, 4) rows x, y, approach, depart."""
        return np.ascontiguousarray(np.column_stack([self.txy, self.la, self.lb]), dtype=float)

    def say(self, text: str) -> None:
        """Report a step of long work to the caller's ``progress`` (if any)."""
        if self.progress is not None:
            self.progress(text)

    def entry(self, i, alpha):
        u = np.stack([np.cos(alpha), np.sin(alpha)], axis=-1)
        xy = self.txy[i] - self.la[i, None] * u if np.ndim(i) else self.txy[i] - self.la[i] * u
        return np.concatenate([xy, np.asarray(alpha)[..., None]], axis=-1)

    def exit(self, i, alpha):
        u = np.stack([np.cos(alpha), np.sin(alpha)], axis=-1)
        xy = self.txy[i] + self.lb[i, None] * u if np.ndim(i) else self.txy[i] + self.lb[i] * u
        return np.concatenate([xy, np.asarray(alpha)[..., None]], axis=-1)

    def dist(self, q0, q1):
        self.evaluations[0] += int(np.prod(np.broadcast_shapes(q0.shape[:-1], q1.shape[:-1])))
        return shortest_length(q0, q1, self.radius, self.words)

    def length(self, alpha):
        n = len(alpha)
        idx = np.arange(n)
        a = self.entry(idx, alpha)
        b = self.exit(idx, alpha)
        q0 = np.concatenate([self.start[None], b])
        q1 = np.concatenate([a, self.goal[None]])
        return float(np.sum(self.dist(q0, q1)) + np.sum(self.la + self.lb))


def _dynamic_programme(chain: _Chain, cands: list[np.ndarray], what: str = "",
                       check: bool = True) -> tuple[np.ndarray, float]:
    """Best headings over the candidate sets: a shortest path through the layered graph,
    worked out by the compiled core (``chain.hpp``: every link's pairs, skipping those that
    their straight-line distance already rules out, the layers shared between all cores)."""
    if check:  # the states the links join, checked as the kernel's NumPy API checks them
        entries = np.concatenate([chain.entry(i, c) for i, c in enumerate(cands)])
        exits = np.concatenate([chain.exit(i, c) for i, c in enumerate(cands)])
        check_extent(chain.radius, "start, goal", as_states(exits, "start")[:, :2],
                     as_states(entries, "goal")[:, :2])
    flat = np.ascontiguousarray(np.concatenate(cands), dtype=float)
    offsets = np.concatenate([[0], np.cumsum([len(c) for c in cands])]).astype(np.int64)
    choice, cost, evaluations = _core.chain_programme(
        np.ascontiguousarray(chain.start, dtype=float), np.ascontiguousarray(chain.goal,
                                                                             dtype=float),
        chain.table(), float(chain.radius), word_mask(chain.words), flat, offsets, 0)
    chain.say(f"programme over {len(cands)} targets, up to {max(len(c) for c in cands)} "
              f"headings each{', ' + what if what else ''}: length "
              f"{cost + chain.segments:.12g}")
    chain.evaluations[0] += int(evaluations)
    if choice.size == 0 or not np.isfinite(cost):
        raise InvalidParameterError(
            f"words: no mission exists with words {','.join(chain.words)} through these "
            "targets in this order"
        )
    return flat[offsets[:-1] + choice], float(cost)


def _sub_problems(chain: _Chain, idx: np.ndarray, alpha: np.ndarray, mask, lo_span) -> TourSet:
    """Targets ``idx`` as single-target problems, their neighbours fixed at ``alpha``: from
    the previous exit (or the start) to the next entry (or the goal), in their windows."""
    n = len(alpha)
    prev = np.array([chain.start if i == 0 else chain.exit(i - 1, alpha[i - 1]) for i in idx])
    nxt = np.array([chain.goal if i == n - 1 else chain.entry(i + 1, alpha[i + 1])
                    for i in idx])
    return TourSet.of(prev, nxt, chain.txy[idx], chain.radius, chain.la[idx], chain.lb[idx],
                      mask, lo_span[idx, 0], lo_span[idx, 1])


def _off_the_edge(chain: _Chain, targets, alpha: np.ndarray, grid: int) -> np.ndarray:
    """Each free heading whose sub-problem (neighbours fixed) has its optimum at a breakpoint
    there, moved a margin inside the feasible side as :func:`dubtour.solve_tour` reports it
    (:func:`dubtour.tour_exact.clear_headings`: code that wraps angles naively then flies the
    same legs); even targets, then odd ones, each with its neighbours as they stand."""
    lo_span = np.array([t.span() for t in targets])
    free = np.flatnonzero(lo_span[:, 1] > 0)
    mask = word_mask(chain.words)
    alpha = np.array(alpha, dtype=float)
    for parity in (0, 1):
        idx = free[free % 2 == parity]
        if idx.size == 0:
            continue
        ts = _sub_problems(chain, idx, alpha, mask, lo_span)
        best, total, at_event, _ = solve_exact(ts, grid)
        # only where the chain sits at the sub-problem's optimum (it has converged there)
        here = np.isfinite(best) & (np.abs((best - alpha[idx] + np.pi) % TWO_PI - np.pi)
                                    <= 1e-9)
        moved, _ = clear_headings(ts, np.where(here, alpha[idx], np.nan), total,
                                  at_event & here)
        ok = here & np.isfinite(moved)
        alpha[idx[ok]] = moved[ok]
    return alpha


def _descend(chain: _Chain, alpha: np.ndarray, sweeps: int, slides: bool) -> np.ndarray:
    """Exact block coordinate descent from ``alpha`` (the core's ``chain_descent``,
    ``chain_descent.hpp``): every other free target solved exactly with its neighbours fixed,
    even ones then odd ones, until a sweep gains no more than :data:`TOLERANCE` (relative) or
    after ``sweeps`` sweeps; with ``slides``, then pairs of neighbours slid together along the
    edge of a breakpoint that holds one of them, and again while that helps. Each move is to a
    strictly shorter chain."""
    alpha = np.array(alpha, dtype=float)
    if sweeps == 0 or not np.any(chain.windows[:, 1] > 0):
        return alpha
    cost, done, evaluations = _core.chain_descent(
        chain.start, chain.goal, chain.table(), float(chain.radius), word_mask(chain.words),
        chain.windows, alpha, int(chain.grid), TOLERANCE, int(sweeps),
        SLIDE_WIDTH if slides else 0.0, 0)
    chain.evaluations[0] += int(evaluations)
    chain.say(f"block descent{' and slides' if slides else ''}, {done} "
              f"sweep{'' if done == 1 else 's'}: length {cost + chain.segments:.12g}")
    return alpha


def _windowed(chain: _Chain, alpha: np.ndarray, half_width: float) -> list[np.ndarray]:
    """For every target, its :attr:`_Chain.window_counts` headings (odd: the incumbent is
    the middle one) evenly spread over [alpha_i - half_width, alpha_i + half_width], clipped
    to its window; a fixed heading stays alone."""
    lo, span = chain.windows[:, 0], chain.windows[:, 1]
    at = (alpha - lo) % TWO_PI
    # a heading just outside its window (rounding) counts as on the nearer end
    at = np.where(at <= span, at, np.where(at - span > TWO_PI - at, 0.0, span))
    out = []
    for i, k in enumerate(chain.window_counts):
        if span[i] == 0.0:
            out.append(alpha[i:i + 1])
            continue
        row = at[i] + np.linspace(-half_width, half_width, k)
        if span[i] < TWO_PI:
            row = np.clip(row, 0.0, span[i])
        out.append((lo[i] + row) % TWO_PI)
    return out


def _refine(chain: _Chain, alpha: np.ndarray, sweeps: int, first_width: float) -> np.ndarray:
    """Block descent, and joint programmes over shrinking windows around the incumbent.

    Each programme puts :data:`WINDOW_HEADINGS` headings (:data:`DENSE_WINDOW_HEADINGS` at a
    close target) on [alpha_i - w, alpha_i + w] for every target and contains the incumbent,
    so it can only shorten the chain; unlike the descent it moves every heading at once, so
    it follows the narrow valleys where the descent, one heading at a time, crawls or stalls.
    w starts at ``first_width`` and halves each round, down to :data:`MIN_WINDOW` or until
    :data:`PATIENCE` rounds in a row gain nothing; a shorter chain gets :data:`INNER_SWEEPS`
    sweeps of descent. A descent to the tolerance, with slides, closes each pass; passes
    repeat while that descent gains more than :data:`TOLERANCE` (relative).
    """
    alpha = _descend(chain, alpha, min(sweeps, INNER_SWEEPS), False)
    best = chain.length(alpha)
    while True:
        w, idle = first_width, 0
        while w >= MIN_WINDOW and idle < PATIENCE:
            trial, cost = _dynamic_programme(chain, _windowed(chain, alpha, w),
                                             f"window +-{w:.3g} rad", check=False)
            idle += 1
            if cost + chain.segments < best - TOLERANCE * max(1.0, best):
                alpha = _descend(chain, trial, min(sweeps, INNER_SWEEPS), False)
                best, idle = chain.length(alpha), 0
            w /= 2
        alpha = _descend(chain, alpha, sweeps, True)
        length = chain.length(alpha)
        if best - length <= TOLERANCE * max(1.0, length):
            return alpha
        best = length


@dataclass(frozen=True)
class MissionResult:
    """The optimal mission: headings at every target, the legs, and their lengths.

    >>> m = solve_mission((0, 0, 0), (10, 0, 0), [Target(3, 2), Target(6, -2)], 1.0)
    >>> len(m.legs), len(m.headings), round(m.length - sum(leg.length for leg in m.legs), 12)
    (3, 2, 0.0)
    """

    length: float
    """Total: every leg plus every constraint segment."""
    headings: np.ndarray
    """alpha_i at each target, radians in [0, 2 pi)."""
    legs: list[DubinsPath]
    """n + 1 legs: start -> A_1, B_1 -> A_2, ..., B_n -> goal."""
    segments: list[tuple[np.ndarray, np.ndarray]]
    """(A_i, B_i) states of each constraint segment."""
    targets: list[Target]
    radius: float
    start: np.ndarray
    goal: np.ndarray
    evaluations: int
    words: tuple[str, ...]
    order: tuple[int, ...] = ()
    """Indices into the targets as given, in flight order (``targets`` is in flight order)."""
    lower_bound: float | None = None
    """A certified lower bound on the optimum, or None where none is certified."""
    gap: float | None = None
    """(length - lower_bound) / length, or None without a bound."""
    flight_passes: np.ndarray | None = None
    """The pass state of each target in flight order, (n, 3); None: each target's own point
    with its heading (see :attr:`passes`)."""

    def _flight(self) -> np.ndarray:
        """The pass states in flight order, (n, 3)."""
        if self.flight_passes is not None:
            return np.asarray(self.flight_passes, dtype=float).reshape(-1, 3)
        return np.array([[t.x, t.y, h] for t, h in zip(self.targets, self.headings, strict=True)],
                        dtype=float).reshape(-1, 3)

    @property
    def passes(self) -> np.ndarray:
        """(n, 3): the state (x, y, heading) where the tour passes each target, in the targets'
        given order (a team route: its targets in ascending ``order``). For a point target it
        is the target with its heading; for a disk (``within > 0``) the point of the disk used.

        >>> m = solve_mission((0, 0, 0), (10, 0, 0), [Target(5, 1.5, within=2.0)], 1.0)
        >>> m.length, m.passes.shape, bool(abs(m.passes[0, 1]) < 1e-9)  # straight through
        (10.0, (1, 3), True)
        """
        flight = self._flight()
        if len(self.order) == len(flight):
            return flight[np.argsort(np.asarray(self.order, dtype=int), kind="stable")]
        return flight

    @property
    def legs_length(self) -> float:
        return float(sum(leg.length for leg in self.legs))

    def pieces(self) -> list[tuple[str, object]]:
        """The flight in order: ("leg", DubinsPath) and ("segment", (A, B)) items."""
        out: list[tuple[str, object]] = []
        for i, leg in enumerate(self.legs):
            out.append(("leg", leg))
            if i < len(self.segments):
                out.append(("segment", self.segments[i]))
        return out

    def piece_lengths(self) -> np.ndarray:
        return np.array([p.length if kind == "leg" else float(np.hypot(*(p[1][:2] - p[0][:2])))
                         for kind, p in self.pieces()])

    def leg_times(self, speed: float) -> np.ndarray:
        """Duration of each leg and constraint segment, in flight order."""
        lengths = self.piece_lengths()
        speed = as_speed(speed, float(np.sum(lengths)), self.radius)
        return lengths / speed

    def sample(self, step: float) -> dict[str, np.ndarray]:
        """States every ``step`` of arc length along the whole mission, exact ends included.

        Returns arrays ``s`` (arc length), ``x``, ``y``, ``heading`` (unwrapped, continuous)
        and ``turn_rate_per_length`` (curvature: +1/r left, -1/r right, 0 straight).
        """
        step = as_step(step, float(np.sum(self.piece_lengths())))
        parts = []
        offset = 0.0
        heading_shift = 0.0
        last_heading = None
        for kind, piece in self.pieces():
            if kind == "leg":
                length = piece.length
                s = _stations(length, step)
                st = piece.state_at(s)
                k = piece.curvature_at(s)
            else:
                a, b = piece
                length = float(np.hypot(*(b[:2] - a[:2])))
                s = _stations(length, step)
                x, y, h = advance(a[0], a[1], a[2], 0.0, s, self.radius)
                st = np.stack([x, y, np.broadcast_to(h, s.shape)], axis=-1)
                k = np.zeros(s.shape)
            h = st[:, 2]
            if last_heading is not None:
                heading_shift = last_heading - h[0]
                heading_shift = TWO_PI * np.round(heading_shift / TWO_PI)
            h = h + heading_shift
            parts.append((s + offset, st[:, 0], st[:, 1], h, k))
            last_heading = h[-1]
            offset += length
        out = {key: [] for key in ("s", "x", "y", "heading", "turn_rate_per_length")}
        for j, part in enumerate(parts):
            keep = slice(1, None) if j else slice(None)  # drop the repeated junction
            for key, arr in zip(out, part, strict=True):
                out[key].append(arr[keep])
        return {key: np.concatenate(v) for key, v in out.items()}

    def timed(self, speed: float, step: float) -> dict[str, np.ndarray]:
        """:meth:`sample` with time ``t`` = s / speed and ``turn_rate`` in rad per time unit."""
        speed = as_speed(speed, float(np.sum(self.piece_lengths())), self.radius)
        s = self.sample(step)
        return {"t": s["s"] / speed, "x": s["x"], "y": s["y"], "heading": s["heading"],
                "turn_rate": s["turn_rate_per_length"] * speed}

    def _repr_svg_(self) -> str:
        """A picture of this mission for Jupyter's rich display (see :mod:`dubtour.svg`)."""
        from .svg import mission_svg

        return mission_svg(self)

    def to_dict(self, speed: float | None = None) -> dict:
        doc = {
            "length": self.length,
            "legs_length": self.legs_length,
            "radius": self.radius,
            "words": list(self.words),
            "start": self.start.tolist(),
            "goal": self.goal.tolist(),
            "headings": self.headings.tolist(),
            "headings_deg": np.degrees(self.headings).tolist(),
            "evaluations": self.evaluations,
            "order": list(self.order),
            "lower_bound": self.lower_bound,
            "gap": self.gap,
            "targets": [
                {"name": t.name, "x": t.x, "y": t.y, "within": t.within, "approach": t.approach,
                 "depart": t.depart, "heading": float(h), "pass": p.tolist(),
                 "entry": a.tolist(), "exit": b.tolist()}
                for t, h, p, (a, b) in zip(self.targets, self.headings, self._flight(),
                                           self.segments, strict=True)
            ],
            "legs": [leg.to_dict() for leg in self.legs],
        }
        if speed is not None:
            times = self.leg_times(speed)
            doc["speed"] = speed
            doc["duration"] = float(times.sum())
            doc["piece_durations"] = times.tolist()
        return doc


#: Headings per free target of the coarse programme unless ``samples`` is given.
COARSE_SAMPLES = 32
#: Half-width (radians) of the slides of the block descent: a pair of neighbours moved
#: together along the edge of a breakpoint that holds one of them (``chain_descent.hpp``).
SLIDE_WIDTH = 0.05
#: (spacing, headings): a target closer than ``spacing`` radii to a neighbour in the chain
#: (or to the start or the goal) gets ``headings`` in the coarse programme, the closest tier
#: that holds: there a leg without a loop needs headings within a corridor that fewer samples
#: miss (on 140 random chains, those 1.6-2.4 r apart settled up to 3 % longer than the old
#: 360-heading solver from 128 headings a target, and those under 2.25 r up to 0.2 % from 180).
DENSE_TIERS = ((2.25, 360), (4.0, 180))
#: Headings per target of each windowed programme (odd: the incumbent is the middle one), and
#: at a close target (:data:`DENSE_TIERS`), where the optimum often lies along the edges of
#: breakpoints of several legs in a row, a narrow valley that a coarser grid cannot follow
#: (25 left a 19-target chain 5e-6 longer than the old solver).
WINDOW_HEADINGS = 13
DENSE_WINDOW_HEADINGS = 41
#: Windowed programmes in a row that gain nothing end a pass of them.
PATIENCE = 4
#: Sweeps of descent after a windowed programme that shortened the chain.
INNER_SWEEPS = 2
#: The windows' half-width (radians) at which the refinement stops.
MIN_WINDOW = 1e-10
#: A descent sweep or a programme that shortens the chain by no more than this (relative to
#: max(1, length)) counts as no improvement.
TOLERANCE = 1e-12

#: Most a knife-edge move of one target may lengthen the chain (relative to 1 + length): the
#: margins let code with other tolerances fly the same tour, which is worth a little length,
#: not the 2e-6 of it that a move cost on Kaya's Example 4 (a single target's move, as
#: solve_tour reports it, cost 2e-7 on the paper's Fig. 1(e3) and is kept).
EDGE_COST = 1e-6

#: Most headings per free target in the dynamic programme: each link is a samples x samples
#: batch of Dubins lengths (2,048^2 pairs hold about 200 MB of states).
MAX_SAMPLES = 2048


def _near(alpha: float, target: Target, step: float) -> np.ndarray:
    """``alpha`` and its neighbours a fraction of ``step`` away, within the target's window."""
    lo, span = target.span()
    if span == 0.0:
        return np.zeros(0)
    near = alpha + step * np.array([-0.5, -0.25, 0.0, 0.25, 0.5])
    if span < TWO_PI:
        near = near[(near - lo) % TWO_PI <= span]
    return near % TWO_PI


def _stations(length: float, step: float) -> np.ndarray:
    n = int(np.floor(length / step + 1e-9))
    s = np.arange(n + 1) * step
    if length - s[-1] > 1e-12 * max(1.0, length):
        s = np.append(s, length)
    else:
        s[-1] = length
    return s


def checked_targets(targets) -> list[Target]:
    """``targets`` as a list of checked :class:`Target`, or raise naming the first bad one
    (``targets[i]...``); the one check of solve_mission and solve_team.

    >>> checked_targets([Target(1.0, 2.0)])
    [Target(x=1.0, y=2.0, approach=0.0, depart=0.0, heading=None, window=None, name='')]
    """
    if isinstance(targets, Target):
        raise InvalidParameterError(f"targets: expected a sequence of dubtour.Target, got one "
                                    f"Target (put it in a list: [{targets!r}])")
    if isinstance(targets, str | bytes | Mapping) or not isinstance(targets, Iterable):
        raise InvalidParameterError(f"targets: expected a sequence of dubtour.Target, got "
                                    f"{targets!r}")
    targets = list(targets)
    if not targets:
        raise InvalidParameterError("targets: at least one target is needed")
    for i, t in enumerate(targets):
        if not isinstance(t, Target):
            raise InvalidParameterError(f"targets[{i}]: expected a dubtour.Target, got {t!r}")
        t.check(f"targets[{i}]")
    return targets


def solve_mission(start, goal, targets, radius: float, *, words: WordsLike = "all",
                  samples: int | None = None, refine: bool = True, sweeps: int = 50,
                  grid: int = 64, rounds: int = 3, order: str = "given", seed: int = 0,
                  time_limit: float | None = None,
                  progress: Callable[[str], None] | None = None,
                  bound: bool = True) -> MissionResult:
    """Shortest tour from ``start`` through ``targets`` (in this order) to ``goal``.

    ``order="optimize"`` chooses the order too (see :mod:`dubtour.order`; ``seed`` and
    ``time_limit`` steer that search); the result's ``order`` maps its flight order to the
    targets as given. ``goal=None`` returns to the start state; ``start=None, goal=None``
    asks for a closed tour without depot (it starts and ends at the first target's entry).

    The fixed order is solved in four steps. A coarse dynamic programme over ``samples``
    headings per free target (default :data:`COARSE_SAMPLES`; more for a target close to a
    neighbour, :data:`DENSE_TIERS`; a quarter as many over a window), global over those
    headings. Then, if ``refine``, exact block coordinate descent
    (every other target's heading solved exactly with its neighbours fixed, each on ``grid``
    bracketing cells, at most ``sweeps`` sweeps a descent, stopping when a sweep gains no
    more than :data:`TOLERANCE` relative), alternating with joint programmes over windows
    that halve around the incumbent, from one coarse step down to :data:`MIN_WINDOW` rad,
    until a pass gains nothing. Then up to ``rounds`` safeguard programmes over the
    ``samples`` headings moved half a step plus the incumbent's neighbourhood, each refined
    in turn while they shorten the chain (a wrong basin left behind). Last, knife-edge
    headings move off the edge, as :func:`dubtour.solve_tour` reports them. ``refine=False``
    stops after the coarse programme. ``samples`` is from 4 to :data:`MAX_SAMPLES`,
    ``grid`` from 8 to :data:`dubtour.tour.MAX_GRID`; ``sweeps`` and ``rounds`` are integers
    >= 0. ``progress``, if given, is called with a line of text at each step of the
    fixed-order solve (each programme, each descent), for long missions. ``bound=False``
    skips the certified lower bound (``lower_bound`` and ``gap`` None), which can cost more
    than a quick solve (``refine=False``) itself.

    >>> r = solve_mission((0, 0, 0), (10, 0, 0), [Target(3, 2), Target(6, -2, approach=1.0)],
    ...                   1.0)
    >>> len(r.legs), r.length > 10
    (3, True)
    """
    from .order import ORDER_MODES, fixed_order_bound, solve_ordered, with_bound

    if order not in ORDER_MODES:
        raise InvalidParameterError(f"order: expected one of {ORDER_MODES}, got {order!r}")
    if start is None and goal is not None:
        raise InvalidParameterError("start: None (a closed tour) needs goal=None too")
    q0 = None if start is None else as_state(start, "start")
    q1 = q0 if goal is None else as_state(goal, "goal")
    r = as_radius(radius)
    if not isinstance(r, float):
        raise InvalidParameterError(f"radius: expected one number, got shape {np.shape(r)}")
    targets = checked_targets(targets)
    bound = as_flag(bound, "bound")
    if order == "optimize" or q0 is None:
        return solve_ordered(q0, q1, targets, r, order=order, seed=seed, time_limit=time_limit,
                             words=words, chain_options=dict(
                                 samples=samples, refine=refine, sweeps=sweeps, grid=grid,
                                 rounds=rounds), progress=progress, bound=bound)
    if samples is None:
        samples = COARSE_SAMPLES
    samples = as_count(samples, "samples", 4, MAX_SAMPLES,
                       "the dynamic programme holds samples^2 Dubins pairs per link")
    refine = as_flag(refine, "refine")
    sweeps = as_count(sweeps, "sweeps", 0)
    rounds = as_count(rounds, "rounds", 0)
    grid = as_count(grid, "grid", 8, MAX_GRID, "the exact solver's store grows with grid")
    words = parse_words(words)
    check_extent(r, "start, goal, targets", q0[:2], q1[:2],
                 [abs(t.x) + max(abs(t.approach), abs(t.depart)) for t in targets],
                 [abs(t.y) + max(abs(t.approach), abs(t.depart)) for t in targets])
    chain = _Chain(q0, q1, np.array([[t.x, t.y] for t in targets], dtype=float),
                   np.array([t.approach for t in targets], dtype=float),
                   np.array([t.depart for t in targets], dtype=float), r, parse_words(words),
                   progress=progress, grid=grid)
    if has_disks(targets):
        result = _solve_disks(chain, targets, refine, sweeps, rounds)
        return with_bound(result, disk_bound(q0, q1, targets, r, result.length) if bound
                          else None)
    alpha = _solve_chain(chain, targets, samples, refine, sweeps, rounds)
    alpha = np.asarray(wrap_heading(alpha), dtype=float)
    n = len(targets)
    idx = np.arange(n)
    a = chain.entry(idx, alpha)
    b = chain.exit(idx, alpha)
    ends0 = [q0] + list(b)
    ends1 = list(a) + [q1]
    legs = [shortest_path(s, g, r, chain.words) for s, g in zip(ends0, ends1, strict=True)]
    if any(leg is None for leg in legs):  # pragma: no cover - the programme checked this
        raise InvalidParameterError("words: no mission exists with these words")
    total = sum(leg.length for leg in legs) + float(np.sum(chain.la + chain.lb))
    result = MissionResult(total, alpha, legs, list(zip(a, b, strict=True)), targets, r, q0,
                           q1, chain.evaluations[0], chain.words, order=tuple(range(n)))
    return with_bound(result, fixed_order_bound(q0, q1, targets, r) if bound else None)


def _sample_counts(chain: _Chain, samples: int) -> np.ndarray:
    """Headings per target of the coarse programme: ``samples``, or more for a target close
    to its neighbour in the chain (:data:`DENSE_TIERS`)."""
    xy = np.vstack([chain.start[:2], chain.txy, chain.goal[:2]])
    gap = np.hypot(*np.diff(xy, axis=0).T)
    near = np.minimum(gap[:-1], gap[1:]) / chain.radius
    counts = np.full(len(near), samples)
    for spacing, k in reversed(DENSE_TIERS):  # the closest tier last
        counts[near < spacing] = max(samples, k)
    return counts


def _solve_chain(chain: _Chain, targets: list[Target], samples: int, refine: bool, sweeps: int,
                 rounds: int) -> np.ndarray:
    """The headings of a fixed-order chain of point targets (see :func:`solve_mission`).

    A coarse programme over ``samples`` headings per free target (more where targets are
    close: :func:`_sample_counts`), refined by :func:`_refine` (descent and shrinking windows,
    from one coarse step either side); then, up to ``rounds`` times, a safeguard against a
    wrong basin: a programme over ``samples`` headings moved half a step plus the incumbent
    and its neighbours (global over that set, and it contains the incumbent), refined in turn,
    kept while it shortens the chain. Last, knife-edge headings move off the edge.
    """
    chain.windows = np.ascontiguousarray([t.span() for t in targets], dtype=float)
    counts = _sample_counts(chain, samples)
    chain.window_counts = np.where(counts > samples, DENSE_WINDOW_HEADINGS, WINDOW_HEADINGS)
    alpha, _ = _dynamic_programme(chain, [t.headings(k) for t, k in
                                          zip(targets, counts, strict=True)], "coarse")
    if not refine:
        return alpha
    step = TWO_PI / samples
    alpha = _refine(chain, alpha, sweeps, step)
    best = chain.length(alpha)
    for _ in range(rounds):
        cands = [np.concatenate([t.headings(samples, 0.5), _near(a, t, step)])
                 for a, t in zip(alpha, targets, strict=True)]
        trial, cost = _dynamic_programme(chain, cands, "safeguard", check=False)
        if cost + chain.segments >= best - TOLERANCE * max(1.0, best):
            break
        trial = _refine(chain, trial, sweeps, step)
        length = chain.length(trial)
        if length >= best - TOLERANCE * max(1.0, best):
            break
        alpha, best = trial, length
    return _cheap_moves(chain, alpha, _off_the_edge(chain, targets, alpha, chain.grid))


def _cheap_moves(chain: _Chain, alpha: np.ndarray, moved: np.ndarray) -> np.ndarray:
    """The knife-edge moves (``alpha`` to ``moved``) that cost at most :data:`EDGE_COST`
    (relative) each: a target's move clears its own sub-tour's margins with its neighbours
    held, which now and then takes a step that lengthens the chain far more than rounding
    (8e-5 rad, 2e-6 of the tour, on Kaya's Example 4); such a target keeps its heading."""
    moved = np.array(moved, dtype=float)
    length = chain.length(moved)
    for i in np.flatnonzero(moved != alpha):
        trial = moved.copy()
        trial[i] = alpha[i]
        shorter = chain.length(trial)
        if shorter < length - EDGE_COST * (1.0 + length):
            moved, length = trial, shorter
    return moved


def _solve_disks(chain: _Chain, targets: list[Target], refine: bool, sweeps: int,
                 rounds: int) -> MissionResult:
    """:func:`solve_mission` for a fixed order with disk targets (:mod:`dubtour.within`),
    without its bound."""
    passes, evaluations = solve_passes(chain.start, chain.goal, targets, chain.radius,
                                       chain.words, sweeps=sweeps if refine else 0,
                                       rounds=rounds if refine else 0)
    return _disk_result(chain, targets, passes, evaluations)


def _disk_result(chain: _Chain, targets: list[Target], passes: np.ndarray,
                 evaluations: int) -> MissionResult:
    """The mission flying through ``passes`` (n, 3), from chain.start to chain.goal."""
    passes = np.array(passes, dtype=float)
    passes[:, 2] = np.asarray(wrap_heading(passes[:, 2]), dtype=float)
    u = np.column_stack([np.cos(passes[:, 2]), np.sin(passes[:, 2])])
    a = np.column_stack([passes[:, :2] - chain.la[:, None] * u, passes[:, 2]])
    b = np.column_stack([passes[:, :2] + chain.lb[:, None] * u, passes[:, 2]])
    ends0 = [chain.start] + list(b)
    ends1 = list(a) + [chain.goal]
    legs = [shortest_path(s, g, chain.radius, chain.words)
            for s, g in zip(ends0, ends1, strict=True)]
    if any(leg is None for leg in legs):  # pragma: no cover - the programme checked this
        raise InvalidParameterError("words: no mission exists with these words")
    total = sum(leg.length for leg in legs) + float(np.sum(chain.la + chain.lb))
    n = len(targets)
    return MissionResult(total, passes[:, 2].copy(), legs, list(zip(a, b, strict=True)),
                         targets, chain.radius, chain.start, chain.goal,
                         evaluations + chain.evaluations[0], chain.words,
                         order=tuple(range(n)), flight_passes=passes)


def closed_disks(flown: list[Target], radius: float, words, passes: np.ndarray,
                 chain_options: dict) -> MissionResult:
    """A closed tour without depot through ``flown`` (in this order, some of them disks),
    from sampled passes (n, 3).

    As for point targets (:func:`dubtour.order._closed_chain`): one target's pass is held
    and the open disk solver chooses the others, from that pass's exit back to its entry;
    then the anchor moves half-way round and is held in turn, so every pass is chosen. Each
    step keeps the tour only if it is shorter. The result starts and ends at the first
    target's entry (``legs[0]`` is empty, ``legs[-1]`` closes the tour).
    """
    words = parse_words(words)
    refine = chain_options.get("refine", True) is not False
    sweeps = chain_options.get("sweeps", 50) if refine else 0
    rounds = chain_options.get("rounds", 3) if refine else 0
    n = len(flown)
    passes = np.array(passes, dtype=float).reshape(n, 3)
    la = np.array([t.approach for t in flown], dtype=float)
    lb = np.array([t.depart for t in flown], dtype=float)
    txy = np.array([[t.x, t.y] for t in flown], dtype=float)

    def ends(i, p):
        u = np.array([np.cos(p[2]), np.sin(p[2])])
        return (np.array([*(p[:2] - la[i] * u), p[2]]), np.array([*(p[:2] + lb[i] * u), p[2]]))

    def build(ps):
        entry0 = ends(0, ps[0])[0]
        chain = _Chain(entry0, entry0, txy, la, lb, radius, words)
        return _disk_result(chain, flown, ps, 0)

    best = build(passes)
    for anchor in ([0, n // 2] if n > 1 else []):
        rot = [(anchor + j) % n for j in range(n)]
        entry, exit_ = ends(anchor, passes[anchor])
        rest, evaluations = solve_passes(exit_, entry, [flown[i] for i in rot[1:]], radius,
                                         words, sweeps=sweeps, rounds=rounds)
        trial = passes.copy()
        for pos, i in enumerate(rot[1:]):
            trial[i] = rest[pos]
        res = build(trial)
        if res.length < best.length - 1e-12 * max(1.0, best.length):
            best, passes = res, trial
    return best
