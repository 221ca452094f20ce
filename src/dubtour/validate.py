"""Input checks shared by the whole package: one place, one wording for each error."""

from __future__ import annotations

import re
from typing import Any

import numpy as np

from . import _core
from .errors import DubtourError, InvalidParameterError, InvalidRadiusError, InvalidStateError


def _finite(x: float) -> bool:
    return -np.inf < x < np.inf


def _shape_text(a: np.ndarray) -> str:
    return str(tuple(a.shape))


#: Largest |heading| accepted, in radians (about 15,900 turns). The kernel's rounding analysis
#: (its snapping slack) assumes headings up to about this size; past it the reduction of a
#: heading modulo 2 pi loses digits (at 1e15 rad a path misses its goal by 0.14 radii), so a
#: heading beyond it is refused rather than reduced: reduce it modulo 2 pi yourself.
MAX_HEADING = 1e5


def heading_bound_text(value: Any, unit: str | None = "rad") -> str:
    """Why a heading ``value`` beyond :data:`MAX_HEADING` is refused: the one wording of the
    API, batch rows, the CLI and mission files. ``unit`` is the unit the value was given in
    (``"rad"``, ``"deg"``), or None where the value's text carries its own.

    >>> heading_bound_text(2e5).split(", ")[-1]
    'got 200000.0 rad; reduce it modulo 2 pi'
    """
    got = f"{value!r} {unit}" if unit else f"{value!r}"
    modulo = "2 pi" if unit == "rad" else "360 deg"
    return (f"|heading| must be at most {MAX_HEADING:g} rad (about "
            f"{np.degrees(MAX_HEADING):,.0f} deg), got {got}; reduce it modulo {modulo}")


def heading_message(field: str, value: float) -> str:
    """The error text for a heading of ``value`` rad beyond :data:`MAX_HEADING`."""
    return f"{field}: {heading_bound_text(value)}"


def bad_headings(values: Any) -> np.ndarray:
    """Boolean mask of the headings (any shape, radians) beyond :data:`MAX_HEADING` (NaN is
    not flagged here: finiteness is checked separately). For batch rows."""
    with np.errstate(invalid="ignore"):
        return np.abs(np.asarray(values, dtype=float)) > MAX_HEADING


def check_headings(values: Any, field: str, error: type[DubtourError] = InvalidStateError,
                   suffix: str = "") -> None:
    """Refuse any heading (radians, an array of any shape) beyond :data:`MAX_HEADING`,
    naming ``field`` (with the index of the first bad one, for an array, then ``suffix``)
    and the value: ``start[4].heading: ...``."""
    arr = np.asarray(values, dtype=float)
    bad = bad_headings(arr)
    if not np.any(bad):
        return
    where = tuple(int(i) for i in np.argwhere(bad)[0])
    index = f"[{', '.join(map(str, where))}]" if where else ""
    raise error(heading_message(f"{field}{index}{suffix}", float(arr[where])))


def as_heading(value: Any, field: str,
               error: type[DubtourError] = InvalidParameterError) -> float:
    """Return one heading in radians: a finite number of magnitude at most
    :data:`MAX_HEADING`, or raise naming ``field``.

    >>> as_heading(1e15, "target.heading")
    Traceback (most recent call last):
    ...
    dubtour.errors.InvalidParameterError: target.heading: |heading| must be at most 100000 \
rad (about 5,729,578 deg), got 1000000000000000.0 rad; reduce it modulo 2 pi
    """
    if isinstance(value, bool) or isinstance(value, str):
        raise error(f"{field}: expected a heading in radians, got {value!r}")
    try:
        x = float(value)
    except (TypeError, ValueError):
        raise error(f"{field}: expected a heading in radians, got {value!r}") from None
    if not np.isfinite(x):
        raise error(f"{field}: must be finite, got {x!r}")
    if abs(x) > MAX_HEADING:
        raise error(heading_message(field, x))
    return x


def batch_extent(states: np.ndarray) -> float | None:
    """For a large C-contiguous float (..., 3) batch of states whose every entry is finite and
    every heading within :data:`MAX_HEADING`: its largest |x| or |y|, from one compiled pass.
    None otherwise (a small, strided or bad batch: the NumPy checks then decide and say why).

    >>> batch_extent(np.tile([3.0, -4.0, 1.0], (100, 1)))
    4.0
    """
    if (states.size <= 96 or states.dtype != np.float64 or not states.flags.c_contiguous
            or states.shape[-1] != 3):
        return None
    far = _core.state_bounds(states, MAX_HEADING)
    return far if far >= 0.0 else None


