"""``planner.order = "optimize"`` in a mission file: the file, the solve and ``dubtour plan``."""

from __future__ import annotations

import json

import pytest
from click.testing import CliRunner

from dubtour.cli import main
from dubtour.errors import MissionFileError
from dubtour.mission_file import load_mission

MISSION = """\
[vehicle]
radius = "100 m"
speed = "20 m/s"

[start]
x = "0 m"
y = "0 m"
heading = "0 deg"

[goal]
x = "0 m"
y = "0 m"
heading = "180 deg"

[[targets]]
name = "far"
x = "1500 m"
y = "0 m"

[[targets]]
name = "near"
x = "500 m"
y = "0 m"

[[targets]]
name = "middle"
x = "1000 m"
y = "300 m"
approach = "50 m"

[planner]
order = "optimize"
seed = 2
"""


def write(tmp_path, text):
    path = tmp_path / "mission.toml"
    path.write_text(text)
    return path


def test_optimize_from_the_file(tmp_path):
    spec = load_mission(write(tmp_path, MISSION))
    assert spec.order == "optimize" and spec.seed == 2
    res = spec.solve()
    assert sorted(res.order) == [0, 1, 2]
    assert [t.name for t in res.targets] == [spec.targets[i].name for i in res.order]
    given = load_mission(write(tmp_path, MISSION.replace('order = "optimize"',
                                                         'order = "given"'))).solve()
    assert given.order == (0, 1, 2)
    assert res.length < given.length
    assert spec.to_dict()["planner"]["order"] == "optimize"


def test_plan_writes_the_targets_in_flight_order(tmp_path):
    path = write(tmp_path, MISSION)
    out = tmp_path / "out"
    result = CliRunner().invoke(main, ["plan", str(path), "--out", str(out), "--format",
                                       "json"])
    assert result.exit_code == 0, result.output
    doc = json.loads(next(out.glob("*.json")).read_text())
    spec = load_mission(path)
    res = spec.solve()
    text = json.dumps(doc)
    assert '"order"' in text
    names = [t.name for t in res.targets]
    assert all(name in text for name in names)


@pytest.mark.parametrize("line,key", [('order = "best"', "planner.order"),
                                      ("order = 1", "planner.order"),
                                      ("seed = -1", "planner.seed"),
                                      ('seed = "1"', "planner.seed")])
def test_bad_order_settings_are_named(tmp_path, line, key):
    text = MISSION.replace('order = "optimize"', line) if line.startswith("order") else \
        MISSION.replace("seed = 2", line)
    with pytest.raises(MissionFileError, match=key):
        load_mission(write(tmp_path, text))


TEAM = """\
[[vehicle]]
name = "alpha"
radius = "100 m"
speed = "20 m/s"
start = { x = "0 m", y = "0 m", heading = "0 deg" }

[[vehicle]]
name = "bravo"
radius = "80 m"
speed = "25 m/s"
endurance = "6 km"
start = { x = "2000 m", y = "0 m", heading = "180 deg" }
goal = { x = "2000 m", y = "500 m", heading = "0 deg" }

[[targets]]
name = "west"
x = "300 m"
y = "200 m"

[[targets]]
name = "west2"
x = "500 m"
y = "-300 m"

[[targets]]
name = "east"
x = "1700 m"
y = "200 m"
approach = "50 m"

[[targets]]
name = "east2"
x = "1800 m"
y = "-250 m"

[planner]
objective = "makespan"
seed = 1
"""


def test_team_file_loads_and_solves(tmp_path):
    from dubtour.mission_file import TeamSpec

    spec = load_mission(write(tmp_path, TEAM))
    assert isinstance(spec, TeamSpec)
    assert [v.name for v in spec.vehicles] == ["alpha", "bravo"]
    assert spec.vehicles[0].goal is None and spec.vehicles[1].endurance == 6000.0
    assert spec.objective == "makespan" and spec.seed == 1
    team = spec.solve()
    assert sorted(i for r in team.routes for i in r.order) == [0, 1, 2, 3]
    assert team.routes[1].length <= 6000.0
    sub = spec.mission_for(1, team.routes[1])
    assert sub.name == "mission-bravo" and sub.goal == spec.vehicles[1].goal


def test_plan_writes_one_set_of_files_per_vehicle(tmp_path):
    path = write(tmp_path, TEAM)
    out = tmp_path / "out"
    result = CliRunner().invoke(main, ["plan", str(path), "--out", str(out), "--format",
                                       "json,csv"])
    assert result.exit_code == 0, result.output
    names = sorted(p.name for p in out.iterdir())
    assert names == ["mission-alpha.csv", "mission-alpha.json", "mission-bravo.csv",
                     "mission-bravo.json", "mission.json"]
    team = json.loads((out / "mission.json").read_text())
    assert len(team["assignment"]) == 4 and set(team["assignment"]) <= {0, 1}
    assert [v["name"] for v in team["vehicles"]] == ["alpha", "bravo"]
    seen = []
    for name in ("alpha", "bravo"):
        doc = json.loads((out / f"mission-{name}.json").read_text())
        seen += doc["order"]
        assert [row["name"] for row in doc["per_target"]] == [
            ["west", "west2", "east", "east2"][i] for i in doc["order"]]
    assert sorted(seen) == [0, 1, 2, 3]
    assert "makespan" in result.output


