"""An independent, deliberately plain evaluation of the Fourier-Bessel fields (tests, benchmark).

A loop over points and terms with unscaled Bessel functions and the
coefficients A_n, B_n of eqs 3.62 and 3.97, from the term formulas of
:mod:`granucol.fourier_bessel`'s docstring (eqs 3.63-3.68 re-derived). It
overflows for large alpha_n R, so only for small N: a check of the vectorized,
exponentially scaled evaluation, sharing nothing with it but the coefficients.
"""

from __future__ import annotations

import math

import numpy as np
from scipy import special

from granucol.fourier_bessel import FIELDS, FourierBesselSolution


def _point(solution: FourierBesselSolution, r: float, z: float) -> dict[str, float]:
    """The six series sums at one point, tension-positive, without the uniform part."""
    nu, two_g = solution.problem.nu, 2.0 * solution.problem.shear_modulus
    sr = st = sz = trz = ur = uz = 0.0
    for a, An, Bn in zip(solution.alpha, solution.A, solution.B, strict=True):
        x = a * r
        i0 = float(special.iv(0, x))
        i1 = float(special.iv(1, x))
        i1x = 0.5 if x == 0.0 else i1 / x
        sn, cn = math.sin(a * z), math.cos(a * z)
        sr += a**3 * sn * (An * (i0 - i1x) + Bn * ((1 - 2 * nu) * i0 + x * i1))
        st += a**3 * sn * (An * i1x + Bn * (1 - 2 * nu) * i0)
        sz += a**3 * sn * (-An * i0 - Bn * (2 * (2 - nu) * i0 + x * i1))
        trz += a**3 * cn * (An * i1 + Bn * (x * i0 + 2 * (1 - nu) * i1))
        ur += a**2 * sn * (An * i1 + Bn * x * i0) / two_g
        uz += a**2 * cn * (An * i0 + Bn * (4 * (1 - nu) * i0 + x * i1)) / two_g
    return {"sigma_r": sr, "sigma_theta": st, "sigma_z": sz, "tau_rz": trz, "u_r": ur, "u_z": uz}


def fields_reference_loop(solution: FourierBesselSolution, r, z) -> dict[str, np.ndarray]:
    """The six fields on ``r x z`` by the loop (slow), compression-positive stresses.

    Series plus the uniform confined compression (sigma_z = sigma_0, sigma_r =
    sigma_theta = nu/(1-nu) sigma_0, u_z = -sigma_0 z / M), then the rigid shift
    that makes u_z(R, Lcyl) = 0 (section 6.1.1), computed by the loop itself.
    """
    P = solution.problem
    r = np.atleast_1d(np.asarray(r, dtype=float))
    z = np.atleast_1d(np.asarray(z, dtype=float))
    out = {name: np.zeros((r.size, z.size)) for name in FIELDS}
    K0, s0, M = P.k_elastic, P.surcharge, P.constrained_modulus
    shift = _point(solution, P.radius, P.length)["u_z"] - s0 * P.length / M
    for i, ri in enumerate(r):
        for j, zj in enumerate(z):
            t = _point(solution, ri, zj)
            out["sigma_r"][i, j] = -(t["sigma_r"] - K0 * s0)
            out["sigma_theta"][i, j] = -(t["sigma_theta"] - K0 * s0)
            out["sigma_z"][i, j] = -(t["sigma_z"] - s0)
            out["tau_rz"][i, j] = -t["tau_rz"]
            out["u_r"][i, j] = t["u_r"]
            out["u_z"][i, j] = t["u_z"] - s0 * zj / M - shift
    return out
