"""The Janssen route to the mobilization force (thesis eq 6.7 generalized, Figs 6.20-6.21).

The slice model itself, with weight and both directions, lives in :mod:`granucol.janssen`;
this module puts it in the terms of a :class:`granucol.cases.Case`.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Any

import numpy as np

from granucol import janssen
from granucol.errors import InputError
from granucol.results import Result

__all__ = ["JanssenMobilization", "janssen_curves", "janssen_estimate",
           "janssen_mobilization"]


UNITS = {"stress": "MPa", "force": "N", "length": "mm"}


@dataclass
class JanssenMobilization(Result):
    """Janssen's mobilization of a case (compression-positive; MPa, N, mm).

    ``bounds`` (with a range of mu, K or phi) holds the least and greatest sigma_load and
    force and where they are reached; a free bottom (``bottom = "free"``) has ``held``,
    ``slides_at_zero_force`` and ``reason`` in its ``to_dict()``, a supported one not.
    A dilating wall (``wall.dilation_angle`` and ``wall.dilation_limit`` > 0) has
    ``dilation``: the angle (deg), the limit Delta r (mm), the shear modulus G (MPa) and the
    ``wall_stress_rise`` Delta sigma_r = 4 G Delta r / D (MPa) used.
    """

    sigma_load: float
    force: float
    support: float
    length: float
    direction: str
    K: float
    mu: float
    radius: float
    unit_weight: float
    bounds: dict[str, Any] | None = None
    bottom: str = "support"  # history.bottom: "free" carries nothing on the far end
    held: bool = True
    slides_at_zero_force: bool = False
    reason: str = ""  # why a free-bottom column is not held
    dilation: dict[str, float] | None = None

    def to_dict(self) -> dict[str, Any]:
        out: dict[str, Any] = {
            "method": "janssen", "sigma_load": self.sigma_load, "force": self.force,
            "support": self.support, "length": self.length, "direction": self.direction,
            "K": self.K, "mu": self.mu, "radius": self.radius, "unit_weight": self.unit_weight,
        }
        if self.bottom == "free":
            out.update(held=self.held, slides_at_zero_force=self.slides_at_zero_force,
                       bottom=self.bottom, reason=self.reason)
        if self.dilation is not None:
            out["dilation"] = dict(self.dilation)
        out["units"] = dict(UNITS)
        if self.bounds is not None:
            out["bounds"] = dict(self.bounds)
        return out


def janssen_mobilization(c, mu_range=None, k_range=None, phi_range=None) -> JanssenMobilization:
    """Janssen mobilization of a case (MPa, N, mm), optional bounds of sigma_load and force.

    With ``history.bottom = "free"`` the far end carries nothing (``loading.support`` is
    ignored) and Janssen's model is degenerate (:mod:`granucol.mobilization.history.janssen`): the
    column is not held (it falls out, or slides at zero force), ``sigma_load = 0``,
    ``held`` False and ``reason`` say so; bounds are refused (exit 2).

    A dilating wall adds Delta sigma_r = 4 G Delta r / D to the wall normal stress at failure
    (:func:`granucol.janssen.icp_stress_rise`, :func:`granucol.janssen.mobilization_stress`);
    it is modelled for a supported far end only (a free bottom with it exits 2).
    """
    column = janssen.column_from_case(c, dilation=True)
    length = c.column.length
    if c.history.bottom == "free":
        if column.wall_stress_rise:
            raise InputError("a dilating wall is modelled with the support model only "
                             "(history.bottom = support)", field="wall.dilation_angle")
        return _free_bottom(c, column, bounds=bool(mu_range or k_range or phi_range))
    sigma_load = column.mobilization_stress(c.loading.support, length, c.loading.direction)
    result = JanssenMobilization(
        sigma_load=sigma_load, force=sigma_load * column.area, support=c.loading.support,
        length=length, direction=c.loading.direction, K=column.K, mu=c.wall.mu,
        radius=c.column.radius, unit_weight=c.material.unit_weight,
        dilation=_dilation(c, column.wall_stress_rise))
    if mu_range or k_range or phi_range:
        if phi_range and not isinstance(c.janssen.K, str):
            raise InputError("a phi range needs a phi-based K rule in janssen.K",
                             field="phi_range")
        bounds = janssen.mobilization_bounds(
            c.loading.support, c.material.unit_weight, c.column.radius, length,
            mu_range=mu_range or (c.wall.mu, c.wall.mu),
            K_range=None if phi_range else (k_range or (column.K, column.K)),
            phi_range_rad=tuple(math.radians(p) for p in phi_range) if phi_range else None,
            K_rule=c.janssen.K if isinstance(c.janssen.K, str) else None,
            nu=c.material.nu, direction=c.loading.direction,
            wall_stress_rise=column.wall_stress_rise,
        )
        result.bounds = {
            "sigma_load_min": bounds.min, "sigma_load_max": bounds.max,
            "force_min": bounds.min * column.area, "force_max": bounds.max * column.area,
            "at_min": bounds.at_min, "at_max": bounds.at_max,
        }
    return result


def _dilation(c, rise: float) -> dict[str, float] | None:
    """The dilating wall's inputs and the wall stress rise used (None: no dilation)."""
    w, m = c.wall, c.material
    if not (w.dilation_angle > 0 and w.dilation_limit > 0):
        return None
    return {"angle": w.dilation_angle, "limit": w.dilation_limit,
            "shear_modulus": m.E / (2.0 * (1.0 + m.nu)), "wall_stress_rise": rise}


