"""Janssen's bin analysis (thesis section 2.2, eqs 2.10-2.22, and eq 6.7).

Depth ``z`` is measured down from the top of the column (mm). All stresses
are compression-positive (MPa). The slice equilibrium (eq 2.10) of a column
of radius R with lateral stress ratio K = sigma_r / sigma_z (eq 2.11) and
Coulomb wall friction tau_w = mu sigma_r (eq 2.1) reads

    d sigma_z / dz = gamma - s (2 / R) mu K sigma_z,

with s = +1 when the column moves (or tends to move) down the tube, so that
the wall friction acts upwards on it (filling, a top push, Fig 6.16), and
s = -1 when it is pushed up (the upside-down test of Fig 4.14). With
constant K and mu and the decay rate a = 2 mu K / R the s = +1 solution is
eq 2.12

    sigma_z(z) = gamma / a (1 - exp(-a z)) + sigma_0 exp(-a z),

with sigma_r = K sigma_z (eq 2.13) and tau_w = mu K sigma_z (eq 2.14); at
depth sigma_z -> gamma R / (2 mu K) and tau_w -> gamma R / 2 (eqs 2.15, 2.16).

The generalized model (:class:`JanssenColumn`) takes a depth-dependent K(z)
and a stress-dependent wall friction mu(sigma_r) (measured in section 4.1)
and integrates the same slice equilibrium with scipy; for constant K and mu
it uses the closed forms.
"""

from __future__ import annotations

import math
from collections.abc import Callable
from dataclasses import dataclass
from typing import Literal

import numpy as np
from scipy.integrate import solve_ivp
from scipy.optimize import brentq, minimize_scalar

from granucol.errors import InputError

Direction = Literal["down", "up"]
ArrayLike = float | np.ndarray

__all__ = [
    "JanssenColumn",
    "MobilizationBounds",
    "compressed_length",
    "decay_rate",
    "k_value",
    "mobilization_bounds",
    "mobilization_stress",
    "profile",
    "sigma_r",
    "sigma_z",
    "spring_design",
    "tau_w",
]


# ------------------------------------------------------------------ K values
def k_value(
    K: float | str,
    nu: float | None = None,
    phi_rad: float | None = None,
    mu: float | None = None,
) -> float:
    """Lateral stress ratio from a number or a named rule.

    ``elastic``          nu / (1 - nu)                         (eq 2.22)
    ``rankine-active``   (1 - sin phi) / (1 + sin phi)         (eq 2.18)
    ``rankine-passive``  (1 + sin phi) / (1 - sin phi)         (eq 2.19)
    ``jaky``             1 - sin phi
    ``en1991-4``         1.1 (1 - sin phi)   (EN 1991-4 eq 4.7, K_m)
    ``as3774``           [1 + sin^2 phi - 2 sqrt(sin^2 phi - mu^2 cos^2 phi)]
                         / (4 mu^2 + cos^2 phi)   (Walker; AS 3774)
    """
    if not isinstance(K, str):
        value = float(K)
        if not value > 0:
            raise InputError(f"must be > 0, got {value:g}", field="janssen.K")
        return value
    rule = K.strip().lower()
    if rule == "elastic":
        if nu is None:
            raise InputError("rule 'elastic' needs material.nu", field="janssen.K")
        if not -1 < nu < 0.5:
            raise InputError(f"must lie in (-1, 0.5), got {nu:g}", field="material.nu")
        if nu <= 0:
            raise InputError(
                f"rule 'elastic' gives K = nu/(1-nu) <= 0 for nu = {nu:g}", field="janssen.K"
            )
        return nu / (1.0 - nu)
    if rule not in ("rankine-active", "rankine-passive", "jaky", "en1991-4", "as3774"):
        raise InputError(f"unknown rule {K!r}", field="janssen.K")
    if phi_rad is None:
        raise InputError(f"rule {rule!r} needs material.phi", field="janssen.K")
    s = math.sin(phi_rad)
    if rule == "rankine-active":
        return (1.0 - s) / (1.0 + s)
    if rule == "rankine-passive":
        if s >= 1.0:
            raise InputError("rankine-passive needs phi < 90 deg", field="material.phi")
        return (1.0 + s) / (1.0 - s)
    if rule == "jaky":
        return 1.0 - s
    if rule == "en1991-4":
        return 1.1 * (1.0 - s)
    if mu is None:
        raise InputError("rule 'as3774' needs wall.mu", field="janssen.K")
    c = math.cos(phi_rad)
    disc = s * s - mu * mu * c * c
    if disc < 0:
        raise InputError(
            f"rule 'as3774' needs mu <= tan(phi) = {math.tan(phi_rad):.4g}, got mu = {mu:g}",
            field="wall.mu",
        )
    return (1.0 + s * s - 2.0 * math.sqrt(disc)) / (4.0 * mu * mu + c * c)


