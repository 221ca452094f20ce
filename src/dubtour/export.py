"""Exports of a flown track to what autopilots and map tools read.

The writers take plain arrays (a :class:`Track`), not planner objects, so that anything that
samples a path can export it. Formats (:data:`FORMATS`):

- ``plan``: QGroundControl ``.plan`` JSON, a fixed-wing mission of MAV_CMD_NAV_WAYPOINT items
  at altitudes relative to home, laid out as QGroundControl itself saves them.
- ``wpl``: the MAVLink plain-text mission "QGC WPL 110" (tab-separated; row 0 is home), as
  QGroundControl, Mission Planner, MAVProxy and pymavlink read it.
- ``kml``: a LineString of the track and a Point placemark per target (lon,lat[,alt] order).
- ``geojson``: an RFC 7946 FeatureCollection: the track as a LineString ([lon, lat] order,
  cut in two at the antimeridian as the RFC asks) and a Point feature per target.
- ``csv``: the timed waypoints, one row per sample, SI units named in the column titles.

Every format but ``csv`` needs latitude/longitude, and is refused for a track without them with
a :class:`~dubtour.errors.MissingOriginError` that names the missing ``origin``. ``plan`` and
``wpl`` also need an altitude. Compass headings (0 = north, clockwise, degrees) appear only in
the files written here.

Choices made for the autopilot formats:

- ``firmwareType`` in the ``.plan`` is MAV_AUTOPILOT_ARDUPILOTMEGA (3) by default: the plain
  text format's home row is the ArduPilot convention, and ArduPlane is the usual autopilot of
  the fixed-wing vehicles this planner is for. ``firmware="px4"`` writes MAV_AUTOPILOT_PX4 (12).
  ``vehicleType`` is MAV_TYPE_FIXED_WING (1).
- Every sample of the track becomes one waypoint, so the sampling spacing chosen by the caller
  is the spacing the autopilot flies; no takeoff or landing is added (the tour starts and ends
  in flight). Targets are not mission items; they go to the map formats only.
- Waypoint yaw (param 4) is left unset by default (null in ``.plan`` as QGroundControl writes
  NaN, 0 in the text format as Mission Planner writes it): fixed-wing autopilots ignore it on
  NAV_WAYPOINT. ``yaw=True`` writes the true compass heading there instead.

Files are written atomically: the whole text is made first, then written to a temporary file in
the destination folder, flushed to disk and renamed over the destination, so a failure leaves
no half-written file and never clobbers a good existing one.

>>> import numpy as np, tempfile, os, csv
>>> track = Track(t=[0.0, 1.0, 2.0], x=[0.0, 18.0, 36.0], y=[0.0, 0.0, 0.0],
...               heading=[0.0, 0.0, 0.0], turn_rate=[0.0, 0.0, 0.0])
>>> folder = tempfile.mkdtemp()
>>> path = write(track, os.path.join(folder, "tour.csv"), "csv")
>>> [row["x_m"] for row in csv.DictReader(open(path))]
['0.0', '18.0', '36.0']
"""

from __future__ import annotations

import csv
import inspect
import io
import json
import math
import os
import xml.etree.ElementTree as ET
from collections.abc import Callable, Iterable, Mapping
from dataclasses import dataclass
from pathlib import Path
from typing import TYPE_CHECKING, Any

import numpy as np

from .atomic import atomic_path
from .errors import InvalidParameterError, MissingOriginError
from .validate import as_name

if TYPE_CHECKING:  # geo imports pyproj; only Track.from_local needs it, and imports it there
    from .geo import LocalFrame

FORMATS: tuple[str, ...] = ("plan", "wpl", "kml", "geojson", "csv")
"""The export formats :func:`write` knows."""

SUFFIXES: dict[str, str] = {
    "plan": ".plan",
    "wpl": ".waypoints",
    "kml": ".kml",
    "geojson": ".geojson",
    "csv": ".csv",
}
"""The usual file name suffix of each format."""

