"""The one place where quantities with units are parsed (pint).

Internal units are N, mm, MPa (= N/mm^2), s (and mm/s for a speed); angles are degrees at the
edges (case files, CLI, JSON) and radians inside the mechanics.
A plain number is taken to be in the internal unit of its dimension.
A value is one number (read here) and one unit (read by pint); nothing in
it is evaluated as an expression.

pint (and its registry) is imported on the first value whose unit is not one of the
common spellings in :data:`_COMMON`: a case file in internal units or with the usual
units ("37.5 mm", "0.1 MPa", "37 deg") is read without it, so that commands start fast.
Each of those conversions multiplies by pint's own factor (a test checks they agree).
"""

from __future__ import annotations

import math
import re
from functools import lru_cache
from typing import TYPE_CHECKING, Any

from granucol.errors import InputError

#: internal unit and a human word for each dimension a case key may carry
DIMENSIONS: dict[str, tuple[str, str]] = {
    "length": ("mm", "a length"),
    "stress": ("MPa", "a stress"),
    "force": ("N", "a force"),
    "unit_weight": ("N/mm**3", "a unit weight (force/volume or density)"),
    "angle": ("deg", "an angle"),
    "inverse_stress": ("1/MPa", "an inverse stress"),
    "time": ("s", "a time"),
    "volume": ("mm**3", "a volume"),
    "mass": ("g", "a mass"),
    "density": ("g/cm**3", "a density"),
    "flow_rate": ("mm**3/s", "a flow rate"),
    "stiffness": ("N/mm", "a stiffness (force/length)"),
    "speed": ("mm/s", "a speed (length/time)"),
    "dimensionless": ("", "a number"),
}

#: how internal units are spelled to users
UNIT_LABEL = {
    "length": "mm",
    "stress": "MPa",
    "force": "N",
    "unit_weight": "N/mm^3",
    "angle": "deg",
    "inverse_stress": "1/MPa",
    "time": "s",
    "volume": "mm^3",
    "mass": "g",
    "density": "g/cm^3",
    "flow_rate": "mm^3/s",
    "stiffness": "N/mm",
    "speed": "mm/s",
    "dimensionless": "",
}

STANDARD_GRAVITY_MM_S2 = 9806.65

if TYPE_CHECKING:
    import pint

#: (unit as written, dimension) -> the factor pint converts it with to the internal unit
#: (the same float: ``tests/test_units.py`` compares every entry with pint); "g/cm^3" etc.
#: under "unit_weight" are densities, multiplied by standard gravity first as pint would.
_COMMON: dict[tuple[str, str], float] = {
    ("mm", "length"): 1.0, ("cm", "length"): 10.0, ("m", "length"): 1000.0,
    ("MPa", "stress"): 1.0, ("kPa", "stress"): 0.001, ("Pa", "stress"): 1e-06,
    ("GPa", "stress"): 1000.0, ("N/mm^2", "stress"): 1.0, ("N/mm**2", "stress"): 1.0,
    ("N", "force"): 1.0, ("kN", "force"): 1000.0,
    ("N/mm^3", "unit_weight"): 1.0, ("N/mm**3", "unit_weight"): 1.0,
    ("kN/m^3", "unit_weight"): 1.0000000000000002e-06,
    ("kN/m**3", "unit_weight"): 1.0000000000000002e-06,
    ("g/cm^3", "unit_weight"): 1.0000000000000003e-09,
    ("g/cm**3", "unit_weight"): 1.0000000000000003e-09,
    ("deg", "angle"): 1.0,
    ("1/MPa", "inverse_stress"): 1.0,
    ("s", "time"): 1.0,
    ("mm^3", "volume"): 1.0, ("mm**3", "volume"): 1.0,
    ("g", "mass"): 1.0,
    ("g/cm^3", "density"): 1.0, ("g/cm**3", "density"): 1.0,
    ("mm^3/s", "flow_rate"): 1.0, ("mm**3/s", "flow_rate"): 1.0,
    ("N/mm", "stiffness"): 1.0,
    ("mm/s", "speed"): 1.0, ("cm/s", "speed"): 10.0, ("m/s", "speed"): 1000.0,
    ("%", "dimensionless"): 0.01,
}
#: the entries of :data:`_COMMON` that are densities standing for a unit weight
_DENSITY_UNITS = frozenset({"g/cm^3", "g/cm**3"})


