"""Case files: TOML with units, validated into an immutable :class:`Case`.

A case is data only: it is read with :mod:`tomllib`, nothing in it is
evaluated or unpickled. Values may carry units ("3.75 cm", "0.1 MPa",
"37 deg", "0.69 g/cm^3"); plain numbers are in N, mm, MPa and degrees.
Inside a :class:`Case` every value is in internal units (N, mm, MPa);
angles stay in degrees (``phi``) with ``phi_rad`` for the mechanics.

A case file may start with ``base = "alumina-pmma"`` (a bundled name or a
path relative to the file) to inherit every value it does not set.

The package: :mod:`~granucol.cases.schema` (the sections), :mod:`~granucol.cases.keys`
(dotted keys, unit dimensions, display, TOML), :mod:`~granucol.cases.loader` (reading,
``base`` inheritance, overrides).
"""

from __future__ import annotations

from typing import TYPE_CHECKING

from granucol._lazy import lazy_names

# cheap: names, file lookup and ``key=value`` parsing (no pydantic, no pint)
from granucol.cases.loader import DEFAULT_CASE, bundled_cases, load_case, parse_set
from granucol.choices import DP_MATCHINGS, K_RULES, MATERIAL_MODELS

if TYPE_CHECKING:
    from granucol.cases.keys import format_validation_error
    from granucol.cases.schema import (
        MAX_MAGNITUDE,
        Cap,
        Case,
        Column,
        Correlation,
        Dem,
        Distribution,
        FEMesh,
        FourierBessel,
        History,
        Janssen,
        Loading,
        MaterialSection,
        Uncertainty,
        Wall,
        dimension_of,
        validate_case,
    )

# the names the pydantic modules provide, imported on first use (granucol._lazy)
__getattr__, __dir__ = lazy_names(
    __name__,
    {
        "keys": ["format_validation_error"],
        "schema": [
            "MAX_MAGNITUDE", "Cap", "Case", "Column", "Correlation", "Dem", "Distribution",
            "FEMesh", "FourierBessel", "History", "Janssen", "Loading", "MaterialSection",
            "Uncertainty", "Wall", "dimension_of", "validate_case",
        ],
    },
)


__all__ = [
    "DEFAULT_CASE",
    "DP_MATCHINGS",
    "K_RULES",
    "MATERIAL_MODELS",
    "MAX_MAGNITUDE",
    "Cap",
    "Case",
    "Column",
    "Correlation",
    "Dem",
    "Distribution",
    "FEMesh",
    "FourierBessel",
    "History",
    "Janssen",
    "Loading",
    "MaterialSection",
    "Uncertainty",
    "Wall",
    "bundled_cases",
    "dimension_of",
    "format_validation_error",
    "load_case",
    "parse_set",
    "validate_case",
]
