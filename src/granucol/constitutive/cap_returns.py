"""The cap's return algorithms, written once (:class:`.plasticity.DruckerPragerCap`; thesis
5.3, closest-point return of Hofstetter, Simo & Taylor 1993).

Point functions, compiled or plain as those of :mod:`.returns` (whose predictor, tangent and
cone return they use): :func:`_cap_point` routes a point to the elastic, cone (apex), cap or
corner return, :func:`_cap_return` is the cap return (eq 5.25; Halley's method on a rescaled
residual), :func:`_corner` the cone-cap corner, :func:`_prediction` the prediction operator,
:func:`cap_update` the update of all points.
The cap data are scalars: ``alpha, k`` of the cone, ``R``, ``W``, ``D`` (eq 4.14), with
``L(X) = (X - R k) / (1 + R alpha)`` and ``kappa(X) = W [1 - exp(-D X / 3)]``.
"""

from __future__ import annotations

import math

import numpy as np

from granucol.compiled import jit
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
from granucol.constitutive.returns import (
    CORNER_TOL,
    CORNER_ULPS,
    EPS,
    MODE_NONE,
    MODE_PREDICTION,
    NEWTON_MAXIT,
    NEWTON_TOL,
    STAGNATION_TOL,
    YIELD_TOL,
    _cone,
    _is_zero,
    _nanmax,
    _store,
    _tangent,
    _trial,
    dp_update,
)

__all__ = ["cap_update", "dp_update"]


@jit
def _L(X, alpha, k, R):
    return (X - R * k) / (1.0 + R * alpha)


@jit
def _kappa(X, W, D):
    return W * (1.0 - np.exp(-D * X / 3.0))


@jit
def _cap_residual(dX, b0, c0, t_tr, e_n, K, G, R, W, D, dL):
    """The residual ``r`` of the cap return as a function of the cap advance ``dX = X - X_n``
    (``b0 = xi_tr - L_n``, ``c0 = X_n - L_n``, ``e_n = exp(-D X_n / 3)``): given X,
    ``xi = xi_tr - 3K (kappa - kappa_n)``, ``d = xi - L(X)``, the multiplier
    ``gamma = (kappa - kappa_n) / (3 d)``, ``t = t_tr / (1 + G R^2 gamma)`` and
    ``r = sqrt(d^2 + R^2 t^2) - (X - L(X))``: the return point lies on the cap (eq 5.25).
    Small differences (``dkappa``, ``d``) are formed without cancellation (accurate next to
    the corner). Returns ``(r, dr/ddX, ok, dkappa, d, t, gamma, den, rho, kappa')``."""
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


@jit(fastmath=True)
def _cap_tangent_data(xi_tr, t_tr, X_n, dX, dkappa, kp, d, t, gam, den, rho, dr, K, G, R, dL):
    """The cap return's point and its exact Jacobian (the implicit derivative of the root)
    from the residual's values at ``dX``: ``(xi, t, ratio, a00, a01, a10, a11, X)``."""
    xi = xi_tr - 3.0 * K * dkappa
    X = X_n + dX
    R2 = R * R
    # four reciprocals for the ten quotients of the Jacobian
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


@jit
def _cap_jacobian(dX, xi_tr, t_tr, X_n, K, G, alpha, k, R, W, D):
    """The cap return at a given advance ``dX`` (``dX = 0``: a trial on the cap):
    ``(xi, t, ratio, a00, a01, a10, a11, X)``."""
    dL = 1.0 / (1.0 + R * alpha)
    L_n = _L(X_n, alpha, k, R)
    r, dr, ok, dkappa, d, t, gam, den, rho, dkap = _cap_residual(
        dX, xi_tr - L_n, X_n - L_n, t_tr, np.exp(-D * X_n / 3.0), K, G, R, W, D, dL
    )
    return _cap_tangent_data(xi_tr, t_tr, X_n, dX, dkappa, dkap, d, t, gam, den, rho, dr,
                             K, G, R, dL)  # fmt: skip


