"""Exports (dubtour.export): every file read back by an independent reader and compared.

The track is built here from closed-form geometry (a turn, then a straight line), not by the
planner, and placed on the map by pyproj's geodesic solver used directly where possible.
"""

import csv
import doctest
import json
import math
import os
import stat
import xml.etree.ElementTree as ET

import numpy as np
import pytest

pyproj = pytest.importorskip("pyproj")

from dubtour import export  # noqa: E402
from dubtour.errors import InvalidParameterError, MissingOriginError  # noqa: E402
from dubtour.export import FORMATS, GEOGRAPHIC_FORMATS, TargetPoint, Track, write  # noqa: E402
from dubtour.geo import LocalFrame  # noqa: E402

GEOD = pyproj.Geod(ellps="WGS84")
KML = "{http://www.opengis.net/kml/2.2}"
SPEED = 20.0
RADIUS = 400.0


def local_samples(n_turn=25, n_line=20, length=20000.0, heading0=math.pi / 2):
    """A left quarter turn of radius RADIUS from the origin, then a straight line east-ish."""
    # Left turn: centre to the left of the initial heading.
    cx, cy = -RADIUS * math.sin(heading0), RADIUS * math.cos(heading0)
    s_turn = np.linspace(0.0, RADIUS * math.pi / 2, n_turn)
    h_turn = heading0 + s_turn / RADIUS
    x_turn = cx + RADIUS * np.sin(h_turn)
    y_turn = cy - RADIUS * np.cos(h_turn)
    s_line = np.linspace(0.0, length, n_line)[1:]
    h1 = h_turn[-1]
    x_line = x_turn[-1] + s_line * math.cos(h1)
    y_line = y_turn[-1] + s_line * math.sin(h1)
    s = np.concatenate([s_turn, s_turn[-1] + s_line])
    return dict(
        t=s / SPEED,
        x=np.concatenate([x_turn, x_line]),
        y=np.concatenate([y_turn, y_line]),
        heading=np.concatenate([h_turn, np.full(s_line.shape, h1)]),
        turn_rate=np.concatenate([np.full(n_turn, SPEED / RADIUS), np.zeros(s_line.shape)]),
    )


TARGETS = {"east": (5000.0, 0.0), "north": (0.0, 5000.0), "T<&>": (-300.0, 200.0)}


def make_track(lat0=47.3977, lon0=8.5456, *, heading0=-math.pi / 2, alt=120.0):
    frame = LocalFrame(lat0, lon0, alt0=408.0)
    track = Track.from_local(**local_samples(heading0=heading0), frame=frame, alt=alt,
                             targets=TARGETS, speed=SPEED, name="test tour")
    return track, frame


def to_local(lat0, lon0, lat, lon):
    """Local (x, y) by the geodesic solver: distance and azimuth from the origin."""
    lat, lon = np.asarray(lat, float), np.asarray(lon, float)
    az, _, d = GEOD.inv(np.full(lat.shape, lon0), np.full(lat.shape, lat0), lon, lat)
    return d * np.sin(np.radians(az)), d * np.cos(np.radians(az))


# Across the antimeridian: heading west from 179.9 E at 70 N; the straight line runs west...
# so use an origin just east of it and fly west across, and one just west flying east.
ORIGINS = [(47.3977, 8.5456, -math.pi / 2), (70.0, 179.9, -math.pi / 2),
           (-40.0, -179.95, math.pi / 2)]


@pytest.fixture(params=ORIGINS, ids=["zurich", "antimeridian-east", "antimeridian-west"])
def geo_track(request):
    lat0, lon0, heading0 = request.param
    track, frame = make_track(lat0, lon0, heading0=heading0)
    return track, frame


def test_docstring_examples():
    assert doctest.testmod(export, raise_on_error=False).failed == 0


def test_track_positions_are_where_the_geodesic_solver_puts_them(geo_track):
    track, frame = geo_track
    x, y = to_local(frame.lat0, frame.lon0, track.lat, track.lon)
    assert np.max(np.hypot(x - track.x, y - track.y)) < 1e-3


def test_fixtures_cross_the_antimeridian():
    for lat0, lon0, h0 in ORIGINS[1:]:
        track, _ = make_track(lat0, lon0, heading0=h0)
        assert np.any(np.abs(np.diff(track.lon)) > 180.0)


# ---------------------------------------------------------------------------- QGroundControl


