"""``dubtour plan``: every example runs, every file is read back by an independent reader.

Readers: json, pymavlink's MAVWPLoader for .waypoints, xml.etree for KML, json for GeoJSON,
csv. Positions are checked against pyproj's geodesic solver directly (the local frame is an
azimuthal equidistant one: distance and azimuth from the origin are exact), and the first and
last waypoints against the latitude/longitude written in the mission file.
"""

import csv
import json
import math
import sys
import xml.etree.ElementTree as ET
from pathlib import Path

import numpy as np
import pytest

pyproj = pytest.importorskip("pyproj")
from click.testing import CliRunner  # noqa: E402

from dubtour.cli import main  # noqa: E402
from dubtour.mission_file import load_mission  # noqa: E402
from dubtour.tour import solve_tour  # noqa: E402

if sys.version_info >= (3, 11):
    import tomllib
else:  # pragma: no cover
    import tomli as tomllib

ROOT = Path(__file__).resolve().parents[1]
EXAMPLES = ROOT / "examples"
GEOGRAPHIC = EXAMPLES / "geographic.toml"
MULTI = EXAMPLES / "multi-target.toml"
KML = "{http://www.opengis.net/kml/2.2}"
GEOD = pyproj.Geod(ellps="WGS84")
SPACING = 25.0


def run(*args):
    result = CliRunner().invoke(main, ["plan", *map(str, args)])
    if result.exception is not None and not isinstance(result.exception, SystemExit):
        raise result.exception
    return result


def raw(path):
    with open(path, "rb") as f:
        return tomllib.load(f)


def expected(path, spacing=SPACING):
    """The plan the command should have written: the mission solved here, sampled in time."""
    spec = load_mission(path)
    result = spec.solve()
    return spec, result, result.timed(spec.vehicle.speed, spacing)


def geodesic_local(lat0, lon0, lat, lon):
    lat, lon = np.asarray(lat, float), np.asarray(lon, float)
    az, _, d = GEOD.inv(np.full(lat.shape, lon0), np.full(lat.shape, lat0), lon, lat)
    return d * np.sin(np.radians(az)), d * np.cos(np.radians(az))


@pytest.fixture(scope="module")
def geographic(tmp_path_factory):
    out = tmp_path_factory.mktemp("geographic")
    result = run(GEOGRAPHIC, "--out", out, "--plot", out / "mission.png")
    assert result.exit_code == 0, result.output
    spec, solved, timed = expected(GEOGRAPHIC)
    return out, result, spec, solved, timed, raw(GEOGRAPHIC)


def test_geographic_writes_every_format(geographic):
    out, result, *_ = geographic
    names = sorted(p.name for p in out.iterdir())
    assert names == sorted(["geographic.plan", "geographic.waypoints", "geographic.kml",
                            "geographic.geojson", "geographic.csv", "geographic.json",
                            "mission.png"])
    assert (out / "mission.png").read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
    assert "not written" not in result.output


def test_summary(geographic):
    _, result, spec, solved, _, doc = geographic
    text = result.output
    assert f"length {solved.length:.3f} m" in text
    assert f"time {solved.length / spec.vehicle.speed:.1f} s" in text
    for target in doc["targets"]:
        assert target["name"] in text
    # Start course as the file gives it (true north), and the math heading beside it.
    assert "course 68.00 deg" in text