# ------------------------------------------------------------ closed forms
def decay_rate(K: float, mu: float, radius: float) -> float:
    """a = 2 mu K / R (1/mm): the exponent of eqs 2.12-2.14 per unit depth."""
    return 2.0 * mu * K / radius


def _exp_integral(a: float, z: ArrayLike) -> ArrayLike:
    """(1 - exp(-a z)) / a, continuous at a = 0 (where it is z)."""
    z = np.asarray(z, dtype=float)
    if a == 0.0:
        return z
    return -np.expm1(-a * z) / a


def sigma_z(
    z: ArrayLike, surcharge: float, unit_weight: float, K: float, mu: float, radius: float
) -> np.ndarray:
    """Axial stress, eq 2.12: gamma/a (1 - e^{-a z}) + sigma_0 e^{-a z} (MPa, compression +)."""
    a = decay_rate(K, mu, radius)
    z = np.asarray(z, dtype=float)
    return unit_weight * _exp_integral(a, z) + surcharge * np.exp(-a * z)


def sigma_r(
    z: ArrayLike, surcharge: float, unit_weight: float, K: float, mu: float, radius: float
) -> np.ndarray:
    """Radial (wall normal) stress, eq 2.13: K sigma_z."""
    return K * sigma_z(z, surcharge, unit_weight, K, mu, radius)


def tau_w(
    z: ArrayLike, surcharge: float, unit_weight: float, K: float, mu: float, radius: float
) -> np.ndarray:
    """Wall shear stress, eq 2.14: mu K sigma_z; tends to gamma R / 2 (eq 2.16)."""
    return mu * K * sigma_z(z, surcharge, unit_weight, K, mu, radius)


def mobilization_stress(
    support: float,
    unit_weight: float,
    K: float,
    mu: float,
    radius: float,
    length: float,
    direction: Direction = "down",
) -> float:
    """Stress at the loading end that mobilizes the column (eq 6.7, with weight).

    ``down`` (Fig 6.16): pushed from the top, the column slides down, friction
    acts upwards; sigma_z(L) = sigma_sup at the bottom support. Integrating
    the slice equilibrium from the bottom up:

        sigma_load = sigma_sup e^{aL} - gamma (e^{aL} - 1) / a.

    The weight helps the push; for gamma = 0 this is eq 6.7,
    sigma_sup exp(2 mu K L / R).

    ``up`` (Fig 4.14, section 4.4): pushed from the bottom with the support
    load (a weight) on top, sigma_z(0) = sigma_sup; the column slides up, the
    friction acts downwards and the weight adds to the load:

        sigma_load = sigma_sup e^{aL} + gamma (e^{aL} - 1) / a.

    A negative ``down`` result means the column slides under its own weight.
    """
    a = decay_rate(K, mu, radius)
    if a * length > 700.0:  # exp overflows float64 near 709.8
        raise InputError(
            f"the mobilization stress overflows: 2 mu K L / R = {a * length:.4g} > 700",
            field="column.length",
        )
    growth = math.exp(a * length)
    weight_term = unit_weight * (length if a == 0 else math.expm1(a * length) / a)
    if direction == "down":
        return support * growth - weight_term
    if direction == "up":
        return support * growth + weight_term
    raise InputError(f"must be 'down' or 'up', got {direction!r}", field="loading.direction")


