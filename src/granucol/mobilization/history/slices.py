r"""The 1-D slice model of a load history with the locked-in lateral stress of the cap.

Janssen's slice equilibrium (compression-positive, z the depth below the top, the wall
shear :math:`\tau` on the column positive upwards, the thesis's eq 2.19 with the weight)

.. math:: \frac{d\sigma_z}{dz} = \gamma - \frac{2}{R}\,\tau,

with :math:`\sigma_r` no longer :math:`K\sigma_z` but the confined slice's rule of
:mod:`.locked_in` (virgin loading on the material's oedometric curve, elastic unloading with
:math:`K_e = \nu/(1-\nu)`, the cone's bounds), and the wall friction rigid-plastic with
hysteresis as in :mod:`.janssen`: a zone that moves is at the Coulomb limit
:math:`\tau = \pm\mu\sigma_r` against its motion, the rest keeps the stresses and shear it
had. Each stage changes the stress at one end and integrates the equation from there into
the column until its profile meets the profile before the stage (below it nothing moves):

1. ``fill`` (weight) and ``preload`` p: the whole column moves down, virgin loading;
2. ``release`` to :math:`p' = (1 - \text{release})\,p`: an upper zone moves up
   (:math:`\tau = -\mu\sigma_r`) and unloads, to the depth :math:`z^*` where it meets the
   loaded profile;
3. the far end: ``free`` takes the bottom stress to zero, a lower zone moves down
   (:math:`\tau = +\mu\sigma_r`) and unloads up to :math:`z_{free}`; ``support``
   (down: top held by the platen) sets it to ``loading.support``; up: the top stress set to
   ``loading.support``;
4. ``push``: at the onset of rigid sliding the friction is at the limit against the push
   everywhere; integrated from the far end, the loaded-end stress is ``sigma_load``.

**Held.** With a free bottom the lower zone's profile starts at :math:`\sigma_z(L) = 0`.
Janssen's :math:`\sigma_r = K\sigma_z` makes the friction vanish there and the zone spreads
to the top (not held). With a locked-in :math:`c > 0` the friction at :math:`\sigma_z = 0`
is :math:`\mu c`: the profile rises from the free end and meets the profile above it; the
column is held, and its push is the integral of the equation from :math:`\sigma_z(L) = 0`.
It is not held where the zone reaches the top below the stress left there, or where the
profile would need tension (weight not carried). A column whose push is zero slides at
zero force (nothing locked in, nothing on it).

The profiles are integrated on ``points`` nodes with Heun's method (error
:math:`O(h^2)`: 2001 nodes, :math:`h/\lambda \approx 10^{-3}`, agree with 8001 to
1e-6).
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from typing import Any

import numpy as np

from granucol.mobilization.history.locked_in import LateralRule, lateral_rule
from granucol.results import Result

__all__ = ["SliceHistory", "SliceStage", "slice_history"]


@dataclass
class _Column:
    """The state of the slices: sigma_z, the rule's (p_max, c) and the wall shear."""

    z: np.ndarray
    sz: np.ndarray
    p_max: np.ndarray
    c: np.ndarray
    tau: np.ndarray

    def copy(self) -> _Column:
        return _Column(self.z, self.sz.copy(), self.p_max.copy(), self.c.copy(), self.tau.copy())


@dataclass(frozen=True)
class SliceStage:
    """One stage of the slice model (MPa, N, mm; wall friction on the column + upwards)."""

    stage: str
    top_stress: float
    bottom_stress: float
    wall_normal_force: float
    wall_friction_force: float
    zone: tuple[float, float]  # the depths that moved (mm)
    held: bool = True

    def to_dict(self) -> dict[str, Any]:
        return {
            "stage": self.stage,
            "top_stress": self.top_stress,
            "bottom_stress": self.bottom_stress,
            "wall_normal_force": self.wall_normal_force,
            "wall_friction_force": self.wall_friction_force,
            "zone": list(self.zone),
            "held": self.held,
        }


