"""The planner page's missions: checked by the mission-file reader, solved, answered as the
page draws them, imported and exported.

A mission is one vehicle (``[vehicle]``, ``start``, ``goal``; ``planner.order`` "given" or
"optimize") or a team (``vehicle`` an array of tables, each with its own start and goal or
none to return; the order and the split are always chosen, as ``dubtour plan`` does). Every
answer has one route per vehicle; the per-target rows, legs and pieces carry the vehicle's
index, and the targets their index as given (``index``) and place in their route (``visit``).

A *draft* is what the page asks for while a handle is dragged: the dynamic programme over
the sampled headings alone (no refinement of the headings, no extra rounds: within about
1e-4 of the full solve's length, in a third of the time), and legs drawn with a third of the
points. Where the order is chosen (optimize,
or a team), a draft given ``routes`` (the target indices each vehicle flew in the last full
answer) keeps those routes and only solves their headings: a few tens of milliseconds where
choosing the order again takes up to a second; the page asks for the full solve once the
changes stop. A draft given ``hold`` (a heading per target, in radians, or null) flies the
targets it gives a heading for at that heading, as fixed: the page holds the headings of its
last answer except near the handle being dragged, so that only the dragged target and its
neighbours in the route are solved again (a warm start, some three times quicker again). A
held heading outside a target's window (or for a target whose heading is fixed) is not held.

>>> doc = {"vehicle": {"radius": "100 m"},
...        "start": {"x": "0 m", "y": "0 m", "heading": "0 deg"},
...        "goal": {"x": "0 m", "y": "0 m", "heading": "180 deg"},
...        "targets": [{"x": "900 m", "y": "0 m"}, {"x": "300 m", "y": "0 m"}],
...        "planner": {"order": "optimize"}}
>>> m = mission_result({"mission": doc})
>>> m["order"], m["order_mode"]
([1, 0], 'optimize')
>>> d = mission_result({"mission": doc, "draft": True, "routes": [[0, 1]]})
>>> d["order"], d["kept_routes"], d["length"] >= m["length"] - 1e-9
([0, 1], True, True)
"""

from __future__ import annotations

import dataclasses
import json
import re
import time
from collections.abc import Mapping
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np

from ..errors import DubtourError, InvalidParameterError, MissionFileError
from ..export import SUFFIXES, render
from ..mission import MissionResult, Target, solve_mission
from ..mission_file import (
    COMBINED_FORMATS,
    MissionSpec,
    TeamSpec,
    parse_mission,
    summary_rows,
    team_geojson,
    team_kml,
)
from ..motion import TWO_PI
from ..path import shortest_path
from ..units import parse_length
from ..validate import as_flag, as_heading, as_step
from ..words import parse_words
from .mission_doc import check_json, page_doc, to_toml
from .wire import DRAFT_STEP, FINE_STEP, known, legs_geometry

MAX_TARGETS = 200
"""Most targets of a mission on the page (each drag solves the whole mission)."""
MAX_PAGE_SAMPLES = 360
"""Most headings per target in the page's dynamic programme (``planner.samples``)."""
MAX_VEHICLES = 16
"""Most vehicles of a team on the page."""

EXPORTS: dict[str, tuple[str, str]] = {
    "toml": (".toml", "application/toml"),
    "plan": (SUFFIXES["plan"], "application/json"),
    "wpl": (SUFFIXES["wpl"], "text/plain; charset=utf-8"),
    "kml": (SUFFIXES["kml"], "application/vnd.google-earth.kml+xml"),
    "geojson": (SUFFIXES["geojson"], "application/geo+json"),
    "csv": (SUFFIXES["csv"], "text/csv; charset=utf-8"),
}
"""Download formats: the mission file itself and the exports of ``dubtour plan``."""

_MISSION_KEYS = ("name", "mission", "draft", "routes", "hold")
_IMPORT_KEYS = ("name", "text")
_EXPORT_KEYS = ("name", "mission", "format", "spacing", "vehicle")
_NAME = re.compile(r"[^\w.-]+")

