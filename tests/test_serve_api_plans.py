"""The planner page's API for what the mission view does beyond one vehicle in a given order:
the order chosen (``planner.order``), drafts that keep the last routes (``routes``), teams
(``vehicle`` as an array), footprints (``within``) and start and goal in latitude/longitude.

Every answer is checked against the library solving the same input itself, and every bad field
against the reader's own message for it.
"""

from __future__ import annotations

import copy
import json
import math
from pathlib import Path

import numpy as np
import pytest

pytest.importorskip("starlette", reason="pip install 'dubtour[serve]'")
from click.testing import CliRunner  # noqa: E402
from starlette.testclient import TestClient  # noqa: E402

import dubtour  # noqa: E402
from dubtour.cli import main  # noqa: E402
from dubtour.errors import DubtourError  # noqa: E402
from dubtour.geo import LocalFrame  # noqa: E402
from dubtour.mission_file import load_mission, parse_mission  # noqa: E402
from dubtour.serve.app import create_app, to_toml  # noqa: E402
from dubtour.serve.missions import MAX_VEHICLES  # noqa: E402
from dubtour.team import Vehicle, solve_team  # noqa: E402

EXAMPLES = Path(__file__).resolve().parents[1] / "examples"
DEG = math.pi / 180


@pytest.fixture(scope="module")
def client():
    with TestClient(create_app()) as c:
        yield c


def _single(**planner) -> dict:
    return {"vehicle": {"radius": "150 m", "speed": "20 m/s"},
            "start": {"x": "0 m", "y": "0 m", "heading": "90 deg"},
            "goal": {"x": "0 m", "y": "-300 m", "heading": "-90 deg"},
            "targets": [{"name": "a", "x": "2600 m", "y": "-400 m"},
                        {"name": "b", "x": "800 m", "y": "1200 m"},
                        {"name": "c", "x": "2000 m", "y": "1600 m", "approach": "300 m"},
                        {"name": "d", "x": "400 m", "y": "-900 m", "heading": "180 deg"}],
            "planner": {"samples": 36, **planner}}


def _team() -> dict:
    doc = _single()
    del doc["start"], doc["goal"], doc["vehicle"]
    doc["vehicle"] = [
        {"name": "north", "radius": "150 m", "speed": "20 m/s",
         "start": {"x": "0 m", "y": "0 m", "heading": "90 deg"},
         "goal": {"x": "0 m", "y": "-300 m", "heading": "-90 deg"}},
        {"name": "east", "radius": "120 m", "speed": "25 m/s", "endurance": "20 km",
         "start": {"x": "3000 m", "y": "0 m", "heading": "180 deg"}},
    ]
    return doc


def _post(client, mission, **extra):
    return client.post("/api/mission", json={"name": "sortie", "mission": mission, **extra})


def _reader_error(doc) -> DubtourError:
    with pytest.raises(DubtourError) as info:
        parse_mission(doc, "sortie.toml")
    return info.value


# ---------------------------------------------------------------------------- order

def test_optimize_order_is_solve_mission_optimize(client):
    doc = _single(order="optimize")
    got = _post(client, doc).json()
    spec = parse_mission(doc)
    want = dubtour.solve_mission(spec.start, spec.goal, spec.targets, spec.vehicle.radius,
                                 samples=36, order="optimize")
    assert got["order_mode"] == "optimize" and got["draft"] is False
    assert got["length"] == pytest.approx(want.length, rel=1e-9)
    assert got["order"] == list(want.order)
    assert [t["index"] for t in got["targets"]] == got["order"]  # rows in flight order
    assert [t["visit"] for t in got["targets"]] == [1, 2, 3, 4]
    # 4 targets: Held-Karp gives a certified bound over every order, below the tour
    assert got["lower_bound"] == pytest.approx(want.lower_bound, rel=1e-9)
    assert got["lower_bound"] <= got["length"]
    assert got["gap"] == pytest.approx((got["length"] - got["lower_bound"]) / got["length"])
    # no order of the same targets is shorter: every permutation flown (4! = 24)
    from itertools import permutations
    best = min(dubtour.solve_mission(spec.start, spec.goal, [spec.targets[i] for i in p],
                                     spec.vehicle.radius, samples=36).length
               for p in permutations(range(4)))
    assert got["length"] <= best * (1 + 1e-6)


def test_given_order_flies_the_targets_as_listed(client):
    got = _post(client, _single(order="given")).json()
    assert got["order"] == [0, 1, 2, 3] and got["order_mode"] == "given"
    assert got["lower_bound"] <= got["length"]  # the fixed order's own bound


