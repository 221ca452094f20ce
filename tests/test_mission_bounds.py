"""Mission files: magnitudes that cannot be flown or stored are refused by key, distant
geographic missions are refused (or warned about) with the reason measured here, and swapped
latitude/longitude get a hint."""

from __future__ import annotations

import math

import numpy as np
import pytest
from click.testing import CliRunner

from dubtour.cli import main
from dubtour.errors import MissionFileError
from dubtour.geo import LocalFrame
from dubtour.mission_file import MAX_DISTANCE, WARN_DISTANCE, load_mission

BASE = {
    "vehicle": 'radius = "80 m"\nspeed = "20 m/s"\naltitude = "120 m"',
    "origin": "lat = 47.0\nlon = 8.0",
    "start": 'x = "0 m"\ny = "0 m"\nheading = "90 deg"',
    "goal": 'x = "0 m"\ny = "-200 m"\nheading = "270 deg"',
    "targets": 'x = "400 m"\ny = "300 m"\napproach = "50 m"',
    "planner": "samples = 16",
}


def write(tmp_path, **tables):
    parts = []
    for name, body in {**BASE, **tables}.items():
        if body is None:
            continue
        parts.append(f"[[{name}]]" if name == "targets" else f"[{name}]")
        parts.append(body)
    path = tmp_path / "m.toml"
    path.write_text("\n".join(parts) + "\n", encoding="utf-8")
    return path


def refused(tmp_path, key, *texts, **tables):
    with pytest.raises(MissionFileError) as err:
        load_mission(write(tmp_path, **tables))
    message = str(err.value)
    assert f": {key}: " in message, message
    for text in texts:
        assert text in message, message
    return message


@pytest.mark.parametrize("vehicle, key", [
    ('radius = "1e200 m"', "vehicle.radius"),
    ('radius = "1001 km"', "vehicle.radius"),
    ('speed = "20 m/s"\nbank_angle = "1e-300 deg"', "vehicle.bank_angle"),
    ('speed = "20 m/s"\nturn_rate = "1e-300 deg/s"', "vehicle.turn_rate"),
    ('speed = "1e300 m/s"\nturn_rate = "10 deg/s"', "vehicle.speed"),
    ('radius = "80 m"\nspeed = "1e-300 m/s"', "vehicle.speed"),
    ('radius = "80 m"\naltitude = "1e200 m"', "vehicle.altitude"),
])
def test_vehicle_magnitudes(tmp_path, vehicle, key):
    refused(tmp_path, key, vehicle=vehicle)


def test_origin_altitude(tmp_path):
    refused(tmp_path, "origin.alt", origin='lat = 47.0\nlon = 8.0\nalt = "-1e9 m"')


@pytest.mark.parametrize("samples", [2 ** 63 - 1, 2049, 3])
def test_samples(tmp_path, samples):
    refused(tmp_path, "planner.samples", "2,048", planner=f"samples = {samples}")


@pytest.mark.parametrize("targets, key", [
    ('x = "1e9 m"\ny = "0 m"', "targets[0]"),
    ('x = "15000 km"\ny = "0 m"', "targets[0]"),
    ('x = "999.99 km"\ny = "0 m"\napproach = "100 m"', "targets[0]"),  # its segment
    ('lat = -47.0\nlon = -172.0', "targets[0]"),  # the antipode
])
def test_targets_too_far(tmp_path, targets, key):
    message = refused(tmp_path, key, "1,000 km", targets=targets)
    assert "swapped" not in message


def test_local_missions_too(tmp_path):
    refused(tmp_path, "targets[0]", "flat", origin=None, targets='x = "0 m"\ny = "2000 km"')


def test_swapped_origin_gets_a_hint(tmp_path):
    # the origin's latitude and longitude swapped: a 5,800 km mission
    message = refused(tmp_path, "targets[0]", "origin.lat and origin.lon swapped",
                      origin="lat = 8.54\nlon = 47.37",
                      start='lat = 47.37\nlon = 8.54\nheading = "90 deg"',
                      goal='lat = 47.371\nlon = 8.54\nheading = "0 deg"',
                      targets="lat = 47.372\nlon = 8.541")
    assert "5,8" in message or "5,7" in message or "5,6" in message


def test_swapped_target_gets_a_hint(tmp_path):
    refused(tmp_path, "targets[0]", "targets[0].lat and targets[0].lon swapped",
            origin="lat = 47.37\nlon = 8.54", targets="lat = 8.541\nlon = 47.372")


def test_distant_geographic_mission_warns(tmp_path):
    spec = load_mission(write(tmp_path, targets='x = "300 km"\ny = "0 m"'))
    assert len(spec.warnings) == 1 and "targets[0]" in spec.warnings[0]
    assert "0.037 %" in spec.warnings[0]
    near = load_mission(write(tmp_path))
    assert near.warnings == ()
    local = load_mission(write(tmp_path, origin=None, targets='x = "300 km"\ny = "0 m"'))
    assert local.warnings == ()


def test_plan_prints_the_warning(tmp_path):
    path = write(tmp_path, targets='x = "250 km"\ny = "0 m"', planner="samples = 8")
    res = CliRunner().invoke(main, ["plan", str(path), "--out", str(tmp_path / "o"),
                                    "--format", "json"])
    assert res.exit_code == 0, res.output
    assert "warning: " in res.output and "targets[0] lies 250 km" in res.output


def test_tiny_spacing_is_refused_by_name(tmp_path):
    res = CliRunner().invoke(main, ["plan", str(write(tmp_path)), "--out",
                                    str(tmp_path / "o"), "--spacing", "1e-9 m"])
    assert res.exit_code == 2
    assert "--spacing" in res.output and "1,000,000" in res.output
    assert not (tmp_path / "o").exists()


def test_the_bound_measured():
    """Why 1,000 km: the round trip local -> lat/lon -> local is not the limit (it closes to
    1e-7 m out to 15,000 km), the projection's shrinking across the radial direction is:
    0.41 % at 1,000 km, measured here on the ellipsoid."""
    pyproj = pytest.importorskip("pyproj")
    frame = LocalFrame(47.0, 8.0)
    az = np.linspace(0.0, 2 * np.pi, 721)
    for d in (1e5, MAX_DISTANCE, 1.5e7):
        x, y = d * np.sin(az), d * np.cos(az)
        x2, y2 = frame.from_latlon(*frame.to_latlon(x, y))
        assert np.max(np.hypot(x2 - x, y2 - y)) < 1e-6
    geod = pyproj.Geod(ellps="WGS84")
    for d, low, high in ((WARN_DISTANCE, 1.2e-4, 2.2e-4), (MAX_DISTANCE, 3.5e-3, 4.8e-3)):
        # a 100 m step across the radial direction, d east of the origin
        (la1, lo1), (la2, lo2) = frame.to_latlon(d, -50.0), frame.to_latlon(d, 50.0)
        ground = geod.inv(lo1, la1, lo2, la2)[2]
        assert low < 1.0 - ground / 100.0 < high
        assert math.isclose(1.0 - ground / 100.0,
                            1.0 - math.sin(d / 6.371e6) / (d / 6.371e6), rel_tol=0.2)
