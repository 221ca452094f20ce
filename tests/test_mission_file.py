"""Mission files (dubtour.mission_file): SI numbers out, and every bad input named by file and key.

Expected numbers are worked out here by hand or by pyproj's geodesic solver directly, not by
the module's own conversions.
"""

import doctest
import math
import re
import sys
from pathlib import Path

import numpy as np
import pytest

pyproj = pytest.importorskip("pyproj")

from dubtour import mission_file  # noqa: E402
from dubtour.errors import DubtourError, MissionFileError  # noqa: E402
from dubtour.mission import solve_mission  # noqa: E402
from dubtour.mission_file import load_mission  # noqa: E402

ROOT = Path(__file__).resolve().parents[1]
EXAMPLES = ROOT / "examples"
GEOD = pyproj.Geod(ellps="WGS84")
G = 9.80665

BASE = """\
[vehicle]
radius = "150 m"
speed = "18 m/s"
altitude = "120 m"

[start]
x = "0 m"
y = "0 m"
heading = "90 deg"

[goal]
x = "1 km"
y = "0 m"
course = "180 deg"

[[targets]]
name = "A"
x = "500 m"
y = "600 m"

[[targets]]
name = "B"
x = "900 m"
y = "-400 m"
approach = "200 m"
depart = "-50 m"

[planner]
words = "all"
samples = 36
"""

GEO = """\
[vehicle]
radius = "100 m"

[origin]
lat = 47.37
lon = 8.54
alt = "408 m"

[start]
lat = 47.38
lon = 8.56
course = "0 deg"

[goal]
x = "0 m"
y = "0 m"
heading = "0 deg"

[[targets]]
lat = 47.36
lon = 8.60
course = "45 deg"

[[targets]]
x = "-3 km"
y = "2 km"
course_window = ["300 deg", "30 deg"]
"""


def write(tmp_path, text, name="mission.toml"):
    path = tmp_path / name
    path.write_text(text, encoding="utf-8")
    return path


def edit(text, old, new):
    assert old in text, old
    return text.replace(old, new, 1)


def unit(theta):
    return np.array([math.cos(theta), math.sin(theta)])


def same_heading(a, b, tol=1e-12):
    """Headings compared through (cos, sin): a raw comparison hides 180 and 360 degree errors."""
    return np.linalg.norm(unit(a) - unit(b)) < tol


def refused(tmp_path, text, *keys, name="mission.toml"):
    """Load ``text`` expecting an error that names the file and each key path in ``keys``."""
    path = write(tmp_path, text, name)
    with pytest.raises(MissionFileError) as info:
        load_mission(path)
    message = str(info.value)
    assert str(path) in message, message
    for key in keys:
        assert key in message, message
    return message


def test_docstring_examples():
    assert doctest.testmod(mission_file, raise_on_error=False).failed == 0


def test_error_class():
    assert issubclass(MissionFileError, DubtourError)
    assert issubclass(MissionFileError, ValueError)
    assert MissionFileError.__doc__


# ------------------------------------------------------------------------------ valid files


def test_base_file_in_si(tmp_path):
    spec = load_mission(write(tmp_path, BASE))
    assert spec.vehicle.radius == 150.0
    assert spec.vehicle.speed == 18.0
    assert spec.vehicle.altitude == 120.0
    assert spec.origin is None and spec.origin_alt is None
    assert spec.start[:2] == (0.0, 0.0) and same_heading(spec.start[2], math.pi / 2)
    assert spec.goal[:2] == (1000.0, 0.0) and same_heading(spec.goal[2], -math.pi / 2)
    a, b = spec.targets
    assert (a.name, a.x, a.y, a.approach, a.depart, a.heading, a.window) == \
        ("A", 500.0, 600.0, 0.0, 0.0, None, None)
    assert (b.name, b.x, b.y, b.approach, b.depart) == ("B", 900.0, -400.0, 200.0, -50.0)
    assert (spec.words, spec.samples, spec.refine) == ("all", 36, True)
    assert spec.name == "mission"


