"""Mission files: a sortie described in TOML, read into SI numbers and planner objects.

A mission file names the vehicle, an optional geographic origin, the start and goal states and
the targets in flight order; docs/mission-file.md has the schema and a full example. Every
quantity carries its unit (``"150 m"``, ``"18 m/s"``, ``"25 deg"``); a bare number where a unit
is needed, an unknown key, a missing key or a value of the wrong type is refused with a
:class:`~dubtour.errors.MissionFileError` naming the file, the key path (``targets[2].approach``,
counting targets from 0) and what was expected.

Conventions at this edge:

- ``heading`` is the math heading, counter-clockwise from east (local +x); ``course`` is the
  compass heading, clockwise from north. With an ``[origin]`` a course is measured against true
  north at the position it belongs to; without one, against the local frame's north (+y).
- ``window = [lo, hi]`` is the counter-clockwise arc of math headings from lo to hi;
  ``course_window = [a, b]`` is the clockwise arc of courses from a to b (a compass sweep), which
  is the counter-clockwise math arc from the heading of b to the heading of a.

>>> import pathlib, tempfile
>>> path = pathlib.Path(tempfile.mkdtemp()) / "m.toml"
>>> _ = path.write_text('''
... [vehicle]
... radius = "1 km"
... [start]
... x = "0 m"
... y = "0 m"
... course = "0 deg"
... [goal]
... x = "0 km"
... y = "-1 km"
... heading = "-90 deg"
... [[targets]]
... x = "0.5 km"
... y = "-0.5 km"
... approach = "1 km"
... depart = "-0.5 km"
... ''')
>>> spec = load_mission(path)
>>> spec.vehicle.radius, [round(v, 6) for v in spec.start], spec.targets[0].approach
(1000.0, [0.0, 0.0, 1.570796], 1000.0)
"""

from __future__ import annotations

import difflib
import math
import os
import re
import sys
from collections.abc import Mapping
from dataclasses import dataclass, field, replace
from pathlib import Path
from typing import TYPE_CHECKING, Any, NoReturn

import numpy as np

from . import units
from .errors import DubtourError, MissionFileError
from .export import FORMATS, SUFFIXES, TargetPoint, Track
from .geo import LocalFrame, compass_heading_deg, heading_from_compass_deg
from .mission import MAX_SAMPLES, Target, solve_mission
from .validate import MAX_HEADING, as_name, heading_bound_text, printable
from .words import parse_words

if sys.version_info >= (3, 11):
    import tomllib
else:  # pragma: no cover - exercised on Python 3.10 only
    import tomli as tomllib

if TYPE_CHECKING:
    from .mission import MissionResult

TWO_PI = 2.0 * math.pi

OUTPUT_FORMATS: tuple[str, ...] = (*FORMATS, "json")
"""What ``dubtour plan`` writes: the export formats, and dubtour's own JSON result."""

OUTPUT_SUFFIXES: dict[str, str] = {**SUFFIXES, "json": ".json"}
"""The file name suffix of each output format."""

# Keys of each table, in the order the documentation lists them (and error messages too).
_TOP = ("vehicle", "origin", "start", "goal", "targets", "planner")
_VEHICLE = ("radius", "speed", "turn_rate", "bank_angle", "altitude")
_ORIGIN = ("lat", "lon", "alt")
_STATE = ("x", "y", "lat", "lon", "heading", "course")
_TARGET = ("name", "x", "y", "lat", "lon", "within", "approach", "depart", "heading", "course",
           "window", "course_window")
_PLANNER = ("words", "samples", "refine", "order", "seed", "objective")
_TEAM_VEHICLE = ("name",) + _VEHICLE + ("endurance", "start", "goal")

_NEEDS: dict[str, tuple[str, ...]] = {
    "plan": ("origin", "vehicle.altitude", "vehicle.speed"),
    "wpl": ("origin", "vehicle.altitude"),
    "kml": ("origin", "vehicle.speed"),
    "geojson": ("origin", "vehicle.speed"),
    "csv": ("vehicle.speed",),
    "json": (),
}
_WHY = {  # (singular verb..., plural verb..., the rest)
    "origin": ("needs", "need", " latitude/longitude, but {path} has no `origin`: add an "
               "[origin] table with lat and lon (degrees) to place the mission on the map"),
    "vehicle.altitude": ("needs", "need", " a flight altitude: set `vehicle.altitude` (above "
                         "home, e.g. altitude = \"120 m\") in {path}"),
    "vehicle.speed": ("carries", "carry", " flight times, which need `vehicle.speed` (e.g. "
                      "speed = \"18 m/s\") in {path}"),
}

#: Farthest a position (or the end of a constraint segment) may lie from the origin, m. The
#: planner's frame is flat; with an [origin] it is the azimuthal equidistant projection, whose
#: round trip local -> lat/lon -> local closes to 1e-8 m up to 15,000 km (measured), but which
#: shrinks lengths across the radial direction by sin(d/R) / (d/R): 0.41 % at 1,000 km (and
#: 1.7 % at 2,000 km, 57 % at 10,000 km), so a turn planned at the minimum radius is flown that
#: much tighter. The turning radius is bounded by the same distance.
MAX_DISTANCE = 1.0e6

#: Past this distance from the origin of a geographic mission, a warning gives the distortion
#: (1.6e-4 at 200 km).
WARN_DISTANCE = 2.0e5

#: Bounds of the other quantities: a speed from 1 mm/s to 10 km/s, an altitude (and the
#: origin's) within 100 km of the home / sea level.
SPEED_RANGE = (1e-3, 1e4)
MAX_ALTITUDE = 1.0e5

_EARTH_RADIUS = 6_371_008.8  # mean radius, m (for the distortion figure only)

