"""How well the series meets Coulomb's wall condition: mu_close and the sampling and
truncation errors versus N and L (thesis 3.6, Figs 3.8-3.12, eq 3.115)."""

from __future__ import annotations

from typing import Any

import numpy as np
from numpy.typing import ArrayLike

from granucol.fourier_bessel.fields import FourierBesselSolution, solve
from granucol.fourier_bessel.problem import FourierBesselProblem
from granucol.fourier_bessel.series import FloatArray, janssen_shear

#: the variables of :func:`error_study` and their units
ERROR_STUDY_UNITS = {
    "shear_error_max": "MPa",
    "mean_sigma_z_error_max": "MPa",
    "mu_close_error_mean": "1",
    "mu_close_error_max": "1",
}


def mu_close(solution: FourierBesselSolution, z: ArrayLike) -> FloatArray:
    """Coulomb's coefficient of the solution at the wall, tau_rz(R, z) / sigma_r(R, z) (eq 3.115).

    Both from the series, so that it is the friction ratio the computed field
    actually has (eq 3.115 divides the prescribed Janssen shear; the two differ by
    the truncation error of the shear series).
    """
    w = solution.wall(z, ("sigma_r", "tau_rz"))
    return w["tau_rz"] / w["sigma_r"]


def series_errors(problem: FourierBesselProblem, z: ArrayLike) -> dict[str, FloatArray]:
    """Wall shear of the series vs the Janssen shear on ``z`` (Figs 3.9-3.11).

    Returns the Janssen shear, the series shear tau_rz(R, z) and their
    difference (sampling + truncation error), compression-positive.
    """
    z = np.asarray(z, dtype=float)
    solution = solve(problem)
    series = solution.wall(z, ("tau_rz",))["tau_rz"]
    exact = janssen_shear(z, problem.surcharge, problem.mu, problem.K, problem.radius)
    return {"janssen": exact, "series": series, "error": series - exact}


def _errors_of(
    problem: FourierBesselProblem, z: FloatArray, exact_tau: FloatArray, exact_sz: FloatArray
) -> dict[str, float]:
    """The :data:`ERROR_STUDY_UNITS` variables of one (N, L)."""
    sol = solve(problem)
    wall = sol.wall(z, ("sigma_r", "tau_rz"))
    # the Janssen error of Iteration.error (absolute for a frictionless wall)
    rel = np.abs(wall["tau_rz"] / wall["sigma_r"] - problem.mu) / (problem.mu or 1.0)
    return {
        "shear_error_max": float(np.max(np.abs(wall["tau_rz"] - exact_tau))),
        "mean_sigma_z_error_max": float(np.max(np.abs(sol.mean_sigma_z(z) - exact_sz))),
        "mu_close_error_mean": float(np.mean(rel)),
        "mu_close_error_max": float(np.max(rel)),
    }


def error_study(
    problem: FourierBesselProblem,
    terms: ArrayLike = (10, 20, 50, 100, 200, 500),
    sampling_lengths: ArrayLike | None = None,
    points: int = 301,
) -> Any:
    """Sampling and truncation errors versus N and L on ``[0, Lcyl]`` (Figs 3.9-3.12).

    An :class:`xarray.Dataset` over ``terms`` x ``sampling_length`` with the
    largest error of the wall shear series against the Janssen shear
    (``shear_error_max``, MPa), of the cross-section mean sigma_z against the
    Janssen sigma_z (``mean_sigma_z_error_max``, MPa) and the Janssen error of
    mu_close (``mu_close_error_mean``, ``mu_close_error_max``, relative).
    """
    import xarray as xr

    from granucol.janssen import sigma_z as janssen_sigma_z

    terms = np.atleast_1d(np.asarray(terms, dtype=int))
    if sampling_lengths is None:
        sampling_lengths = problem.length * np.array([1.05, 1.1, 4.0 / 3.0, 2.0, 4.0])
    lengths = np.atleast_1d(np.asarray(sampling_lengths, dtype=float))
    z = np.linspace(0.0, problem.length, points)
    exact_tau = janssen_shear(z, problem.surcharge, problem.mu, problem.K, problem.radius)
    exact_sz = janssen_sigma_z(z, problem.surcharge, 0.0, problem.K, problem.mu, problem.radius)
    data = {name: np.empty((terms.size, lengths.size)) for name in ERROR_STUDY_UNITS}
    for i, n in enumerate(terms):
        for j, L in enumerate(lengths):
            case = problem.with_(terms=int(n), sampling_length=float(L))
            for name, value in _errors_of(case, z, exact_tau, exact_sz).items():
                data[name][i, j] = value
    return xr.Dataset(
        {
            name: (("terms", "sampling_length"), values, {"units": ERROR_STUDY_UNITS[name]})
            for name, values in data.items()
        },
        coords={"terms": terms, "sampling_length": ("sampling_length", lengths, {"units": "mm"})},
        attrs={"column_length_mm": problem.length, "radius_mm": problem.radius},
    )


def eigenfunctions(problem: FourierBesselProblem, z: ArrayLike, count: int = 3) -> FloatArray:
    """Wall shear of the first ``count`` series terms, b_n cos(alpha_n z) (Fig 3.8)."""
    z = np.asarray(z, dtype=float)
    solution = solve(problem.with_(terms=max(count, 1)))
    return solution.b[:count, None] * np.cos(np.outer(solution.alpha[:count], z))