@pytest.mark.parametrize("planner, field", [
    ({"order": "best"}, "planner.order"),
    ({"order": 1}, "planner.order"),
    ({"order": "optimize", "seed": -1}, "planner.seed"),
    ({"objective": "makespan"}, "planner.objective"),
])
def test_order_errors_are_the_readers(client, planner, field):
    doc = _single(**planner)
    got = _post(client, doc).json()
    want = _reader_error(doc)
    assert got["field"] == want.field == field
    assert got["error"] == str(want).removeprefix("sortie.toml: ")


# ---------------------------------------------------------------------------- drafts

def test_a_draft_keeps_the_routes_it_is_given(client):
    doc = _single(order="optimize")
    spec = parse_mission(doc)
    route = [3, 1, 2, 0]
    got = _post(client, doc, draft=True, routes=[route]).json()
    assert got["draft"] and got["kept_routes"] and got["order"] == route
    assert got["lower_bound"] is None  # a bound of this order bounds no other
    flown = [spec.targets[i] for i in route]
    full = dubtour.solve_mission(spec.start, spec.goal, flown, 150.0, samples=36)
    assert full.length <= got["length"] * (1 + 1e-12)  # a draft is never better...
    assert got["length"] <= full.length * 1.02          # ...and close
    assert [t["name"] for t in got["targets"]] == [t.name for t in flown]


def test_a_draft_without_routes_flies_them_as_listed(client):
    got = _post(client, _single(order="optimize"), draft=True).json()
    assert got["order"] == [0, 1, 2, 3] and not got["kept_routes"]


def test_routes_are_ignored_where_the_order_is_given(client):
    got = _post(client, _single(order="given"), draft=True, routes=[[3, 2, 1, 0]]).json()
    assert got["order"] == [0, 1, 2, 3] and not got["kept_routes"]


def test_a_drafts_legs_have_fewer_points(client):
    doc = _single(order="optimize")
    full = _post(client, doc).json()
    draft = _post(client, doc, draft=True, routes=[full["order"]]).json()

    def points(answer):
        return sum(len(s["points"]) for leg in answer["legs"] for s in leg["segments"])

    assert points(draft) < 0.6 * points(full)
    assert draft["length"] == pytest.approx(full["length"], rel=0.02)


@pytest.mark.parametrize("routes, words", [
    ("0123", "expected 1 list of target indices"),
    ([[0, 1, 2, 3], []], "expected 1 list of target indices"),
    ([[0, 1, 2]], "target 3 is in none"),
    ([[0, 1, 2, 2]], "target 2 is in two places"),
    ([[0, 1, 2, 4]], "4 is not a target index (0 to 3)"),
    ([[0, 1, 2, True]], "true is not a target index"),
    ([[0, 1, 2, 3.0]], "3.0 is not a target index"),
    (None, "expected 1 list of target indices"),
])
def test_bad_routes(client, routes, words):
    got = _post(client, _single(order="optimize"), draft=True, routes=routes).json()
    assert got["field"] == "routes" and words in got["error"], got


def test_routes_only_with_a_draft(client):
    got = _post(client, _single(order="optimize"), routes=[[0, 1, 2, 3]]).json()
    assert got["field"] == "routes" and "only with draft" in got["error"]


def test_a_team_with_footprints_is_solve_team(client):
    # disk targets in a team: the API's answer is solve_team's, each disk entered at its pass
    doc = _team()
    doc["targets"][0]["within"] = "200 m"
    doc["targets"][1]["within"] = "300 m"
    got = _post(client, doc).json()
    assert "error" not in got, got
    vehicles, spec = _team_vehicles(doc)
    want = solve_team(vehicles, spec.targets)
    assert got["length"] == pytest.approx(want.length, rel=1e-9)
    rows = {t["index"]: t for t in got["targets"]}
    for i, radius in ((0, 200.0), (1, 300.0)):
        t = spec.targets[i]
        assert rows[i]["within_m"] == radius
        route = next(r for r in want.routes if i in r.order)
        px, py = route.passes[sorted(route.order).index(i)][:2]  # ascending order
        assert math.hypot(px - t.x, py - t.y) <= radius + 1e-6


def test_team_routes_need_one_list_per_vehicle(client):
    got = _post(client, _team(), draft=True, routes=[[0, 1, 2, 3]]).json()
    assert got["field"] == "routes" and "expected 2 lists" in got["error"]