_QUANTITY_EXAMPLES = {"length": "150 m", "speed": "18 m/s", "angle": "25 deg",
                      "turn rate": "12 deg/s"}
_EXAMPLES = {"x": '"0 m"', "y": '"0 m"', "heading": '"90 deg"', "course": '"0 deg"',
             "radius": '"150 m"', "speed": '"18 m/s"', "altitude": '"120 m"'}


@dataclass(frozen=True)
class Vehicle:
    """The vehicle in SI units: turning radius (m), cruise speed (m/s) and altitude (m)."""

    radius: float
    """Minimum turning radius, m (given, or worked out from speed and turn rate or bank)."""
    speed: float | None = None
    """Cruise speed, m/s; needed for times and every timed export."""
    altitude: float | None = None
    """Flight altitude above home, m; needed by the autopilot formats (.plan, .waypoints)."""
    radius_from: str = "radius"
    """Where the radius came from: ``radius``, ``turn_rate`` or ``bank_angle``."""


@dataclass(frozen=True)
class MissionSpec:
    """A mission file read into SI units: metres, m/s, radians (math convention)."""

    path: Path
    """The file it was read from."""
    vehicle: Vehicle
    origin: LocalFrame | None
    """The geographic origin of the local east/north frame, or None (local metres only)."""
    start: tuple[float, float, float]
    """(x, y, heading): local east and north in m, heading in rad counter-clockwise from east."""
    goal: tuple[float, float, float]
    targets: list[Target]
    """In flight order; each has a name (``T1``, ``T2``, ... when the file gives none)."""
    words: str = "all"
    samples: int = 72
    refine: bool = True
    origin_alt: float | None = field(default=None)
    """``origin.alt`` as the file gives it (m above sea level), None when it gives none."""
    order: str = "given"
    """``planner.order``: "given" (fly the targets as listed) or "optimize"."""
    seed: int = 0
    warnings: tuple[str, ...] = ()
    """What the file allows but should be looked at (printed by ``dubtour plan``)."""

    @property
    def name(self) -> str:
        """The mission's name: its file's stem (``mission`` for ``mission.toml``)."""
        return self.path.stem

    def solve(self, progress=None) -> MissionResult:
        """Solve the mission with its planner settings (see :func:`dubtour.solve_mission`;
        ``progress`` gets a line of text at each step of a long solve)."""
        return solve_mission(self.start, self.goal, self.targets, self.vehicle.radius,
                             words=self.words, samples=self.samples, refine=self.refine,
                             order=self.order, seed=self.seed, progress=progress)

    def course_deg(self, x, y, heading):
        """Compass course in degrees of a math heading at local (x, y).

        Against true north with an origin (meridians converge away from it), against the
        local frame's north without one.
        """
        if self.origin is None:
            return compass_heading_deg(heading)
        return self.origin.true_heading_deg(x, y, heading)

    def missing_keys(self, fmt: str) -> tuple[str, ...]:
        """The keys this mission lacks for output format ``fmt`` (empty when it has all).

        ``origin`` for latitude/longitude (plan, wpl, kml, geojson), ``vehicle.altitude`` for
        the autopilot formats (plan, wpl), ``vehicle.speed`` for anything carrying times (plan:
        its cruise speed; kml, geojson: the duration; csv: the time column).
        """
        if fmt not in OUTPUT_FORMATS:
            raise MissionFileError(
                f"format: expected one of {', '.join(OUTPUT_FORMATS)}, got {fmt!r}"
            )
        have = {"origin": self.origin is not None,
                "vehicle.altitude": self.vehicle.altitude is not None,
                "vehicle.speed": self.vehicle.speed is not None}
        return tuple(key for key in _NEEDS[fmt] if not have[key])

    def missing_for(self, formats) -> list[str]:
        """Why this mission cannot be written in ``formats`` (a name or several): one message
        per missing key, naming the key and the formats that need it; empty when it can."""
        formats = (formats,) if isinstance(formats, str) else tuple(formats)
        need: dict[str, list[str]] = {}
        for fmt in formats:
            for key in self.missing_keys(fmt):
                need.setdefault(key, []).append(fmt)
        out = []
        for key, fmts in need.items():
            names = ", ".join(repr(f) for f in fmts)
            what = f"format {names} {_WHY[key][0]}" if len(fmts) == 1 else \
                f"formats {names} {_WHY[key][1]}"
            out.append(what + _WHY[key][2].format(path=self.path))
        return out

    def available_formats(self) -> tuple[str, ...]:
        """The output formats this mission has everything for."""
        return tuple(f for f in OUTPUT_FORMATS if not self.missing_keys(f))

    def track(self, result: MissionResult, spacing: float) -> Track:
        """The flown mission as timed waypoints every ``spacing`` metres, ready for export.

        The track carries latitude/longitude and true courses when the mission has an
        origin, and the vehicle altitude (above home) when it has one. Without a speed, the
        times are arc lengths in metres (a nominal 1 m/s): only untimed formats may use it.
        """
        if self.vehicle.speed is not None:
            d = result.timed(self.vehicle.speed, spacing)
        else:
            s = result.sample(spacing)
            d = {"t": s["s"], "x": s["x"], "y": s["y"], "heading": s["heading"],
                 "turn_rate": s["turn_rate_per_length"]}
        if len(d["t"]) == 1:
            # a mission of length 0 (a team vehicle with no target, back to its start): the
            # vehicle stays at its start, a track of that state at its beginning and its end
            d = {key: np.repeat(value, 2) for key, value in d.items()}
            d["turn_rate"] = np.zeros(2)
        # the waypoint is where the tour passes: a disk target's pass point, not its centre
        flight = result.flight_passes
        points = [TargetPoint(t.name, float(flight[k][0]), float(flight[k][1]))
                  if t.within > 0 and flight is not None else TargetPoint(t.name, t.x, t.y)
                  for k, t in enumerate(result.targets)]
        return Track.from_local(d["t"], d["x"], d["y"], d["heading"], d["turn_rate"],
                                frame=self.origin, alt=self.vehicle.altitude, targets=points,
                                speed=self.vehicle.speed, name=printable(self.name, keep=""))

    def track_for(self, track: Track, fmt: str) -> Track:
        """``track`` as format ``fmt`` should see it.

        KML altitudes are absolute (above sea level): without ``origin.alt`` the home
        altitude is unknown, so the KML track is drawn clamped to the ground instead.
        """
        if fmt == "kml" and self.origin_alt is None and track.alt is not None:
            return replace(track, alt=None)
        return track

    def to_dict(self) -> dict:
        """A JSON-ready summary in SI units (positions in m, headings in rad and degrees)."""

        def state(q):
            x, y, h = q
            doc = {"x_m": x, "y_m": y, "heading_rad": h, "heading_deg": math.degrees(h),
                   "course_deg": float(self.course_deg(x, y, h))}
            return self._with_latlon(doc, x, y)

        targets = []
        for t in self.targets:
            doc = {"name": t.name, "x_m": t.x, "y_m": t.y, "within_m": t.within,
                   "approach_m": t.approach,
                   "depart_m": t.depart, "heading_rad": t.heading,
                   "window_rad": list(t.window) if t.window is not None else None}
            targets.append(self._with_latlon(doc, t.x, t.y))
        v = self.vehicle
        return {
            "file": str(self.path),
            "name": self.name,
            "vehicle": {"radius_m": v.radius, "radius_from": v.radius_from,
                        "speed_m_s": v.speed, "altitude_m": v.altitude},
            "origin": None if self.origin is None else {
                "lat": self.origin.lat0, "lon": self.origin.lon0, "alt_m": self.origin_alt},
            "start": state(self.start),
            "goal": state(self.goal),
            "targets": targets,
            "planner": {"words": self.words, "samples": self.samples, "refine": self.refine,
                        "order": self.order, "seed": self.seed},
        }

    def _with_latlon(self, doc: dict, x: float, y: float) -> dict:
        if self.origin is not None:
            lat, lon = self.origin.to_latlon(x, y)
            doc.update(lat=lat, lon=lon)
        return doc


