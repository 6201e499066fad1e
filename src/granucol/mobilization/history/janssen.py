r"""Janssen's slice model after a load history: preload, release, and the push afterwards.

Slice equilibrium of the column (compression-positive, z the depth below the top):

.. math:: \frac{d\sigma_z}{dz} = \gamma - \frac{2}{R}\,\tau

with :math:`\tau` the wall shear on the column, positive upwards (the thesis's eq 2.19
with the weight). Janssen's assumptions: :math:`\sigma_r = K \sigma_z` and the wall
friction fully mobilized, :math:`|\tau| = \mu \sigma_r`, its sign opposing the motion of
the column relative to the wall (rigid-plastic friction).

**Loading** under a top stress p (fill under gravity, then the preload: the column moves
down everywhere, :math:`\tau = +\mu K \sigma_z`):

.. math:: \sigma_L(z) = \gamma\lambda + (p - \gamma\lambda)\,e^{-z/\lambda},
          \qquad \lambda = \frac{R}{2\mu K}.

**Release** to :math:`p' = (1 - \text{release})\,p`: the top expands upwards and the
friction reverses over an upper zone :math:`0 < z < z^*`, where
:math:`\tau = -\mu K_u \sigma_z` with :math:`K_u` the lateral ratio on unloading (an input):

.. math:: \sigma_U(z) = (p' + \gamma\lambda_u)\,e^{z/\lambda_u} - \gamma\lambda_u,
          \qquad \lambda_u = \frac{R}{2\mu K_u}.

Below :math:`z^*` nothing moves and the loading profile stays locked in; :math:`z^*` is
where the two meet, :math:`\sigma_U(z^*) = \sigma_L(z^*)`. Weightless,
:math:`p' e^{z/\lambda_u} = p\,e^{-z/\lambda}` gives
:math:`z^* = \ln(p/p') / (1/\lambda + 1/\lambda_u)`; with weight the root is found
numerically (:math:`\sigma_U - \sigma_L` is increasing in z, so it is unique). When
:math:`z^* \ge L` the whole column unloads and the bottom stress drops to
:math:`\sigma_U(L)`.

**The push afterwards.** At the onset of sliding the friction is fully mobilized against
the push everywhere, whatever it was before: Janssen's rigid-plastic friction forgets the
history. With the support stress s on the far end the push is the thesis's eq 6.7
(generalized to weight and both directions, :func:`granucol.janssen.mobilization_stress`),
the same number as without a history. With a free bottom Janssen's model degenerates:
the friction is proportional to :math:`\sigma_z`, which is zero at the free end, so

- a weightless column with no stress left on top (full release) carries nothing after
  the support is taken away: :math:`\sigma_z \equiv 0` spreads up from the free end and
  the push needed is zero;
- a column with weight, or with a stress left on top (:math:`p' > 0`), has no
  equilibrium with :math:`\sigma_z(L) = 0` (integrating up from the free end gives
  :math:`\sigma_z < 0` with weight, and a top stress decays but never reaches zero): it
  falls out of the tube.

What holds a real (and a finite-element) column after the release is the radial stress
locked in against the wall, :math:`\sigma_r \ne K\sigma_z` after unloading, which Janssen's
:math:`\sigma_r = K\sigma_z` cannot represent; :mod:`granucol.mobilization.history.fem`
computes it, and so does the slice model of :mod:`granucol.mobilization.history.slices`, whose
lateral stress follows the cap's loading, elastic unloading and cone
(:mod:`granucol.mobilization.history.locked_in`).
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Any

import numpy as np

from granucol.results import Result

__all__ = ["JanssenHistory", "janssen_history", "loading_profile", "reversal_depth",
           "residual_profile", "unloading_profile"]


def _decay_length(radius: float, mu: float, K: float) -> float:
    return math.inf if mu * K == 0 else radius / (2.0 * mu * K)


def loading_profile(z, p: float, gamma: float, lam: float) -> np.ndarray:
    """sigma_L(z) = gamma lam + (p - gamma lam) exp(-z / lam) (lam = inf: p + gamma z)."""
    z = np.asarray(z, dtype=float)
    if math.isinf(lam):
        return p + gamma * z
    return gamma * lam + (p - gamma * lam) * np.exp(-z / lam)


def unloading_profile(z, p_release: float, gamma: float, lam_u: float) -> np.ndarray:
    """sigma_U(z) = (p' + gamma lam_u) exp(z / lam_u) - gamma lam_u (lam_u = inf: p' + gamma z)."""
    z = np.asarray(z, dtype=float)
    if math.isinf(lam_u):
        return p_release + gamma * z
    return (p_release + gamma * lam_u) * np.exp(z / lam_u) - gamma * lam_u


def reversal_depth(p: float, p_release: float, gamma: float, lam: float, lam_u: float,
                   length: float) -> float:
    """z* where sigma_U = sigma_L, at most ``length`` (the whole column unloads).

    Closed form without weight, ln(p / p') / (1/lam + 1/lam_u); a bracketed root of the
    increasing sigma_U - sigma_L otherwise. 0 without a release (p' = p).
    """
    if p_release >= p:
        return 0.0
    if math.isinf(lam) and math.isinf(lam_u):
        return length  # frictionless: the release reaches the bottom
    if gamma == 0.0:
        if p_release <= 0.0:
            return length
        return min(math.log(p / p_release) / (1.0 / lam + 1.0 / lam_u), length)

    def gap(z: float) -> float:
        return float(unloading_profile(z, p_release, gamma, lam_u)
                     - loading_profile(z, p, gamma, lam))

    if gap(length) <= 0.0:
        return length
    from scipy.optimize import brentq  # here, not at import: every mobilize command imports this

    return float(brentq(gap, 0.0, length, xtol=1e-12 * max(length, 1.0), rtol=1e-14))


def residual_profile(z, p: float, p_release: float, gamma: float, lam: float, lam_u: float,
                     length: float) -> np.ndarray:
    """sigma_z(z) after the release: sigma_U above z*, the locked-in sigma_L below."""
    z = np.asarray(z, dtype=float)
    z_star = reversal_depth(p, p_release, gamma, lam, lam_u, length)
    return np.where(_upper(z, z_star, length), unloading_profile(z, p_release, gamma, lam_u),
                    loading_profile(z, p, gamma, lam))


def _upper(z: np.ndarray, z_star: float, length: float) -> np.ndarray:
    """The reversed zone: z < z*, the whole column when the release reaches the bottom."""
    return z <= length if z_star >= length else z < z_star


@dataclass(frozen=True)
class JanssenHistory(Result):
    """The Janssen counterpart of a history (MPa, N, mm; compression-positive).

    ``to_dict()`` keeps the profiles as numpy arrays (the CLI's JSON of a history holds the
    scalars, ``janssen_history``).
    """

    z: np.ndarray
    sigma_loaded: np.ndarray  # sigma_z at the end of the preload
    sigma_residual: np.ndarray  # sigma_z after the release
    sigma_r_residual: np.ndarray  # K_u sigma_z above z*, K sigma_z below
    tau_residual: np.ndarray  # wall shear on the column after the release, + upwards
    z_star: float
    preload: float
    release_stress: float  # p'
    bottom_stress_loaded: float
    bottom_stress_residual: float
    locked_in_wall_normal_force: float  # 2 pi R int sigma_r dz after the release
    wall_friction_force: float  # 2 pi R int tau dz after the release, + upwards
    weight: float
    radius: float
    K: float
    K_unload: float
    mu: float
    bottom: str
    direction: str
    held: bool  # a push is needed to slide the column (False: it falls out or slides at 0)
    sigma_load: float  # push needed afterwards (0 when not held, see note)
    note: str
    slides_at_zero_force: bool = False  # free bottom, weightless, nothing left on top

    @property
    def area(self) -> float:
        return math.pi * self.radius**2

    def to_dict(self) -> dict[str, Any]:
        return {
            "method": "janssen-history", "z": self.z, "sigma_z_loaded": self.sigma_loaded,
            "sigma_z_residual": self.sigma_residual, "sigma_r_residual": self.sigma_r_residual,
            "tau_residual": self.tau_residual, "z_star": self.z_star, "preload": self.preload,
            "release_stress": self.release_stress,
            "bottom_stress_loaded": self.bottom_stress_loaded,
            "bottom_stress_residual": self.bottom_stress_residual,
            "locked_in_wall_normal_force": self.locked_in_wall_normal_force,
            "wall_friction_force": self.wall_friction_force, "weight": self.weight,
            "K": self.K, "K_unload": self.K_unload, "mu": self.mu, "bottom": self.bottom,
            "direction": self.direction, "held": self.held,
            "slides_at_zero_force": self.slides_at_zero_force, "sigma_load": self.sigma_load,
            "force": self.sigma_load * self.area, "note": self.note,
        }


def _integral_loading(a: float, b: float, p: float, gamma: float, lam: float) -> float:
    """int_a^b sigma_L dz."""
    if math.isinf(lam):
        return p * (b - a) + 0.5 * gamma * (b * b - a * a)
    return gamma * lam * (b - a) + (p - gamma * lam) * lam * (math.exp(-a / lam)
                                                             - math.exp(-b / lam))


def _integral_unloading(a: float, b: float, p_release: float, gamma: float,
                        lam_u: float) -> float:
    """int_a^b sigma_U dz."""
    if math.isinf(lam_u):
        return p_release * (b - a) + 0.5 * gamma * (b * b - a * a)
    return ((p_release + gamma * lam_u) * lam_u * (math.exp(b / lam_u) - math.exp(a / lam_u))
            - gamma * lam_u * (b - a))


def janssen_history(case, K_unload: float | None = None, points: int = 401) -> JanssenHistory:
    """The Janssen counterpart of the case's ``[history]`` (see the module docstring).

    ``K_unload`` is the lateral stress ratio on unloading (default: the loading K of
    ``janssen.K``). The push needed afterwards (``sigma_load``) is Janssen's eq 6.7 with
    the support on the far end (``history.bottom = "support"``), independent of the
    history; with a free bottom the column is not held (``held`` False, ``sigma_load`` 0):
    a weightless column released fully slides at zero force, any other falls out.
    """
    from granucol import janssen
    from granucol.errors import InputError

    column = janssen.column_from_case(case)
    K, mu, R = column.K, case.wall.mu, case.column.radius
    Ku = K if K_unload is None else float(K_unload)
    gamma, L = case.material.unit_weight, case.column.length
    h = case.history
    p = h.preload
    p_rel = (1.0 - h.release) * p
    lam, lam_u = _decay_length(R, mu, K), _decay_length(R, mu, Ku)
    z = np.linspace(0.0, L, points)
    z_star = reversal_depth(p, p_rel, gamma, lam, lam_u, L) if p > 0 else 0.0
    loaded = loading_profile(z, p, gamma, lam)
    residual = (residual_profile(z, p, p_rel, gamma, lam, lam_u, L) if p > 0 else loaded)
    upper = _upper(z, z_star, L) if p > 0 else np.zeros(z.shape, dtype=bool)
    sigma_r = np.where(upper, Ku, K) * residual
    tau = np.where(upper, -1.0, 1.0) * mu * sigma_r
    # the wall forces from the closed-form integrals of the two profiles (sigma_z is
    # continuous at z*, sigma_r and tau jump there with K_u -> K)
    if p > 0 and z_star > 0:
        upper_int = _integral_unloading(0.0, z_star, p_rel, gamma, lam_u)
        lower_int = _integral_loading(z_star, L, p, gamma, lam)
    else:
        upper_int, lower_int = 0.0, _integral_loading(0.0, L, p, gamma, lam)
    normal = 2 * math.pi * R * (Ku * upper_int + K * lower_int)
    friction = 2 * math.pi * R * mu * (K * lower_int - Ku * upper_int)
    bottom_res = float(residual[-1])
    area = math.pi * R**2
    direction = case.loading.direction
    if h.bottom == "support":
        held = True
        try:
            sigma_load = column.mobilization_stress(case.loading.support, L, direction)
        except InputError:  # an overflowing exponent: no Janssen number
            sigma_load = math.nan
        note = ("support on the far end: at the onset the friction is fully mobilized "
                "against the push everywhere, so Janssen's push does not depend on the "
                "history (eq 6.7)")
    elif gamma == 0.0 and p_rel == 0.0:
        held, sigma_load = False, 0.0
        note = ("free bottom, weightless, nothing left on top: sigma_z = 0 spreads up from "
                "the free end (friction proportional to sigma_z); the column slides at zero "
                "force, not held, Janssen needs no push")
    else:
        held, sigma_load = False, 0.0
        note = ("free bottom with weight or a stress left on top: no Janssen equilibrium "
                "with sigma_z(L) = 0 (the friction vanishes with sigma_z at the free end), "
                "the column falls out. The FE column can hang on its locked-in radial stress "
                "(and so can the slice model of granucol.mobilization.history.slices).")
    return JanssenHistory(
        z=z, sigma_loaded=loaded, sigma_residual=residual, sigma_r_residual=sigma_r,
        tau_residual=tau, z_star=z_star, preload=p, release_stress=p_rel,
        bottom_stress_loaded=float(loaded[-1]), bottom_stress_residual=bottom_res,
        locked_in_wall_normal_force=normal, wall_friction_force=friction,
        weight=gamma * L * area, radius=R, K=K, K_unload=Ku, mu=mu, bottom=h.bottom,
        direction=direction, held=held, sigma_load=sigma_load, note=note,
        slides_at_zero_force=h.bottom == "free" and gamma == 0.0 and p_rel == 0.0)