@lru_cache(maxsize=1)
def registry() -> pint.UnitRegistry:
    import pint

    ureg = pint.UnitRegistry(autoconvert_offset_to_baseunit=True)
    return ureg


#: longest value text read at all (a number and a unit never need more)
MAX_TEXT = 100

# A value is one number and one unit. The number is read here (sign, digits, an optional
# decimal point, an exponent of at most three digits); pint only ever sees the unit, and
# only a unit of this grammar: names joined by "*", "/" or spaces, each with a small integer
# power ("^2", "**-3"), optionally "1/" in front ("1/MPa"). No other numbers, no "+", "-" or
# parentheses: nothing in a value is evaluated as an expression.
_NUMBER = r"[+-]?(?:\d+(?:\.\d*)?|\.\d+)(?:[eE][+-]?\d{1,3})?"
_NAME = r"(?:[^\W\d]\w*|%|\u2030|\u00b0)"  # a unit name, %, permille sign, degree sign
_FACTOR = rf"{_NAME}(?:\s*(?:\^|\*\*)\s*-?\d{{1,2}})?"
_UNIT = rf"(?:1\s*/\s*)?{_FACTOR}(?:(?:\s*[*/]\s*|\s+){_FACTOR})*"
_VALUE = re.compile(rf"\s*(?P<number>{_NUMBER})(?:(?P<space>\s*)(?P<unit>{_UNIT}))?\s*")


def _read(text: str) -> tuple[float, str | None]:
    """Read ``text`` as exactly one number and an optional unit (never an expression)."""
    stripped = text.strip()
    if not stripped:
        raise InputError("empty value")
    if len(stripped) > MAX_TEXT:
        raise InputError(f"a value is one number and one unit; got {len(stripped)} characters")
    if "," in stripped:
        raise InputError(
            f"decimal commas (and thousands separators) are not accepted in {stripped!r}: "
            f"write a decimal point, e.g. {stripped.replace(',', '.')!r}"
        )
    match = _VALUE.fullmatch(stripped)
    if match is None:
        if re.match(_NUMBER, stripped) is None:
            raise InputError(f"{stripped!r} is not a number "
                             "(a value is one number and an optional unit, e.g. '3.75 cm')")
        raise InputError(
            f"cannot read {stripped!r}: a value is one number and one unit, e.g. '3.75 cm' "
            "(no expressions, no parentheses)"
        )
    number = float(match["number"])
    unit = match["unit"]
    if unit is None:
        return number, None
    if re.match(r"[eE][+-]?\d", unit):  # "1e9999": the exponent did not fit the number
        raise InputError(f"the exponent of {stripped!r} is out of range")
    if unit.startswith("1") and not match["space"]:  # "11/MPa" is not 1 times 1/MPa
        raise InputError(f"cannot read {stripped!r}: put a space before '1/', e.g. '7.25 1/MPa'")
    return number, unit


def _parse(text: str) -> pint.Quantity:
    """``text`` as a pint quantity (read by :func:`_read`; pint only parses the unit)."""
    ureg = registry()
    number, unit = _read(text)
    if unit is None:
        return ureg.Quantity(number)
    try:
        units = ureg.parse_units(unit)
    except Exception as exc:  # pint raises many different exception types
        raise InputError(f"cannot read {text!r}: unknown unit {unit!r} "
                         f"({type(exc).__name__})") from None
    return ureg.Quantity(number, units)