Spec = MissionSpec | TeamSpec
_ROWS = ("targets", "legs", "pieces")  # sent once, for every vehicle together


@dataclass(frozen=True)
class Plan:
    """A solved mission as the page shows it: one route per vehicle."""

    routes: list[MissionResult]
    """Each vehicle's route (``order``: its targets' indices as given, in flight order)."""
    missions: list[MissionSpec]
    """Each vehicle's route as a one-vehicle mission (its targets in flight order)."""
    names: list[str]
    endurance: list[float | None]
    objective: str | None
    """A team's objective ("total" or "makespan"); None for one vehicle."""
    kept: bool = False
    """A draft that kept the routes it was given."""


def _name(value: Any) -> str:
    """A mission's name from the page or an uploaded file's name: safe in a file name."""
    if value is None:
        return "mission"
    if not isinstance(value, str):
        raise InvalidParameterError(f"name: expected a string, got {json.dumps(value)}",
                                    field="name")
    stem = Path(value.replace("\\", "/")).name
    if stem.lower().endswith(".toml"):
        stem = stem[:-5]
    return _NAME.sub("_", stem).strip("._")[:64] or "mission"


def mission_spec(doc: Mapping) -> tuple[str, Spec]:
    """The page's mission (``doc["mission"]``) checked by the mission-file reader.

    >>> name, spec = mission_spec({"name": "sortie", "mission": {
    ...     "vehicle": {"radius": "100 m"},
    ...     "start": {"x": "0 m", "y": "0 m", "heading": "0 deg"},
    ...     "goal": {"x": "500 m", "y": "0 m", "heading": "0 deg"},
    ...     "targets": [{"x": "250 m", "y": "200 m"}]}})
    >>> name, spec.vehicle.radius, len(spec.targets)
    ('sortie', 100.0, 1)"""
    name = _name(doc.get("name"))
    mission = doc.get("mission")
    if not isinstance(mission, dict):
        raise MissionFileError(f"mission: expected the tables of a mission file as a JSON "
                               f"object, got {json.dumps(mission)[:40]}", field="mission")
    check_json(mission)
    targets = mission.get("targets")
    if isinstance(targets, list) and len(targets) > MAX_TARGETS:
        raise MissionFileError(f"targets: {len(targets)} targets; the page plans at most "
                               f"{MAX_TARGETS} (use dubtour plan for more)", field="targets")
    vehicles = mission.get("vehicle")
    if isinstance(vehicles, list) and len(vehicles) > MAX_VEHICLES:
        raise MissionFileError(f"vehicle: {len(vehicles)} vehicles; the page plans at most "
                               f"{MAX_VEHICLES} (use dubtour plan for more)", field="vehicle")
    spec = parse_mission(mission, f"{name}.toml")
    if spec.samples > MAX_PAGE_SAMPLES:
        raise MissionFileError(f"planner.samples: at most {MAX_PAGE_SAMPLES} on the page "
                               f"(each change solves the mission again), got {spec.samples}",
                               field="planner.samples")
    return name, spec


def _routes(value: Any, spec: Spec) -> list[list[int]]:
    """``routes``: one list of target indices per vehicle, together every target once."""
    count = len(spec.vehicles) if isinstance(spec, TeamSpec) else 1
    n = len(spec.targets)
    shape = (f"routes: expected {count} list{'s' if count > 1 else ''} of target indices "
             f"(one per vehicle, each target in exactly one)")
    if not isinstance(value, list) or len(value) != count or \
            not all(isinstance(r, list) for r in value):
        raise InvalidParameterError(f"{shape}, got {json.dumps(value)[:60]}", field="routes")
    flat = [i for r in value for i in r]
    for i in flat:
        if isinstance(i, bool) or not isinstance(i, int) or not 0 <= i < n:
            raise InvalidParameterError(f"routes: {json.dumps(i)} is not a target index "
                                        f"(0 to {n - 1})", field="routes")
    twice = sorted({i for i in flat if flat.count(i) > 1})
    missing = sorted(set(range(n)) - set(flat))
    if twice or missing:
        why = f"target {twice[0]} is in two places" if twice else f"target {missing[0]} is in none"
        raise InvalidParameterError(f"{shape}: {why}", field="routes")
    return value


