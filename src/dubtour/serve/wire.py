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

from ..errors import InvalidParameterError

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
    turn), its turning circles, word and length.

    >>> from dubtour import shortest_path
    >>> g = leg_geometry(shortest_path((0, 0, 0), (0, 2, 3.141592653589793), 1.0))
    >>> g["word"], [len(s["points"]) for s in g["segments"]], len(g["circles"])
    ('LSL', [3, 2, 91], 2)"""
    if path is None:
        return None
    lengths = path.segment_lengths
    bounds = np.concatenate([[0.0], np.cumsum(lengths)])
    stations = []
    for k, kind in enumerate(path.word):
        turn = lengths[k] / path.radius
        count = 2 if kind == "S" else int(min(400, max(3, math.ceil(turn / step) + 1)))
        stations.append(np.linspace(bounds[k], bounds[k + 1], count))
    points = np.round(path.state_at(np.concatenate(stations))[:, :2], 12)  # one flight
    cuts = np.cumsum([len(s) for s in stations])[:-1]
    segments = [{"type": kind, "length": lengths[k], "points": part.tolist()}
                for k, (kind, part) in enumerate(zip(path.word, np.split(points, cuts),
                                                     strict=True))]
    return {"word": path.word, "length": path.length, "start": list(path.start),
            "end": list(path.end), "segments": segments,
            "circles": [{"x": c.x, "y": c.y, "radius": c.radius, "direction": c.direction}
                        for c in path.circles]}
