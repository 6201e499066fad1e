import contextlib
import math
import time

import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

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


# ------------------------------------------------ one number and one unit, never an expression
@pytest.mark.parametrize(
    ("text", "expected"),
    [("36 %", 0.36), ("36%", 0.36), ("0.36 ppm", 3.6e-7), ("28 percent", 0.28),
     ("5 permille", 0.005), ("0.36", 0.36), ("1 mm/mm", 1.0)],
)
def test_percent_and_ppm_are_multipliers(text, expected):
    assert to_internal(text, "dimensionless") == pytest.approx(expected, rel=1e-12)


@pytest.mark.parametrize(
    ("text", "dimension"),
    [("150 %", "length"), ("0.36 ppm", "stress"), ("5 permille", "unit_weight"),
     ("36 %", "angle"), ("37 deg", "dimensionless"), ("0.3 rad", "dimensionless"),
     ("1 mm*rad", "length")],
)
def test_dimensionless_values_and_angles_stay_apart(text, dimension):
    with pytest.raises(InputError):
        to_internal(text, dimension)


@pytest.mark.parametrize(
    ("text", "expected"),
    [("6.8 kN/m^3", 6.8e-6), ("6.8 kN/m**3", 6.8e-6), ("6.8 kN*m^-3", 6.8e-6),
     ("6.8e3 N m^-3", 6.8e-6), ("6.8 N / dm^3", 6.8e-6)],
)
def test_compound_units(text, expected):
    assert to_internal(text, "unit_weight") == pytest.approx(expected, rel=1e-12)
    assert to_internal("2 N/mm**2", "stress") == 2.0
    assert to_internal("7.25 1/MPa", "inverse_stress") == pytest.approx(7.25)
    assert to_internal("1.8 g/cm^3", "density") == pytest.approx(1.8)


@pytest.mark.parametrize(
    "text",
    ["9**9**9 mm", "2**2000 mm", "150 mm + 1 m", "150 mm - 1 m", "2*3 mm", "(150) mm",
     "150 (mm)", "1e9999 mm", "1e400 mm", "mm", "nan mm", "inf mm", "1_000 mm", "0x10 mm",
     "150 mm 3", "1/2 mm", "sqrt(4) mm", "150 mm^1.5", "150 mm^999", "__import__ mm",
     "150 m" + "m" * 200],
)
def test_expressions_and_junk_are_refused_at_once(text):
    started = time.perf_counter()
    with pytest.raises(InputError):
        to_internal(text, "length")
    assert time.perf_counter() - started < 0.5


def test_decimal_comma_is_refused_with_a_reason():
    with pytest.raises(InputError, match="decimal comma"):
        to_internal("37,5 mm", "length")
    with pytest.raises(InputError, match="decimal comma"):
        to_internal("0,36", "dimensionless")


def test_not_a_number_says_so():
    with pytest.raises(InputError, match="not a number"):
        to_internal("a", "dimensionless")


def test_huge_integers_from_a_case_file():
    with pytest.raises(InputError, match="finite"):
        to_internal(10**400, "length")


@pytest.mark.parametrize(("text", "expected"), [
    ("4 mm/s", 4.0), ("4mm/s", 4.0), ("0.4 cm/s", 4.0), ("0.004 m/s", 4.0),
    ("14.4 m/h", 4.0), ("4", 4.0),  # a plain number is in mm/s
])
def test_speed_is_a_length_per_time_in_mm_per_s(text, expected):
    assert to_internal(text, "speed") == pytest.approx(expected, rel=1e-12)


@pytest.mark.parametrize(("text", "word"), [("4 mm", "a length"), ("4 s", "a time"),
                                            ("4 mm/s^2", "dimension")])
def test_a_speed_key_refuses_other_dimensions(text, word):
    with pytest.raises(InputError, match=f"expected a speed.*{word}"):
        to_internal(text, "speed")


# the fuzz: well-formed values against an independent table of unit factors, damaged values,
# and arbitrary text; every outcome is the right quantity or an InputError, each in a moment
UNITS = {  # unit text -> (dimension, factor to the internal unit)
    "": ("any", 1.0), "mm": ("length", 1.0), "cm": ("length", 10.0), "m": ("length", 1e3),
    "um": ("length", 1e-3), "MPa": ("stress", 1.0), "kPa": ("stress", 1e-3),
    "Pa": ("stress", 1e-6), "N/mm^2": ("stress", 1.0), "N/mm**2": ("stress", 1.0),
    "N": ("force", 1.0), "kN": ("force", 1e3), "deg": ("angle", 1.0),
    "rad": ("angle", 180.0 / math.pi), "%": ("dimensionless", 0.01),
    "percent": ("dimensionless", 0.01), "ppm": ("dimensionless", 1e-6),
    "permille": ("dimensionless", 1e-3), "1/MPa": ("inverse_stress", 1.0),
    "1/kPa": ("inverse_stress", 1e3), "kN/m^3": ("unit_weight", 1e-6),
    "N/mm^3": ("unit_weight", 1.0), "s": ("time", 1.0), "min": ("time", 60.0),
    "kg": ("mass", 1e3), "g": ("mass", 1.0),
    "mm/s": ("speed", 1.0), "m/s": ("speed", 1e3), "km/h": ("speed", 1e6 / 3600),
}
FUZZ_DIMENSIONS = ["length", "stress", "force", "angle", "dimensionless", "inverse_stress",
                   "unit_weight", "time", "mass", "speed"]


