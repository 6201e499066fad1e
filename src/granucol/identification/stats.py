"""Estimates with uncertainty: value, standard error, 95 % interval and how they were found."""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any

import numpy as np
from scipy import stats


@dataclass(frozen=True)
class Estimate:
    """A fitted value with its standard error and a 95 % confidence interval."""

    value: float
    stderr: float
    ci95: tuple[float, float]
    method: str  # "covariance", "bootstrap", "t (n samples)", "delta method", "exact"

    @classmethod
    def normal(
        cls,
        value: float,
        stderr: float,
        method: str,
        dof: int | None = None,
        lower: float | None = None,
        upper: float | None = None,
    ) -> Estimate:
        """Symmetric interval value +- t_{0.975,dof} stderr (normal if ``dof`` is None), clipped."""
        q = float(stats.t.ppf(0.975, dof)) if dof is not None and dof > 0 else 1.959963984540054
        lo, hi = value - q * stderr, value + q * stderr
        if lower is not None:
            lo = max(lo, lower)
        if upper is not None:
            hi = min(hi, upper)
        return cls(float(value), float(stderr), (float(lo), float(hi)), method)

    @classmethod
    def from_samples(cls, value: float, samples: np.ndarray, method: str = "bootstrap") -> Estimate:
        """Bootstrap: standard deviation of the replicates and their 2.5/97.5 percentiles."""
        samples = np.asarray(samples, dtype=float)
        lo, hi = np.percentile(samples, [2.5, 97.5])
        return cls(float(value), float(np.std(samples, ddof=1)), (float(lo), float(hi)), method)

    @classmethod
    def exact(cls, value: float) -> Estimate:
        return cls(float(value), 0.0, (float(value), float(value)), "exact")

    def contains(self, x: float) -> bool:
        return self.ci95[0] <= x <= self.ci95[1]

    def to_dict(self) -> dict[str, Any]:
        return {"stderr": self.stderr, "ci95": list(self.ci95), "method": self.method}


def covariance_from_jacobian(jac: np.ndarray, residuals: np.ndarray) -> np.ndarray:
    """Parameter covariance s^2 (J^T J)^-1 of a least-squares fit, s^2 = RSS / (n - p)."""
    n, p = jac.shape
    dof = max(n - p, 1)
    s2 = float(residuals @ residuals) / dof
    return s2 * np.linalg.pinv(jac.T @ jac)


def mean_estimate(values: np.ndarray, label: str = "samples") -> Estimate:
    """Mean of independent repeated measurements with a Student-t interval."""
    values = np.asarray(values, dtype=float)
    n = values.size
    sem = float(np.std(values, ddof=1) / np.sqrt(n))
    return Estimate.normal(float(values.mean()), sem, f"t ({n} {label})", dof=n - 1)
