"""The geographic edge (dubtour.geo): local metres <-> lat/lon, compass headings.

The oracle is pyproj's geodesic solver (Karney), used directly: an azimuthal equidistant frame
puts local (x, y) at geodesic distance hypot(x, y) and azimuth atan2(x, y) from the origin.
"""

import doctest
import math
import subprocess
import sys

import numpy as np
import pytest
from hypothesis import given
from hypothesis import strategies as st

pyproj = pytest.importorskip("pyproj")

from dubtour import geo  # noqa: E402
from dubtour.errors import InvalidParameterError  # noqa: E402
from dubtour.geo import LocalFrame, compass_heading_deg, heading_from_compass_deg  # noqa: E402

GEOD = pyproj.Geod(ellps="WGS84")

ORIGINS = [
    (0.0, 0.0),
    (47.3977, 8.5456),  # Zurich
    (-33.8688, 151.2093),  # Sydney
    (78.2232, 15.6267),  # Longyearbyen, high latitude
    (89.9, -45.0),  # near the north pole
    (-89.5, 120.0),  # near the south pole
    (64.8378, 179.99),  # just west of the antimeridian
    (-16.5, -179.95),  # just east of it
]


def ring(radii=(1.0, 1e3, 5e4, 1e5), n=36):
    th = np.linspace(0.0, 2 * np.pi, n, endpoint=False)
    r = np.asarray(radii)[:, None]
    return (r * np.cos(th)).ravel(), (r * np.sin(th)).ravel()


def test_docstring_examples():
    assert doctest.testmod(geo, raise_on_error=False).failed == 0


@pytest.mark.parametrize(("lat0", "lon0"), ORIGINS)
def test_round_trip_local_latlon_local_to_a_millimetre_at_100_km(lat0, lon0):
    frame = LocalFrame(lat0, lon0)
    x, y = ring()
    lat, lon = frame.to_latlon(x, y)
    assert np.all(np.abs(lat) <= 90) and np.all(np.abs(lon) <= 180)
    x2, y2 = frame.from_latlon(lat, lon)
    assert np.max(np.hypot(x2 - x, y2 - y)) < 1e-3


@pytest.mark.parametrize(("lat0", "lon0"), ORIGINS)
def test_local_coordinates_are_geodesic_distance_and_azimuth_from_origin(lat0, lon0):
    frame = LocalFrame(lat0, lon0)
    x, y = ring()
    lat, lon = frame.to_latlon(x, y)
    az, _, dist = GEOD.inv(np.full_like(lon, lon0), np.full_like(lat, lat0), lon, lat)
    xg = dist * np.sin(np.radians(az))
    yg = dist * np.cos(np.radians(az))
    assert np.max(np.hypot(xg - x, yg - y)) < 1e-6


@pytest.mark.parametrize(("lat0", "lon0"), ORIGINS)
def test_round_trip_latlon_local_latlon(lat0, lon0):
    frame = LocalFrame(lat0, lon0)
    # Points placed by the geodesic solver, not by the frame.
    az = np.linspace(0.0, 360.0, 24, endpoint=False)
    start_lon, start_lat = np.full_like(az, lon0), np.full_like(az, lat0)
    lon, lat, _ = GEOD.fwd(start_lon, start_lat, az, np.full_like(az, 8e4))
    x, y = frame.from_latlon(lat, lon)
    assert np.allclose(np.hypot(x, y), 8e4, atol=1e-6, rtol=0)
    lat2, lon2 = frame.to_latlon(x, y)
    _, _, miss = GEOD.inv(lon, lat, lon2, lat2)
    assert np.max(miss) < 1e-3