def test_plan_read_back(tmp_path, geo_track):
    track, frame = geo_track
    path = write(track, tmp_path / "tour.plan", "plan")
    plan = json.loads(path.read_text())
    assert plan["fileType"] == "Plan" and plan["groundStation"] == "QGroundControl"
    assert plan["version"] == 1
    assert plan["geoFence"]["version"] == 2 and plan["geoFence"]["polygons"] == []
    assert plan["rallyPoints"] == {"points": [], "version": 2}
    mission = plan["mission"]
    assert mission["version"] == 2
    assert mission["vehicleType"] == 1  # MAV_TYPE_FIXED_WING
    assert mission["firmwareType"] == 3  # MAV_AUTOPILOT_ARDUPILOTMEGA
    assert mission["cruiseSpeed"] == SPEED
    assert isinstance(mission["hoverSpeed"], int | float)
    assert mission["plannedHomePosition"] == [frame.lat0, frame.lon0, 408.0]
    items = mission["items"]
    assert len(items) == len(track)
    for k, item in enumerate(items):
        assert item["type"] == "SimpleItem"
        assert item["command"] == 16 and item["frame"] == 3  # NAV_WAYPOINT, GLOBAL_RELATIVE_ALT
        assert item["autoContinue"] is True
        assert item["doJumpId"] == k + 1
        assert len(item["params"]) == 7
        # QGroundControl's loader wants numbers or null in params 1-4.
        assert all(p is None or isinstance(p, int | float) for p in item["params"][:4])
        assert item["params"][6] == item["Altitude"] == 120.0
    lat = np.array([it["params"][4] for it in items])
    lon = np.array([it["params"][5] for it in items])
    x, y = to_local(frame.lat0, frame.lon0, lat, lon)
    assert np.max(np.hypot(x - track.x, y - track.y)) < 1e-3  # positions, in order


def test_plan_options(tmp_path):
    track, _ = make_track()
    plan = json.loads(write(track, tmp_path / "a.plan", "plan", firmware="px4", yaw=True,
                            acceptance_radius=30.0, hold=0.0).read_text())
    assert plan["mission"]["firmwareType"] == 12  # MAV_AUTOPILOT_PX4
    params = np.array([it["params"][:4] for it in plan["mission"]["items"]], dtype=float)
    assert np.all(params[:, 1] == 30.0)
    # Yaw is the true compass heading: the first sample heads grid south, so about 180.
    assert params[0, 3] == pytest.approx(180.0, abs=1e-6)
    plain = json.loads(write(track, tmp_path / "b.plan", "plan").read_text())
    assert all(it["params"][3] is None for it in plain["mission"]["items"])
    with pytest.raises(InvalidParameterError, match=r"^firmware: .*ardupilot, px4"):
        write(track, tmp_path / "c.plan", "plan", firmware="inav")
    with pytest.raises(InvalidParameterError, match=r"^acceptance_radius: .*-1"):
        write(track, tmp_path / "c.plan", "plan", acceptance_radius=-1.0)
    assert not (tmp_path / "c.plan").exists()


def test_plan_is_strict_json_without_nan(tmp_path):
    track, _ = make_track()
    text = write(track, tmp_path / "tour.plan", "plan").read_text()
    json.loads(text, parse_constant=lambda c: pytest.fail(f"non-JSON constant {c}"))


# ---------------------------------------------------------------------------- MAVLink text


def test_wpl_read_back_by_pymavlink(tmp_path, geo_track):
    mavwp = pytest.importorskip("pymavlink.mavwp")
    track, frame = geo_track
    path = write(track, tmp_path / "tour.waypoints", "wpl")
    loader = mavwp.MAVWPLoader()
    assert loader.load(str(path)) == len(track) + 1
    home = loader.wp(0)
    assert (home.seq, home.frame, home.command, home.current) == (0, 0, 16, 1)
    assert (home.x, home.y, home.z) == (frame.lat0, frame.lon0, 408.0)
    wps = [loader.wp(i) for i in range(1, loader.count())]
    assert [w.seq for w in wps] == list(range(1, len(track) + 1))
    assert {(w.frame, w.command, w.autocontinue, w.current) for w in wps} == {(3, 16, 1, 0)}
    assert all(w.z == 120.0 for w in wps)
    x, y = to_local(frame.lat0, frame.lon0, [w.x for w in wps], [w.y for w in wps])
    assert np.max(np.hypot(x - track.x, y - track.y)) < 1e-3


def test_wpl_lines_have_twelve_tab_separated_fields(tmp_path):
    track, _ = make_track()
    lines = write(track, tmp_path / "tour.txt", "wpl").read_text().splitlines()
    assert lines[0] == "QGC WPL 110"
    assert len(lines) == len(track) + 2
    for k, line in enumerate(lines[1:]):
        fields = line.split("\t")
        assert len(fields) == 12 and fields[0] == str(k)
        [float(f) for f in fields]