def _holds(value: Any, spec: Spec) -> list[float | None]:
    """``hold``: one heading in radians (a number) or null per target."""
    n = len(spec.targets)
    if not isinstance(value, list) or len(value) != n:
        raise InvalidParameterError(f"hold: expected a heading (radians) or null for each of "
                                    f"the {n} targets, got {json.dumps(value)[:60]}",
                                    field="hold")
    return [None if h is None else float(as_heading(_number(h, f"hold[{i}]"), f"hold[{i}]"))
            for i, h in enumerate(value)]


def _number(value: Any, key: str) -> float:
    if isinstance(value, bool) or not isinstance(value, int | float):
        raise InvalidParameterError(f"{key}: expected a number or null, got "
                                    f"{json.dumps(value)[:40]}", field=key)
    return value


def _held(targets: list[Target], hold: list[float | None] | None) -> list[Target]:
    """The targets with the headings of ``hold`` fixed, where their constraints allow it."""
    if hold is None:
        return targets
    out = []
    for t, h in zip(targets, hold, strict=True):
        inside = h is not None and t.heading is None and (
            t.window is None or (h - t.window[0]) % TWO_PI <= t.window[1] - t.window[0])
        out.append(dataclasses.replace(t, heading=h % TWO_PI, window=None) if inside else t)
    return out


def _fixed(q0, q1, targets, route: list[int], radius: float, spec: Spec) -> MissionResult:
    """The targets ``route`` flown in that order, as a draft (the sampled headings only)."""
    if not route:
        leg = shortest_path(q0, q1, radius, spec.words)
        return MissionResult(float(leg.length), np.zeros(0), [leg], [], [], radius,
                             np.asarray(q0, dtype=float), np.asarray(q1, dtype=float), 0,
                             parse_words(spec.words), order=())
    flown = [targets[i] for i in route]
    r = solve_mission(q0, q1, flown, radius, words=spec.words, samples=spec.samples,
                      refine=False, rounds=0, bound=False)
    # the bound of this order is no bound on the optimum over every order: none is shown
    return dataclasses.replace(r, order=tuple(route), lower_bound=None, gap=None)


def _solve_one(spec: MissionSpec, draft: bool, routes) -> Plan:
    if not draft:
        result = spec.solve()
    elif routes is not None:
        result = _fixed(spec.start, spec.goal, spec.targets, routes[0], spec.vehicle.radius,
                        spec)
    else:
        result = solve_mission(spec.start, spec.goal, spec.targets, spec.vehicle.radius,
                               words=spec.words, samples=spec.samples, refine=False,
                               rounds=0, bound=False)
    sub = dataclasses.replace(spec, targets=list(result.targets))
    return Plan([result], [sub], [""], [None], None, draft and routes is not None)


def _solve_team(spec: TeamSpec, draft: bool, routes) -> Plan:
    if draft and routes is not None:
        results = [_fixed(v.start, v.start if v.goal is None else v.goal, spec.targets, route,
                          v.vehicle.radius, spec)
                   for v, route in zip(spec.vehicles, routes, strict=True)]
    else:
        results = spec.solve().routes
    missions = [spec.mission_for(i, r) for i, r in enumerate(results)]
    return Plan(results, missions, [v.name for v in spec.vehicles],
                [v.endurance for v in spec.vehicles], spec.objective,
                draft and routes is not None)


