"""The mobilization force: the loading-end stress at which a column held by wall friction slides.

Thesis sections 3.6.3, 4.4 and 6.3. The Janssen route (eq 6.7, generalized
to a column with weight and to both directions) lives in
:mod:`granucol.janssen`; this module composes it (and the finite-element
route) into results for a :class:`granucol.cases.Case`.
"""

from __future__ import annotations

import math

from granucol import janssen
from granucol.errors import InputError

__all__ = ["janssen_mobilization"]


def janssen_mobilization(c, mu_range=None, k_range=None, phi_range=None) -> dict:
    """Janssen mobilization of a case as a JSON-ready dict (MPa, N, mm), optional bounds."""
    column = janssen.column_from_case(c)
    length = c.column.length
    sigma_load = column.mobilization_stress(c.loading.support, length, c.loading.direction)
    result = {
        "method": "janssen",
        "sigma_load": sigma_load,
        "force": sigma_load * column.area,
        "support": c.loading.support,
        "length": length,
        "direction": c.loading.direction,
        "K": column.K,
        "mu": c.wall.mu,
        "radius": c.column.radius,
        "unit_weight": c.material.unit_weight,
        "units": {"stress": "MPa", "force": "N", "length": "mm"},
    }
    if mu_range or k_range or phi_range:
        if phi_range and not isinstance(c.janssen.K, str):
            raise InputError("a phi range needs a phi-based K rule in janssen.K",
                             field="--phi-range")
        bounds = janssen.mobilization_bounds(
            c.loading.support, c.material.unit_weight, c.column.radius, length,
            mu_range=mu_range or (c.wall.mu, c.wall.mu),
            K_range=None if phi_range else (k_range or (column.K, column.K)),
            phi_range_rad=tuple(math.radians(p) for p in phi_range) if phi_range else None,
            K_rule=c.janssen.K if isinstance(c.janssen.K, str) else None,
            nu=c.material.nu, direction=c.loading.direction,
        )
        result["bounds"] = {
            "sigma_load_min": bounds.min, "sigma_load_max": bounds.max,
            "force_min": bounds.min * column.area, "force_max": bounds.max * column.area,
            "at_min": bounds.at_min, "at_max": bounds.at_max,
        }
    return result


