"""The series' ingredients: separation constants, the wall-shear transform, Bessel helpers.

``alpha_n = (2n - 1) pi / (2 L)`` (eq 3.95); the wall shear's quarter-wave
cosine coefficients ``b_n = (2/L) int_0^L tau cos(alpha_n z) dz`` (the finite
cosine transform, eqs 3.84-3.86), in closed form for the Janssen shear
(eq 3.91) or by quadrature; the radial factors ``I_k(alpha_n r) / I1(alpha_n R)``
from the exponentially scaled Bessel functions, so that none overflows.
"""

from __future__ import annotations

import math
from collections.abc import Callable
from dataclasses import dataclass

import numpy as np
from numpy.typing import ArrayLike, NDArray
from scipy import special

FloatArray = NDArray[np.float64]
ShearFunction = Callable[[FloatArray], FloatArray]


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
    # (beta + ...) / (alpha^2 + beta^2) as (... / h) / h with h = hypot(alpha, beta): no
    # overflow of beta^2 for a decay far stronger than any term resolves (tiny R)
    h = np.hypot(alpha, beta)
    return (2.0 / L) * mu * K * surcharge * ((beta + sign * alpha * math.exp(-beta * L)) / h) / h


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


# ------------------------------------------------------------ Bessel functions


#: above this argument scipy's ``ive`` returns NaN (from about 1e10); the asymptotic series
#: is used instead, its three terms exact to round-off there
_IVE_ASYMPTOTIC = 1e8


def ive(order: int, x: ArrayLike) -> FloatArray:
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


@dataclass(frozen=True)
class RadialFactors:
    """Bessel factors of the term formulas, every one divided by I1(alpha_n R).

    ``x = alpha r``, ``p = I0(x)/I1(X)``, ``q = I1(x)/I1(X)``, ``s = q / x``
    (with its limit at r = 0) and ``c = X I0(X)/I1(X)`` (``A_n = -c B_n``,
    eq 3.97), ``X = alpha R``; arrays of shape (points, N).
    """

    x: FloatArray
    p: FloatArray
    q: FloatArray
    s: FloatArray
    c: FloatArray


def wall_ratio(alpha: FloatArray, radius: float) -> FloatArray:
    """rho = I0(X) / I1(X), X = alpha R: the one Bessel ratio the wall r = R needs."""
    X = alpha * radius
    return ive(0, X) / ive(1, X)


def radial_factors(alpha: FloatArray, r: FloatArray, radius: float) -> RadialFactors:
    """:class:`RadialFactors` on the radii ``r`` (0 <= r <= R), shape (len(r), N)."""
    X = alpha * radius
    x = np.outer(r, alpha)
    ive1_X = ive(1, X)
    scale = np.exp(x - X[None, :]) / ive1_X[None, :]  # <= 1/ive1: no overflow, r <= R
    with np.errstate(divide="ignore", invalid="ignore"):
        i1_over_x = np.where(x > 0, ive(1, x) / np.where(x > 0, x, 1.0), 0.5)
    c = X * wall_ratio(alpha, radius)
    return RadialFactors(
        x=x,
        p=ive(0, x) * scale,
        q=ive(1, x) * scale,
        s=i1_over_x * scale,
        c=np.broadcast_to(c, x.shape),
    )


def wall_factors(alpha: FloatArray, radius: float) -> RadialFactors:
    """:class:`RadialFactors` at r = R exactly, shape (1, N): p = rho, q = 1, s = 1/X, c = X rho.

    Written as X rho and (X rho) rho, never rho^2: X rho -> 2 for small X, where
    rho^2 overflows; q = 1 makes u_r(R) = 0 and the wall shear 2 (1 - nu) a_n exact.
    """
    X = (alpha * radius)[None, :]
    rho = wall_ratio(alpha, radius)[None, :]
    return RadialFactors(x=X, p=rho, q=np.ones_like(X), s=1.0 / X, c=X * rho)