@jit(fastmath=True)
def _scaled_residual(dX, em1, b0, c0, t_tr, e_n, K, G, R, W, D, dL):
    """The residual ``r`` of :func:`_cap_residual` divided by ``q = rho / d`` (the same root):
    ``(r / q, its first and second derivatives, valid, 1 / q, (1/q)', dkappa, kappa', d,
    den3)``. ``r / q = d - a / q``, ``a = c0 + (1 - dL) dX``, ``q = sqrt(1 + R^2 (t/d)^2)``:
    ``d`` is close to linear in dX and ``a / q`` varies slowly, so that Newton from dX = 0
    converges in about 4 steps where on ``r`` (its slope grows 2-3x towards the root, its
    first step overshoots to ``d < 0``) it takes 7-11. ``t / d = 3 t_tr / den3``, ``den3 = 3 d
    + G R^2 dkappa``, keeps it smooth through ``d = 0`` (valid while ``den3 > 0``); ``1 / q =
    den3 / sqrt(den3^2 + 9 R^2 t_tr^2)``. ``em1 = expm1(-D dX / 3)`` (:func:`_expm1_step`).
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


@jit(fastmath=True)
def _expm1_step(em1, x, x_total):
    """``expm1(x_total)`` from ``em1 = expm1(x_total - x)``: for a small step ``x``,
    ``em1 + (1 + em1) expm1(x)`` with the series of ``expm1(x)`` to ``x^7`` (relative error
    below 3e-19 for ``|x| < 0.01``) in place of a call of ``expm1``."""
    if abs(x) < 0.01:
        series = x * (1.0 + x * (1.0 / 2.0 + x * (1.0 / 6.0 + x * (1.0 / 24.0 + x * (
            1.0 / 120.0 + x * (1.0 / 720.0 + x * (1.0 / 5040.0)))))))  # fmt: skip
        return em1 + (1.0 + em1) * series
    return np.expm1(x_total)


@jit(fastmath=True)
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


@jit(fastmath=True)
def _cap_done(f, ok, d, iq, tol, stol, collapsed):
    """``|r| = |f| / iq <= tol`` at a valid point, or a collapsed bracket and a small |r|."""
    return ok and d > 0.0 and (abs(f) <= tol * iq or (collapsed and abs(f) <= stol * iq))


@jit(fastmath=True)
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


@jit(fastmath=True)
def _cap_return(xi_tr, t_tr, X_n, K, G, alpha, k, R, W, D, maxit, want_tangent):
    """The closest-point return to the cap (regime 2) with its exact Jacobian:
    ``(xi, t, ratio, a00, a01, a10, a11, X, converged)``.

    ``r > 0`` at ``dX = 0`` (the trial outside the cap) and ``r < 0`` as ``d -> 0+``: a
    bracket is kept and a step leaving it bisects. The test is on ``r`` (``q`` times the
    scaled residual, with ``d > 0``): ``|r| <= NEWTON_TOL`` of the trial stress, or a collapsed
    bracket and ``|r| <= STAGNATION_TOL``. The steps are Halley's on the scaled residual of
    :func:`_scaled_residual` (cubic convergence; its curvature costs no square root or
    division): 4.0 evaluations on average on the mobilization run's cap points, where Newton
    on ``r`` takes 6.8. The Jacobian is the last evaluation's.

    The first two evaluations (at most ``maxit - 1``) are not followed by the exit test: few
    points converge there, and a loop without a data-dependent exit lets the processor
    overlap the chain of square roots and divisions with the next point's (147 against 205
    ns per cap point). A point converged there keeps its dX and is accepted at the next
    evaluation; ``maxit`` counts every evaluation, and nothing is accepted unchecked.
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


@jit
def _corner(xi_tr, t_tr, X_n, K, G, alpha, k, R, W, D):
    """The return to the cone-cap corner ``xi = L(X)``, ``t = F(L)`` (regime 3):
    ``(xi, t, ratio, a00, a01, a10, a11, regime, X, status)``.

    At the corner the cap normal is deviatoric, so only the cone multiplier changes the
    volume: ``xi_tr - 3K (kappa(X) - kappa_n) = L(X)`` is one monotone equation for X (Newton,
    bisection safeguard; converged to round-off where the residual, which cancels terms of
    size 3K W, floors above NEWTON_TOL). Below ``X = R k`` (the cap at the origin) X is held
    there (``STATUS_CORNER_CLAMPED``) and the stress stays at the corner ``(L = 0, t = k)``.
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


@jit
def _cap_point(xi_tr, t_tr, X_n, K, G, E, alpha, k, R, W, D, maxit, want_tangent):
    """Which return a point gets, and its result:
    ``(xi, ratio, X, regime, status, (ratio, a00, a01, a10, a11))``.

    Cone side (``xi_tr <= L_n``): the cone return, the cap moved back by its dilatancy (never
    past the origin), or the corner where the returned point lies beyond the moved cap
    (``STATUS_CONE_TO_CORNER``). Cap side: the cap return, or the corner for a trial at
    round-off distance of the corner line (its limit, ``STATUS_NEAR_CORNER``). The stress and
    state follow from ``xi, ratio, X``, the consistent tangent from the last tuple. A cap
    return that did not converge keeps its last iterate and is reported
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


@jit
def _prediction(xi_tr, t_tr, X_n, prev, regime, b, K, G, E, alpha, k, R, W, D):
    """The prediction operator of a point from its zero-increment return (``regime``,
    tangent data ``b``): ``(b, status bits)``.

    A point left on the yield surface by the last step sits on a kink of the update: the
    elastic tangent is the derivative for unloading. For such a point the tangent of its
    previous regime ``prev`` (cone, cap, corner) is predicted (``STATUS_HELD_TANGENT``); at the
    stress-free state with the cap at the origin (no elastic domain) the cap tangent of
    hydrostatic compression (``STATUS_ORIGIN_TANGENT``)."""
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


@jit
def cap_update(stress, state, dstrain, mode, maxit, K, G, E, alpha, k, R, W, D, m, P):
    """The cap update of all points:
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

