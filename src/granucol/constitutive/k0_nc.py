r"""The cap's shape from the oedometric loading ratio K0_nc (``material.k0_nc``).

In confined (oedometric) loading on the cap, a stress path of constant ratio
``K = sigma_r / sigma_z`` holds when its radial strain is zero: the elastic radial strain of
the stress increment cancels the plastic radial strain of the cap's flow. The cap of
thesis 5.3 (eq 5.25, ``g = (xi - L)^2 + R^2 t^2 - (X - L)^2``, ``X = L + R F(L)``, associated
flow, hardening ``kappa = W [1 - exp(-D X / 3)]``, eq 4.14) fixes that ratio by its
eccentricity R and the cone's alpha; this module gives it in closed form and solves for the R
that makes it equal a measured ``k0_nc`` (the Hardening Soil model's route: the cap's shape
from K0_nc of normal consolidation, the elasticity an unloading-reloading nu_ur; Schanz,
Vermeer & Bonnier 1999).

Compression-positive principal stresses ``(sigma_z, sigma_r, sigma_r)``, ``xi = sigma_z +
2 sigma_r`` (= -I1), ``t = sqrt(J2) = (sigma_z - sigma_r) / sqrt3``. On the proportional path
``dsigma = (1, K, K) ds``:

- elastic radial strain ``(K - nu (1 + K)) ds / E``;
- plastic: flow ``n = dg/dsigma = 2 (u + v, u - v/2, u - v/2)``, ``u = xi - L``,
  ``v = R^2 t / sqrt3``; consistency ``n . dsigma + g_X dX = 0`` with
  ``g_X = -2 (X - L) + 2 L'(X) (X - xi)``, hardening ``dX = d kappa / kappa'(X)``,
  ``d kappa = d lambda tr(n)``: radial strain ``kappa' n_r (n . s) / (-g_X tr n) ds``.

With cohesion 0 the cap is self-similar (L and X scale with the stress), so the ratio depends
on the stress level only through ``kappa'(X) = W D / 3 exp(-D X / 3)``; the calibration is
taken in the small-stress limit of normal consolidation, ``kappa' = W D / 3`` (a fresh cap,
``X -> 0``), where the cap's plastic stiffness is largest. At larger stresses the hardening
stiffens and the ratio moves towards the elastic ``nu / (1 - nu)``:
:func:`loading_ratio` with ``sigma > 0`` gives it there.
"""

from __future__ import annotations

import functools
import math
from dataclasses import dataclass
from typing import Any

from granucol.errors import InputError

SQRT3 = math.sqrt(3.0)
#: the eccentricities searched for a root (the ratio runs from the cone's to 1 over them)
R_RANGE = (1e-3, 1e3)
#: grid points per decade of R used to bracket the root before Brent's method
_PER_DECADE = 20

__all__ = [
    "CapCalibration",
    "calibrate_R",
    "case_calibration",
    "calibration_fields",
    "cone_ratio",
    "elastic_ratio",
    "loading_ratio",
    "radial_strain_rate",
]


def cone_ratio(alpha: float) -> float:
    """``sigma_r / sigma_z`` on the cone in triaxial compression (cohesion 0):
    ``(1 - sqrt3 alpha) / (1 + 2 sqrt3 alpha)`` (phi = 37 deg, outer cone: 0.2486)."""
    s = SQRT3 * alpha
    return (1.0 - s) / (1.0 + 2.0 * s)


def elastic_ratio(nu: float) -> float:
    """``nu / (1 - nu)``: the ratio of elastic confined loading or unloading (eq 2.22)."""
    return nu / (1.0 - nu)


