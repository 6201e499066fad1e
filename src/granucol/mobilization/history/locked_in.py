r"""The lateral stress of a confined slice after loading and unloading: the locked-in rule.

A slice of the column is a material point in confined (oedometric) conditions: no radial
strain, :math:`\sigma_\theta = \sigma_r`. Compression-positive stresses
:math:`\sigma_z, \sigma_r \ge 0`. What the models of :mod:`granucol.constitutive` give
along such a path, stated as a rule of two state variables per slice, the largest axial
stress :math:`p_{max}` it has carried and an elastic offset :math:`c`:

**Virgin loading** (:math:`\sigma_z \ge p_{max}`): a loading curve
:math:`\sigma_r = g(\sigma_z) = K_L\,\sigma_z` of the material, from the material point
driver (:func:`granucol.constitutive.driver.run_path`). The friction acts on the radial
stress at the wall, and the point at the wall is confined (the tube is rigid) and, while
the column is filled and preloaded, sheared to the Coulomb limit
:math:`\tau_{rz} = \mu\sigma_r`: ``loading="wall"`` (default) takes g from that point
(confined, :math:`\tau_{rz} = \mu K_L \sigma_z` with :math:`K_L` its own ratio, a fixed
point). ``loading="oedometer"`` takes the confined point without shear (the oedometer of
:func:`granucol.constitutive.driver.oedometer`). For the cap of the reference case
(phi = 37 deg, R = 1.4, mu = 0.36) :math:`K_L` = 0.341 at the wall against 0.327 in the
oedometer (nu = 0.15; the shear turns the principal stresses and moves the cap point); the
FE column's Gauss points next to the wall carry 0.348-0.352 at the end of a 0.1 MPa
preload. With a ``material.k0_nc`` the cap is shaped so that the oedometer's ratio is
k0_nc. For Drucker-Prager with :math:`\nu/(1-\nu)` below the cone's active ratio the
loading stress is on the cone; for the elastic model :math:`K_L = \nu/(1-\nu)` (the shear
does not change it). Loading sets :math:`p_{max} = \sigma_z` and
:math:`c = g(\sigma_z) - K_e\,\sigma_z`.

**Unloading and reloading below** :math:`p_{max}`: elastic. With no radial strain the
increments are :math:`d\sigma_r = K_e\,d\sigma_z`, :math:`K_e = \nu/(1-\nu)`, so

.. math:: \sigma_r = c + K_e\,\sigma_z = K_L p_{max} - K_e\,(p_{max} - \sigma_z),

radial stress :math:`(K_L - K_e)\,p_{max}` locked in at :math:`\sigma_z = 0` when
:math:`K_e < K_L` (for the cap of the reference case :math:`\nu` below about 0.25).

**The cone limits it.** The Drucker-Prager cone :math:`\alpha I_1 + \sqrt{J_2} \le k`
(tension-positive :math:`I_1 = -(\sigma_z + 2\sigma_r)`,
:math:`\sqrt{J_2} = |\sigma_z - \sigma_r|/\sqrt3`) bounds the ratio on both sides:

- active (:math:`\sigma_z > \sigma_r`): :math:`\sigma_r \ge a\,\sigma_z - b`,
  :math:`a = (1 - \sqrt3\alpha)/(1 + 2\sqrt3\alpha)`, :math:`b = \sqrt3 k/(1 + 2\sqrt3\alpha)`
  (phi = 37 deg, outer cone: a = 0.2486);
- passive (:math:`\sigma_r > \sigma_z`): :math:`\sigma_r (1 - 2\sqrt3\alpha) \le
  \sigma_z (1 + \sqrt3\alpha) + \sqrt3 k`: a bound :math:`\sigma_r \le A\sigma_z + B` only
  where :math:`2\sqrt3\alpha < 1` (the outer cone of phi < 36.87 deg); above it every
  :math:`\sigma_r \ge 0` at :math:`\sigma_z \ge 0` lies inside the cone (phi = 37 deg:
  :math:`2\sqrt3\alpha = 1.0038`, so a slice may keep :math:`\sigma_r > 0` at
  :math:`\sigma_z = 0`).

An unloading path that reaches a bound follows it (perfect plasticity on the cone) and
the offset becomes :math:`c = \sigma_r - K_e\sigma_z` there: with :math:`K_e > K_L`
(:math:`\nu = 0.32`, :math:`K_e = 0.47`) the ratio falls from :math:`K_L` to the active
bound at :math:`\sigma_z = p_{max} (K_L - K_e)/(a - K_e)` (0.63 :math:`p_{max}`) and
unloads along it to zero. A slice reloaded past :math:`p_{max}` is on the loading curve
again (exact where the unloading stayed elastic: the elastic line returns to the point
where it left the cap; after the cone it rejoins :math:`g` at :math:`p_{max}`, the cap's
transition neglected). :func:`oedometer_unloading` is the closed form of an oedometer
loaded to :math:`p_{max}` and unloaded (tested against the material point driver).
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

__all__ = ["LOADINGS", "LateralRule", "cone_bounds", "lateral_rule", "oedometer_unloading"]

SQRT3 = math.sqrt(3.0)


def cone_bounds(
    alpha: float, k: float = 0.0
) -> tuple[tuple[float, float], tuple[float, float] | None]:
    """((a, b), (A, B) or None) of the cone in confined states (module docstring)."""
    s = SQRT3 * alpha
    active = ((1.0 - s) / (1.0 + 2.0 * s), SQRT3 * k / (1.0 + 2.0 * s))
    den = 1.0 - 2.0 * s
    passive = ((1.0 + s) / den, SQRT3 * k / den) if den > 0 else None
    return active, passive


@dataclass(frozen=True)
class LateralRule:
    """sigma_r of a confined slice from (sigma_z, p_max, c); compression-positive, MPa.

    ``loading_sz``, ``loading_sr``: the virgin oedometric curve g (from 0), extended past
    its last point by its last secant ratio; ``active`` (a, b) and ``passive`` (A, B) the
    cone's bounds (None: no bound).
    """

    K_e: float
    loading_sz: np.ndarray
    loading_sr: np.ndarray
    active: tuple[float, float] | None = None
    passive: tuple[float, float] | None = None
    model: str = ""
    loading_path: str = "wall"  # the virgin curve's point: "wall" (sheared) or "oedometer"

    def loading(self, sz):
        """g(sigma_z): sigma_r on the virgin oedometric curve."""
        sz = np.asarray(sz, dtype=float)
        top = self.loading_sz[-1]
        ratio = self.loading_sr[-1] / top
        return np.where(sz <= top, np.interp(sz, self.loading_sz, self.loading_sr), ratio * sz)

    def K_L(self, sz: float) -> float:
        """The secant loading ratio g(sigma_z) / sigma_z (its first value at 0)."""
        if sz <= 0.0:
            return float(self.loading_sr[1] / self.loading_sz[1])
        return float(self.loading(sz)) / sz

    def clamp(self, sz, sr):
        """sr limited to the cone's bounds at sz."""
        if self.active is not None:
            sr = np.maximum(sr, self.active[0] * sz - self.active[1])
        if self.passive is not None:
            sr = np.minimum(sr, self.passive[0] * sz + self.passive[1])
        return sr

    def sigma_r(self, sz, p_max, c):
        """sigma_r at sigma_z of a slice with state (p_max, c): the loading curve above
        p_max, the elastic line c + K_e sigma_z within the cone below."""
        sz = np.asarray(sz, dtype=float)
        return np.where(sz >= p_max, self.loading(sz), self.clamp(sz, c + self.K_e * sz))

    def sigma_r_scalar(self, sz: float, p_max: float, c: float) -> float:
        """:meth:`sigma_r` of one slice (the slice model's integrator calls it per step)."""
        if sz >= p_max:
            top = self.loading_sz[-1]
            if sz <= top:
                return float(np.interp(sz, self.loading_sz, self.loading_sr))
            return self.loading_sr[-1] / top * sz
        sr = c + self.K_e * sz
        if self.active is not None:
            sr = max(sr, self.active[0] * sz - self.active[1])
        if self.passive is not None:
            sr = min(sr, self.passive[0] * sz + self.passive[1])
        return sr

    def moved_to(self, sz, p_max, c):
        """The state (p_max, c) of slices moved monotonically to sigma_z = ``sz``."""
        sz = np.asarray(sz, dtype=float)
        sr = self.sigma_r(sz, p_max, c)
        return np.maximum(p_max, sz), sr - self.K_e * sz