GEOGRAPHIC_FORMATS: frozenset[str] = frozenset({"plan", "wpl", "kml", "geojson"})
"""Formats that need latitude/longitude, hence a geographic origin."""

# MAVLink numbers, from the common message set.
MAV_CMD_NAV_WAYPOINT = 16
MAV_FRAME_GLOBAL = 0
MAV_FRAME_GLOBAL_RELATIVE_ALT = 3
MAV_TYPE_FIXED_WING = 1
FIRMWARE_TYPES: dict[str, int] = {"ardupilot": 3, "px4": 12}
"""MAV_AUTOPILOT values: ARDUPILOTMEGA = 3, PX4 = 12."""

# QGroundControl's altitude mode "relative to launch" (globalPlanAltitudeMode, AltitudeMode).
_QGC_ALTITUDE_RELATIVE = 1
_QGC_DEFAULT_HOVER_SPEED = 5.0

_KML_NS = "http://www.opengis.net/kml/2.2"


# --------------------------------------------------------------------------------------------
# The track


def _vector(value: Any, name: str, n: int | None) -> np.ndarray:
    try:
        arr = np.array(value, dtype=float)  # a copy: the track owns its data
    except (TypeError, ValueError):
        raise InvalidParameterError(f"{name}: expected numbers, got {value!r}") from None
    if n is not None and arr.ndim == 0:
        arr = np.full(n, float(arr))
    if arr.ndim != 1:
        raise InvalidParameterError(
            f"{name}: expected a 1-D array of samples, got shape {tuple(arr.shape)}"
        )
    if n is not None and arr.shape[0] != n:
        raise InvalidParameterError(
            f"{name}: expected {n} samples (as many as t), got {arr.shape[0]}"
        )
    if not np.all(np.isfinite(arr)):
        i = int(np.flatnonzero(~np.isfinite(arr))[0])
        raise InvalidParameterError(f"{name}[{i}]: must be finite, got {float(arr[i])!r}")
    arr.setflags(write=False)
    return arr


@dataclass(frozen=True)
class TargetPoint:
    """A named target, in local metres and, where an origin is known, latitude/longitude."""

    name: str
    x: float
    y: float
    lat: float | None = None
    lon: float | None = None

    def __post_init__(self) -> None:
        as_name(self.name, "target name")
        for key in ("x", "y", "lat", "lon"):
            v = getattr(self, key)
            if v is None:
                continue
            try:
                v = float(v)
            except (TypeError, ValueError):
                raise InvalidParameterError(
                    f"target {self.name!r}: {key} must be a number, got {v!r}"
                ) from None
            if not math.isfinite(v):
                raise InvalidParameterError(
                    f"target {self.name!r}: {key} must be finite, got {v!r}"
                )
            object.__setattr__(self, key, v)
        if (self.lat is None) != (self.lon is None):
            raise InvalidParameterError(
                f"target {self.name!r}: give both lat and lon, or neither"
            )

    @property
    def has_latlon(self) -> bool:
        return self.lat is not None


