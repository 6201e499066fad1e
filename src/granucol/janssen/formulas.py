"""Closed forms of the constant-K Janssen column (eqs 2.10-2.22, 6.7), K rules, wall regime.

Depth ``z`` down from the top (mm), stresses compression-positive (MPa); see
:mod:`granucol.janssen` for the slice equilibrium these solve.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Literal

import numpy as np

from granucol.choices import K_RULES
from granucol.errors import InputError

Direction = Literal["down", "up"]
ArrayLike = float | np.ndarray

# ------------------------------------------------------------------ K values
def k_value(
    K: float | str,
    nu: float | None = None,
    phi_rad: float | None = None,
    mu: float | None = None,
    k0_nc: float | None = None,
) -> float:
    """Lateral stress ratio from a number or a named rule.

    ``elastic``          nu / (1 - nu)                         (eq 2.22)
    ``rankine-active``   (1 - sin phi) / (1 + sin phi)         (eq 2.18)
    ``rankine-passive``  (1 + sin phi) / (1 - sin phi)         (eq 2.19)
    ``jaky``             1 - sin phi
    ``en1991-4``         1.1 (1 - sin phi)   (EN 1991-4 eq 4.7, K_m)
    ``as3774``           [1 + sin^2 phi - 2 sqrt(sin^2 phi - mu^2 cos^2 phi)]
                         / (4 mu^2 + cos^2 phi)   (Walker; AS 3774)
    ``k0_nc``            material.k0_nc, the measured loading ratio the cap is shaped to
                         (where nu is the unloading-reloading ratio, nu / (1 - nu) is not K)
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
    if rule not in K_RULES:
        raise InputError(f"unknown rule {K!r}", field="janssen.K")
    if rule == "k0_nc":
        if k0_nc is None:
            raise InputError("rule 'k0_nc' needs material.k0_nc", field="janssen.K")
        return float(k0_nc)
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


# ------------------------------------------------------------ wall regime
WallRegimeName = Literal["wall-slip", "internal-shear"]


@dataclass(frozen=True)
class WallRegime:
    """Where a cohesionless column shears when the friction is mobilized (see wall_regime)."""

    regime: WallRegimeName
    mu: float
    tan_phi: float

    @property
    def rough_wall(self) -> bool:
        return self.regime == "internal-shear"

    def to_dict(self) -> dict[str, float | str]:
        return {"wall_regime": self.regime, "tan_phi": self.tan_phi}

    def warning(self) -> str:
        return (
            f"wall.mu = {self.mu:g} exceeds tan(material.phi) = {self.tan_phi:.4g}: the wall is "
            "rougher than the material, which shears inside the column next to the wall "
            "(internal-shear), not along it; the wall friction it can transmit is about "
            f"tan(phi), so results computed with mu = {self.mu:g} overstate the friction"
        )


def wall_regime(mu: float, phi_rad: float) -> WallRegime:
    """Wall slip (mu <= tan phi) or shear inside the material (mu > tan phi).

    Coulomb wall friction (eq 2.1) transmits tau_w = mu sigma_r at the wall;
    the material next to it carries at most tau = sigma tan(phi) on any plane
    (the internal yield locus phi of Fig 2.7, without cohesion). With the wall friction angle
    phi_w = atan(mu) above the internal friction angle phi the granular
    material fails along a surface just inside the wall before the wall
    contact slips: the column shears internally and the wall friction that can
    be mobilized is limited to tan(phi) (the "fully rough wall" of silo theory,
    phi_w <= phi; EN 1991-4 likewise caps the wall friction coefficient at
    tan phi_i). Janssen's wall-slip assumption holds only for mu <= tan(phi).
    """
    tan_phi = math.tan(phi_rad)
    regime: WallRegimeName = "internal-shear" if mu > tan_phi else "wall-slip"
    return WallRegime(regime, float(mu), float(tan_phi))


def wall_regime_of_case(case) -> WallRegime:
    """:func:`wall_regime` for a :class:`granucol.cases.Case` (wall.mu, material.phi)."""
    return wall_regime(case.wall.mu, case.material.phi_rad)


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


#: largest exponent 2 mu K L / R of the mobilization stress (exp overflows float64 near 709.8)
MAX_EXPONENT = 700.0

#: values of a laboratory column against which an overflowing input is judged
_TYPICAL = {"wall.mu": 0.5, "janssen.K": 0.5, "column.length": 1000.0, "column.radius": 10.0}


def overflow_field(mu: float, K: float, radius: float, length: float) -> str:
    """The case key that drives 2 mu K L / R out of range: the factor farthest above typical.

    The exponent is 50 (mu / 0.5) (K / 0.5) (L / 1 m) (10 mm / R): the factor with the
    largest logarithm is the one that made it overflow (a friction coefficient of 1000, a
    radius of a micrometre, a column a kilometre long).
    """
    factors = {
        "wall.mu": mu / _TYPICAL["wall.mu"],
        "janssen.K": K / _TYPICAL["janssen.K"],
        "column.length": length / _TYPICAL["column.length"],
        "column.radius": _TYPICAL["column.radius"] / radius if radius > 0 else math.inf,
    }
    return max(factors, key=lambda k: factors[k])


