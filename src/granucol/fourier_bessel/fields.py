"""The solution and its fields: Fourier-Bessel series plus uniform confined compression.

One term of the potential (eq 3.62) with ``A_n = -c B_n`` (eq 3.97) and the
amplitude ``a_n = alpha_n^3 B_n I1(alpha_n R)`` gives, tension-positive, with
the factors of :class:`~granucol.fourier_bessel.series.RadialFactors`
(the term formulas of the package docstring, eqs 3.63-3.68 re-derived)::

    sigma_r     = a_n sin(alpha_n z) [-c (p - s) + (1 - 2 nu) p + x q]
    sigma_theta = a_n sin(alpha_n z) [-c s + (1 - 2 nu) p]
    sigma_z     = a_n sin(alpha_n z) [c p - 2 (2 - nu) p - x q]
    tau_rz      = a_n cos(alpha_n z) [-c q + x p + 2 (1 - nu) q]
    u_r         = a_n sin(alpha_n z) [-c q + x p] / (2 G alpha_n)
    u_z         = a_n cos(alpha_n z) [-c p + 4 (1 - nu) p + x q] / (2 G alpha_n)

These are written once (:data:`TERMS`); the grid and the wall r = R differ
only in their radial factors (:func:`~granucol.fourier_bessel.series.radial_factors`,
:func:`~granucol.fourier_bessel.series.wall_factors`).
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass, field
from typing import Any

import numpy as np
from numpy.typing import ArrayLike
from scipy import special

from granucol import signs
from granucol.errors import InputError
from granucol.fourier_bessel.problem import FourierBesselProblem
from granucol.fourier_bessel.series import (
    FloatArray,
    RadialFactors,
    ShearFunction,
    alphas,
    cosine_coefficients,
    janssen_shear,
    janssen_shear_coefficients,
    radial_factors,
    wall_factors,
    wall_ratio,
)

FIELDS = ("sigma_r", "sigma_theta", "sigma_z", "tau_rz", "u_r", "u_z")
STRESS_FIELDS = ("sigma_r", "sigma_theta", "sigma_z", "tau_rz")
#: the fields :meth:`FourierBesselSolution.wall` returns (u_r(R, z) = 0 by construction)
WALL_FIELDS = ("sigma_r", "sigma_theta", "sigma_z", "tau_rz", "u_z")

Factor = Callable[[RadialFactors, float], FloatArray]

#: field -> (its depth function, its radial factor (f, nu)), tension-positive
TERMS: dict[str, tuple[Callable[[FloatArray], FloatArray], Factor]] = {
    "sigma_r": (np.sin, lambda f, nu: -f.c * (f.p - f.s) + (1.0 - 2.0 * nu) * f.p + f.x * f.q),
    "sigma_theta": (np.sin, lambda f, nu: -f.c * f.s + (1.0 - 2.0 * nu) * f.p),
    "sigma_z": (np.sin, lambda f, nu: f.c * f.p - 2.0 * (2.0 - nu) * f.p - f.x * f.q),
    "tau_rz": (np.cos, lambda f, nu: -f.c * f.q + f.x * f.p + 2.0 * (1.0 - nu) * f.q),
    "u_r": (np.sin, lambda f, nu: -f.c * f.q + f.x * f.p),
    "u_z": (np.cos, lambda f, nu: -f.c * f.p + 4.0 * (1.0 - nu) * f.p + f.x * f.q),
}

LONG_NAMES = {
    "sigma_r": "radial stress",
    "sigma_theta": "circumferential stress",
    "sigma_z": "axial stress",
    "tau_rz": "shear stress",
    "u_r": "radial displacement (outward positive)",
    "u_z": "axial displacement (downward positive, u_z(R, Lcyl) = 0)",
}


@dataclass(frozen=True)
class FourierBesselSolution:
    """The superposed solution: Fourier-Bessel series for the wall shear + uniform compression.

    ``b`` are the cosine coefficients of the prescribed wall shear,
    compression-positive (``tau_rz(R, z) = sum b_n cos(alpha_n z)``).
    """

    problem: FourierBesselProblem
    alpha: FloatArray
    b: FloatArray
    shear: ShearFunction | None = field(default=None, compare=False, repr=False)

    # amplitudes, tension-positive: a_n = alpha^3 B_n I1(alpha R) = b^t_n / (2 (1 - nu))
    @property
    def amplitude_tension(self) -> FloatArray:
        b_tension = signs.tension_from_compression(self.b)
        return np.asarray(b_tension) / (2.0 * (1.0 - self.problem.nu))

    @property
    def B(self) -> FloatArray:
        """Coefficients B_n of eq 3.62 (tension-positive potential); may under/overflow."""
        X = self.alpha * self.problem.radius
        with np.errstate(over="ignore", under="ignore"):
            return self.amplitude_tension / (self.alpha**3 * special.iv(1, X))

    @property
    def A(self) -> FloatArray:
        """Coefficients A_n = -B_n X I0(X)/I1(X) (eq 3.97)."""
        X = self.alpha * self.problem.radius
        return -self.B * (X * wall_ratio(self.alpha, self.problem.radius))

    # ---------------------------------------------------------------- fields
    def _evaluate(
        self, radial: RadialFactors, z: FloatArray, which: tuple[str, ...], shifted: bool = True
    ) -> dict[str, FloatArray]:
        """The fields ``which`` at the radii of ``radial`` x ``z`` (tension-positive stresses).

        Separable: each field is ``(radial factors * amplitudes) @ (sin or cos)(alpha z)``,
        one matrix product per field, plus the uniform compression (tension-positive).
        """
        P = self.problem
        a = self.amplitude_tension
        a_u = a / (2.0 * P.shear_modulus * self.alpha)
        phase = np.outer(self.alpha, z)
        depth: dict[Any, FloatArray] = {}
        uniform = {"sigma_r": P.k_elastic * P.surcharge, "sigma_theta": P.k_elastic * P.surcharge,
                   "sigma_z": P.surcharge, "tau_rz": 0.0, "u_r": 0.0}
        out: dict[str, FloatArray] = {}
        for name in which:
            trig, factor = TERMS[name]
            if trig not in depth:
                depth[trig] = trig(phase)
            weight = a if name in STRESS_FIELDS else a_u
            series = (factor(radial, P.nu) * weight) @ depth[trig]
            # in place: the grid is large and the series is a fresh array
            if name == "u_z":
                series -= P.surcharge * z[None, :] / P.constrained_modulus
                if shifted:
                    series -= self._uz_shift()
            elif uniform[name]:
                series -= uniform[name]
            out[name] = series
        return out

    def _uz_shift(self) -> float:
        """u_z(R, Lcyl) of the unshifted solution (section 6.1.1, eq 6.5)."""
        at_corner = self._evaluate(
            wall_factors(self.alpha, self.problem.radius),
            np.array([self.problem.length]),
            ("u_z",),
            shifted=False,
        )
        return float(at_corner["u_z"][0, 0])

    def _reported(self, tension: dict[str, FloatArray]) -> dict[str, FloatArray]:
        """Stresses compression-positive, displacements as they are."""
        return {
            name: np.asarray(signs.compression_from_tension(v)) if name in STRESS_FIELDS else v
            for name, v in tension.items()
        }

    def fields_arrays(
        self, r: ArrayLike, z: ArrayLike, which: tuple[str, ...] = FIELDS
    ) -> dict[str, FloatArray]:
        """The fields on the grid ``r x z`` as arrays of shape (len(r), len(z)).

        Separable: each field is ``(radial factors * amplitudes) @ (sin or cos)(alpha z)``,
        one matrix product per field. Stresses compression-positive, displacements in mm.
        """
        r = np.atleast_1d(np.asarray(r, dtype=float))
        z = np.atleast_1d(np.asarray(z, dtype=float))
        P = self.problem
        if r.ndim != 1 or z.ndim != 1:
            raise ValueError("r and z must be 1-D")
        if np.any(r < 0) or np.any(r > P.radius * (1 + 1e-12)):
            raise InputError(f"r must lie in [0, {P.radius:g}] mm", field="r")
        r = np.minimum(r, P.radius)
        radial = radial_factors(self.alpha, r, P.radius)
        return self._reported(self._evaluate(radial, z, tuple(n for n in FIELDS if n in which)))

    def fields(self, r: ArrayLike, z: ArrayLike, which: tuple[str, ...] = FIELDS) -> Any:
        """The fields as an :class:`xarray.Dataset` with coordinates ``r``, ``z`` (mm)."""
        import xarray as xr

        r = np.atleast_1d(np.asarray(r, dtype=float))
        z = np.atleast_1d(np.asarray(z, dtype=float))
        arrays = self.fields_arrays(r, z, which)
        data = {
            name: (
                ("r", "z"),
                values,
                {"units": "MPa" if name in STRESS_FIELDS else "mm", "long_name": LONG_NAMES[name]},
            )
            for name, values in arrays.items()
        }
        P = self.problem
        return xr.Dataset(
            data,
            coords={
                "r": ("r", r, {"units": "mm", "long_name": "radius"}),
                "z": ("z", z, {"units": "mm", "long_name": "depth below the loaded end"}),
            },
            attrs={
                "title": "Fourier-Bessel exact elastic solution (thesis ch. 3, 6.1.1)",
                "sign_convention": signs.COMPRESSION_POSITIVE,
                "stress_units": "MPa",
                "length_units": "mm",
                "radius_mm": P.radius,
                "column_length_mm": P.length,
                "sampling_length_mm": P.sampling_length,
                "terms": int(P.terms),
                "E_MPa": P.E,
                "nu": P.nu,
                "mu": P.mu,
                "K": P.K,
                "surcharge_MPa": P.surcharge,
            },
        )

    # ----------------------------------------------------------- wall values
    def wall(self, z: ArrayLike, which: tuple[str, ...] = WALL_FIELDS) -> dict[str, FloatArray]:
        """sigma_r(R, z), sigma_theta, sigma_z, tau_rz(R, z) and u_z at the wall (O(N nz)).

        The field formulas with the radial factors at r = R
        (:func:`~granucol.fourier_bessel.series.wall_factors`).
        """
        z = np.atleast_1d(np.asarray(z, dtype=float))
        radial = wall_factors(self.alpha, self.problem.radius)
        tension = self._evaluate(radial, z, tuple(n for n in WALL_FIELDS if n in which))
        return {name: v[0] for name, v in self._reported(tension).items()}

    def mean_sigma_z(self, z: ArrayLike) -> FloatArray:
        """Cross-section average of sigma_z, in closed form (compression-positive).

        ``sigma_0 - (2/R) sum_n b_n sin(alpha_n z) / alpha_n``: the integral of the
        term formula over the section, equal to the Janssen slice balance (eq 2.12)
        with the series wall shear.
        """
        z = np.atleast_1d(np.asarray(z, dtype=float))
        P = self.problem
        return P.surcharge - (2.0 / P.radius) * (
            np.sin(np.outer(z, self.alpha)) @ (self.b / self.alpha)
        )


def solve(
    problem: FourierBesselProblem, shear: ShearFunction | None = None, **quadrature: Any
) -> FourierBesselSolution:
    """Solve for a wall shear ``tau(z)`` (compression-positive, mm -> MPa).

    ``shear=None`` is the Janssen shear of eq 3.91 with the closed-form
    transform; any other function is transformed by quadrature
    (:func:`~granucol.fourier_bessel.series.cosine_coefficients`, keyword
    arguments passed on).
    """
    alpha = alphas(problem.terms, problem.sampling_length)
    if shear is None:
        b = janssen_shear_coefficients(
            alpha, problem.sampling_length, problem.surcharge, problem.mu, problem.K, problem.radius
        )

        def janssen(z: FloatArray) -> FloatArray:
            return janssen_shear(z, problem.surcharge, problem.mu, problem.K, problem.radius)

        return FourierBesselSolution(problem, alpha, b, janssen)
    b = cosine_coefficients(shear, alpha, problem.sampling_length, **quadrature)
    return FourierBesselSolution(problem, alpha, b, shear)
