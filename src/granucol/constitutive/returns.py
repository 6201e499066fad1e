"""The return algorithms in invariant space, written once: the pieces every model shares and
the Drucker-Prager update (the cap's are in :mod:`.cap_returns`).

Both models are isotropic with associated flow, so the closest-point (backward Euler) return
keeps the direction ``n`` of the deviatoric trial stress and reduces to a problem in the two
invariants ``(I1, t)``, ``t = sqrt(J2)`` (Simo & Hughes 1998, ch. 3; Hofstetter, Simo & Taylor
1993). Inside the returns compression-positive auxiliaries are used: ``xi = -I1``. Each return
gives ``(xi, t)``, the ratio ``t / t_trial`` and the 2x2 Jacobian
``a = d(I1, t) / d(I1_trial, t_trial)``, from which :func:`_store` and :func:`_tangent` make
the stress ``I1/3 m + ratio s_trial`` and the consistent (algorithmic) tangent

    D = m (x) (3K a11 m + sqrt2 G a12 n) / 3 + sqrt2 n (x) (3K a21 m + sqrt2 G a22 n)
        + 2G (t / t_trial) (P_dev - n (x) n).

Every function works on ONE material point (scalars; the update loops index the rows of the
point arrays, never slice them). They are plain Python, marked with
:func:`granucol.compiled.jit`: :func:`granucol.compiled.compiled` gives their numba twins, and
where numba is missing or ``GRANUCOL_NUMBA=0`` they run as they are (:mod:`.plasticity`
chooses; a plain run is some 300 times slower, docs/constitutive.md). Every point reports
what happened to it in a status bit field (``STATUS_*`` of :mod:`.base`; the model turns it
into the signed status of its ``Update``).

numba's cache (``cache=True``) is keyed on the file of each function only: a cached
function of :mod:`.cap_returns` holds the machine code of what it calls here, and a change
here does not invalidate it. After changing this file, touch ``cap_returns.py`` (or remove
its ``__pycache__/cap_returns.*`` files).
"""

from __future__ import annotations

import math

import numpy as np

from granucol.compiled import jit
from granucol.constitutive.base import REGIME_APEX, REGIME_CONE, REGIME_ELASTIC, SQRT2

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
EPS = float(np.finfo(float).eps)

#: what the caller asks for: no tangent, the consistent one, the prediction operator
MODE_NONE, MODE_CONSISTENT, MODE_PREDICTION = 0, 1, 2
MODES = {"none": MODE_NONE, "consistent": MODE_CONSISTENT, "prediction": MODE_PREDICTION}


@jit
def _nanmax(a, b):
    """``np.maximum`` for scalars (NaN propagates, unlike ``max``)."""
    if a != a or b != b:
        return math.nan
    return a if a >= b else b


# ------------------------------------------------------------------ trial and assembly


@jit(fastmath=True)
def _trial(stress, dstrain, i, j_de, K, G, out_s, out_n):
    """The elastic predictor of row ``i`` of ``stress`` with row ``j_de`` of ``dstrain`` (a
    row of zeros for the zero increment): deviator in ``out_s``, unit direction in ``out_n``
    (0 where t = 0); returns ``(I1, t)``.

    The isotropic stiffness in closed form (``K tr(de) m + 2G dev(de)``, engineering shears).
    """
    nc = stress.shape[1]
    ev = dstrain[j_de, 0] + dstrain[j_de, 1] + dstrain[j_de, 2]
    i1_n = stress[i, 0] + stress[i, 1] + stress[i, 2]
    mean = i1_n / 3.0
    j2 = 0.0
    for j in range(3):
        v = stress[i, j] - mean + 2.0 * G * (dstrain[j_de, j] - ev / 3.0)
        out_s[j] = v
        j2 += v * v
    for j in range(3, nc):
        v = stress[i, j] + G * dstrain[j_de, j]
        out_s[j] = v
        j2 += 2.0 * v * v
    t = math.sqrt(_nanmax(0.5 * j2, 0.0))
    norm = SQRT2 * t
    inv = 1.0 / norm if norm > 1e-300 else 0.0
    for j in range(nc):
        out_n[j] = out_s[j] * inv
    return i1_n + 3.0 * K * ev, t


@jit(fastmath=True)
def _tangent(n, m, P, ratio, a00, a01, a10, a11, K, G, out, i):
    """The consistent tangent of one point (module docstring), into ``out[i]``: row j is
    ``u_j m + v_j n + 2G ratio P_j`` (its terms grouped)."""
    nc = n.shape[0]
    cv0, cv1 = 3.0 * K * a00, SQRT2 * G * a01
    cd0, cd1 = 3.0 * K * a10, SQRT2 * G * a11
    g2 = 2.0 * G * ratio
    for j in range(nc):
        mj = m[j] / 3.0
        nj = SQRT2 * n[j]
        u = mj * cv0 + nj * cd0
        v = mj * cv1 + nj * cd1 - g2 * n[j]
        for l in range(nc):
            out[i, j, l] = u * m[l] + v * n[l] + g2 * P[j, l]


