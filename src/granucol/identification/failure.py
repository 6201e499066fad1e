"""Mohr-Coulomb envelope from a triaxial failure series (thesis 4.3.1, Fig 4.12).

Each test fails at the peak axial stress sigma_1 under the cell pressure
sigma_3 (compression positive). Its Mohr circle has centre p = (sigma_1 +
sigma_3)/2 and radius q = (sigma_1 - sigma_3)/2; the line tau = c + sigma tan phi
(eq 2.3) is tangent to it when the distance from the centre to the line equals
the radius, q = c cos phi + p sin phi. phi and c >= 0 minimise the sum of
squared tangency residuals (scipy.optimize.least_squares with bounds); their
covariance is s^2 (J^T J)^-1. With c = 0 on its bound the interval for c is
one-sided, [0, c + 1.96 se].

The matching Drucker-Prager constants (eqs 5.15-5.17) come from
:func:`drucker_prager_from_mohr_coulomb`.

CSV format (more columns may follow)::

    cell_pressure_MPa,peak_axial_stress_MPa
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np
from scipy.optimize import least_squares

from granucol.choices import DP_MATCHINGS
from granucol.constitutive import drucker_prager_constants
from granucol.errors import InputError
from granucol.identification.stats import Estimate, covariance_from_jacobian
from granucol.identification.tables import Column, Table, read_table

COLUMNS = (Column("cell_pressure", "MPa"), Column("peak_axial_stress", "MPa"))
MATCHINGS = DP_MATCHINGS


def drucker_prager_from_mohr_coulomb(
    phi_deg: float, cohesion: float, matching: str = "outer"
) -> tuple[float, float]:
    """alpha and k (MPa) matching Mohr-Coulomb phi (deg), c (MPa); eqs 5.15-5.17.

    Validates the input, then calls the constitutive package's
    :func:`granucol.constitutive.drucker_prager_constants` (outer cone: eqs
    5.15-5.17; inner cone; plane strain), so the fit and the material models
    cannot disagree. Convention: f = alpha I1 + sqrt(J2) - k, I1 tension-positive.
    """
    if not 0.0 <= phi_deg < 90.0:
        raise InputError(f"must lie in [0, 90) deg, got {phi_deg:g}", field="phi_deg")
    if cohesion < 0:
        raise InputError(f"must be >= 0, got {cohesion:g} MPa", field="cohesion")
    if matching not in MATCHINGS:
        raise InputError(
            f"must be one of {', '.join(MATCHINGS)}, got {matching!r}", field="matching"
        )
    return drucker_prager_constants(math.radians(phi_deg), cohesion, matching)


@dataclass(frozen=True)
class MohrCoulombFit:
    phi_deg: Estimate
    cohesion: Estimate
    covariance: np.ndarray  # of (phi [deg], c [MPa])
    cell_pressure: np.ndarray
    peak_axial_stress: np.ndarray
    matching: str
    alpha: Estimate
    k: Estimate

    def to_dict(self) -> dict[str, Any]:
        return {
            "phi_deg": self.phi_deg.value,
            "cohesion": self.cohesion.value,
            "alpha": self.alpha.value,
            "k": self.k.value,
            "matching": self.matching,
            "n_tests": int(self.cell_pressure.size),
            "correlation_phi_c": _correlation(self.covariance),
            "units": {"phi_deg": "deg", "cohesion": "MPa", "k": "MPa"},
            "uncertainty": {
                "phi_deg": self.phi_deg.to_dict(),
                "cohesion": self.cohesion.to_dict(),
                "alpha": self.alpha.to_dict(),
                "k": self.k.to_dict(),
            },
        }


def _correlation(cov: np.ndarray) -> float | None:
    d = np.sqrt(np.diag(cov))
    return float(cov[0, 1] / (d[0] * d[1])) if np.all(d > 0) else None


def fit_mohr_coulomb(table: Table, matching: str = "outer") -> MohrCoulombFit:
    s3 = table["cell_pressure_MPa"]
    s1 = table["peak_axial_stress_MPa"]
    bad = np.flatnonzero(s3 < 0)
    if bad.size:
        raise table.error(
            f"{table.row_label(int(bad[0]))}, column 'cell_pressure_MPa': must be >= 0 "
            "(compression positive)"
        )
    bad = np.flatnonzero(s1 <= s3)
    if bad.size:
        raise table.error(
            f"{table.row_label(int(bad[0]))}: peak_axial_stress_MPa must exceed cell_pressure_MPa"
        )
    if np.unique(s3).size < 2 or s3.size < 3:
        raise table.error(
            f"too few points: {s3.size} tests at {np.unique(s3).size} cell pressures; the "
            "envelope needs at least 3 tests at 2 or more cell pressures"
        )
    # fitted in units of the largest deviator, so that the result does not depend on the
    # stress scale of the file (least_squares' tolerances and x_scale are absolute)
    unit = float(0.5 * np.max(s1 - s3))
    p, q = 0.5 * (s1 + s3) / unit, 0.5 * (s1 - s3) / unit

    def residuals(x: np.ndarray) -> np.ndarray:
        phi, c = x
        return c * np.cos(phi) + p * np.sin(phi) - q

    # start values from q = a + b p (b = sin phi, a = c cos phi); lstsq, not polyfit: a
    # degenerate file (every p equal) gives a minimum-norm start, not a RankWarning on stderr
    (b, a), *_ = np.linalg.lstsq(np.stack([p, np.ones_like(p)], axis=1), q, rcond=None)
    phi0 = math.asin(min(max(b, 0.01), 0.99))
    x0 = np.array([phi0, max(a / math.cos(phi0), 0.0)])
    sol = least_squares(residuals, x0, bounds=([0.0, 0.0], [math.radians(89.0), np.inf]))
    cov_rad = covariance_from_jacobian(sol.jac, sol.fun)
    scale = np.diag([180.0 / math.pi, unit])
    cov = scale @ cov_rad @ scale
    phi_deg, c = math.degrees(sol.x[0]), float(sol.x[1])
    if c < 1e-9 * float(q.max()):
        c = 0.0  # on its bound (least_squares stops a hair inside)
    c *= unit
    dof = s3.size - 2
    phi_est = Estimate.normal(phi_deg, math.sqrt(cov[0, 0]), "covariance", dof=dof)
    c_est = Estimate.normal(c, math.sqrt(cov[1, 1]), "covariance", dof=dof, lower=0.0)

    alpha, k = drucker_prager_from_mohr_coulomb(phi_deg, c, matching)
    h = 1e-6
    g = np.empty((2, 2))  # d(alpha, k) / d(phi_deg, c)
    a1, k1 = drucker_prager_from_mohr_coulomb(phi_deg + h, c, matching)
    g[:, 0] = (a1 - alpha) / h, (k1 - k) / h
    a2, k2 = drucker_prager_from_mohr_coulomb(phi_deg, c + h, matching)
    g[:, 1] = (a2 - alpha) / h, (k2 - k) / h
    cov_ak = g @ cov @ g.T
    alpha_est = Estimate.normal(alpha, math.sqrt(cov_ak[0, 0]), "delta method", dof=dof)
    k_est = Estimate.normal(k, math.sqrt(cov_ak[1, 1]), "delta method", dof=dof, lower=0.0)
    return MohrCoulombFit(phi_est, c_est, cov, s3, s1, matching, alpha_est, k_est)


def load_failure(path: str | Path, matching: str = "outer") -> MohrCoulombFit:
    return fit_mohr_coulomb(read_table(path, COLUMNS, min_rows=1), matching)
