"""dubtour: shortest Dubins paths and optimal target touring for fixed-wing UAVs.

Conventions, stated once for the whole package:

- A state is (x, y, heading). Positions are in any one length unit (the radius uses the same
  unit); the heading is in radians, counter-clockwise from +x ("east").
- Words: L = turn left (counter-clockwise), R = turn right (clockwise), S = straight.
- For touring, alpha is the heading along the straight constraint segment through the target.
- Compass headings (0 = north, clockwise) and degrees appear only at the edges (CLI, exports).
"""

from .dubins import (
    candidate_lengths,
    segment_table,
    shortest_length,
    shortest_length_gradient,
    shortest_table,
)
from .errors import (
    DubtourError,
    InvalidParameterError,
    InvalidRadiusError,
    InvalidStateError,
    UnknownWordError,
)
from .mission import MissionResult, Target, solve_mission
from .path import Control, DubinsPath, Segment, TurningCircle, candidates, shortest_path
from .tour import Breakpoint, TourProblem, TourResult, solve_tour, solve_tours
from .words import FAMILIES, WORDS, parse_words

__version__ = "0.1.0"

__all__ = [
    "FAMILIES",
    "WORDS",
    "Control",
    "DubinsPath",
    "DubtourError",
    "InvalidParameterError",
    "InvalidRadiusError",
    "InvalidStateError",
    "Breakpoint",
    "MissionResult",
    "Segment",
    "Target",
    "TourProblem",
    "TeamResult",
    "TourResult",
    "TurningCircle",
    "UnknownWordError",
    "Vehicle",
    "__version__",
    "candidate_lengths",
    "candidates",
    "parse_words",
    "segment_table",
    "shortest_length",
    "shortest_length_gradient",
    "shortest_path",
    "shortest_table",
    "solve_mission",
    "solve_team",
    "solve_tour",
    "solve_tours",
]


# Teams are loaded on first use (``dubtour.solve_team``): most programs plan one vehicle, and
# ``import dubtour`` should cost little more than NumPy.
_LAZY = {"TeamResult": "team", "Vehicle": "team", "solve_team": "team"}


def __getattr__(name: str):
    if name in _LAZY:
        import importlib

        value = getattr(importlib.import_module(f".{_LAZY[name]}", __name__), name)
        globals()[name] = value
        return value
    raise AttributeError(f"module {__name__!r} has no attribute {name!r}")


def __dir__() -> list[str]:
    return sorted(set(globals()) | set(_LAZY))