def test_other_units(tmp_path):
    text = edit(BASE, 'radius = "150 m"', 'radius = "0.5 nmi"')
    text = edit(text, 'speed = "18 m/s"', 'speed = "36 km/h"')
    text = edit(text, 'altitude = "120 m"', 'altitude = "400 ft"')
    text = edit(text, 'approach = "200 m"', 'approach = "0.25 mi"')
    text = edit(text, 'heading = "90 deg"', 'heading = "0.5 rad"')
    spec = load_mission(write(tmp_path, text))
    assert spec.vehicle.radius == pytest.approx(926.0, rel=1e-15)
    assert spec.vehicle.speed == pytest.approx(10.0, rel=1e-15)
    assert spec.vehicle.altitude == pytest.approx(121.92, rel=1e-15)
    assert spec.targets[1].approach == pytest.approx(402.336, rel=1e-15)
    assert spec.start[2] == 0.5


def test_radius_from_turn_rate(tmp_path):
    text = edit(BASE, 'radius = "150 m"', 'turn_rate = "12 deg/s"')
    spec = load_mission(write(tmp_path, text))
    assert spec.vehicle.radius == pytest.approx(18.0 / math.radians(12.0), rel=1e-14)
    assert spec.vehicle.radius_from == "turn_rate"


def test_radius_from_bank_angle(tmp_path):
    text = edit(BASE, 'radius = "150 m"', 'bank_angle = "25 deg"')
    spec = load_mission(write(tmp_path, text))
    assert spec.vehicle.radius == pytest.approx(18.0**2 / (G * math.tan(math.radians(25))),
                                                rel=1e-14)
    assert spec.vehicle.radius_from == "bank_angle"


def test_defaults(tmp_path):
    text = BASE.split("[planner]")[0]
    text = edit(text, 'speed = "18 m/s"\naltitude = "120 m"\n', "")
    spec = load_mission(write(tmp_path, edit(text, 'name = "A"\n', "")))
    assert spec.vehicle.speed is None and spec.vehicle.altitude is None
    assert (spec.words, spec.samples, spec.refine) == ("all", 72, True)
    assert [t.name for t in spec.targets] == ["T1", "B"]


def test_words_as_array_and_refine(tmp_path):
    text = edit(BASE, 'words = "all"', 'words = ["lsl", "RSR"]\nrefine = false')
    spec = load_mission(write(tmp_path, text))
    assert spec.words == "lsl,RSR" and spec.refine is False


# -------------------------------------------------------------------- headings and windows


@pytest.mark.parametrize("course, math_deg", [
    (0.0, 90.0), (90.0, 0.0), (180.0, -90.0), (270.0, 180.0), (30.0, 60.0), (315.0, 135.0),
    (-45.0, 135.0), (400.0, 50.0),
])
def test_course_to_heading_without_origin(tmp_path, course, math_deg):
    text = edit(BASE, 'heading = "90 deg"', f'course = "{course} deg"')
    spec = load_mission(write(tmp_path, text))
    assert same_heading(spec.start[2], math.radians(math_deg))


@pytest.mark.parametrize("key", ["heading", "course"])
def test_fixed_target_heading(tmp_path, key):
    # course 30 (north-north-east) is the math heading 60.
    value = "60 deg" if key == "heading" else "30 deg"
    text = edit(BASE, 'depart = "-50 m"', f'depart = "-50 m"\n{key} = "{value}"')
    spec = load_mission(write(tmp_path, text))
    assert same_heading(spec.targets[1].heading, math.radians(60.0))
    assert spec.targets[1].window is None


def _in_ccw(h, lo, hi):
    return (h - lo) % (2 * math.pi) <= (hi - lo) % (2 * math.pi) + 1e-12