def solve_plan(spec: Spec, draft: bool = False, routes: list[list[int]] | None = None,
               hold: list[float | None] | None = None) -> Plan:
    """The mission solved as ``dubtour plan`` solves it, or a draft (see the module's
    docstring): ``routes`` are kept in a draft where the order is chosen, ignored elsewhere;
    ``hold`` headings are held in a draft (the answer's targets are the mission's own).

    >>> _, spec = mission_spec({"mission": {"vehicle": {"radius": "100 m"},
    ...     "start": {"x": "0 m", "y": "0 m", "heading": "0 deg"},
    ...     "goal": {"x": "500 m", "y": "0 m", "heading": "0 deg"},
    ...     "targets": [{"x": "250 m", "y": "200 m"}]}})
    >>> plan = solve_plan(spec)
    >>> len(plan.routes), plan.routes[0].order
    (1, (0,))"""
    chosen = isinstance(spec, TeamSpec) or spec.order == "optimize"
    routes = routes if draft and chosen else None
    if draft and hold is not None and (routes is not None or not chosen):
        given = spec.targets
        plan = solve_plan(dataclasses.replace(spec, targets=_held(given, hold)), True, routes)
        flown = [dataclasses.replace(r, targets=[given[i] for i in r.order])
                 for r in plan.routes]
        return dataclasses.replace(plan, routes=flown, missions=[
            dataclasses.replace(m, targets=r.targets) for m, r in zip(plan.missions, flown,
                                                                       strict=True)])
    try:
        if isinstance(spec, TeamSpec):
            return _solve_team(spec, draft, routes)
        return _solve_one(spec, draft, routes)
    except DubtourError as exc:
        if exc.field == "words":  # the planner's words: planner.words in the file
            raise MissionFileError(f"planner.{exc}", field="planner.words") from None
        raise


def _route_doc(plan: Plan, i: int, spec: Spec, step: float) -> dict:
    """Vehicle ``i``'s route: its summary, target rows, legs and pieces, each row marked with
    the vehicle."""
    sub, result = plan.missions[i], plan.routes[i]
    speed = sub.vehicle.speed
    lengths = result.piece_lengths()
    times = lengths / speed if speed is not None else None
    labels = ["start"] + [t.name for t in result.targets] + ["goal"]
    pieces = []
    for j, (kind, piece) in enumerate(result.pieces()):
        k = j // 2
        row = {"kind": kind, "length": float(lengths[j]), "vehicle": i,
               "time": None if times is None else float(times[j])}
        if kind == "leg":
            row.update({"from": labels[k], "to": labels[k + 1], "word": piece.word})
        else:
            row.update({"from": labels[k + 1], "to": labels[k + 1], "word": "segment"})
        pieces.append(row)
    rows = summary_rows(sub, result) if result.targets else []
    for k, (row, (a, b)) in enumerate(zip(rows, result.segments, strict=True)):
        row.update(entry=a.tolist(), exit=b.tolist(), index=int(result.order[k]), visit=k + 1,
                   vehicle=i)
        if spec.origin is not None:
            row["lat"], row["lon"] = (float(v) for v in spec.origin.to_latlon(row["x_m"],
                                                                             row["y_m"]))
    legs = legs_geometry(result.legs, step, digits=3)  # mm: a mission is in metres
    for leg in legs:
        leg["vehicle"] = i
    return {
        "name": plan.names[i], "length": result.length, "legs_length": result.legs_length,
        "duration": None if times is None else float(times.sum()), "speed": speed,
        "radius": sub.vehicle.radius, "endurance": plan.endurance[i],
        "start": list(sub.start), "goal": list(sub.goal),
        "start_geo": _geo(spec, sub.start), "goal_geo": _geo(spec, sub.goal),
        "order": [int(k) for k in result.order], "lower_bound": result.lower_bound,
        "gap": result.gap, "targets": rows, "legs": legs, "pieces": pieces,
    }


def _geo(spec: Spec, q) -> dict | None:
    if spec.origin is None:
        return None
    lat, lon = spec.origin.to_latlon(q[0], q[1])
    return {"lat": float(lat), "lon": float(lon)}