def to_internal(value: Any, dimension: str) -> float:
    """Convert ``value`` (number or string with unit) to the internal unit of ``dimension``.

    A string is exactly one number and one unit ("3.75 cm", "0.1 MPa", "36 %").
    Unit weight accepts force/volume ("6.8 kN/m^3") or a density
    ("0.69 g/cm^3"), the latter multiplied by standard gravity. Percent,
    permille and ppm are multipliers of a dimensionless value ("36 %" = 0.36);
    a dimensionless value never stands for a length, a stress, ...; angles are
    neither (an angle key needs "deg", "rad", ... or a plain number in degrees).
    """
    if dimension not in DIMENSIONS:
        raise KeyError(dimension)
    if isinstance(value, bool):
        raise InputError(f"expected {DIMENSIONS[dimension][1]}, got a boolean")
    if isinstance(value, int | float):
        try:
            number = float(value)
        except OverflowError:  # an integer beyond float range
            raise InputError(f"must be finite, got an integer of {len(str(value))} digits"
                             ) from None
    elif isinstance(value, str):
        number = _convert_text(value, dimension)
    else:
        raise InputError(f"expected {DIMENSIONS[dimension][1]}, got {type(value).__name__}")
    if not math.isfinite(number):
        raise InputError(f"must be finite, got {value!r}")
    return number


def _angle_power(quantity: pint.Quantity) -> float:
    """Power of radian in the root units: 1 for an angle, 0 for anything that is none."""
    ureg = registry()
    _, root = ureg.get_root_units(quantity.units)
    return float(dict(ureg.Quantity(1.0, root).unit_items()).get("radian", 0))


def _convert_text(text: str, dimension: str) -> float:
    number, written = _read(text)
    if written is None:
        return number  # a plain number in the internal unit
    factor = _COMMON.get((written, dimension))
    if factor is not None:  # what pint computes below, without importing it
        if written in _DENSITY_UNITS and dimension == "unit_weight":
            number = number * STANDARD_GRAVITY_MM_S2
        return number * factor
    return _convert_with_pint(text, dimension)


def _convert_with_pint(text: str, dimension: str) -> float:
    import pint

    unit, word = DIMENSIONS[dimension]
    quantity = _parse(text)
    ureg = registry()
    if quantity.units == ureg.dimensionless:  # no unit at all (pint's "unitless" includes %)
        return float(quantity.magnitude)  # a plain number in the internal unit
    angle_power = _angle_power(quantity)
    try:
        if dimension == "angle":
            # pint counts angles as dimensionless: an angle key takes angle units only
            if angle_power != 1 or not quantity.dimensionless:
                raise pint.DimensionalityError(quantity.units, unit)
            return float(quantity.to(unit).magnitude)
        if angle_power != 0 or quantity.dimensionless != (dimension == "dimensionless"):
            # "150 %" is no length; "37 deg" is no number (nor a length)
            raise pint.DimensionalityError(quantity.units, unit or "dimensionless")
        if dimension == "dimensionless":
            return float(quantity.to("dimensionless").magnitude)  # 36 % -> 0.36
        if dimension == "unit_weight" and quantity.check("[mass]/[length]**3"):
            quantity = quantity * ureg.Quantity(STANDARD_GRAVITY_MM_S2, "mm/s**2")
        return float(quantity.to(unit).magnitude)
    except pint.DimensionalityError:
        raise InputError(f"expected {word}, got {text!r} ({_describe(quantity)})") from None
    except OverflowError:
        raise InputError(f"must be finite, got {text!r}") from None


def _describe(quantity: pint.Quantity) -> str:
    ureg = registry()
    if _angle_power(quantity) == 1 and quantity.dimensionless:
        return "an angle"
    if quantity.dimensionless:
        return f"a dimensionless number, {quantity.to('dimensionless').magnitude:g}"
    for name, (unit, word) in DIMENSIONS.items():
        if name in ("dimensionless", "angle", "unit_weight"):
            continue
        if quantity.check(ureg.Quantity(1, unit).dimensionality):
            return word
    return f"dimension {quantity.dimensionality}"


def format_quantity(value: float, dimension: str) -> str:
    label = UNIT_LABEL[dimension]
    text = f"{value:.6g}"
    return f"{text} {label}" if label else text