@dataclass(frozen=True, eq=False)
class Track:
    """Timed waypoints of a flown tour, plus the targets, ready for export.

    Arrays have one entry per sample, in flight order (at least two samples):

    - ``t``: time, s, non-decreasing; ``x``, ``y``: local east and north, m;
    - ``heading``: rad, counter-clockwise from local east; ``turn_rate``: rad/s (+ = left);
    - ``lat``, ``lon``: WGS 84 degrees, both or neither;
    - ``alt``: altitude above home, m (a scalar is repeated for every sample), or None;
    - ``compass_deg``: heading in compass degrees against true north; when not given it is
      worked out from ``heading`` against the local grid north (true at the origin only):
      :meth:`from_local` with a frame fills the true one.

    ``home`` is (lat, lon, altitude in m above mean sea level) of the autopilot's home, from
    which ``alt`` counts; when not given, exports use the first sample at altitude 0.
    ``speed`` is the cruise speed in m/s (when not given, the ``.plan`` uses the mean
    ground speed of the samples). ``targets`` are :class:`TargetPoint`.
    """

    t: np.ndarray
    x: np.ndarray
    y: np.ndarray
    heading: np.ndarray
    turn_rate: np.ndarray
    lat: np.ndarray | None = None
    lon: np.ndarray | None = None
    alt: np.ndarray | None = None
    compass_deg: np.ndarray | None = None
    targets: tuple[TargetPoint, ...] = ()
    home: tuple[float, float, float] | None = None
    speed: float | None = None
    name: str = "dubtour tour"

    def __post_init__(self) -> None:
        as_name(self.name, "name")
        t = _vector(self.t, "t", None)
        n = t.shape[0]
        if n < 2:
            raise InvalidParameterError(f"t: a track needs at least 2 samples, got {n}")
        if np.any(np.diff(t) < 0.0):
            i = int(np.flatnonzero(np.diff(t) < 0.0)[0]) + 1
            raise InvalidParameterError(
                f"t[{i}]: times must not decrease, got {float(t[i])!r} after {float(t[i - 1])!r}"
            )
        put = object.__setattr__
        put(self, "t", t)
        for key in ("x", "y", "heading", "turn_rate"):
            put(self, key, _vector(getattr(self, key), key, n))
        if (self.lat is None) != (self.lon is None):
            raise InvalidParameterError("lat, lon: give both, or neither")
        if self.lat is not None:
            lat = _vector(self.lat, "lat", n)
            lon = _vector(self.lon, "lon", n)
            if np.any(np.abs(lat) > 90.0):
                i = int(np.flatnonzero(np.abs(lat) > 90.0)[0])
                raise InvalidParameterError(
                    f"lat[{i}]: must lie in [-90, 90] degrees, got {float(lat[i])!r}"
                )
            if np.any(np.abs(lon) > 180.0):
                i = int(np.flatnonzero(np.abs(lon) > 180.0)[0])
                raise InvalidParameterError(
                    f"lon[{i}]: must lie in [-180, 180] degrees, got {float(lon[i])!r}"
                )
            put(self, "lat", lat)
            put(self, "lon", lon)
        if self.alt is not None:
            put(self, "alt", _vector(self.alt, "alt", n))
        if self.compass_deg is None:
            compass = np.mod(90.0 - np.degrees(self.heading), 360.0)
            compass = np.where(compass >= 360.0, 0.0, compass)
        else:
            compass = self.compass_deg
        put(self, "compass_deg", _vector(compass, "compass_deg", n))
        targets = tuple(self.targets)
        for k, target in enumerate(targets):
            if not isinstance(target, TargetPoint):
                raise InvalidParameterError(
                    f"targets[{k}]: expected a TargetPoint, got {type(target).__name__}"
                )
        put(self, "targets", targets)
        if self.home is not None:
            try:
                home = tuple(float(v) for v in self.home)
            except (TypeError, ValueError):
                raise InvalidParameterError(
                    f"home: expected (lat, lon, alt) numbers, got {self.home!r}"
                ) from None
            if len(home) != 3 or not all(math.isfinite(v) for v in home):
                raise InvalidParameterError(
                    f"home: expected finite (lat, lon, alt), got {self.home!r}"
                )
            put(self, "home", home)
        if self.speed is not None:
            speed = float(self.speed)
            if not (math.isfinite(speed) and speed > 0.0):
                raise InvalidParameterError(f"speed: must be positive and finite, got {speed!r}")
            put(self, "speed", speed)

    def __len__(self) -> int:
        return int(self.t.shape[0])

    @property
    def has_latlon(self) -> bool:
        """Whether the samples carry latitude/longitude (the mission had an origin)."""
        return self.lat is not None

    @classmethod
    def from_local(
        cls,
        t,
        x,
        y,
        heading,
        turn_rate,
        *,
        frame: LocalFrame | None = None,
        alt=None,
        targets: Mapping[str, tuple[float, float]] | Iterable[TargetPoint] = (),
        speed: float | None = None,
        name: str = "dubtour tour",
    ) -> Track:
        """A track from local samples; with a :class:`~dubtour.geo.LocalFrame`, geographic too.

        With ``frame``, every sample and target gets its latitude/longitude, ``compass_deg``
        is measured against true north at each sample, and ``home`` is the frame's origin
        (its ``alt0`` as the home altitude). ``targets`` is a mapping name -> (x, y) or an
        iterable of :class:`TargetPoint`.
        """
        if isinstance(targets, Mapping):
            points = [TargetPoint(str(k), *v) for k, v in targets.items()]
        else:
            points = list(targets)
        if frame is None:
            return cls(t=t, x=x, y=y, heading=heading, turn_rate=turn_rate, alt=alt,
                       targets=tuple(points), speed=speed, name=name)
        bare = cls(t=t, x=x, y=y, heading=heading, turn_rate=turn_rate)  # checks the arrays
        lat, lon = frame.to_latlon(bare.x, bare.y)
        compass = frame.true_heading_deg(bare.x, bare.y, bare.heading)
        placed = []
        for p in points:
            plat, plon = frame.to_latlon(p.x, p.y)
            placed.append(TargetPoint(p.name, p.x, p.y, plat, plon))
        return cls(t=bare.t, x=bare.x, y=bare.y, heading=bare.heading,
                   turn_rate=bare.turn_rate, lat=lat, lon=lon, alt=alt, compass_deg=compass,
                   targets=tuple(placed), home=(frame.lat0, frame.lon0, frame.alt0),
                   speed=speed, name=name)


