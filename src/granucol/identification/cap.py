"""Cap calibration against an oedometer curve with the material-point driver (thesis 4.3, 6.2).

The flowmeter test (:mod:`.hardening`) gives W, D of eq 4.14 from the air
expelled under hydrostatic load. The uniaxial strain (oedometer) test of
Fig 4.9 measures the same material's compaction along another path. Here
the cap model itself (:class:`granucol.constitutive.DruckerPragerCap`, fully
implicit) is driven by :func:`granucol.constitutive.driver.run_path` along the
oedometer's stress path (uniaxial strain: radial and hoop strain zero, axial
stress controlled) inside a nonlinear least-squares fit of W, D (and R if
wanted): the residuals are the model's axial strain at the measured axial
stresses minus the measured strains, on the loading branches (unloading is
elastic and does not depend on W, D, R). E, nu, phi, c come from the case
(or from the other fits in ``granucol fit all``).

Parameters are fitted in logarithms (they are positive), so the 95 %
intervals exp(log x +- 1.96 se) are asymmetric; the covariance is
s^2 (J^T J)^-1 of the fit (finite-difference Jacobian). The loading points
of one specimen are correlated, so treat the intervals as a lower bound on
the uncertainty.

:func:`compare_with_flowmeter` reports how far the two routes disagree: the
ratio of the parameters, and the axial strain the flowmeter-based cap needs
to reach the measured peak stress against the measured one (the thesis:
about 10 % against 2 %, a factor of about five: the thesis's W and D do not reproduce its
own Fig 4.9).
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Any

import numpy as np
from scipy.optimize import least_squares

from granucol.constitutive import DruckerPragerCap, drucker_prager_constants
from granucol.constitutive import driver as mp
from granucol.errors import ConvergenceError
from granucol.identification.elastic import find_unloading_branches
from granucol.identification.stats import Estimate, covariance_from_jacobian
from granucol.identification.tables import Table

STRAIN, STRESS = mp.STRAIN, mp.STRESS


@dataclass(frozen=True)
class ElasticPlastic:
    """The parameters the calibration holds fixed (MPa, degrees)."""

    E: float
    nu: float
    phi_deg: float
    cohesion: float
    matching: str = "outer"
    X0: float = 0.0

    @classmethod
    def from_case(cls, case: Any) -> ElasticPlastic:
        m = case.material
        return cls(m.E, m.nu, m.phi, m.cohesion, m.dp_matching, m.cap.X0)

    def material(self, W: float, D: float, R: float) -> DruckerPragerCap:
        alpha, k = drucker_prager_constants(math.radians(self.phi_deg), self.cohesion,
                                            self.matching)
        return DruckerPragerCap(self.E, self.nu, alpha, k, R=R, W=W, D=D, X0=self.X0)


def oedometer_curve(
    fixed: ElasticPlastic, W: float, D: float, R: float, sigma_max: float, increments: int = 40
) -> tuple[np.ndarray, np.ndarray]:
    """Model loading curve of the uniaxial strain test: (axial stress, axial strain).

    Compression-positive, from the driver's tension-positive results: the axial
    stress is raised to ``sigma_max`` under stress control with eps_rr = eps_tt = 0.
    """
    seg = mp.Segment((0.0, -sigma_max, 0.0, 0.0), (STRAIN, STRESS, STRAIN, STRAIN), increments)
    res = mp.run_path(fixed.material(W, D, R), [seg])
    return -res.stress[:, 1], -res.strain[:, 1]


def loading_points(table: Table, stress: np.ndarray, strain: np.ndarray):
    """Rows of every loading branch (start of each specimen up to its first unloading)."""
    sample = table["sample"] if "sample" in table else None
    groups = [np.arange(len(table))] if sample is None else [
        np.flatnonzero(sample == sid) for sid in dict.fromkeys(sample.tolist())
    ]
    rows = []
    for g in groups:
        branches = find_unloading_branches(stress[g])
        stop = branches[0][0] + 1 if branches else g.size
        rows.append(g[:stop])
    idx = np.concatenate(rows)
    return stress[idx], strain[idx]


@dataclass(frozen=True)
class CapCalibration:
    W: Estimate
    D: Estimate
    R: Estimate
    fit_R: bool
    fixed: ElasticPlastic
    stress: np.ndarray  # measured loading points, MPa (compression positive)
    strain: np.ndarray
    rms_strain: float
    evaluations: int

    def curve(self, increments: int = 60) -> tuple[np.ndarray, np.ndarray]:
        return oedometer_curve(self.fixed, self.W.value, self.D.value, self.R.value,
                               float(self.stress.max()), increments)

    def to_dict(self) -> dict[str, Any]:
        unc = {"W": self.W.to_dict(), "D": self.D.to_dict()}
        if self.fit_R:
            unc["R"] = self.R.to_dict()
        return {
            "W": self.W.value,
            "D": self.D.value,
            "R": self.R.value,
            "fit_R": self.fit_R,
            "fixed": {"E": self.fixed.E, "nu": self.fixed.nu, "phi_deg": self.fixed.phi_deg,
                      "cohesion": self.fixed.cohesion, "matching": self.fixed.matching},
            "n_points": int(self.stress.size),
            "rms_strain_residual": self.rms_strain,
            "driver_runs": self.evaluations,
            "units": {"D": "1/MPa"},
            "uncertainty": unc,
        }


def calibrate_cap(
    table: Table,
    fixed: ElasticPlastic,
    start: tuple[float, float, float] = (0.28, 7.25, 1.4),
    fit_R: bool = False,
    increments: int = 40,
) -> CapCalibration:
    """Fit W, D (and R) so that the driven cap reproduces the oedometer loading curve."""
    stress_all = table["axial_stress_MPa"]
    strain_all = table["axial_strain"]
    s, e = loading_points(table, stress_all, strain_all)
    keep = s > 0
    s, e = s[keep], e[keep]
    if s.size < 4:
        raise table.error(f"too few points: {s.size} loading points for the cap calibration")
    sigma_max = float(s.max())
    W0, D0, R0 = start
    x0 = np.log([W0, D0, R0] if fit_R else [W0, D0])
    count = [0]
    penalty = 10.0 * max(float(np.abs(e).max()), 1e-3)

    def residuals(x: np.ndarray) -> np.ndarray:
        W, D = math.exp(x[0]), math.exp(x[1])
        R = math.exp(x[2]) if fit_R else R0
        count[0] += 1
        try:
            ms, me = oedometer_curve(fixed, W, D, R, sigma_max, increments)
        except (ConvergenceError, ValueError, FloatingPointError):
            return np.full(s.size, penalty)
        return np.interp(s, ms, me) - e

    sol = least_squares(residuals, x0, diff_step=1e-4, xtol=1e-10, ftol=1e-12, max_nfev=200)
    cov = covariance_from_jacobian(sol.jac, sol.fun)

    def est(i: int) -> Estimate:
        value, se = math.exp(sol.x[i]), math.sqrt(max(cov[i, i], 0.0))
        q = 1.959963984540054
        return Estimate(value, value * se, (math.exp(sol.x[i] - q * se),
                                             math.exp(sol.x[i] + q * se)),
                        "covariance (log-parameters)")

    R_est = est(2) if fit_R else Estimate.exact(R0)
    rms = float(np.sqrt(np.mean(sol.fun**2)))
    return CapCalibration(est(0), est(1), R_est, fit_R, fixed, s, e, rms, count[0])


def compare_with_flowmeter(
    calib: CapCalibration, W_flow: float, D_flow: float, increments: int = 60
) -> dict[str, Any]:
    """How far the flowmeter-based cap misses the oedometer curve, and the parameter ratios."""
    sigma_peak = float(calib.stress.max())
    measured = float(calib.strain[np.argmax(calib.stress)])
    try:
        _, e_flow = oedometer_curve(calib.fixed, W_flow, D_flow, calib.R.value, sigma_peak,
                                    increments)
        strain_flow = float(e_flow[-1])
    except ConvergenceError:
        strain_flow = math.nan
    _, e_oed = calib.curve(increments)
    p = 0.1
    eps_flow = W_flow * (1 - math.exp(-D_flow * p))
    eps_oed = calib.W.value * (1 - math.exp(-calib.D.value * p))
    return {
        "peak_axial_stress_MPa": sigma_peak,
        "measured_axial_strain_at_peak": measured,
        "flowmeter_cap_axial_strain_at_peak": strain_flow,
        "oedometer_cap_axial_strain_at_peak": float(e_oed[-1]),
        "strain_ratio_flowmeter_over_measured": strain_flow / measured if measured else None,
        "W_ratio_flowmeter_over_oedometer": W_flow / calib.W.value,
        "D_ratio_flowmeter_over_oedometer": D_flow / calib.D.value,
        "eps_vp_at_0.1MPa": {"flowmeter": eps_flow, "oedometer": eps_oed,
                             "ratio": eps_flow / eps_oed if eps_oed else None},
    }
