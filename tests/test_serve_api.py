"""The planner page's JSON API (``dubtour serve``): every endpoint with good and bad input.

Answers must be the library's (lengths equal ``solve_tour``'s, downloads equal what
``dubtour plan`` writes), errors the library's messages with their field, oversized bodies
refused, and no file written.
"""

from __future__ import annotations

import csv
import io
import json
import math
import os
import xml.etree.ElementTree as ET
from pathlib import Path

import numpy as np
import pytest

starlette = pytest.importorskip("starlette", reason="pip install 'dubtour[serve]'")
from click.testing import CliRunner  # noqa: E402
from starlette.testclient import TestClient  # noqa: E402

import dubtour  # noqa: E402
from dubtour.cli import main  # noqa: E402
from dubtour.errors import DubtourError  # noqa: E402
from dubtour.mission_file import load_mission, parse_mission  # noqa: E402
from dubtour.serve import app as serve_app  # noqa: E402
from dubtour.serve.app import MAX_BODY, create_app  # noqa: E402

EXAMPLES = Path(__file__).resolve().parents[1] / "examples"
PAPER = {"start": [0, 0, math.pi / 2], "goal": [0, -1, -math.pi / 2], "target": [0.5, -0.5],
         "radius": 1.0, "approach": 1.0, "depart": -0.5, "words": "ccc"}


@pytest.fixture(scope="module")
def client():
    with TestClient(create_app()) as c:
        yield c


def _library_error(fn, *args, **kwargs) -> DubtourError:
    with pytest.raises(DubtourError) as info:
        fn(*args, **kwargs)
    return info.value


def _solve(doc: dict) -> dubtour.TourResult:
    return dubtour.solve_tour(doc["start"], doc["goal"], doc["target"], doc["radius"],
                              approach=doc.get("approach", 0.0), depart=doc.get("depart", 0.0),
                              words=doc.get("words", "all"))


# ---------------------------------------------------------------------------- page and info

def test_index_and_static_files(client):
    r = client.get("/")
    assert r.status_code == 200 and "text/html" in r.headers["content-type"]
    assert "script-src 'self'" in r.headers["content-security-policy"]
    for src in ("/static/js/main.js", "/static/app.css"):
        assert client.get(src).status_code == 200, src
    assert client.get("/static/../app.py").status_code == 404
    assert client.get("/nothing").status_code == 404


def test_info_without_and_with_a_mission(client):
    info = client.get("/api/info").json()
    assert info["words"] == list(dubtour.WORDS) and info["mission"] is None
    assert info["limits"]["body_bytes"] == 2**20
    spec = load_mission(EXAMPLES / "multi-target.toml")
    with TestClient(create_app(spec)) as c:
        got = c.get("/api/info").json()["mission"]
    assert got["name"] == "multi-target"
    again = parse_mission(got["mission"])
    assert again.vehicle.radius == spec.vehicle.radius
    for a, b in zip(again.targets, spec.targets, strict=True):
        assert (a.name, a.x, a.y, a.approach, a.depart) == (b.name, b.x, b.y, b.approach, b.depart)
        assert (a.heading is None) == (b.heading is None)
        assert (a.window is None) == (b.window is None)
        if a.heading is not None:
            assert a.heading == pytest.approx(b.heading, abs=1e-12)
        if a.window is not None:
            assert np.allclose(a.window, b.window, atol=1e-12)


# ------------------------------------------------------------------------------------ tour