def test_json_output(geographic):
    out, _, spec, solved, timed, doc = geographic
    data = json.loads((out / "geographic.json").read_text())
    assert data["length"] == pytest.approx(solved.length, rel=1e-12)
    assert data["legs_length"] == pytest.approx(solved.legs_length, rel=1e-12)
    assert len(data["headings"]) == len(data["headings_deg"]) == len(data["courses_deg"]) == 5
    assert np.allclose(data["headings"], solved.headings, atol=1e-12)
    assert len(data["legs"]) == 6
    assert data["duration"] == pytest.approx(solved.length / spec.vehicle.speed, rel=1e-12)
    assert data["waypoints"] == {"spacing_m": SPACING, "count": len(timed["t"])}
    m = data["mission"]
    assert m["vehicle"]["speed_m_s"] == 22.0 and m["vehicle"]["altitude_m"] == 150.0
    assert m["vehicle"]["radius_m"] == pytest.approx(22.0**2 / (9.80665 * math.tan(math.pi / 6)))
    assert m["origin"] == {"lat": doc["origin"]["lat"], "lon": doc["origin"]["lon"],
                           "alt_m": 430.0}
    for got, given in zip(m["targets"], doc["targets"], strict=True):
        assert got["name"] == given["name"]
        assert got["lat"] == pytest.approx(given["lat"], abs=1e-9)
        assert got["lon"] == pytest.approx(given["lon"], abs=1e-9)
    assert m["start"]["course_deg"] == pytest.approx(68.0, abs=1e-6)
    fixed = [t for t in doc["targets"] if "course" in t]
    k = doc["targets"].index(fixed[0])
    assert data["courses_deg"][k] == pytest.approx(250.0, abs=1e-6)
    assert [row["name"] for row in data["per_target"]] == [t["name"] for t in doc["targets"]]


def test_plan_file(geographic):
    out, _, spec, _, timed, doc = geographic
    plan = json.loads((out / "geographic.plan").read_text())
    assert plan["fileType"] == "Plan"
    mission = plan["mission"]
    assert mission["vehicleType"] == 1 and mission["cruiseSpeed"] == 22.0
    assert mission["plannedHomePosition"] == [doc["origin"]["lat"], doc["origin"]["lon"], 430.0]
    items = mission["items"]
    assert len(items) == len(timed["t"])
    assert [item["doJumpId"] for item in items] == list(range(1, len(items) + 1))
    lat = np.array([item["params"][4] for item in items])
    lon = np.array([item["params"][5] for item in items])
    assert all(item["params"][6] == 150.0 and item["Altitude"] == 150.0 for item in items)
    x, y = geodesic_local(doc["origin"]["lat"], doc["origin"]["lon"], lat, lon)
    assert np.max(np.hypot(x - timed["x"], y - timed["y"])) < 1e-3
    # First and last waypoints sit on the start and goal as the mission file gives them.
    assert abs(lat[0] - doc["start"]["lat"]) < 1e-6 and abs(lon[0] - doc["start"]["lon"]) < 1e-6
    assert abs(lat[-1] - doc["goal"]["lat"]) < 1e-6 and abs(lon[-1] - doc["goal"]["lon"]) < 1e-6


def test_waypoints_file_with_pymavlink(geographic):
    mavwp = pytest.importorskip("pymavlink.mavwp")
    out, _, _, _, timed, doc = geographic
    loader = mavwp.MAVWPLoader()
    n = loader.load(str(out / "geographic.waypoints"))
    assert n == loader.count() == len(timed["t"]) + 1  # home, then one item per waypoint
    home = loader.wp(0)
    assert (home.x, home.y, home.z) == (doc["origin"]["lat"], doc["origin"]["lon"], 430.0)
    plan = json.loads((out / "geographic.plan").read_text())["mission"]["items"]
    for i in range(1, n):
        wp = loader.wp(i)
        assert wp.seq == i and wp.command == 16 and wp.frame == 3 and wp.z == 150.0
        assert wp.x == plan[i - 1]["params"][4] and wp.y == plan[i - 1]["params"][5]
    last = loader.wp(n - 1)
    assert abs(last.x - doc["goal"]["lat"]) < 1e-6 and abs(last.y - doc["goal"]["lon"]) < 1e-6


def test_kml_file(geographic):
    out, _, _, _, timed, doc = geographic
    root = ET.parse(out / "geographic.kml").getroot()
    marks = root.findall(f".//{KML}Placemark")
    line = marks[0].find(f"{KML}LineString")
    coords = [tuple(map(float, c.split(","))) for c in
              line.find(f"{KML}coordinates").text.split()]
    assert len(coords) == len(timed["t"])
    lon, lat, alt = (np.array(v) for v in zip(*coords, strict=True))
    assert np.all(alt == 150.0 + 430.0)  # absolute: above home, which is 430 m above sea level
    x, y = geodesic_local(doc["origin"]["lat"], doc["origin"]["lon"], lat, lon)
    assert np.max(np.hypot(x - timed["x"], y - timed["y"])) < 1e-3
    points = marks[1:]
    assert [m.find(f"{KML}name").text for m in points] == [t["name"] for t in doc["targets"]]
    for mark, target in zip(points, doc["targets"], strict=True):
        tlon, tlat = map(float, mark.find(f".//{KML}coordinates").text.split(","))
        assert tlat == pytest.approx(target["lat"], abs=1e-9)
        assert tlon == pytest.approx(target["lon"], abs=1e-9)