# --------------------------------------------------------------------------------------------
# Shared pieces


def _need_latlon(track: Track, fmt: str) -> None:
    if not track.has_latlon:
        raise MissingOriginError(
            f"format {fmt!r} needs latitude/longitude, but the track has none: give the "
            f"mission a geographic `origin` (lat, lon) to place it on the map, or export "
            f"csv, which needs no origin"
        )
    for target in track.targets:
        if not target.has_latlon:
            raise MissingOriginError(
                f"format {fmt!r} needs latitude/longitude, but target {target.name!r} has none: "
                f"give the mission a geographic `origin` (lat, lon)"
            )


def _need_alt(track: Track, fmt: str) -> np.ndarray:
    if track.alt is None:
        raise InvalidParameterError(
            f"alt: format {fmt!r} needs an altitude (m above home) for every waypoint; "
            f"the track has none"
        )
    return track.alt


def _home(track: Track) -> tuple[float, float, float]:
    if track.home is not None:
        return track.home
    return (float(track.lat[0]), float(track.lon[0]), 0.0)


def _amsl(track: Track) -> np.ndarray | None:
    """Altitude above mean sea level of each sample, where both alt and home are known."""
    if track.alt is None or track.home is None:
        return None
    return track.alt + track.home[2]


def _num(v: float) -> str:
    """A float written so that reading it back gives the same double."""
    return repr(float(v))


def _mean_speed(track: Track) -> float:
    duration = float(track.t[-1] - track.t[0])
    if duration <= 0.0:
        raise InvalidParameterError(
            "speed: the track has no duration to measure a cruise speed from; set `speed`"
        )
    return float(np.sum(np.hypot(np.diff(track.x), np.diff(track.y)))) / duration


def _waypoint_params(track: Track, *, hold: float, acceptance_radius: float,
                     pass_radius: float, yaw: bool) -> list[tuple[float, ...]]:
    """(p1, p2, p3, p4) of each NAV_WAYPOINT; p4 is NaN where unset."""
    for key, v, signed in (("hold", hold, False), ("acceptance_radius", acceptance_radius, False),
                           ("pass_radius", pass_radius, True)):
        try:
            ok = math.isfinite(float(v)) and (signed or float(v) >= 0.0)
        except (TypeError, ValueError):
            ok = False
        if not ok:
            need = "a finite number" if signed else "a finite number >= 0"
            raise InvalidParameterError(f"{key}: expected {need}, got {v!r}")
    p4 = track.compass_deg if yaw else np.full(len(track), math.nan)
    return [(float(hold), float(acceptance_radius), float(pass_radius), float(v)) for v in p4]


# --------------------------------------------------------------------------------------------
# Renderers: track -> text. They touch no file.