def as_states(value: Any, name: str) -> np.ndarray:
    """Return ``value`` as a float array of shape (..., 3), or raise naming ``name``.

    Headings (the last entry) are refused past :data:`MAX_HEADING` rad."""
    try:
        arr = np.asarray(value, dtype=float)
    except (TypeError, ValueError):
        raise InvalidStateError(
            f"{name}: expected (x, y, heading) numbers, got {value!r}"
        ) from None
    if arr.shape == (3,):  # one state: checked on its three floats (the common case)
        x, y, h = arr.tolist()
        if _finite(x) and _finite(y) and -MAX_HEADING <= h <= MAX_HEADING:
            return arr
    if arr.ndim == 0 or arr.shape[-1] != 3:
        raise InvalidStateError(
            f"{name}: expected shape (3,) or (N, 3) for (x, y, heading), got {_shape_text(arr)}"
        )
    if batch_extent(arr) is not None:
        return arr  # a batch: checked in one compiled pass; the messages are worked out below
    if not np.all(np.isfinite(arr)):
        bad = arr.reshape(-1, 3)[~np.all(np.isfinite(arr.reshape(-1, 3)), axis=1)][0]
        raise InvalidStateError(f"{name}: every entry must be finite, got {tuple(bad.tolist())}")
    check_headings(arr[..., 2], name, suffix=".heading")
    return arr


def as_point(value: Any, name: str) -> np.ndarray:
    """Return ``value`` as a finite float array of shape (2,), or raise naming ``name``."""
    try:
        arr = np.asarray(value, dtype=float)
    except (TypeError, ValueError):
        raise InvalidStateError(f"{name}: expected (x, y) numbers, got {value!r}") from None
    if arr.shape != (2,):
        raise InvalidStateError(f"{name}: expected shape (2,) for (x, y), got {_shape_text(arr)}")
    x, y = arr.tolist()
    if not (_finite(x) and _finite(y)):
        raise InvalidStateError(f"{name}: every entry must be finite, got {tuple(arr.tolist())}")
    return arr


def as_points(value: Any, name: str) -> np.ndarray:
    """Return ``value`` as a finite float array of shape (..., 2), or raise naming ``name``
    (and the index of the first bad point)."""
    try:
        arr = np.asarray(value, dtype=float)
    except (TypeError, ValueError):
        raise InvalidStateError(f"{name}: expected (x, y) numbers, got {value!r}") from None
    if arr.ndim == 0 or arr.shape[-1] != 2:
        raise InvalidStateError(f"{name}: expected shape (2,) or (N, 2) for (x, y), got "
                                f"{_shape_text(arr)}")
    bad = ~np.all(np.isfinite(arr), axis=-1)
    if np.any(bad):
        where = tuple(int(i) for i in np.argwhere(bad)[0])
        index = f"[{', '.join(map(str, where))}]" if where else ""
        raise InvalidStateError(f"{name}{index}: every entry must be finite, got "
                                f"{tuple(arr[where].tolist())}")
    return arr


def as_lengths(value: Any, name: str) -> np.ndarray:
    """Return ``value`` as a float array of finite numbers (any sign and shape), or raise
    naming ``name`` (and the index of the first bad entry)."""
    try:
        arr = np.asarray(value, dtype=float)
    except (TypeError, ValueError):
        raise InvalidParameterError(f"{name}: expected numbers, got {value!r}") from None
    bad = ~np.isfinite(arr)
    if np.any(bad):
        where = tuple(int(i) for i in np.argwhere(bad)[0])
        index = f"[{', '.join(map(str, where))}]" if where else ""
        raise InvalidParameterError(f"{name}{index}: must be finite, got {float(arr[where])!r}")
    return arr


def as_positive(value: Any, name: str, error: type[DubtourError] = InvalidParameterError
                ) -> np.ndarray:
    """Return ``value`` as a float array of positive finite numbers, or raise naming ``name``."""
    try:
        arr = np.asarray(value, dtype=float)
    except (TypeError, ValueError):
        raise error(f"{name}: expected a positive number, got {value!r}") from None
    if arr.ndim == 0 and 0.0 < float(arr) < np.inf:
        return arr
    bad = ~(np.isfinite(arr) & (arr > 0))
    if np.any(bad):
        shown = arr if arr.ndim == 0 else arr[bad].ravel()[0]
        raise error(f"{name}: must be positive and finite, got {float(shown)!r}")
    return arr


