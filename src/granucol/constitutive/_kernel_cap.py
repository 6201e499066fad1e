"""Compiled (numba) point loops of the cap update (:class:`.plasticity.DruckerPragerCap`).

Each function is the one-point transcription of the numpy function named in its docstring
(:mod:`.returns`, :mod:`.cap_integration`), with the same formulas in the same order (the two
places that differ at round-off are said where they are). The routing decisions (which
return a point gets) are in :func:`_cap_point`, the prediction operator in
:func:`_prediction`; the predictor, tangent assembly and cone return come from
:mod:`._kernel_dp`. Loaded through :mod:`._cap_kernel`.
"""

from __future__ import annotations

import math

import numpy as np

from granucol.constitutive._kernel_dp import (
    CORNER_TOL,
    CORNER_ULPS,
    EPS,
    MODE_NONE,
    MODE_PREDICTION,
    MODES,
    NEWTON_MAXIT,
    NEWTON_TOL,
    STAGNATION_TOL,
    YIELD_TOL,
    _cone,
    _is_zero,
    _jit,
    _nanmax,
    _tangent,
    _trial,
    _voigt,
)
from granucol.constitutive.base import (
    REGIME_APEX,
    REGIME_CAP,
    REGIME_CONE,
    REGIME_CORNER,
    REGIME_ELASTIC,
    STATUS_CAP_NOT_CONVERGED,
    STATUS_CONE_TO_CORNER,
    STATUS_CORNER_CLAMPED,
    STATUS_CORNER_NOT_CONVERGED,
    STATUS_HELD_TANGENT,
    STATUS_NEAR_CORNER,
    STATUS_ORIGIN_TANGENT,
)


@_jit
def _L(X, alpha, k, R):
    return (X - R * k) / (1.0 + R * alpha)


@_jit
def _kappa(X, W, D):
    return W * (1.0 - np.exp(-D * X / 3.0))


@_jit
def _cap_residual(dX, b0, c0, t_tr, e_n, K, G, R, W, D, dL):
    """:func:`.returns._cap_residual` for one point; ``e_n = exp(-D X_n / 3)``, and
    ``exp(-D dX / 3)`` from the ``expm1`` (equal to round-off: one transcendental less)."""
    R2 = R * R
    em1 = np.expm1(-D * dX / 3.0)
    dkappa = -W * e_n * em1
    kp = W * D / 3.0 * e_n * (1.0 + em1)
    d = b0 - dL * dX - 3.0 * K * dkappa
    dd = -3.0 * K * kp - dL
    ok = d > 0.0
    ds = d if ok else 1.0
    gam = dkappa / (3.0 * ds)
    dgam = kp / (3.0 * ds) - gam * dd / ds
    den = 1.0 + G * R2 * gam
    t = t_tr / den
    dt = -t * G * R2 * dgam / den
    rho = math.sqrt(d * d + R2 * t * t)
    rs = rho if rho > 0 else 1.0
    r = rho - (c0 + (1.0 - dL) * dX)
    dr = (d * dd + R2 * t * dt) / rs - (1.0 - dL)
    return r, dr, ok, dkappa, d, t, gam, den, rho, kp


@_jit
def _cap_solve(xi_tr, t_tr, X_n, K, G, alpha, k, R, W, D, maxit):
    """:func:`.returns.cap_solve` for one point: ``(dX, converged)``."""
    dL = 1.0 / (1.0 + R * alpha)
    L_n = _L(X_n, alpha, k, R)
    b0 = xi_tr - L_n
    c0 = X_n - L_n
    lo = 0.0
    hi = _nanmax(b0 / dL, 0.0)
    dX = 0.0
    scale = _nanmax(abs(xi_tr) + t_tr, 1e-300)
    e_n = np.exp(-D * X_n / 3.0)
    converged = False
    for _ in range(maxit):
        r, dr, ok, _, _, _, _, _, _, _ = _cap_residual(dX, b0, c0, t_tr, e_n, K, G, R, W, D, dL)
        if not ok:
            r = -math.inf
        err = (abs(r) if ok else math.inf) / scale
        collapsed = (hi - lo) <= 8.0 * EPS * _nanmax(abs(dX), 1e-300)
        converged = (err <= NEWTON_TOL) or (collapsed and err <= STAGNATION_TOL)
        if converged:
            break
        if ok and r > 0:
            lo = dX
        if (not ok) or r < 0:
            hi = dX
        step = -r / dr if (ok and dr != 0) else 0.0
        new = dX + step
        if (not ok) or not (new > lo) or not (new < hi) or not np.isfinite(new):
            new = 0.5 * (lo + hi)
        dX = new
    return dX, converged