# ---------------------------------------------------------------------------- KML


def test_kml_read_back(tmp_path, geo_track):
    track, frame = geo_track
    path = write(track, tmp_path / "tour.kml", "kml")
    root = ET.parse(path).getroot()
    assert root.tag == f"{KML}kml"
    marks = root.findall(f"{KML}Document/{KML}Placemark")
    assert len(marks) == 1 + len(TARGETS)
    line = marks[0].find(f"{KML}LineString")
    assert line.find(f"{KML}altitudeMode").text == "absolute"
    coords = np.array([[float(v) for v in c.split(",")]
                       for c in line.find(f"{KML}coordinates").text.split()])
    assert coords.shape == (len(track), 3)
    lon, lat, alt = coords.T
    x, y = to_local(frame.lat0, frame.lon0, lat, lon)
    assert np.max(np.hypot(x - track.x, y - track.y)) < 1e-3
    assert np.all(alt == 120.0 + 408.0)  # above sea level: home altitude plus height above it
    points = {m.find(f"{KML}name").text: m.find(f"{KML}Point/{KML}coordinates").text
              for m in marks[1:]}
    assert list(points) == list(TARGETS)  # names survive escaping, order kept
    for name, (tx, ty) in TARGETS.items():
        plon, plat = (float(v) for v in points[name].split(","))
        px, py = to_local(frame.lat0, frame.lon0, plat, plon)
        assert math.hypot(px - tx, py - ty) < 1e-3


def test_kml_without_altitude_is_clamped_to_ground(tmp_path):
    track, _ = make_track(alt=None)
    root = ET.parse(write(track, tmp_path / "t.kml", "kml")).getroot()
    line = root.find(f"{KML}Document/{KML}Placemark/{KML}LineString")
    assert line.find(f"{KML}altitudeMode").text == "clampToGround"
    assert all(len(c.split(",")) == 2 for c in line.find(f"{KML}coordinates").text.split())


# ---------------------------------------------------------------------------- GeoJSON


def _positions(geometry):
    if geometry["type"] == "LineString":
        return [geometry["coordinates"]]
    assert geometry["type"] == "MultiLineString"
    return geometry["coordinates"]


def test_geojson_read_back(tmp_path, geo_track):
    track, frame = geo_track
    doc = json.loads(write(track, tmp_path / "tour.geojson", "geojson").read_text())
    assert doc["type"] == "FeatureCollection"
    assert all(f["type"] == "Feature" for f in doc["features"])
    line, *points = doc["features"]
    parts = _positions(line["geometry"])
    for part in parts:
        assert len(part) >= 2
        assert all(len(p) == 2 and -180 <= p[0] <= 180 and -90 <= p[1] <= 90 for p in part)
        # RFC 7946 3.1.9: no part crosses the antimeridian.
        assert np.all(np.abs(np.diff([p[0] for p in part])) < 180.0)
    # Dropping the cut points inserted at +-180 gives back the samples, in order.
    samples = [p for part in parts for p in part if abs(p[0]) != 180.0]
    lon, lat = np.array(samples).T
    assert len(samples) == len(track)
    x, y = to_local(frame.lat0, frame.lon0, lat, lon)
    assert np.max(np.hypot(x - track.x, y - track.y)) < 1e-3
    crosses = np.any(np.abs(np.diff(track.lon)) > 180.0)
    assert (line["geometry"]["type"] == "MultiLineString") == crosses
    assert [p["properties"]["name"] for p in points] == list(TARGETS)
    assert all(p["geometry"]["type"] == "Point" for p in points)


def test_geojson_is_lon_lat_ordered():
    track, frame = make_track(47.3977, 8.5456)
    doc = json.loads(export.render(track, "geojson"))
    points = {f["properties"]["name"]: f["geometry"]["coordinates"] for f in doc["features"][1:]}
    lon_e, lat_e = points["east"]
    lon_n, lat_n = points["north"]
    assert lon_e > frame.lon0 and lat_e == pytest.approx(frame.lat0, abs=1e-3)  # east: lon grows
    assert lat_n > frame.lat0 and lon_n == pytest.approx(frame.lon0, abs=1e-9)  # north: lat grows
    # 5 km east at 47.4 N is about 0.066 degrees of longitude, 5 km north 0.045 of latitude.
    assert lon_e - frame.lon0 == pytest.approx(5000 / (111320 * math.cos(math.radians(47.4))),
                                               rel=5e-3)
    assert lat_n - frame.lat0 == pytest.approx(5000 / 111170, rel=5e-3)


