"""The planner page's mission: a JSON object of the mission-file schema, and its TOML text.

The page holds its mission as the same tables a mission file has (``vehicle``, ``origin``,
``start``, ``goal``, ``targets``, ``planner``), with quantities as strings with units. The
server checks it with the mission-file reader itself (:func:`dubtour.mission_file.parse_mission`),
so the page shows the reader's messages and key paths (``targets[2].approach``), and writes it
as TOML for the download. Nothing here touches a file.

>>> doc = {"vehicle": {"radius": "100 m"},
...        "start": {"x": "0 m", "y": "0 m", "heading": "0 deg"},
...        "goal": {"x": "500 m", "y": "0 m", "heading": "0 deg"},
...        "targets": [{"name": "mast", "x": "250 m", "y": "200 m"}]}
>>> print(to_toml(doc))
[vehicle]
radius = "100 m"
<BLANKLINE>
[start]
x = "0 m"
y = "0 m"
heading = "0 deg"
<BLANKLINE>
[goal]
x = "500 m"
y = "0 m"
heading = "0 deg"
<BLANKLINE>
[[targets]]
name = "mast"
x = "250 m"
y = "200 m"
<BLANKLINE>
"""

from __future__ import annotations

import json
import math
from collections.abc import Mapping
from typing import Any

from ..errors import MissionFileError
from ..mission_file import MissionSpec, TeamSpec

#: The order tables are written in (the reader accepts any).
_TABLES = ("vehicle", "origin", "start", "goal", "planner")


def check_json(value: Any, key: str = "") -> None:
    """Refuse what JSON can say and a mission file cannot: ``null`` anywhere, and numbers
    that are not finite. The message names the key path, as the reader's do.

    >>> check_json({"targets": [{"x": None}]})
    Traceback (most recent call last):
    ...
    dubtour.errors.MissionFileError: targets[0].x: expected a value, got null
    """
    if value is None:
        raise MissionFileError(f"{key or 'mission'}: expected a value, got null",
                               field=key or "mission")
    if isinstance(value, float) and not math.isfinite(value):
        raise MissionFileError(f"{key}: expected a finite number, got {value!r}", field=key)
    if isinstance(value, Mapping):
        for name, item in value.items():
            check_json(item, f"{key}.{name}" if key else str(name))
    elif isinstance(value, list):
        for i, item in enumerate(value):
            check_json(item, f"{key}[{i}]")


def _quantity(value: float, unit: str) -> str:
    return f"{float(value)!r} {unit}"


def _vehicle(v) -> dict:
    vehicle = {"radius": _quantity(v.radius, "m")}
    if v.speed is not None:
        vehicle["speed"] = _quantity(v.speed, "m/s")
    if v.altitude is not None:
        vehicle["altitude"] = _quantity(v.altitude, "m")
    return vehicle


def _state(q, origin=None) -> dict:
    """A start or goal: in latitude and longitude with an origin (the page shows the local
    metres it answers), else in local metres; the heading in math degrees."""
    heading = {"heading": _quantity(math.degrees(q[2]), "deg")}
    if origin is not None:
        lat, lon = origin.to_latlon(q[0], q[1])
        return {"lat": round(float(lat), 9), "lon": round(float(lon), 9), **heading}
    return {"x": _quantity(q[0], "m"), "y": _quantity(q[1], "m"), **heading}


def _target(t) -> dict:
    item: dict[str, Any] = {"name": t.name, "x": _quantity(t.x, "m"), "y": _quantity(t.y, "m")}
    if t.within:
        item["within"] = _quantity(t.within, "m")
    if t.approach:
        item["approach"] = _quantity(t.approach, "m")
    if t.depart:
        item["depart"] = _quantity(t.depart, "m")
    if t.heading is not None:
        item["heading"] = _quantity(math.degrees(t.heading), "deg")
    elif t.window is not None:
        item["window"] = [_quantity(math.degrees(w), "deg") for w in t.window]
    return item


