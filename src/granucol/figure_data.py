"""The numbers the figures show, computed from the analyses; :mod:`granucol.plots` only draws.

Fourier-Bessel (Figs 3.8-3.11): the series' wall shear against the Janssen shear it
expands, at the depths each figure shows. Mobilization by FEM (Figs 6.18, 6.19, 4.16):
the Janssen references drawn beside the FEM results. Depths in mm, stresses
compression-positive in MPa, forces in N.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from granucol import fourier_bessel as fb
from granucol import janssen


@dataclass(frozen=True)
class Eigenfunctions:
    """Fig 3.8: the first terms of the wall-shear series and the Janssen shear."""

    z: np.ndarray
    terms: np.ndarray  # (count, z): term n of the series at r = R
    janssen: np.ndarray
    sampling_length: float


@dataclass(frozen=True)
class WallShear:
    """The series' wall shear at ``z`` and the Janssen shear at ``z_janssen`` (eq 3.91)."""

    z: np.ndarray
    series: np.ndarray
    z_janssen: np.ndarray
    janssen: np.ndarray
    terms: int
    sampling_length: float
    length: float


def _janssen_shear(problem: fb.FourierBesselProblem, z: np.ndarray) -> np.ndarray:
    return fb.janssen_shear(z, problem.surcharge, problem.mu, problem.K, problem.radius)


def eigenfunctions(problem: fb.FourierBesselProblem, count: int = 3) -> Eigenfunctions:
    z = np.linspace(0.0, problem.sampling_length, 801)
    return Eigenfunctions(z, fb.eigenfunctions(problem, z, count), _janssen_shear(problem, z),
                          problem.sampling_length)


def _wall_shear(problem: fb.FourierBesselProblem, z: np.ndarray,
                z_janssen: np.ndarray | None = None) -> WallShear:
    zj = z if z_janssen is None else z_janssen
    return WallShear(z, fb.solve(problem).wall(z)["tau_rz"], zj, _janssen_shear(problem, zj),
                     problem.terms, problem.sampling_length, problem.length)


def periodicity(problem: fb.FourierBesselProblem) -> WallShear:
    """Fig 3.9: the cosine series over several periods, the Janssen shear below the top."""
    L = problem.sampling_length
    z = np.linspace(-L, 5 * L, 2401)
    return _wall_shear(problem, z, z[z >= 0])


def sampling_error(problem: fb.FourierBesselProblem, terms: int = 20,
                   start: float = 120.0) -> WallShear:
    """Fig 3.10: the series near the end of the sampling interval (default N = 20, z >= 12 cm)."""
    P = problem.with_(terms=terms)
    return _wall_shear(P, np.linspace(min(start, 0.6 * P.sampling_length), P.sampling_length,
                                      801))


def truncation_error(problem: fb.FourierBesselProblem, terms: int = 20,
                     window: tuple[float, float] = (80.0, 100.0)) -> WallShear:
    """Fig 3.11: the series oscillates around the Janssen shear (default N = 20, 8-10 cm)."""
    return _wall_shear(problem.with_(terms=terms), np.linspace(*window, 801))


@dataclass(frozen=True)
class JanssenReference:
    """Janssen's mobilization of the case a FEM run solved (eq 6.7 and its wall shear)."""

    sigma_load: float  # MPa
    force: float  # N
    z: np.ndarray  # depths of the wall-shear profile, mm
    wall_shear: np.ndarray  # mu K sigma_z(z), MPa
    direction: str


def janssen_reference(case) -> JanssenReference:
    column = janssen.column_from_case(case)
    direction = case.loading.direction
    sigma = column.mobilization_stress(case.loading.support, case.column.length, direction)
    z = np.linspace(0.0, case.column.length, 200)
    profile = column.mobilization_profile(z, case.loading.support, case.column.length,
                                          direction)
    return JanssenReference(sigma, sigma * column.area, z, column.mu * column.K * profile,
                            direction)