def render_plan(track: Track, *, firmware: str = "ardupilot", hold: float = 0.0,
                acceptance_radius: float = 0.0, pass_radius: float = 0.0, yaw: bool = False,
                hover_speed: float = _QGC_DEFAULT_HOVER_SPEED) -> str:
    """QGroundControl ``.plan`` JSON text of ``track`` (see the module docstring)."""
    _need_latlon(track, "plan")
    alt = _need_alt(track, "plan")
    if firmware not in FIRMWARE_TYPES:
        raise InvalidParameterError(
            f"firmware: expected one of {', '.join(FIRMWARE_TYPES)}, got {firmware!r}"
        )
    params = _waypoint_params(track, hold=hold, acceptance_radius=acceptance_radius,
                              pass_radius=pass_radius, yaw=yaw)
    items = []
    for i in range(len(track)):
        p1, p2, p3, p4 = params[i]
        a = float(alt[i])
        items.append({
            "AMSLAltAboveTerrain": None,
            "Altitude": a,
            "AltitudeMode": _QGC_ALTITUDE_RELATIVE,
            "autoContinue": True,
            "command": MAV_CMD_NAV_WAYPOINT,
            "doJumpId": i + 1,
            "frame": MAV_FRAME_GLOBAL_RELATIVE_ALT,
            # QGroundControl writes NaN ("leave unchanged") as null.
            "params": [p1, p2, p3, None if math.isnan(p4) else p4,
                       float(track.lat[i]), float(track.lon[i]), a],
            "type": "SimpleItem",
        })
    cruise = track.speed if track.speed is not None else _mean_speed(track)
    plan = {
        "fileType": "Plan",
        "geoFence": {"circles": [], "polygons": [], "version": 2},
        "groundStation": "QGroundControl",
        "mission": {
            "cruiseSpeed": cruise,
            "firmwareType": FIRMWARE_TYPES[firmware],
            "globalPlanAltitudeMode": _QGC_ALTITUDE_RELATIVE,
            "hoverSpeed": float(hover_speed),
            "items": items,
            "plannedHomePosition": list(_home(track)),
            "vehicleType": MAV_TYPE_FIXED_WING,
            "version": 2,
        },
        "rallyPoints": {"points": [], "version": 2},
        "version": 1,
    }
    return json.dumps(plan, indent=4, allow_nan=False) + "\n"


def render_wpl(track: Track, *, hold: float = 0.0, acceptance_radius: float = 0.0,
               pass_radius: float = 0.0, yaw: bool = False) -> str:
    """MAVLink "QGC WPL 110" text of ``track``: home first, then one waypoint per sample."""
    _need_latlon(track, "wpl")
    alt = _need_alt(track, "wpl")
    params = _waypoint_params(track, hold=hold, acceptance_radius=acceptance_radius,
                              pass_radius=pass_radius, yaw=yaw)
    home_lat, home_lon, home_alt = _home(track)
    # index, current, frame, command, p1..p4, lat, lon, alt, autocontinue
    rows = [(0, 1, MAV_FRAME_GLOBAL, MAV_CMD_NAV_WAYPOINT, 0.0, 0.0, 0.0, 0.0,
             home_lat, home_lon, home_alt, 1)]
    for i in range(len(track)):
        p1, p2, p3, p4 = params[i]
        rows.append((i + 1, 0, MAV_FRAME_GLOBAL_RELATIVE_ALT, MAV_CMD_NAV_WAYPOINT,
                     p1, p2, p3, 0.0 if math.isnan(p4) else p4,
                     float(track.lat[i]), float(track.lon[i]), float(alt[i]), 1))
    lines = ["QGC WPL 110"]
    for row in rows:
        ints, floats, last = row[:4], row[4:11], row[11]
        lines.append("\t".join([*(str(v) for v in ints), *(_num(v) for v in floats), str(last)]))
    return "\n".join(lines) + "\n"