def _number_texts():
    mantissa = st.one_of(
        st.integers(min_value=0, max_value=10**6).map(str),
        st.floats(min_value=0, max_value=1e6, allow_nan=False).map(repr),
        st.integers(0, 999).map(lambda i: f".{i}"), st.integers(0, 999).map(lambda i: f"{i}."),
    )
    exponent = st.one_of(st.just(""), st.integers(-400, 400).map(lambda e: f"e{e}"))
    sign = st.sampled_from(["", "-", "+"])
    return (st.tuples(sign, mantissa, exponent).map("".join)
            .filter(lambda t: "inf" not in t and t.lower().count("e") <= 1))


def _expected(number_text: str, unit: str, dimension: str):
    """The right value, or None where an InputError is right."""
    unit_dimension, factor = UNITS[unit]
    if unit_dimension not in ("any", dimension):
        return None
    value = float(number_text) * factor
    return value if math.isfinite(value) else None


@settings(max_examples=300, deadline=1000)
@given(number=_number_texts(), unit=st.sampled_from(sorted(UNITS)),
       space=st.sampled_from(["", " ", "  "]), dimension=st.sampled_from(FUZZ_DIMENSIONS))
def test_fuzz_well_formed_values(number, unit, space, dimension):
    text = f"{number}{space if unit else ''}{unit}"
    expected = _expected(number, unit, dimension)
    if unit.startswith("1/") and not space:
        expected = None  # "01/MPa": which digits are the number? refused, never guessed
    # timed: a parse, not what a first parse of a unit builds once (pint's caches, lazy
    # imports of the error path), which took 0.8 s once on 2 loaded cores
    with contextlib.suppress(InputError):
        to_internal(text, dimension)
    started = time.perf_counter()
    if expected is None:
        with pytest.raises(InputError):
            to_internal(text, dimension)
    else:
        assert to_internal(text, dimension) == pytest.approx(expected, rel=1e-9, abs=1e-300)
    assert time.perf_counter() - started < 0.5


DAMAGE = [" + 1 m", " - 1 mm", "**9**9", "**2000", " * 2", "/0", " (mm)", ",5", "e99999",
          " 3", " mm + 1", "**9**9**9", "1,000", ";", " # x", "==", "[0]", "'", "\\", "\x00"]


@settings(max_examples=300, deadline=1000)
@given(number=_number_texts(), unit=st.sampled_from(sorted(UNITS)),
       damage=st.sampled_from(DAMAGE), where=st.sampled_from(["end", "middle", "start"]),
       dimension=st.sampled_from(FUZZ_DIMENSIONS))
def test_fuzz_damaged_values_are_refused(number, unit, damage, where, dimension):
    parts = {"end": (number, " ", unit, damage), "middle": (number, damage, " ", unit),
             "start": (damage, " ", number, " ", unit)}[where]
    text = "".join(parts)
    started = time.perf_counter()
    with pytest.raises(InputError):
        to_internal(text, dimension)
    assert time.perf_counter() - started < 0.5


@settings(max_examples=500, deadline=1000)
@given(text=st.text(alphabet="0123456789.,eE+-*/^() %mkNMPagdrs_x \t", max_size=40),
       dimension=st.sampled_from(FUZZ_DIMENSIONS))
def test_fuzz_any_text_is_a_quantity_or_input_error(text, dimension):
    started = time.perf_counter()
    try:
        value = to_internal(text, dimension)
    except InputError:
        pass
    else:
        assert math.isfinite(value)
        assert not any(c in text for c in "(),")  # never an expression, never a comma
    assert time.perf_counter() - started < 0.5


def test_a_number_is_never_split_into_a_unit():
    with pytest.raises(InputError):
        to_internal("11/MPa", "inverse_stress")  # not 1 x 1/MPa
    assert to_internal("11 1/MPa", "inverse_stress") == 11.0
    with pytest.raises(InputError, match="comma"):
        to_internal("1,000 mm", "length")
