"""The oedometer at the material point: loading ratio, locked-in ratio, and the nu_ur study.

:func:`oedometric_ratios` loads a material in uniaxial strain to an axial stress ``p_max``
and unloads it to zero axial stress (:func:`.driver.oedometer`): the loading ratio
``K_L = sigma_r / sigma_z`` at the peak and the ratio ``sigma_r / p_max`` left at
``sigma_z = 0`` (the locked-in ratio). Unloading is elastic in confined strain,
``d sigma_r = K_e d sigma_z`` with ``K_e = nu / (1 - nu)``, so the closed form
(:func:`locked_in_closed_form`) is ``K_L - K_e`` where ``K_L > K_e`` and the path stays inside
the cone, 0 where ``K_L <= K_e`` (the ratio falls to the cone's active ratio and the stress
slides down the cone to the apex).

:func:`nu_ur_study` runs it over unloading-reloading Poisson ratios nu_ur, for the case's cap
(R of [material.cap]) and for the cap calibrated to ``k0_nc`` (:mod:`.k0_nc`): with the case's
R the loading ratio is fixed by the cap's shape (0.33 for the reference case) whatever nu_ur;
with ``k0_nc`` it stays at ``k0_nc`` and the locked-in ratio is ``k0_nc - nu_ur / (1 - nu_ur)``.
``granucol point nu-ur`` prints it. All stresses compression-positive here.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass, field
from typing import Any

from granucol.constitutive.k0_nc import SQRT3, elastic_ratio
from granucol.results import Result

#: the nu_ur of the study by default (granular unloading: about 0.1-0.25)
NU_UR = (0.1, 0.15, 0.2, 0.25, 0.3, 0.35)
CAP_MODELS = ("cap", "cap-thesis")

__all__ = [
    "NU_UR",
    "NuUrStudy",
    "OedometricRatios",
    "locked_in_closed_form",
    "nu_ur_study",
    "oedometric_ratios",
]


def locked_in_closed_form(loading: float, nu: float, alpha: float) -> float:
    """``sigma_r / p_max`` at ``sigma_z = 0`` after elastic confined unloading from the ratio
    ``loading`` (cohesion 0): ``loading - nu / (1 - nu)`` where that is positive and the
    passive side of the cone does not cut it off (``2 sqrt3 alpha >= 1``: every
    ``sigma_r >= 0`` at ``sigma_z = 0`` is inside; phi = 37 deg, outer cone: 1.0038), else 0."""
    locked = loading - elastic_ratio(nu)
    if locked <= 0.0 or 2.0 * SQRT3 * alpha < 1.0:
        return 0.0
    return locked


@dataclass(frozen=True)
class OedometricRatios(Result):
    """One oedometer loaded to ``pressure`` and unloaded to zero axial stress."""

    pressure: float  # MPa, the peak axial stress p_max
    loading_ratio: float  # sigma_r / sigma_z at the peak
    locked_in_ratio: float  # sigma_r / p_max at sigma_z = 0
    elastic_ratio: float  # nu / (1 - nu)
    locked_in_closed_form: float
    end_regime: str
    R: float | None = None  # the cap's eccentricity, None for other models

    def to_dict(self) -> dict[str, Any]:
        return {
            "pressure": self.pressure,
            "loading_ratio": self.loading_ratio,
            "locked_in_ratio": self.locked_in_ratio,
            "elastic_ratio": self.elastic_ratio,
            "locked_in_closed_form": self.locked_in_closed_form,
            "end_regime": self.end_regime,
            "R": self.R,
        }


def oedometric_ratios(
    material: Any, pressure: float = 0.1, increments: int = 50
) -> OedometricRatios:
    """The loading and the locked-in ratio of ``material`` (any model of
    :mod:`granucol.constitutive`) in an oedometer loaded to ``pressure`` (MPa) and unloaded."""
    from granucol.constitutive import driver

    return ratios_of(driver.oedometer(material, pressure, increments), material, increments)


def ratios_of(result: Any, material: Any, increments: int) -> OedometricRatios:
    """:class:`OedometricRatios` of a :func:`.driver.oedometer` result (tension-positive)."""
    peak = -result.stress[increments]
    end = -result.stress[-1]
    alpha = getattr(material, "alpha", math.inf)  # elastic: no cone
    loading = float(peak[0] / peak[1])
    return OedometricRatios(
        float(peak[1]),
        loading,
        float(end[0] / peak[1]) + 0.0,
        elastic_ratio(material.nu),
        locked_in_closed_form(loading, material.nu, alpha),
        result.regime[-1],
        getattr(material, "R", None),
    )


@dataclass(frozen=True)
class NuUrStudy(Result):
    """:func:`nu_ur_study`: per nu_ur the case's cap and the cap calibrated to ``k0_nc``."""

    k0_nc: float
    pressure: float
    model: str
    case_R: float
    rows: list[dict[str, Any]] = field(default_factory=list)
    reference: dict[str, Any] = field(default_factory=dict)

    def to_dict(self) -> dict[str, Any]:
        return {
            "k0_nc": self.k0_nc,
            "pressure": self.pressure,
            "model": self.model,
            "case_R": self.case_R,
            "rows": self.rows,
            "reference": self.reference,
            "units": {"pressure": "MPa", "ratios": "sigma_r / sigma_z, sigma_r / p_max"},
        }


def nu_ur_study(
    case: Any,
    k0_nc: float,
    nu_ur: Sequence[float] = NU_UR,
    pressure: float = 0.1,
    increments: int = 50,
) -> NuUrStudy:
    """The oedometer of ``case`` over ``nu_ur`` (``material.nu``), with the case's cap
    (``material.k0_nc`` unset) and with the cap calibrated to ``k0_nc``; ``reference``: the
    case itself as given (its nu, its k0_nc if any) and ``nu / (1 - nu)``, the loading ratio
    that the case's nu implies elastically (eq 2.22)."""
    from granucol.constitutive import from_case
    from granucol.constitutive.k0_nc import case_calibration

    model = case.material.model if case.material.model in CAP_MODELS else "cap"
    rows = []
    for nu in nu_ur:
        own = case.with_overrides({"material.nu": nu, "material.k0_nc": None})
        calibrated = case.with_overrides({"material.nu": nu, "material.k0_nc": k0_nc})
        rows.append(
            {
                "nu_ur": float(nu),
                "elastic_ratio": elastic_ratio(nu),
                "case_cap": oedometric_ratios(
                    from_case(own, model), pressure, increments
                ).to_dict(),
                "calibrated": {
                    **oedometric_ratios(
                        from_case(calibrated, model), pressure, increments
                    ).to_dict(),
                    "k0_nc_calibration": case_calibration(calibrated).to_dict(),
                },
            }
        )
    given = oedometric_ratios(from_case(case, model), pressure, increments).to_dict()
    reference = {"nu": case.material.nu, "k0_nc": case.material.k0_nc, **given}
    return NuUrStudy(float(k0_nc), float(pressure), model, case.material.cap.R, rows, reference)