class _Model:
    """Integrates the stages of one case (module docstring)."""

    def __init__(self, case, rule: LateralRule, points: int):
        self.rule, self.mu, self.R = rule, case.wall.mu, case.column.radius
        self.gamma, self.L = case.material.unit_weight, case.column.length
        z = np.linspace(0.0, self.L, points)
        zero = np.zeros(points)
        self.col = _Column(z, zero.copy(), zero.copy(), zero.copy(), zero.copy())

    def sigma_r(self, col: _Column | None = None) -> np.ndarray:
        col = col or self.col
        return self.rule.sigma_r(col.sz, col.p_max, col.c)

    def _slope(self, i: int, s: float, down: int, col: _Column) -> float:
        sr = self.rule.sigma_r_scalar(s, col.p_max[i], col.c[i])
        return self.gamma - 2.0 / self.R * down * self.mu * sr

    def integrate(
        self, end: str, value: float, down: int, stop: bool
    ) -> tuple[np.ndarray, int, float | None, bool]:
        """The profile from ``end`` (stress ``value``), moving down (``down`` = +1) or up.

        Returns the new profile (the old one past the meeting point), the number of nodes
        that moved, the meeting depth (None: the whole column moved) and whether it needed
        tension (sigma_z < 0).
        """
        col = self.col
        z, old = col.z, col.sz
        n = len(z)
        order = range(n) if end == "top" else range(n - 1, -1, -1)
        order = list(order)
        sign = 1.0 if value < old[order[0]] else -1.0  # unloading: meets where new >= old
        new = old.copy()
        new[order[0]] = s = value
        moved = 1
        scale = max(float(np.max(np.abs(old))), abs(value), 1e-300)
        for a, b in zip(order[:-1], order[1:], strict=True):
            h = z[b] - z[a]
            k1 = self._slope(a, s, down, col)
            k2 = self._slope(b, s + h * k1, down, col)
            s_next = s + 0.5 * h * (k1 + k2)
            if stop and sign * (s_next - old[b]) >= 0.0:
                gap_a, gap_b = s - old[a], s_next - old[b]
                w = gap_a / (gap_a - gap_b) if gap_a != gap_b else 1.0
                return new, moved, float(z[a] + w * h), False
            if s_next < -1e-9 * scale:
                return new, moved, None, True
            new[b] = s = s_next
            moved += 1
        return new, moved, None, False

    def apply(
        self, name: str, end: str, value: float, down: int, stop: bool = True
    ) -> tuple[SliceStage, float | None, bool]:
        """Run a stage: the zone from ``end`` moves; returns it, the meeting depth, tension."""
        col = self.col
        new, moved, meet, tension = self.integrate(end, value, down, stop)
        idx = np.arange(moved) if end == "top" else np.arange(len(col.z) - moved, len(col.z))
        sr = self.rule.sigma_r(new[idx], col.p_max[idx], col.c[idx])
        col.p_max[idx], col.c[idx] = self.rule.moved_to(new[idx], col.p_max[idx], col.c[idx])
        col.sz[idx] = new[idx]
        col.tau[idx] = down * self.mu * sr
        zone = (
            (0.0, float(col.z[moved - 1]))
            if end == "top"
            else (float(col.z[len(col.z) - moved]), self.L)
        )
        return self.record(name, zone, held=not tension), meet, tension

    def record(self, name: str, zone: tuple[float, float], held: bool = True) -> SliceStage:
        col, R = self.col, self.R
        normal = 2.0 * math.pi * R * float(np.trapezoid(self.sigma_r(), col.z))
        friction = 2.0 * math.pi * R * float(np.trapezoid(col.tau, col.z))
        return SliceStage(name, float(col.sz[0]), float(col.sz[-1]), normal, friction, zone, held)


@dataclass(frozen=True)
class SliceHistory(Result):
    """The slice model's history and push (MPa, N, mm; compression-positive).

    ``profiles[stage]``: ``sigma_z``, ``sigma_r``, ``tau`` along ``z`` at the end of each
    stage (``push``: at the onset of sliding). ``to_dict()`` keeps them as numpy arrays.
    """

    z: np.ndarray
    stages: list[SliceStage]
    profiles: dict[str, dict[str, np.ndarray]]
    held: bool
    slides_at_zero_force: bool
    sigma_load: float  # the push needed (0 when not held)
    radius: float
    bottom: str
    direction: str
    K_L: float  # the virgin loading ratio g(p) / p at the largest stress of the history
    K_e: float
    active_ratio: float | None
    passive_ratio: float | None  # None: the cone bounds sigma_r / sigma_z on no side above
    locked_in_ratio: float  # sigma_r / p_max left at sigma_z = 0 after unloading from p_max
    z_release: float | None  # depth reached by the release (None: the whole column)
    z_free: float | None  # top of the zone the far-end stage moved (None: the whole column)
    locked_in_wall_normal_force: float  # after the release (N)
    note: str
    material: str = ""
    loading: str = "wall"  # the rule's virgin curve (locked_in.LOADINGS)
    points: int = field(default=0)

    @property
    def area(self) -> float:
        return math.pi * self.radius**2

    @property
    def force(self) -> float:
        return self.sigma_load * self.area

    def to_dict(self) -> dict[str, Any]:
        return {
            "method": "slices",
            "loading": self.loading,
            "sigma_load": self.sigma_load,
            "force": self.force,
            "held": self.held,
            "slides_at_zero_force": self.slides_at_zero_force,
            "bottom": self.bottom,
            "direction": self.direction,
            "material": self.material,
            "K_L": self.K_L,
            "K_e": self.K_e,
            "active_ratio": self.active_ratio,
            "passive_ratio": self.passive_ratio,
            "locked_in_ratio": self.locked_in_ratio,
            "z_release": self.z_release,
            "z_free": self.z_free,
            "locked_in_wall_normal_force": self.locked_in_wall_normal_force,
            "stages": [s.to_dict() for s in self.stages],
            "note": self.note,
            "z": self.z,
            "profiles": self.profiles,
            "points": self.points,
        }


def _largest_stress(case) -> float:
    """A stress the virgin oedometric curve must reach (beyond it: its last secant ratio)."""
    c = case
    return 2.0 * max(
        c.history.preload + c.material.unit_weight * c.column.length, c.loading.support, 1e-3
    )


