"""Compiled (numba) point loops of the cap update (:class:`.plasticity.DruckerPragerCap`).

Each function is the one-point transcription of the numpy function named in its docstring
(:mod:`.returns`, :mod:`.cap_integration`), with the same formulas in the same order, except
where said (round-off differences). The one algorithmic difference is the cap return's local
Newton (:func:`_cap_return`): it iterates on a rescaled residual with the same root
(:func:`_scaled_residual`) by Halley's method (4.0 evaluations per cap point of the FE
mobilization run against the reference's 6.8), to the common tolerance. The routing
decisions (which return a point gets) are in :func:`_cap_point`, the prediction operator in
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
    _jit_fused,
    _nanmax,
    _store,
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


@_jit_fused
def _cap_tangent_data(xi_tr, t_tr, X_n, dX, dkappa, kp, d, t, gam, den, rho, dr, K, G, R, dL):
    """The rest of :func:`.returns.cap_return` from the residual's values at ``dX``:
    ``(xi, t, ratio, a00, a01, a10, a11, X)``."""
    xi = xi_tr - 3.0 * K * dkappa
    X = X_n + dX
    R2 = R * R
    # four reciprocals for the ten quotients of the reference (equal to round-off)
    i_rs = 1.0 / (rho if rho > 0 else 1.0)
    i_ds = 1.0 / (d if d > 0 else 1.0)
    i_den = 1.0 / den
    i_dr = 1.0 / (dr if dr != 0 else -1.0)
    dt_dxitr = t * G * R2 * gam * i_ds * i_den
    dt_dttr = i_den
    dr_dxitr = (d + R2 * t * dt_dxitr) * i_rs
    dr_dttr = R2 * t * dt_dttr * i_rs
    dX_dxitr = -dr_dxitr * i_dr
    dX_dttr = -dr_dttr * i_dr
    dd = -3.0 * K * kp - dL
    dgam = (kp / 3.0 - gam * dd) * i_ds
    dt_dX = -t * G * R2 * dgam * i_den
    dxi_dxitr = 1.0 - 3.0 * K * kp * dX_dxitr
    dxi_dttr = -3.0 * K * kp * dX_dttr
    dtt_dxitr = dt_dxitr + dt_dX * dX_dxitr
    dtt_dttr = dt_dttr + dt_dX * dX_dttr
    return xi, t, i_den, dxi_dxitr, -dxi_dttr, -dtt_dxitr, dtt_dttr, X


@_jit
def _cap_jacobian(dX, xi_tr, t_tr, X_n, K, G, alpha, k, R, W, D):
    """:func:`.returns.cap_return` at a given advance ``dX``:
    ``(xi, t, ratio, a00, a01, a10, a11, X)``."""
    dL = 1.0 / (1.0 + R * alpha)
    L_n = _L(X_n, alpha, k, R)
    r, dr, ok, dkappa, d, t, gam, den, rho, dkap = _cap_residual(
        dX, xi_tr - L_n, X_n - L_n, t_tr, np.exp(-D * X_n / 3.0), K, G, R, W, D, dL
    )
    return _cap_tangent_data(xi_tr, t_tr, X_n, dX, dkappa, dkap, d, t, gam, den, rho, dr,
                             K, G, R, dL)  # fmt: skip


@_jit_fused
def _scaled_residual(dX, em1, b0, c0, t_tr, e_n, K, G, R, W, D, dL):
    """The residual ``r`` of :func:`_cap_residual` divided by ``q = rho / d``:
    ``(r / q, its first and second derivatives, valid, 1 / q, (1/q)', dkappa, kappa', d,
    den3)``. Not in the reference; the same root.

    ``r / q = d - a / q`` with ``a = c0 + (1 - dL) dX`` and ``q = sqrt(1 + R^2 (t/d)^2)``:
    ``d`` is close to linear in dX (slope ``-(dL + 3K kappa')``) and ``a / q`` varies slowly,
    so that Newton from dX = 0 converges in about 4 steps where on ``r`` (whose slope grows
    2-3x towards the root, and whose first step overshoots to ``d < 0``, then bisected) it
    takes 7-11. ``t / d = 3 t_tr / den3``, ``den3 = 3 d + G R^2 dkappa``, keeps it smooth
    through ``d = 0`` (valid while ``den3 > 0``: an overshoot is a Newton point, not a
    bisection). ``1 / q = den3 / S``, ``S = sqrt(den3^2 + 9 R^2 t_tr^2)``: one square root,
    one division. ``em1 = expm1(-D dX / 3)`` (:func:`_expm1_step`).
    """
    R2 = R * R
    dkappa = -W * e_n * em1
    kp = W * D / 3.0 * e_n * (1.0 + em1)
    d = b0 - dL * dX - 3.0 * K * dkappa
    dd = -3.0 * K * kp - dL
    den3 = 3.0 * d + G * R2 * dkappa
    if not den3 > 0.0:
        return -math.inf, 0.0, 0.0, False, 1.0, 0.0, dkappa, kp, d, den3
    c2 = 9.0 * R2 * t_tr * t_tr
    inv_s = 1.0 / math.sqrt(den3 * den3 + c2)
    iq = den3 * inv_s
    dden3 = 3.0 * dd + G * R2 * kp
    c2_s3 = c2 * inv_s * inv_s * inv_s
    diq = dden3 * c2_s3
    a = c0 + (1.0 - dL) * dX
    # second derivatives: kappa'' = -D/3 kappa', d'' = -3K kappa''
    kpp = -D / 3.0 * kp
    d2d = -3.0 * K * kpp
    d2iq = c2_s3 * (3.0 * d2d + G * R2 * kpp - 3.0 * den3 * dden3 * dden3 * inv_s * inv_s)
    d2f = d2d - 2.0 * (1.0 - dL) * diq - a * d2iq
    return (d - a * iq, dd - (1.0 - dL) * iq - a * diq, d2f, True, iq, diq, dkappa, kp, d,
            den3)  # fmt: skip


@_jit_fused
def _expm1_step(em1, x, x_total):
    """``expm1(x_total)`` from ``em1 = expm1(x_total - x)``: for a small step ``x`` (all but
    the first iterations, mostly) ``em1 + (1 + em1) expm1(x)`` with the series of
    ``expm1(x)`` to ``x^7`` (relative error below 3e-19 for ``|x| < 0.01``) in place of a
    call of ``expm1``."""
    if abs(x) < 0.01:
        series = x * (1.0 + x * (1.0 / 2.0 + x * (1.0 / 6.0 + x * (1.0 / 24.0 + x * (
            1.0 / 120.0 + x * (1.0 / 720.0 + x * (1.0 / 5040.0)))))))  # fmt: skip
        return em1 + (1.0 + em1) * series
    return np.expm1(x_total)


@_jit_fused
def _cap_converged(xi_tr, t_tr, X_n, dX, f, df, iq, diq, dkappa, kp, d, den3, K, G, R, dL,
                   want_tangent):  # fmt: skip
    """:func:`_cap_tangent_data` from the values of :func:`_scaled_residual` at the root
    (``t = 3 d t_tr / den3``, ``rho = d q``, ``dr = q (r/q)' + (r/q) q'``); without
    ``want_tangent`` only ``xi, t, ratio`` and ``X``."""
    gam = dkappa / (3.0 * d)
    den = 1.0 + G * R * R * gam
    t = 3.0 * t_tr * d / den3
    if not want_tangent:
        return xi_tr - 3.0 * K * dkappa, t, 1.0 / den, 1.0, 0.0, 0.0, 1.0, X_n + dX
    q = 1.0 / iq
    dr = q * df - f * diq * q * q
    return _cap_tangent_data(xi_tr, t_tr, X_n, dX, dkappa, kp, d, t, gam, den, d * q, dr,
                             K, G, R, dL)  # fmt: skip


@_jit_fused
def _cap_done(f, ok, d, iq, tol, stol, collapsed):
    """``|r| = |f| / iq <= tol`` at a valid point, or a collapsed bracket and a small |r|."""
    return ok and d > 0.0 and (abs(f) <= tol * iq or (collapsed and abs(f) <= stol * iq))


@_jit_fused
def _halley_step(dX, em1, lo, hi, f, df, d2f, ok, D):
    """One safeguarded Halley step of the local solve from ``dX``: ``(dX, em1, lo, hi)``.

    The bracket ``[lo, hi]`` takes ``dX`` on the side its residual says (an invalid point,
    ``not ok``, is past the root); a step that leaves it or is not a number (an invalid
    point, a vanishing denominator) bisects instead. Selects, not branches.
    """
    lo = dX if (ok and f > 0) else lo
    hi = dX if ((not ok) or f < 0) else hi
    new = dX - 2.0 * f * df / (2.0 * df * df - f * d2f)
    new = new if (new > lo and new < hi) else 0.5 * (lo + hi)
    return new, _expm1_step(em1, -D * (new - dX) / 3.0, -D * new / 3.0), lo, hi


@_jit_fused
def _cap_return(xi_tr, t_tr, X_n, K, G, alpha, k, R, W, D, maxit, want_tangent):
    """:func:`.returns.cap_return` (its local Newton :func:`.returns.cap_solve`) for one
    point: ``(xi, t, ratio, a00, a01, a10, a11, X, converged)``.

    The reference's bracket, safeguard and convergence test (on its residual ``r``, here
    ``q`` times the scaled one, with ``d > 0``), Halley steps on the scaled residual of
    :func:`_scaled_residual` (cubic convergence; its curvature costs no square root or
    division): 4.0 evaluations on average on the mobilization run's cap points (20,000 of
    every eighth update), where Newton on the same residual takes 5.4 and the reference 6.8
    (3.9 and 4.7 on the FE-like states of benchmarks/bench_constitutive.py). The converged
    dX agrees to the tolerance (~1e-14 of the trial stress); the Jacobian is the last
    evaluation's.

    The first two evaluations (at most ``maxit - 1``) are not followed by the convergence
    test and its exit: no routed point converges at the first (its yield function exceeds
    the tolerance), few at the second (4 % of the run's cap points), and a loop without a
    data-dependent exit lets the processor overlap the chain of square roots and divisions
    with the next point's (205 ns against 147 ns per cap point). A point that is converged
    at such an evaluation keeps its dX and is accepted at the next one; ``maxit`` counts
    every evaluation, and nothing is accepted unchecked.
    """
    dL = 1.0 / (1.0 + R * alpha)
    L_n = _L(X_n, alpha, k, R)
    b0 = xi_tr - L_n
    c0 = X_n - L_n
    lo = 0.0
    hi = _nanmax(b0 / dL, 0.0)
    dX = 0.0
    scale = _nanmax(abs(xi_tr) + t_tr, 1e-300)
    tol, stol = NEWTON_TOL * scale, STAGNATION_TOL * scale
    e_n = np.exp(-D * X_n / 3.0) if X_n != 0.0 else 1.0
    em1 = 0.0
    unchecked = min(2, max(maxit - 1, 0))
    for _ in range(unchecked):
        f, df, d2f, ok, iq, _, _, _, d, _ = _scaled_residual(dX, em1, b0, c0, t_tr, e_n,
                                                             K, G, R, W, D, dL)  # fmt: skip
        # converged already: stay (a step at round-off would bisect away from the root)
        if not _cap_done(f, ok, d, iq, tol, stol, False):
            dX, em1, lo, hi = _halley_step(dX, em1, lo, hi, f, df, d2f, ok, D)
    for _ in range(maxit - unchecked):
        f, df, d2f, ok, iq, diq, dkappa, kp, d, den3 = _scaled_residual(
            dX, em1, b0, c0, t_tr, e_n, K, G, R, W, D, dL)
        collapsed = (hi - lo) <= 8.0 * EPS * _nanmax(abs(dX), 1e-300)
        if _cap_done(f, ok, d, iq, tol, stol, collapsed):
            j = _cap_converged(xi_tr, t_tr, X_n, dX, f, df, iq, diq, dkappa, kp, d, den3,
                               K, G, R, dL, want_tangent)  # fmt: skip
            return j[0], j[1], j[2], j[3], j[4], j[5], j[6], j[7], True
        dX, em1, lo, hi = _halley_step(dX, em1, lo, hi, f, df, d2f, ok, D)
    j = _cap_jacobian(dX, xi_tr, t_tr, X_n, K, G, alpha, k, R, W, D)
    return j[0], j[1], j[2], j[3], j[4], j[5], j[6], j[7], False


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
def _cap_point(xi_tr, t_tr, X_n, K, G, E, alpha, k, R, W, D, maxit, want_tangent):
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
        xi, t, ratio, a00, a01, a10, a11, X, conv = _cap_return(
            xi_tr, t_tr, X_n, K, G, alpha, k, R, W, D, maxit, want_tangent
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
        j = _cap_return(tiny, 0.0, X_n, K, G, alpha, k, R, W, D, NEWTON_MAXIT, True)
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
def cap_update(stress, state, dstrain, mode, maxit, K, G, E, alpha, k, R, W, D, m, P):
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
    zero = np.zeros((1, nc))
    for i in range(npts):
        i1_tr, t_tr = _trial(stress, dstrain, i, i, K, G, s, n)
        X_n = _nanmax(state[i, 1], x_min)
        xi, ratio, X, regime, st, b = _cap_point(-i1_tr, t_tr, X_n, K, G, E, alpha, k, R, W, D,
                                                 maxit, mode != MODE_NONE)  # fmt: skip
        i1 = -xi
        _store(stress_new, i, i1, ratio, s, m)
        state_new[i, 0] += (i1_tr - i1) / (3.0 * K)
        state_new[i, 1] = X
        state_new[i, 2] = regime
        if mode == MODE_PREDICTION:
            prev = int(state[i, 2])
            if _is_zero(dstrain, i):  # the return was at the start state already
                b, st_p = _prediction(-i1_tr, t_tr, X_n, prev, regime, b,
                                      K, G, E, alpha, k, R, W, D)  # fmt: skip
            else:
                i10, t0 = _trial(stress, zero, i, 0, K, G, s, n)
                _, _, _, regime0, _, b0 = _cap_point(-i10, t0, X_n, K, G, E, alpha, k, R, W,
                                                     D, maxit, True)  # fmt: skip
                b, st_p = _prediction(-i10, t0, X_n, prev, regime0, b0,
                                      K, G, E, alpha, k, R, W, D)  # fmt: skip
            st |= st_p
        if mode != MODE_NONE:
            _tangent(n, m, P, b[0], b[1], b[2], b[3], b[4], K, G, tangent, i)
        status[i] = st
    return stress_new, state_new, tangent, status


def update_cap(mat, stress, state, dstrain, tangent="consistent"):
    """Kernel update of a :class:`.plasticity.DruckerPragerCap` on checked float64 arrays:
    ``(stress_new, state_new, tangent, status bits)``."""
    p = mat.cap
    return cap_update(
        stress, state, dstrain, MODES[tangent], int(mat.local_maxit), mat.K, mat.G, mat.E,
        p.alpha, p.k, p.R, p.W, p.D, *_voigt(stress.shape[-1]),
    )  # fmt: skip