def as_radius(value: Any, name: str = "radius") -> np.ndarray | float:
    """Return a positive finite radius (a float, or an array for per-pair radii)."""
    arr = as_positive(value, name, InvalidRadiusError)
    return float(arr) if arr.ndim == 0 else arr


def as_state(value: Any, name: str) -> np.ndarray:
    """Return one state (x, y, heading) as a float array of shape (3,), or raise."""
    q = as_states(value, name)
    if q.shape != (3,):
        raise InvalidStateError(f"{name}: expected one state (x, y, heading), got shape "
                                f"{q.shape}")
    return q


def as_length(value: Any, name: str) -> float:
    """Return a finite float (any sign), or raise naming ``name`` (text is not a number)."""
    if isinstance(value, str | bytes):
        raise InvalidParameterError(f"{name}: expected a number, got {value!r}")
    try:
        x = float(value)
    except (TypeError, ValueError):
        raise InvalidParameterError(f"{name}: expected a number, got {value!r}") from None
    if not np.isfinite(x):
        raise InvalidParameterError(f"{name}: must be finite, got {x!r}")
    return x


def as_choice(value: Any, name: str, choices: tuple[str, ...]) -> str:
    """Return ``value`` if it is one of ``choices``, else raise listing them."""
    if not isinstance(value, str) or value not in choices:
        raise InvalidParameterError(
            f"{name}: expected one of {', '.join(choices)}, got {value!r}"
        )
    return value


#: Largest coordinate, in the problem's unit and in turning radii. The kernel squares
#: coordinate differences, and distances divided by the radius; past ~1e154 the squares
#: overflow double precision.
MAX_EXTENT = 1e150


def extents(radius, *coordinates) -> tuple[np.ndarray, np.ndarray]:
    """Per element (broadcasting), the largest |coordinate| and that in radii."""
    with np.errstate(over="ignore", invalid="ignore", divide="ignore"):
        far = np.max(np.abs(np.broadcast_arrays(*coordinates)), axis=0)
        return far, far / np.asarray(radius, dtype=float)


def extent_message(far: float, radii: float) -> str:
    return (f"positions up to {far:.3g} from the origin ({radii:.3g} radii) are too far for "
            f"double precision (at most {MAX_EXTENT:.0e}, and {MAX_EXTENT:.0e} radii)")


def check_extent(radius, names: str, *coordinates) -> None:
    """Refuse positions more than MAX_EXTENT from the origin, or more than MAX_EXTENT radii
    (their squares overflow), naming the fields; ``coordinates`` are arrays of x/y values
    broadcasting against ``radius``."""
    if isinstance(radius, float) and all(np.ndim(c) == 1 and len(c) <= 3 for c in coordinates):
        # one problem: a few floats, summed so that a NaN anywhere takes the general path
        values = [abs(v) for c in coordinates for v in np.asarray(c, dtype=float).tolist()]
        if sum(values) <= MAX_EXTENT * min(1.0, radius):
            return
    r = np.asarray(radius, dtype=float)
    coords = [np.asarray(c, dtype=float) for c in coordinates]
    # reductions over the (possibly strided) inputs: no temporary as large as a batch
    far = max(max(float(np.max(c, initial=0.0)), -float(np.min(c, initial=0.0)))
              for c in coords)
    if far <= MAX_EXTENT * min(1.0, float(np.min(r, initial=np.inf))):
        return  # the common case, decided without a pass per pair
    radii = max(float(np.max(extents(r, c)[1], initial=0.0)) for c in coords)
    if far > MAX_EXTENT or radii > MAX_EXTENT:
        raise InvalidStateError(f"{names}: {extent_message(far, radii)}; measure them in a unit "
                                "nearer the radius, or from a nearer origin")


def as_count(value: Any, name: str, low: int, high: int | None = None, why: str = "") -> int:
    """Return ``value`` as an int in [low, high] (a bool is not a count), or raise naming
    ``name``; ``why`` says what bounds it (appended to the message)."""
    span = f">= {low:,}" if high is None else f"from {low:,} to {high:,}"
    if isinstance(value, bool | np.bool_) or not isinstance(value, int | np.integer):
        raise InvalidParameterError(f"{name}: expected an integer {span}, got {value!r}")
    v = int(value)
    if v < low or (high is not None and v > high):
        raise InvalidParameterError(f"{name}: expected an integer {span}, got {v!r}"
                                    + (f" ({why})" if why else ""))
    return v