def render_kml(track: Track) -> str:
    """KML text: the track as a LineString placemark, then a Point placemark per target."""
    _need_latlon(track, "kml")
    ET.register_namespace("", _KML_NS)

    def sub(parent, tag, text=None):
        el = ET.SubElement(parent, f"{{{_KML_NS}}}{tag}")
        if text is not None:
            el.text = text
        return el

    root = ET.Element(f"{{{_KML_NS}}}kml")
    doc = sub(root, "Document")
    sub(doc, "name", track.name)
    line_mark = sub(doc, "Placemark")
    sub(line_mark, "name", track.name)
    sub(line_mark, "description",
        f"{len(track)} waypoints, {float(track.t[-1] - track.t[0]):.1f} s")
    line = sub(line_mark, "LineString")
    sub(line, "tessellate", "1")
    amsl = _amsl(track)
    if amsl is None:
        sub(line, "altitudeMode", "clampToGround")
        coords = [f"{_num(lo)},{_num(la)}" for lo, la in zip(track.lon, track.lat, strict=True)]
    else:
        sub(line, "altitudeMode", "absolute")  # metres above sea level
        coords = [f"{_num(lo)},{_num(la)},{_num(h)}"
                  for lo, la, h in zip(track.lon, track.lat, amsl, strict=True)]
    sub(line, "coordinates", "\n".join(coords))
    for target in track.targets:
        mark = sub(doc, "Placemark")
        sub(mark, "name", target.name)
        point = sub(mark, "Point")
        sub(point, "coordinates", f"{_num(target.lon)},{_num(target.lat)}")
    ET.indent(root, space="  ")
    return ET.tostring(root, encoding="unicode", xml_declaration=True) + "\n"


def _split_at_antimeridian(lon: np.ndarray, lat: np.ndarray) -> list[list[list[float]]]:
    """Parts of a lon/lat polyline, cut where a step crosses ±180 (RFC 7946, section 3.1.9)."""
    parts: list[list[list[float]]] = [[[float(lon[0]), float(lat[0])]]]
    for i in range(1, lon.shape[0]):
        lo0, la0, lo1, la1 = float(lon[i - 1]), float(lat[i - 1]), float(lon[i]), float(lat[i])
        step = lo1 - lo0
        if abs(step) > 180.0:
            # Unwrap the far end, find the latitude where the step meets ±180, and cut there.
            edge = 180.0 if step < 0.0 else -180.0
            lo1u = lo1 + 360.0 if step < 0.0 else lo1 - 360.0
            f = (edge - lo0) / (lo1u - lo0)
            lac = la0 + f * (la1 - la0)
            parts[-1].append([edge, lac])
            parts.append([[-edge, lac]])
        parts[-1].append([lo1, la1])
    return parts


def render_geojson(track: Track) -> str:
    """RFC 7946 GeoJSON text: the track, then a Point feature per target; [lon, lat] order.

    Positions are two-dimensional: the track's altitudes count from home, not from the
    WGS 84 ellipsoid that a third GeoJSON coordinate would mean.
    """
    _need_latlon(track, "geojson")
    parts = _split_at_antimeridian(track.lon, track.lat)
    if len(parts) == 1:
        geometry = {"type": "LineString", "coordinates": parts[0]}
    else:
        geometry = {"type": "MultiLineString", "coordinates": parts}
    features = [{
        "type": "Feature",
        "geometry": geometry,
        "properties": {
            "name": track.name,
            "kind": "track",
            "waypoints": len(track),
            "duration_s": float(track.t[-1] - track.t[0]),
        },
    }]
    for target in track.targets:
        features.append({
            "type": "Feature",
            "geometry": {"type": "Point", "coordinates": [target.lon, target.lat]},
            "properties": {"name": target.name, "kind": "target"},
        })
    return json.dumps({"type": "FeatureCollection", "features": features}, indent=2,
                      allow_nan=False) + "\n"


CSV_COLUMNS: tuple[str, ...] = ("t_s", "x_m", "y_m", "heading_rad", "compass_deg",
                                "turn_rate_rad_s")
"""Columns of every CSV export; ``lat_deg``, ``lon_deg`` follow where the track has them, then
``alt_m`` (above home) where it has an altitude."""