# --------------------------------------------------------------------------------------------
# Reading


@dataclass(frozen=True)
class TeamVehicle:
    """One ``[[vehicle]]`` of a team mission, in SI units."""

    name: str
    vehicle: Vehicle
    start: tuple[float, float, float]
    goal: tuple[float, float, float] | None
    """None: back to the start."""
    endurance: float | None
    """The longest mission it can fly, m (None: unlimited)."""


@dataclass(frozen=True)
class TeamSpec:
    """A mission file with ``[[vehicle]]`` tables: the targets split between the vehicles.

    :meth:`solve` runs :func:`dubtour.solve_team`; :meth:`mission_for` gives each vehicle's
    route as a :class:`MissionSpec` named ``<file stem>-<vehicle name>``, so every summary and
    export works per vehicle.
    """

    path: Path
    vehicles: list[TeamVehicle]
    origin: LocalFrame | None
    targets: list[Target]
    words: str = "all"
    samples: int = 72
    refine: bool = True
    origin_alt: float | None = None
    objective: str = "total"
    seed: int = 0
    warnings: tuple[str, ...] = ()
    """What the file allows but should be looked at (printed by ``dubtour plan``)."""

    @property
    def name(self) -> str:
        return self.path.stem

    def solve(self):
        """Split the targets and plan every vehicle (see :func:`dubtour.solve_team`)."""
        from .team import Vehicle as TeamMember
        from .team import solve_team

        team = [TeamMember(v.start, v.goal, radius=v.vehicle.radius, speed=v.vehicle.speed,
                           endurance=v.endurance, name=v.name) for v in self.vehicles]
        return solve_team(team, self.targets, objective=self.objective, seed=self.seed,
                          words=self.words)

    def mission_for(self, i: int, route: MissionResult | None = None) -> MissionSpec:
        """Vehicle ``i``'s mission (its route's targets in flight order when given)."""
        v = self.vehicles[i]
        targets = list(route.targets) if route is not None else list(self.targets)
        return MissionSpec(self.path.with_name(f"{self.path.stem}-{v.name}.toml"), v.vehicle,
                           self.origin, v.start, v.start if v.goal is None else v.goal,
                           targets, self.words, self.samples, self.refine, self.origin_alt)

    def missing_keys(self, fmt: str) -> tuple[str, ...]:
        keys: list[str] = []
        for i in range(len(self.vehicles)):
            keys += [k for k in self.mission_for(i).missing_keys(fmt) if k not in keys]
        return tuple(keys)

    def missing_for(self, formats) -> list[str]:
        out: list[str] = []
        for i, v in enumerate(self.vehicles):
            out += [f"vehicle {v.name!r}: {why}" for why in self.mission_for(i).missing_for(
                formats)]
        return out

    def available_formats(self) -> tuple[str, ...]:
        sets = [set(self.mission_for(i).available_formats()) for i in range(len(self.vehicles))]
        return tuple(f for f in OUTPUT_FORMATS if all(f in s for s in sets))


COMBINED_FORMATS = ("kml", "geojson")
"""Formats a team mission writes as one file for all its vehicles."""


