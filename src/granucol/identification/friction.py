"""In-situ wall friction test (thesis 4.1, eq 4.1, Figs 4.2-4.4).

A layer of grains (height h, 50 mm in the thesis) in the tube is held under an
axial stress by the loading machine; the tube hangs on the grains by wall
friction only. Force sensors of diameter d_s (9.5 mm) in the wall read the
radial force N; weights stacked on the tube are increased until the tube slides
at the critical weight T. Eq 4.1 read as the sensor geometry requires (sensor force over the
sensor area, the tube's weight over the wall area):

    sigma_r = N / (pi (d_s/2)^2),     tau_w = T / (2 pi R h).

Both are regressed on the axial stress with polynomials
y = a0 + a1 x + a2 x^2 (4.1.2 (2)); then mu(x) = tau_w(x) / sigma_r(x)
(eq 2.2, Fig 4.4) and its average over the tested range of axial stress
(0.36 in the thesis). Uncertainties: covariance of each regression and the
delta method (the two regressions are independent measurements).

The same radial regression gives the lateral stress ratio of the confined layer,
K(x) = sigma_r(x) / x, and its average over the tested range (``K``, delta method): the
oedometric loading ratio K0_nc that ``material.k0_nc`` calibrates the cap to
(:mod:`granucol.identification.k0_nc`).

CSV format (one row per sensor reading; more columns may follow)::

    axial_stress_MPa,sensor_depth_mm,sensor_radial_force_N,critical_tube_weight_N

``critical_tube_weight_N`` is the weight at which that test's tube slid (the
same on every sensor row of the test). An optional ``test`` column (an id)
groups the rows of one test; without it, rows with the same axial stress and
critical weight are one test. Metadata comments ``# sensor_diameter: 9.5 mm``
and ``# layer_height: 50 mm`` override the thesis's geometry; the tube radius
is the case's ``column.radius``.
"""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np

from granucol.identification.stats import Estimate
from granucol.identification.tables import Column, Table, read_table

COLUMNS = (
    Column("axial_stress", "MPa"),
    Column("sensor_depth", "mm"),
    Column("sensor_radial_force", "N"),
    Column("critical_tube_weight", "N"),
    Column("test", "", required=False),
)

SENSOR_DIAMETER_MM = 9.5
LAYER_HEIGHT_MM = 50.0


@dataclass(frozen=True)
class PolyFit:
    """Least-squares polynomial y = sum a_j x^j with the coefficients' covariance."""

    coefficients: np.ndarray  # a0, a1, a2, ...
    covariance: np.ndarray
    dof: int

    def __call__(self, x: np.ndarray | float) -> np.ndarray:
        return _vander(np.asarray(x, dtype=float), self.coefficients.size) @ self.coefficients

    def variance(self, x: np.ndarray | float) -> np.ndarray:
        v = _vander(np.asarray(x, dtype=float), self.coefficients.size)
        return np.einsum("...i,ij,...j->...", v, self.covariance, v)


def _vander(x: np.ndarray, p: int) -> np.ndarray:
    return x[..., None] ** np.arange(p)


def polyfit(x: np.ndarray, y: np.ndarray, degree: int = 2) -> PolyFit:
    """Ordinary least squares with covariance s^2 (V^T V)^-1.

    Solved in the scaled variable u = x / max|x| (the Vandermonde columns of x in MPa
    differ by orders of magnitude for small stresses, and lstsq / pinv cut small singular
    values), then transformed back to the coefficients of x.
    """
    x = np.asarray(x, dtype=float)
    unit = float(np.max(np.abs(x))) or 1.0
    v = _vander(x / unit, degree + 1)
    coef_u, *_ = np.linalg.lstsq(v, y, rcond=None)
    resid = y - v @ coef_u
    dof = max(len(y) - (degree + 1), 1)
    s2 = float(resid @ resid) / dof
    back = unit ** -np.arange(degree + 1.0)  # a_k = b_k / unit^k
    cov_u = s2 * np.linalg.pinv(v.T @ v)
    return PolyFit(coef_u * back, cov_u * np.outer(back, back), dof)


