"""``dem triaxial``: the friction angle of the case's grains from a DEM triaxial test.

A periodic cube of ``grains`` grains (the column's diameters, spread and contact law,
:mod:`granucol.dem.triaxial_cell`; no walls, no gravity) is

1. compressed isotropically from a random gas: each box length is servo-controlled until the
   three normal stresses equal the confining stress p0 within ``ISO_TOLERANCE`` and the
   grains are at rest (the kinetic energy below 1e-4 of the mean stress times the volume)
   for three blocks; the isotropic state is measured one block later with the box held;
2. compressed axially (z) at a constant true strain rate, the inertial number
   I = (d eps_a / dt) d sqrt(rho_s / p0) (quasi-static: I <= 1e-3), while the lateral box
   lengths keep sigma_xx = sigma_yy = p0 (a proportional-integral servo per axis).

The stress is the contact virial (compression-positive); sigma_1 = sigma_zz and sigma_3 the
mean of sigma_xx and sigma_yy, each averaged over a window of ``WINDOW`` axial strain; the
mobilized friction angle is phi = asin((sigma_1 - sigma_3) / (sigma_1 + sigma_3)). phi_peak is
its largest value, phi_cs its mean over the last ``CS_SHARE`` of the axial strain (with the
dilatancy rate d eps_v / d eps_a there, 0 at the critical state).

Contact stiffness: the case's ``dem.stiffness``, or ("auto") the column's rule kn =
FORCE_TAIL sigma d / ``dem.target_overlap`` with sigma the peak axial stress the case's
friction angle predicts, p0 (1 + sin phi) / (1 - sin phi). With "auto" the test is
self-similar in p0 (kn / (p0 d), the inertial number and the restitution are fixed), so phi
does not depend on the confining stress. The time step and the solid density are the
column's (:meth:`DemParameters.timestep`, rho_s = gamma / (g phi) at the fill's assumed
packing fraction; rho_s only sets the time scale of the quasi-static test).
"""

from __future__ import annotations

import math
import time
from collections.abc import Callable
from dataclasses import dataclass, field, replace
from typing import Any

import numpy as np

from granucol.dem.engine import GRAVITY
from granucol.dem.packing import PHI_GUESS
from granucol.dem.params import FORCE_TAIL, DemParameters, parameters
from granucol.dem.triaxial_cell import Cell, random_gas, virial_pressure
from granucol.results import Result

#: confining stress (MPa) when none is given: the middle of the reference column's range
#: (support 0.01 MPa, surcharge 0.1 MPa)
CONFINING = 0.05
#: normal stresses within this share of p0 end the isotropic compression
ISO_TOLERANCE = 0.01
#: axial strain over which the stresses are averaged for phi
WINDOW = 0.005
#: share of the axial strain at its end over which phi_cs is averaged
CS_SHARE = 0.2
#: the servo's stiffness estimate: M = MODULUS kn / d (a Hookean packing's constrained
#: modulus is about 0.2-0.4 kn / d)
MODULUS = 0.3
#: proportional and integral times of the servo, in blocks
SERVO_P, SERVO_I = 2.0, 4.0
#: the isotropic compression runs at most this many times the test's strain rate ...
PREP_SPEEDUP = 4.0
#: ... once the solid fraction passes GAS_END or a stress is felt; before, the gas is
#: compressed by GAS_STRAIN per block; below APPROACH p0 the sample is compressed at that
#: largest rate
GAS_END, GAS_STRAIN, APPROACH = 0.45, 0.01, 0.1


@dataclass(frozen=True)
class TriaxialSettings:
    grains: int = 500
    confining: float = CONFINING  # MPa
    inertial: float = 1e-3
    max_strain: float = 0.25
    preparation_friction: float | None = None  # None: the test's particle friction
    block: int = 200  # steps per servo update


