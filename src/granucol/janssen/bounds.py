"""Range of the mobilization stress over characteristic ranges of mu and K (or phi)."""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from granucol.errors import InputError
from granucol.janssen.formulas import Direction, k_value, mobilization_stress


@dataclass(frozen=True)
class MobilizationBounds:
    """Range of the mobilization stress over characteristic parameter ranges."""

    min: float
    max: float
    at_min: dict[str, float]
    at_max: dict[str, float]


def mobilization_bounds(
    support: float,
    unit_weight: float,
    radius: float,
    length: float,
    mu_range: tuple[float, float],
    K_range: tuple[float, float] | None = None,
    phi_range_rad: tuple[float, float] | None = None,
    K_rule: str | None = None,
    nu: float | None = None,
    direction: Direction = "down",
    wall_stress_rise: float = 0.0,
) -> MobilizationBounds:
    """Min and max mobilization stress for mu and K (or phi with a K rule) in ranges.

    EN 1991-4 designs with upper and lower characteristic values of mu and K.
    The stress depends on mu and K only through a = 2 mu K / R and is
    monotonic in a only for gamma = 0, so the extremes are found on a grid of
    the parameter box refined by a bounded scalar search along a.

    A dilating wall's ``wall_stress_rise`` adds (Delta sigma_r / K)(e^{aL} - 1), which
    depends on K itself, not only on mu K: the extremes are then those of the grid (41 x 41,
    the box's corners included; weightless, sigma_load increases with mu and K, so they lie
    at the corners).
    """
    mu_lo, mu_hi = sorted(mu_range)
    if mu_lo < 0:
        raise InputError(f"must be >= 0, got {mu_lo:g}", field="mu_range")
    if K_range is None and phi_range_rad is None:
        raise InputError("give a K range or a phi range", field="K_range")
    mus = np.linspace(mu_lo, mu_hi, 41)
    if K_range is not None:
        K_lo, K_hi = sorted(K_range)
        if K_lo <= 0:
            raise InputError(f"must be > 0, got {K_lo:g}", field="K_range")
        params = [(m, k, None) for m in mus for k in np.linspace(K_lo, K_hi, 41)]
    else:
        rule = K_rule or "rankine-active"
        if rule in ("elastic", "k0_nc") or not isinstance(rule, str):
            raise InputError("a phi range needs a phi-based K rule", field="janssen.K")
        p_lo, p_hi = sorted(phi_range_rad)  # type: ignore[arg-type]
        params = []
        for m in mus:
            for p in np.linspace(p_lo, p_hi, 41):
                try:
                    params.append((m, k_value(rule, nu=nu, phi_rad=p, mu=m), p))
                except InputError:
                    continue  # as3774 undefined for mu > tan phi: outside the admissible box
        if not params:
            raise InputError("no admissible (mu, phi) pair for the K rule", field="phi_range_rad")

    range_fields = {"wall.mu": "mu_range",
                    "janssen.K": "K_range" if K_range is not None else "phi_range_rad"}

    def value(mu: float, K: float) -> float:
        try:
            return mobilization_stress(support, unit_weight, K, mu, radius, length, direction,
                                       wall_stress_rise=wall_stress_rise)  # fmt: skip
        except InputError as exc:  # mu and K come from the ranges here: name the range
            field = range_fields.get(exc.field or "", exc.field)
            raise InputError(exc.message, field=field) from None

    values = np.array([value(m, k) for m, k, _ in params])
    out = {label: _extreme(value, params, values, label, refine=not wall_stress_rise)
           for label in ("min", "max")}  # fmt: skip
    return MobilizationBounds(out["min"][0], out["max"][0], out["min"][1], out["max"][1])


def _extreme(value, params: list, values: np.ndarray, label: str,
             refine: bool) -> tuple[float, dict[str, float]]:  # fmt: skip
    """The least or greatest value of the grid, refined along the product mu K."""
    from scipy.optimize import minimize_scalar  # here, not at import: keeps start-up fast

    i = int(np.argmin(values) if label == "min" else np.argmax(values))
    m, k, p = params[i]
    best = float(values[i])
    if refine:  # along the product mu K inside the admissible range of products
        products = np.array([mm * kk for mm, kk, _ in params])
        sign = 1.0 if label == "min" else -1.0
        res = minimize_scalar(
            lambda q, sign=sign: sign * value(1.0, q),
            bounds=(products.min(), products.max()),
            method="bounded",
            options={"xatol": 1e-12},
        )
        if sign * res.fun < sign * best:
            best = sign * float(res.fun)
            k = float(res.x) / m if m > 0 else k
    at = {"mu": float(m), "K": float(k)}
    if p is not None:
        at["phi_deg"] = math.degrees(p)
    return best, at
