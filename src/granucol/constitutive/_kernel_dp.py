"""Compiled (numba) point loops: the pieces shared with the cap, and the Drucker-Prager update.

The one-point elastic predictor (:func:`_trial`), the assembly of the consistent tangent
(:func:`_tangent`) and the cone return (:func:`_cone`), used by :mod:`._kernel_cap` too, and
:func:`dp_update`, the kernel of :class:`.plasticity.DruckerPrager`. Each function is the
one-point transcription of the numpy function named in its docstring (the reference, in
:mod:`.assembly`, :mod:`.returns` and :mod:`.plasticity`), equal to round-off (the
predictor applies the isotropic stiffness in closed form, the tangent groups its terms); see
:mod:`._cap_kernel`, the entry point the models load. The loops index points (``a[i, j]``),
never slice rows: a row view costs reference counting per point.

numba's cache (``cache=True``) is keyed on the file of each function only: a cached
function of :mod:`._kernel_cap` holds the machine code of what it calls here, and a change
here does not invalidate it. After changing this file, touch ``_kernel_cap.py`` (or remove
its ``__pycache__/_kernel_cap.*`` files).
"""

from __future__ import annotations

import math

import numba
import numpy as np

from granucol.constitutive.base import (
    REGIME_APEX,
    REGIME_CONE,
    REGIME_ELASTIC,
    SQRT2,
    deviatoric_projector,
    unit_m,
)

# the tolerances are those of returns.py (imported from there they would make numba load
# with plasticity); test_constitutive_kernel checks that they are equal
YIELD_TOL = 1e-12
NEWTON_TOL = 1e-14
NEWTON_MAXIT = 60
STAGNATION_TOL = 1e-9
CORNER_TOL = 1e-10
CORNER_ULPS = 64.0
EPS = float(np.finfo(float).eps)

#: what the caller asks for: no tangent, the consistent one, the prediction operator
MODE_NONE, MODE_CONSISTENT, MODE_PREDICTION = 0, 1, 2
MODES = {"none": MODE_NONE, "consistent": MODE_CONSISTENT, "prediction": MODE_PREDICTION}

# error_model="numpy": a division by zero gives inf or nan as in the numpy path (and no
# ZeroDivisionError check on every division)
_jit = numba.njit(cache=True, nogil=True, error_model="numpy")
#: for the arithmetic of the hot loops only (trial, tangent, the cap's local Newton): fused
#: multiply-adds, the same values to round-off. Not where a decision rests on an exact
#: cancellation (``X - R k`` at ``X = R k`` must stay 0: the routing, corner and cone code)
_jit_fused = numba.njit(cache=True, nogil=True, error_model="numpy", fastmath={"contract"})


@_jit
def _nanmax(a, b):
    """``np.maximum`` for scalars (NaN propagates, unlike ``max``)."""
    if a != a or b != b:
        return math.nan
    return a if a >= b else b


# ------------------------------------------------------------------ trial and assembly


@_jit_fused
def _trial(stress, dstrain, i, j_de, K, G, out_s, out_n):
    """:func:`.assembly.elastic_trial` for row ``i`` of ``stress`` and row ``j_de`` of
    ``dstrain`` (a row of zeros for the zero increment): deviator in ``out_s``, direction
    in ``out_n``; returns ``(I1, t)``.

    The isotropic stiffness in closed form (``K tr(de) m + 2G dev(de)``, engineering shears)
    instead of the reference's product with the matrix, and one division for ``n``: equal to
    round-off. Points are indexed, not sliced (a row view costs reference counting).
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


@_jit_fused
def _tangent(n, m, P, ratio, a00, a01, a10, a11, K, G, out, i):
    """:func:`.assembly.assemble`'s tangent for one point, into ``out[i]``: row j is
    ``u_j m + v_j n + 2G ratio P_j`` (the terms of the reference grouped; equal to round-off)."""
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


@_jit_fused
def _store(stress_new, i, i1, ratio, s, m):
    """The stress ``I1/3 m + ratio s_trial`` of point ``i`` (:func:`.assembly.assemble`)."""
    for j in range(s.shape[0]):
        stress_new[i, j] = i1 * m[j] / 3.0 + ratio * s[j]


# ------------------------------------------------------------------ returns (xi = -I1)


@_jit
def _cone(xi_tr, t_tr, K, G, alpha, k):
    """:func:`.returns.cone_return`: ``(xi, t, ratio, a00, a01, a10, a11, regime)``."""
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


@_jit
def _is_zero(a, i):
    """Whether row ``i`` of ``a`` is zero."""
    for j in range(a.shape[1]):
        if a[i, j] != 0.0:
            return False
    return True


@_jit
def _dp_point(stress, dstrain, i, j_de, i1_tr_t, K, G, E, alpha, k, s, n):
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


@_jit
def dp_update(stress, state, dstrain, mode, K, G, E, alpha, k, m, P):
    """:meth:`.plasticity.DruckerPrager._update_numpy` over all points:
    ``(stress_new, state_new, tangent, status)``; state columns ``eps_v_p, regime``."""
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


_VOIGT: dict[int, tuple[np.ndarray, np.ndarray]] = {}


def _voigt(ncomp: int):
    """``m`` and the deviatoric projector for ``ncomp`` (made once: the kernels only read
    them)."""
    if ncomp not in _VOIGT:
        _VOIGT[ncomp] = (unit_m(ncomp), deviatoric_projector(ncomp))
    return _VOIGT[ncomp]


def update_dp(mat, stress, state, dstrain, tangent="consistent"):
    """Kernel update of a :class:`.plasticity.DruckerPrager` on checked float64 arrays."""
    return dp_update(
        stress, state, dstrain, MODES[tangent], mat.K, mat.G, mat.E, mat.alpha, mat.k,
        *_voigt(stress.shape[-1]),
    )  # fmt: skip
