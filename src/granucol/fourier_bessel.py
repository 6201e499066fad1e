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
(the corrected eqs 3.98-3.100, see the errata in the thesis digest). If the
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
"""

from __future__ import annotations

import math
from collections.abc import Callable
from dataclasses import dataclass, field, replace
from typing import Any, Literal

import numpy as np
from numpy.typing import ArrayLike, NDArray
from scipy import special

from granucol import signs
from granucol.errors import InputError

FloatArray = NDArray[np.float64]
ShearFunction = Callable[[FloatArray], FloatArray]

FIELDS = ("sigma_r", "sigma_theta", "sigma_z", "tau_rz", "u_r", "u_z")
STRESS_FIELDS = ("sigma_r", "sigma_theta", "sigma_z", "tau_rz")

__all__ = [
    "FIELDS",
    "FourierBesselProblem",
    "FourierBesselSolution",
    "Iteration",
    "Improvement",
    "alphas",
    "janssen_shear_coefficients",
    "cosine_coefficients",
    "janssen_shear",
    "janssen_sigma_z_of_K",
    "solve",
    "mu_close",
    "fit_k_regression",
    "KRegression",
    "KProfile",
    "improve",
    "from_case",
    "series_errors",
    "error_study",
    "eigenfunctions",
    "fields_reference_loop",
]


# ------------------------------------------------------------------ problem


@dataclass(frozen=True)
class FourierBesselProblem:
    """Inputs of the Fourier-Bessel analysis, internal units (N, mm, MPa).

    ``K`` is the constant Janssen lateral stress ratio of the Janssen-shear
    wall condition (eq 3.91); ``length`` is the column length Lcyl and
    ``sampling_length`` the period parameter L of the series (eq 3.95).
    """

    radius: float
    length: float
    sampling_length: float
    terms: int
    E: float
    nu: float
    mu: float
    K: float
    surcharge: float

    def __post_init__(self) -> None:
        if isinstance(self.terms, bool) or int(self.terms) != self.terms or self.terms < 1:
            raise InputError(
                f"must be an integer >= 1, got {self.terms}", field="fourier_bessel.terms"
            )
        if not (self.radius > 0 and math.isfinite(self.radius)):
            raise InputError(f"must be > 0, got {self.radius:g} mm", field="column.radius")
        if not (self.length > 0 and math.isfinite(self.length)):
            raise InputError(f"must be > 0, got {self.length:g} mm", field="column.length")
        if not (math.isfinite(self.sampling_length) and self.sampling_length > self.length):
            raise InputError(
                f"must exceed the column length {self.length:g} mm, "
                f"got {self.sampling_length:g} mm",
                field="fourier_bessel.sampling_length",
            )
        if not -1.0 < self.nu < 0.5:
            raise InputError(f"must lie in (-1, 0.5), got {self.nu:g}", field="material.nu")
        if not (self.E > 0 and math.isfinite(self.E)):
            raise InputError(f"must be > 0, got {self.E:g} MPa", field="material.E")
        if not (self.mu >= 0 and math.isfinite(self.mu)):
            raise InputError(f"must be >= 0, got {self.mu:g}", field="wall.mu")
        if not (self.K > 0 and math.isfinite(self.K)):
            raise InputError(f"must be > 0, got {self.K:g}", field="janssen.K")
        if not (math.isfinite(self.surcharge) and self.surcharge > 0.0):
            raise InputError(
                f"must be > 0 (the Fourier-Bessel column is weightless: the surcharge is "
                f"its only load), got {self.surcharge:g} MPa",
                field="loading.surcharge",
            )

    @property
    def shear_modulus(self) -> float:
        """G = E / (2 (1 + nu)) (:class:`granucol.constitutive.elastic.ElasticParameters`)."""
        return self._elastic.G

    @property
    def constrained_modulus(self) -> float:
        """M = E (1 - nu) / ((1 + nu)(1 - 2 nu)), the uniaxial-strain modulus (eq 4.6)."""
        return self._elastic.M

    @property
    def _elastic(self) -> Any:
        from granucol.constitutive.elastic import ElasticParameters

        return ElasticParameters(self.E, self.nu)

    @property
    def k_elastic(self) -> float:
        """nu / (1 - nu): the lateral ratio of the uniform compression state (eq 2.22)."""
        return self.nu / (1.0 - self.nu)

    @property
    def decay_rate(self) -> float:
        """Janssen decay rate 2 mu K / R (1/mm)."""
        return 2.0 * self.mu * self.K / self.radius

    def with_(self, **changes: Any) -> FourierBesselProblem:
        return replace(self, **changes)


def from_case(
    case: Any,
    terms: int | None = None,
    sampling_length: float | None = None,
) -> FourierBesselProblem:
    """A :class:`FourierBesselProblem` from a validated :class:`granucol.cases.Case`.

    ``janssen.K`` may be a number or a rule; the rule is resolved with
    :func:`granucol.janssen.k_value` (``elastic`` = nu / (1 - nu), eq 2.22).
    """
    K = _resolve_k(case)
    fb = case.fourier_bessel
    return FourierBesselProblem(
        radius=case.column.radius,
        length=case.column.length,
        sampling_length=fb.sampling_length if sampling_length is None else sampling_length,
        terms=fb.terms if terms is None else terms,
        E=case.material.E,
        nu=case.material.nu,
        mu=case.wall.mu,
        K=K,
        surcharge=case.loading.surcharge,
    )


def _resolve_k(case: Any) -> float:
    from granucol.janssen import k_value

    return float(
        k_value(case.janssen.K, nu=case.material.nu, phi_rad=case.material.phi_rad, mu=case.wall.mu)
    )


# ---------------------------------------------------- series coefficients


def alphas(terms: int, sampling_length: float) -> FloatArray:
    """Separation constants alpha_n = (2n - 1) pi / (2 L), n = 1..N (eq 3.95)."""
    n = np.arange(1, int(terms) + 1, dtype=float)
    return (2.0 * n - 1.0) * np.pi / (2.0 * float(sampling_length))


def janssen_shear(z: ArrayLike, surcharge: float, mu: float, K: float, radius: float) -> FloatArray:
    """Janssen wall shear mu K sigma_0 exp(-2 mu K z / R), compression-positive (eq 3.91).

    The weightless :func:`granucol.janssen.tau_w` (eq 2.14).
    """
    from granucol.janssen import tau_w

    return np.asarray(tau_w(np.asarray(z, dtype=float), surcharge, 0.0, K, mu, radius))


def janssen_shear_coefficients(
    alpha: FloatArray, sampling_length: float, surcharge: float, mu: float, K: float, radius: float
) -> FloatArray:
    """Closed-form cosine coefficients of the Janssen shear (eq 3.91) on [0, L].

    ``b_n = (2/L) mu K sigma_0 (beta + (-1)^(n+1) alpha_n e^(-beta L)) / (alpha_n^2 + beta^2)``
    with ``beta = 2 mu K / R``; compression-positive like the shear itself.
    """
    beta = 2.0 * mu * K / radius
    L = float(sampling_length)
    sign = np.sin(alpha * L)  # (-1)^(n+1), exactly +-1 up to round-off
    sign = np.where(sign > 0, 1.0, -1.0)
    return (
        (2.0 / L)
        * mu
        * K
        * surcharge
        * (beta + sign * alpha * math.exp(-beta * L))
        / (alpha**2 + beta**2)
    )


def _gauss_panels(a: float, b: float, panels: int, order: int) -> tuple[FloatArray, FloatArray]:
    x, w = np.polynomial.legendre.leggauss(order)
    edges = np.linspace(a, b, panels + 1)
    half = 0.5 * np.diff(edges)
    mid = 0.5 * (edges[1:] + edges[:-1])
    nodes = (mid[:, None] + half[:, None] * x[None, :]).ravel()
    weights = (half[:, None] * w[None, :]).ravel()
    return nodes, weights


def cosine_coefficients(
    shear: ShearFunction,
    alpha: FloatArray,
    sampling_length: float,
    panels: int | None = None,
    order: int = 16,
    breakpoints: ArrayLike | None = None,
) -> FloatArray:
    """Finite Fourier cosine transform ``b_n = (2/L) int_0^L tau cos(alpha_n z) dz`` by quadrature.

    Composite Gauss-Legendre with ``panels`` panels of ``order`` nodes
    (default: one panel per term, at least 64, so every panel spans at most
    about half a period of the fastest cosine). ``breakpoints`` are extra
    panel edges (kinks of ``shear``, e.g. the end of a fitted range).
    """
    L = float(sampling_length)
    n_panels = max(64, alpha.size) if panels is None else int(panels)
    edges = [0.0, L]
    if breakpoints is not None:
        edges += [float(b) for b in np.atleast_1d(breakpoints) if 0.0 < b < L]
    edges = sorted(set(edges))
    nodes_list, weights_list = [], []
    for a, b in zip(edges[:-1], edges[1:], strict=True):
        share = max(4, int(math.ceil(n_panels * (b - a) / L)))
        nz, wz = _gauss_panels(a, b, share, order)
        nodes_list.append(nz)
        weights_list.append(wz)
    nodes = np.concatenate(nodes_list)
    weights = np.concatenate(weights_list)
    values = np.asarray(shear(nodes), dtype=float) * weights
    out = np.empty_like(alpha)
    chunk = max(1, 4_000_000 // nodes.size)
    for start in range(0, alpha.size, chunk):
        stop = start + chunk
        out[start:stop] = np.cos(np.outer(alpha[start:stop], nodes)) @ values
    return (2.0 / L) * out


# ------------------------------------------------------------ the solution


#: above this argument scipy's ``ive`` returns NaN (from about 1e10); the asymptotic series
#: is used instead, its three terms exact to round-off there
_IVE_ASYMPTOTIC = 1e8


def _ive(order: int, x: ArrayLike) -> FloatArray:
    """Exponentially scaled I_order(x) e^-x, finite for every x >= 0.

    ``scipy.special.ive`` below 1e8; beyond, the large-argument expansion
    ``(1 - (m-1)/(8x) + (m-1)(m-9)/(2 (8x)^2)) / sqrt(2 pi x)``, ``m = 4 order^2``
    (Abramowitz & Stegun 9.7.1), whose next term is below 1e-25 relative.
    """
    x = np.asarray(x, dtype=float)
    big = x > _IVE_ASYMPTOTIC
    if not np.any(big):
        return special.ive(order, x)
    m = 4.0 * order * order
    xb = np.where(big, x, 1.0)
    t = 1.0 / (8.0 * xb)
    asym = (1.0 - (m - 1.0) * t + 0.5 * (m - 1.0) * (m - 9.0) * t * t) / np.sqrt(2 * np.pi * xb)
    return np.where(big, asym, special.ive(order, np.where(big, 0.0, x)))


def _scaled_radial(alpha: FloatArray, r: FloatArray, radius: float) -> dict[str, FloatArray]:
    """Radial factors, shape (len(r), N), every Bessel function divided by I1(alpha R).

    Returns ``x = alpha r``, ``p = I0(x)/I1(X)``, ``q = I1(x)/I1(X)``,
    ``s = q / x`` (with its limit at r = 0) and ``c = X I0(X)/I1(X)``.
    """
    X = alpha * radius
    x = np.outer(r, alpha)
    ive1_X = _ive(1, X)
    scale = np.exp(x - X[None, :]) / ive1_X[None, :]  # <= 1/ive1: no overflow, r <= R
    p = _ive(0, x) * scale
    q = _ive(1, x) * scale
    with np.errstate(divide="ignore", invalid="ignore"):
        i1_over_x = np.where(x > 0, _ive(1, x) / np.where(x > 0, x, 1.0), 0.5)
    s = i1_over_x * scale
    c = X * _ive(0, X) / ive1_X
    return {"x": x, "p": p, "q": q, "s": s, "c": np.broadcast_to(c, x.shape)}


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
        return -self.B * X * _ive(0, X) / _ive(1, X)

    # ---------------------------------------------------------------- fields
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
        nu = P.nu
        two_g = 2.0 * P.shear_modulus
        a = self.amplitude_tension
        rad = _scaled_radial(self.alpha, r, P.radius)
        x, p, q, s, c = rad["x"], rad["p"], rad["q"], rad["s"], rad["c"]
        sin_z = np.sin(np.outer(self.alpha, z))
        cos_z = np.cos(np.outer(self.alpha, z))
        K0 = P.k_elastic
        sigma0 = P.surcharge
        out: dict[str, FloatArray] = {}
        # tension-positive Fourier-Bessel part + tension-positive uniform compression
        if "sigma_r" in which:
            f = -c * (p - s) + (1.0 - 2.0 * nu) * p + x * q
            out["sigma_r"] = (f * a) @ sin_z - K0 * sigma0
        if "sigma_theta" in which:
            f = -c * s + (1.0 - 2.0 * nu) * p
            out["sigma_theta"] = (f * a) @ sin_z - K0 * sigma0
        if "sigma_z" in which:
            f = c * p - 2.0 * (2.0 - nu) * p - x * q
            out["sigma_z"] = (f * a) @ sin_z - sigma0
        if "tau_rz" in which:
            f = -c * q + x * p + 2.0 * (1.0 - nu) * q
            out["tau_rz"] = (f * a) @ cos_z
        if "u_r" in which:
            f = -c * q + x * p
            out["u_r"] = (f * (a / (two_g * self.alpha))) @ sin_z
        if "u_z" in which:
            f = -c * p + 4.0 * (1.0 - nu) * p + x * q
            out["u_z"] = (
                (f * (a / (two_g * self.alpha))) @ cos_z
                - sigma0 * z[None, :] / (P.constrained_modulus)
                - self._uz_shift()
            )
        for name in STRESS_FIELDS:
            if name in out:
                out[name] = np.asarray(signs.compression_from_tension(out[name]))
        return out

    def _uz_shift(self) -> float:
        """u_z(R, Lcyl) of the unshifted solution (section 6.1.1, eq 6.5)."""
        P = self.problem
        X = self.alpha * P.radius
        rho = _ive(0, X) / _ive(1, X)
        # at r = R: p = rho, q = 1  ->  -X rho^2 + 4(1-nu) rho + X
        f = X * (1.0 - rho**2) + 4.0 * (1.0 - P.nu) * rho
        a = self.amplitude_tension
        series = np.sum(
            f * a / (2.0 * P.shear_modulus * self.alpha) * np.cos(self.alpha * P.length)
        )
        return float(series - P.surcharge * P.length / P.constrained_modulus)

    def fields(self, r: ArrayLike, z: ArrayLike, which: tuple[str, ...] = FIELDS) -> Any:
        """The fields as an :class:`xarray.Dataset` with coordinates ``r``, ``z`` (mm)."""
        import xarray as xr

        r = np.atleast_1d(np.asarray(r, dtype=float))
        z = np.atleast_1d(np.asarray(z, dtype=float))
        arrays = self.fields_arrays(r, z, which)
        long_names = {
            "sigma_r": "radial stress",
            "sigma_theta": "circumferential stress",
            "sigma_z": "axial stress",
            "tau_rz": "shear stress",
            "u_r": "radial displacement (outward positive)",
            "u_z": "axial displacement (downward positive, u_z(R, Lcyl) = 0)",
        }
        data = {
            name: (
                ("r", "z"),
                values,
                {"units": "MPa" if name in STRESS_FIELDS else "mm", "long_name": long_names[name]},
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
    def wall(self, z: ArrayLike) -> dict[str, FloatArray]:
        """sigma_r(R, z), sigma_theta, sigma_z, tau_rz(R, z) and u_z at the wall (O(N nz))."""
        z = np.atleast_1d(np.asarray(z, dtype=float))
        P = self.problem
        nu = P.nu
        X = self.alpha * P.radius
        rho = _ive(0, X) / _ive(1, X)
        a = self.amplitude_tension
        sin_z = np.sin(np.outer(z, self.alpha))
        cos_z = np.cos(np.outer(z, self.alpha))
        K0 = P.k_elastic
        s0 = P.surcharge
        # r = R: p = rho, q = 1, s = 1/X, c = X rho
        f_r = X * (1.0 - rho**2) + 2.0 * (1.0 - nu) * rho
        f_t = -rho + (1.0 - 2.0 * nu) * rho
        f_z = X * rho**2 - 2.0 * (2.0 - nu) * rho - X
        f_u = X * (1.0 - rho**2) + 4.0 * (1.0 - nu) * rho
        tension = {
            "sigma_r": sin_z @ (f_r * a) - K0 * s0,
            "sigma_theta": sin_z @ (f_t * a) - K0 * s0,
            "sigma_z": sin_z @ (f_z * a) - s0,
            "tau_rz": cos_z @ (2.0 * (1.0 - nu) * a),
        }
        out = {k: np.asarray(signs.compression_from_tension(v)) for k, v in tension.items()}
        out["u_z"] = (
            cos_z @ (f_u * a / (2.0 * P.shear_modulus * self.alpha))
            - s0 * z / P.constrained_modulus
            - self._uz_shift()
        )
        return out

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
    (:func:`cosine_coefficients`, keyword arguments passed on).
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


def mu_close(solution: FourierBesselSolution, z: ArrayLike) -> FloatArray:
    """Coulomb's coefficient of the solution at the wall, tau_rz(R, z) / sigma_r(R, z) (eq 3.115).

    Both from the series, so that it is the friction ratio the computed field
    actually has (eq 3.115 divides the prescribed Janssen shear; the two differ by
    the truncation error of the shear series).
    """
    w = solution.wall(z)
    return w["tau_rz"] / w["sigma_r"]


# ---------------------------------------------------- K(z) improvement


def janssen_sigma_z_of_K(
    z: ArrayLike,
    K: Callable[[FloatArray], FloatArray],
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


REGRESSION_TERMS = 4
#: K_closer (eq 3.119) is formed only where sigma_z^J exceeds this fraction of the surcharge
K_RATIO_FLOOR = 1e-8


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
    k_function: Callable[[FloatArray], FloatArray] | None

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


def _k_sampling_depths(problem: FourierBesselProblem, fit_length: float) -> FloatArray:
    # a fine sampling: several samples per oscillation of the fastest term
    n = max(401, 8 * problem.terms + 1)
    return np.linspace(0.0, fit_length, n)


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
    P = problem
    solution = solve(P)
    k_fun: Callable[[FloatArray], FloatArray] = lambda zz: np.full_like(  # noqa: E731
        np.asarray(zz, dtype=float), P.K
    )

    def sigma_j(zz: FloatArray, kf: Callable[[FloatArray], FloatArray]) -> FloatArray:
        if isinstance(kf, KRegression):
            # a fitted K >= 0 never makes the exponent positive; the cap only guards a
            # regression that dips below zero from overflowing
            exponent = np.minimum(-2.0 * P.mu / P.radius * kf.integral(zz), 0.0)
            return P.surcharge * np.exp(exponent)
        return janssen_sigma_z_of_K(zz, kf, P.surcharge, P.mu, P.radius)

    history = [Iteration(0, k_fun(z_out), mu_close(solution, z_out), solution, None)]
    z_fit = _k_sampling_depths(P, fit_len)
    for i in range(1, iterations + 1):
        if tolerance is not None and history[-1].error(P.mu)["max"] < tolerance:
            break
        sigma_r_wall = history[-1].solution.wall(z_fit)["sigma_r"]
        sigma_jz = sigma_j(z_fit, k_fun)
        # eq 3.119 where the Janssen stress is resolved: a very strong decay (large mu K / R)
        # takes it below round-off of the surcharge, where the ratio is noise, 0/0 or inf,
        # and a series that does not resolve the decay can even put the wall in tension;
        # K is fitted on the leading resolved depths and held at its last value beyond
        # (and where the series has the wall in compression: K > 0)
        usable = (
            np.isfinite(sigma_jz)
            & (np.abs(sigma_jz) > K_RATIO_FLOOR * abs(P.surcharge))
            & (sigma_r_wall > 0.0)
        )
        n_use = int(np.argmin(usable)) if not usable.all() else usable.size
        if n_use < 2 * REGRESSION_TERMS:
            break  # nothing left to improve on: the decay is not resolved at all
        z_use = z_fit[:n_use]
        k_closer = sigma_r_wall[:n_use] / sigma_jz[:n_use]  # eq 3.119
        if method == "regression":
            new_k: Callable[[FloatArray], FloatArray] = fit_k_regression(z_use, k_closer, scale)
            if n_use < z_fit.size:
                new_k = KProfile(z_fit, np.concatenate([
                    new_k(z_use), np.full(z_fit.size - n_use, new_k(z_use[-1]))
                ]))
        else:
            width = 4.0 * P.sampling_length / (2 * P.terms - 1) if smoothing is None else smoothing
            window = max(1, int(round(width / (z_fit[1] - z_fit[0]))) | 1)
            new_k = KProfile(z_use, _smooth(k_closer, window))
        k_fun = new_k

        def shear(zz: FloatArray, kf: Callable[[FloatArray], FloatArray] = new_k) -> FloatArray:
            return P.mu * kf(zz) * sigma_j(zz, kf)

        solution = solve(P, shear, breakpoints=[fit_len])
        history.append(Iteration(i, k_fun(z_out), mu_close(solution, z_out), solution, k_fun))
    return Improvement(z_out, history, method)


# ------------------------------------------------------- error analysis


def series_errors(problem: FourierBesselProblem, z: ArrayLike) -> dict[str, FloatArray]:
    """Wall shear of the series vs the Janssen shear on ``z`` (Figs 3.9-3.11).

    Returns the Janssen shear, the series shear tau_rz(R, z) and their
    difference (sampling + truncation error), compression-positive.
    """
    z = np.asarray(z, dtype=float)
    solution = solve(problem)
    series = solution.wall(z)["tau_rz"]
    exact = janssen_shear(z, problem.surcharge, problem.mu, problem.K, problem.radius)
    return {"janssen": exact, "series": series, "error": series - exact}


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
    names = (
        "shear_error_max",
        "mean_sigma_z_error_max",
        "mu_close_error_mean",
        "mu_close_error_max",
    )
    data = {name: np.empty((terms.size, lengths.size)) for name in names}
    for i, n in enumerate(terms):
        for j, L in enumerate(lengths):
            sol = solve(problem.with_(terms=int(n), sampling_length=float(L)))
            wall = sol.wall(z)
            # the Janssen error of Iteration.error (absolute for a frictionless wall)
            rel = np.abs(wall["tau_rz"] / wall["sigma_r"] - problem.mu) / (problem.mu or 1.0)
            data["shear_error_max"][i, j] = np.max(np.abs(wall["tau_rz"] - exact_tau))
            data["mean_sigma_z_error_max"][i, j] = np.max(np.abs(sol.mean_sigma_z(z) - exact_sz))
            data["mu_close_error_mean"][i, j] = np.mean(rel)
            data["mu_close_error_max"][i, j] = np.max(rel)
    units = {"shear_error_max": "MPa", "mean_sigma_z_error_max": "MPa"}
    return xr.Dataset(
        {
            name: (("terms", "sampling_length"), values, {"units": units.get(name, "1")})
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


# ------------------------------------------------ reference implementation


def fields_reference_loop(
    solution: FourierBesselSolution, r: ArrayLike, z: ArrayLike
) -> dict[str, FloatArray]:
    """The six fields by a straightforward loop over points and terms (slow; for checks only).

    Unscaled Bessel functions with the coefficients A_n, B_n of eqs 3.62 and
    3.97 and the term formulas of the module docstring (eqs 3.63-3.68
    re-derived): overflows for large alpha_n R, so only for small N. Used by
    the tests and the benchmark as an independent check of the vectorized,
    exponentially scaled evaluation.
    """
    P = solution.problem
    nu, two_g = P.nu, 2.0 * P.shear_modulus
    A_n, B_n = solution.A, solution.B
    r = np.atleast_1d(np.asarray(r, dtype=float))
    z = np.atleast_1d(np.asarray(z, dtype=float))
    out = {name: np.zeros((r.size, z.size)) for name in FIELDS}
    K0, s0 = P.k_elastic, P.surcharge
    shift = solution._uz_shift()
    for i, ri in enumerate(r):
        for j, zj in enumerate(z):
            sr = st = sz = trz = ur = uz = 0.0
            for a, An, Bn in zip(solution.alpha, A_n, B_n, strict=True):
                x = a * ri
                i0 = float(special.iv(0, x))
                i1 = float(special.iv(1, x))
                i1x = 0.5 if x == 0.0 else i1 / x
                sn, cn = math.sin(a * zj), math.cos(a * zj)
                sr += a**3 * sn * (An * (i0 - i1x) + Bn * ((1 - 2 * nu) * i0 + x * i1))
                st += a**3 * sn * (An * i1x + Bn * (1 - 2 * nu) * i0)
                sz += a**3 * sn * (-An * i0 - Bn * (2 * (2 - nu) * i0 + x * i1))
                trz += a**3 * cn * (An * i1 + Bn * (x * i0 + 2 * (1 - nu) * i1))
                ur += a**2 * sn * (An * i1 + Bn * x * i0) / two_g
                uz += a**2 * cn * (An * i0 + Bn * (4 * (1 - nu) * i0 + x * i1)) / two_g
            # tension-positive series + uniform compression, then compression-positive stresses
            out["sigma_r"][i, j] = -(sr - K0 * s0)
            out["sigma_theta"][i, j] = -(st - K0 * s0)
            out["sigma_z"][i, j] = -(sz - s0)
            out["tau_rz"][i, j] = -trz
            out["u_r"][i, j] = ur
            out["u_z"][i, j] = uz - s0 * zj / P.constrained_modulus - shift
    return out
