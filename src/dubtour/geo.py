"""Local east/north metres <-> latitude/longitude, and compass headings: the geographic edge.

The planner works in a flat local frame: x east, y north, in metres, headings in radians
counter-clockwise from east. This module places that frame on the WGS 84 ellipsoid and converts
headings to compass degrees (0 = north, clockwise) for exports. Nothing else in dubtour knows
about geography; pyproj is imported here only.

Why an azimuthal equidistant projection centred on the origin (PROJ ``aeqd`` on WGS 84):

- Distance and direction from the origin are exact: a point at local (x, y) lies at the
  geodesic distance hypot(x, y) and the geodesic azimuth atan2(x, y) from the origin. PROJ
  computes it with Karney's geodesic algorithms, so the inverse is exact too: the round trip
  local -> lat/lon -> local closes to nanometres at 100 km.
- Its distortion is small and the same in every direction: the scale across the radial
  direction is (d/R) / sin(d/R), about 1 + 4e-5 at d = 100 km; a transverse Mercator grid is
  worse off its central meridian (1 + 1.2e-4 at 100 km east), and east-west bands such as UTM
  zones bring zone edges and the antimeridian into play, which a frame centred on the origin
  avoids. It also works at the poles.
- A topocentric ENU frame through ECEF is a 3-D tangent plane, not a map: the Earth falls away
  under it (about 785 m at 100 km), so a vehicle flying at constant height has a varying "up"
  and foreshortened east/north coordinates; the planar vehicle model of dubtour has no height
  to carry through that transform.

Grid north of the local frame is true north only at the origin; away from it the meridians
converge (about 1.5 degrees at 100 km east of the origin at latitude 60). Use
:meth:`LocalFrame.true_heading_deg` for compass headings of positions away from the origin, and
:func:`compass_heading_deg` only for grid (local-frame) headings.

>>> frame = LocalFrame(48.0, 11.0)
>>> lat, lon = frame.to_latlon(0.0, 1000.0)   # 1 km north of the origin
>>> round(lat, 6), round(lon, 6)
(48.008994, 11.0)
>>> [round(v, 6) for v in frame.from_latlon(lat, lon)]
[0.0, 1000.0]
"""

from __future__ import annotations

import math
from typing import Any

import numpy as np
import pyproj
from pyproj.enums import TransformDirection

from .errors import InvalidParameterError

TWO_PI = 2.0 * math.pi

# Step along the heading used to measure it against true north (metres). Short enough for
# the geodesic through the two points to turn by well under a microradian, long enough for
# latitude/longitude in doubles to resolve it to about 1e-9 rad.
_HEADING_STEP = 1.0


def _answer(arr: np.ndarray):
    return float(arr) if arr.ndim == 0 else arr


def _finite(value: Any, name: str) -> np.ndarray:
    try:
        arr = np.asarray(value, dtype=float)
    except (TypeError, ValueError):
        raise InvalidParameterError(f"{name}: expected numbers, got {value!r}") from None
    if not np.all(np.isfinite(arr)):
        bad = arr if arr.ndim == 0 else arr[~np.isfinite(arr)].ravel()[0]
        raise InvalidParameterError(f"{name}: every entry must be finite, got {float(bad)!r}")
    return arr


def compass_heading_deg(theta):
    """Compass degrees (0 = north, clockwise) in [0, 360) of a math heading (rad, CCW from east).

    This is the grid conversion in the local frame; see :meth:`LocalFrame.true_heading_deg`
    for the heading against true north at a point away from the origin.

    >>> [compass_heading_deg(t) for t in (0.0, math.pi / 2, math.pi, -math.pi / 2)]
    [90.0, 0.0, 270.0, 180.0]
    """
    theta = _finite(theta, "heading")
    out = np.mod(90.0 - np.degrees(theta), 360.0)
    # fmod of a tiny negative number rounds up to exactly 360.0.
    return _answer(np.where(out >= 360.0, 0.0, out))


def heading_from_compass_deg(compass):
    """Math heading (rad, CCW from east) in [0, 2 pi) of a compass heading in degrees.

    The inverse of :func:`compass_heading_deg`.

    >>> round(heading_from_compass_deg(90.0), 12), round(heading_from_compass_deg(0.0), 12)
    (0.0, 1.570796326795)
    """
    compass = _finite(compass, "compass heading")
    out = np.mod(np.radians(90.0 - compass), TWO_PI)
    return _answer(np.where(out >= TWO_PI, 0.0, out))


