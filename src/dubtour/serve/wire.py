"""What the planner page's API sends and checks, shared by its endpoints: unknown fields
refused, non-finite numbers sent as null, and a leg drawn as points.

>>> known({"radius": 1}, ("radius",))
>>> known({"radus": 1}, ("radius", "words"))
Traceback (most recent call last):
...
dubtour.errors.InvalidParameterError: radus: unknown field; expected one of radius, words
"""

from __future__ import annotations

import math
from collections.abc import Mapping

import numpy as np

from ..dubins import flight_states
from ..errors import InvalidParameterError
from ..motion import TWO_PI, advance
from ..words import CURVATURE

FINE_STEP = math.pi / 90
"""Turn between two points of a drawn arc, rad (2 degrees: smooth at any zoom)."""
DRAFT_STEP = math.pi / 30
"""The same for a draft drawn while a handle is dragged (6 degrees: a third of the points)."""


def known(doc: Mapping, keys: tuple[str, ...]) -> None:
    """Refuse a field of ``doc`` that is not one of ``keys``, naming it and the known ones."""
    for key in doc:
        if key not in keys:
            raise InvalidParameterError(f"{key}: unknown field; expected one of "
                                        f"{', '.join(keys)}", field=key)


def finite(values) -> list:
    """``values`` as a JSON list, null where a value is not finite (JSON has no infinity).

    >>> finite([1.0, float("inf")])
    [1.0, None]"""
    return [float(v) if math.isfinite(v) else None for v in np.asarray(values, dtype=float)]


def leg_geometry(path, step: float = FINE_STEP) -> dict | None:
    """A leg as the page draws it: its segments as points (a point every ``step`` radians of
    turn), its turning circles, word and length (None for no leg).

    >>> from dubtour import shortest_path
    >>> g = leg_geometry(shortest_path((0, 0, 0), (0, 2, 3.141592653589793), 1.0))
    >>> g["word"], [len(s["points"]) for s in g["segments"]], len(g["circles"])
    ('LSL', [3, 2, 91], 2)"""
    return legs_geometry([path], step)[0]


def legs_geometry(paths: list, step: float = FINE_STEP, digits: int = 12
                  ) -> list[dict | None]:
    """:func:`leg_geometry` of every path at once: the states of all the drawn points are
    flown in one call of the kernel's ``advance`` (a mission's legs cost one call, not one
    per leg and segment). Points are rounded to ``digits`` decimals.

    >>> from dubtour import shortest_path
    >>> legs = legs_geometry([shortest_path((0, 0, 0), (4, 0, 0), 1.0), None])
    >>> legs[0]["word"], legs[0]["segments"][1]["points"], legs[1]
    ('LSL', [[0.0, 0.0], [4.0, 0.0]], None)"""
    real = [p for p in paths if p is not None]
    if not real:
        return [None] * len(paths)
    radius = np.array([p.radius for p in real], dtype=float)
    curv = CURVATURE[np.array([p.index for p in real])]  # (n, 3): +1 left, 0, -1 right
    junctions = flight_states(np.array([p.start for p in real], dtype=float),
                              np.array([p.index for p in real]),
                              np.array([p.params for p in real], dtype=float), radius)
    lengths = np.array([p.segment_lengths for p in real], dtype=float)
    turn = lengths / radius[:, None]
    counts = np.where(curv == 0, 2, np.clip(np.ceil(turn / step).astype(int) + 1, 3, 400))
    counts = counts.ravel()  # per (leg, segment), row-major
    piece = np.repeat(np.arange(counts.size), counts)  # the (leg, segment) of each point
    first = np.concatenate([[0], np.cumsum(counts)[:-1]])
    frac = (np.arange(piece.size) - first[piece]) / (counts[piece] - 1)
    leg, seg = np.divmod(piece, 3)
    origin = junctions[leg, seg]
    x, y, _ = advance(origin[:, 0], origin[:, 1], origin[:, 2], curv[leg, seg],
                      frac * lengths[leg, seg], radius[leg])
    points = np.round(np.stack([x, y], axis=-1), digits)
    parts = np.split(points, np.cumsum(counts)[:-1])
    out = []
    for j, p in enumerate(real):
        h = junctions[j, :3, 2]
        centre_x = junctions[j, :3, 0] - curv[j] * p.radius * np.sin(h)
        centre_y = junctions[j, :3, 1] + curv[j] * p.radius * np.cos(h)
        end = junctions[j, 3]
        out.append({
            "word": p.word, "length": p.length, "start": list(p.start),
            "end": [float(end[0]), float(end[1]), float(end[2] % TWO_PI)],
            "segments": [{"type": kind, "length": float(lengths[j, k]),
                          "points": parts[3 * j + k].tolist()}
                         for k, kind in enumerate(p.word)],
            "circles": [{"x": float(centre_x[k]), "y": float(centre_y[k]), "radius": p.radius,
                         "direction": int(curv[j, k])}
                        for k, kind in enumerate(p.word) if kind != "S"],
        })
    it = iter(out)
    return [None if p is None else next(it) for p in paths]
