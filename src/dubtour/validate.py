"""Input checks shared by the whole package: one place, one wording for each error."""

from __future__ import annotations

from typing import Any

import numpy as np

from .errors import DubtourError, InvalidParameterError, InvalidRadiusError, InvalidStateError


def _shape_text(a: np.ndarray) -> str:
    return str(tuple(a.shape))


def as_states(value: Any, name: str) -> np.ndarray:
    """Return ``value`` as a float array of shape (..., 3), or raise naming ``name``."""
    try:
        arr = np.asarray(value, dtype=float)
    except (TypeError, ValueError):
        raise InvalidStateError(
            f"{name}: expected (x, y, heading) numbers, got {value!r}"
        ) from None
    if arr.ndim == 0 or arr.shape[-1] != 3:
        raise InvalidStateError(
            f"{name}: expected shape (3,) or (N, 3) for (x, y, heading), got {_shape_text(arr)}"
        )
    if not np.all(np.isfinite(arr)):
        bad = arr.reshape(-1, 3)[~np.all(np.isfinite(arr.reshape(-1, 3)), axis=1)][0]
        raise InvalidStateError(f"{name}: every entry must be finite, got {tuple(bad.tolist())}")
    return arr


def as_point(value: Any, name: str) -> np.ndarray:
    """Return ``value`` as a finite float array of shape (2,), or raise naming ``name``."""
    try:
        arr = np.asarray(value, dtype=float)
    except (TypeError, ValueError):
        raise InvalidStateError(f"{name}: expected (x, y) numbers, got {value!r}") from None
    if arr.shape != (2,):
        raise InvalidStateError(f"{name}: expected shape (2,) for (x, y), got {_shape_text(arr)}")
    if not np.all(np.isfinite(arr)):
        raise InvalidStateError(f"{name}: every entry must be finite, got {tuple(arr.tolist())}")
    return arr


def as_positive(value: Any, name: str, error: type[DubtourError] = InvalidParameterError
                ) -> np.ndarray:
    """Return ``value`` as a float array of positive finite numbers, or raise naming ``name``."""
    try:
        arr = np.asarray(value, dtype=float)
    except (TypeError, ValueError):
        raise error(f"{name}: expected a positive number, got {value!r}") from None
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
    """Return a finite float (any sign), or raise naming ``name``."""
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
    r = np.asarray(radius, dtype=float)
    coords = [np.asarray(c, dtype=float) for c in coordinates]
    # reductions over the (possibly strided) inputs: no temporary as large as a batch
    far = max(max(float(np.max(c, initial=0.0)), -float(np.min(c, initial=0.0)))
              for c in coords)
    if far <= MAX_EXTENT * min(1.0, float(np.min(r))):
        return  # the common case, decided without a pass per pair
    radii = max(float(np.max(extents(r, c)[1], initial=0.0)) for c in coords)
    if far > MAX_EXTENT or radii > MAX_EXTENT:
        raise InvalidStateError(f"{names}: {extent_message(far, radii)}; measure them in a unit "
                                "nearer the radius, or from a nearer origin")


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