def oedometer_unloading(rule: LateralRule, p_max: float, sz) -> np.ndarray:
    """Closed form: sigma_r of an oedometer loaded to ``p_max`` and unloaded to ``sz``,
    max(g(p_max) - K_e (p_max - sz), a sz - b), min with the passive bound."""
    sz = np.asarray(sz, dtype=float)
    return rule.clamp(sz, float(rule.loading(p_max)) - rule.K_e * (p_max - sz))


LOADINGS = ("wall", "oedometer")

#: rules built so far, by the material's case section, the wall friction, the loading path
#: and the extent of its curve
_RULES: dict[tuple, LateralRule] = {}


def lateral_rule(
    case, sigma_max: float, loading: str = "wall", increments: int = 80
) -> LateralRule:
    """The rule of the case's material to ``sigma_max`` (MPa, compression): the virgin
    curve g of a material point (``loading``: ``"wall"`` confined and sheared to the
    Coulomb limit tau = mu sigma_r of ``wall.mu``, ``"oedometer"`` confined without shear),
    K_e = nu / (1 - nu), the bounds of its cone."""
    if loading not in LOADINGS:
        from granucol.errors import InputError

        raise InputError(f"must be one of {', '.join(LOADINGS)}, got {loading!r}", field="loading")
    mu = case.wall.mu if loading == "wall" else 0.0
    key = (case.material.model_dump_json(), float(mu), float(sigma_max), int(increments))
    if key not in _RULES:
        _RULES[key] = _build(case, float(mu), float(sigma_max), int(increments), loading)
    return _RULES[key]


