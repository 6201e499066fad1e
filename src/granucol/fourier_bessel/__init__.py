"""Exact elastic solution of the confined column: Love's strain function, Fourier-Bessel series.

Thesis chapter 3 (sections 3.2-3.6) and section 6.1.1. A weightless elastic
cylinder ``0 <= r <= R``, ``0 <= z <= Lcyl`` (``z`` downward from the loaded
end) in a rigid tube: uniform surcharge ``sigma_0`` at ``z = 0`` (eq 3.87),
no radial displacement at the wall (eq 3.88) and a prescribed wall shear
``tau(z)`` standing in for Coulomb friction (eqs 3.89-3.92).

Derivation (the printed eqs 3.97-3.100 are garbled; this is derived anew)
-------------------------------------------------------------------------
Love's strain function ``Z`` (eqs 3.44-3.47, 3.55-3.56; tension-positive,
as in Timoshenko & Goodier)::

    sigma_r     = d/dz [nu lap Z - Z_rr]           2G u_r = -Z_rz
    sigma_theta = d/dz [nu lap Z - Z_r / r]        2G u_z = 2(1-nu) lap Z - Z_zz
    sigma_z     = d/dz [(2-nu) lap Z - Z_zz]
    tau_rz      = d/dr [(1-nu) lap Z - Z_zz]

with ``lap lap Z = 0`` (eq 3.48). One term of the Fourier-Bessel potential
(eq 3.62) ``Z_n = cos(a z) [A I0(a r) + B a r I1(a r)]``, ``a = alpha_n =
(2n - 1) pi / (2 L)`` (eq 3.95), gives with ``x = a r`` (tension-positive)::

    sigma_r     = a^3 sin(a z) {A [I0(x) - I1(x)/x] + B [(1-2nu) I0(x) + x I1(x)]}
    sigma_theta = a^3 sin(a z) {A I1(x)/x + B (1-2nu) I0(x)}
    sigma_z     = a^3 sin(a z) {-A I0(x) - B [2(2-nu) I0(x) + x I1(x)]}
    tau_rz      = a^3 cos(a z) {A I1(x) + B [x I0(x) + 2(1-nu) I1(x)]}
    2G u_r      = a^2 sin(a z) {A I1(x) + B x I0(x)}
    2G u_z      = a^2 cos(a z) {A I0(x) + B [4(1-nu) I0(x) + x I1(x)]}

``u_r(R, z) = 0`` gives ``A = -B X I0(X) / I1(X)`` with ``X = a R`` (eq 3.97),
and then the wall shear of the term is ``2 (1-nu) a^3 I1(X) B cos(a z)``
(eqs 3.98-3.100 corrected: the printed ones are garbled). If the
wall shear has the quarter-wave cosine series ``tau(R, z) = sum_n b_n
cos(alpha_n z)`` on ``[0, L]`` (the finite Fourier cosine transform, eqs
3.84-3.86 restricted to cosines with ``cos(alpha_n L) = 0``)::

    b_n = (2 / L) int_0^L tau(z) cos(alpha_n z) dz,   B_n = b_n / (2 (1-nu) alpha_n^3 I1(X_n)).

Everything is evaluated with the amplitude ``a_n = alpha_n^3 B_n I1(X_n) =
b_n / (2 (1 - nu))`` and the ratios ``I_k(alpha_n r) / I1(alpha_n R) =
ive(k, alpha_n r) / ive(1, alpha_n R) * exp(alpha_n (r - R))``, so that no
Bessel function is ever formed unscaled: ``N = 2000``, a short ``L`` or a
large ``R`` neither overflow nor produce NaN.

The Fourier-Bessel part has ``sigma_z(r, 0) = 0``; the surcharge is carried by
the polynomial potential ``Z = C (z^3 - 3/2 z r^2) + D (r^2 + z^2) z``
(eqs 3.103-3.110), whose ``u_r(R) = 0`` solution is uniform confined
compression: ``sigma_z = sigma_0``, ``sigma_r = sigma_theta = nu/(1-nu)
sigma_0``, ``tau_rz = 0``, ``u_z = -sigma_0 z / M`` (compression-positive).

Sign conventions
----------------
Stresses in results are COMPRESSION-positive (converted from the internal
tension-positive formulas with :mod:`granucol.signs`). ``z`` points down,
into the column, from the loaded end; ``u_z > 0`` is a downward displacement
and ``u_r > 0`` outward. The wall shear of the pushed column is positive in
this convention: the wall pushes the material up (eq 3.91 with
``tau_rz = +mu K sigma_z``). Axial displacements get the rigid-body shift
that makes ``u_z(R, Lcyl) = 0`` (section 6.1.1, eq 6.5).

Modules
-------
- :mod:`.problem` the inputs (:class:`FourierBesselProblem`, :func:`from_case`, the K rule)
- :mod:`.series` separation constants, the wall-shear transform, scaled Bessel functions
- :mod:`.fields` the solution and its fields (:func:`solve`, :class:`FourierBesselSolution`)
- :mod:`.error_analysis` mu_close, sampling and truncation errors (Figs 3.8-3.12)
- :mod:`.improvement` the K(z) iteration of Fig 3.13 (:func:`improve`)
"""

from __future__ import annotations

from typing import TYPE_CHECKING

from granucol._lazy import lazy_names

if TYPE_CHECKING:
    from granucol.fourier_bessel.error_analysis import (
        eigenfunctions,
        error_study,
        mu_close,
        series_errors,
    )
    from granucol.fourier_bessel.fields import (
        FIELDS,
        STRESS_FIELDS,
        FourierBesselSolution,
        solve,
    )
    from granucol.fourier_bessel.improvement import (
        K_RATIO_FLOOR,
        REGRESSION_TERMS,
        Improvement,
        Iteration,
        KProfile,
        KRegression,
        fit_k_regression,
        improve,
        janssen_sigma_z_of_K,
    )
    from granucol.fourier_bessel.problem import (
        MAX_TERMS,
        FourierBesselProblem,
        check_terms,
        from_case,
        series_memory,
    )
    from granucol.fourier_bessel.series import (
        alphas,
        cosine_coefficients,
        janssen_shear,
        janssen_shear_coefficients,
    )

# each name is imported from its submodule on first use (granucol._lazy)
__getattr__, __dir__ = lazy_names(__name__, {
    "error_analysis": ["eigenfunctions", "error_study", "mu_close", "series_errors"],
    "fields": ["FIELDS", "STRESS_FIELDS", "FourierBesselSolution", "solve"],
    "improvement": [
        "K_RATIO_FLOOR", "REGRESSION_TERMS", "Improvement", "Iteration", "KProfile", "KRegression",
        "fit_k_regression", "improve", "janssen_sigma_z_of_K",
    ],
    "problem": ["MAX_TERMS", "FourierBesselProblem", "check_terms", "from_case", "series_memory"],
    "series": ["alphas", "cosine_coefficients", "janssen_shear", "janssen_shear_coefficients"],
})

__all__ = [
    "FIELDS",
    "K_RATIO_FLOOR",
    "MAX_TERMS",
    "REGRESSION_TERMS",
    "STRESS_FIELDS",
    "FourierBesselProblem",
    "FourierBesselSolution",
    "Improvement",
    "Iteration",
    "KProfile",
    "KRegression",
    "alphas",
    "check_terms",
    "cosine_coefficients",
    "eigenfunctions",
    "error_study",
    "fit_k_regression",
    "from_case",
    "improve",
    "janssen_shear",
    "janssen_shear_coefficients",
    "janssen_sigma_z_of_K",
    "mu_close",
    "series_errors",
    "series_memory",
    "solve",
]