def test_tour_is_the_library_answer(client):
    r = client.post("/api/tour", json=PAPER)
    assert r.status_code == 200
    got = r.json()
    want = _solve(PAPER)
    assert got["length"] == want.length and got["heading"] == want.heading
    assert got["legs"]["inbound"]["word"] == want.inbound.word
    assert got["legs"]["outbound"]["word"] == want.outbound.word
    assert got["optimum"] == want.optimum == "breakpoint"
    assert [b["alpha"] for b in got["breakpoints"]] == [b.alpha for b in want.breakpoints]
    assert {b["kind"] for b in got["breakpoints"]} <= {"word-change", "wrap", "appear",
                                                       "disappear"}
    alpha = np.array(got["curve"]["alpha"])
    length = np.array([np.inf if v is None else v for v in got["curve"]["length"]])
    assert len(alpha) == 721 and alpha[0] == 0 and alpha[-1] == pytest.approx(2 * np.pi)
    assert np.array_equal(length, want.problem.length(alpha))
    assert length.min() >= want.length - 1e-9
    # the drawn legs: points on the path, from the start to the constraint segment's entry
    inbound = got["legs"]["inbound"]
    assert inbound["segments"][0]["points"][0] == pytest.approx(PAPER["start"][:2], abs=1e-12)
    assert inbound["segments"][-1]["points"][-1] == pytest.approx(got["entry"][:2], abs=1e-9)
    assert len(inbound["circles"]) == sum(c != "S" for c in inbound["word"])


def test_tour_at_a_chosen_heading(client):
    r = client.post("/api/tour", json={**PAPER, "alpha": 1.0, "samples": 64}).json()
    p = _solve(PAPER).problem
    assert r["at"]["alpha"] == 1.0 and r["at"]["length"] == pytest.approx(p.length(1.0),
                                                                          abs=1e-12)
    assert len(r["curve"]["alpha"]) == 65
    inbound, _ = p.legs(1.0)
    assert r["at"]["legs"]["inbound"]["word"] == inbound.word
    # a heading where no CCC word joins: the answer says so instead of failing
    doc = {"start": [0, 0, 0], "goal": [6, 0, 0], "target": [3, 0], "radius": 1.0,
           "words": "LRL"}
    tour = _solve(doc)
    bad = [a for a in np.linspace(0, 2 * np.pi, 73) if not np.isfinite(tour.problem.length(a))]
    assert bad
    got = client.post("/api/tour", json={**doc, "alpha": float(bad[0])}).json()
    assert got["at"]["length"] is None and "no tour" in got["at"]["error"]
    assert None in got["curve"]["length"]  # the curve has gaps where no word exists


@pytest.mark.parametrize("change, field", [
    ({"radius": -1}, "radius"),
    ({"radius": "abc"}, "radius"),
    ({"radius": 0}, "radius"),
    ({"start": [0, 0]}, "start"),
    ({"goal": [0, "x", 0]}, "goal"),
    ({"start": [0, 0, 1e9]}, "start.heading"),
    ({"target": [1, 2, 3]}, "target"),
    ({"words": "XYZ"}, "words"),
    ({"words": ["LSL", "QQQ"]}, "words"),
    ({"approach": -2.0, "depart": 0.5}, "approach + depart"),
    ({"approach": "far"}, "approach"),
    ({"start": [0, 0, 0], "goal": [1e200, 0, 0]}, "start, goal, target, approach, depart"),
])
def test_tour_errors_are_the_library_messages(client, change, field):
    doc = {**PAPER, **change}
    r = client.post("/api/tour", json=doc)
    assert r.status_code == 400
    got = r.json()
    want = _library_error(_solve, doc)
    assert got["field"] == want.field == field
    assert got["error"] == str(want)
    assert got["reason"] == want.reason


@pytest.mark.parametrize("change, field, words", [
    ({"radius": True}, "radius", "expected a number, got true"),
    ({"radius": None}, "radius", "expected a number, got null"),
    ({"radius": {"value": 1}}, "radius", "got an object"),
    ({"start": [0, 0, False]}, "start", "got false"),
    ({"approach": None}, "approach", "got null"),
    ({"words": 3}, "words", "family name or a list"),
    ({"alpha": "north"}, "alpha", "alpha"),
    ({"alpha": True}, "alpha", "got true"),
    ({"samples": 3}, "samples", "samples"),
    ({"samples": 10**6}, "samples", "samples"),
    ({"colour": "red"}, "colour", "unknown field; expected one of start, goal"),
])
def test_tour_refuses_what_json_adds(client, change, field, words):
    got = client.post("/api/tour", json={**PAPER, **change}).json()
    assert got["field"] == field and words in got["error"], got


