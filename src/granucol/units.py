"""The one place where quantities with units are parsed (pint).

Internal units are N, mm, MPa (= N/mm^2), s; angles are degrees at the
edges (case files, CLI, JSON) and radians inside the mechanics.
A plain number is taken to be in the internal unit of its dimension.
"""

from __future__ import annotations

import math
from functools import lru_cache
from typing import Any

import pint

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
    "dimensionless": "",
}

STANDARD_GRAVITY_MM_S2 = 9806.65


@lru_cache(maxsize=1)
def registry() -> pint.UnitRegistry:
    ureg = pint.UnitRegistry(autoconvert_offset_to_baseunit=True)
    return ureg


def _parse(text: str) -> pint.Quantity:
    ureg = registry()
    stripped = text.strip()
    if not stripped:
        raise InputError("empty value")
    try:
        quantity = ureg.Quantity(stripped)
    except Exception as exc:  # pint raises many different exception types
        raise InputError(
            f"cannot read {text!r} as a number with a unit ({type(exc).__name__})"
        ) from None
    if not isinstance(quantity, pint.Quantity):  # a bare number
        quantity = ureg.Quantity(float(quantity))
    return quantity


def to_internal(value: Any, dimension: str) -> float:
    """Convert ``value`` (number or string with unit) to the internal unit of ``dimension``.

    Unit weight accepts force/volume ("6.8 kN/m^3") or a density
    ("0.69 g/cm^3"), the latter multiplied by standard gravity.
    """
    if dimension not in DIMENSIONS:
        raise KeyError(dimension)
    if isinstance(value, bool):
        raise InputError(f"expected {DIMENSIONS[dimension][1]}, got a boolean")
    if isinstance(value, int | float):
        number = float(value)
    elif isinstance(value, str):
        number = _convert_text(value, dimension)
    else:
        raise InputError(f"expected {DIMENSIONS[dimension][1]}, got {type(value).__name__}")
    if not math.isfinite(number):
        raise InputError(f"must be finite, got {value!r}")
    return number


def _convert_text(text: str, dimension: str) -> float:
    unit, word = DIMENSIONS[dimension]
    quantity = _parse(text)
    ureg = registry()
    if quantity.unitless:
        return float(quantity.magnitude)  # a plain number in the internal unit
    try:
        if dimension == "unit_weight" and quantity.check("[mass]/[length]**3"):
            quantity = quantity * ureg.Quantity(STANDARD_GRAVITY_MM_S2, "mm/s**2")
        if dimension in ("dimensionless", "angle") or quantity.dimensionless:
            # pint treats angles and percent as dimensionless: keep them apart
            is_angle = quantity.units in (ureg.degree, ureg.radian, ureg.arcminute)
            if (dimension == "angle") != is_angle or (
                dimension not in ("dimensionless", "angle")
            ):
                raise pint.DimensionalityError(quantity.units, unit)
        return float(quantity.to(unit).magnitude)
    except pint.DimensionalityError:
        raise InputError(f"expected {word}, got {text!r} ({_describe(quantity)})") from None


def _describe(quantity: pint.Quantity) -> str:
    ureg = registry()
    if quantity.units in (ureg.degree, ureg.radian):
        return "an angle"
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