def _cap_point(K: float, R: float, alpha: float) -> tuple[float, float, float, float]:
    """``(xi, t, L, X)`` of the stress ``(sigma_z, sigma_r) = (1, K)`` and the cap through it
    (cohesion 0): ``L`` the root in ``(0, xi)`` of ``(xi - L)^2 + R^2 t^2 = R^2 alpha^2 L^2``,
    written without cancellation for every sign of ``1 - R^2 alpha^2``."""
    xi = 1.0 + 2.0 * K
    t = (1.0 - K) / SQRT3
    a = 1.0 - (R * alpha) ** 2
    c = xi * xi + (R * t) ** 2
    L = c / (xi + math.sqrt(max(xi * xi - a * c, 0.0)))
    return xi, t, L, (1.0 + R * alpha) * L


def radial_strain_rate(
    K: float, R: float, E: float, nu: float, alpha: float, W: float, D: float, sigma: float = 0.0
) -> float:
    """Radial strain per unit axial stress (1/MPa, compression positive) of the proportional
    path ``dsigma = (1, K, K) ds`` on the cap at axial stress ``sigma`` (0: the small-stress
    limit); zero where ``K`` is the cap's oedometric loading ratio."""
    xi, t, L, X = _cap_point(K, R, alpha)
    u = xi - L
    v = R * R * t / SQRT3
    n_r = u - 0.5 * v  # halves of the flow components (the factors 2 cancel)
    n_s = (u + v) + 2.0 * K * n_r  # n . (1, K, K)
    g_x = -(X - L) + (X - xi) / (1.0 + R * alpha)  # < 0: the cap grows with X
    kappa_prime = W * D / 3.0 * math.exp(-D * sigma * X / 3.0)
    return (K - nu * (1.0 + K)) / E + kappa_prime * n_r * n_s / (-g_x * 3.0 * u)


def _root(f: Any, lo: float, hi: float, log: bool) -> float | None:
    """The root of ``f`` in ``(lo, hi)`` (bracketed on a grid, then Brent), or None."""
    from scipy.optimize import brentq

    n = max(int(_PER_DECADE * math.log10(hi / lo)), 8) if log else 200
    grid = (
        [lo * (hi / lo) ** (i / n) for i in range(n + 1)]
        if log
        else [lo + (hi - lo) * i / n for i in range(n + 1)]
    )
    values = [f(x) for x in grid]
    for a, b, fa, fb in zip(grid, grid[1:], values, values[1:], strict=False):
        if fa == 0.0:
            return a
        if fa * fb < 0.0:
            return float(brentq(f, a, b, xtol=1e-15, rtol=1e-15, maxiter=200))
    return None


def loading_ratio(
    R: float, E: float, nu: float, alpha: float, W: float, D: float, sigma: float = 0.0
) -> float:
    """The cap's oedometric loading ratio ``sigma_r / sigma_z`` for eccentricity R (the
    ratio that keeps the radial strain zero), at axial stress ``sigma`` (0: small-stress
    limit); cohesion 0. The reference case (R = 1.4, alpha = 0.2898, nu = 0.32, E = 15 MPa,
    W = 0.28, D = 7.25 /MPa) gives 0.3310 (the driver: 0.3310 at the first increment)."""
    lo, hi = cone_ratio(alpha), 1.0
    span = hi - lo
    K = _root(
        lambda k: radial_strain_rate(k, R, E, nu, alpha, W, D, sigma),
        lo + 1e-9 * span,
        hi - 1e-9 * span,
        log=False,
    )
    if K is None:
        raise ValueError(f"no oedometric loading ratio on the cap for R = {R:g}")
    return K