def page_doc(spec: MissionSpec | TeamSpec) -> dict:
    """The page's form of a mission read from a file: local metres (east, north) for every
    position (the start and goal of a mission with an origin in latitude and longitude, to
    1e-9 degree: 0.1 mm), math headings in degrees, the radius as worked out (from the speed
    and bank angle, say), so that the page can draw and edit it directly. A team keeps its
    array of vehicles, each with its start (and goal, or none to return).

    >>> from dubtour.mission_file import parse_mission
    >>> spec = parse_mission('''
    ... vehicle = { radius = "0.1 km" }
    ... start = { x = "0 m", y = "0 m", course = "90 deg" }
    ... goal = { x = "500 m", y = "0 m", heading = "0 deg" }
    ... targets = [ { x = "250 m", y = "200 m", within = "20 m" } ]
    ... ''')
    >>> d = page_doc(spec)
    >>> d["vehicle"], d["start"]["heading"], d["targets"][0]["within"]
    ({'radius': '100.0 m'}, '0.0 deg', '20.0 m')
    """
    doc: dict[str, Any] = {}
    if isinstance(spec, TeamSpec):
        doc["vehicle"] = []
        for v in spec.vehicles:
            item = {"name": v.name, **_vehicle(v.vehicle), "start": _state(v.start)}
            if v.goal is not None:
                item["goal"] = _state(v.goal)  # a team's in local metres: its cards have x, y
            if v.endurance is not None:
                item["endurance"] = _quantity(v.endurance, "m")
            doc["vehicle"].append(item)
    else:
        doc["vehicle"] = _vehicle(spec.vehicle)
    if spec.origin is not None:
        doc["origin"] = {"lat": spec.origin.lat0, "lon": spec.origin.lon0}
        if spec.origin_alt is not None:
            doc["origin"]["alt"] = _quantity(spec.origin_alt, "m")
    if not isinstance(spec, TeamSpec):
        doc["start"] = _state(spec.start, spec.origin)
        doc["goal"] = _state(spec.goal, spec.origin)
    doc["targets"] = [_target(t) for t in spec.targets]
    doc["planner"] = {"words": spec.words, "samples": spec.samples, "refine": spec.refine}
    if isinstance(spec, TeamSpec):
        doc["planner"]["objective"] = spec.objective
    else:
        doc["planner"]["order"] = spec.order
    if spec.seed:
        doc["planner"]["seed"] = spec.seed
    return doc


def _value(value: Any) -> str:
    if isinstance(value, bool):
        return "true" if value else "false"
    if isinstance(value, int):
        return str(value)
    if isinstance(value, float):
        return repr(value)
    if isinstance(value, str):
        # JSON's string escapes (\", \\, \n, \uXXXX...) are all TOML basic-string escapes.
        return json.dumps(value)
    if isinstance(value, list):
        return "[" + ", ".join(_value(v) for v in value) + "]"
    if isinstance(value, Mapping):  # a team vehicle's start and goal: inline tables
        return "{ " + ", ".join(f"{_key(k)} = {_value(v)}" for k, v in value.items()) + " }"
    raise TypeError(f"no TOML form for {value!r}")  # pragma: no cover - checked by the reader


def _key(name: str) -> str:
    bare = name and all(c.isascii() and (c.isalnum() or c in "_-") for c in name)
    return name if bare else json.dumps(name)


def _table(header: str, table: Mapping) -> str:
    lines = [header] + [f"{_key(k)} = {_value(v)}" for k, v in table.items()]
    return "\n".join(lines) + "\n"


def to_toml(doc: Mapping) -> str:
    """The mission ``doc`` (already checked by the reader) as mission-file TOML text.

    >>> print(to_toml({"vehicle": {"radius": "1 km"}, "planner": {"refine": False},
    ...                "targets": [{"name": 'say "hi"', "window": ["0 deg", "90 deg"]}]}))
    [vehicle]
    radius = "1 km"
    <BLANKLINE>
    [planner]
    refine = false
    <BLANKLINE>
    [[targets]]
    name = "say \\"hi\\""
    window = ["0 deg", "90 deg"]
    <BLANKLINE>

    A team's vehicles are ``[[vehicle]]`` tables, their start and goal inline tables:

    >>> print(to_toml({"vehicle": [{"name": "a", "radius": "100 m",
    ...                             "start": {"x": "0 m", "y": "0 m", "heading": "0 deg"}}]}))
    [[vehicle]]
    name = "a"
    radius = "100 m"
    start = { x = "0 m", y = "0 m", heading = "0 deg" }
    <BLANKLINE>
    """
    parts = []
    for name in _TABLES:
        if isinstance(doc.get(name), list):  # a team's [[vehicle]] tables
            parts += [_table(f"[[{name}]]", v) for v in doc[name]]
        elif name in doc:
            parts.append(_table(f"[{name}]", doc[name]))
    parts += [_table("[[targets]]", t) for t in doc.get("targets", [])]
    return "\n".join(parts)
