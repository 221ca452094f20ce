"""Quantities with units (dubtour.units): SI values, refusals naming the field, radius helpers."""

import doctest
import math

import numpy as np
import pytest
from hypothesis import given
from hypothesis import strategies as st

from dubtour import units
from dubtour.errors import InvalidParameterError, InvalidQuantityError
from dubtour.units import (
    parse_angle,
    parse_length,
    parse_quantity,
    parse_speed,
    parse_turn_rate,
    radius_from_bank_angle,
    radius_from_turn_rate,
)

# Values from the unit definitions (international foot and miles, 1 kn = 1852 m / h).
KNOWN = [
    (parse_length, "1.2 km", 1200.0),
    (parse_length, "350 m", 350.0),
    (parse_length, "2 nmi", 3704.0),
    (parse_length, "1000 ft", 304.8),
    (parse_length, "1 mi", 1609.344),
    (parse_length, "-0.5 km", -500.0),
    (parse_length, "1e3 m", 1000.0),
    (parse_length, ".25 km", 250.0),
    (parse_speed, "18 m/s", 18.0),
    (parse_speed, "36 km/h", 10.0),
    (parse_speed, "65 km/h", 65.0 / 3.6),
    (parse_speed, "35 kn", 35.0 * 1852.0 / 3600.0),
    (parse_speed, "35 kt", 35.0 * 1852.0 / 3600.0),
    (parse_angle, "25 deg", 25.0 * math.pi / 180.0),
    (parse_angle, "180 deg", math.pi),
    (parse_angle, "0.4 rad", 0.4),
    (parse_angle, "90°", math.pi / 2),
    (parse_turn_rate, "12 deg/s", 12.0 * math.pi / 180.0),
    (parse_turn_rate, "0.2 rad/s", 0.2),
]


def test_docstring_examples():
    assert doctest.testmod(units, raise_on_error=False).failed == 0


@pytest.mark.parametrize(("parse", "text", "si"), KNOWN)
def test_known_quantities_in_si(parse, text, si):
    assert parse(text, "field") == pytest.approx(si, rel=1e-15, abs=0)


@pytest.mark.parametrize("text", ["18m/s", "  18   m/s  ", "18\tm/s", "+18 m/s", "18.0 m/s"])
def test_spacing_and_sign_variants(text):
    assert parse_speed(text, "speed") == 18.0


@given(st.floats(allow_nan=False, allow_infinity=False, min_value=-1e12, max_value=1e12))
def test_any_written_number_reads_back(x):
    assert parse_length(f"{x!r} km", "approach") == x * 1000.0


@pytest.mark.parametrize("value", [350, 350.0, "350", " 350 "])
def test_bare_number_is_refused_naming_field_value_and_units(value):
    with pytest.raises(InvalidQuantityError) as err:
        parse_length(value, "approach")
    msg = str(err.value)
    assert msg.startswith("approach:")
    assert "350" in msg
    for unit in ("m", "km", "ft", "nmi"):
        assert unit in msg.split(";")[-1]


@pytest.mark.parametrize(
    ("parse", "text", "kind_units"),
    [
        (parse_length, "3 furlongs", ("m", "km", "ft", "nmi")),
        (parse_speed, "18 mps", ("m/s", "km/h", "kn")),
        (parse_speed, "18 m", ("m/s", "km/h", "kn")),  # a length where a speed belongs
        (parse_angle, "25 grad", ("deg", "rad")),
        (parse_turn_rate, "12 deg", ("deg/s", "rad/s")),  # an angle where a rate belongs
        (parse_turn_rate, "12 DEG/S", ("deg/s", "rad/s")),
    ],
)
def test_unknown_unit_lists_the_accepted_ones(parse, text, kind_units):
    with pytest.raises(InvalidQuantityError) as err:
        parse(text, "vehicle.thing")
    msg = str(err.value)
    assert msg.startswith("vehicle.thing:")
    assert repr(text) in msg
    listed = msg.rsplit("accepted units:", 1)[1]
    for unit in kind_units:
        assert unit in [u.strip() for u in listed.split(",")]


@pytest.mark.parametrize("value", [None, True, [18, "m/s"], {"value": 18}, "", "m/s", "fast"])
def test_non_quantities_are_refused(value):
    with pytest.raises(InvalidQuantityError, match=r"^speed: "):
        parse_speed(value, "speed")


def test_overflow_is_not_finite():
    with pytest.raises(InvalidQuantityError, match="not finite"):
        parse_length("1e400 m", "radius")


def test_positive_option():
    assert parse_speed("1 kn", "speed", positive=True) > 0
    for text in ("0 m/s", "-3 m/s"):
        with pytest.raises(InvalidQuantityError, match=r"^speed: must be positive"):
            parse_speed(text, "speed", positive=True)


def test_unknown_kind():
    with pytest.raises(InvalidParameterError, match="kind"):
        parse_quantity("1 m", "mass", "payload")


def test_quantity_error_is_a_parameter_error_and_a_value_error():
    assert issubclass(InvalidQuantityError, InvalidParameterError)
    assert issubclass(InvalidQuantityError, ValueError)


def test_radius_from_turn_rate_closes_the_circle():
    # Flying at v and turning at w, one full turn takes 2 pi / w and covers 2 pi r.
    v, w = parse_speed("18 m/s"), parse_turn_rate("12 deg/s")
    r = radius_from_turn_rate(v, w)
    assert isinstance(r, float)
    assert 2 * math.pi * r == pytest.approx(v * (2 * math.pi / w), rel=1e-15)


def test_radius_from_bank_angle_balances_lift():
    # In a level coordinated turn the centripetal acceleration is g tan(bank).
    v, bank = parse_speed("65 km/h"), parse_angle("25 deg")
    r = radius_from_bank_angle(v, bank)
    assert v**2 / r == pytest.approx(9.80665 * math.tan(bank), rel=1e-14)
    # 45 degrees and v = sqrt(100 g): radius 100 m exactly.
    assert radius_from_bank_angle(math.sqrt(100 * 9.80665), math.pi / 4) == pytest.approx(100.0)
    assert radius_from_bank_angle(10.0, math.pi / 4, g=1.0) == pytest.approx(100.0)


def test_radius_helpers_broadcast():
    r = radius_from_bank_angle(np.array([10.0, 20.0]), np.radians([30.0, 30.0]))
    assert r.shape == (2,) and r[1] == pytest.approx(4 * r[0])
    assert radius_from_turn_rate(np.array([10.0, 20.0]), 0.5).tolist() == [20.0, 40.0]


@pytest.mark.parametrize("bank", [0.0, math.pi / 2, -0.1, 2.0, math.nan, math.inf])
def test_bank_angle_outside_zero_to_ninety_is_refused(bank):
    with pytest.raises(InvalidParameterError, match=r"^bank_angle: .*between 0 and 90 deg"):
        radius_from_bank_angle(18.0, bank)


@pytest.mark.parametrize(
    ("speed", "rate", "field"),
    [(0.0, 0.2, "speed"), (-1.0, 0.2, "speed"), (18.0, 0.0, "turn_rate"),
     (18.0, math.nan, "turn_rate"), ("fast", 0.2, "speed")],
)
def test_radius_from_turn_rate_refuses_non_positive(speed, rate, field):
    with pytest.raises(InvalidParameterError, match=rf"^{field}: "):
        radius_from_turn_rate(speed, rate)