def triaxial_parameters(case, confining: float, friction: float | None = None) -> DemParameters:
    """The column's parameters of ``case`` for a triaxial test at ``confining`` (MPa); the
    particle friction is ``friction`` or the case's."""
    if friction is not None:
        case = case.with_overrides({"dem.particle_friction": float(friction)})
    base = parameters(case, "janssen")
    sin = math.sin(case.material.phi_rad)
    peak = confining * (1.0 + sin) / (1.0 - sin)
    if case.dem.stiffness == "auto":
        stiffness, rule = FORCE_TAIL * peak * case.dem.diameter / case.dem.target_overlap, "auto"
    else:
        stiffness, rule = base.stiffness, "case"
    return replace(base, stiffness=stiffness, stiffness_rule=rule, expected_stress=peak)


def solid_density(p: DemParameters) -> float:
    """kg/m^3: the bulk unit weight at the fill's assumed packing fraction."""
    return p.unit_weight * 1e9 / GRAVITY / PHI_GUESS


def strain_rate(p: DemParameters, settings: TriaxialSettings) -> float:
    """Axial true strain rate (1/s) of the inertial number: I / (d sqrt(rho_s / p0))."""
    return settings.inertial / (
        p.diameter * 1e-3 * math.sqrt(solid_density(p) / (settings.confining * 1e6))
    )


@dataclass
class Servo:
    """Box length velocities that hold chosen normal stresses at p0 (per axis, PI)."""

    cell: Cell
    p0: float
    cap: float  # largest |strain rate| (1/s)
    integral: np.ndarray = field(default_factory=lambda: np.zeros(3))

    @property
    def gain(self) -> float:
        """Strain rate (1/s) per unit relative stress error."""
        modulus = MODULUS * self.cell.p.stiffness / self.cell.p.diameter  # MPa
        return self.p0 / modulus / (SERVO_P * self.cell.block * self.cell.dt)

    def rates(self, stress: np.ndarray, axes: np.ndarray, integral: bool) -> np.ndarray:
        """Strain rates (1/s, + extension) of the ``axes`` from the normal ``stress``."""
        error = (stress[:3] - self.p0) / self.p0
        if integral:
            self.integral += np.where(axes, error, 0.0) / SERVO_I
        rate = self.gain * (error + (self.integral if integral else 0.0))
        return np.where(axes, np.clip(rate, -self.cap, self.cap), 0.0)


def compress(
    cell: Cell,
    p0: float,
    cap: float,
    max_blocks: int = 5000,
    on_block: Callable[[dict], None] | None = None,
) -> dict[str, Any]:
    """Isotropic compression from the gas to the confining stress p0 (MPa) at rest."""
    servo = Servo(cell, p0, cap)
    all_axes = np.ones(3, dtype=bool)
    stress, held = np.zeros(6), 0
    for block in range(max_blocks):
        mean = stress[:3].mean()
        rates = servo.rates(stress, all_axes, integral=False)
        if cell.solid_fraction < GAS_END and mean < 1e-3 * p0:
            rates[:] = -GAS_STRAIN / (cell.block * cell.dt)
        elif mean < APPROACH * p0:
            rates[:] = -cap
        cell.run(rates * cell.lengths)
        stress = cell.stress()
        ok = (np.abs(stress[:3] / p0 - 1.0) < ISO_TOLERANCE).all()
        at_rest = cell.kinetic_ratio() < 1e-4
        held = held + 1 if ok and at_rest else 0
        if on_block is not None:
            on_block(
                {
                    "stage": "isotropic",
                    "block": block,
                    "p": float(stress[:3].mean()),
                    "solid_fraction": cell.solid_fraction,
                }
            )
        if held >= 3:
            break
    else:
        raise RuntimeError(f"isotropic compression did not reach {p0:g} MPa at rest")
    cell.run(np.zeros(3))  # one block at rest: the state measured
    stress = cell.stress()
    mean = float(stress[:3].mean())
    deviator = stress[:3] - mean
    return {
        "p": mean,
        "stress": stress.tolist(),
        "p_geometry": virial_pressure(cell),
        "deviator": float(np.sqrt(1.5 * (deviator**2).sum() + 3.0 * (stress[3:] ** 2).sum())),
        "solid_fraction": cell.solid_fraction,
        "coordination_number": cell.coordination(),
        "side": float(cell.lengths.mean()),
        "steps": cell.session.steps,
    }