def test_math_window(tmp_path):
    text = edit(BASE, 'depart = "-50 m"', 'depart = "-50 m"\nwindow = ["350 deg", "20 deg"]')
    lo, hi = load_mission(write(tmp_path, text)).targets[1].window
    assert 0.0 <= lo < 2 * math.pi and lo < hi < lo + 2 * math.pi
    assert same_heading(lo, math.radians(350.0))
    assert hi - lo == pytest.approx(math.radians(30.0), rel=1e-12)
    assert _in_ccw(0.0, lo, hi) and _in_ccw(math.radians(15), lo, hi)
    assert not _in_ccw(math.radians(180), lo, hi) and not _in_ccw(math.radians(25), lo, hi)


def test_course_window_is_a_clockwise_sweep(tmp_path):
    # Courses 300 -> 30 clockwise: north-west through north to north-north-east (90 degrees):
    # the math headings 60 (course 30) counter-clockwise to 150 (course 300).
    text = edit(BASE, 'depart = "-50 m"',
                'depart = "-50 m"\ncourse_window = ["300 deg", "30 deg"]')
    lo, hi = load_mission(write(tmp_path, text)).targets[1].window
    assert same_heading(lo, math.radians(60.0)) and same_heading(hi, math.radians(150.0))
    assert hi - lo == pytest.approx(math.radians(90.0), rel=1e-12)


def test_course_window_membership_matches_the_compass(tmp_path):
    """For random sweeps and random courses: inside the clockwise sweep <=> inside the window."""
    rng = np.random.default_rng(4)
    for k in range(40):
        a, b = (float(v) for v in rng.uniform(-360.0, 720.0, 2))
        if not 1e-3 < (b - a) % 360.0 < 360.0 - 1e-3:
            continue
        text = edit(BASE, 'depart = "-50 m"',
                    f'depart = "-50 m"\ncourse_window = ["{a!r} deg", "{b!r} deg"]')
        lo, hi = load_mission(write(tmp_path, text, f"m{k}.toml")).targets[1].window
        for c in rng.uniform(0.0, 360.0, 50):
            in_sweep = (c - a) % 360.0 <= (b - a) % 360.0
            h = math.radians(90.0 - c)
            if abs((c - a) % 360.0 - (b - a) % 360.0) < 1e-6 or (c - a) % 360.0 < 1e-6:
                continue  # on an edge: rounding decides
            assert _in_ccw(h, lo, hi) == in_sweep, (a, b, c)


@pytest.mark.parametrize("value", ['["10 deg", "10 deg"]', '["0 deg", "360 deg"]',
                                   '["0.5 rad", "0.5 rad"]'])
@pytest.mark.parametrize("key", ["window", "course_window"])
def test_window_without_width_is_refused(tmp_path, key, value):
    text = edit(BASE, 'depart = "-50 m"', f'depart = "-50 m"\n{key} = {value}')
    refused(tmp_path, text, f"targets[1].{key}", "full turn" if "360" in value else "empty")


# ---------------------------------------------------------------------------- geography


def geodesic_local(lat0, lon0, lat, lon):
    """Local (x, y) from the geodesic: distance and azimuth from the origin (aeqd's definition)."""
    az, _, d = GEOD.inv(lon0, lat0, lon, lat)
    return d * math.sin(math.radians(az)), d * math.cos(math.radians(az))


def true_course(lat0, lon0, x, y, heading, frame):
    """The true course of a math heading at local (x, y), measured on the ellipsoid."""
    lat1, lon1 = frame.to_latlon(x, y)
    lat2, lon2 = frame.to_latlon(x + 0.5 * math.cos(heading), y + 0.5 * math.sin(heading))
    az, _, _ = GEOD.inv(lon1, lat1, lon2, lat2)
    return az % 360.0


