"""A Dubins path as an object: four fields, everything else derived."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from .dubins import flight_states, segment_table, shortest_table
from .errors import InvalidParameterError
from .motion import advance, wrap_heading
from .validate import as_lengths, as_radius, as_speed, as_states, as_step
from .words import CURVATURE, WORDS, WordsLike, parse_words

_NAMES = {"L": "left", "S": "straight", "R": "right"}


@dataclass(frozen=True)
class Segment:
    """One constant-curvature piece of a path.

    >>> shortest_path((0, 0, 0), (0, 2, np.pi), 1.0).segments[2]
    Segment(type='L', length=3.141592653589793, curvature=1.0)
    """

    type: str
    """``"L"``, ``"S"`` or ``"R"``."""
    length: float
    """Arc length, in the unit of the positions."""
    curvature: float
    """+1 / radius for a left turn, 0 straight, -1 / radius for a right turn."""


@dataclass(frozen=True)
class Control:
    """One piece of the control history: a constant turn rate held for a duration.

    >>> shortest_path((0, 0, 0), (0, 2, np.pi), 1.0).controls(speed=2.0)[2]
    Control(turn_rate=2.0, duration=1.5707963267948966)
    """

    turn_rate: float
    """omega in rad per time unit; positive turns left (counter-clockwise)."""
    duration: float


@dataclass(frozen=True)
class TurningCircle:
    """A circle the path turns on: centre, radius and sense (+1 left / CCW, -1 right / CW).

    >>> shortest_path((0, 0, 0), (0, 2, np.pi), 1.0).circles[0]
    TurningCircle(x=0.0, y=1.0, radius=1.0, direction=1)
    """

    x: float
    y: float
    radius: float
    direction: int


@dataclass(frozen=True)
class DubinsPath:
    """A three-segment path of the vehicle: start state, radius, normalised segments, word.

    ``params`` are the segment lengths divided by the radius (the turn angles of the arcs, in
    radians). Build one with :func:`shortest_path`.

    >>> path = shortest_path((0, 0, 0), (2, 4, np.pi), 1.0)
    >>> path.word, [round(s / np.pi, 6) for s in path.params], round(path.length, 6)
    ('LSL', [0.25, 0.900316, 0.75], 5.97002)
    """

    start: tuple[float, float, float]
    radius: float
    params: tuple[float, float, float]
    word: str

    @property
    def index(self) -> int:
        return WORDS.index(self.word)

    @property
    def segment_lengths(self) -> tuple[float, float, float]:
        """The three segment lengths, in the unit of the positions."""
        return tuple(float(p * self.radius) for p in self.params)  # type: ignore[return-value]

    @property
    def length(self) -> float:
        return float(sum(self.params) * self.radius)

    @property
    def segments(self) -> list[Segment]:
        return [
            Segment(c, s, float(k) / self.radius)
            for c, s, k in zip(self.word, self.segment_lengths, CURVATURE[self.index], strict=True)
        ]

    def _junctions(self) -> np.ndarray:
        return flight_states(
            np.array(self.start), np.array(self.index), np.array(self.params), self.radius
        )

    @property
    def end(self) -> tuple[float, float, float]:
        """The state reached by flying the path (heading wrapped into [0, 2 pi))."""
        x, y, h = self._junctions()[3]
        return float(x), float(y), float(wrap_heading(h))

    def state_at(self, s):
        """State (x, y, heading) after arc length ``s`` (a number or an array), clipped to the path.

        Headings are unwrapped (they grow continuously along the path).
        """
        s = np.clip(as_lengths(s, "s"), 0.0, self.length)
        states = self._junctions()
        lengths = np.array(self.segment_lengths)
        bounds = np.concatenate([[0.0], np.cumsum(lengths)])
        seg = np.clip(np.searchsorted(bounds, s, side="right") - 1, 0, 2)
        origin = states[seg]
        k = CURVATURE[self.index][seg]
        x, y, h = advance(origin[..., 0], origin[..., 1], origin[..., 2], k, s - bounds[seg],
                          self.radius)
        return np.stack([x, y, h], axis=-1)

    def curvature_at(self, s):
        """Signed curvature (+1/r left, 0 straight, -1/r right) at arc length ``s``.

        At a junction the segment that starts there counts, except at the very end.
        """
        s = np.clip(as_lengths(s, "s"), 0.0, self.length)
        bounds = np.concatenate([[0.0], np.cumsum(self.segment_lengths)])
        seg = np.clip(np.searchsorted(bounds, s, side="right") - 1, 0, 2)
        return CURVATURE[self.index][seg] / self.radius

    def sample(self, step: float) -> np.ndarray:
        """States every ``step`` of arc length, shape (K, 3), always ending exactly at the end.

        >>> shortest_path((0, 0, 0), (3, 0, 0), 1.0).sample(1.0)[:, 0].tolist()
        [0.0, 1.0, 2.0, 3.0]
        """
        step = as_step(step, self.length)
        n = int(np.floor(self.length / step + 1e-9))
        s = np.arange(n + 1) * step
        if self.length - s[-1] > 1e-12 * max(1.0, self.length):
            s = np.append(s, self.length)
        else:
            s[-1] = self.length
        return self.state_at(s)

    def controls(self, speed: float = 1.0) -> list[Control]:
        """Control history at constant ``speed``: turn rate and duration of each segment."""
        speed = as_speed(speed, self.length, self.radius)
        return [Control(seg.curvature * speed, seg.length / speed) for seg in self.segments]

    @property
    def circles(self) -> list[TurningCircle]:
        """The turning circle of each turning segment (for pictures), in path order."""
        states = self._junctions()
        out = []
        for i, c in enumerate(self.word):
            if c == "S":
                continue
            k = CURVATURE[self.index][i]
            x, y, h = states[i]
            out.append(
                TurningCircle(
                    float(x - k * self.radius * np.sin(h)),
                    float(y + k * self.radius * np.cos(h)),
                    self.radius,
                    int(k),
                )
            )
        return out

    def _repr_svg_(self) -> str:
        """A picture of this path for Jupyter's rich display (see :mod:`dubtour.svg`)."""
        from .svg import path_svg

        return path_svg(self)

    def to_dict(self) -> dict:
        """A JSON-ready description of the path."""
        return {
            "word": self.word,
            "length": self.length,
            "radius": self.radius,
            "start": list(self.start),
            "end": list(self.end),
            "segments": [
                {"type": s.type, "turn": _NAMES[s.type], "length": s.length} for s in self.segments
            ],
        }


