"""Random designs of a study: Monte Carlo (Gaussian copula) and Sobol' (Saltelli, SALib).

The distributions are the case's ``[uncertainty.parameters]`` in internal units.
``scipy.stats`` and SALib are imported when a design is drawn, not with the package.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass
from typing import Any

import numpy as np

from granucol.cases import Case, dimension_of
from granucol.errors import InputError
from granucol.studies.samples import Sample, check_samples, check_seed, sample_seed
from granucol.units import to_internal


@dataclass(frozen=True)
class Marginal:
    key: str
    distribution: str
    a: float  # mean or low (internal units)
    b: float  # std or high

    def ppf(self, u: np.ndarray) -> np.ndarray:
        from scipy import stats

        if self.distribution == "uniform":
            return self.a + (self.b - self.a) * u
        if self.distribution == "normal":
            return stats.norm.ppf(u, loc=self.a, scale=self.b)
        s2 = math.log1p((self.b / self.a) ** 2)  # lognormal from the variable's mean and std
        return stats.lognorm.ppf(u, s=math.sqrt(s2), scale=self.a * math.exp(-s2 / 2))

    def salib(self) -> tuple[list[float], str]:
        if self.distribution == "uniform":
            return [self.a, self.b], "unif"
        if self.distribution == "normal":
            return [self.a, self.b], "norm"
        s2 = math.log1p((self.b / self.a) ** 2)
        return [math.log(self.a) - s2 / 2, math.sqrt(s2)], "lognorm"


def marginals(case: Case) -> list[Marginal]:
    """The declared distributions in internal units, validated."""
    params = case.uncertainty.parameters
    if not params:
        raise InputError("the case declares no [uncertainty.parameters]",
                         field="uncertainty.parameters")
    out = []
    for key, dist in params.items():
        field_name = f"uncertainty.parameters.{key}"
        dimension = dimension_of(key) or "dimensionless"
        case.get(key)  # the key must exist
        names = ("low", "high") if dist.distribution == "uniform" else ("mean", "std")
        try:
            a, b = (to_internal(getattr(dist, n), dimension) for n in names)
        except InputError as exc:
            raise InputError(exc.message, field=field_name) from None
        if dist.distribution == "uniform" and not b > a:
            raise InputError("high must exceed low", field=field_name)
        if dist.distribution != "uniform" and not b > 0:
            raise InputError("std must be > 0", field=field_name)
        if dist.distribution == "lognormal" and not a > 0:
            raise InputError("a lognormal mean must be > 0", field=field_name)
        out.append(Marginal(key, dist.distribution, a, b))
    return out


def correlation_matrix(case: Case, keys: Sequence[str]) -> np.ndarray:
    corr = np.eye(len(keys))
    for c in case.uncertainty.correlation:
        a, b = c.between
        if a not in keys or b not in keys or a == b:
            raise InputError(f"{a!r} and {b!r} must be two declared parameters",
                             field="uncertainty.correlation")
        i, j = keys.index(a), keys.index(b)
        corr[i, j] = corr[j, i] = c.rho
    try:
        np.linalg.cholesky(corr)
    except np.linalg.LinAlgError:
        raise InputError("the correlation matrix is not positive definite",
                         field="uncertainty.correlation") from None
    return corr


def _count_and_seed(case: Case, n: int | None, seed: int | None) -> tuple[int, int]:
    """``n`` and ``seed``, or the case's; an error names the parameter or the case key."""
    n = check_samples(*((case.uncertainty.samples, "uncertainty.samples") if n is None
                        else (n, "n")))
    seed = check_seed(*((case.uncertainty.seed, "uncertainty.seed") if seed is None
                        else (seed, "seed")))
    return n, seed


def montecarlo_samples(case: Case, n: int | None = None, seed: int | None = None,
                       seed_key: str | None = None) -> list[Sample]:
    """Samples of the declared distributions; correlations by a Gaussian copula.

    ``seed_key`` (a method's own randomness, ``dem.seed`` for a DEM packing): every sample
    also sets that key from its own seed (:func:`granucol.studies.methods.packing_seed`),
    unless the case declares a distribution for it; with it the case may declare no
    distribution at all (a Monte Carlo over packings only).
    """
    from scipy import stats

    from granucol.studies.methods import packing_seed

    n, seed = _count_and_seed(case, n, seed)
    margs = marginals(case) if case.uncertainty.parameters or seed_key is None else []
    keys = [m.key for m in margs]
    if margs:
        chol = np.linalg.cholesky(correlation_matrix(case, keys))
        rng = np.random.default_rng(seed)
        normals = rng.standard_normal((n, len(keys))) @ chol.T
        uniforms = stats.norm.cdf(normals)
        columns = [m.ppf(uniforms[:, i]) for i, m in enumerate(margs)]
    else:
        columns = []
    samples = []
    for i in range(n):
        overrides: dict[str, Any] = {k: float(columns[j][i]) for j, k in enumerate(keys)}
        own = sample_seed(seed, i)
        if seed_key is not None and seed_key not in overrides:
            overrides[seed_key] = packing_seed(own)
        samples.append(Sample(i, overrides, own))
    return samples


def sobol_problem(case: Case) -> dict[str, Any]:
    margs = marginals(case)
    bounds, dists = zip(*(m.salib() for m in margs), strict=True)
    return {"num_vars": len(margs), "names": [m.key for m in margs], "bounds": list(bounds),
            "dists": list(dists)}


def sobol_samples(case: Case, n: int | None = None, seed: int | None = None
                  ) -> tuple[dict[str, Any], list[Sample]]:
    """Sobol' (Saltelli) design of SALib: N (D + 2) samples for first and total indices."""
    from SALib.sample import sobol as sobol_sample

    given = n
    n, seed = _count_and_seed(case, n, seed)
    if n & (n - 1):
        raise InputError(f"must be a power of 2 (>= 2) for Sobol' sequences, got {n}",
                         field="uncertainty.samples" if given is None else "n")
    problem = sobol_problem(case)
    design = sobol_sample.sample(problem, n, calc_second_order=False, seed=seed)
    names = problem["names"]
    samples = [Sample(i, {k: float(v) for k, v in zip(names, row, strict=True)},
                      sample_seed(seed, i)) for i, row in enumerate(design)]
    return problem, samples