@dataclass(frozen=True)
class FrictionFit:
    """Regressions of Figs 4.2 and 4.3 and the friction coefficient of Fig 4.4."""

    axial_stress: np.ndarray  # per sensor reading, MPa
    radial_stress: np.ndarray  # per sensor reading, MPa (compression positive)
    sensor_depth: np.ndarray  # per sensor reading, mm
    test_axial_stress: np.ndarray  # per test, MPa
    wall_shear: np.ndarray  # per test, MPa
    radial_fit: PolyFit
    shear_fit: PolyFit
    mu: Estimate  # average over the tested range
    x_range: tuple[float, float]
    K: Estimate | None = None  # average sigma_r / sigma_z over the tested range

    def K_of(self, x: np.ndarray | float) -> tuple[np.ndarray, np.ndarray]:
        """K(x) = sigma_r(x) / x and its standard error (the radial regression's covariance)."""
        x = np.asarray(x, dtype=float)
        return self.radial_fit(x) / x, np.sqrt(self.radial_fit.variance(x)) / x

    def mu_of(self, x: np.ndarray | float) -> tuple[np.ndarray, np.ndarray]:
        """mu(x) = tau_w(x) / sigma_r(x) and its standard error (delta method)."""
        x = np.asarray(x, dtype=float)
        s, t = self.radial_fit(x), self.shear_fit(x)
        var = self.shear_fit.variance(x) / s**2 + t**2 * self.radial_fit.variance(x) / s**4
        return t / s, np.sqrt(var)

    def depth_ratios(self) -> dict[str, list[float]]:
        """Mean reading / regression per sensor depth (4.1.2 (1): stresses vary with depth)."""
        ratio = self.radial_stress / self.radial_fit(self.axial_stress)
        depths = np.unique(self.sensor_depth)
        return {"sensor_depth_mm": depths.tolist(),
                "mean_ratio": [float(ratio[self.sensor_depth == d].mean()) for d in depths]}

    def to_dict(self) -> dict[str, Any]:
        grid = np.linspace(*self.x_range, 9)
        mu, se = self.mu_of(grid)
        K, K_se = self.K_of(grid)
        K_fields = {} if self.K is None else {
            "K": self.K.value,
            "K_of_axial_stress": {"axial_stress_MPa": grid, "K": K, "stderr": K_se}}
        return {
            "mu": self.mu.value,
            **K_fields,
            "radial_stress_coefficients": self.radial_fit.coefficients,
            "wall_shear_coefficients": self.shear_fit.coefficients,
            "mu_of_axial_stress": {
                "axial_stress_MPa": grid,
                "mu": mu,
                "stderr": se,
            },
            "axial_stress_range_MPa": list(self.x_range),
            "radial_stress_over_fit_by_depth": self.depth_ratios(),
            "n_readings": int(self.axial_stress.size),
            "n_tests": int(self.test_axial_stress.size),
            "units": {"coefficients": "y[MPa] = a0 + a1 x[MPa] + a2 x[MPa]^2"},
            "uncertainty": {
                "mu": self.mu.to_dict(),
                **({} if self.K is None else {"K": self.K.to_dict()}),
                "radial_stress_coefficients": {
                    "stderr": np.sqrt(np.diag(self.radial_fit.covariance)),
                    "method": "covariance",
                },
                "wall_shear_coefficients": {
                    "stderr": np.sqrt(np.diag(self.shear_fit.covariance)),
                    "method": "covariance",
                },
            },
        }


def fit_friction(
    table: Table,
    tube_radius: float,
    sensor_diameter: float | None = None,
    layer_height: float | None = None,
    degree: int = 2,
) -> FrictionFit:
    """Eq 4.1 with polynomial regressions; geometry in mm (metadata, then thesis values)."""
    if sensor_diameter is None:
        sensor_diameter = table.meta_quantity("sensor_diameter", "length") or SENSOR_DIAMETER_MM
    if layer_height is None:
        layer_height = table.meta_quantity("layer_height", "length") or LAYER_HEIGHT_MM
    x = table["axial_stress_MPa"]
    force = table["sensor_radial_force_N"]
    weight = table["critical_tube_weight_N"]
    for header, values in (
        ("axial_stress_MPa", x),
        ("sensor_radial_force_N", force),
        ("critical_tube_weight_N", weight),
    ):
        bad = np.flatnonzero(values < 0)
        if bad.size:
            raise table.error(
                f"{table.row_label(int(bad[0]))}, column '{header}': must be >= 0 "
                "(compression positive)"
            )
    levels = np.unique(x)
    if levels.size < degree + 1:
        raise table.error(
            f"too few points: {levels.size} distinct axial stress levels, the degree-{degree} "
            f"regression needs at least {degree + 1}"
        )
    sensor_area = np.pi * (sensor_diameter / 2.0) ** 2
    wall_area = 2.0 * np.pi * tube_radius * layer_height
    radial = force / sensor_area

    if "test" in table:
        _, first = np.unique(table["test"], return_index=True)
    else:
        _, first = np.unique(np.column_stack([x, weight]), axis=0, return_index=True)
    first = np.sort(first)
    tx, shear = x[first], weight[first] / wall_area
    if np.unique(tx).size < degree + 1 or tx.size <= degree + 1:
        raise table.error(
            f"too few points: {tx.size} tests at {np.unique(tx).size} axial stress levels for "
            f"the degree-{degree} regression of the wall shear"
        )
    if x.size <= degree + 1:
        raise table.error(f"too few points: {x.size} sensor readings")

    radial_fit = polyfit(x, radial, degree)
    shear_fit = polyfit(tx, shear, degree)
    lo, hi = float(levels.min()), float(levels.max())
    grid = np.linspace(lo, hi, 201)
    s, t = radial_fit(grid), shear_fit(grid)
    if np.any(s <= 0):
        raise table.error("the radial stress regression is not positive over the tested range")
    mu_grid = t / s
    v = _vander(grid, degree + 1)
    g_shear = (v / s[:, None]).mean(axis=0)
    g_radial = (-(t / s**2)[:, None] * v).mean(axis=0)
    var = g_shear @ shear_fit.covariance @ g_shear + g_radial @ radial_fit.covariance @ g_radial
    dof = min(radial_fit.dof, shear_fit.dof)
    mu = Estimate.normal(float(mu_grid.mean()), float(np.sqrt(var)), "delta method", dof=dof)
    return FrictionFit(x, radial, table["sensor_depth_mm"], tx, shear, radial_fit, shear_fit, mu,
                       (lo, hi), lateral_ratio(radial_fit, grid))


def lateral_ratio(radial_fit: PolyFit, grid: np.ndarray) -> Estimate:
    """The mean of K(x) = sigma_r(x) / x over ``grid`` (x > 0), delta method on the radial
    regression (linear in its coefficients: exact)."""
    g = (_vander(grid, radial_fit.coefficients.size) / grid[:, None]).mean(axis=0)
    K = float(g @ radial_fit.coefficients)
    se = float(np.sqrt(g @ radial_fit.covariance @ g))
    return Estimate.normal(K, se, "delta method", dof=radial_fit.dof)


def load_friction(path: str | Path, tube_radius: float, **kwargs: Any) -> FrictionFit:
    return fit_friction(read_table(path, COLUMNS, min_rows=4), tube_radius, **kwargs)