def mission_result(doc: Mapping) -> dict:
    """Answer of ``POST /api/mission``: the solved mission, its legs and a per-piece table
    (each vehicle's route in ``vehicles``; the rows of every vehicle together in ``targets``,
    ``legs`` and ``pieces``, each row naming its vehicle).

    >>> m = mission_result({"mission": {
    ...     "vehicle": {"radius": "100 m", "speed": "20 m/s"},
    ...     "start": {"x": "0 m", "y": "0 m", "heading": "0 deg"},
    ...     "goal": {"x": "900 m", "y": "0 m", "heading": "0 deg"},
    ...     "targets": [{"name": "mast", "x": "450 m", "y": "300 m"}]}})
    >>> [(p["from"], p["to"], p["kind"]) for p in m["pieces"]]
    [('start', 'mast', 'leg'), ('mast', 'mast', 'segment'), ('mast', 'goal', 'leg')]
    >>> round(m["duration"] * 20 - m["length"], 9)
    0.0"""
    known(doc, _MISSION_KEYS)
    began = time.perf_counter()
    draft = as_flag(doc.get("draft", False), "draft")
    name, spec = mission_spec(doc)
    routes = hold = None
    for key in ("routes", "hold"):
        if key in doc and not draft:
            raise InvalidParameterError(f"{key}: only with draft: true (the full solve "
                                        f"solves every heading and route itself)", field=key)
    if "routes" in doc:
        routes = _routes(doc["routes"], spec)
    if "hold" in doc:
        hold = _holds(doc["hold"], spec)
    plan = solve_plan(spec, draft, routes, hold)
    team = isinstance(spec, TeamSpec)
    vehicles = [_route_doc(plan, i, spec, DRAFT_STEP if draft else FINE_STEP)
                for i in range(len(plan.routes))]
    first = vehicles[0]
    timed = all(v["speed"] is not None for v in vehicles)
    durations = [v["duration"] for v in vehicles]
    return {
        "name": name, "draft": draft, "kept_routes": plan.kept, "team": team,
        "objective": plan.objective,
        "length": float(sum(v["length"] for v in vehicles)),
        "legs_length": float(sum(v["legs_length"] for v in vehicles)),
        "duration": float(sum(durations)) if timed else None,
        "makespan": float(max(durations)) if timed else None, "timed": timed,
        "speed": None if team else first["speed"], "radius": None if team else first["radius"],
        "start": first["start"], "goal": first["goal"],
        "start_geo": first["start_geo"], "goal_geo": first["goal_geo"],
        "order_mode": "optimize" if team else spec.order,
        "order": None if team else first["order"],
        "lower_bound": None if team else first["lower_bound"],
        "gap": None if team else first["gap"],
        "vehicles": [{k: v for k, v in v.items() if k not in _ROWS} for v in vehicles],
        "targets": [row for v in vehicles for row in v["targets"]],
        "legs": [leg for v in vehicles for leg in v["legs"]],
        "pieces": [p for v in vehicles for p in v["pieces"]],
        "warnings": [w.removeprefix(f"{spec.path}: ") for w in spec.warnings],
        "formats": {f: spec.missing_for(f) if f != "toml" else [] for f in EXPORTS},
        "origin": None if spec.origin is None else {"lat": spec.origin.lat0,
                                                    "lon": spec.origin.lon0},
        "compute_ms": 1e3 * (time.perf_counter() - began),
    }