@jit(fastmath=True)
def _store(stress_new, i, i1, ratio, s, m):
    """The stress ``I1/3 m + ratio s_trial`` of point ``i``."""
    for j in range(s.shape[0]):
        stress_new[i, j] = i1 * m[j] / 3.0 + ratio * s[j]


# ------------------------------------------------------------------ returns (xi = -I1)


@jit
def _cone(xi_tr, t_tr, K, G, alpha, k):
    """Radial return to ``t = k + alpha xi`` (thesis eqs 5.18-5.23) or to the apex
    ``xi = -k/alpha``: ``(xi, t, ratio, a00, a01, a10, a11, regime)``.

    ``dlambda = f_trial / (G + 9 K alpha^2)``, ``xi = xi_tr + 9 K alpha dlambda``,
    ``t = t_tr - G dlambda``; where that gives ``t < 0`` the point returns to the apex (its
    Jacobian zero).
    """
    h = G + 9.0 * K * alpha * alpha
    f = t_tr - (k + alpha * xi_tr)
    dlam = f / h
    t = t_tr - G * dlam
    xi = xi_tr + 9.0 * K * alpha * dlam
    if t < 0.0:
        if alpha > 0:
            xi = -k / alpha
        return xi, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, REGIME_APEX
    a00 = 1.0 - 9.0 * K * alpha * alpha / h
    a01 = -9.0 * K * alpha / h
    a10 = -G * alpha / h
    a11 = 1.0 - G / h
    ratio = t / t_tr if t_tr > 0 else 0.0
    return xi, t, ratio, a00, a01, a10, a11, REGIME_CONE


@jit
def _is_zero(a, i):
    """Whether row ``i`` of ``a`` is zero."""
    for j in range(a.shape[1]):
        if a[i, j] != 0.0:
            return False
    return True


@jit
def _dp_point(stress, dstrain, i, j_de, i1_tr_t, K, G, E, alpha, k, s, n):
    """The Drucker-Prager return of point ``i``: ``(I1, ratio, a00, a01, a10, a11, regime)``
    (the trial I1 in ``i1_tr_t[0]``). The yield check's stress scale has a floor (1e-4 E) so
    that round-off at a stress-free point (unloaded to zero) does not count as yielding."""
    i1_tr, t_tr = _trial(stress, dstrain, i, j_de, K, G, s, n)
    xi_tr = -i1_tr
    f = t_tr - (k + alpha * xi_tr)
    scale = abs(xi_tr) + t_tr + abs(k) + 1e-4 * E
    xi, ratio, a00, a01, a10, a11 = xi_tr, 1.0, 1.0, 0.0, 0.0, 1.0
    regime = REGIME_ELASTIC
    if f > YIELD_TOL * scale:
        xi, _, ratio, a00, a01, a10, a11, regime = _cone(xi_tr, t_tr, K, G, alpha, k)
    i1_tr_t[0] = i1_tr
    return -xi, ratio, a00, a01, a10, a11, regime


@jit
def dp_update(stress, state, dstrain, mode, K, G, E, alpha, k, m, P):
    """The Drucker-Prager update of all points: ``(stress_new, state_new, tangent,
    status)``; state columns ``eps_v_p, regime``. ``mode``: ``MODE_*`` (the tangent array is
    empty for ``MODE_NONE``; ``MODE_PREDICTION``: the consistent tangent at a zero
    increment)."""
    npts, nc = stress.shape
    stress_new = np.empty_like(stress)
    state_new = state.copy()
    tangent = np.empty((npts if mode != MODE_NONE else 0, nc, nc))
    status = np.zeros(npts, dtype=np.int64)
    s = np.empty(nc)
    n = np.empty(nc)
    zero = np.zeros((1, nc))
    i1_tr = np.zeros(1)
    for i in range(npts):
        i1, ratio, a00, a01, a10, a11, regime = _dp_point(
            stress, dstrain, i, i, i1_tr, K, G, E, alpha, k, s, n
        )
        _store(stress_new, i, i1, ratio, s, m)
        state_new[i, 0] += (i1_tr[0] - i1) / (3.0 * K)
        state_new[i, 1] = regime
        if mode == MODE_PREDICTION and not _is_zero(dstrain, i):
            # the consistent tangent at a zero increment
            _, ratio, a00, a01, a10, a11, _ = _dp_point(stress, zero, i, 0, i1_tr,
                                                        K, G, E, alpha, k, s, n)  # fmt: skip
        if mode != MODE_NONE:
            _tangent(n, m, P, ratio, a00, a01, a10, a11, K, G, tangent, i)
    return stress_new, state_new, tangent, status