@_jit
def _cap_jacobian(dX, xi_tr, t_tr, X_n, K, G, alpha, k, R, W, D):
    """:func:`.returns.cap_return` at a given advance ``dX``:
    ``(xi, t, ratio, a00, a01, a10, a11, X)``."""
    dL = 1.0 / (1.0 + R * alpha)
    L_n = _L(X_n, alpha, k, R)
    b0 = xi_tr - L_n
    c0 = X_n - L_n
    r, dr, ok, dkappa, d, t, gam, den, rho, dkap = _cap_residual(
        dX, b0, c0, t_tr, np.exp(-D * X_n / 3.0), K, G, R, W, D, dL
    )
    xi = xi_tr - 3.0 * K * dkappa
    X = X_n + dX
    R2 = R * R
    rs = rho if rho > 0 else 1.0
    ds = d if d > 0 else 1.0
    dt_dxitr = t * G * R2 * gam / (ds * den)
    dt_dttr = 1.0 / den
    dr_dxitr = (d + R2 * t * dt_dxitr) / rs
    dr_dttr = R2 * t * dt_dttr / rs
    drs = dr if dr != 0 else -1.0
    dX_dxitr = -dr_dxitr / drs
    dX_dttr = -dr_dttr / drs
    dd = -3.0 * K * dkap - dL
    dgam = dkap / (3.0 * ds) - gam * dd / ds
    dt_dX = -t * G * R2 * dgam / den
    dxi_dxitr = 1.0 - 3.0 * K * dkap * dX_dxitr
    dxi_dttr = -3.0 * K * dkap * dX_dttr
    dtt_dxitr = dt_dxitr + dt_dX * dX_dxitr
    dtt_dttr = dt_dttr + dt_dX * dX_dttr
    return xi, t, 1.0 / den, dxi_dxitr, -dxi_dttr, -dtt_dxitr, dtt_dttr, X


@_jit
def _corner(xi_tr, t_tr, X_n, K, G, alpha, k, R, W, D):
    """:func:`.returns.corner_return` for one point:
    ``(xi, t, ratio, a00, a01, a10, a11, regime, X, status)``.

    The point stops at its own convergence; the vectorized reference keeps iterating it
    (at round-off) until every point of the batch has converged.
    """
    dL = 1.0 / (1.0 + R * alpha)
    x_min = R * k
    kappa_n = _kappa(X_n, W, D)
    lo = x_min
    hi = X_n
    hl = xi_tr - 3.0 * K * (_kappa(lo, W, D) - kappa_n) - _L(lo, alpha, k, R)
    clamped = hl < 0.0
    X = X_n
    scale = _nanmax(abs(xi_tr) + t_tr, 1e-300)
    status = STATUS_CORNER_CLAMPED if clamped else STATUS_CORNER_NOT_CONVERGED
    if not clamped:
        for _ in range(NEWTON_MAXIT):
            e = np.exp(-D * X / 3.0)
            val = xi_tr - 3.0 * K * (W * (1.0 - e) - kappa_n) - _L(X, alpha, k, R)
            der = -3.0 * K * (W * D / 3.0 * e) - dL
            ulps = CORNER_ULPS * EPS * _nanmax(abs(X), 1e-300)
            at_roundoff = (hi - lo) <= ulps or abs(val) <= ulps * abs(der)
            err = abs(val) / scale
            if err <= NEWTON_TOL or (at_roundoff and err <= STAGNATION_TOL):
                status = 0
                break
            if val < 0:
                hi = X
            if val > 0:
                lo = X
            X_new = X - val / der
            X = 0.5 * (lo + hi) if (not (X_new >= lo) or not (X_new <= hi)) else X_new
    else:
        X = x_min
    L = _L(X, alpha, k, R)
    der = -3.0 * K * (W * D / 3.0 * np.exp(-D * X / 3.0)) - dL
    t = k + alpha * L
    dXd = 0.0 if clamped else -1.0 / der
    ratio = t / t_tr if t_tr > 0 else 0.0
    regime = REGIME_CORNER if t > 0 else REGIME_APEX
    return L, t, ratio, dL * dXd, 0.0, -alpha * dL * dXd, 0.0, regime, X, status


