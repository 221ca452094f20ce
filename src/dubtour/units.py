"""Quantities with their units written out, as a mission file gives them, turned into SI.

A mission file says ``speed = "18 m/s"`` or ``approach = "1.2 km"``; this module reads such
strings and returns SI floats (metres, metres per second, radians, radians per second). A bare
number is refused rather than guessed at: ``"350"`` could be metres, feet or kilometres, and a
wrong guess flies a real aircraft into the wrong place.

>>> parse_length("1.2 km", "approach")
1200.0
>>> round(parse_speed("35 kn", "speed"), 6)
18.005556
>>> radius_from_turn_rate(18.0, parse_turn_rate("0.2 rad/s", "turn_rate"))
90.0
"""

from __future__ import annotations

import math
import re
from typing import Any

import numpy as np

from .errors import InvalidParameterError, InvalidQuantityError
from .validate import as_positive

STANDARD_GRAVITY = 9.80665
"""Standard acceleration of gravity, m/s² (the CGPM's conventional value)."""

_DEG = math.pi / 180.0

#: Accepted units of each kind, with the factor that takes a value in that unit to SI.
#: The foot, the statute mile and the nautical mile are the international (exact) ones.
UNITS: dict[str, dict[str, float]] = {
    "length": {"m": 1.0, "km": 1000.0, "ft": 0.3048, "mi": 1609.344, "nmi": 1852.0},
    "speed": {
        "m/s": 1.0,
        "km/h": 1000.0 / 3600.0,
        "kn": 1852.0 / 3600.0,
        "kt": 1852.0 / 3600.0,
        "mph": 1609.344 / 3600.0,
        "ft/s": 0.3048,
    },
    "angle": {"deg": _DEG, "°": _DEG, "rad": 1.0},
    "turn rate": {"deg/s": _DEG, "°/s": _DEG, "rad/s": 1.0},
}

_EXAMPLE = {"length": "350 m", "speed": "18 m/s", "angle": "25 deg", "turn rate": "12 deg/s"}

# A number (with optional sign, decimals and exponent), optional blanks, then the unit.
_QUANTITY = re.compile(
    r"^\s*(?P<number>[+-]?(?:\d+(?:\.\d*)?|\.\d+)(?:[eE][+-]?\d+)?)\s*(?P<unit>\S.*?)?\s*$"
)


def _accepted(kind: str) -> str:
    return ", ".join(UNITS[kind])


def parse_quantity(value: Any, kind: str, field: str, *, positive: bool = False) -> float:
    """Read ``value`` (e.g. ``"18 m/s"``) as a quantity of ``kind`` and return it in SI.

    ``kind`` is one of ``length``, ``speed``, ``angle`` or ``turn rate``; ``field`` names the
    mission-file key, for the error message. With ``positive=True`` zero and negative values
    are refused too.

    >>> parse_quantity("1000 ft", "length", "altitude")
    304.8
    >>> parse_quantity(350, "length", "approach")
    Traceback (most recent call last):
    ...
    dubtour.errors.InvalidQuantityError: approach: 350 has no unit; write the length with \
one of its units (m, km, ft, mi, nmi), e.g. '350 m'
    """
    if kind not in UNITS:
        raise InvalidParameterError(
            f"kind: expected one of {', '.join(UNITS)}, got {kind!r}"
        )
    hint = f"one of its units ({_accepted(kind)}), e.g. {_EXAMPLE[kind]!r}"
    if isinstance(value, bool) or not isinstance(value, str):
        if isinstance(value, int | float):
            raise InvalidQuantityError(
                f"{field}: {value!r} has no unit; write the {kind} with {hint}"
            )
        raise InvalidQuantityError(
            f"{field}: expected a {kind} as text with {hint}, got {value!r}"
        )
    match = _QUANTITY.match(value)
    if match is None:
        raise InvalidQuantityError(
            f"{field}: {value!r} is not a number followed by a unit; write the {kind} with {hint}"
        )
    unit = match["unit"]
    if unit is None:
        raise InvalidQuantityError(
            f"{field}: {value!r} has no unit; write the {kind} with {hint}"
        )
    factor = UNITS[kind].get(unit)
    if factor is None:
        raise InvalidQuantityError(
            f"{field}: unknown {kind} unit {unit!r} in {value!r}; accepted units: "
            f"{_accepted(kind)}"
        )
    number = float(match["number"])
    si = number * factor
    if not math.isfinite(si):
        raise InvalidQuantityError(f"{field}: {value!r} is not finite")
    if positive and not si > 0.0:
        raise InvalidQuantityError(f"{field}: must be positive, got {value!r}")
    return si


def parse_length(value: Any, field: str = "length", *, positive: bool = False) -> float:
    """A length in metres, from ``"1.2 km"``, ``"350 m"``, ``"2 nmi"``, ``"1000 ft"`` or mi."""
    return parse_quantity(value, "length", field, positive=positive)


def parse_speed(value: Any, field: str = "speed", *, positive: bool = False) -> float:
    """A speed in m/s, from ``"18 m/s"``, ``"65 km/h"``, ``"35 kn"`` (or ``kt``), mph, ft/s."""
    return parse_quantity(value, "speed", field, positive=positive)


def parse_angle(value: Any, field: str = "angle", *, positive: bool = False) -> float:
    """An angle in radians, from ``"25 deg"`` (or ``"25 °"``) or ``"0.4 rad"``.

    The number is taken as written: no compass conversion happens here.
    """
    return parse_quantity(value, "angle", field, positive=positive)


def parse_turn_rate(value: Any, field: str = "turn_rate", *, positive: bool = False) -> float:
    """A turn rate in rad/s, from ``"12 deg/s"`` (or ``"12 °/s"``) or ``"0.2 rad/s"``."""
    return parse_quantity(value, "turn rate", field, positive=positive)


def _answer(arr: np.ndarray):
    return float(arr) if arr.ndim == 0 else arr


def radius_from_turn_rate(speed, turn_rate):
    """Minimum turning radius r = v / ω (m), from speed (m/s) and maximum turn rate (rad/s).

    Takes scalars or arrays (broadcast) and answers in kind.

    >>> radius_from_turn_rate(18.0, 0.2)
    90.0
    """
    v = as_positive(speed, "speed")
    w = as_positive(turn_rate, "turn_rate")
    return _answer(v / w)


def radius_from_bank_angle(speed, bank, g: float = STANDARD_GRAVITY):
    """Minimum turning radius r = v² / (g tan φ) (m) of a coordinated level turn.

    ``speed`` in m/s, ``bank`` (the maximum bank angle φ) in radians, strictly between 0 and
    π/2; ``g`` in m/s². Takes scalars or arrays (broadcast) and answers in kind.

    >>> round(radius_from_bank_angle(18.0, math.radians(45.0)), 6)
    33.038805
    """
    v = as_positive(speed, "speed")
    gg = as_positive(g, "g")
    try:
        phi = np.asarray(bank, dtype=float)
    except (TypeError, ValueError):
        raise InvalidParameterError(
            f"bank_angle: expected an angle in radians, got {bank!r}"
        ) from None
    bad = ~(np.isfinite(phi) & (phi > 0.0) & (phi < 0.5 * math.pi))
    if np.any(bad):
        shown = float(phi if phi.ndim == 0 else phi[bad].ravel()[0])
        raise InvalidParameterError(
            f"bank_angle: must lie strictly between 0 and 90 deg (0 and pi/2 rad), got "
            f"{shown!r} rad ({math.degrees(shown) if math.isfinite(shown) else shown!r} deg)"
        )
    return _answer(v * v / (gg * np.tan(phi)))