def _free_bottom(c, column, bounds: bool) -> JanssenMobilization:
    """Janssen's answer with a free bottom: not held, 0, and why (granucol.mobilization.history)."""
    from granucol.mobilization.history.janssen import janssen_history

    if bounds:
        raise InputError("bounds need the support model on the far end: history.bottom is "
                         "'free'", field="history.bottom")
    j = janssen_history(c)
    return JanssenMobilization(
        sigma_load=j.sigma_load, force=j.sigma_load * column.area, support=0.0,
        length=c.column.length, direction=c.loading.direction, K=column.K, mu=c.wall.mu,
        radius=c.column.radius, unit_weight=c.material.unit_weight, bottom="free",
        held=j.held, slides_at_zero_force=j.slides_at_zero_force, reason=j.note)


def janssen_curves(case, supports=None, lengths=None):
    """Janssen lines of Figs 6.20 (against the support stress) and 6.21 (against L).

    Defaults: 13 supports up to 1.2 times the case's (at least 0.012 MPa) and 46 lengths up to
    225 mm (or the case's length). Returns (supports, sigma_load, lengths, sigma_load).
    """
    column = janssen.column_from_case(case, dilation=True)
    direction = case.loading.direction
    supports = (np.linspace(0.0, max(0.012, 1.2 * case.loading.support), 13)
                if supports is None else np.asarray(supports, dtype=float))
    lengths = (np.linspace(0.0, max(225.0, case.column.length), 46)
               if lengths is None else np.asarray(lengths, dtype=float))
    vs_support = np.array([column.mobilization_stress(s, case.column.length, direction)
                           for s in supports])
    vs_length = np.array([column.mobilization_stress(case.loading.support, x, direction)
                          for x in lengths])
    return supports, vs_support, lengths, vs_length


def janssen_estimate(case) -> float:
    """Janssen's mobilization stress of the case as a scale of the FE onset (MPa, >= 1e-6).

    Where the closed form has no value (an overflowing exponent) the support stress stands in.
    """
    column = janssen.column_from_case(case, dilation=True)
    try:
        value = column.mobilization_stress(case.loading.support, case.column.length,
                                           case.loading.direction)
    except InputError:
        value = case.loading.support
    return max(value, case.loading.support, 1e-6)