def compressed_length(
    top_stress: float, min_stress: float, unit_weight: float, K: float, mu: float, radius: float
) -> float:
    """Greatest depth to which sigma_z >= min_stress under a top stress (mm; inf if unbounded).

    sigma_z(z) is monotonic (eq 2.12) and tends to gamma / a, so the bed stays
    compressed for ever when sigma_0 <= gamma / a or sigma_min <= gamma / a.
    """
    if top_stress < min_stress:
        return 0.0
    a = decay_rate(K, mu, radius)
    if a == 0.0:
        return math.inf
    asymptote = unit_weight / a
    if top_stress <= asymptote or min_stress <= asymptote:
        return math.inf
    return math.log((top_stress - asymptote) / (min_stress - asymptote)) / a


# ---------------------------------------------------------- general column
@dataclass(frozen=True)
class JanssenColumn:
    """A Janssen column with constant or variable K and wall friction.

    ``K`` is a number or a function of depth z (mm); ``mu`` a number or a
    function of the wall normal stress sigma_r (MPa). Constant values use the
    closed forms; any function switches to integrating the slice ODE with
    scipy's DOP853 (rtol 1e-12).
    """

    radius: float
    K: float | Callable[[np.ndarray], np.ndarray]
    mu: float | Callable[[np.ndarray], np.ndarray]
    unit_weight: float = 0.0

    @property
    def is_constant(self) -> bool:
        return not callable(self.K) and not callable(self.mu)

    @property
    def area(self) -> float:
        return math.pi * self.radius**2

    def K_at(self, z: ArrayLike) -> np.ndarray:
        z = np.asarray(z, dtype=float)
        return np.broadcast_to(self.K(z) if callable(self.K) else self.K, z.shape).astype(float)

    def mu_at(self, sigma_r_value: ArrayLike) -> np.ndarray:
        s = np.asarray(sigma_r_value, dtype=float)
        value = self.mu(s) if callable(self.mu) else self.mu
        return np.broadcast_to(value, s.shape).astype(float)

    # slice equilibrium, eq 2.10 with eq 2.11 and Coulomb friction
    def _rhs(self, sign: float) -> Callable[[float, np.ndarray], np.ndarray]:
        def rhs(z: float, s: np.ndarray) -> np.ndarray:
            K = float(self.K_at(z))
            sr = K * s
            mu = self.mu_at(sr)
            return self.unit_weight - sign * 2.0 / self.radius * mu * sr

        return rhs

    def _integrate(self, z_start: float, value: float, z_eval: np.ndarray, sign: float):
        z_eval = np.asarray(z_eval, dtype=float)
        if z_eval.size == 0:
            return z_eval.copy()
        z_end = z_eval.max() if z_eval.max() > z_start else z_eval.min()
        if z_end == z_start:
            return np.full_like(z_eval, value)
        order = np.argsort(z_eval) if z_end > z_start else np.argsort(-z_eval)
        scale = max(abs(value), self.unit_weight * self.radius, 1e-300)
        solution = solve_ivp(
            self._rhs(sign),
            (z_start, z_end),
            [value],
            method="DOP853",
            t_eval=z_eval[order],
            rtol=1e-12,
            atol=1e-15 * scale,
        )
        if not solution.success:  # pragma: no cover - DOP853 on a smooth scalar ODE
            raise RuntimeError(f"Janssen ODE failed: {solution.message}")
        out = np.empty_like(z_eval)
        out[order] = solution.y[0]
        return out

    def sigma_z(self, z: ArrayLike, surcharge: float, direction: Direction = "down") -> np.ndarray:
        """Axial stress under a top stress; ``up`` reverses the wall friction."""
        z = np.asarray(z, dtype=float)
        if self.is_constant and direction == "down":
            return sigma_z(z, surcharge, self.unit_weight, self.K, self.mu, self.radius)
        sign = 1.0 if direction == "down" else -1.0
        flat = self._integrate(0.0, surcharge, z.ravel(), sign)
        return flat.reshape(z.shape)

    def sigma_r(self, z: ArrayLike, surcharge: float, direction: Direction = "down") -> np.ndarray:
        return self.K_at(z) * self.sigma_z(z, surcharge, direction)

    def tau_w(self, z: ArrayLike, surcharge: float, direction: Direction = "down") -> np.ndarray:
        sr = self.sigma_r(z, surcharge, direction)
        return self.mu_at(sr) * sr

    def mobilization_stress(
        self, support: float, length: float, direction: Direction = "down"
    ) -> float:
        """Loading-end stress that mobilizes the column (eq 6.7 generalized)."""
        if self.is_constant:
            return mobilization_stress(
                support, self.unit_weight, self.K, self.mu, self.radius, length, direction
            )
        if direction == "down":  # sigma_z(L) = support; integrate from the bottom up
            return float(self._integrate(length, support, np.array([0.0]), 1.0)[0])
        return float(self._integrate(0.0, support, np.array([length]), -1.0)[0])

    def mobilization_profile(
        self, z: ArrayLike, support: float, length: float, direction: Direction = "down"
    ) -> np.ndarray:
        """sigma_z(z) in the column at the onset of mobilization."""
        z = np.asarray(z, dtype=float)
        if direction == "down":
            load = self.mobilization_stress(support, length, "down")
            return self.sigma_z(z, load, "down")
        return self.sigma_z(z, support, "up")

    def spring_design(
        self, min_stress: float, length: float, safety_factor: float = 1.0
    ) -> SpringDesign:
        """Smallest top stress keeping sigma_z >= min_stress over [0, L], times a safety factor.

        With the friction fully mobilized upwards (the spring pushes the bed
        down), sigma_z is monotonic in depth, so the minimum lies at the top
        or the bottom: sigma_0 >= max(sigma_min, stress that holds sigma_min
        at z = L), the latter being the mobilization stress with support
        sigma_min.
        """
        if min_stress < 0:
            raise InputError(f"must be >= 0, got {min_stress:g}", field="--min-stress")
        if not safety_factor >= 1.0:
            raise InputError(f"must be >= 1, got {safety_factor:g}", field="--safety-factor")
        if self.is_constant:
            required = max(min_stress, self.mobilization_stress(min_stress, length, "down"))
        else:
            required = self._spring_general(min_stress, length)
        design = safety_factor * required
        return SpringDesign(
            min_stress=min_stress,
            safety_factor=safety_factor,
            top_stress_required=required,
            top_stress=design,
            force_required=required * self.area,
            force=design * self.area,
            length=length,
        )

    def _spring_general(self, min_stress: float, length: float) -> float:
        z = np.linspace(0.0, length, 401)

        def margin(top: float) -> float:
            return float(np.min(self.sigma_z(z, top)) - min_stress)

        low = min_stress
        if margin(low) >= 0:
            return low
        high = max(2.0 * low, 1e-6)
        while margin(high) < 0:
            high *= 2.0
            if high > 1e12:
                raise InputError("no top stress keeps the column compressed", field="--min-stress")
        return float(brentq(margin, low, high, xtol=1e-14, rtol=1e-12))

    def compressed_length(
        self, top_stress: float, min_stress: float, max_length: float = 1e6
    ) -> float:
        """Length kept at sigma_z >= min_stress by a top stress (mm; inf if unbounded)."""
        if self.is_constant:
            return compressed_length(
                top_stress, min_stress, self.unit_weight, self.K, self.mu, self.radius
            )
        if top_stress < min_stress:
            return 0.0
        z = np.linspace(0.0, max_length, 20001)
        s = self.sigma_z(z, top_stress)
        below = np.nonzero(s < min_stress)[0]
        if below.size == 0:
            return math.inf
        i = below[0]
        return float(brentq(lambda d: float(self.sigma_z(d, top_stress)) - min_stress,
                            z[i - 1], z[i], xtol=1e-12))


