"""The mobilization force: the loading-end stress at which a column held by wall friction slides.

Thesis sections 3.6.3, 4.4 and 6.3. The Janssen route (eq 6.7, generalized
to a column with weight and to both directions) lives in
:mod:`granucol.janssen`; this module composes it (and the finite-element
route) into results for a :class:`granucol.cases.Case`.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np

from granucol import janssen
from granucol.errors import InputError

__all__ = ["MobilizationFit", "Measurements", "fit_measurements", "fourier_bessel_mobilization",
           "janssen_mobilization",
           "read_measurements"]


def janssen_mobilization(c, mu_range=None, k_range=None, phi_range=None) -> dict:
    """Janssen mobilization of a case as a JSON-ready dict (MPa, N, mm), optional bounds."""
    column = janssen.column_from_case(c)
    length = c.column.length
    sigma_load = column.mobilization_stress(c.loading.support, length, c.loading.direction)
    result = {
        "method": "janssen",
        "sigma_load": sigma_load,
        "force": sigma_load * column.area,
        "support": c.loading.support,
        "length": length,
        "direction": c.loading.direction,
        "K": column.K,
        "mu": c.wall.mu,
        "radius": c.column.radius,
        "unit_weight": c.material.unit_weight,
        "units": {"stress": "MPa", "force": "N", "length": "mm"},
    }
    if mu_range or k_range or phi_range:
        if phi_range and not isinstance(c.janssen.K, str):
            raise InputError("a phi range needs a phi-based K rule in janssen.K",
                             field="--phi-range")
        bounds = janssen.mobilization_bounds(
            c.loading.support, c.material.unit_weight, c.column.radius, length,
            mu_range=mu_range or (c.wall.mu, c.wall.mu),
            K_range=None if phi_range else (k_range or (column.K, column.K)),
            phi_range_rad=tuple(math.radians(p) for p in phi_range) if phi_range else None,
            K_rule=c.janssen.K if isinstance(c.janssen.K, str) else None,
            nu=c.material.nu, direction=c.loading.direction,
        )
        result["bounds"] = {
            "sigma_load_min": bounds.min, "sigma_load_max": bounds.max,
            "force_min": bounds.min * column.area, "force_max": bounds.max * column.area,
            "at_min": bounds.at_min, "at_max": bounds.at_max,
        }
    return result




def fourier_bessel_mobilization(case) -> dict:
    """Mobilization with the depth-dependent K(z) of the Fourier-Bessel improvement (Fig 3.13).

    The K(z) profile of the exact elastic column under a top load (two or
    ``fourier_bessel.iterations`` passes of eq 3.119) is independent of the
    load's magnitude in linear elasticity; it replaces the constant K in the
    generalized Janssen slice equation, which is then solved for the
    mobilization stress. The sampling length is raised to 4/3 of the column
    length when the case's is too short (it is a numerical parameter).
    """
    from granucol import fourier_bessel as fb

    sampling = max(case.fourier_bessel.sampling_length, 4.0 / 3.0 * case.column.length)
    problem = fb.from_case(case, sampling_length=sampling).with_(surcharge=1.0)
    improvement = fb.improve(problem, max(case.fourier_bessel.iterations, 1))
    k_of_z = improvement.final.k_function
    column = janssen.JanssenColumn(case.column.radius, k_of_z, case.wall.mu,
                                   case.material.unit_weight)
    sigma_load = column.mobilization_stress(case.loading.support, case.column.length,
                                            case.loading.direction)
    z = improvement.z
    return {"method": "fourier-bessel", "sigma_load": sigma_load,
            "force": sigma_load * column.area, "support": case.loading.support,
            "length": case.column.length, "direction": case.loading.direction,
            "K_z": {"z": z, "K": k_of_z(z)}, "iterations": len(improvement.iterations) - 1,
            "sampling_length": sampling}


# ------------------------------------------------------------------ measurements
#: The measured-mobilization CSV format (header names carry the units; more columns may
#: follow). ``support_MPa`` or ``top_weight_N`` gives the support (down) or top-weight (up)
#: stress of each test; without either the support is fitted. ``series`` and ``date`` are
#: optional text columns used to group the points in plots.
MEASUREMENT_COLUMNS = ("length_mm", "mobilization_stress_MPa")


@dataclass(frozen=True)
class Measurements:
    """Measured mobilization tests (mm, MPa)."""

    path: str
    length: np.ndarray
    sigma_load: np.ndarray
    support: np.ndarray | None  # None: unknown, to be fitted
    series: tuple[str, ...]


def read_measurements(path: str | Path, radius: float) -> Measurements:
    """Read a measured-mobilization CSV (see :data:`MEASUREMENT_COLUMNS` and docs)."""
    from granucol.identification.tables import Column, read_table

    table = read_table(path, [Column("length", "mm"), Column("mobilization_stress", "MPa"),
                              Column("support", "MPa", required=False),
                              Column("top_weight", "N", required=False)], min_rows=2)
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
    series = _text_column(Path(path), ("series", "date"), len(length))
    return Measurements(name, length, sigma, support, series)


def _text_column(path: Path, names: tuple[str, ...], n: int) -> tuple[str, ...]:
    import csv

    lines = [line for line in path.read_text(encoding="utf-8-sig").splitlines()
             if line.strip() and not line.lstrip().startswith("#")]
    reader = csv.DictReader(lines)
    rows = list(reader)
    for name in names:
        if reader.fieldnames and name in reader.fieldnames:
            return tuple((r.get(name) or "").strip() for r in rows[:n])
    return ("",) * n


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

    # start from the weightless log-linear regression log sigma = log s + (2 q / R) L
    slope, intercept = np.polyfit(data.length, np.log(data.sigma_load)
                                  - (0.0 if fit_s else np.log(np.maximum(data.support, 1e-300))),
                                  1)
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