def _loading_curve(
    material, mu: float, sigma_max: float, increments: int
) -> tuple[np.ndarray, np.ndarray]:
    """(sigma_z, sigma_r) of a confined point loaded to ``sigma_max`` with the shear
    tau = mu K sigma_z, K its own final ratio sigma_r / sigma_z (a fixed point: each pass
    shrinks the error about 12 times; mu = 0 is the oedometer)."""
    from granucol.constitutive.driver import STRAIN, STRESS, Segment, oedometer, run_path

    point = oedometer(material, sigma_max, increments)
    n = increments + 1
    stress = point.stress[:n]
    K = -stress[-1, 0] / sigma_max
    control = (STRAIN, STRESS, STRAIN, STRESS)
    for _ in range(12 if mu > 0 else 0):
        path = Segment((0.0, -sigma_max, 0.0, mu * K * sigma_max), control, increments)
        stress = run_path(material, [path]).stress
        K, K_old = -stress[-1, 0] / sigma_max, K
        if abs(K - K_old) <= 1e-10 * K:
            break
    sz, sr = -stress[:, 1], -stress[:, 0]
    sz[0], sr[0] = 0.0, 0.0
    return sz, sr


def _build(case, mu: float, sigma_max: float, increments: int, loading: str) -> LateralRule:
    from granucol import constitutive

    material = constitutive.from_case(case)
    nu = float(material.nu)
    sz, sr = _loading_curve(material, mu, sigma_max, increments)
    active = passive = None
    alpha = getattr(material, "alpha", None)
    if alpha is not None:
        active, passive = cone_bounds(float(alpha), float(getattr(material, "k", 0.0)))
    return LateralRule(
        nu / (1.0 - nu), sz, sr, active, passive, getattr(material, "name", ""), loading
    )