def test_known_lengths_of_a_degree():
    frame = LocalFrame(0.0, 0.0)
    # The equator is a geodesic: one degree of longitude is a * pi / 180 with a = 6378137 m.
    lat, lon = frame.to_latlon(6378137.0 * math.pi / 180.0, 0.0)
    assert lat == pytest.approx(0.0, abs=1e-12) and lon == pytest.approx(1.0, abs=1e-12)
    # The first degree of latitude from the equator on WGS 84 is 110.574 km (tables give it
    # to the metre; 1e-5 degree is 1.1 m).
    lat, lon = frame.to_latlon(0.0, 110574.0)
    assert lat == pytest.approx(1.0, abs=1e-5) and lon == 0.0


def test_north_is_larger_latitude_east_is_larger_longitude():
    frame = LocalFrame(47.0, 8.0)
    lat_n, lon_n = frame.to_latlon(0.0, 1000.0)
    lat_e, lon_e = frame.to_latlon(1000.0, 0.0)
    assert lat_n > 47.0 and lon_n == pytest.approx(8.0, abs=1e-12)
    assert lon_e > 8.0 and lat_e == pytest.approx(47.0, abs=1e-5)
    lat_s, lon_w = frame.to_latlon(-1000.0, -1000.0)
    assert lat_s < 47.0 and lon_w < 8.0


def test_antimeridian_wraps_longitude_and_comes_back():
    frame = LocalFrame(64.8, 179.99)
    lat, lon = frame.to_latlon(np.array([-5000.0, 5000.0]), np.array([0.0, 0.0]))
    assert 179.0 < lon[0] < 179.99 and -180.0 < lon[1] < -179.0
    x, y = frame.from_latlon(lat, lon)
    assert np.allclose(x, [-5000.0, 5000.0], atol=1e-6) and np.allclose(y, 0.0, atol=1e-6)
    # Longitudes given past 180 mean the same place.
    assert np.allclose(frame.from_latlon(lat[1], lon[1] + 360.0), (x[1], y[1]), atol=1e-6)


def test_origin_longitude_past_180_is_normalised():
    assert LocalFrame(10.0, 190.0).lon0 == pytest.approx(-170.0)


def test_scalars_answer_floats_and_arrays_answer_arrays():
    frame = LocalFrame(10.0, 20.0)
    lat, lon = frame.to_latlon(1.0, 2.0)
    assert isinstance(lat, float) and isinstance(lon, float)
    lat, lon = frame.to_latlon(np.zeros((2, 3)), 0.0)
    assert lat.shape == (2, 3) and lon.shape == (2, 3)


@pytest.mark.parametrize(
    ("theta", "compass"),
    [(0.0, 90.0), (math.pi / 2, 0.0), (math.pi, 270.0), (-math.pi / 2, 180.0),
     (3 * math.pi / 2, 180.0), (math.pi / 4, 45.0), (-math.pi / 4, 135.0),
     (3 * math.pi / 4, 315.0), (2 * math.pi, 90.0), (5 * math.pi / 2, 0.0)],
)
def test_compass_of_known_headings(theta, compass):
    got = compass_heading_deg(theta)
    assert 0.0 <= got < 360.0
    assert math.cos(math.radians(got - compass)) == pytest.approx(1.0, abs=1e-15)
    back = heading_from_compass_deg(compass)
    assert 0.0 <= back < 2 * math.pi
    assert (math.cos(back), math.sin(back)) == pytest.approx((math.cos(theta), math.sin(theta)),
                                                              abs=1e-12)


def test_compass_stays_below_360():
    just_left_of_north = np.nextafter(math.pi / 2, 4.0)
    assert 0.0 <= compass_heading_deg(just_left_of_north) < 360.0
    assert compass_heading_deg(np.array([math.pi / 2 + 1e-17, math.pi / 2])).max() < 360.0


@given(st.floats(min_value=-1e4, max_value=1e4, allow_nan=False))
def test_compass_inverse_round_trip(theta):
    back = heading_from_compass_deg(compass_heading_deg(theta))
    assert math.cos(back - theta) == pytest.approx(1.0, abs=1e-12)