def test_geographic_file(tmp_path):
    spec = load_mission(write(tmp_path, GEO))
    frame = spec.origin
    assert (frame.lat0, frame.lon0, frame.alt0) == (47.37, 8.54, 408.0)
    assert spec.origin_alt == 408.0
    x, y = geodesic_local(47.37, 8.54, 47.38, 8.56)
    assert math.hypot(spec.start[0] - x, spec.start[1] - y) < 1e-3
    x, y = geodesic_local(47.37, 8.54, 47.36, 8.60)
    t0 = spec.targets[0]
    assert math.hypot(t0.x - x, t0.y - y) < 1e-3
    # Courses count from true north at the position they belong to: not the grid's north.
    c = true_course(47.37, 8.54, *spec.start, frame)
    assert min(c, 360.0 - c) < 1e-6
    assert true_course(47.37, 8.54, t0.x, t0.y, t0.heading, frame) == pytest.approx(45.0, abs=1e-6)
    # ... and the grid heading differs from 45 by the meridian convergence there.
    assert abs(math.degrees(t0.heading) - 45.0) > 1e-3
    lo, hi = spec.targets[1].window
    t1 = spec.targets[1]
    assert true_course(47.37, 8.54, t1.x, t1.y, hi, frame) == pytest.approx(300.0, abs=1e-6)
    assert true_course(47.37, 8.54, t1.x, t1.y, lo, frame) == pytest.approx(30.0, abs=1e-6)
    assert [t.name for t in spec.targets] == ["T1", "T2"]


def test_examples_load(tmp_path):
    e3 = load_mission(EXAMPLES / "paper-e3.toml")
    assert e3.vehicle.radius == 1000.0 and e3.words == "ccc"
    assert e3.start == (0.0, 0.0, math.pi / 2) and e3.goal == (0.0, -1000.0, -math.pi / 2)
    t = e3.targets[0]
    assert (t.x, t.y, t.approach, t.depart) == (500.0, -500.0, 1000.0, -500.0)
    d = load_mission(EXAMPLES / "paper-d.toml")
    assert d.start[:2] == (0.0, 0.0) and same_heading(d.start[2], 1.5 * math.pi)
    assert d.goal[:2] == (1000.0, 0.0) and same_heading(d.goal[2], 1.5 * math.pi)
    assert (d.targets[0].x, d.targets[0].y) == (-400.0, 0.0)
    multi = load_mission(EXAMPLES / "multi-target.toml")
    assert multi.origin is None and len(multi.targets) >= 6
    assert any(t.heading is not None for t in multi.targets)
    assert any(t.window is not None for t in multi.targets)
    geo = load_mission(EXAMPLES / "geographic.toml")
    assert geo.origin is not None and len(geo.targets) == 5
    assert geo.vehicle.speed is not None and geo.vehicle.altitude is not None
    assert geo.vehicle.radius_from == "bank_angle"


def test_documented_example_loads_and_solves(tmp_path):
    doc = (ROOT / "docs" / "mission-file.md").read_text(encoding="utf-8")
    block = re.search(r"```toml\n(.*?)```", doc, re.S)[1]
    spec = load_mission(write(tmp_path, block))
    assert len(spec.targets) == 4 and spec.origin is not None
    result = spec.solve()
    assert result.length > 0 and len(result.legs) == 5


# ------------------------------------------------------------------------------- errors


@pytest.mark.parametrize("old, new, key", [
    ('radius = "150 m"', "radius = 150", "vehicle.radius"),
    ('speed = "18 m/s"', "speed = 18.0", "vehicle.speed"),
    ('altitude = "120 m"', "altitude = 120", "vehicle.altitude"),
    ('y = "0 m"', "y = 0", "start.y"),
    ('heading = "90 deg"', "heading = 90", "start.heading"),
    ('course = "180 deg"', "course = 180", "goal.course"),
    ('approach = "200 m"', "approach = 200", "targets[1].approach"),
    ('depart = "-50 m"', "depart = -50", "targets[1].depart"),
])
def test_bare_number_is_refused(tmp_path, old, new, key):
    message = refused(tmp_path, edit(BASE, old, new), key)
    assert "no unit" in message


def test_unknown_unit_and_malformed_quantity(tmp_path):
    assert "unknown length unit" in refused(
        tmp_path, edit(BASE, 'radius = "150 m"', 'radius = "150 meters"'), "vehicle.radius")
    assert "not a number" in refused(
        tmp_path, edit(BASE, 'x = "500 m"', 'x = "five hundred m"'), "targets[0].x")
    refused(tmp_path, edit(BASE, 'speed = "18 m/s"', 'speed = "18 m"'), "vehicle.speed")
    refused(tmp_path, edit(BASE, 'radius = "150 m"', 'radius = "-150 m"'), "vehicle.radius",
            "positive")


