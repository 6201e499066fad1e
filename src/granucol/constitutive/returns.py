"""The numpy return algorithms of Drucker-Prager and the cap, in invariant space (xi = -I1).

Both models are isotropic with associated flow, so the closest-point (backward Euler) return
keeps the direction ``n`` of the deviatoric trial stress and reduces to a problem in the two
invariants ``(I1, t)`` with ``t = sqrt(J2)`` (Simo & Hughes 1998, ch. 3; Hofstetter, Simo &
Taylor 1993). Each return gives ``(I1, t)`` and the 2x2 Jacobian
``a = d(I1, t) / d(I1_trial, t_trial)``; :func:`.assembly.assemble` turns these into the
stress and the consistent tangent. Inside the returns compression-positive auxiliaries are
used: ``xi = -I1``. The returns: :func:`cone_return` (thesis eqs 5.18-5.23, with the apex),
:func:`cap_return` (eq 5.25, local Newton :func:`cap_solve`) and :func:`corner_return`
(cone-cap corner). The cap data are :class:`.plasticity.CapParameters`. These are the
reference of the compiled kernel (:mod:`._kernel_dp`, :mod:`._kernel_cap`).
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import TYPE_CHECKING

import numpy as np

from granucol.constitutive.base import REGIME_APEX, REGIME_CAP, REGIME_CONE, REGIME_CORNER

if TYPE_CHECKING:
    from granucol.constitutive.plasticity import CapParameters

#: relative tolerance of the yield checks and of the local Newton iterations
YIELD_TOL = 1e-12
NEWTON_TOL = 1e-14
NEWTON_MAXIT = 60
STAGNATION_TOL = 1e-9
#: trial states closer than this (relative) to the cone-cap corner line xi = L go to the corner
CORNER_TOL = 1e-10
#: a corner return whose bracket or Newton step is this many ulps of X (with a residual below
#: STAGNATION_TOL) has converged to round-off
CORNER_ULPS = 64.0


def yield_scale(xi: np.ndarray, t: np.ndarray, k: float, E: float) -> np.ndarray:
    """Stress scale of the yield checks; the floor (1e-4 E) keeps round-off at a stress-free
    point (unloaded to zero) from counting as yielding."""
    return np.abs(xi) + t + abs(k) + 1e-4 * E


@dataclass
class Return:
    """Result of a return for a subset of points (compression-positive xi)."""

    xi: np.ndarray
    t: np.ndarray
    ratio: np.ndarray  # t / t_trial (well defined where t_trial = 0)
    a: np.ndarray  # d(I1, t)/d(I1_tr, t_tr), tension-positive I1
    regime: np.ndarray



def cone_return(
    xi_tr: np.ndarray, t_tr: np.ndarray, K: float, G: float, alpha: float, k: float
) -> Return:
    """Radial return to ``t = k + alpha xi`` (eqs 5.18-5.23) or to the apex ``xi = -k/alpha``.

    ``dlambda = f_trial / (G + 9 K alpha^2)``, ``xi = xi_tr + 9 K alpha dlambda``,
    ``t = t_tr - G dlambda``; where that gives ``t < 0`` the point returns to the apex.
    """
    h = G + 9.0 * K * alpha * alpha
    f = t_tr - (k + alpha * xi_tr)
    dlam = f / h
    t = t_tr - G * dlam
    xi = xi_tr + 9.0 * K * alpha * dlam
    apex = t < 0.0
    n = xi_tr.shape[0]
    a = np.empty((n, 2, 2))
    # tension-positive a = d(I1, t)/d(I1_tr, t_tr); I1 = -xi
    a[:, 0, 0] = 1.0 - 9.0 * K * alpha * alpha / h
    a[:, 0, 1] = -9.0 * K * alpha / h
    a[:, 1, 0] = -G * alpha / h
    a[:, 1, 1] = 1.0 - G / h
    safe_t = np.where(t_tr > 0, t_tr, 1.0)
    ratio = np.where(t_tr > 0, t / safe_t, 0.0)
    regime = np.full(n, REGIME_CONE, dtype=np.int64)
    if alpha > 0:
        xi = np.where(apex, -k / alpha, xi)
    t = np.where(apex, 0.0, t)
    ratio = np.where(apex, 0.0, ratio)
    a[apex] = 0.0
    regime[apex] = REGIME_APEX
    return Return(xi, t, ratio, a, regime)


@dataclass
class CapSolve:
    """Local Newton of the cap return: solution and convergence history."""

    X: np.ndarray
    iterations: int
    history: list[float]  # max |residual| / scale before each iteration
    converged: np.ndarray
    dX: np.ndarray  # X - X_n, more accurate than X - X_n formed afterwards


def _cap_residual(dX, b0, c0, t_tr, X_n, K, G, p: CapParameters):
    """Residual r of the cap return as a function of the cap advance ``dX = X - X_n``.

    ``b0 = xi_tr - L_n`` and ``c0 = X_n - L_n`` are formed once; every small difference
    (``dkappa``, ``d = xi - L``) is evaluated without cancellation of large numbers, so the
    return stays accurate next to the cone-cap corner where ``d`` is tiny.
    Returns ``(r, dr/ddX, ok, dkappa, d, t, gamma, den, rho, kappa')``.
    """
    R2 = p.R * p.R
    e_n = np.exp(-p.D * X_n / 3.0)
    dkappa = -p.W * e_n * np.expm1(-p.D * dX / 3.0)  # kappa(X) - kappa_n
    kp = p.W * p.D / 3.0 * e_n * np.exp(-p.D * dX / 3.0)  # kappa'(X)
    d = b0 - p.dL * dX - 3.0 * K * dkappa
    dd = -3.0 * K * kp - p.dL
    ok = d > 0.0
    ds = np.where(ok, d, 1.0)
    gam = dkappa / (3.0 * ds)
    dgam = kp / (3.0 * ds) - gam * dd / ds
    den = 1.0 + G * R2 * gam
    t = t_tr / den
    dt = -t * G * R2 * dgam / den
    rho = np.sqrt(d * d + R2 * t * t)
    rs = np.where(rho > 0, rho, 1.0)
    r = rho - (c0 + (1.0 - p.dL) * dX)
    dr = (d * dd + R2 * t * dt) / rs - (1.0 - p.dL)
    return r, dr, ok, dkappa, d, t, gam, den, rho, kp


def cap_solve(
    xi_tr: np.ndarray,
    t_tr: np.ndarray,
    X_n: np.ndarray,
    K: float,
    G: float,
    p: CapParameters,
    tol: float = NEWTON_TOL,
    maxit: int = NEWTON_MAXIT,
) -> CapSolve:
    """Solve the closest-point cap return for X by a safeguarded, vectorized Newton method.

    Given X: ``kappa = kappa(X)``, ``xi = xi_tr - 3K (kappa - kappa_n)``, ``d = xi - L(X)``,
    multiplier ``gamma = (kappa - kappa_n) / (3 d)`` of the flow ``d eps^p = gamma dg/dsigma / 2``,
    ``t = t_tr / (1 + G R^2 gamma)`` and the residual
    ``r(X) = sqrt(d^2 + R^2 t^2) - (X - L(X))``: the return point lies on the cap, eq 5.25.
    r > 0 at X_n (trial outside the cap) and r < 0 as d -> 0+, so a bracket is kept and a
    Newton step leaving it is replaced by bisection (quadratic convergence near the root).
    The unknown is the advance ``dX = X - X_n`` (see :func:`_cap_residual`).
    """
    b0 = xi_tr - p.L(X_n)
    c0 = X_n - p.L(X_n)
    lo = np.zeros_like(X_n)
    hi = np.maximum(b0 / p.dL, 0.0)  # L advances to xi_tr >= xi: d(hi) <= 0
    dX = np.zeros_like(X_n)
    scale = np.maximum(np.abs(xi_tr) + t_tr, 1e-300)
    history: list[float] = []
    converged = np.zeros(X_n.shape, dtype=bool)
    it = 0
    for it in range(1, maxit + 1):  # noqa: B007
        r, dr, ok, *_ = _cap_residual(dX, b0, c0, t_tr, X_n, K, G, p)
        r = np.where(ok, r, -np.inf)
        err = np.where(ok, np.abs(r), np.inf) / scale
        history.append(float(err.max()) if err.size else 0.0)
        # converged, or the bracket has collapsed to round-off with a small residual
        collapsed = (hi - lo) <= 8.0 * np.finfo(float).eps * np.maximum(np.abs(dX), 1e-300)
        converged = (err <= tol) | (collapsed & (err <= STAGNATION_TOL))
        if converged.all():
            break
        lo = np.where(ok & (r > 0), dX, lo)
        hi = np.where(~ok | (r < 0), dX, hi)
        step = np.where(ok & (dr != 0), -np.where(ok, r, 0.0) / np.where(dr != 0, dr, 1.0), 0.0)
        new = dX + step
        bad = ~ok | ~(new > lo) | ~(new < hi) | ~np.isfinite(new)
        new = np.where(bad, 0.5 * (lo + hi), new)
        dX = np.where(converged, dX, new)
    return CapSolve(X_n + dX, it, history, converged, dX)


def cap_return(
    xi_tr: np.ndarray,
    t_tr: np.ndarray,
    X_n: np.ndarray,
    K: float,
    G: float,
    p: CapParameters,
    dX: np.ndarray | None = None,
    maxit: int = NEWTON_MAXIT,
) -> tuple[Return, np.ndarray, np.ndarray]:
    """Closest-point return to the cap (regime 2) with its exact local Jacobian.

    Returns ``(result, X, converged)``. With ``dX`` given (a trial on the cap: ``dX = 0``)
    the local solve is skipped and the Jacobian is the one of the cap return at that advance.
    """
    if dX is None:
        sol = cap_solve(xi_tr, t_tr, X_n, K, G, p, maxit=maxit)
        dX, converged = sol.dX, sol.converged
    else:
        dX = np.asarray(dX, dtype=float)
        converged = np.ones(X_n.shape, dtype=bool)
    b0 = xi_tr - p.L(X_n)
    c0 = X_n - p.L(X_n)
    r, dr, ok, dkappa, d, t, gam, den, rho, dkap = _cap_residual(dX, b0, c0, t_tr, X_n, K, G, p)
    xi = xi_tr - 3.0 * K * dkappa
    X = X_n + dX
    R2 = p.R * p.R
    rs = np.where(rho > 0, rho, 1.0)
    ds = np.where(d > 0, d, 1.0)
    # partials at fixed X
    dt_dxitr = t * G * R2 * gam / (ds * den)
    dt_dttr = 1.0 / den
    dr_dxitr = (d + R2 * t * dt_dxitr) / rs
    dr_dttr = R2 * t * dt_dttr / rs
    drs = np.where(dr != 0, dr, -1.0)
    dX_dxitr = -dr_dxitr / drs
    dX_dttr = -dr_dttr / drs
    # total derivative of t wrt X (at fixed trial)
    dd = -3.0 * K * dkap - p.dL
    dgam = dkap / (3.0 * ds) - gam * dd / ds
    dt_dX = -t * G * R2 * dgam / den
    dxi_dxitr = 1.0 - 3.0 * K * dkap * dX_dxitr
    dxi_dttr = -3.0 * K * dkap * dX_dttr
    dtt_dxitr = dt_dxitr + dt_dX * dX_dxitr
    dtt_dttr = dt_dttr + dt_dX * dX_dttr
    n = xi_tr.shape[0]
    a = np.empty((n, 2, 2))
    a[:, 0, 0] = dxi_dxitr
    a[:, 0, 1] = -dxi_dttr
    a[:, 1, 0] = -dtt_dxitr
    a[:, 1, 1] = dtt_dttr
    ratio = 1.0 / den
    regime = np.full(n, REGIME_CAP, dtype=np.int64)
    return Return(xi, t, ratio, a, regime), X, converged


def corner_return(
    xi_tr: np.ndarray, t_tr: np.ndarray, X_n: np.ndarray, K: float, G: float, p: CapParameters
) -> tuple[Return, np.ndarray, np.ndarray, np.ndarray]:
    """Return to the cone-cap corner ``xi = L(X)``, ``t = F(L)`` (regime 3).

    At the corner the cap normal is deviatoric, so only the cone multiplier changes the
    volume: ``xi = xi_tr - 3K (kappa(X) - kappa_n) = L(X)`` is one monotone equation for X
    (Newton with bisection safeguard). Below ``X = R k`` (cap at the origin) X is held there
    and the stress stays at the corner ``(L = 0, t = k)``. Returns
    ``(result, X, converged, clamped)``: a point stops iterating at its own convergence;
    clamped points count as converged.
    """
    kappa_n = p.kappa(X_n)
    lo = np.full_like(X_n, p.x_min)
    hi = X_n.copy()

    def h(X):
        return xi_tr - 3.0 * K * (p.kappa(X) - kappa_n) - p.L(X), -3.0 * K * p.dkappa(X) - p.dL

    hl, _ = h(lo)
    clamped = hl < 0.0  # the root lies below the origin limit: hold the cap at L = 0
    X = X_n.copy()
    scale = np.maximum(np.abs(xi_tr) + t_tr, 1e-300)
    done = clamped.copy()
    for _ in range(NEWTON_MAXIT):
        val, der = h(X)
        # converged, or at round-off with a small residual: the residual cancels terms of
        # size 3K W, so its floor (~1e-13 of the trial stress) can exceed NEWTON_TOL; the
        # iterates then cycle between adjacent floats (the bracket collapses) or creep to
        # the root by an ulp per Newton step
        ulps = CORNER_ULPS * np.finfo(float).eps * np.maximum(np.abs(X), 1e-300)
        at_roundoff = ((hi - lo) <= ulps) | (np.abs(val) <= ulps * np.abs(der))
        err = np.abs(val) / scale
        done |= (err <= NEWTON_TOL) | (at_roundoff & (err <= STAGNATION_TOL))
        if np.all(done):
            break
        hi = np.where(val < 0, X, hi)
        lo = np.where(val > 0, X, lo)
        X_new = X - val / der
        bad = ~(X_new >= lo) | ~(X_new <= hi)
        X = np.where(done, X, np.where(bad, 0.5 * (lo + hi), X_new))
    X = np.where(clamped, p.x_min, X)
    L = p.L(X)
    _, der = h(X)
    t = p.k + p.alpha * L
    n = xi_tr.shape[0]
    a = np.zeros((n, 2, 2))
    dX = np.where(clamped, 0.0, -1.0 / der)
    a[:, 0, 0] = p.dL * dX  # dI1/dI1_tr = dxi/dxi_tr
    a[:, 1, 0] = -p.alpha * p.dL * dX
    safe_t = np.where(t_tr > 0, t_tr, 1.0)
    ratio = np.where(t_tr > 0, t / safe_t, 0.0)
    regime = np.where(t > 0, REGIME_CORNER, REGIME_APEX).astype(np.int64)
    return Return(L, t, ratio, a, regime), X, done, clamped