def _path(q0: np.ndarray, r: float, index: int, params: np.ndarray) -> DubinsPath:
    return DubinsPath(
        tuple(map(float, q0)),  # type: ignore[arg-type]
        float(r),
        tuple(map(float, params)),  # type: ignore[arg-type]
        WORDS[index],
    )


def _scalar_inputs(q0, q1, radius):
    q0 = as_states(q0, "start")
    q1 = as_states(q1, "goal")
    if q0.shape != (3,) or q1.shape != (3,):
        raise InvalidParameterError(
            "shortest_path takes one pair of states of shape (3,); "
            f"got start {q0.shape} and goal {q1.shape} (use segment_table for batches)"
        )
    r = as_radius(radius)
    if not isinstance(r, float):
        raise InvalidParameterError(f"radius: expected one number, got shape {np.shape(r)}")
    return q0, q1, r


def shortest_path(q0, q1, radius: float, words: WordsLike = "all") -> DubinsPath | None:
    """The shortest path from ``q0`` to ``q1`` (each (x, y, heading)), or None if no allowed
    word connects them (only possible with a restricted word set).

    >>> p = shortest_path((0, 0, 0), (0, 0, np.pi), 1.0)  # turn back on the spot
    >>> p.word, [round(s / np.pi, 6) for s in p.params]
    ('RLR', [0.333333, 1.666667, 0.333333])
    """
    q0, q1, r = _scalar_inputs(q0, q1, radius)
    index, params = shortest_table(q0, q1, r, words)
    if int(index) < 0:
        return None
    return _path(q0, r, int(index), params)


def candidates(q0, q1, radius: float, words: WordsLike = "all") -> dict[str, DubinsPath | None]:
    """Every word's path from ``q0`` to ``q1`` (None where the word does not exist), by word.

    >>> c = candidates((0, 0, 0), (4, 0, 0), 1.0)
    >>> {w: round(p.length, 3) if p else None for w, p in c.items()}["LSR"]
    4.0
    """
    q0, q1, r = _scalar_inputs(q0, q1, radius)
    table = segment_table(q0, q1, r, words)
    out: dict[str, DubinsPath | None] = {}
    for w in parse_words(words):
        i = WORDS.index(w)
        out[w] = None if np.isnan(table[i]).any() else _path(q0, r, i, table[i])
    return out