# ------------------------------------------------------------------ models


@_jit
def _cap_point(xi_tr, t_tr, X_n, K, G, E, alpha, k, R, W, D, maxit):
    """Routing of :func:`.cap_integration.integrate_cap` for one point:
    ``(xi, ratio, X, regime, status, (ratio, a00, a01, a10, a11))``.

    The stress and the state follow from ``xi, ratio, X``, the consistent tangent from the
    last tuple. A cap return that did not converge keeps its last iterate and is reported
    (``STATUS_CAP_NOT_CONVERGED``), not re-routed.
    """
    x_min = R * k
    L_n = _L(X_n, alpha, k, R)
    scale = abs(xi_tr) + t_tr + abs(k) + 1e-4 * E
    f_cone = t_tr - (k + alpha * xi_tr)
    rho = math.sqrt((xi_tr - L_n) ** 2 + R**2 * t_tr**2)
    f_cap = rho - (X_n - L_n)
    cone_side = xi_tr <= L_n
    on_cone = cone_side and f_cone > YIELD_TOL * scale
    on_cap = (not cone_side) and f_cap > YIELD_TOL * scale

    xi, t, ratio, a00, a01, a10, a11 = xi_tr, t_tr, 1.0, 1.0, 0.0, 0.0, 1.0
    regime = REGIME_ELASTIC
    X = X_n
    status = 0
    if on_cone:
        c = _cone(xi_tr, t_tr, K, G, alpha, k)
        # dilatancy: compaction decreases by the plastic volume change; cap >= origin
        kap = _kappa(X_n, W, D) - (c[0] - xi_tr) / (3.0 * K)
        kap = _nanmax(kap, _kappa(x_min, W, D))
        X_c = _nanmax(-3.0 / D * np.log1p(-kap / W), x_min)
        if c[0] <= _L(X_c, alpha, k, R) * (1.0 + 1e-14) + 1e-300:
            xi, t, ratio, a00, a01, a10, a11, regime = c
            X = X_c
        else:
            xi, t, ratio, a00, a01, a10, a11, regime, X, st = _corner(
                xi_tr, t_tr, X_n, K, G, alpha, k, R, W, D
            )
            status |= STATUS_CONE_TO_CORNER | st
    if on_cap and (xi_tr - L_n <= CORNER_TOL * scale):
        xi, t, ratio, a00, a01, a10, a11, regime, X, st = _corner(
            xi_tr, t_tr, X_n, K, G, alpha, k, R, W, D
        )
        status |= STATUS_NEAR_CORNER | st
    elif on_cap:
        dX, conv = _cap_solve(xi_tr, t_tr, X_n, K, G, alpha, k, R, W, D, maxit)
        xi, t, ratio, a00, a01, a10, a11, X = _cap_jacobian(
            dX, xi_tr, t_tr, X_n, K, G, alpha, k, R, W, D
        )
        regime = REGIME_CAP
        if not conv:
            status |= STATUS_CAP_NOT_CONVERGED
    return xi, ratio, X, regime, status, (ratio, a00, a01, a10, a11)