def test_tour_missing_fields(client):
    for key in ("start", "goal", "target", "radius"):
        doc = {k: v for k, v in PAPER.items() if k != key}
        got = client.post("/api/tour", json=doc).json()
        assert (got["field"], got["error"]) == (key, f"{key}: missing")


# ------------------------------------------------------------------------------- the body

def test_an_oversized_body_is_refused(client):
    big = {**PAPER, "pad": "x" * MAX_BODY}
    r = client.post("/api/tour", json=big)
    assert r.status_code == 413 and r.json()["field"] == "body"
    assert "1 MiB" in r.json()["error"]

    def chunks():  # no Content-Length: counted as it arrives
        for _ in range(20):
            yield b" " * 2**16
        yield json.dumps(PAPER).encode()

    r = client.post("/api/tour", content=chunks(), headers={"content-type": "application/json"})
    assert r.status_code == 413
    # just under the limit is read (and then refused for its unknown field, not its size)
    pad = MAX_BODY - len(json.dumps({**PAPER, "pad": ""})) - 8
    r = client.post("/api/tour", json={**PAPER, "pad": "x" * pad})
    assert r.status_code == 400 and r.json()["field"] == "pad"


@pytest.mark.parametrize("body, ctype, status", [
    (b"{not json", "application/json", 400),
    (b"[1, 2]", "application/json", 400),
    (b'{"radius": NaN}', "application/json", 400),
    (b'{"radius": Infinity}', "application/json", 400),
    (b"\xff\xfe", "application/json", 400),
    (json.dumps(PAPER).encode(), "text/plain", 415),
    (json.dumps(PAPER).encode(), "", 415),
])
def test_bodies_that_are_not_a_json_object(client, body, ctype, status):
    headers = {"content-type": ctype} if ctype else {}
    r = client.post("/api/tour", content=body, headers=headers)
    assert r.status_code == status and r.json()["field"] == "body"


def test_deep_nesting_is_refused_not_crashed_on(client):
    deep = b"[" * 200_000 + b"]" * 200_000
    r = client.post("/api/tour", content=deep[:MAX_BODY], headers={"content-type":
                                                                  "application/json"})
    assert r.status_code == 400 and r.json()["field"] == "body"
    text = "a = " + "[" * 100_000 + "]" * 100_000
    r = client.post("/api/mission/import", json={"name": "deep.toml", "text": text})
    assert r.status_code == 400 and "nested too deeply" in r.json()["error"]


def test_get_on_a_post_endpoint(client):
    for path in ("/api/tour", "/api/mission", "/api/mission/import", "/api/mission/export"):
        assert client.get(path).status_code == 405


def test_host_header_is_checked_when_asked():
    app = create_app(hosts={"127.0.0.1", "localhost", "::1"})
    with TestClient(app, base_url="http://127.0.0.1:8000") as ok:
        assert ok.get("/api/info").status_code == 200
    with TestClient(app, base_url="http://[::1]:8000") as ok:
        assert ok.get("/api/info").status_code == 200
    with TestClient(app, base_url="http://rebound.example:8000") as bad:
        r = bad.get("/api/info")
        assert r.status_code == 400 and r.json()["field"] == "Host"


# --------------------------------------------------------------------------------- mission

def _imported(client, name: str) -> dict:
    text = (EXAMPLES / name).read_text(encoding="utf-8")
    r = client.post("/api/mission/import", json={"name": name, "text": text})
    assert r.status_code == 200, r.text
    got = r.json()
    assert got["warnings"] == []
    return {"name": got["name"], "mission": got["mission"]}