def team_kml(parts: list[tuple[str, str]]) -> str:
    """One KML document with a folder per vehicle, from (vehicle name, one-vehicle KML) pairs.

    Each folder holds what that vehicle's own KML holds (its track and its targets).
    """
    import xml.etree.ElementTree as ET

    ns = "http://www.opengis.net/kml/2.2"
    ET.register_namespace("", ns)
    root = ET.Element(f"{{{ns}}}kml")
    doc = ET.SubElement(root, f"{{{ns}}}Document")
    for name, text in parts:
        folder = ET.SubElement(doc, f"{{{ns}}}Folder")
        ET.SubElement(folder, f"{{{ns}}}name").text = name
        for child in ET.fromstring(text).find(f"{{{ns}}}Document"):
            if child.tag != f"{{{ns}}}name":
                folder.append(child)
    ET.indent(root, space="  ")
    return ET.tostring(root, encoding="unicode", xml_declaration=True) + "\n"


def team_geojson(parts: list[tuple[str, str]]) -> str:
    """One FeatureCollection of every vehicle's features, each carrying ``vehicle``."""
    import json

    features = []
    for name, text in parts:
        for feature in json.loads(text)["features"]:
            feature["properties"]["vehicle"] = name
            features.append(feature)
    return json.dumps({"type": "FeatureCollection", "features": features}, indent=2,
                      allow_nan=False) + "\n"


def _kind(value: Any) -> str:
    """What a TOML value is, in the words of the TOML specification."""
    if isinstance(value, bool):
        return f"a boolean ({str(value).lower()})"
    if isinstance(value, int):
        return f"an integer ({value!r})"
    if isinstance(value, float):
        return f"a float ({value!r})"
    if isinstance(value, str):
        return f"a string ({value!r})"
    if isinstance(value, Mapping):
        return "a table"
    if isinstance(value, list):
        return "an array"
    return f"a date/time ({value!s})"