@_jit
def _prediction(xi_tr, t_tr, X_n, prev, regime, b, K, G, E, alpha, k, R, W, D):
    """:func:`.cap_integration.prediction_tangent` for one point, from its
    zero-increment return (``regime``, tangent data ``b``): ``(b, status bits)``."""
    if regime != REGIME_ELASTIC:
        return b, 0
    x_min = R * k
    if k == 0.0 and X_n <= x_min and xi_tr == 0.0 and t_tr == 0.0:
        tiny = 1e-12 * max(E, 1.0)
        dX, _ = _cap_solve(tiny, 0.0, X_n, K, G, alpha, k, R, W, D, NEWTON_MAXIT)
        j = _cap_jacobian(dX, tiny, 0.0, X_n, K, G, alpha, k, R, W, D)
        return (j[2], j[3], j[4], j[5], j[6]), STATUS_ORIGIN_TANGENT
    if t_tr > 0:
        if prev == REGIME_CONE:
            c = _cone(xi_tr, t_tr, K, G, alpha, k)
            return (c[2], c[3], c[4], c[5], c[6]), STATUS_HELD_TANGENT
        if prev == REGIME_CAP and xi_tr > _L(X_n, alpha, k, R):
            j = _cap_jacobian(0.0, xi_tr, t_tr, X_n, K, G, alpha, k, R, W, D)
            return (j[2], j[3], j[4], j[5], j[6]), STATUS_HELD_TANGENT
        if prev == REGIME_CORNER:
            c = _corner(xi_tr, t_tr, X_n, K, G, alpha, k, R, W, D)
            return (c[2], c[3], c[4], c[5], c[6]), STATUS_HELD_TANGENT
    return b, 0


@_jit
def cap_update(stress, state, dstrain, mode, maxit, K, G, E, alpha, k, R, W, D, C, w, m, P):
    """:meth:`.plasticity.DruckerPragerCap._update_numpy` over all points:
    ``(stress_new, state_new, tangent, status bits)``; state columns ``eps_v_p, X, regime``.
    ``mode``: ``MODE_*`` (the tangent array is empty for ``MODE_NONE``); ``maxit``: the
    iterations of the cap's local Newton at most."""
    npts, nc = stress.shape
    x_min = R * k
    stress_new = np.empty_like(stress)
    state_new = state.copy()
    tangent = np.empty((npts if mode != MODE_NONE else 0, nc, nc))
    status = np.zeros(npts, dtype=np.int64)
    s = np.empty(nc)
    n = np.empty(nc)
    zero = np.zeros(nc)
    for i in range(npts):
        i1_tr, t_tr = _trial(stress[i], dstrain[i], C, w, s, n)
        X_n = _nanmax(state[i, 1], x_min)
        xi, ratio, X, regime, st, b = _cap_point(-i1_tr, t_tr, X_n, K, G, E, alpha, k, R, W, D,
                                                 maxit)  # fmt: skip
        i1 = -xi
        for j in range(nc):
            stress_new[i, j] = i1 * m[j] / 3.0 + ratio * s[j]
        state_new[i, 0] += (i1_tr - i1) / (3.0 * K)
        state_new[i, 1] = X
        state_new[i, 2] = regime
        if mode == MODE_PREDICTION:
            prev = int(state[i, 2])
            if _is_zero(dstrain[i]):  # the return was at the start state already
                b, st_p = _prediction(-i1_tr, t_tr, X_n, prev, regime, b,
                                      K, G, E, alpha, k, R, W, D)  # fmt: skip
            else:
                i10, t0 = _trial(stress[i], zero, C, w, s, n)
                _, _, _, regime0, _, b0 = _cap_point(-i10, t0, X_n, K, G, E, alpha, k, R, W,
                                                     D, maxit)  # fmt: skip
                b, st_p = _prediction(-i10, t0, X_n, prev, regime0, b0,
                                      K, G, E, alpha, k, R, W, D)  # fmt: skip
            st |= st_p
        if mode != MODE_NONE:
            _tangent(n, m, P, b[0], b[1], b[2], b[3], b[4], K, G, tangent[i])
        status[i] = st
    return stress_new, state_new, tangent, status


def update_cap(mat, stress, state, dstrain, tangent="consistent"):
    """Kernel update of a :class:`.plasticity.DruckerPragerCap` on checked float64 arrays:
    ``(stress_new, state_new, tangent, status bits)``."""
    p = mat.cap
    return cap_update(
        stress, state, dstrain, MODES[tangent], int(mat.local_maxit), mat.K, mat.G, mat.E,
        p.alpha, p.k, p.R, p.W, p.D, *_voigt(mat.K, mat.G, stress.shape[-1]),
    )  # fmt: skip