def friction_angle(s1: np.ndarray, s3: np.ndarray) -> np.ndarray:
    """Mobilized friction angle (deg) from the principal stresses (compression-positive)."""
    return np.degrees(np.arcsin(np.clip((s1 - s3) / (s1 + s3), -1.0, 1.0)))


def shear(
    cell: Cell,
    p0: float,
    rate: float,
    max_strain: float,
    on_block: Callable[[dict], None] | None = None,
) -> dict[str, np.ndarray]:
    """Axial compression at the true strain rate ``rate`` (1/s) with sigma_xx = sigma_yy =
    p0: per block the axial and volumetric strain (compression-positive) and the stresses."""
    servo = Servo(cell, p0, cap=10.0 * rate)
    lateral = np.array([True, True, False])
    servo.integral[:2] = 0.25 * rate / servo.gain  # feed-forward: lateral strain 1/4 of axial
    z0, v0 = cell.lengths[2], cell.volume
    stress = np.concatenate([np.full(3, p0), np.zeros(3)])
    rows: list[list[float]] = []
    strain = 0.0
    while strain < max_strain:
        rates = servo.rates(stress, lateral, integral=True)
        rates[2] = -rate
        cell.run(rates * cell.lengths)
        stress = cell.stress()
        strain = math.log(z0 / cell.lengths[2])
        rows.append([strain, -math.log(cell.volume / v0), *stress[:3], cell.kinetic_ratio()])
        if on_block is not None:
            s3 = 0.5 * (stress[0] + stress[1])
            on_block(
                {"stage": "axial", "strain": strain, "phi": float(friction_angle(stress[2], s3))}
            )
    a = np.array(rows)
    return {
        "axial_strain": a[:, 0],
        "volumetric_strain": a[:, 1],
        "sigma_xx": a[:, 2],
        "sigma_yy": a[:, 3],
        "sigma_zz": a[:, 4],
        "kinetic_ratio": a[:, 5],
    }


def _windowed(values: np.ndarray, width: int) -> np.ndarray:
    """Moving mean over ``width`` blocks (shorter at the start)."""
    c = np.cumsum(np.insert(values, 0, 0.0))
    n = np.arange(1, len(values) + 1)
    lo = np.maximum(n - width, 0)
    return (c[n] - c[lo]) / (n - lo)