def render_csv(track: Track) -> str:
    """CSV text of the timed waypoints (see :data:`CSV_COLUMNS`)."""
    columns = list(CSV_COLUMNS)
    data = [track.t, track.x, track.y, track.heading, track.compass_deg, track.turn_rate]
    if track.has_latlon:
        columns += ["lat_deg", "lon_deg"]
        data += [track.lat, track.lon]
    if track.alt is not None:
        columns.append("alt_m")
        data.append(track.alt)
    out = io.StringIO()
    writer = csv.writer(out, lineterminator="\n")
    writer.writerow(columns)
    for row in zip(*data, strict=True):
        writer.writerow([_num(v) for v in row])
    return out.getvalue()


_RENDERERS: dict[str, Callable[..., str]] = {
    "plan": render_plan,
    "wpl": render_wpl,
    "kml": render_kml,
    "geojson": render_geojson,
    "csv": render_csv,
}


# --------------------------------------------------------------------------------------------
# Files


def write_atomic(path: str | os.PathLike, text: str) -> Path:
    """Write ``text`` (UTF-8) to ``path`` atomically (:func:`dubtour.atomic.atomic_path`).

    The text goes to a new temporary file in the same folder (so the rename cannot cross file
    systems), is flushed to disk, and the file is renamed over ``path``, keeping the old
    file's permission mode. On any failure the temporary file is removed and an existing
    ``path`` is left as it was.
    """
    path = Path(path)
    with atomic_path(path) as tmp:
        with os.fdopen(os.open(tmp, os.O_WRONLY | os.O_TRUNC), "w", encoding="utf-8",
                       newline="") as f:
            f.write(text)
            f.flush()
            os.fsync(f.fileno())
    return path


def _check_format(fmt: Any) -> str:
    if not isinstance(fmt, str) or fmt.lower() not in FORMATS:
        raise InvalidParameterError(
            f"format: expected one of {', '.join(FORMATS)}, got {fmt!r}"
        )
    return fmt.lower()


def format_from_suffix(path: str | os.PathLike) -> str:
    """The format whose usual suffix ``path`` has (``.json`` is not one: it is ambiguous)."""
    suffix = Path(path).suffix.lower()
    for fmt, s in SUFFIXES.items():
        if suffix == s:
            return fmt
    if suffix == ".txt":
        return "wpl"
    raise InvalidParameterError(
        f"format: cannot tell the format of {str(path)!r} from its suffix {suffix!r}; "
        f"name one of {', '.join(FORMATS)}"
    )


def render(track: Track, fmt: str, **options: Any) -> str:
    """The text ``write`` would put in the file, without writing it."""
    fmt = _check_format(fmt)
    renderer = _RENDERERS[fmt]
    known = [name for name, p in inspect.signature(renderer).parameters.items()
             if p.kind is inspect.Parameter.KEYWORD_ONLY]
    unknown = sorted(set(options) - set(known))
    if unknown:
        raise InvalidParameterError(
            f"options: format {fmt!r} takes {', '.join(known) or 'no options'}; "
            f"got unknown {', '.join(unknown)}"
        )
    return renderer(track, **options)


def write(track: Track, path: str | os.PathLike, fmt: str | None = None,
          **options: Any) -> Path:
    """Export ``track`` to ``path`` in format ``fmt`` (one of :data:`FORMATS`), atomically.

    When ``fmt`` is None it is told from the suffix of ``path`` (see :data:`SUFFIXES`).
    ``options`` go to the format's renderer: for ``plan``, ``firmware`` ("ardupilot" or
    "px4"), ``hold`` (s), ``acceptance_radius``, ``pass_radius`` (m), ``yaw`` (bool) and
    ``hover_speed`` (m/s); for ``wpl`` the same but ``firmware`` and ``hover_speed``.
    Returns the path written.
    """
    fmt = format_from_suffix(path) if fmt is None else _check_format(fmt)
    text = render(track, fmt, **options)  # every error of the content is raised before any I/O
    return write_atomic(path, text)