class _Reader:
    """Walks the parsed file; every error names the file and the key path."""

    def __init__(self, path: Path) -> None:
        self.path = path
        self.latlon: dict[str, tuple[float, float]] = {}  # positions given in degrees

    def fail(self, key: str, message: str) -> NoReturn:
        raise MissionFileError(f"{self.path}: {key}: {message}", field=key)

    def table(self, value: Any, key: str, allowed: tuple[str, ...], what: str) -> dict:
        if not isinstance(value, Mapping):
            self.fail(key, f"expected {what}, got {_kind(value)}")
        for name in value:
            if name not in allowed:
                close = difflib.get_close_matches(name, allowed, n=1)
                hint = f"did you mean {close[0]!r}? " if close else ""
                self.fail(f"{key}.{name}" if key else name,
                          f"unknown key; {hint}expected one of {', '.join(allowed)}")
        return dict(value)

    def quantity(self, value: Any, kind: str, key: str, *, positive: bool = False) -> float:
        if isinstance(value, bool) or not isinstance(value, str | int | float):
            example = _QUANTITY_EXAMPLES[kind]
            self.fail(key, f"expected a {kind} as a string with its unit, e.g. {example!r}, "
                           f"got {_kind(value)}")
        try:
            return units.parse_quantity(value, kind, key, positive=positive)
        except DubtourError as exc:
            raise MissionFileError(f"{self.path}: {exc}", field=exc.field) from None

    def angle(self, value: Any, key: str) -> float:
        """A heading or course in radians, at most MAX_HEADING in magnitude."""
        angle = self.quantity(value, "angle", key)
        if abs(angle) > MAX_HEADING:
            self.fail(key, heading_bound_text(value, None))
        return angle

    def degrees(self, value: Any, key: str, limit: float) -> float:
        if isinstance(value, bool) or not isinstance(value, int | float):
            self.fail(key, f"expected a number of degrees (a plain number such as 47.37), "
                           f"got {_kind(value)}")
        v = float(value)
        if not (math.isfinite(v) and -limit <= v <= limit):
            self.fail(key, f"expected degrees in [-{limit:g}, {limit:g}], got {value!r}")
        return v

    def only_one(self, table: dict, key: str, names: tuple[str, ...]) -> str | None:
        given = [n for n in names if n in table]
        if len(given) > 1:
            self.fail(f"{key}.{given[1]}",
                      f"give only one of {', '.join(names)}; {key} has {' and '.join(given)}")
        return given[0] if given else None

    # ----------------------------------------------------------------------------------- parts

    def vehicle(self, value: Any, key: str = "vehicle") -> Vehicle:
        t = self.table(value, key, _VEHICLE, f"a table [{key}]")
        speed = (self.quantity(t["speed"], "speed", f"{key}.speed", positive=True)
                 if "speed" in t else None)
        if speed is not None and not SPEED_RANGE[0] <= speed <= SPEED_RANGE[1]:
            self.fail(f"{key}.speed", f"{t['speed']!r} is {speed:.6g} m/s; expected a speed "
                                       f"from {SPEED_RANGE[0]:g} to {SPEED_RANGE[1]:g} m/s")
        altitude = (self.quantity(t["altitude"], "length", f"{key}.altitude")
                    if "altitude" in t else None)
        if altitude is not None:
            self.bounded(altitude, t["altitude"], f"{key}.altitude", MAX_ALTITUDE)
        source = self.only_one(t, key, ("radius", "turn_rate", "bank_angle"))
        if source is None:
            self.fail(f"{key}.radius",
                      "missing: give the minimum turning radius (e.g. radius = \"150 m\"), or "
                      "speed with turn_rate (e.g. \"12 deg/s\") or bank_angle (e.g. \"25 deg\")")
        if source == "radius":
            radius = self.quantity(t["radius"], "length", f"{key}.radius", positive=True)
            self.turn(radius, f"{key}.radius", t["radius"])
            return Vehicle(radius, speed, altitude, "radius")
        if speed is None:
            self.fail(f"{key}.speed",
                      f"missing: the turning radius is worked out from speed and {source}, so "
                      f"give the speed too (e.g. speed = {_EXAMPLES['speed']})")
        if source == "turn_rate":
            rate = self.quantity(t["turn_rate"], "turn rate", f"{key}.turn_rate",
                                 positive=True)
            radius = units.radius_from_turn_rate(speed, rate)
        else:
            bank = self.quantity(t["bank_angle"], "angle", f"{key}.bank_angle")
            if not 0.0 < bank < 0.5 * math.pi:
                self.fail(f"{key}.bank_angle",
                          f"expected an angle strictly between 0 and 90 deg, got "
                          f"{t['bank_angle']!r}")
            radius = units.radius_from_bank_angle(speed, bank)
        self.turn(float(radius), f"{key}.{source}", t[source])
        return Vehicle(float(radius), speed, altitude, source)

    def turn(self, radius: float, key: str, given: Any) -> None:
        """Refuse a turning radius that no mission of this file could fly."""
        if not (math.isfinite(radius) and 0.0 < radius <= MAX_DISTANCE):
            what = "is" if key.endswith(".radius") else "gives a turning radius of"
            self.fail(key, f"{given!r} {what} {radius:.6g} m; a turning radius must be "
                           f"positive and at most {MAX_DISTANCE / 1e3:,.0f} km (the extent of "
                           f"the planner's flat frame)")

    def bounded(self, value: float, given: Any, key: str, limit: float) -> None:
        if abs(value) > limit:
            self.fail(key, f"{given!r} is {value:.6g} m; expected at most {limit / 1e3:,.0f} km "
                           f"in magnitude")

    def origin(self, value: Any) -> tuple[LocalFrame, float | None]:
        t = self.table(value, "origin", _ORIGIN, "a table [origin] with lat and lon")
        for k in ("lat", "lon"):
            if k not in t:
                self.fail(f"origin.{k}", "missing: the origin needs lat and lon in degrees, "
                                         "e.g. lat = 47.37, lon = 8.54")
        lat = self.degrees(t["lat"], "origin.lat", 90.0)
        lon = self.degrees(t["lon"], "origin.lon", 180.0)
        alt = self.quantity(t["alt"], "length", "origin.alt") if "alt" in t else None
        if alt is not None:
            self.bounded(alt, t["alt"], "origin.alt", MAX_ALTITUDE)
        return LocalFrame(lat, lon, 0.0 if alt is None else alt), alt

    def position(self, t: dict, key: str, origin: LocalFrame | None) -> tuple[float, float]:
        local = [k for k in ("x", "y") if k in t]
        geo = [k for k in ("lat", "lon") if k in t]
        if local and geo:
            self.fail(f"{key}.{geo[0]}", "give the position either as x and y (local metres) "
                                         "or as lat and lon (degrees), not both")
        if geo:
            for k in ("lat", "lon"):
                if k not in t:
                    self.fail(f"{key}.{k}", "missing: a position in degrees needs both lat and "
                                            "lon")
            if origin is None:
                self.fail(f"{key}.lat", "a position in lat/lon needs a geographic `origin`: add "
                                        "an [origin] table with lat and lon")
            lat = self.degrees(t["lat"], f"{key}.lat", 90.0)
            lon = self.degrees(t["lon"], f"{key}.lon", 180.0)
            self.latlon[key] = (lat, lon)
            x, y = origin.from_latlon(lat, lon)
            return float(x), float(y)
        for k in ("x", "y"):
            if k not in t:
                self.fail(f"{key}.{k}", f"missing: give the position as x and y (local east "
                                        f"and north, e.g. {k} = {_EXAMPLES[k]}) or as lat and "
                                        f"lon (degrees, with an [origin])")
        return (self.quantity(t["x"], "length", f"{key}.x"),
                self.quantity(t["y"], "length", f"{key}.y"))

    def heading(self, t: dict, key: str, name: str, x: float, y: float,
                origin: LocalFrame | None) -> float:
        """A math heading in radians from ``t[name]``, which is a heading or a course."""
        angle = self.angle(t[name], f"{key}.{name}")
        if name == "heading":
            return angle
        return self.course(angle, x, y, origin)

    @staticmethod
    def course(angle: float, x: float, y: float, origin: LocalFrame | None) -> float:
        if origin is None:
            return float(heading_from_compass_deg(math.degrees(angle)))
        return float(origin.heading_from_true_deg(x, y, math.degrees(angle)))

    def state(self, value: Any, key: str, origin: LocalFrame | None) -> tuple[float, ...]:
        t = self.table(value, key, _STATE, f"a table [{key}] with a position and a heading")
        x, y = self.position(t, key, origin)
        name = self.only_one(t, key, ("heading", "course"))
        if name is None:
            self.fail(f"{key}.heading",
                      f"missing: give heading (math convention, counter-clockwise from east, "
                      f"e.g. heading = {_EXAMPLES['heading']}) or course (compass, clockwise "
                      f"from north, e.g. course = {_EXAMPLES['course']})")
        return (x, y, self.heading(t, key, name, x, y, origin))

    def window(self, t: dict, key: str, name: str, x: float, y: float,
               origin: LocalFrame | None) -> tuple[float, float]:
        """(lo, hi) of the counter-clockwise math arc, lo in [0, 2 pi), lo < hi < lo + 2 pi."""
        value = t[name]
        if not isinstance(value, list) or len(value) != 2:
            got = f"{len(value)} values" if isinstance(value, list) else _kind(value)
            self.fail(f"{key}.{name}", f"expected two angles [from, to], e.g. "
                                       f"[\"10 deg\", \"80 deg\"], got {got}")
        a, b = (self.angle(v, f"{key}.{name}[{i}]") for i, v in enumerate(value))
        width = (b - a) % TWO_PI
        # "0 deg" to "360 deg" is a full turn whose width rounds to a hair above 0 or below 2 pi.
        if not 1e-9 < width < TWO_PI - 1e-9:
            self.fail(f"{key}.{name}",
                      f"the window from {value[0]!r} to {value[1]!r} is "
                      f"{'a full turn' if width > 1.0 else 'empty'}; a window must be wider "
                      f"than nothing and narrower than a full turn (fix the heading with "
                      f"heading or course, or leave the heading free by giving neither)")
        if name == "window":
            lo = a % TWO_PI
            return (lo, lo + width)
        # A course window sweeps clockwise from a to b: in math headings that is the
        # counter-clockwise arc from the heading of b to the heading of a.
        lo = self.course(b, x, y, origin)
        hi = self.course(a, x, y, origin)
        return (lo, lo + (hi - lo) % TWO_PI)

    def target(self, value: Any, k: int, origin: LocalFrame | None) -> Target:
        key = f"targets[{k}]"
        t = self.table(value, key, _TARGET, "a [[targets]] table")
        name = t.get("name", f"T{k + 1}")
        if not isinstance(name, str) or not name.strip():
            self.fail(f"{key}.name", f"expected a non-empty string, got {_kind(name)}")
        try:
            as_name(name, f"{key}.name")
        except DubtourError as exc:
            raise MissionFileError(f"{self.path}: {exc}", field=exc.field) from None
        x, y = self.position(t, key, origin)
        within = (self.quantity(t["within"], "length", f"{key}.within")
                  if "within" in t else 0.0)
        approach = (self.quantity(t["approach"], "length", f"{key}.approach")
                    if "approach" in t else 0.0)
        depart = (self.quantity(t["depart"], "length", f"{key}.depart")
                  if "depart" in t else 0.0)
        if approach + depart < 0.0:
            self.fail(f"{key}.approach",
                      f"{key}.approach + {key}.depart must be >= 0 (the constraint segment "
                      f"runs from approach before the target to depart after it), got "
                      f"{t.get('approach', '0 m')!r} + {t.get('depart', '0 m')!r} = "
                      f"{approach + depart:g} m")
        how = self.only_one(t, key, ("heading", "course", "window", "course_window"))
        heading = window = None
        if how in ("heading", "course"):
            heading = self.heading(t, key, how, x, y, origin)
        elif how is not None:
            window = self.window(t, key, how, x, y, origin)
        try:
            target = Target(x, y, approach=approach, depart=depart, heading=heading,
                            window=window, name=name, within=within)
            target.check(key)
        except DubtourError as exc:
            raise MissionFileError(f"{self.path}: {exc}", field=exc.field) from None
        return target

    def planner(self, value: Any) -> tuple[str, int, bool]:
        t = self.table(value, "planner", _PLANNER, "a table [planner]")
        words = t.get("words", "all")
        if isinstance(words, list) and all(isinstance(w, str) for w in words):
            words = ",".join(words)
        if not isinstance(words, str):
            self.fail("planner.words", f"expected a string such as \"all\", \"csc\", \"ccc\" "
                                       f"or \"LSL,RSR\" (or an array of words), got "
                                       f"{_kind(words)}")
        try:
            parse_words(words)
        except DubtourError as exc:
            raise MissionFileError(f"{self.path}: planner.{exc}",
                                   field=f"planner.{exc.field}") from None
        samples = t.get("samples", 72)
        if isinstance(samples, bool) or not isinstance(samples, int) or \
                not 4 <= samples <= MAX_SAMPLES:
            self.fail("planner.samples", f"expected an integer from 4 to {MAX_SAMPLES:,} "
                                         f"(headings per target in the dynamic programme), "
                                         f"got {_kind(samples)}")
        refine = t.get("refine", True)
        if not isinstance(refine, bool):
            self.fail("planner.refine", f"expected true or false, got {_kind(refine)}")
        return words, samples, refine

    def ordering(self, value: dict) -> tuple[str, int]:
        """``planner.order`` and ``planner.seed`` (the table's keys were checked already)."""
        order = value.get("order", "given")
        if order not in ("given", "optimize"):
            self.fail("planner.order", f"expected \"given\" (fly the targets as listed) or "
                                       f"\"optimize\" (choose the order), got {_kind(order)}")
        seed = value.get("seed", 0)
        if isinstance(seed, bool) or not isinstance(seed, int) or seed < 0:
            self.fail("planner.seed", f"expected an integer >= 0, got {_kind(seed)}")
        return order, seed

    def team(self, top: dict) -> TeamSpec:
        """A mission with ``[[vehicle]]`` tables, each with its own start (and goal)."""
        for key in ("start", "goal"):
            if key in top:
                self.fail(key, "with [[vehicle]] tables each vehicle gives its own start (and "
                               "goal), as vehicle.start = { x = ..., y = ..., heading = ... }")
        if "targets" not in top:
            self.fail("targets", "missing: the mission needs [[targets]] tables (see "
                                 "docs/mission-file.md)")
        origin, origin_alt = (self.origin(top["origin"]) if "origin" in top else (None, None))
        vehicles: list[TeamVehicle] = []
        for k, value in enumerate(top["vehicle"]):
            key = f"vehicle[{k}]"
            t = self.table(value, key, _TEAM_VEHICLE, "a table [[vehicle]]")
            name = t.get("name", f"V{k + 1}")
            if not isinstance(name, str) or not name:
                self.fail(f"{key}.name", f"expected a non-empty string, got {_kind(name)}")
            if any(v.name == name for v in vehicles):
                self.fail(f"{key}.name", f"{name!r} is already the name of another vehicle; "
                                         "names must differ")
            vehicle = self.vehicle({n: t[n] for n in _VEHICLE if n in t}, key)
            if "start" not in t:
                self.fail(f"{key}.start", "missing: every vehicle needs its start, e.g. "
                                          "start = { x = \"0 m\", y = \"0 m\", heading = "
                                          "\"90 deg\" }")
            start = self.state(t["start"], f"{key}.start", origin)
            goal = self.state(t["goal"], f"{key}.goal", origin) if "goal" in t else None
            endurance = (self.quantity(t["endurance"], "length", f"{key}.endurance",
                                       positive=True) if "endurance" in t else None)
            vehicles.append(TeamVehicle(name, vehicle, start, goal, endurance))
        if not vehicles:
            self.fail("vehicle", "expected one or more [[vehicle]] tables, got an empty array")
        targets = self.targets(top["targets"], origin)
        words, samples, refine = (self.planner(top["planner"]) if "planner" in top
                                  else ("all", 72, True))
        planner = top.get("planner", {})
        objective = planner.get("objective", "total")
        if objective not in ("total", "makespan"):
            self.fail("planner.objective", f"expected \"total\" (shortest in all) or "
                                           f"\"makespan\" (soonest done), got "
                                           f"{_kind(objective)}")
        if planner.get("order", "optimize") != "optimize":
            self.fail("planner.order", "a team mission always chooses the order (and the "
                                       "split); leave order out or give \"optimize\"")
        _, seed = self.ordering(planner)
        warnings: list[str] = []
        for v in vehicles:
            warnings += [w for w in self.extent(origin, v.start, v.goal or v.start, targets)
                         if w not in warnings]
        return TeamSpec(self.path, vehicles, origin, targets, words, samples, refine,
                        origin_alt, objective, seed, tuple(warnings))

    def targets(self, raw: Any, origin) -> list[Target]:
        if not isinstance(raw, list) or not raw:
            got = "an empty array" if isinstance(raw, list) else _kind(raw)
            self.fail("targets", f"expected one or more [[targets]] tables, got {got}")
        targets = [self.target(v, k, origin) for k, v in enumerate(raw)]
        seen: dict[str, int] = {}
        for k, t in enumerate(targets):
            if t.name in seen:
                self.fail(f"targets[{k}].name", f"{t.name!r} is already the name of "
                                                f"targets[{seen[t.name]}]; names must differ")
            seen[t.name] = k
        return targets

    def mission(self, doc: dict) -> MissionSpec | TeamSpec:
        top = self.table(doc, "", _TOP, "a mission")
        if isinstance(top.get("vehicle"), list):
            return self.team(top)
        if "objective" in top.get("planner", {}):
            self.fail("planner.objective", "only for a team: give [[vehicle]] tables, or "
                                           "leave objective out")
        for key in ("vehicle", "start", "targets"):
            if key not in top:
                what = "[[targets]] tables" if key == "targets" else f"a [{key}] table"
                self.fail(key, f"missing: the mission needs {what} (see docs/mission-file.md)")
        vehicle = self.vehicle(top["vehicle"])
        origin, origin_alt = (self.origin(top["origin"]) if "origin" in top else (None, None))
        start = self.state(top["start"], "start", origin)
        # without a [goal], back to the start state (solve_mission's goal=None)
        goal = self.state(top["goal"], "goal", origin) if "goal" in top else start
        targets = self.targets(top["targets"], origin)
        words, samples, refine = (self.planner(top["planner"]) if "planner" in top
                                  else ("all", 72, True))
        warnings = self.extent(origin, start, goal, targets)
        order, seed = (self.ordering(top["planner"]) if "planner" in top else ("given", 0))
        return MissionSpec(self.path, vehicle, origin, start, goal, targets, words, samples,
                           refine, origin_alt, order, seed, tuple(warnings))

    def extent(self, origin: LocalFrame | None, start, goal, targets: list[Target]
               ) -> list[str]:
        """Refuse a position (or a constraint segment's end) more than MAX_DISTANCE from the
        origin, with a hint when swapped latitude and longitude explain it; return the
        warnings for geographic positions past WARN_DISTANCE."""
        places = [("start", start[0], start[1], 0.0), ("goal", goal[0], goal[1], 0.0)]
        places += [(f"targets[{k}]", t.x, t.y, max(t.approach, t.depart, 0.0))
                   for k, t in enumerate(targets)]
        far = [(math.hypot(x, y) + reach, reach > 0.0, key) for key, x, y, reach in places]
        worst, segment, key = max(far)
        if worst > MAX_DISTANCE:
            what = " (with its constraint segment)" if segment else ""
            why = ("the projection to latitude/longitude shrinks lengths across the radial "
                   f"direction by {100 * _shrink(MAX_DISTANCE):.2g} % there, so turns would be "
                   f"flown tighter than planned" if origin is not None else
                   "the planner's frame is flat, and the Earth is not at such distances")
            self.fail(key, f"lies {worst / 1e3:,.0f} km from the origin{what}; a mission must "
                           f"stay within {MAX_DISTANCE / 1e3:,.0f} km of it: {why}"
                           f"{self.swapped(origin, key)}")
        if origin is None or worst <= WARN_DISTANCE:
            return []
        return [f"{self.path}: {key} lies {worst / 1e3:,.0f} km from the origin: the local "
                f"projection shrinks lengths across the radial direction by up to "
                f"{100 * _shrink(worst):.2g} % there, so turns are flown up to that much "
                f"tighter than planned; an origin nearer the mission makes it smaller"]

    def swapped(self, origin: LocalFrame | None, key: str) -> str:
        """A hint when swapping latitude and longitude brings ``key`` (or every position given
        in degrees, for the origin) within MAX_DISTANCE; else ""."""
        if origin is None or not self.latlon:
            return ""

        def within(frame: LocalFrame, lat: float, lon: float) -> float | None:
            if abs(lat) > 90.0:
                return None
            d = math.hypot(*frame.from_latlon(lat, lon))
            return d if d <= MAX_DISTANCE else None

        if key in self.latlon:
            lat, lon = self.latlon[key]
            others = [within(origin, *p) for k, p in self.latlon.items() if k != key]
            d = within(origin, lon, lat)
            if d is not None and all(o is not None for o in others):
                return (f". Are {key}.lat and {key}.lon swapped? With lat = {lon:g}, "
                        f"lon = {lat:g} it would lie {d / 1e3:,.0f} km from the origin")
        if abs(origin.lon0) <= 90.0:
            flipped = LocalFrame(origin.lon0, origin.lat0)
            near = [within(flipped, *p) for p in self.latlon.values()]
            if all(d is not None for d in near):
                return (f". Are origin.lat and origin.lon swapped? With lat = "
                        f"{origin.lon0:g}, lon = {origin.lat0:g} every position would lie "
                        f"within {max(near) / 1e3:,.0f} km of the origin")
        return ""


