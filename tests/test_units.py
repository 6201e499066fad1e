import math

import pytest

from granucol.errors import InputError
from granucol.units import STANDARD_GRAVITY_MM_S2, to_internal


@pytest.mark.parametrize(
    ("text", "dimension", "expected"),
    [
        ("3.75 cm", "length", 37.5),
        ("0.15 m", "length", 150.0),
        (37.5, "length", 37.5),
        ("37.5", "length", 37.5),
        ("0.1 MPa", "stress", 0.1),
        ("100 kPa", "stress", 0.1),
        ("1e5 Pa", "stress", 0.1),
        ("37 deg", "angle", 37.0),
        (37, "angle", 37.0),
        (f"{math.pi / 4} rad", "angle", 45.0),
        ("7.25 1/MPa", "inverse_stress", 7.25),
        ("10 N", "force", 10.0),
        ("1 kN", "force", 1000.0),
    ],
)
def test_conversions(text, dimension, expected):
    assert to_internal(text, dimension) == pytest.approx(expected, rel=1e-12)


def test_density_becomes_unit_weight_with_standard_gravity():
    # 0.69 g/cm^3 = 690 kg/m^3; times 9.80665 m/s^2 = 6766.6 N/m^3 = 6.7666e-6 N/mm^3
    expected = 690.0 * (STANDARD_GRAVITY_MM_S2 / 1000.0) * 1e-9
    assert to_internal("0.69 g/cm^3", "unit_weight") == pytest.approx(expected, rel=1e-12)
    assert to_internal("6.766588 kN/m^3", "unit_weight") == pytest.approx(expected, rel=1e-6)


@pytest.mark.parametrize(
    ("text", "dimension"),
    [("0.1 MPa", "length"), ("3 mm", "stress"), ("37 deg", "length"), ("3 mm", "angle"),
     ("abc", "length"), ("", "length"), ("nan mm", "length"), ("1e999", "stress")],
)
def test_bad_values_raise_input_error(text, dimension):
    with pytest.raises(InputError):
        to_internal(text, dimension)
