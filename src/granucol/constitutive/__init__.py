"""Constitutive models behind one vectorized, UMAT-like interface (see :mod:`.base`).

Tension-positive Voigt stresses and strains (engineering shears), axisymmetric
``(rr, zz, tt, rz)`` or 3D ``(xx, yy, zz, yz, xz, xy)``.

- :class:`LinearElastic` (E, nu; ``from_bulk_shear``, ``from_constrained``)
- :class:`DruckerPrager` (thesis 5.2, eqs 5.15-5.23), perfectly plastic, associated
- :class:`DruckerPragerCap` (thesis 5.3, eqs 5.24-5.31; hardening in the hydrostatic form of
  eq 4.14, cap of eq 5.25 with X = L + R F(L)): fully
  implicit closest-point return with the consistent tangent
- :class:`ThesisCap` (``cap-thesis``): the Appendix B algorithm (explicit sub-steps, regula
  falsi, continuum tangent)
- :func:`from_case` builds the model named by ``case.material.model``; with
  ``material.k0_nc`` the cap's R is the one :mod:`.k0_nc` solves for that loading ratio
  (:func:`case_calibration`, :class:`CapCalibration`)
- :mod:`.oedometric`: loading and locked-in ratio of an oedometer, the study over nu_ur.
"""

from __future__ import annotations

from typing import Any

from granucol.constitutive.base import REGIME_NAMES, Material
from granucol.constitutive.elastic import LinearElastic
from granucol.constitutive.k0_nc import CapCalibration, case_calibration
from granucol.constitutive.plasticity import (
    DruckerPrager,
    DruckerPragerCap,
    drucker_prager_constants,
)
from granucol.constitutive.thesis_cap import ThesisCap

__all__ = [
    "REGIME_NAMES",
    "Material",
    "LinearElastic",
    "DruckerPrager",
    "DruckerPragerCap",
    "ThesisCap",
    "drucker_prager_constants",
    "from_case",
    "CapCalibration",
    "case_calibration",
]


def from_case(case: Any, model: str | None = None) -> Material:
    """The material of ``case.material`` (``model`` overrides ``case.material.model``); a cap
    with ``material.k0_nc`` set gets R from :func:`.k0_nc.case_calibration`."""
    from granucol.choices import MATERIAL_MODELS
    from granucol.errors import InputError

    mat = case.material
    name = model or mat.model
    if name not in MATERIAL_MODELS:
        raise InputError(f"must be one of {', '.join(MATERIAL_MODELS)}", field="material.model")
    if name == "elastic":
        return LinearElastic(mat.E, mat.nu)
    alpha, k = drucker_prager_constants(mat.phi_rad, mat.cohesion, mat.dp_matching)
    # case values the models cannot take are bad input (exit 2), not internal errors
    if name == "drucker-prager" and alpha <= 0.0 and k <= 0.0:
        raise InputError(
            f"phi = 0 with cohesion 0 leaves no elastic domain for '{name}'", field="material.phi"
        )
    if name in ("cap", "cap-thesis") and alpha <= 0.0:
        raise InputError(
            f"must be > 0 for '{name}' (the cap meets the cone only if alpha > 0)",
            field="material.phi",
        )
    # material.k0_nc: the cap's R solved for the oedometric loading ratio (one place)
    calibrated = case_calibration(mat) if name in ("cap", "cap-thesis") else None
    R = calibrated.value if calibrated is not None else mat.cap.R
    cap = {"R": R, "W": mat.cap.W, "D": mat.cap.D, "X0": mat.cap.X0}
    try:
        if name == "drucker-prager":
            return DruckerPrager(mat.E, mat.nu, alpha, k)
        if name == "cap":
            return DruckerPragerCap(mat.E, mat.nu, alpha, k, **cap)
        return ThesisCap(mat.E, mat.nu, alpha, k, **cap)
    except ValueError as exc:
        raise InputError(str(exc), field="material") from None