# ---------------------------------------------------------------------------- teams

def _team_vehicles(doc) -> list[Vehicle]:
    spec = parse_mission(doc)
    return [Vehicle(v.start, v.goal, radius=v.vehicle.radius, speed=v.vehicle.speed,
                    endurance=v.endurance, name=v.name) for v in spec.vehicles], spec


def test_a_team_is_solve_team(client):
    doc = _team()
    got = _post(client, doc).json()
    vehicles, spec = _team_vehicles(doc)
    want = solve_team(vehicles, spec.targets)
    assert got["team"] and got["objective"] == "total" and got["order_mode"] == "optimize"
    assert got["length"] == pytest.approx(want.length, rel=1e-9)
    assert [v["name"] for v in got["vehicles"]] == ["north", "east"]
    for v, route in zip(got["vehicles"], want.routes, strict=True):
        assert v["order"] == list(route.order)
        assert v["length"] == pytest.approx(route.length, rel=1e-9)
        # the route's own pieces add up to its length, and every leg is the vehicle's
        mine = [p for p in got["pieces"] if p["vehicle"] == got["vehicles"].index(v)]
        assert sum(p["length"] for p in mine) == pytest.approx(v["length"], rel=1e-12)
    # every target once, by exactly one vehicle
    assert sorted(t["index"] for t in got["targets"]) == [0, 1, 2, 3]
    east = got["vehicles"][1]
    assert east["goal"] == east["start"]  # no goal: back to the start
    assert east["endurance"] == 20000.0 and east["length"] <= 20000.0
    assert east["duration"] == pytest.approx(east["length"] / 25.0)
    assert got["makespan"] == pytest.approx(max(v["duration"] for v in got["vehicles"]))
    assert {leg["vehicle"] for leg in got["legs"]} == {0, 1} or \
        any(not v["order"] for v in got["vehicles"])


def test_a_team_draft_keeps_the_split(client):
    doc = _team()
    full = _post(client, doc).json()
    routes = [v["order"] for v in full["vehicles"]]
    draft = _post(client, doc, draft=True, routes=routes).json()
    assert [v["order"] for v in draft["vehicles"]] == routes and draft["kept_routes"]
    assert full["length"] <= draft["length"] * (1 + 1e-9)
    # a vehicle given no target flies straight from its start to its goal
    empty = _post(client, doc, draft=True, routes=[[0, 1, 2, 3], []]).json()
    vehicles, _ = _team_vehicles(doc)
    direct = dubtour.shortest_length(vehicles[1].start, vehicles[1].start, 120.0)
    assert empty["vehicles"][1]["length"] == pytest.approx(float(direct), abs=1e-9)


def test_makespan_objective(client):
    doc = _team()
    doc["planner"]["objective"] = "makespan"
    got = _post(client, doc).json()
    vehicles, spec = _team_vehicles(doc)
    want = solve_team(vehicles, spec.targets, objective="makespan")
    assert got["objective"] == "makespan"
    assert got["makespan"] == pytest.approx(want.makespan, rel=1e-9)


def _edit(doc, path, value):
    node = doc
    keys = path.split(".")
    for k in keys[:-1]:
        node = node[int(k)] if isinstance(node, list) else node[k]
    if value is None:
        del node[keys[-1]]
    else:
        node[keys[-1]] = value
    return doc


@pytest.mark.parametrize("path, value, field", [
    ("vehicle.1.radius", None, "vehicle[1].radius"),
    ("vehicle.1.radius", "-5 m", "vehicle[1].radius"),
    ("vehicle.1.endurance", "0 m", "vehicle[1].endurance"),
    ("vehicle.1.endurance", "20", "vehicle[1].endurance"),
    ("vehicle.1.name", "north", "vehicle[1].name"),
    ("vehicle.1.start", None, "vehicle[1].start"),
    ("vehicle.1.start.heading", "east", "vehicle[1].start.heading"),
    ("vehicle.0.goal.y", "1e9 m", "targets[0]"),
    ("vehicle.1.colour", "red", "vehicle[1].colour"),
    ("planner.order", "given", "planner.order"),
])
def test_team_errors_are_the_readers(client, path, value, field):
    doc = _edit(_team(), path, value)
    got = _post(client, doc).json()
    want = _reader_error(copy.deepcopy(doc))
    assert got["field"] == want.field, (got, str(want))
    assert got["error"] == str(want).removeprefix("sortie.toml: ")
    if field != "targets[0]":
        assert got["field"] == field