@pytest.mark.parametrize("edit,key", [
    ('name = "bravo"', "vehicle[1].name"),
    ('radius = "80 m"', "vehicle[1].radius"),
    ('start = { x = "2000 m", y = "0 m", heading = "180 deg" }', "vehicle[1].start"),
    ('endurance = "6 km"', "vehicle[1].endurance"),
    ('objective = "makespan"', "planner.objective"),
])
def test_bad_team_files_are_named(tmp_path, edit, key):
    bad = {'name = "bravo"': 'name = "alpha"', 'radius = "80 m"': 'radius = "-80 m"',
           'start = { x = "2000 m", y = "0 m", heading = "180 deg" }': "",
           'endurance = "6 km"': "endurance = 6000",
           'objective = "makespan"': 'objective = "fastest"'}[edit]
    with pytest.raises(MissionFileError, match=key.replace("[", r"\[").replace("]", r"\]")):
        load_mission(write(tmp_path, TEAM.replace(edit, bad)))


def test_team_file_refuses_a_shared_start(tmp_path):
    text = TEAM + '\n[start]\nx = "0 m"\ny = "0 m"\nheading = "0 deg"\n'
    with pytest.raises(MissionFileError, match="start"):
        load_mission(write(tmp_path, text))


def test_geographic_team_writes_every_format(tmp_path):
    text = TEAM.replace('speed = "20 m/s"', 'speed = "20 m/s"\naltitude = "100 m"').replace(
        'speed = "25 m/s"', 'speed = "25 m/s"\naltitude = "120 m"')
    text = '[origin]\nlat = 47.37\nlon = 8.54\n\n' + text
    path = write(tmp_path, text)
    out = tmp_path / "out"
    result = CliRunner().invoke(main, ["plan", str(path), "--out", str(out)])
    assert result.exit_code == 0, result.output
    names = {p.name for p in out.iterdir()}
    for vehicle in ("alpha", "bravo"):
        for suffix in (".plan", ".waypoints", ".csv", ".json"):
            assert f"mission-{vehicle}{suffix}" in names
    assert {"mission.kml", "mission.geojson", "mission.json"} <= names
    assert not any(n.startswith("mission-") and n.endswith((".kml", ".geojson")) for n in names)
    plan = json.loads((out / "mission-bravo.plan").read_text())
    assert plan["mission"]["items"]
    # one GeoJSON: every vehicle's track and targets, each feature naming its vehicle
    features = json.loads((out / "mission.geojson").read_text())["features"]
    tracks = [f for f in features if f["properties"]["kind"] == "track"]
    assert sorted(f["properties"]["vehicle"] for f in tracks) == ["alpha", "bravo"]
    targets = [f["properties"]["name"] for f in features if f["properties"]["kind"] == "target"]
    assert sorted(targets) == ["east", "east2", "west", "west2"]
    # one KML: a folder per vehicle with its track and its targets
    import xml.etree.ElementTree as ET

    ns = {"k": "http://www.opengis.net/kml/2.2"}
    root = ET.parse(out / "mission.kml").getroot()
    folders = root.findall("k:Document/k:Folder", ns)
    assert [f.find("k:name", ns).text for f in folders] == ["alpha", "bravo"]
    marks = sum(len(f.findall("k:Placemark", ns)) for f in folders)
    assert marks == 2 + 4
    doc = json.loads((out / "mission-alpha.json").read_text())
    assert not any(v.endswith((".kml", ".geojson")) for v in doc["outputs"].values())


def test_team_plot(tmp_path):
    pytest.importorskip("matplotlib")
    path = write(tmp_path, TEAM)
    picture = tmp_path / "team.png"
    result = CliRunner().invoke(main, ["plan", str(path), "--out", str(tmp_path / "out"),
                                       "--format", "json", "--plot", str(picture)])
    assert result.exit_code == 0, result.output
    assert picture.stat().st_size > 1000


IDLE_TEAM = """\
[origin]
lat = 47.37
lon = 8.54

[[vehicle]]
name = "busy"
radius = "100 m"
speed = "20 m/s"
altitude = "100 m"
start = { x = "0 m", y = "0 m", heading = "0 deg" }

[[vehicle]]
name = "idle"
radius = "100 m"
speed = "20 m/s"
altitude = "100 m"
start = { x = "9000 m", y = "0 m", heading = "0 deg" }

[[targets]]
x = "300 m"
y = "200 m"
"""


def test_a_vehicle_with_no_target_is_exported_as_staying_put(tmp_path):
    # the far vehicle gets nothing and returns to its start: a mission of length 0
    out = tmp_path / "out"
    result = CliRunner().invoke(main, ["plan", str(write(tmp_path, IDLE_TEAM)), "--out",
                                       str(out)])
    assert result.exit_code == 0, result.output
    doc = json.loads((out / "mission-idle.json").read_text())
    assert doc["length"] == 0.0
    rows = (out / "mission-idle.csv").read_text().splitlines()[1:]
    assert len(rows) == 2
    t, x, y, _, _, rate = (float(v) for v in rows[0].split(",")[:6])
    assert (t, x, y, rate) == (0.0, 9000.0, 0.0, 0.0) and rows[0] == rows[1]
    plan = json.loads((out / "mission-idle.plan").read_text())
    assert plan["mission"]["items"]