def mission_import(doc: Mapping) -> dict:
    """Answer of ``POST /api/mission/import``: the uploaded text read as a mission file.

    >>> d = mission_import({"name": "../sorties/hill.toml", "text": '''
    ... vehicle = { radius = "0.1 km" }
    ... start = { x = "0 m", y = "0 m", heading = "0 deg" }
    ... goal = { x = "500 m", y = "0 m", heading = "0 deg" }
    ... targets = [ { x = "250 m", y = "200 m" } ]
    ... '''})
    >>> d["name"], d["mission"]["vehicle"]
    ('hill', {'radius': '100.0 m'})"""
    known(doc, _IMPORT_KEYS)
    text = doc.get("text")
    if not isinstance(text, str):
        raise MissionFileError(f"text: expected the mission file's text, got "
                               f"{json.dumps(text)[:40]}", field="text")
    name = _name(doc.get("name"))
    spec = parse_mission(text, f"{name}.toml")
    return {"name": name, "mission": page_doc(spec),
            "warnings": [w.removeprefix(f"{spec.path}: ") for w in spec.warnings]}


def _vehicle_index(value: Any, spec: TeamSpec, fmt: str) -> int:
    n = len(spec.vehicles)
    if isinstance(value, bool) or not isinstance(value, int) or not 0 <= value < n:
        raise InvalidParameterError(
            f"vehicle: a team's {fmt} is one file per vehicle: expected the vehicle's index "
            f"(0 to {n - 1}), got {json.dumps(value)}", field="vehicle")
    return value


def mission_export(doc: Mapping) -> tuple[str, str, str]:
    """The download of ``POST /api/mission/export``: (file name, media type, text).

    A team's KML and GeoJSON are one file for every vehicle; its .plan, .waypoints and CSV
    one file per vehicle (``vehicle``: its index), named as ``dubtour plan`` names them.

    >>> doc = {"vehicle": {"radius": "100 m", "speed": "20 m/s"},
    ...        "start": {"x": "0 m", "y": "0 m", "heading": "0 deg"},
    ...        "goal": {"x": "900 m", "y": "0 m", "heading": "0 deg"},
    ...        "targets": [{"x": "450 m", "y": "300 m"}]}
    >>> name, media, text = mission_export({"name": "hill", "mission": doc, "format": "csv"})
    >>> name, media, text.splitlines()[0].split(",")[:3]
    ('hill.csv', 'text/csv; charset=utf-8', ['t_s', 'x_m', 'y_m'])"""
    known(doc, _EXPORT_KEYS)
    fmt = doc.get("format")
    if fmt not in EXPORTS:
        raise InvalidParameterError(f"format: expected one of {', '.join(EXPORTS)}, got "
                                    f"{json.dumps(fmt)}", field="format")
    name, spec = mission_spec(doc)
    suffix, media = EXPORTS[fmt]
    team = isinstance(spec, TeamSpec)
    if "vehicle" in doc and (not team or fmt in COMBINED_FORMATS or fmt == "toml"):
        raise InvalidParameterError(f"vehicle: only for a team's .plan, .waypoints or CSV "
                                    f"(one file per vehicle), not for {fmt}", field="vehicle")
    if fmt == "toml":
        return name + suffix, media, to_toml(doc["mission"])
    reasons = spec.missing_for(fmt)
    if reasons:
        raise MissionFileError("; ".join(reasons), field=spec.missing_keys(fmt)[0])
    which = _vehicle_index(doc.get("vehicle"), spec, fmt) \
        if team and fmt not in COMBINED_FORMATS else None
    step = parse_length(doc.get("spacing", "25 m"), "spacing", positive=True)
    plan = solve_plan(spec)
    texts = []
    for i, (sub, result) in enumerate(zip(plan.missions, plan.routes, strict=True)):
        if which is not None and i != which:
            continue
        as_step(step, float(np.sum(result.piece_lengths())), "spacing")
        texts.append((plan.names[i], sub.name,
                      render(sub.track_for(sub.track(result, step), fmt), fmt)))
    if not team:
        return name + suffix, media, texts[0][2]
    if which is not None:
        return texts[0][1] + suffix, media, texts[0][2]
    join = {"kml": team_kml, "geojson": team_geojson}[fmt]
    return name + suffix, media, join([(vname, text) for vname, _, text in texts])