def test_a_team_with_a_top_level_start_is_refused(client):
    doc = _team()
    doc["start"] = {"x": "0 m", "y": "0 m", "heading": "0 deg"}
    got = _post(client, doc).json()
    assert got["field"] == "start" and "each vehicle gives its own start" in got["error"]


def test_an_endurance_too_short_is_the_libraries_message(client):
    doc = _edit(_team(), "vehicle.0.endurance", "10 m")
    got = _post(client, doc).json()
    vehicles, spec = _team_vehicles(doc)
    with pytest.raises(DubtourError) as info:
        solve_team(vehicles, spec.targets)
    assert got["error"] == str(info.value) and got["field"] == info.value.field


def test_too_many_vehicles(client):
    doc = _team()
    doc["vehicle"] = [dict(doc["vehicle"][1], name=f"v{k}") for k in range(MAX_VEHICLES + 1)]
    got = _post(client, doc).json()
    assert got["field"] == "vehicle" and f"at most {MAX_VEHICLES}" in got["error"]


def test_a_team_file_imports_and_solves_as_dubtour_plan_does(client, tmp_path):
    path = tmp_path / "pair.toml"
    path.write_text(to_toml(_team()), encoding="utf-8")
    imported = client.post("/api/mission/import",
                           json={"name": "pair.toml", "text": path.read_text()}).json()
    assert isinstance(imported["mission"]["vehicle"], list)
    assert "goal" not in imported["mission"]["vehicle"][1]
    got = _post(client, imported["mission"]).json()
    want = load_mission(path).solve()
    assert got["length"] == pytest.approx(want.length, rel=1e-9)


@pytest.mark.parametrize("fmt, files", [
    ("csv", ["pair-north.csv", "pair-east.csv"]),
    ("kml", ["pair.kml"]),
    ("geojson", ["pair.geojson"]),
    ("plan", ["pair-north.plan", "pair-east.plan"]),
])
def test_team_downloads_are_what_dubtour_plan_writes(client, tmp_path, fmt, files):
    doc = _team()
    doc["planner"]["objective"] = "makespan"  # both vehicles fly targets
    if fmt != "csv":
        doc["origin"] = {"lat": 47.18, "lon": 7.42}
        for v in doc["vehicle"]:
            v["altitude"] = "120 m"
    path = tmp_path / "pair.toml"
    path.write_text(to_toml(doc), encoding="utf-8")
    out = CliRunner().invoke(main, ["plan", str(path), "--out", str(tmp_path / "out"),
                                    "--format", fmt])
    assert out.exit_code == 0, out.output
    body = {"name": "pair", "mission": doc, "format": fmt}
    per_vehicle = len(files) > 1
    for k, name in enumerate(files):
        r = client.post("/api/mission/export", json={**body, **({"vehicle": k} if per_vehicle
                                                               else {})})
        assert r.status_code == 200, r.text
        assert f'filename="{name}"' in r.headers["content-disposition"]
        assert r.content == (tmp_path / "out" / name).read_bytes()


@pytest.mark.parametrize("extra, fmt, words", [
    ({}, "csv", "one file per vehicle: expected the vehicle's index (0 to 1), got null"),
    ({"vehicle": 2}, "csv", "expected the vehicle's index (0 to 1), got 2"),
    ({"vehicle": True}, "csv", "got true"),
    ({"vehicle": 0}, "toml", "only for a team's"),
])
def test_team_export_errors(client, extra, fmt, words):
    r = client.post("/api/mission/export",
                    json={"name": "pair", "mission": _team(), "format": fmt, **extra})
    assert r.status_code == 400 and r.json()["field"] == "vehicle"
    assert words in r.json()["error"]


def test_vehicle_is_refused_for_one_vehicle(client):
    r = client.post("/api/mission/export",
                    json={"mission": _single(), "format": "csv", "vehicle": 0})
    assert r.json()["field"] == "vehicle" and "only for a team's" in r.json()["error"]


# ---------------------------------------------------------------------------- footprints

def test_within_passes_inside_the_disk(client):
    doc = _single()
    doc["targets"][1]["within"] = "250 m"
    got = _post(client, doc).json()
    spec = parse_mission(doc)
    want = dubtour.solve_mission(spec.start, spec.goal, spec.targets, 150.0, samples=36)
    assert got["length"] == pytest.approx(want.length, rel=1e-9)
    row = got["targets"][1]
    assert row["within_m"] == 250.0
    gap = math.hypot(row["pass_x_m"] - 800.0, row["pass_y_m"] - 1200.0)
    assert gap <= 250.0 + 1e-6
    # the pass point is on the flight: some drawn point of the tour is that close to it
    pts = np.array([p for leg in got["legs"] for s in leg["segments"] for p in s["points"]])
    assert np.min(np.hypot(pts[:, 0] - row["pass_x_m"], pts[:, 1] - row["pass_y_m"])) < 30.0
    # a disk can only shorten the tour: the point target is the disk of radius 0
    point = _post(client, _single()).json()
    assert got["length"] <= point["length"] * (1 + 1e-9)