def as_flag(value: Any, name: str) -> bool:
    """Return ``value`` as a bool (True/False only), or raise naming ``name``."""
    if not isinstance(value, bool | np.bool_):
        raise InvalidParameterError(f"{name}: expected True or False, got {value!r}")
    return bool(value)


#: Most stations a sampling of a path or a mission may hold (each becomes a waypoint in
#: exports; a million is already far more than an autopilot's mission can take).
MAX_STATIONS = 1_000_000


def as_step(value: Any, length: float, name: str = "step") -> float:
    """Return a positive sampling step along a path of ``length``, or raise naming ``name``
    when it is not a positive finite number or would give more than :data:`MAX_STATIONS`
    stations (the message says which step is the smallest allowed)."""
    step = as_length(value, name)
    if not step > 0:
        raise InvalidParameterError(f"{name}: must be positive, got {step!r}")
    with np.errstate(over="ignore"):
        count = length / step
    if not count <= MAX_STATIONS:
        raise InvalidParameterError(
            f"{name}: {step!r} would sample a length of {length:.6g} at {count:.3g} stations, "
            f"more than {MAX_STATIONS:,}; use a step of at least "
            f"{length / MAX_STATIONS:.3g}")
    return step


# C0 and C1 control characters, DEL, lone surrogates (not encodable in UTF-8) and the two
# non-characters XML 1.0 forbids: none of them may reach a file or a terminal raw.
_UNPRINTABLE = re.compile("[\x00-\x1f\x7f-\x9f\ud800-\udfff\ufffe\uffff]")


def _escape(match: re.Match) -> str:
    c = ord(match[0])
    return f"\\x{c:02x}" if c < 0x100 else f"\\u{c:04x}"


def printable(text: str, keep: str = "\n\t") -> str:
    r"""``text`` with every control character (but those in ``keep``) written as an escape
    (``\x1b``), so that printing it cannot drive the terminal.

    >>> printable("a\x1b[31mb\x00")
    'a\\x1b[31mb\\x00'
    """
    return _UNPRINTABLE.sub(lambda m: m[0] if m[0] in keep else _escape(m), text)


def as_name(value: Any, name: str) -> str:
    """Return ``value`` if it is a string of printable characters, else raise naming
    ``name``: control characters cannot be written into XML (KML) and would drive a
    terminal that prints them."""
    if not isinstance(value, str):
        raise InvalidParameterError(f"{name}: expected a string, got {value!r}")
    bad = _UNPRINTABLE.search(value)
    if bad is not None:
        raise InvalidParameterError(
            f"{name}: '{printable(value, keep='')}' holds the control character "
            f"{_escape(bad)} (at {bad.start()}); a name must be printable text")
    return value


def as_speed(value: Any, length: float, radius: float, name: str = "speed") -> float:
    """Return a positive finite speed for flying ``length`` on turns of ``radius``, or raise
    naming ``name``: also when the durations (length / speed) or the turn rates
    (speed / radius) would overflow double precision."""
    speed = as_length(value, name)
    if not speed > 0:
        raise InvalidParameterError(f"{name}: must be positive, got {speed!r}")
    with np.errstate(over="ignore", divide="ignore"):
        duration, rate = length / speed, speed / radius
    if not (np.isfinite(duration) and np.isfinite(rate)):
        raise InvalidParameterError(
            f"{name}: {speed!r} is out of range for a length of {length:.6g} and a radius of "
            f"{radius:.6g}: the {'durations' if not np.isfinite(duration) else 'turn rates'} "
            f"overflow double precision")
    return speed


def as_workers(value: Any, name: str = "workers") -> int:
    """A thread count for the compiled core: None means every core (0 to the core), else an
    integer >= 1.

    >>> as_workers(None), as_workers(2)
    (0, 2)
    """
    if value is None:
        return 0
    if isinstance(value, bool) or not isinstance(value, (int, np.integer)) or value < 1:
        raise InvalidParameterError(f"{name} must be None or an integer >= 1, got {value!r}")
    return int(min(value, 1024))