@dataclass(frozen=True)
class SpringDesign:
    """Result of :meth:`JanssenColumn.spring_design` (MPa, N, mm)."""

    min_stress: float
    safety_factor: float
    top_stress_required: float
    top_stress: float
    force_required: float
    force: float
    length: float


def spring_design(
    min_stress: float,
    unit_weight: float,
    K: float,
    mu: float,
    radius: float,
    length: float,
    safety_factor: float = 1.0,
) -> SpringDesign:
    """Closed-form spring design for constant K and mu (see JanssenColumn.spring_design)."""
    column = JanssenColumn(radius, K, mu, unit_weight)
    return column.spring_design(min_stress, length, safety_factor)


# ------------------------------------------------------------------ bounds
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
) -> MobilizationBounds:
    """Min and max mobilization stress for mu and K (or phi with a K rule) in ranges.

    EN 1991-4 designs with upper and lower characteristic values of mu and K.
    The stress depends on mu and K only through a = 2 mu K / R and is
    monotonic in a only for gamma = 0, so the extremes are found on a grid of
    the parameter box refined by a bounded scalar search along a.
    """
    mu_lo, mu_hi = sorted(mu_range)
    if mu_lo < 0:
        raise InputError(f"must be >= 0, got {mu_lo:g}", field="--mu-range")
    if K_range is None and phi_range_rad is None:
        raise InputError("give a K range or a phi range", field="--k-range")
    mus = np.linspace(mu_lo, mu_hi, 41)
    if K_range is not None:
        K_lo, K_hi = sorted(K_range)
        if K_lo <= 0:
            raise InputError(f"must be > 0, got {K_lo:g}", field="--k-range")
        params = [(m, k, None) for m in mus for k in np.linspace(K_lo, K_hi, 41)]
    else:
        rule = K_rule or "rankine-active"
        if rule == "elastic" or not isinstance(rule, str):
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
            raise InputError("no admissible (mu, phi) pair for the K rule", field="--phi-range")

    def value(mu: float, K: float) -> float:
        return mobilization_stress(support, unit_weight, K, mu, radius, length, direction)

    values = np.array([value(m, k) for m, k, _ in params])
    out = {}
    for label, pick in (("min", np.argmin), ("max", np.argmax)):
        i = int(pick(values))
        m, k, p = params[i]
        best = float(values[i])
        # refine along the product mu K inside the admissible range of products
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
        out[label] = (best, at)
    return MobilizationBounds(out["min"][0], out["max"][0], out["min"][1], out["max"][1])