def _shrink(d: float) -> float:
    """1 - sin(d/R) / (d/R): how much the azimuthal equidistant projection shrinks lengths
    across the radial direction at distance d from its centre."""
    a = d / _EARTH_RADIUS
    return 1.0 - math.sin(a) / a


#: Largest mission file read (a mission of 10^5 targets takes about 10 MB of TOML).
MAX_FILE_BYTES = 64 * 2**20

_LINE = re.compile(r"\s*\(at line (\d+), column (\d+)\)\s*$")


def load_mission(path: str | os.PathLike) -> MissionSpec | TeamSpec:
    """Read the mission file at ``path`` (TOML) into a :class:`MissionSpec` (a
    :class:`TeamSpec` when it has ``[[vehicle]]`` tables).

    Raises :class:`~dubtour.errors.MissionFileError` for an unreadable file, a TOML syntax
    error (with its line and column) and every schema error (with the key path).
    """
    path = Path(path)
    try:
        with open(path, "rb") as f:
            data = f.read(MAX_FILE_BYTES + 1)
    except OSError as exc:
        raise MissionFileError(f"{path}: cannot read the mission file: "
                               f"{exc.strerror or exc}") from None
    return parse_mission(data, path)


def parse_mission(source: str | bytes | Mapping, path: str | os.PathLike = "mission.toml"
                  ) -> MissionSpec:
    """Read a mission from its TOML text (or from a table already parsed, such as a JSON
    object of the same schema) into a :class:`MissionSpec`, touching no file.

    ``path`` only names the mission in messages and outputs (its stem is the mission's
    name); errors are those of :func:`load_mission`.

    >>> spec = parse_mission('''
    ... vehicle = { radius = "100 m" }
    ... start = { x = "0 m", y = "0 m", heading = "0 deg" }
    ... goal = { x = "500 m", y = "0 m", heading = "0 deg" }
    ... targets = [ { x = "250 m", y = "200 m" } ]
    ... ''', "sortie.toml")
    >>> spec.name, spec.vehicle.radius, spec.targets[0].name
    ('sortie', 100.0, 'T1')
    """
    path = Path(path)
    if isinstance(source, Mapping):
        return _Reader(path).mission(dict(source))
    data = source.encode("utf-8", "surrogatepass") if isinstance(source, str) else source
    if len(data) > MAX_FILE_BYTES:
        raise MissionFileError(f"{path}: more than {MAX_FILE_BYTES // 2**20} MiB: not a "
                               f"mission file")
    if data.startswith(b"\xef\xbb\xbf"):  # a UTF-8 byte-order mark, as some editors write
        data = data[3:]
    try:
        doc = tomllib.loads(data.decode("utf-8"))
    except UnicodeDecodeError as exc:
        raise MissionFileError(f"{path}: not UTF-8 text (byte {exc.start}): a mission file "
                               f"is TOML, which is UTF-8") from None
    except tomllib.TOMLDecodeError as exc:
        message = str(exc)
        where = _LINE.search(message)
        if where is None:
            raise MissionFileError(f"{path}: invalid TOML: {message}") from None
        raise MissionFileError(
            f"{path}: line {where[1]}, column {where[2]}: invalid TOML: "
            f"{message[:where.start()]}"
        ) from None
    return _Reader(path).mission(doc)