@dataclass
class TriaxialTest(Result):
    """A DEM triaxial test; ``to_dict()`` is the JSON of ``granucol dem triaxial``."""

    params: DemParameters
    settings: TriaxialSettings
    isotropic: dict[str, Any]
    curve: dict[str, np.ndarray]
    strain_rate: float  # 1/s
    timestep: float  # s
    solid_density: float  # kg/m^3
    seconds: float = 0.0

    @property
    def window(self) -> int:
        blocks = WINDOW / (self.strain_rate * self.settings.block * self.timestep)
        return max(1, round(blocks))

    @property
    def sigma_1(self) -> np.ndarray:
        return _windowed(self.curve["sigma_zz"], self.window)

    @property
    def sigma_3(self) -> np.ndarray:
        return _windowed(0.5 * (self.curve["sigma_xx"] + self.curve["sigma_yy"]), self.window)

    @property
    def phi(self) -> np.ndarray:
        """Mobilized friction angle (deg) per block, over the strain window."""
        return friction_angle(self.sigma_1, self.sigma_3)

    @property
    def phi_peak(self) -> float:
        return float(self.phi.max())

    @property
    def critical(self) -> np.ndarray:
        strain = self.curve["axial_strain"]
        return strain >= (1.0 - CS_SHARE) * strain[-1]

    @property
    def phi_cs(self) -> float:
        return float(self.phi[self.critical].mean())

    @property
    def dilatancy_cs(self) -> float:
        """d eps_v / d eps_a over the phi_cs range (negative: dilating)."""
        c = self.critical
        return float(
            np.polyfit(self.curve["axial_strain"][c], self.curve["volumetric_strain"][c], 1)[0]
        )

    @property
    def inertial_number(self) -> float:
        return float(
            self.strain_rate
            * self.params.diameter
            * 1e-3
            * math.sqrt(self.solid_density / (self.settings.confining * 1e6))
        )

    def lateral_error(self) -> float:
        """Largest |sigma_3 / p0 - 1| after the first strain window."""
        late = self.curve["axial_strain"] > WINDOW
        return float(np.abs(self.sigma_3[late] / self.settings.confining - 1.0).max())

    def to_dict(self) -> dict[str, Any]:
        s, p, iso = self.settings, self.params, self.isotropic
        phi = self.phi
        peak = int(np.argmax(phi))
        return {
            "phi_peak": self.phi_peak,
            "phi_cs": self.phi_cs,
            "strain_at_peak": float(self.curve["axial_strain"][peak]),
            # a peak, then softening; False: phi still rises into the phi_cs range (a loose
            # sample: phi_peak is the largest angle reached, the critical state from below)
            "peak_reached": not bool(self.critical[peak]),
            "dilatancy_cs": self.dilatancy_cs,
            "particle_friction": p.particle_friction,
            "rolling_friction": p.rolling_friction,
            "preparation_friction": (
                p.particle_friction if s.preparation_friction is None else s.preparation_friction
            ),
            "grains": s.grains,
            "side": iso["side"],
            "side_over_d": iso["side"] / p.diameter,
            "diameter": p.diameter,
            "spread": p.spread,
            "confining": s.confining,
            "inertial_number": self.inertial_number,
            "strain_rate": self.strain_rate,
            "max_strain": s.max_strain,
            "stiffness": p.stiffness,
            "stiffness_rule": p.stiffness_rule,
            "restitution": p.restitution,
            "timestep": self.timestep,
            "seed": p.seed,
            "isotropic": dict(iso),
            "lateral_stress_error": self.lateral_error(),
            "kinetic_ratio": float(self.curve["kinetic_ratio"].max()),
            "seconds": self.seconds,
            "curve": {
                "axial_strain": self.curve["axial_strain"].tolist(),
                "volumetric_strain": self.curve["volumetric_strain"].tolist(),
                "sigma_1": self.sigma_1.tolist(),
                "sigma_3": self.sigma_3.tolist(),
                "phi": phi.tolist(),
            },
            "units": {
                "phi_peak": "deg",
                "phi_cs": "deg",
                "side": "mm",
                "diameter": "mm",
                "confining": "MPa",
                "strain_rate": "1/s",
                "stiffness": "N/mm",
                "timestep": "s",
                "sigma_1": "MPa",
                "sigma_3": "MPa",
                "strain": "compression-positive (true strain)",
            },
        }


def triaxial_test(
    p: DemParameters, settings: TriaxialSettings, on_block: Callable[[dict], None] | None = None
) -> TriaxialTest:
    """Prepare the sample (seed ``p.seed``), compress it isotropically with the preparation
    friction and shear it with ``p.particle_friction``."""
    start = time.perf_counter()
    rng = np.random.default_rng(p.seed)
    x, d, side = random_gas(p, settings.grains, rng)
    rho = solid_density(p)
    prep = (
        p.particle_friction
        if settings.preparation_friction is None
        else settings.preparation_friction
    )
    with Cell(p, x, d, side, rho, prep, block=settings.block) as cell:
        rate = strain_rate(p, settings)
        iso = compress(cell, settings.confining, PREP_SPEEDUP * rate, on_block=on_block)
        cell.set_friction(p.particle_friction)
        curve = shear(cell, settings.confining, rate, settings.max_strain, on_block)
        dt = cell.dt
    return TriaxialTest(p, settings, iso, curve, rate, dt, rho, seconds=time.perf_counter() - start)


def triaxial_case(
    case,
    settings: TriaxialSettings | None = None,
    friction: float | None = None,
    on_block: Callable[[dict], None] | None = None,
) -> TriaxialTest:
    """The triaxial test of ``case``'s grains (``friction``: the particle friction, default
    the case's)."""
    from granucol.dem.engine import load_lammps

    settings = settings or TriaxialSettings()
    load_lammps()
    return triaxial_test(
        triaxial_parameters(case, settings.confining, friction), settings, on_block
    )