@pytest.mark.parametrize("old, new, key", [
    ("[planner]", "colour = \"red\"\n[planner]", "colour"),
    ('radius = "150 m"', 'radius = "150 m"\nmass = "3 kg"', "vehicle.mass"),
    ('heading = "90 deg"', 'heading = "90 deg"\nz = "0 m"', "start.z"),
    ('course = "180 deg"', 'course = "180 deg"\nspeed = "1 m/s"', "goal.speed"),
    ('depart = "-50 m"', 'depart = "-50 m"\naproach = "1 m"', "targets[1].aproach"),
    ("samples = 36", "samples = 36\nsweeps = 3", "planner.sweeps"),
])
def test_unknown_key_is_refused(tmp_path, old, new, key):
    message = refused(tmp_path, edit(BASE, old, new), key)
    assert "unknown key" in message


def test_unknown_key_suggests_and_lists(tmp_path):
    message = refused(tmp_path, edit(BASE, 'depart = "-50 m"', 'depature = "-50 m"'),
                      "targets[1].depature")
    assert "did you mean 'depart'" in message and "course_window" in message


def test_unknown_key_in_origin(tmp_path):
    refused(tmp_path, edit(GEO, 'alt = "408 m"', 'altitude = "408 m"'), "origin.altitude")


@pytest.mark.parametrize("table", ["vehicle", "start"])
def test_missing_table(tmp_path, table):
    start = BASE.index(f"[{table}]")
    end = BASE.index("\n\n", start)
    message = refused(tmp_path, BASE[:start] + BASE[end + 2:], table)
    assert "missing" in message


def test_no_goal_returns_to_the_start(tmp_path):
    start = BASE.index("[goal]")
    end = BASE.index("\n\n", start)
    path = tmp_path / "back.toml"
    path.write_text(BASE[:start] + BASE[end + 2:])
    spec = load_mission(path)
    assert spec.goal == spec.start
    back = spec.solve()
    assert np.array_equal(back.goal, back.start)
    # the same tour as solve_mission's goal=None
    alone = solve_mission(spec.start, None, spec.targets, spec.vehicle.radius,
                          samples=spec.samples)
    assert back.length == pytest.approx(alone.length, rel=1e-12)


def test_missing_targets(tmp_path):
    text = BASE[:BASE.index("[[targets]]")] + BASE[BASE.index("[planner]"):]
    assert "missing" in refused(tmp_path, text, "targets")
    assert "empty array" in refused(tmp_path, "targets = []\n" + text, "targets")


@pytest.mark.parametrize("old, key", [
    ('y = "0 m"\nheading', "start.y"),
    ('x = "1 km"\n', "goal.x"),
    ('heading = "90 deg"\n', "start.heading"),
    ('course = "180 deg"\n', "goal.heading"),
    ('x = "900 m"\ny = "-400 m"\n', "targets[1].x"),
])
def test_missing_key(tmp_path, old, key):
    new = "heading" if old.endswith("heading") else ""
    message = refused(tmp_path, edit(BASE, old, new), key)
    assert "missing" in message


def test_missing_radius(tmp_path):
    message = refused(tmp_path, edit(BASE, 'radius = "150 m"\n', ""), "vehicle.radius")
    assert "turn_rate" in message and "bank_angle" in message


@pytest.mark.parametrize("source", ['turn_rate = "12 deg/s"', 'bank_angle = "20 deg"'])
def test_speed_needed_for_the_radius(tmp_path, source):
    text = edit(BASE, 'radius = "150 m"\nspeed = "18 m/s"', source)
    refused(tmp_path, text, "vehicle.speed", "missing")


@pytest.mark.parametrize("extra", ['turn_rate = "12 deg/s"', 'bank_angle = "20 deg"'])
def test_radius_given_twice(tmp_path, extra):
    refused(tmp_path, edit(BASE, 'radius = "150 m"', f'radius = "150 m"\n{extra}'),
            "vehicle.", "only one of radius, turn_rate, bank_angle")