# ------------------------------------------------------------------ case API
def column_from_case(case) -> JanssenColumn:
    """The constant-K, constant-mu Janssen column of a :class:`granucol.cases.Case`."""
    K = k_value(case.janssen.K, nu=case.material.nu, phi_rad=case.material.phi_rad,
                mu=case.wall.mu)
    return JanssenColumn(case.column.radius, K, case.wall.mu, case.material.unit_weight)


def profile(case, z: ArrayLike | None = None, points: int = 101):
    """sigma_z, sigma_r, tau_w along the depth as an xarray Dataset (Fig 2.9)."""
    import xarray as xr

    column = column_from_case(case)
    z = np.linspace(0.0, case.column.length, points) if z is None else np.asarray(z, float)
    s_z = column.sigma_z(z, case.loading.surcharge)
    s_r = column.K_at(z) * s_z
    t_w = column.mu_at(s_r) * s_r
    attrs = {"units": "MPa", "sign_convention": "compression-positive"}
    return xr.Dataset(
        {
            "sigma_z": ("z", s_z, {**attrs, "long_name": "axial stress (eq 2.12)"}),
            "sigma_r": ("z", s_r, {**attrs, "long_name": "radial wall stress (eq 2.13)"}),
            "tau_w": ("z", t_w, {**attrs, "long_name": "wall shear stress (eq 2.14)"}),
        },
        coords={"z": ("z", z, {"units": "mm", "long_name": "depth below the top"})},
        attrs={"K": column.K, "mu": case.wall.mu, "radius_mm": case.column.radius,
               "surcharge_MPa": case.loading.surcharge,
               "unit_weight_N_per_mm3": case.material.unit_weight, "case": case.name},
    )