def test_import_then_solve_a_mission(client):
    doc = _imported(client, "multi-target.toml")
    assert doc["name"] == "multi-target"
    r = client.post("/api/mission", json=doc)
    assert r.status_code == 200, r.text
    got = r.json()
    want = load_mission(EXAMPLES / "multi-target.toml").solve()
    assert got["length"] == pytest.approx(want.length, rel=1e-9)
    assert [t["name"] for t in got["targets"]] == [t.name for t in want.targets]
    pieces = got["pieces"]
    assert len(pieces) == 2 * len(want.targets) + 1
    assert sum(p["length"] for p in pieces) == pytest.approx(got["length"], rel=1e-12)
    assert [p["word"] for p in pieces[::2]] == [leg.word for leg in want.legs]
    assert all(p["time"] == pytest.approx(p["length"] / 20.0) for p in pieces)
    assert got["duration"] == pytest.approx(got["length"] / 20.0)
    assert got["formats"]["csv"] == [] and got["formats"]["plan"]  # no origin: no .plan
    assert len(got["legs"]) == len(want.legs) and got["origin"] is None


def test_a_draft_while_dragging(client):
    doc = _imported(client, "multi-target.toml")
    full = client.post("/api/mission", json=doc).json()
    draft = client.post("/api/mission", json={**doc, "draft": True}).json()
    assert draft["draft"] is True and full["draft"] is False
    assert full["length"] <= draft["length"] * (1 + 1e-12)  # a draft is never better
    assert draft["length"] <= full["length"] * 1.05
    got = client.post("/api/mission", json={**doc, "draft": "yes"}).json()
    assert got["field"] == "draft" and "expected True or False" in got["error"]


def test_a_geographic_mission_has_lat_lon(client):
    got = client.post("/api/mission", json=_imported(client, "geographic.toml")).json()
    assert got["origin"]["lat"] == pytest.approx(47.1816)
    assert got["targets"][0]["lat"] == pytest.approx(47.1995, abs=1e-9)
    assert all(v == [] for v in got["formats"].values())


def _mission(**change) -> dict:
    doc = {"vehicle": {"radius": "150 m", "speed": "20 m/s"},
           "start": {"x": "0 m", "y": "0 m", "heading": "90 deg"},
           "goal": {"x": "0 m", "y": "-300 m", "heading": "-90 deg"},
           "targets": [{"name": "a", "x": "800 m", "y": "1200 m"},
                       {"name": "b", "x": "2000 m", "y": "1600 m", "approach": "300 m"}]}
    for path, value in change.items():
        keys = path.split(".")
        node = doc
        for k in keys[:-1]:
            node = node[int(k)] if isinstance(node, list) else node[k]
        node[keys[-1]] = value
    return doc


@pytest.mark.parametrize("change, field", [
    ({"targets.1.approach": "300"}, "targets[1].approach"),
    ({"targets.1.approach": "300 parsecs"}, "targets[1].approach"),
    ({"targets.0.depart": "-5 m"}, "targets[0].approach"),
    ({"vehicle.radius": "-1 m"}, "vehicle.radius"),
    ({"vehicle.speed": "1e9 m/s"}, "vehicle.speed"),
    ({"start.heading": "north"}, "start.heading"),
    ({"targets.1.name": "a"}, "targets[1].name"),
    ({"targets.0.colour": "red"}, "targets[0].colour"),
    ({"targets.0.window": ["10 deg", "10 deg"]}, "targets[0].window"),
    ({"planner": {"words": "XYZ"}}, "planner.words"),
    ({"planner": {"samples": 2}}, "planner.samples"),
    ({"targets": []}, "targets"),
])
def test_mission_errors_are_the_readers_messages(client, change, field):
    doc = _mission(**change)
    r = client.post("/api/mission", json={"name": "sortie", "mission": doc})
    assert r.status_code == 400
    got = r.json()
    want = _library_error(parse_mission, doc, "sortie.toml")
    assert got["field"] == want.field == field
    assert got["error"] == str(want).removeprefix("sortie.toml: ")
    assert not got["error"].startswith("sortie.toml")