def test_geojson_file(geographic):
    out, _, _, _, timed, doc = geographic
    data = json.loads((out / "geographic.geojson").read_text())
    assert data["type"] == "FeatureCollection"
    track, *targets = data["features"]
    assert track["geometry"]["type"] == "LineString"
    coords = np.array(track["geometry"]["coordinates"])
    assert coords.shape == (len(timed["t"]), 2)
    # RFC 7946: [lon, lat]. Here longitude is near 7.4 and latitude near 47.2.
    assert coords[0].tolist() == pytest.approx([doc["start"]["lon"], doc["start"]["lat"]],
                                               abs=1e-6)
    assert coords[-1].tolist() == pytest.approx([doc["goal"]["lon"], doc["goal"]["lat"]],
                                                abs=1e-6)
    x, y = geodesic_local(doc["origin"]["lat"], doc["origin"]["lon"], coords[:, 1], coords[:, 0])
    assert np.max(np.hypot(x - timed["x"], y - timed["y"])) < 1e-3
    assert [f["properties"]["name"] for f in targets] == [t["name"] for t in doc["targets"]]
    for feature, target in zip(targets, doc["targets"], strict=True):
        assert feature["geometry"]["coordinates"] == pytest.approx([target["lon"], target["lat"]],
                                                                   abs=1e-9)


def check_csv(path, timed):
    with open(path, newline="") as f:
        rows = list(csv.DictReader(f))
    assert len(rows) == len(timed["t"])
    for key, column in (("t", "t_s"), ("x", "x_m"), ("y", "y_m"), ("turn_rate", "turn_rate_rad_s")):
        got = np.array([float(r[column]) for r in rows])
        assert np.allclose(got, timed[key], rtol=0, atol=1e-9), key
    heading = np.array([float(r["heading_rad"]) for r in rows])
    assert np.allclose(np.cos(heading), np.cos(timed["heading"]), atol=1e-12)
    assert np.allclose(np.sin(heading), np.sin(timed["heading"]), atol=1e-12)
    return rows


def test_csv_file(geographic):
    out, _, _, _, timed, doc = geographic
    rows = check_csv(out / "geographic.csv", timed)
    assert float(rows[0]["lat_deg"]) == pytest.approx(doc["start"]["lat"], abs=1e-6)
    assert float(rows[-1]["lon_deg"]) == pytest.approx(doc["goal"]["lon"], abs=1e-6)
    # The compass column counts from true north: the start's course is the file's.
    assert float(rows[0]["compass_deg"]) == pytest.approx(68.0, abs=1e-6)
    assert all(float(r["alt_m"]) == 150.0 for r in rows)
    steps = np.hypot(np.diff(timed["x"]), np.diff(timed["y"]))
    assert np.all(steps <= SPACING + 1e-9)


def test_multi_target_example(tmp_path):
    result = run(MULTI, "--out", tmp_path)
    assert result.exit_code == 0, result.output
    assert sorted(p.name for p in tmp_path.iterdir()) == ["multi-target.csv",
                                                         "multi-target.json"]
    assert "not written" in result.output and "origin" in result.output
    spec, solved, timed = expected(MULTI)
    check_csv(tmp_path / "multi-target.csv", timed)
    data = json.loads((tmp_path / "multi-target.json").read_text())
    assert data["length"] == pytest.approx(solved.length, rel=1e-12)
    assert len(data["headings"]) == len(spec.targets) >= 6
    assert data["mission"]["origin"] is None
    for t, h in zip(spec.targets, data["headings"], strict=True):
        if t.heading is not None:
            assert math.cos(h - t.heading) == pytest.approx(1.0, abs=1e-12)
        if t.window is not None:
            lo, hi = t.window
            assert (h - lo) % (2 * math.pi) <= (hi - lo) + 1e-9