def test_turn_rate_and_bank_angle(tmp_path):
    text = edit(BASE, 'radius = "150 m"', 'turn_rate = "12 deg/s"\nbank_angle = "20 deg"')
    refused(tmp_path, text, "vehicle.bank_angle", "only one of")


@pytest.mark.parametrize("bank", ["0 deg", "90 deg", "-10 deg", "2 rad"])
def test_bank_angle_out_of_range(tmp_path, bank):
    text = edit(BASE, 'radius = "150 m"', f'bank_angle = "{bank}"')
    refused(tmp_path, text, "vehicle.bank_angle", "between 0 and 90")


@pytest.mark.parametrize("old, new, key, expected", [
    ('radius = "150 m"', "radius = true", "vehicle.radius", "boolean"),
    ('name = "A"', "name = 5", "targets[0].name", "string"),
    ('name = "A"', 'name = ""', "targets[0].name", "non-empty"),
    ("samples = 36", 'samples = "36"', "planner.samples", "integer"),
    ("samples = 36", "samples = 36.0", "planner.samples", "integer"),
    ("samples = 36", "samples = 3", "planner.samples", "from 4 to"),
    ("samples = 36", "samples = true", "planner.samples", "integer"),
    ('words = "all"', "words = 3", "planner.words", "string"),
    ('words = "all"', 'refine = "yes"', "planner.refine", "true or false"),
    ('depart = "-50 m"', 'depart = "-50 m"\nwindow = "10 deg"', "targets[1].window",
     "two angles"),
    ('depart = "-50 m"', 'depart = "-50 m"\nwindow = ["10 deg"]', "targets[1].window",
     "two angles"),
    ('depart = "-50 m"', 'depart = "-50 m"\nwindow = ["10 deg", 80]', "targets[1].window[1]",
     "no unit"),
    ('y = "0 m"\nheading', 'y = 2024-01-01\nheading', "start.y", "date"),
    ('y = "0 m"\nheading', 'y = ["0 m"]\nheading', "start.y", "array"),
    ('y = "0 m"\nheading', 'y = {m = 0}\nheading', "start.y", "table"),
])
def test_wrong_type(tmp_path, old, new, key, expected):
    assert expected in refused(tmp_path, edit(BASE, old, new), key)


@pytest.mark.parametrize("table", ["vehicle", "start", "planner"])
def test_table_of_wrong_type(tmp_path, table):
    # A key/value before the first table header is top-level; the real table goes away.
    start = BASE.index(f"[{table}]")
    end = BASE.find("\n\n", start)
    text = BASE[:start] + (BASE[end + 2:] if end >= 0 else "")
    assert "table" in refused(tmp_path, f"{table} = [1, 2]\n" + text, table)


def test_targets_of_wrong_type(tmp_path):
    text = BASE.replace("[[targets]]", "[targets.x]", 1)
    text = text[:text.index("[[targets]]")] + text[text.index("[planner]"):]
    refused(tmp_path, text, "targets", "[[targets]] tables")


def test_unknown_word(tmp_path):
    refused(tmp_path, edit(BASE, 'words = "all"', 'words = "lsx"'), "planner.words", "lsx")


@pytest.mark.parametrize("where, old", [("start", 'heading = "90 deg"'),
                                        ("goal", 'course = "180 deg"')])
def test_heading_and_course_together(tmp_path, where, old):
    text = edit(BASE, old, 'heading = "90 deg"\ncourse = "0 deg"')
    refused(tmp_path, text, f"{where}.course", "only one of heading, course")


@pytest.mark.parametrize("extra", [
    'heading = "1 deg"\ncourse = "1 deg"',
    'course = "1 deg"\nwindow = ["1 deg", "2 deg"]',
    'window = ["1 deg", "2 deg"]\ncourse_window = ["1 deg", "2 deg"]',
])
def test_target_heading_given_twice(tmp_path, extra):
    text = edit(BASE, 'depart = "-50 m"', f'depart = "-50 m"\n{extra}')
    refused(tmp_path, text, "targets[1].", "only one of heading, course, window, course_window")


