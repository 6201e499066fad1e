"""Elastic predictor in invariants and the assembly of stress and consistent tangent.

A return in invariant space (:mod:`.returns`) gives ``(I1, t)``, the ratio ``t / t_trial``
and the 2x2 Jacobian ``a = d(I1, t) / d(I1_trial, t_trial)``; :func:`assemble` turns these
into the stress ``I1/3 m + ratio s_trial`` and the consistent (algorithmic) tangent

    D = m (x) (3K a11 m + sqrt2 G a12 n) / 3 + sqrt2 n (x) (3K a21 m + sqrt2 G a22 n)
        + 2G (t / t_trial) (P_dev - n (x) n).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from granucol.constitutive.base import (
    SQRT2,
    deviatoric_projector,
    invariants,
    isotropic_tangent,
    unit_m,
)


@dataclass
class Trial:
    """Elastic predictor split into invariants (tension-positive I1)."""

    i1: np.ndarray  # (n,)
    t: np.ndarray  # (n,) sqrt(J2)
    s: np.ndarray  # (n, ncomp) deviator
    n: np.ndarray  # (n, ncomp) unit deviatoric direction (0 where t == 0)
    ncomp: int


def elastic_trial(stress: np.ndarray, dstrain: np.ndarray, K: float, G: float) -> Trial:
    ncomp = stress.shape[-1]
    trial = stress + dstrain @ isotropic_tangent(K, G, ncomp).T
    i1, t, s = invariants(trial)
    norm = SQRT2 * t
    safe = norm > 1e-300
    n = np.where(safe[:, None], s / np.where(safe, norm, 1.0)[:, None], 0.0)
    return Trial(i1, t, s, n, ncomp)


def assemble(
    trial: Trial,
    i1: np.ndarray,
    ratio: np.ndarray,
    a: np.ndarray,
    K: float,
    G: float,
) -> tuple[np.ndarray, np.ndarray]:
    """Stress ``I1/3 m + ratio s_trial`` and the consistent tangent (module docstring)."""
    ncomp = trial.ncomp
    m = unit_m(ncomp)
    n = trial.n
    stress = i1[:, None] * m / 3.0 + ratio[:, None] * trial.s
    left_vol = 3.0 * K * a[:, 0, 0, None] * m + SQRT2 * G * a[:, 0, 1, None] * n
    left_dev = 3.0 * K * a[:, 1, 0, None] * m + SQRT2 * G * a[:, 1, 1, None] * n
    nn = n[:, :, None] * n[:, None, :]
    tangent = (
        m[None, :, None] * left_vol[:, None, :] / 3.0
        + SQRT2 * n[:, :, None] * left_dev[:, None, :]
        + 2.0 * G * ratio[:, None, None] * (deviatoric_projector(ncomp)[None] - nn)
    )
    return stress, tangent


def identity_jacobian(n: int) -> np.ndarray:
    a = np.zeros((n, 2, 2))
    a[:, 0, 0] = 1.0
    a[:, 1, 1] = 1.0
    return a