@functools.lru_cache(maxsize=256)
def calibrate_R(k0_nc: float, E: float, nu: float, alpha: float, W: float, D: float) -> float:
    """The cap eccentricity R whose oedometric loading ratio (small-stress limit) is
    ``k0_nc``; :class:`~granucol.errors.InputError` on ``material.k0_nc`` where none is.

    ``k0_nc`` must lie between the cone's ratio (:func:`cone_ratio`) and 1: below, the
    confined stress would be outside the cone; at 1 the flow would be isotropic.
    """
    field = "material.k0_nc"
    if not alpha > 0.0:
        raise InputError("needs a cone with friction (material.phi > 0)", field=field)
    lo = cone_ratio(alpha)
    if not lo < k0_nc < 1.0:
        raise InputError(
            f"must lie between the cone's ratio {lo:.4g} and 1 (exclusive), got "
            f"{k0_nc:g}: no cap shape gives it",
            field=field,
        )
    R = _root(lambda r: radial_strain_rate(k0_nc, r, E, nu, alpha, W, D), *R_RANGE, log=True)
    if R is None:
        ends = []
        for r in R_RANGE:
            try:
                ends.append(f"{loading_ratio(r, E, nu, alpha, W, D):.4g}")
            except ValueError:
                ends.append("?")
        raise InputError(
            f"{k0_nc:.10g} is not reached by any cap eccentricity R in "
            f"[{R_RANGE[0]:g}, {R_RANGE[1]:g}] (their ratios run from {ends[0]} "
            f"to {ends[1]} with these E, nu, W, D)",
            field=field,
        )
    return R


@dataclass(frozen=True)
class CapCalibration:
    """The cap parameter solved for from ``material.k0_nc``: ``parameter`` (the case key),
    its solved ``value``, the ``case_value`` of [material.cap] it replaces; ``nu_ur`` is the
    case's ``material.nu``, with the calibrated cap an unloading-reloading Poisson ratio."""

    k0_nc: float
    value: float
    case_value: float
    cone_ratio: float
    nu_ur: float
    parameter: str = "material.cap.R"
    reference: str = "small-stress limit of normal consolidation, kappa' = W D / 3"

    def to_dict(self) -> dict[str, Any]:
        """The JSON object ``k0_nc_calibration`` of the commands."""
        return {
            "parameter": self.parameter,
            "value": self.value,
            "k0_nc": self.k0_nc,
            "case_value": self.case_value,
            "cone_ratio": self.cone_ratio,
            "nu_ur": self.nu_ur,
            "elastic_ratio": elastic_ratio(self.nu_ur),
            "reference": self.reference,
        }


def calibration(
    k0_nc: float,
    E: float,
    nu: float,
    phi_rad: float,
    cohesion: float,
    matching: str,
    W: float,
    D: float,
    R_case: float,
) -> CapCalibration:
    """:func:`calibrate_R` from Mohr-Coulomb phi (cohesion must be 0)."""
    from granucol.constitutive.plasticity import drucker_prager_constants

    if cohesion != 0.0:
        raise InputError(
            "needs material.cohesion = 0 (the calibration uses the self-similar "
            "cap of a cohesionless material)",
            field="material.k0_nc",
        )
    alpha, _ = drucker_prager_constants(phi_rad, cohesion, matching)
    R = calibrate_R(float(k0_nc), float(E), float(nu), float(alpha), float(W), float(D))
    return CapCalibration(float(k0_nc), R, float(R_case), cone_ratio(alpha), float(nu))


def case_calibration(material: Any) -> CapCalibration | None:
    """The calibration of a case's ``[material]`` section (a ``MaterialSection`` or a case),
    None without ``k0_nc``. The one place the cap's R is solved for: the material models
    (:func:`granucol.constitutive.from_case`), the case check and the commands' JSON use it."""
    mat = getattr(material, "material", material)
    if getattr(mat, "k0_nc", None) is None:
        return None
    return calibration(
        mat.k0_nc,
        mat.E,
        mat.nu,
        mat.phi_rad,
        mat.cohesion,
        mat.dp_matching,
        mat.cap.W,
        mat.cap.D,
        mat.cap.R,
    )


def calibration_fields(case: Any, model: str | None = None) -> dict[str, Any]:
    """``{"k0_nc_calibration": ...}`` for a command's JSON where ``model`` (default the
    case's) is a cap and ``material.k0_nc`` is set, else ``{}``."""
    if (model or case.material.model) not in ("cap", "cap-thesis"):
        return {}
    found = case_calibration(case)
    return {} if found is None else {"k0_nc_calibration": found.to_dict()}