def test_geojson_cut_point_lies_on_the_antimeridian():
    lon = np.array([179.0, -179.0])
    lat = np.array([10.0, 12.0])
    parts = export._split_at_antimeridian(lon, lat)
    assert parts == [[[179.0, 10.0], [180.0, 11.0]], [[-180.0, 11.0], [-179.0, 12.0]]]


# ---------------------------------------------------------------------------- CSV


def test_csv_read_back(tmp_path, geo_track):
    track, frame = geo_track
    with open(write(track, tmp_path / "tour.csv", "csv"), newline="") as f:
        rows = list(csv.DictReader(f))
    assert len(rows) == len(track)
    assert list(rows[0]) == ["t_s", "x_m", "y_m", "heading_rad", "compass_deg",
                             "turn_rate_rad_s", "lat_deg", "lon_deg", "alt_m"]
    col = {k: np.array([float(r[k]) for r in rows]) for k in rows[0]}
    # Written in full precision: the very same doubles come back.
    for k, v in [("t_s", track.t), ("x_m", track.x), ("y_m", track.y),
                 ("heading_rad", track.heading), ("turn_rate_rad_s", track.turn_rate),
                 ("lat_deg", track.lat), ("lon_deg", track.lon)]:
        assert np.array_equal(col[k], v), k
    assert np.all(np.diff(col["t_s"]) > 0)
    assert np.all((col["compass_deg"] >= 0) & (col["compass_deg"] < 360))
    # At the origin grid north is true north: the compass direction (east, north components
    # sin c, cos c) is the heading's direction (cos h, sin h).
    c0, h0 = math.radians(col["compass_deg"][0]), track.heading[0]
    assert (math.sin(c0), math.cos(c0)) == pytest.approx((math.cos(h0), math.sin(h0)), abs=1e-9)
    # Speed from the written rows: chord / time on the straight part is the speed.
    last = slice(-5, None)
    v = np.hypot(np.diff(col["x_m"][last]), np.diff(col["y_m"][last])) / np.diff(col["t_s"][last])
    assert np.allclose(v, SPEED, rtol=1e-12)


def test_csv_without_origin_has_no_latlon_and_grid_compass(tmp_path):
    track = Track(**local_samples(heading0=0.0))
    with open(write(track, tmp_path / "local.csv"), newline="") as f:  # format from suffix
        rows = list(csv.DictReader(f))
    assert list(rows[0]) == list(export.CSV_COLUMNS)
    assert float(rows[0]["compass_deg"]) == 90.0  # heading east
    # After a left quarter turn the vehicle heads north: compass 0 (or a hair below 360).
    assert math.cos(math.radians(float(rows[-1]["compass_deg"]))) == pytest.approx(1.0)


# ---------------------------------------------------------------------------- refusals


@pytest.mark.parametrize("fmt", sorted(GEOGRAPHIC_FORMATS))
def test_geographic_format_without_origin_is_refused(tmp_path, fmt):
    track = Track(**local_samples(), alt=100.0)
    path = tmp_path / f"tour.{fmt}"
    with pytest.raises(MissingOriginError, match=rf"format '{fmt}' needs latitude/longitude") as e:
        write(track, path, fmt)
    assert "`origin`" in str(e.value)
    assert list(tmp_path.iterdir()) == []


def test_target_without_latlon_is_refused(tmp_path):
    track, _ = make_track()
    bad = Track(t=track.t, x=track.x, y=track.y, heading=track.heading,
                turn_rate=track.turn_rate, lat=track.lat, lon=track.lon, alt=track.alt,
                targets=(TargetPoint("T1", 1.0, 2.0),))
    with pytest.raises(MissingOriginError, match="'T1'.*`origin`"):
        write(bad, tmp_path / "x.kml", "kml")


@pytest.mark.parametrize("fmt", ["plan", "wpl"])
def test_autopilot_formats_need_an_altitude(tmp_path, fmt):
    track, _ = make_track(alt=None)
    with pytest.raises(InvalidParameterError, match=rf"^alt: format '{fmt}' needs an altitude"):
        write(track, tmp_path / "x", fmt)


