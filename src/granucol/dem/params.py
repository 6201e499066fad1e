"""DEM inputs from a case: grains, contacts, the unit weight used and the time step.

Internal units (mm, N, MPa, s) as everywhere in granucol; :mod:`granucol.dem.engine`
converts to SI at the engine's boundary.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

from granucol import janssen
from granucol.units import STANDARD_GRAVITY_MM_S2

#: the thesis's measured bulk unit weight of the alumina granulate, 0.69 g/cm^3 (N/mm^3)
THESIS_UNIT_WEIGHT = 0.69e-6 * STANDARD_GRAVITY_MM_S2 * 1e-3  # kg/mm^3 * mm/s^2 -> N/mm^3
THESIS_UNIT_WEIGHT_NOTE = "thesis measured bulk unit weight 0.69 g/cm^3 (the case is weightless)"
#: largest contact force over the mean one in a packing (the exponential tail of force chains)
FORCE_TAIL = 3.0
#: collision time / time step
STEPS_PER_COLLISION = 25.0


@dataclass(frozen=True)
class DemParameters:
    """Everything a DEM run needs, in mm, N, MPa, s."""

    radius: float
    length: float
    diameter: float
    spread: float
    particle_friction: float
    wall_friction: float
    restitution: float
    stiffness: float  # normal contact stiffness (N/mm)
    stiffness_rule: str  # "case" or "auto"
    expected_stress: float  # MPa, what an "auto" stiffness was sized for
    unit_weight: float  # bulk unit weight used (N/mm^3)
    unit_weight_source: str
    seed: int
    K: float  # the case's lateral stress ratio (for the closed-form comparison)
    rolling_friction: float = 0.0  # grain-grain rolling resistance (0: none)

    @property
    def area(self) -> float:
        return math.pi * self.radius**2

    @property
    def d_max(self) -> float:
        return self.diameter * (1.0 + self.spread)

    @property
    def d_min(self) -> float:
        return self.diameter * (1.0 - self.spread)

    @property
    def mean_grain_volume(self) -> float:
        """E[pi d^3 / 6] for d uniform in d0 (1 +- spread)."""
        return math.pi / 6.0 * self.diameter**3 * (1.0 + self.spread**2)

    @property
    def tangential_stiffness(self) -> float:
        return 2.0 / 7.0 * self.stiffness

    @property
    def mu_K_assumed(self) -> float:
        return self.wall_friction * self.K

    def timestep(self, solid_density: float) -> float:
        """dt (s) = collision time of the lightest pair / 25; density in kg/m^3."""
        mass_kg = solid_density * math.pi / 6.0 * (self.d_min * 1e-3) ** 3
        kn_si = self.stiffness * 1e3  # N/mm -> N/m
        collision = math.pi * math.sqrt(0.5 * mass_kg / kn_si)
        return collision / STEPS_PER_COLLISION


def unit_weight_used(case) -> tuple[float, str]:
    if case.material.unit_weight > 0:
        return case.material.unit_weight, "material.unit_weight"
    return THESIS_UNIT_WEIGHT, THESIS_UNIT_WEIGHT_NOTE


def expected_stress(case, mode: str) -> float:
    """The largest axial stress (MPa) a test is expected to reach: the continuum estimate
    times 2 (Janssen test) or 4 (mobilization: grains jam harder, the thesis measured 3-5
    times the models)."""
    gamma, _ = unit_weight_used(case)
    K = _k(case)
    mu, R, L = case.wall.mu, case.column.radius, case.column.length
    if mode == "mobilize":
        top = max(_top_stress(case), case.history.preload)
        sigma = 2.0 * janssen.mobilization_stress(top, gamma, K, mu, R, L, "up")
    else:
        sigma = float(janssen.sigma_z(L, 0.0, gamma, K, mu, R))
    return 2.0 * max(sigma, gamma * 10.0 * case.dem.diameter)


def _top_stress(case) -> float:
    support = case.loading.support if case.history.bottom == "support" else 0.0
    return support + (1.0 - case.history.release) * case.history.preload


def test_top_stress(case) -> float:
    """Top (dead) load stress during the push: the support if kept, plus the unreleased preload."""
    return _top_stress(case)


def _k(case) -> float:
    from granucol.janssen.column import case_k

    return case_k(case)


def particle_friction(case) -> float:
    """``dem.particle_friction``, or ("calibrated") the particle friction whose DEM triaxial
    test gives the case's ``material.phi`` (granucol.dem.triaxial_stored; exit 2 where
    no stored calibration holds for the case)."""
    value = case.dem.particle_friction
    if value == "calibrated":
        from granucol.dem.triaxial_stored import stored_friction

        return stored_friction(case)
    return float(value)


def parameters(case, mode: str = "janssen") -> DemParameters:
    """DEM parameters of ``case`` for a test ``mode`` ("fill", "janssen", "mobilize")."""
    gamma, source = unit_weight_used(case)
    dem = case.dem
    sigma = expected_stress(case, mode)
    if dem.stiffness == "auto":
        # the largest contact force ~ FORCE_TAIL sigma d^2 must squeeze a contact by at most
        # target_overlap d: kn = FORCE_TAIL sigma d / target_overlap
        stiffness = FORCE_TAIL * sigma * dem.diameter / dem.target_overlap
        rule = "auto"
    else:
        stiffness = float(dem.stiffness)
        rule = "case"
    return DemParameters(
        radius=case.column.radius, length=case.column.length, diameter=dem.diameter,
        spread=dem.spread, particle_friction=particle_friction(case),
        wall_friction=case.wall.mu,
        restitution=dem.restitution, stiffness=stiffness, stiffness_rule=rule,
        expected_stress=sigma, unit_weight=gamma, unit_weight_source=source, seed=dem.seed,
        K=_k(case), rolling_friction=dem.rolling_friction,
    )