def mobilization_stress(
    support: float,
    unit_weight: float,
    K: float,
    mu: float,
    radius: float,
    length: float,
    direction: Direction = "down",
    wall_stress_rise: float = 0.0,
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

    ``wall_stress_rise`` Delta sigma_r (MPa, >= 0): a dilating wall (:func:`icp_stress_rise`)
    whose normal stress at failure is sigma_r = K sigma_z + Delta sigma_r. The slice
    equilibrium d sigma_z / dz = gamma -+ (2 mu / R)(K sigma_z + Delta sigma_r) is the same
    linear ODE with the weight gamma -+ 2 mu Delta sigma_r / R, so both directions gain

        2 mu Delta sigma_r / R (e^{aL} - 1) / a = (Delta sigma_r / K)(e^{aL} - 1),

    i.e. sigma_load = (sigma_sup + Delta sigma_r / K) exp(2 mu K L / R) - Delta sigma_r / K
    -+ the weight's term: the column is pushed as if its support were larger by
    Delta sigma_r / K, less that stress at the loaded end.
    """
    a = decay_rate(K, mu, radius)
    if a * length > MAX_EXPONENT:
        raise InputError(
            f"the mobilization stress overflows: 2 mu K L / R = {a * length:.4g} > "
            f"{MAX_EXPONENT:g} (mu = {mu:g}, K = {K:.4g}, L = {length:g} mm, "
            f"R = {radius:g} mm)",
            field=overflow_field(mu, K, radius, length),
        )
    growth = math.exp(a * length)
    weight_term = unit_weight * (length if a == 0 else math.expm1(a * length) / a)
    if direction not in ("down", "up"):
        raise InputError(f"must be 'down' or 'up', got {direction!r}",
                         field="loading.direction")
    value = support * growth + (-weight_term if direction == "down" else weight_term)
    if wall_stress_rise:
        integral = length if a == 0 else math.expm1(a * length) / a
        value += 2.0 * mu * wall_stress_rise / radius * integral
    return value


def effective_mu_k(
    sigma_load: float,
    support: float,
    unit_weight: float,
    radius: float,
    length: float,
    direction: Direction = "up",
) -> float:
    """The mu K for which :func:`mobilization_stress` (eq 6.7 with weight) gives
    ``sigma_load``: the effective wall friction coefficient times lateral ratio of one
    measured mobilization (a DEM push, a test), the constant-K Janssen column read backwards.

    ``up``: sigma_load - gamma L rises monotonically with mu K from sigma_sup, so a load at or
    below sigma_sup + gamma L (the column's weight and top load, no friction) gives 0 and
    every larger one a unique root. ``down``: the root where sigma_load rises past its
    frictionless value sigma_sup - gamma L (it dips below it first when sigma_sup < gamma L /
    2); NaN where none lies below mu K = 10 (or the overflow of exp(2 mu K L / R)).
    """
    if direction not in ("down", "up"):
        raise InputError(f"must be 'down' or 'up', got {direction!r}",
                         field="loading.direction")
    frictionless = support + (unit_weight if direction == "up" else -unit_weight) * length

    def excess(mu_k: float) -> float:
        return mobilization_stress(support, unit_weight, mu_k, 1.0, radius, length,
                                   direction) - sigma_load

    if sigma_load <= frictionless:
        return 0.0
    high = min(10.0, 0.99 * MAX_EXPONENT * radius / (2.0 * length))
    if excess(high) < 0.0:
        return math.nan
    from scipy.optimize import brentq

    return float(brentq(excess, 0.0, high, xtol=1e-12, rtol=1e-12))


def icp_stress_rise(E: float, nu: float, radius: float, delta_r: float) -> float:
    """Delta sigma_r = 4 G Delta r / D (MPa): the ICP design method's rise of the radial
    stress at failure on a pile shaft whose interface dilates by Delta r (Lehane, Jardine,
    Bond & Frank 1993; Jardine et al. 2005), G = E / (2 (1 + nu)), D = 2 R. It is the
    stiffness of a cylindrical cavity in an infinite elastic medium (sigma_r = 2 G u / R);
    :func:`cylinder_stress_rise` gives the solid column's own."""
    return 4.0 * E / (2.0 * (1.0 + nu)) * delta_r / (2.0 * radius)


def cylinder_stress_rise(E: float, nu: float, radius: float, delta_r: float,
                         axial: Literal["stress", "strain"] = "stress") -> float:  # fmt: skip
    """The radial stress rise (MPa) of a solid elastic cylinder of radius R whose boundary a
    rigid tube pushes in by Delta r uniformly (u_r = -Delta r r / R, eps_r = eps_theta =
    -Delta r / R).

    ``axial = "stress"``, sigma_z unchanged (the slice model's sigma_r = K sigma_z +
    Delta sigma_r at a given sigma_z): E Delta r / ((1 - nu) R), (1 + nu) / (1 - nu) times
    :func:`icp_stress_rise`. ``"strain"``, eps_z = 0 (a column held between platens):
    2 (lambda + G) Delta r / R, 1 / (1 - 2 nu) times it.
    """
    if axial == "stress":
        return E * delta_r / ((1.0 - nu) * radius)
    if axial == "strain":
        lam = E * nu / ((1.0 + nu) * (1.0 - 2.0 * nu))
        return 2.0 * (lam + E / (2.0 * (1.0 + nu))) * delta_r / radius
    raise ValueError(f"axial must be 'stress' or 'strain', got {axial!r}")


def dilation_stress_rise(case) -> float:
    """:func:`icp_stress_rise` of a case's dilating wall (``wall.dilation_angle`` > 0 and
    ``wall.dilation_limit`` > 0; else 0: a wall that does not dilate)."""
    w, m = case.wall, case.material
    if not (w.dilation_angle > 0 and w.dilation_limit > 0):
        return 0.0
    return icp_stress_rise(m.E, m.nu, case.column.radius, w.dilation_limit)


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