def test_unknown_format_and_options(tmp_path):
    track, _ = make_track()
    with pytest.raises(InvalidParameterError, match=r"^format: expected one of plan, wpl, kml"):
        write(track, tmp_path / "x.plan", "gpx")
    with pytest.raises(InvalidParameterError, match=r"^format: cannot tell .*'\.json'"):
        write(track, tmp_path / "x.json")
    with pytest.raises(InvalidParameterError, match=r"^options: .*'csv'.*unknown firmware"):
        write(track, tmp_path / "x.csv", "csv", firmware="px4")
    assert list(tmp_path.iterdir()) == []
    assert set(FORMATS) == set(export.SUFFIXES)


@pytest.mark.parametrize(
    ("change", "field"),
    [(dict(x=[0.0, 1.0]), "x"), (dict(t=[0.0]), "t"), (dict(y=np.full(44, np.nan)), "y\\[0\\]"),
     (dict(lat=np.zeros(44)), "lat, lon"), (dict(alt="high"), "alt")],
)
def test_track_validation_names_the_field(change, field):
    fields = local_samples()
    fields.update(change)
    with pytest.raises(InvalidParameterError, match=rf"^{field}"):
        Track(**fields)


def test_decreasing_time_is_refused():
    fields = local_samples()
    fields["t"] = fields["t"].copy()
    fields["t"][5] = 0.0
    with pytest.raises(InvalidParameterError, match=r"^t\[5\]: times must not decrease"):
        Track(**fields)


def test_track_is_immutable():
    track = Track(**local_samples())
    with pytest.raises(ValueError):
        track.x[0] = 1.0


# ---------------------------------------------------------------------------- atomic writes


GOOD = "a good file from an earlier run\n"


@pytest.fixture
def existing(tmp_path):
    path = tmp_path / "tour.plan"
    path.write_text(GOOD)
    os.chmod(path, 0o640)
    return path


def test_failed_fsync_leaves_nothing_and_keeps_the_old_file(existing, monkeypatch):
    track, _ = make_track()

    def broken(fd):
        raise OSError(28, "No space left on device")

    monkeypatch.setattr(os, "fsync", broken)
    with pytest.raises(OSError, match="No space"):
        write(track, existing, "plan")
    assert existing.read_text() == GOOD
    assert [p.name for p in existing.parent.iterdir()] == ["tour.plan"]


def test_failed_rename_leaves_nothing_and_keeps_the_old_file(existing, monkeypatch):
    track, _ = make_track()

    def broken(src, dst):
        raise PermissionError("rename refused")

    monkeypatch.setattr(os, "replace", broken)
    with pytest.raises(OSError, match="rename refused"):
        write(track, existing, "plan")
    assert existing.read_text() == GOOD
    assert [p.name for p in existing.parent.iterdir()] == ["tour.plan"]


def test_write_that_dies_half_way_leaves_no_half_file(tmp_path, monkeypatch):
    track, _ = make_track()
    real_fdopen = os.fdopen
    seen = {}

    class HalfWriter:
        def __init__(self, f):
            self.f = f

        def __enter__(self):
            return self

        def __exit__(self, *exc):
            self.f.close()

        def write(self, text):
            self.f.write(text[: len(text) // 2])
            self.f.flush()
            seen["partial"] = [p.name for p in tmp_path.iterdir()]
            raise KeyboardInterrupt  # even an interrupt must not leave debris

        def __getattr__(self, name):
            return getattr(self.f, name)

    monkeypatch.setattr(os, "fdopen", lambda *a, **k: HalfWriter(real_fdopen(*a, **k)))
    target = tmp_path / "tour.geojson"
    with pytest.raises(KeyboardInterrupt):
        write(track, target, "geojson")
    assert len(seen["partial"]) == 1 and seen["partial"][0].startswith(".dubtour-")  # started
    assert list(tmp_path.iterdir()) == []


def test_refused_export_does_not_touch_the_old_file(existing):
    track = Track(**local_samples())  # no origin
    with pytest.raises(MissingOriginError):
        write(track, existing, "plan")
    assert existing.read_text() == GOOD


def test_good_write_replaces_and_keeps_permissions(existing):
    track, _ = make_track()
    write(track, existing, "plan")
    assert json.loads(existing.read_text())["fileType"] == "Plan"
    assert stat.S_IMODE(existing.stat().st_mode) == 0o640
    assert [p.name for p in existing.parent.iterdir()] == ["tour.plan"]


def test_new_file_gets_ordinary_permissions(tmp_path):
    track, _ = make_track()
    old = os.umask(0o022)
    try:
        path = write(track, tmp_path / "new.kml", "kml")
    finally:
        os.umask(old)
    assert stat.S_IMODE(path.stat().st_mode) == 0o644