@pytest.mark.parametrize("name, alpha, length", [("paper-d", 0.9843, 11960.3),
                                                 ("paper-e3", 0.3516, 12463.6)])
def test_paper_examples(tmp_path, name, alpha, length):
    """SPEC section 3's independent check; the single-target exact solver is the oracle."""
    result = run(EXAMPLES / f"{name}.toml", "--out", tmp_path, "--json")
    assert result.exit_code == 0, result.output
    assert sorted(p.name for p in tmp_path.iterdir()) == [f"{name}.json"]
    data = json.loads(result.stdout)
    assert data == json.loads((tmp_path / f"{name}.json").read_text())
    spec = load_mission(EXAMPLES / f"{name}.toml")
    t = spec.targets[0]
    tour = solve_tour(spec.start, spec.goal, (t.x, t.y), spec.vehicle.radius,
                      approach=t.approach, depart=t.depart, words="ccc")
    # a breakpoint optimum (e3's) is moved a margin inside it by both solvers
    assert data["length"] == pytest.approx(tour.length, rel=1e-9)
    segment = t.approach + t.depart
    assert data["legs_length"] == pytest.approx(tour.length - segment, rel=1e-9)
    assert data["length"] == pytest.approx(length, abs=0.05)
    assert data["headings"][0] == pytest.approx(alpha, abs=1e-4)


def test_spacing_changes_the_count(tmp_path):
    result = run(MULTI, "--out", tmp_path, "--format", "csv", "--spacing", "0.1km")
    assert result.exit_code == 0, result.output
    _, _, timed = expected(MULTI, spacing=100.0)
    check_csv(tmp_path / "multi-target.csv", timed)
    assert f"{len(timed['t'])} waypoints every 100 m" in result.output


def test_out_folder_is_created(tmp_path):
    out = tmp_path / "a" / "b"
    result = run(MULTI, "--out", out, "--format", "json", "--plot", out / "m.svg")
    assert result.exit_code == 0, result.output
    assert sorted(p.name for p in out.iterdir()) == ["m.svg", "multi-target.json"]


# ------------------------------------------------------------------------------ refusals


def refused(tmp_path, *args, contains=()):
    out = tmp_path / "out"
    out.mkdir(exist_ok=True)
    result = run(*args, "--out", out)
    assert result.exit_code == 2, result.output
    for text in contains:
        assert text in result.output, result.output
    assert list(out.iterdir()) == [], "a refused run wrote something"
    return result


@pytest.mark.parametrize("fmt", ["plan", "wpl", "kml", "geojson", "csv,kml"])
def test_map_formats_need_an_origin(tmp_path, fmt):
    refused(tmp_path, MULTI, "--format", fmt, contains=["`origin`", repr(fmt.split(",")[-1])])


def test_plan_needs_altitude(tmp_path):
    text = GEOGRAPHIC.read_text(encoding="utf-8").replace('altitude = "150 m"', "", 1)
    mission = tmp_path / "no-altitude.toml"
    mission.write_text(text, encoding="utf-8")
    for fmt in ("plan", "wpl"):
        refused(tmp_path, mission, "--format", fmt, contains=["`vehicle.altitude`"])
    result = run(mission, "--out", tmp_path / "all")
    assert result.exit_code == 0, result.output
    assert not (tmp_path / "all" / "no-altitude.plan").exists()
    assert (tmp_path / "all" / "no-altitude.kml").exists()


@pytest.mark.parametrize("fmt", ["csv", "plan", "kml", "geojson"])
def test_times_need_speed(tmp_path, fmt):
    text = GEOGRAPHIC.read_text(encoding="utf-8")
    text = text.replace('speed = "22 m/s"\nbank_angle = "30 deg"', 'radius = "85 m"', 1)
    mission = tmp_path / "no-speed.toml"
    mission.write_text(text, encoding="utf-8")
    refused(tmp_path, mission, "--format", fmt, contains=["`vehicle.speed`"])