@pytest.mark.parametrize("old, new, key", [
    ('x = "0 m"\ny = "0 m"\nheading', "lat = 47.0\nlon = 8.0\nheading", "start.lat"),
    ('x = "1 km"\ny = "0 m"', "lat = 47.0\nlon = 8.0", "goal.lat"),
    ('x = "500 m"\ny = "600 m"', "lat = 47.0\nlon = 8.0", "targets[0].lat"),
])
def test_latlon_without_origin(tmp_path, old, new, key):
    message = refused(tmp_path, edit(BASE, old, new), key)
    assert "`origin`" in message


def test_latlon_problems(tmp_path):
    refused(tmp_path, edit(GEO, "lon = 8.60", ""), "targets[0].lon", "missing")
    refused(tmp_path, edit(GEO, "lat = 47.36", "lat = 97.36"), "targets[0].lat", "[-90, 90]")
    refused(tmp_path, edit(GEO, "lon = 8.56", 'lon = "8.56 deg"'), "start.lon",
            "number of degrees")
    refused(tmp_path, edit(GEO, "lon = 8.60", 'lon = 8.60\nx = "1 m"'), "targets[0].",
            "not both")
    refused(tmp_path, edit(GEO, "lon = 8.54\n", ""), "origin.lon", "missing")
    refused(tmp_path, edit(GEO, "lon = 8.54", "lon = 200.0"), "origin.lon", "[-180, 180]")
    refused(tmp_path, edit(GEO, "lat = 47.37", 'lat = "47.37"'), "origin.lat", "string")
    refused(tmp_path, edit(GEO, 'alt = "408 m"', "alt = 408"), "origin.alt", "no unit")


@pytest.mark.parametrize("approach, depart", [("10 m", "-20 m"), ("-1 m", "0 m"),
                                              (None, "-1 m")])
def test_negative_constraint_segment(tmp_path, approach, depart):
    lines = "" if approach is None else f'approach = "{approach}"\n'
    text = edit(BASE, 'approach = "200 m"\ndepart = "-50 m"\n', lines + f'depart = "{depart}"\n')
    message = refused(tmp_path, text, "targets[1].approach", "targets[1].depart")
    assert ">= 0" in message


def test_duplicate_names(tmp_path):
    refused(tmp_path, edit(BASE, 'name = "B"', 'name = "A"'), "targets[1].name",
            "targets[0]")


def test_toml_syntax_error_names_file_and_line(tmp_path):
    text = edit(BASE, 'speed = "18 m/s"', 'speed = "18 m/s')
    message = refused(tmp_path, text)
    assert "line 3" in message and "invalid TOML" in message
    message = refused(tmp_path, edit(BASE, "[goal]", "[goal"))
    assert "line 11" in message


def test_unreadable_files(tmp_path):
    missing = tmp_path / "nope.toml"
    with pytest.raises(MissionFileError, match=re.escape(str(missing))):
        load_mission(missing)
    bad = tmp_path / "latin1.toml"
    bad.write_bytes(BASE.replace("name = \"A\"", "name = \"Z\xfcrich\"").encode("latin-1"))
    with pytest.raises(MissionFileError, match="UTF-8"):
        load_mission(bad)


def test_errors_name_the_file_as_given(tmp_path, monkeypatch):
    monkeypatch.chdir(tmp_path)
    write(tmp_path, edit(BASE, 'radius = "150 m"', "radius = 150"), "sortie.toml")
    with pytest.raises(MissionFileError) as info:
        load_mission("sortie.toml")
    assert str(info.value).startswith("sortie.toml: vehicle.radius: ")


@pytest.mark.skipif(sys.version_info >= (3, 11), reason="the tomli backport is for 3.10")
def test_tomli_on_old_pythons():  # pragma: no cover
    import tomli  # noqa: F401