@pytest.mark.parametrize("change, field", [
    ({"within": "-5 m"}, "targets[1].within"),
    ({"within": "5"}, "targets[1].within"),
    ({"within": "30 m", "approach": "100 m"}, None),
])
def test_within_errors_are_the_readers(client, change, field):
    doc = _single()
    doc["targets"][1].update(change)
    got = _post(client, doc).json()
    want = _reader_error(copy.deepcopy(doc))
    assert got["field"] == want.field and got["error"] == str(want).removeprefix("sortie.toml: ")
    if field:
        assert got["field"] == field


def test_within_is_imported_and_written_back(client):
    doc = _single()
    doc["targets"][1]["within"] = "250 m"
    text = to_toml(doc)
    imported = client.post("/api/mission/import", json={"name": "d", "text": text}).json()
    assert imported["mission"]["targets"][1]["within"] == "250.0 m"
    assert imported["mission"]["planner"]["order"] == "given"


# ---------------------------------------------------------------------------- lat/lon

def test_start_and_goal_in_lat_lon(client):
    doc = _single()
    doc["origin"] = {"lat": 47.18, "lon": 7.42}
    doc["start"] = {"lat": 47.19, "lon": 7.43, "heading": "90 deg"}
    doc["goal"] = {"lat": 47.17, "lon": 7.41, "heading": "0 deg"}
    got = _post(client, doc).json()
    frame = LocalFrame(47.18, 7.42)
    for key, (lat, lon) in (("start", (47.19, 7.43)), ("goal", (47.17, 7.41))):
        x, y = frame.from_latlon(lat, lon)
        assert got[key][:2] == pytest.approx([float(x), float(y)], abs=1e-6)
        assert got[f"{key}_geo"] == pytest.approx({"lat": lat, "lon": lon}, abs=1e-9)
    assert got["start"][2] == pytest.approx(90 * DEG)
    bad = copy.deepcopy(doc)
    del bad["origin"]
    err = _post(client, bad).json()
    assert err["field"] == "start.lat" and "needs a geographic `origin`" in err["error"]


def test_answers_are_strict_json(client):
    got = _post(client, _team())
    json.loads(got.text, parse_constant=lambda c: pytest.fail(f"{c} in an answer"))


# ---------------------------------------------------------------------------- drawn legs

def test_drawn_points_are_on_the_flown_path():
    """Every drawn point of a batch of legs is the library's own state of its path at the
    arc length of that point; the turning circles are centred a radius off the path."""
    from dubtour.serve.wire import DRAFT_STEP, legs_geometry

    rng = np.random.default_rng(7)
    paths = [dubtour.shortest_path(rng.uniform(-5, 5, 3), rng.uniform(-5, 5, 3),
                                   float(rng.uniform(0.2, 2.0)), words)
             for words in ["all", "ccc", "csc", "LSL,RSR"] * 15]
    for step in (math.pi / 90, DRAFT_STEP):
        for path, drawn in zip(paths, legs_geometry(paths, step), strict=True):
            if path is None:
                assert drawn is None
                continue
            start = 0.0
            for seg, length in zip(drawn["segments"], path.segment_lengths, strict=True):
                pts = np.array(seg["points"])
                s = np.linspace(start, start + length, len(pts))
                assert np.allclose(pts, path.state_at(s)[:, :2], atol=1e-9)
                turn = length / path.radius
                if seg["type"] != "S":  # no two points more than a step of turn apart
                    assert turn / (len(pts) - 1) <= step + 1e-12 or len(pts) == 400
                start += length
            if path.word[0] != "S":  # the first turn's circle passes through the start
                c = drawn["circles"][0]
                gap = np.hypot(*(np.array(drawn["start"][:2]) - [c["x"], c["y"]]))
                assert gap == pytest.approx(c["radius"], abs=1e-9)
            want = [v for c in path.circles for v in (c.x, c.y, c.direction)]
            got = [v for c in drawn["circles"] for v in (c["x"], c["y"], c["direction"])]
            assert got == pytest.approx(want, abs=1e-9)