def test_wpl_needs_no_speed(tmp_path):
    mavwp = pytest.importorskip("pymavlink.mavwp")
    text = GEOGRAPHIC.read_text(encoding="utf-8")
    text = text.replace('speed = "22 m/s"\nbank_angle = "30 deg"', 'radius = "85 m"', 1)
    mission = tmp_path / "no-speed.toml"
    mission.write_text(text, encoding="utf-8")
    result = run(mission, "--out", tmp_path, "--format", "wpl", "--spacing", "50 m")
    assert result.exit_code == 0, result.output
    spec = load_mission(mission)
    samples = spec.solve().sample(50.0)
    loader = mavwp.MAVWPLoader()
    assert loader.load(str(tmp_path / "no-speed.waypoints")) == len(samples["s"]) + 1


def test_paper_example_refuses_csv(tmp_path):
    refused(tmp_path, EXAMPLES / "paper-e3.toml", "--format", "csv",
            contains=["`vehicle.speed`", "paper-e3.toml"])


def test_bad_mission_file(tmp_path):
    text = MULTI.read_text(encoding="utf-8").replace('approach = "300 m"', "approach = 300", 1)
    mission = tmp_path / "bad.toml"
    mission.write_text(text, encoding="utf-8")
    refused(tmp_path, mission, contains=["bad.toml", "targets[1].approach", "no unit"])


@pytest.mark.parametrize("args, text", [
    (("--format", "gpx"), "unknown format 'gpx'"),
    (("--spacing", "25"), "no unit"),
    (("--spacing", "-1 m"), "positive"),
    (("--plot", "picture.gif"), ".png"),
])
def test_bad_options(tmp_path, args, text):
    refused(tmp_path, MULTI, *args, contains=[text])


def test_missing_mission_file(tmp_path):
    refused(tmp_path, tmp_path / "nope.toml", contains=["nope.toml"])


def test_failed_run_leaves_nothing_and_keeps_good_files(tmp_path, monkeypatch):
    """A failure while the outputs are being written: no new file, no temporary left over,
    and the good file already there untouched."""
    import dubtour.plot

    out = tmp_path / "out"
    out.mkdir()
    good = out / "geographic.json"
    good.write_text("good")

    def broken(result, filename, title=None, unit=None):
        Path(filename).write_bytes(b"half a picture")
        raise OSError("disk full")

    monkeypatch.setattr(dubtour.plot, "plot_mission", broken)
    result = CliRunner().invoke(main, ["plan", str(GEOGRAPHIC), "--out", str(out),
                                       "--plot", str(out / "m.png")])
    assert result.exit_code == 2
    assert "m.png" in result.output and "disk full" in result.output
    assert "Traceback" not in result.output
    assert [p.name for p in out.iterdir()] == ["geographic.json"]
    assert good.read_text() == "good"


def test_survey_team_example(tmp_path):
    """The team example: every site flown by one vehicle, each footprint entered by the track
    that vehicle's files carry (read back from its CSV), the bridge overflown on its course."""
    path = EXAMPLES / "survey-team.toml"
    result = run(path, "--out", tmp_path, "--format", "csv,json", "--spacing", "2m")
    assert result.exit_code == 0, result.output
    spec = load_mission(path)
    summary = json.loads((tmp_path / "survey-team.json").read_text())
    assert summary["objective"] == "makespan"
    flown_by = {}
    for v in spec.vehicles:
        doc = json.loads((tmp_path / f"survey-team-{v.name}.json").read_text())
        with open(tmp_path / f"survey-team-{v.name}.csv", newline="") as fh:
            rows = list(csv.DictReader(fh))
        xy = np.array([[float(r["x_m"]), float(r["y_m"])] for r in rows])
        for t in doc["mission"]["targets"]:
            assert t["name"] not in flown_by, t["name"]
            flown_by[t["name"]] = v.name
            gap = np.min(np.hypot(xy[:, 0] - t["x_m"], xy[:, 1] - t["y_m"]))
            # a disk's pass is a junction of two legs, a sample of its own; a point target
            # lies on its constraint segment, within half the 2 m spacing of a sample
            tol = t["within_m"] + 1e-6 if t["within_m"] > 0 else 1.0
            assert gap <= tol, (t["name"], gap)
    assert sorted(flown_by) == sorted(t.name for t in spec.targets)
    bravo = next(v for v in spec.vehicles if v.name == "bravo")
    assert json.loads((tmp_path / "survey-team-bravo.json").read_text())["length"] \
        <= bravo.endurance