def summary_rows(spec: MissionSpec, result: MissionResult) -> list[dict]:
    """One row per target: heading (math and compass), constraint, where and when it is flown.

    ``s_entry_m`` is the distance flown when the vehicle reaches the entry point A of the
    target's constraint segment; ``t_entry_s`` the time then (None without a speed).
    """
    lengths = result.piece_lengths()
    rows = []
    flight = result._flight()
    for k, (t, h) in enumerate(zip(result.targets, result.headings, strict=True)):
        s_entry = float(np.sum(lengths[:2 * k + 1]))
        if t.heading is not None:
            kind = "fixed"
        elif not t.free:
            lo, hi = t.window
            kind = f"window {math.degrees(lo):.6g}..{math.degrees(hi):.6g} deg"
        else:
            kind = "free"
        rows.append({
            "name": t.name, "x_m": t.x, "y_m": t.y, "heading_rad": float(h),
            "heading_deg": math.degrees(float(h)),
            "course_deg": float(spec.course_deg(t.x, t.y, float(h))),
            "constraint": kind, "within_m": t.within, "pass_x_m": float(flight[k][0]),
            "pass_y_m": float(flight[k][1]), "approach_m": t.approach, "depart_m": t.depart,
            "leg_word": result.legs[k].word, "leg_m": result.legs[k].length,
            "s_entry_m": s_entry,
            "t_entry_s": None if spec.vehicle.speed is None else s_entry / spec.vehicle.speed,
        })
    return rows