def slice_history(
    case, points: int = 2001, loading: str = "wall", rule: LateralRule | None = None
) -> SliceHistory:
    """The slice model of the case's history (module docstring), with the rule of its
    material (:func:`~granucol.mobilization.history.locked_in.lateral_rule`, ``loading``
    its virgin curve: ``"wall"`` or ``"oedometer"``) unless ``rule`` is given."""
    rule = rule or lateral_rule(case, _largest_stress(case), loading)
    m = _Model(case, rule, points)
    h, direction = case.history, case.loading.direction
    p, p_rel = h.preload, (1.0 - h.release) * h.preload
    stages, profiles = [], {}

    def keep(stage: SliceStage) -> None:
        stages.append(stage)
        profiles[stage.stage] = {
            "sigma_z": m.col.sz.copy(),
            "sigma_r": m.sigma_r(),
            "tau": m.col.tau.copy(),
        }

    if m.gamma > 0:
        keep(m.apply("fill", "top", 0.0, +1, stop=False)[0])
    if p > 0:
        keep(m.apply("preload", "top", p, +1)[0])
    z_release = None
    locked = stages[-1].wall_normal_force if stages else 0.0
    if p > 0 and p_rel < p:
        stage, z_release, _ = m.apply("release", "top", p_rel, -1)
        keep(stage)
        locked = stage.wall_normal_force
    top_now = p_rel if p > 0 else 0.0
    held, z_free, far = _far_end(m, case, top_now, keep)
    sigma_load, slides = 0.0, False
    if held:
        sigma_load = _push(m, case, far, keep)
        scale = max(p, case.loading.support, m.gamma * m.L, 1e-300)
        slides = case.history.bottom == "free" and sigma_load <= 1e-9 * scale
        held = not slides
        sigma_load = sigma_load if held else 0.0
    s_ref = max(p, case.loading.support, m.gamma * m.L, 1e-6)
    K_L = rule.K_L(s_ref)
    passive = rule.passive[0] if rule.passive is not None else None
    active = rule.active[0] if rule.active is not None else None
    locked_ratio = float(rule.clamp(0.0, rule.loading(s_ref) - rule.K_e * s_ref)) / s_ref
    return SliceHistory(
        z=m.col.z,
        stages=stages,
        profiles=profiles,
        held=held,
        slides_at_zero_force=slides,
        sigma_load=sigma_load,
        radius=m.R,
        bottom=h.bottom,
        direction=direction,
        K_L=K_L,
        K_e=rule.K_e,
        active_ratio=active,
        passive_ratio=passive,
        locked_in_ratio=locked_ratio,
        z_release=z_release,
        z_free=z_free,
        locked_in_wall_normal_force=locked,
        note=_note(held, slides, h.bottom),
        material=rule.model,
        loading=rule.loading_path,
        points=points,
    )


def _far_end(m: _Model, case, top_now: float, keep) -> tuple[bool, float | None, float]:
    """The far end set for the test; returns (held, z_free, the far end's stress)."""
    col = m.col
    if case.history.bottom == "free":
        if col.sz[-1] == 0.0:  # nothing on the bottom: taking it away changes nothing
            keep(m.record("free", (m.L, m.L)))
            return True, m.L, 0.0
        stage, meet, tension = m.apply("free", "bottom", 0.0, +1)
        reached_top = meet is None
        held = not tension and not (reached_top and col.sz[0] < top_now * (1 - 1e-9))
        keep(SliceStage(**{**stage.__dict__, "held": held}))
        return held, meet, 0.0
    s = case.loading.support
    if case.loading.direction == "down":  # the top held by the platen
        if col.sz[-1] != s:
            down = +1 if s < col.sz[-1] else -1
            stage, meet, _ = m.apply("support", "bottom", s, down)
            keep(stage)
            return True, meet, s
        keep(m.record("support", (m.L, m.L)))
        return True, m.L, s
    down = +1 if s > col.sz[0] else -1  # up: the top stress set to the weight on top
    stage, meet, _ = m.apply("support", "top", s, down)
    keep(stage)
    return True, meet, s


def _push(m: _Model, case, far: float, keep) -> float:
    """The loaded-end stress at the onset of rigid sliding."""
    if case.loading.direction == "down":  # the column moves down: tau = +mu sigma_r
        keep(m.apply("push", "bottom", far, +1, stop=False)[0])
        return float(m.col.sz[0])
    top = far if case.history.bottom == "support" else float(m.col.sz[0])
    keep(m.apply("push", "top", top, -1, stop=False)[0])
    return float(m.col.sz[-1])


def _note(held: bool, slides: bool, bottom: str) -> str:
    if slides:
        return "slides at zero force: nothing locked in against the wall and nothing on the column"
    if not held:
        return (
            "not held: the zone unloaded from the free end reaches the top below the "
            "stress left there (or needs tension)"
        )
    if bottom == "free":
        return (
            "held by the radial stress locked in against the wall: the push integrates "
            "the slice equation from sigma_z = 0 at the free end"
        )
    return "support on the far end: the push integrates the slice equation from it"