@pytest.mark.parametrize("change, field, words", [
    ({"targets.0.x": None}, "targets[0].x", "got null"),
    ({"planner": {"samples": 2048}}, "planner.samples", "at most 360 on the page"),
    ({"targets": [{"x": f"{i} km", "y": "1 km"} for i in range(201)]}, "targets",
     "at most 200"),
    ({"planner": {"words": "csc", "samples": 360}}, None, ""),
])
def test_mission_limits_of_the_page(client, change, field, words):
    r = client.post("/api/mission", json={"mission": _mission(**change)})
    if field is None:  # a feasible CCC-only mission: solved
        assert r.status_code == 200, r.text
        return
    got = r.json()
    assert r.status_code == 400 and got["field"] == field and words in got["error"], got


def test_mission_body_shape(client):
    for body, field in [({}, "mission"), ({"mission": [1]}, "mission"),
                        ({"mission": _mission(), "extra": 1}, "extra"),
                        ({"mission": _mission(), "name": 5}, "name")]:
        got = client.post("/api/mission", json=body).json()
        assert got["field"] == field, got


def test_import_errors(client):
    r = client.post("/api/mission/import", json={"name": "bad.toml", "text": "[vehicle\n"})
    got = r.json()
    assert r.status_code == 400 and got["error"].startswith("line 1, column")
    assert "invalid TOML" in got["error"]
    got = client.post("/api/mission/import", json={"name": "x.toml", "text": 42}).json()
    assert got["field"] == "text"
    text = (EXAMPLES / "multi-target.toml").read_text().replace('"300 m"', '"300 yards"', 1)
    got = client.post("/api/mission/import", json={"name": "m.toml", "text": text}).json()
    assert got["field"] == "targets[1].approach" and "yards" in got["error"]
    # a path in the name does not reach the file system: only its stem names the mission
    got = client.post("/api/mission/import", json={
        "name": "../../etc/passwd", "text": (EXAMPLES / "paper-d.toml").read_text()}).json()
    assert got["name"] == "passwd"


# --------------------------------------------------------------------------------- exports

@pytest.mark.parametrize("example, fmt", [("geographic.toml", "plan"),
                                          ("geographic.toml", "wpl"),
                                          ("geographic.toml", "kml"),
                                          ("geographic.toml", "geojson"),
                                          ("geographic.toml", "csv"),
                                          ("multi-target.toml", "csv")])
def test_downloads_are_what_dubtour_plan_writes(client, tmp_path, example, fmt):
    doc = _imported(client, example)
    r = client.post("/api/mission/export", json={**doc, "format": fmt, "spacing": "25 m"})
    assert r.status_code == 200, r.text
    suffix = serve_app.EXPORTS[fmt][0]
    stem = Path(example).stem
    assert r.headers["content-disposition"] == \
        f'attachment; filename="{stem}{suffix}"; filename*=UTF-8\'\'{stem}{suffix}'
    # the page's mission (re-read from the import) planned by the command line
    mission = tmp_path / f"{stem}.toml"
    mission.write_text(serve_app.to_toml(doc["mission"]), encoding="utf-8")
    out = CliRunner().invoke(main, ["plan", str(mission), "--out", str(tmp_path / "out"),
                                    "--format", fmt])
    assert out.exit_code == 0, out.output
    want = (tmp_path / "out" / f"{stem}{suffix}").read_bytes()
    assert r.content == want
    text = r.content.decode()
    if fmt == "plan":
        items = json.loads(text)["mission"]["items"]
        assert items and all(i["command"] == 16 for i in items)
    elif fmt == "wpl":
        mavwp = pytest.importorskip("pymavlink.mavwp")
        path = tmp_path / "read.waypoints"
        path.write_bytes(r.content)
        assert mavwp.MAVWPLoader().load(str(path)) == len(text.splitlines()) - 1
    elif fmt == "kml":
        assert ET.fromstring(r.content).tag.endswith("kml")
    elif fmt == "geojson":
        assert json.loads(text)["type"] == "FeatureCollection"
    else:
        rows = list(csv.DictReader(io.StringIO(text)))
        assert rows and "x_m" in rows[0]