def test_compass_vectorised():
    out = compass_heading_deg(np.array([0.0, np.pi / 2]))
    assert out.tolist() == [90.0, 0.0]


@pytest.mark.parametrize(("lat0", "lon0"), [(60.0, 10.0), (-45.0, 170.0), (78.2, 15.6)])
def test_true_heading_along_a_meridian_is_north(lat0, lon0):
    frame = LocalFrame(lat0, lon0)
    # A stretch of the meridian 1 degree east of the origin, placed by latitude/longitude.
    lats = lat0 + np.array([-1e-4, 1e-4])
    x, y = frame.from_latlon(lats, np.full(2, lon0 + 1.0))
    grid = math.atan2(y[1] - y[0], x[1] - x[0])
    true = frame.true_heading_deg(x.mean(), y.mean(), grid)
    assert math.cos(math.radians(true)) == pytest.approx(1.0, abs=1e-9)
    # ...whereas the grid heading there is off by the meridian convergence.
    assert abs(math.sin(math.radians(compass_heading_deg(grid)))) > 1e-3
    back = frame.heading_from_true_deg(x.mean(), y.mean(), 0.0)
    assert math.cos(back - grid) == pytest.approx(1.0, abs=1e-12)


@pytest.mark.parametrize(
    ("lat0", "lon0", "lat", "lon"),
    [(60.0, 10.0, 60.5, 12.0), (89.9, 0.0, 89.95, 40.0), (-70.0, 179.9, -70.2, -179.5)],
)
def test_true_heading_of_a_geodesic_leg(lat0, lon0, lat, lon):
    frame = LocalFrame(lat0, lon0)
    # A 2 m geodesic leg at azimuth 30 from (lat, lon); its azimuth at the midpoint is the
    # answer (near the pole a geodesic turns by a few hundredths of a degree per metre).
    lon_m, lat_m, back_m = GEOD.fwd(lon, lat, 30.0, 1.0)
    lon_e, lat_e, _ = GEOD.fwd(lon, lat, 30.0, 2.0)
    x, y = frame.from_latlon(np.array([lat, lat_m, lat_e]), np.array([lon, lon_m, lon_e]))
    grid = math.atan2(y[2] - y[0], x[2] - x[0])
    true = frame.true_heading_deg(x[1], y[1], grid)
    expected = (back_m + 180.0) % 360.0
    assert true == pytest.approx(expected, abs=1e-6)
    back = frame.heading_from_true_deg(x[1], y[1], expected)
    assert math.cos(back - grid) == pytest.approx(1.0, abs=1e-13)


def test_true_heading_is_grid_heading_at_the_origin():
    frame = LocalFrame(60.0, 10.0)
    h = np.linspace(0.0, 2 * np.pi, 13)
    got = frame.true_heading_deg(0.0, 0.0, h)
    assert np.allclose(np.cos(np.radians(got - compass_heading_deg(h))), 1.0, atol=1e-12)


def test_invalid_input_names_the_field():
    with pytest.raises(InvalidParameterError, match=r"^origin latitude: .*91"):
        LocalFrame(91.0, 0.0)
    with pytest.raises(InvalidParameterError, match=r"^origin longitude: .*nan"):
        LocalFrame(0.0, math.nan)
    frame = LocalFrame(0.0, 0.0)
    with pytest.raises(InvalidParameterError, match=r"^x: .*inf"):
        frame.to_latlon([0.0, math.inf], [0.0, 0.0])
    with pytest.raises(InvalidParameterError, match=r"^latitude: .*95"):
        frame.from_latlon(95.0, 0.0)
    with pytest.raises(InvalidParameterError, match=r"^heading: "):
        compass_heading_deg("north")


def test_importing_dubtour_does_not_import_pyproj():
    code = "import sys, dubtour, dubtour.units, dubtour.export; print('pyproj' in sys.modules)"
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True,
                         check=True)
    assert out.stdout.strip() == "False"
