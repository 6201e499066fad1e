"""The mobilization force with the depth-dependent K(z) of the Fourier-Bessel improvement."""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any

import numpy as np

from granucol import janssen
from granucol.results import Result

__all__ = ["FourierBesselMobilization", "fourier_bessel_mobilization"]


@dataclass
class FourierBesselMobilization(Result):
    """The mobilization stress with the K(z) of the Fourier-Bessel improvement (MPa, N, mm)."""

    sigma_load: float
    force: float
    support: float
    length: float
    direction: str
    z: np.ndarray  # depths of the K(z) profile
    K: np.ndarray  # K(z) there
    iterations: int
    sampling_length: float

    def to_dict(self) -> dict[str, Any]:
        return {"method": "fourier-bessel", "sigma_load": self.sigma_load, "force": self.force,
                "support": self.support, "length": self.length, "direction": self.direction,
                "K_z": {"z": self.z, "K": self.K}, "iterations": self.iterations,
                "sampling_length": self.sampling_length}


def fourier_bessel_mobilization(case) -> FourierBesselMobilization:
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
    return FourierBesselMobilization(
        sigma_load=sigma_load, force=sigma_load * column.area, support=case.loading.support,
        length=case.column.length, direction=case.loading.direction, z=z, K=k_of_z(z),
        iterations=len(improvement.iterations) - 1, sampling_length=sampling)