def test_toml_download_reads_back(client, tmp_path):
    doc = _imported(client, "geographic.toml")
    r = client.post("/api/mission/export", json={**doc, "format": "toml"})
    assert r.status_code == 200 and r.headers["content-type"].startswith("application/toml")
    path = tmp_path / "back.toml"
    path.write_bytes(r.content)
    back, orig = load_mission(path), load_mission(EXAMPLES / "geographic.toml")
    assert back.vehicle.radius == pytest.approx(orig.vehicle.radius, rel=1e-15)
    assert back.origin.lat0 == orig.origin.lat0 and back.origin_alt == orig.origin_alt
    for a, b in zip(back.targets, orig.targets, strict=True):
        assert a.name == b.name and (a.x, a.y) == pytest.approx((b.x, b.y), abs=1e-9)
    assert back.solve().length == pytest.approx(orig.solve().length, rel=1e-9)


@pytest.mark.parametrize("name, header", [
    ("東京.toml", "attachment; filename=\"__.toml\"; filename*=UTF-8''%E6%9D%B1%E4%BA%AC.toml"),
    ("Büren", "attachment; filename=\"B_ren.toml\"; filename*=UTF-8''B%C3%BCren.toml"),
    ('a"b;c', "attachment; filename=\"a_b_c.toml\"; filename*=UTF-8''a_b_c.toml"),
])
def test_download_names_beyond_ascii(client, name, header):
    r = client.post("/api/mission/export", json={"name": name, "mission": _mission(),
                                                 "format": "toml"})
    assert r.status_code == 200 and r.headers["content-disposition"] == header


def test_a_name_with_quotes_and_unicode_survives_toml(client, tmp_path):
    doc = _mission(**{"targets.0.name": 'Büren "an der" Aare\\'})
    r = client.post("/api/mission/export", json={"mission": doc, "format": "toml"})
    path = tmp_path / "n.toml"
    path.write_bytes(r.content)
    assert load_mission(path).targets[0].name == 'Büren "an der" Aare\\'


@pytest.mark.parametrize("body, field, words", [
    ({"format": "plan"}, "origin", "origin"),
    ({"format": "shp"}, "format", "expected one of toml, plan"),
    ({"format": "csv", "spacing": "25"}, "spacing", "no unit"),
    ({"format": "csv", "spacing": "0 m"}, "spacing", "positive"),
    ({"format": "csv", "spacing": "1e-6 m"}, "spacing", "stations"),
])
def test_export_errors(client, body, field, words):
    doc = _imported(client, "multi-target.toml")
    r = client.post("/api/mission/export", json={**doc, **body})
    got = r.json()
    assert r.status_code == 400 and got["field"] == field and words in got["error"], got


def test_no_request_writes_a_file(tmp_path, monkeypatch):
    monkeypatch.chdir(tmp_path)
    before = set(os.listdir(tmp_path))
    with TestClient(create_app()) as c:
        doc = _imported(c, "geographic.toml")
        c.post("/api/mission", json=doc)
        for fmt in serve_app.EXPORTS:
            assert c.post("/api/mission/export", json={**doc, "format": fmt}).status_code == 200
        c.post("/api/tour", json=PAPER)
    assert set(os.listdir(tmp_path)) == before


def test_the_team_survey_example_imports_and_solves_as_dubtour_plan(client):
    doc = _imported(client, "survey-team.toml")
    r = client.post("/api/mission", json=doc)
    assert r.status_code == 200, r.text
    got = r.json()
    want = load_mission(EXAMPLES / "survey-team.toml").solve()
    assert got["team"] and got["objective"] == "makespan"
    assert got["length"] == pytest.approx(want.length, rel=1e-9)
    assert got["makespan"] == pytest.approx(want.makespan, rel=1e-9)
    assert [v["order"] for v in got["vehicles"]] == [list(rt.order) for rt in want.routes]
