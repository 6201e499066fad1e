"""One implicit cap update over all points: which return each point gets, and the
prediction operator (thesis 5.3; closest-point return of Hofstetter, Simo & Taylor 1993).

:func:`integrate_cap` routes every point to the elastic, cone (apex), cap or corner return
of :mod:`.returns` and assembles stress, state and consistent tangent; :func:`prediction_tangent`
replaces the tangent of a zero-increment return by the one a solver should predict with.
Both are the numpy reference of :meth:`.plasticity.DruckerPragerCap._update_numpy`; the
compiled kernel (:mod:`._kernel_cap`) transcribes them point by point.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import TYPE_CHECKING

import numpy as np

from granucol.constitutive.assembly import Trial, assemble, elastic_trial, identity_jacobian
from granucol.constitutive.base import (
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
    YIELD_TOL,
    cap_return,
    cone_return,
    corner_return,
    yield_scale,
)

if TYPE_CHECKING:
    from granucol.constitutive.plasticity import DruckerPragerCap


@dataclass
class CapIntegration:
    """One cap return over all points, with what the prediction operator needs of it."""

    stress: np.ndarray
    state: np.ndarray
    tangent: np.ndarray
    bits: np.ndarray
    trial: Trial
    X_n: np.ndarray
    L_n: np.ndarray
    regime: np.ndarray


def integrate_cap(mat: DruckerPragerCap, stress, state, dstrain) -> CapIntegration:
    """Stress, state, consistent tangent and status bits of the return."""
    K, G, p = mat.K, mat.G, mat.cap
    tr = elastic_trial(stress, dstrain, K, G)
    xi_tr, t_tr = -tr.i1, tr.t
    X_n = np.maximum(state[:, 1], p.x_min)
    L_n = p.L(X_n)
    npts = xi_tr.shape[0]
    scale = yield_scale(xi_tr, t_tr, mat.k, mat.E)
    f_cone = t_tr - (p.k + p.alpha * xi_tr)
    rho = np.sqrt((xi_tr - L_n) ** 2 + p.R**2 * t_tr**2)
    f_cap = rho - (X_n - L_n)
    cone_side = xi_tr <= L_n
    on_cone = cone_side & (f_cone > YIELD_TOL * scale)
    on_cap = ~cone_side & (f_cap > YIELD_TOL * scale)

    xi = xi_tr.copy()
    ratio = np.ones(npts)
    a = identity_jacobian(npts)
    regime = np.full(npts, REGIME_ELASTIC, dtype=np.int64)
    X = X_n.copy()
    bits = np.zeros(npts, dtype=np.int64)

    def corner(idx: np.ndarray) -> None:
        cret, X_k, conv, clamped = corner_return(xi_tr[idx], t_tr[idx], X_n[idx], K, G, p)
        xi[idx], ratio[idx], a[idx], regime[idx] = cret.xi, cret.ratio, cret.a, cret.regime
        X[idx] = X_k
        bits[idx] |= np.where(conv, 0, STATUS_CORNER_NOT_CONVERGED)
        bits[idx] |= np.where(clamped, STATUS_CORNER_CLAMPED, 0)

    if on_cone.any():
        idx = np.flatnonzero(on_cone)
        ret = cone_return(xi_tr[idx], t_tr[idx], K, G, p.alpha, p.k)
        # dilatancy: compaction decreases by the plastic volume change; cap >= origin
        kap = p.kappa(X_n[idx]) - (ret.xi - xi_tr[idx]) / (3.0 * K)
        kap = np.maximum(kap, p.kappa(np.full_like(kap, p.x_min)))
        X_c = np.maximum(p.X_of_kappa(kap), p.x_min)
        ok = ret.xi <= p.L(X_c) * (1.0 + 1e-14) + 1e-300
        good = idx[ok]
        xi[good], ratio[good], a[good], regime[good] = (
            ret.xi[ok],
            ret.ratio[ok],
            ret.a[ok],
            ret.regime[ok],
        )
        X[good] = X_c[ok]
        crossed = idx[~ok]
        if crossed.size:
            bits[crossed] |= STATUS_CONE_TO_CORNER
            corner(crossed)
    # a trial just beside the corner line (xi_tr - L_n at round-off level) is the limit
    # of the cap return in which the cap normal is deviatoric: the corner return
    near = on_cap & (xi_tr - L_n <= CORNER_TOL * scale)
    on_cap &= ~near
    if on_cap.any():
        idx = np.flatnonzero(on_cap)
        ret, X_c, conv = cap_return(xi_tr[idx], t_tr[idx], X_n[idx], K, G, p,
                                    maxit=mat.local_maxit)  # fmt: skip
        xi[idx], ratio[idx], a[idx], regime[idx] = ret.xi, ret.ratio, ret.a, ret.regime
        X[idx] = X_c
        # reported, not re-routed: the caller must not accept this point
        bits[idx] |= np.where(conv, 0, STATUS_CAP_NOT_CONVERGED)
    if near.any():
        idx = np.flatnonzero(near)
        bits[idx] |= STATUS_NEAR_CORNER
        corner(idx)

    i1 = -xi
    stress_new, tangent = assemble(tr, i1, ratio, a, K, G)
    state_new = state.copy()
    state_new[:, 0] += (tr.i1 - i1) / (3.0 * K)
    state_new[:, 1] = X
    state_new[:, 2] = regime
    return CapIntegration(stress_new, state_new, tangent, bits, tr, X_n, L_n, regime)


def prediction_tangent(mat: DruckerPragerCap, start: CapIntegration, previous,
                       tangent) -> np.ndarray:
    """The prediction operator (in ``tangent``, in place) from a zero-increment return.

    A point left on the yield surface by the last step sits on a kink of the stress
    update: the elastic tangent is the derivative for unloading, the plastic one for
    continued loading. Predicting with the elastic one (the first Newton iteration of an
    increment) makes the first iterate of a soft cap (hardening ~30x softer than
    elasticity) overshoot and switch the regime of most points, and Newton then needs
    10-20 iterations. For such points the tangent of the regime they were in (the state's
    regime column: cone, cap, corner) is predicted, as a continuation of the last
    converged step. The stress-free state with the cap at the origin (X0 = 0, c = 0) has
    no elastic domain: there the cap tangent of hydrostatic compression is predicted.
    Returns the status bits of the points concerned.
    """
    K, G, p = mat.K, mat.G, mat.cap
    tr, X_n, L_n = start.trial, start.X_n, start.L_n
    xi_tr, t_tr = -tr.i1, tr.t
    bits = np.zeros(xi_tr.shape[0], dtype=np.int64)
    free = start.regime == REGIME_ELASTIC
    if p.k == 0.0:
        # the cap at the origin (X = R k = 0, no cohesion) leaves no elastic domain: from
        # the stress-free state every compression is cap loading. The derivative there
        # depends on the direction; the one of hydrostatic compression is returned.
        origin = free & (X_n <= p.x_min) & (xi_tr == 0.0) & (t_tr == 0.0)
        idx = np.flatnonzero(origin)
        if idx.size:
            tiny = np.full(idx.size, 1e-12 * max(mat.E, 1.0))
            ret, _, _ = cap_return(tiny, np.zeros(idx.size), X_n[idx], K, G, p)
            sub = Trial(tr.i1[idx], tr.t[idx], tr.s[idx], tr.n[idx], tr.ncomp)
            _, tangent[idx] = assemble(sub, tr.i1[idx], ret.ratio, ret.a, K, G)
            bits[idx] |= STATUS_ORIGIN_TANGENT
    held = free & (t_tr > 0)
    if not held.any():
        return bits
    prev = np.asarray(previous).astype(np.int64)
    for code in (REGIME_CONE, REGIME_CAP, REGIME_CORNER):
        sel = held & (prev == code)
        if code == REGIME_CAP:
            sel &= xi_tr > L_n
        idx = np.flatnonzero(sel)
        if not idx.size:
            continue
        if code == REGIME_CONE:
            ret = cone_return(xi_tr[idx], t_tr[idx], K, G, p.alpha, p.k)
        elif code == REGIME_CAP:
            ret, _, _ = cap_return(
                xi_tr[idx], t_tr[idx], X_n[idx], K, G, p, dX=np.zeros(idx.size)
            )
        else:
            ret, _, _, _ = corner_return(xi_tr[idx], t_tr[idx], X_n[idx], K, G, p)
        sub = Trial(tr.i1[idx], tr.t[idx], tr.s[idx], tr.n[idx], tr.ncomp)
        _, tangent[idx] = assemble(sub, tr.i1[idx], ret.ratio, ret.a, K, G)
        bits[idx] |= STATUS_HELD_TANGENT
    return bits
