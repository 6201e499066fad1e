"""Measured mobilization tests: the CSV format, a least-squares fit of mu K, synthetic data.

Thesis section 4.4: the measured mobilization stresses were 3-5 times the prediction of the
wall friction and K measured apart; the fit gives the effective mu K the tests imply.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np

from granucol import janssen
from granucol.errors import InputError

__all__ = ["MEASUREMENT_COLUMNS", "SERIES_COLUMNS", "Measurements", "MobilizationFit",
           "fit_measurements", "read_measurements", "synthetic_measurements"]


#: The measured-mobilization CSV format (header names carry the units; more columns may
#: follow). ``support_MPa`` or ``top_weight_N`` gives the support (down) or top-weight (up)
#: stress of each test; without either the support is fitted. ``series`` and ``date`` are
#: optional text columns used to group the points in plots.
MEASUREMENT_COLUMNS = ("length_mm", "mobilization_stress_MPa")
#: the text columns that group the points, the first present wins
SERIES_COLUMNS = ("series", "date")


@dataclass(frozen=True)
class Measurements:
    """Measured mobilization tests (mm, MPa)."""

    path: str
    length: np.ndarray
    sigma_load: np.ndarray
    support: np.ndarray | None  # None: unknown, to be fitted
    series: tuple[str, ...]
    synthetic: bool = False  # the file says it is SYNTHETIC example data, not measured

    @property
    def label(self) -> str:
        """How plots name these points: "synthetic" or "measured"."""
        return "synthetic" if self.synthetic else "measured"


def read_measurements(path: str | Path, radius: float) -> Measurements:
    """Read a measured-mobilization CSV (see :data:`MEASUREMENT_COLUMNS` and docs)."""
    from granucol.identification.tables import Column, read_table
    from granucol.provenance import is_synthetic

    table = read_table(path, [Column("length", "mm"), Column("mobilization_stress", "MPa"),
                              Column("support", "MPa", required=False),
                              Column("top_weight", "N", required=False)], min_rows=2,
                       text_columns=SERIES_COLUMNS)
    name = str(path)
    if "support_MPa" in table and "top_weight_N" in table:
        raise InputError("give support_MPa or top_weight_N, not both", field=name)
    support = None
    if "support_MPa" in table:
        support = table["support_MPa"]
    elif "top_weight_N" in table:
        support = table["top_weight_N"] / (math.pi * radius**2)
    length, sigma = table["length_mm"], table["mobilization_stress_MPa"]
    for values, column in ((length, "length_mm"), (sigma, "mobilization_stress_MPa")):
        bad = np.nonzero(values <= 0)[0]
        if bad.size:
            raise InputError(f"{table.row_label(int(bad[0]))}, column '{column}': must be > 0",
                             field=name)
    if support is not None and np.any(support < 0):
        i = int(np.nonzero(support < 0)[0][0])
        raise InputError(f"{table.row_label(i)}: the support stress must be >= 0", field=name)
    series = next((table.text[c] for c in SERIES_COLUMNS if c in table.text),
                  ("",) * len(length))
    return Measurements(name, length, sigma, support, series, is_synthetic(path))


@dataclass(frozen=True)
class MobilizationFit:
    """Effective mu K (and support stress) fitted to measured mobilization stresses."""

    mu_K: Any  # identification.stats.Estimate
    support: Any | None
    predicted: np.ndarray
    log_residual_std: float
    ratio_to_case: float  # mean of measured / case prediction (thesis: 3-5)
    n: int

    def to_dict(self) -> dict[str, Any]:
        out = {"mu_K": self.mu_K.value, "mu_K_uncertainty": self.mu_K.to_dict(),
               "n": self.n, "predicted": self.predicted,
               "log_residual_std": self.log_residual_std,
               "measured_over_case_prediction": self.ratio_to_case}
        if self.support is not None:
            out["support"] = self.support.value
            out["support_uncertainty"] = self.support.to_dict()
        return out


def fit_measurements(case, data: Measurements, fit_support: bool | None = None
                     ) -> MobilizationFit:
    """Fit the effective mu K (and, where the data allows, the support) by least squares.

    The model is the Janssen mobilization stress of the case's direction and
    unit weight; residuals are taken in log space (the scatter of such tests
    is multiplicative: 30 % within a day, more between days). The support is
    fitted when the file gives none, or when ``fit_support`` asks for it (one
    common support for all rows); the covariance of the fit gives Student-t
    95 % intervals.
    """
    from scipy.optimize import least_squares

    from granucol.identification.stats import Estimate, covariance_from_jacobian

    radius, gamma = case.column.radius, case.material.unit_weight
    direction = case.loading.direction
    fit_s = data.support is None if fit_support is None else fit_support
    if not fit_s and data.support is None:
        raise InputError(f"{data.path} has no support_MPa or top_weight_N column: give one, "
                         "or fit the support with --fit-support", field="fit_support")
    n_params = 2 if fit_s else 1
    if data.length.size <= n_params:
        raise InputError(f"needs more than {n_params} rows to fit {n_params} parameter(s)",
                         field=data.path)
    if fit_s and np.unique(data.length).size < 2:
        raise InputError("fitting mu K and the support needs at least two column lengths",
                         field=data.path)

    def model(params: np.ndarray) -> np.ndarray:
        q = params[0]
        s = np.full_like(data.length, params[1]) if fit_s else data.support
        a = 2.0 * q / radius
        growth = np.exp(a * data.length)
        weight = gamma * (data.length if a == 0 else np.expm1(a * data.length) / a)
        return s * growth + (weight if direction == "up" else -weight)

    def residuals(params: np.ndarray) -> np.ndarray:
        m = model(params)
        return np.log(np.maximum(m, 1e-300)) - np.log(data.sigma_load)

    # start from the weightless log-linear regression log sigma = log s + (2 q / R) L; with a
    # known support it passes through the origin (one length is enough, no rank warning)
    if fit_s:
        slope, intercept = np.polyfit(data.length, np.log(data.sigma_load), 1)
    elif np.all(data.support > 0):
        y = np.log(data.sigma_load) - np.log(data.support)
        slope, intercept = float(data.length @ y) / float(data.length @ data.length), 0.0
    else:  # a zero support (pushed up with no top weight): the weight alone, the case's mu K
        from granucol.janssen.column import column_from_case

        slope, intercept = 2.0 * case.wall.mu * column_from_case(case).K / radius, 0.0
    q0 = max(slope * radius / 2.0, 1e-6)
    x0 = np.array([q0, math.exp(intercept)]) if fit_s else np.array([q0])
    lower = np.full(n_params, 1e-9)
    sol = least_squares(residuals, x0, bounds=(lower, np.full(n_params, np.inf)),
                        x_scale="jac", xtol=1e-14, ftol=1e-14, gtol=1e-14)
    cov = covariance_from_jacobian(sol.jac, sol.fun)
    dof = data.length.size - n_params
    q = Estimate.normal(float(sol.x[0]), float(math.sqrt(cov[0, 0])), "covariance", dof=dof,
                        lower=0.0)
    s_est = (Estimate.normal(float(sol.x[1]), float(math.sqrt(cov[1, 1])), "covariance",
                             dof=dof, lower=0.0) if fit_s else None)
    column = janssen.column_from_case(case)
    supports = (np.full_like(data.length, case.loading.support) if data.support is None
                else data.support)
    case_prediction = np.array([
        janssen.mobilization_stress(s, gamma, column.K, case.wall.mu, radius, length, direction)
        for s, length in zip(supports, data.length, strict=True)])
    ratio = float(np.mean(data.sigma_load / case_prediction))
    return MobilizationFit(q, s_est, model(sol.x), float(np.std(sol.fun, ddof=n_params)), ratio,
                           int(data.length.size))


def synthetic_measurements(mu_K: float = 0.34, radius: float = 37.5, seed: int = 2006,
                           scatter: float = 0.2) -> list[dict[str, Any]]:
    """SYNTHETIC mobilization tests (not measured): the thesis prints no raw data.

    Lengths 75 / 150 / 225 mm, top weights giving 0.002 / 0.006 / 0.010 MPa,
    three repeats on each of two days, weightless Janssen law with an
    effective ``mu_K`` (0.34: about four times the prediction of mu = 0.36,
    K = 0.47, as the thesis's experiments were 3-5 times higher) and a
    lognormal scatter of ``scatter`` (CoV) with median 1.
    """
    rng = np.random.default_rng(seed)
    area = math.pi * radius**2
    rows = []
    for day in ("2006-03-14", "2006-03-21"):
        for length in (75.0, 150.0, 225.0):
            for support in (0.002, 0.006, 0.010):
                for _ in range(3):
                    exact = support * math.exp(2 * mu_K * length / radius)
                    # multiplicative scatter about the law (median 1), as the log-space fit assumes
                    factor = float(rng.lognormal(0.0, math.sqrt(math.log1p(scatter**2))))
                    rows.append({"length_mm": length, "top_weight_N": round(support * area, 3),
                                 "mobilization_stress_MPa": round(exact * factor, 6),
                                 "series": day})
    return rows