class LocalFrame:
    """A local east/north frame in metres centred on a geographic origin.

    ``lat0``, ``lon0`` are the origin's WGS 84 latitude and longitude in degrees; ``alt0`` its
    altitude in metres (kept for exports as the home altitude, not transformed: the vehicle
    model is planar). All conversions take scalars or arrays (broadcast) and answer in kind.
    Longitudes come back in [-180, 180], so a frame may straddle the antimeridian.
    """

    def __init__(self, lat0: float, lon0: float, alt0: float = 0.0) -> None:
        lat0 = float(_finite(lat0, "origin latitude"))
        lon0 = float(_finite(lon0, "origin longitude"))
        alt0 = float(_finite(alt0, "origin altitude"))
        if not -90.0 <= lat0 <= 90.0:
            raise InvalidParameterError(
                f"origin latitude: must lie in [-90, 90] degrees, got {lat0!r}"
            )
        if not -180.0 <= lon0 <= 360.0:
            raise InvalidParameterError(
                f"origin longitude: must lie in [-180, 360] degrees, got {lon0!r}"
            )
        self.lat0 = lat0
        self.lon0 = (lon0 + 180.0) % 360.0 - 180.0 if lon0 > 180.0 else lon0
        self.alt0 = alt0
        crs = pyproj.CRS.from_dict(
            {"proj": "aeqd", "lat_0": self.lat0, "lon_0": self.lon0, "datum": "WGS84",
             "units": "m"}
        )
        # always_xy: (lon, lat) and (east, north) order whatever the CRS axis order says.
        self._transformer = pyproj.Transformer.from_crs(
            pyproj.CRS.from_epsg(4326), crs, always_xy=True
        )
        self._geod = pyproj.Geod(ellps="WGS84")

    def __repr__(self) -> str:
        return f"LocalFrame(lat0={self.lat0!r}, lon0={self.lon0!r}, alt0={self.alt0!r})"

    def to_latlon(self, x, y):
        """(lat, lon) in degrees of local east ``x`` and north ``y`` in metres."""
        x, y = np.broadcast_arrays(_finite(x, "x"), _finite(y, "y"))
        lon, lat = self._transformer.transform(x, y, direction=TransformDirection.INVERSE)
        return _answer(np.asarray(lat, dtype=float)), _answer(np.asarray(lon, dtype=float))

    def from_latlon(self, lat, lon):
        """(x, y), local east and north in metres, of latitude ``lat`` and longitude ``lon``."""
        lat, lon = np.broadcast_arrays(_finite(lat, "latitude"), _finite(lon, "longitude"))
        if np.any(np.abs(lat) > 90.0):
            bad = float(lat[np.abs(lat) > 90.0].ravel()[0])
            raise InvalidParameterError(f"latitude: must lie in [-90, 90] degrees, got {bad!r}")
        x, y = self._transformer.transform(lon, lat)
        return _answer(np.asarray(x, dtype=float)), _answer(np.asarray(y, dtype=float))

    def true_heading_deg(self, x, y, heading):
        """Compass heading in degrees, clockwise from true north, in [0, 360).

        ``heading`` is the math heading (rad, CCW from local east) of a vehicle at local
        (``x``, ``y``). It is measured on the ellipsoid: the forward azimuth, at its midpoint,
        of the geodesic between two points a metre apart along the heading.
        """
        x, y, h = np.broadcast_arrays(_finite(x, "x"), _finite(y, "y"), _finite(heading, "heading"))
        dx = 0.5 * _HEADING_STEP * np.cos(h)
        dy = 0.5 * _HEADING_STEP * np.sin(h)
        lat1, lon1 = self.to_latlon(x - dx, y - dy)
        lat2, lon2 = self.to_latlon(x + dx, y + dy)
        az12, az21, _ = self._geod.inv(lon1, lat1, lon2, lat2)
        # Mean of the forward azimuths at both ends (az21 + 180 is the one at point 2),
        # taken on the circle so 359 and 1 average to 0.
        a1 = np.radians(np.asarray(az12, dtype=float))
        a2 = np.radians(np.asarray(az21, dtype=float) + 180.0)
        mid = np.degrees(np.arctan2(np.sin(a1) + np.sin(a2), np.cos(a1) + np.cos(a2)))
        out = np.mod(mid, 360.0)
        return _answer(np.where(out >= 360.0, 0.0, out))

    def heading_from_true_deg(self, x, y, compass):
        """Math heading (rad, CCW from local east) in [0, 2 pi) of a true compass heading.

        The inverse of :meth:`true_heading_deg` at local (``x``, ``y``): the grid heading is
        corrected by the meridian convergence measured there.
        """
        x, y, c = np.broadcast_arrays(_finite(x, "x"), _finite(y, "y"),
                                      _finite(compass, "compass heading"))
        theta = np.asarray(heading_from_compass_deg(c), dtype=float)
        # The projection is not conformal, so the turn from grid to true north depends a
        # little on the heading (4e-5 rad at 100 km): a few fixed-point steps settle it.
        for _ in range(4):
            miss = np.radians(np.asarray(self.true_heading_deg(x, y, theta), dtype=float) - c)
            theta = theta + np.arctan2(np.sin(miss), np.cos(miss))
        out = np.mod(theta, TWO_PI)
        return _answer(np.where(out >= TWO_PI, 0.0, out))