# ---------------------------------------------------------------------------- held headings

def _headings(answer) -> list[float]:
    out = [0.0] * len(answer["targets"])
    for row in answer["targets"]:
        out[row["index"]] = row["heading_rad"]
    return out


def test_held_headings_are_flown_and_the_rest_solved(client):
    doc = _single()
    full = _post(client, doc).json()
    hold = _headings(full)
    hold[1] = None  # "b" solved again, the others flown at the full answer's headings
    got = _post(client, doc, draft=True, hold=hold).json()
    flown = _headings(got)
    for i in (0, 2):
        assert flown[i] == pytest.approx(hold[i] % (2 * math.pi), abs=1e-12)
    assert [t["constraint"] for t in got["targets"]] == ["free", "free", "free", "fixed"]
    # the held headings are the optimum's, so the draft is the optimum to within the samples
    assert got["length"] == pytest.approx(full["length"], rel=1e-3)
    assert got["length"] >= full["length"] * (1 - 1e-9)
    # recomputed: the mission with those headings fixed, solved in full, is no longer
    spec = parse_mission(doc)
    fixed = [dubtour.Target(t.x, t.y, approach=t.approach, depart=t.depart, name=t.name,
                            heading=hold[i] if hold[i] is not None and t.heading is None
                            else t.heading) for i, t in enumerate(spec.targets)]
    want = dubtour.solve_mission(spec.start, spec.goal, fixed, 150.0, samples=36)
    assert want.length <= got["length"] * (1 + 1e-12)
    assert got["length"] <= want.length * 1.001


def test_a_held_heading_outside_a_window_is_not_held(client):
    doc = _single()
    doc["targets"][0]["window"] = ["0 deg", "40 deg"]
    got = _post(client, doc, draft=True, hold=[math.pi, None, None, 0.0]).json()
    h = _headings(got)
    assert 0.0 <= h[0] <= 40 * DEG + 1e-9  # the window wins
    assert h[3] == pytest.approx(math.pi)  # a fixed heading stays fixed


def test_hold_with_kept_routes(client):
    doc = _team()
    full = _post(client, doc).json()
    routes = [v["order"] for v in full["vehicles"]]
    got = _post(client, doc, draft=True, routes=routes, hold=_headings(full)).json()
    assert [v["order"] for v in got["vehicles"]] == routes
    assert got["length"] == pytest.approx(full["length"], rel=1e-6)


@pytest.mark.parametrize("hold, field, words", [
    ([0.0, 0.0, 0.0], "hold", "for each of the 4 targets"),
    ("north", "hold", "for each of the 4 targets"),
    ([0.0, "1", None, None], "hold[1]", "expected a number or null"),
    ([0.0, True, None, None], "hold[1]", "expected a number or null, got true"),
    ([0.0, 1e9, None, None], "hold[1]", "hold[1]"),
])
def test_bad_hold(client, hold, field, words):
    got = _post(client, _single(), draft=True, hold=hold).json()
    assert got["field"] == field and words in got["error"], got


def test_hold_only_with_a_draft(client):
    got = _post(client, _single(), hold=[None] * 4).json()
    assert got["field"] == "hold" and "only with draft" in got["error"]


def test_a_team_mission_given_on_the_command_line_is_offered(tmp_path):
    path = tmp_path / "pair.toml"
    path.write_text(to_toml(_team()), encoding="utf-8")
    with TestClient(create_app(load_mission(path))) as c:
        offered = c.get("/api/info").json()["mission"]
        assert offered["name"] == "pair"
        assert [v["name"] for v in offered["mission"]["vehicle"]] == ["north", "east"]
        got = c.post("/api/mission", json=offered).json()
    assert got["length"] == pytest.approx(load_mission(path).solve().length, rel=1e-9)


def test_a_team_vehicle_placed_in_lat_lon(client):
    doc = _team()
    doc["origin"] = {"lat": 47.18, "lon": 7.42}
    doc["vehicle"][1]["start"] = {"lat": 47.17, "lon": 7.45, "heading": "180 deg"}
    got = _post(client, doc).json()
    x, y = LocalFrame(47.18, 7.42).from_latlon(47.17, 7.45)
    east = got["vehicles"][1]
    assert east["start"][:2] == pytest.approx([float(x), float(y)], abs=1e-6)
    assert east["start_geo"] == pytest.approx({"lat": 47.17, "lon": 7.45}, abs=1e-9)
