"""The K(z) improvement algorithm of Fig 3.13 (thesis 3.7, eqs 3.116-3.119).

Iteration 0 is the Janssen-shear solution with the constant K. Iteration
i+1 forms ``K_{i+1}(z) = sigma_r^FB_i(R, z) / sigma_z^J_i(z)`` (eq 3.119),
fits it (the exponential regression of Fig 3.13) or smooths it (a profile),
and solves again for the wall shear ``mu K(z) sigma_z^J(z)``.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass
from typing import Literal

import numpy as np
from numpy.typing import ArrayLike

from granucol.errors import InputError
from granucol.fourier_bessel.error_analysis import mu_close
from granucol.fourier_bessel.fields import FourierBesselSolution, solve
from granucol.fourier_bessel.problem import FourierBesselProblem
from granucol.fourier_bessel.series import FloatArray

KFunction = Callable[[FloatArray], FloatArray]

REGRESSION_TERMS = 4
#: K_closer (eq 3.119) is formed only where sigma_z^J exceeds this fraction of the surcharge
K_RATIO_FLOOR = 1e-8


def janssen_sigma_z_of_K(
    z: ArrayLike,
    K: KFunction,
    surcharge: float,
    mu: float,
    radius: float,
    order: int = 48,
) -> FloatArray:
    """Janssen axial stress for a depth-dependent K(z): sigma_0 exp(-(2 mu / R) int_0^z K).

    The slice balance of eq 2.12 with sigma_r = K(z) sigma_z; the integral by
    Gauss-Legendre on [0, z] for every z (vectorized).
    """
    z = np.asarray(z, dtype=float)
    flat = z.ravel()
    x, w = np.polynomial.legendre.leggauss(order)
    nodes = 0.5 * flat[:, None] * (1.0 + x[None, :])
    integral = 0.5 * flat * (np.asarray(K(nodes.ravel()), dtype=float).reshape(nodes.shape) @ w)
    # K >= 0 makes the exponent <= 0; the cap keeps a K that dips below zero from overflowing
    exponent = np.minimum(-2.0 * mu / radius * integral, 0.0)
    return (surcharge * np.exp(exponent)).reshape(z.shape)


def _regression_basis(z: FloatArray, scale: float) -> FloatArray:
    s = z / scale
    e = np.exp(-s)
    return np.stack([np.ones_like(s), e, s * e, s**2 * e], axis=-1)


@dataclass(frozen=True)
class KRegression:
    """K(z) = a0 + a1 e^-s + a2 s e^-s + a3 s^2 e^-s, s = z / scale (Fig 3.13)."""

    coefficients: FloatArray
    scale: float

    def __call__(self, z: ArrayLike) -> FloatArray:
        return _regression_basis(np.asarray(z, dtype=float), self.scale) @ self.coefficients

    def integral(self, z: ArrayLike) -> FloatArray:
        """int_0^z K (closed form)."""
        z = np.asarray(z, dtype=float)
        s = z / self.scale
        e = np.exp(-s)
        a0, a1, a2, a3 = self.coefficients
        return self.scale * (
            a0 * s + a1 * (1 - e) + a2 * (1 - (1 + s) * e) + a3 * (2 - (s * s + 2 * s + 2) * e)
        )


def fit_k_regression(z: ArrayLike, K: ArrayLike, scale: float = 10.0) -> KRegression:
    """Least-squares fit of the exponential regression of Fig 3.13 (``scale`` 10 mm = z in cm)."""
    z = np.asarray(z, dtype=float)
    K = np.asarray(K, dtype=float)
    coefficients, *_ = np.linalg.lstsq(_regression_basis(z, scale), K, rcond=None)
    return KRegression(coefficients, float(scale))


@dataclass(frozen=True)
class KProfile:
    """K(z) as the (smoothed) profile itself, linear between samples, constant beyond."""

    z: FloatArray
    K: FloatArray

    def __call__(self, z: ArrayLike) -> FloatArray:
        return np.interp(np.asarray(z, dtype=float), self.z, self.K)


def _smooth(values: FloatArray, window: int) -> FloatArray:
    """Centered moving average; the window shrinks symmetrically at the ends (keeps end values)."""
    if window <= 1:
        return values
    idx = np.arange(values.size)
    half = np.minimum(np.minimum(window // 2, idx), values.size - 1 - idx)
    padded = np.concatenate([[0.0], np.cumsum(values)])
    return (padded[idx + half + 1] - padded[idx - half]) / (2 * half + 1)


@dataclass(frozen=True)
class Iteration:
    """One pass of Fig 3.13: the K(z) used for the wall shear and the resulting solution."""

    index: int
    K: FloatArray  # K(z) on the output depths
    mu_close: FloatArray
    solution: FourierBesselSolution
    k_function: KFunction | None

    def error(self, mu: float) -> dict[str, float]:
        """Janssen error: relative deviation of mu_close from mu (max and mean of |.|).

        For a frictionless wall (``mu = 0``) the absolute deviation ``|mu_close|``.
        """
        rel = np.abs(self.mu_close - mu) / (mu if mu > 0 else 1.0)
        return {"max": float(np.max(rel)), "mean": float(np.mean(rel))}


@dataclass(frozen=True)
class Improvement:
    z: FloatArray
    iterations: list[Iteration]
    method: str

    @property
    def final(self) -> Iteration:
        return self.iterations[-1]


@dataclass(frozen=True)
class _Settings:
    """The choices of :func:`improve` that every iteration uses."""

    method: str
    scale: float
    fit_length: float
    smoothing: float | None


def _k_sampling_depths(problem: FourierBesselProblem, fit_length: float) -> FloatArray:
    # a fine sampling: several samples per oscillation of the fastest term
    n = max(401, 8 * problem.terms + 1)
    return np.linspace(0.0, fit_length, n)


def _janssen_sigma_z(problem: FourierBesselProblem, k: KFunction, z: FloatArray) -> FloatArray:
    """sigma_z^J of a depth-dependent K (the regression's integral in closed form)."""
    P = problem
    if isinstance(k, KRegression):
        # a fitted K >= 0 never makes the exponent positive; the cap only guards a
        # regression that dips below zero from overflowing
        exponent = np.minimum(-2.0 * P.mu / P.radius * k.integral(z), 0.0)
        return P.surcharge * np.exp(exponent)
    return janssen_sigma_z_of_K(z, k, P.surcharge, P.mu, P.radius)


def _usable_depths(problem: FourierBesselProblem, sigma_r_wall: FloatArray,
                   sigma_jz: FloatArray) -> int:
    """How many leading sampled depths eq 3.119 can use.

    Those where the Janssen stress is resolved: a very strong decay (large mu K / R)
    takes it below round-off of the surcharge, where the ratio is noise, 0/0 or inf,
    and a series that does not resolve the decay can even put the wall in tension;
    K is fitted on the leading resolved depths and held at its last value beyond
    (and where the series has the wall in compression: K > 0).
    """
    usable = (
        np.isfinite(sigma_jz)
        & (np.abs(sigma_jz) > K_RATIO_FLOOR * abs(problem.surcharge))
        & (sigma_r_wall > 0.0)
    )
    return int(np.argmin(usable)) if not usable.all() else usable.size


def _next_k(problem: FourierBesselProblem, solution: FourierBesselSolution, k: KFunction,
            settings: _Settings) -> KFunction | None:
    """K_{i+1} from the solution of K_i (eq 3.119), or None when nothing is resolved."""
    P = problem
    z_fit = _k_sampling_depths(P, settings.fit_length)
    sigma_r_wall = solution.wall(z_fit, ("sigma_r",))["sigma_r"]
    sigma_jz = _janssen_sigma_z(P, k, z_fit)
    n_use = _usable_depths(P, sigma_r_wall, sigma_jz)
    if n_use < 2 * REGRESSION_TERMS:
        return None  # nothing left to improve on: the decay is not resolved at all
    z_use = z_fit[:n_use]
    k_closer = sigma_r_wall[:n_use] / sigma_jz[:n_use]  # eq 3.119
    if settings.method == "regression":
        fitted = fit_k_regression(z_use, k_closer, settings.scale)
        if n_use == z_fit.size:
            return fitted
        held = np.full(z_fit.size - n_use, fitted(z_use[-1]))
        return KProfile(z_fit, np.concatenate([fitted(z_use), held]))
    period = 4.0 * P.sampling_length / (2 * P.terms - 1)
    width = period if settings.smoothing is None else settings.smoothing
    window = max(1, int(round(width / (z_fit[1] - z_fit[0]))) | 1)
    return KProfile(z_use, _smooth(k_closer, window))


def _solve_for(problem: FourierBesselProblem, k: KFunction, fit_length: float
               ) -> FourierBesselSolution:
    """The solution for the wall shear mu K(z) sigma_z^J(z) of a depth-dependent K."""

    def shear(z: FloatArray) -> FloatArray:
        return problem.mu * k(z) * _janssen_sigma_z(problem, k, z)

    return solve(problem, shear, breakpoints=[fit_length])


def improve(
    problem: FourierBesselProblem,
    iterations: int = 2,
    z: ArrayLike | None = None,
    method: Literal["regression", "profile"] = "regression",
    tolerance: float | None = None,
    scale: float = 10.0,
    fit_length: float | None = None,
    smoothing: float | None = None,
) -> Improvement:
    """The K(z) improvement algorithm of Fig 3.13 (eqs 3.116-3.119).

    Iteration 0 is the Janssen-shear solution with the constant K. Iteration
    i+1 uses ``K_{i+1}(z) = sigma_r^FB_i(R, z) / sigma_z^J_i(z)`` (eq 3.119),
    either fitted by the exponential regression ``a0 + a1 e^-s + a2 s e^-s +
    a3 s^2 e^-s``, ``s = z / scale`` (``method="regression"``, the thesis's
    choice with z in cm: ``scale = 10`` mm), or used as a profile, smoothed
    by a centered moving average over ``smoothing`` mm (default: one period of the
    fastest term, 4 L / (2N - 1)) (``method="profile"``). The new wall shear
    is ``tau(z) = mu K(z) sigma_z^J(z)`` with the Janssen stress of the
    depth-dependent K (:func:`janssen_sigma_z_of_K`). K is sampled on
    ``[0, fit_length]`` (default: the column length) and held at its end value
    beyond. Stops after ``iterations`` passes or when the maximum Janssen error
    on ``z`` falls below ``tolerance``.
    """
    if iterations < 0:
        raise InputError(f"must be >= 0, got {iterations}", field="fourier_bessel.iterations")
    if method not in ("regression", "profile"):
        raise InputError(f"must be 'regression' or 'profile', got {method!r}", field="method")
    z_out = np.linspace(0.0, problem.length, 151) if z is None else np.asarray(z, dtype=float)
    fit_len = problem.length if fit_length is None else float(fit_length)
    if not 0.0 < fit_len < problem.sampling_length:
        raise InputError("must lie in (0, L)", field="fit_length")
    settings = _Settings(method, scale, fit_len, smoothing)
    P = problem
    solution = solve(P)
    k: KFunction = lambda zz: np.full_like(np.asarray(zz, dtype=float), P.K)  # noqa: E731
    history = [Iteration(0, k(z_out), mu_close(solution, z_out), solution, None)]
    for i in range(1, iterations + 1):
        if tolerance is not None and history[-1].error(P.mu)["max"] < tolerance:
            break
        new_k = _next_k(P, history[-1].solution, k, settings)
        if new_k is None:
            break
        k = new_k
        solution = _solve_for(P, k, fit_len)
        history.append(Iteration(i, k(z_out), mu_close(solution, z_out), solution, k))
    return Improvement(z_out, history, method)
