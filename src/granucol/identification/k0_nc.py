"""The fit step K0_nc: the lateral stress ratio of the wall friction test calibrates the cap.

The wall friction test (thesis 4.1, :mod:`.friction`) holds a layer of grains in the tube
under an axial stress: a confined, normally loaded layer whose ratio K = sigma_r / sigma_z
(its average over the tested range, :attr:`.friction.FrictionFit.K`) is the oedometric
loading ratio K0_nc. The step reports it as ``material.k0_nc`` and the cap eccentricity R
that :func:`granucol.constitutive.k0_nc.calibrate_R` solves for it with the material's E,
nu (then the unloading-reloading nu_ur), phi, c, W, D; where the cap cannot reach it (K at
or below the cone's ratio, a cohesive material) the step says why and sets no key.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Any

from granucol.errors import InputError
from granucol.identification.stats import Estimate

SOURCE = "friction.csv (K = sigma_r / sigma_z, mean over the tested range)"


@dataclass(frozen=True)
class K0ncStep:
    """K0_nc from the wall friction test and the cap's R solved for it (None: not reached,
    ``message`` says why)."""

    k0_nc: Estimate
    calibration: Any = None  # granucol.constitutive.k0_nc.CapCalibration
    message: str | None = None
    source: str = SOURCE

    def to_dict(self) -> dict[str, Any]:
        out: dict[str, Any] = {
            "k0_nc": self.k0_nc.value,
            "source": self.source,
            "uncertainty": {"k0_nc": self.k0_nc.to_dict()},
        }
        if self.calibration is not None:
            out["k0_nc_calibration"] = self.calibration.to_dict()
        if self.message is not None:
            out["message"] = self.message
        return out

    def line(self) -> str:
        """One line for the command's text output."""
        lo, hi = self.k0_nc.ci95
        head = f"k0_nc = K = {self.k0_nc.value:.4g} (95 %: {lo:.4g} .. {hi:.4g})"
        if self.calibration is None:
            return f"{head}; no cap: {self.message}"
        c = self.calibration
        return (
            f"{head}: the cap's R = {c.value:.4g} for it (nu = {c.nu_ur:g} as nu_ur; "
            f"[material.cap] R = {c.case_value:g})"
        )


def k0_nc_step(
    K: Estimate,
    E: float,
    nu: float,
    phi_deg: float,
    cohesion: float,
    matching: str,
    W: float,
    D: float,
    R: float,
) -> K0ncStep:
    """The step from the wall friction test's ``K`` and the material's other parameters."""
    from granucol.constitutive.k0_nc import calibration

    try:
        found = calibration(K.value, E, nu, math.radians(phi_deg), cohesion, matching, W, D, R)
    except InputError as exc:
        return K0ncStep(K, None, exc.message)
    return K0ncStep(K, found)


def step_for_case(K: Estimate, case: Any, matching: str | None = None, **fitted: float) -> K0ncStep:
    """:func:`k0_nc_step` with the parameters of ``case.material``, each replaced by a
    ``fitted`` one where given (``E``, ``nu``, ``phi``, ``cohesion``, ``W``, ``D``)."""
    m = case.material
    values = {
        "E": m.E,
        "nu": m.nu,
        "phi": m.phi,
        "cohesion": m.cohesion,
        "W": m.cap.W,
        "D": m.cap.D,
        **fitted,
    }
    return k0_nc_step(
        K,
        values["E"],
        values["nu"],
        values["phi"],
        values["cohesion"],
        matching or m.dp_matching,
        values["W"],
        values["D"],
        m.cap.R,
    )
