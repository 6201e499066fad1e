"""The result of a DEM push (:class:`MobilizeTest`): the curve, F_mob and what the wall saw.

F_mob is read where the force has stopped rising (:mod:`granucol.dem.plateau`); the onset of
continuous sliding is kept for the wall stress there and as ``force_onset``. The wall's
radial stress profile (:mod:`granucol.dem.profiles`) is stored for three states: before the
push (the column at rest after its history), at the onset of sliding and at F_mob;
``wall_radial_stress_rise`` is the mean radial stress at the onset over the one before.

A column run reduced from the case's (:func:`granucol.dem.reduced_case`) is another tube:
its force is reported as ``reduced_column_force``, ``force`` is null, and only the stress
``sigma_load`` is carried over to the case, on the stated assumption that the stress of a
column at equal L/R (the Janssen exponent 2 mu K L / R kept) is the same.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from typing import Any

import numpy as np

from granucol.dem.column import Packing, Sample
from granucol.dem.params import DemParameters
from granucol.dem.plateau import PLATEAU_RISE, PLATEAU_TRAVEL, mobilized
from granucol.dem.profiles import Profile, stress_rise
from granucol.results import Result

#: what a reduced column's sigma_load assumes of the case's
REDUCED_ASSUMPTION = (
    "sigma_load of the reduced column taken as the case's: the same L/R keeps the Janssen "
    "exponent 2 mu K L / R, the grains, the friction and the stresses; not kept: R/d and the "
    "weight term gamma R / (2 mu K), which the reduced column has R_reduced / R times of"
)


@dataclass
class MobilizeTest(Result):
    """The push on grains; ``to_dict()`` is the JSON of ``granucol dem mobilize`` (without
    ``resumed`` and the half-speed check, which belong to the command)."""

    params: DemParameters
    packing: Packing
    speed: float  # mm/s
    top_force: float  # N, the far end's constant load (top weight for up, support for down)
    displacement: np.ndarray  # mm
    piston: np.ndarray  # N
    wall: np.ndarray  # N (friction on the grains, + against the push)
    top: np.ndarray  # N (the far-end load on the grains, + against the push)
    slip: np.ndarray  # mm, the far end of the column relative to the tube
    samples: list[Sample]
    onset: int | None
    steps: int
    timestep: float
    history: list[dict] = field(default_factory=list)
    direction: str = "up"
    held: bool = True  # False: the column slid out when its bottom was taken away
    seconds: float = math.nan  # wall time of the push (the fill not included)
    #: what was scaled down to run this column (granucol.dem.reduced_case), None: nothing
    reduction: dict[str, Any] | None = None
    #: the wall's profiles: "before" the push, at the "onset" of sliding, at F_mob ("mobilized")
    profiles: dict[str, Profile] = field(default_factory=dict)
    #: N, the grains' outward force on the tube at every output (the profile's sum)
    wall_normal: np.ndarray = field(default_factory=lambda: np.zeros(0))
    plateau_travel: float = math.nan  # mm (nan: PLATEAU_TRAVEL grain diameters)
    plateau_rise: float = PLATEAU_RISE

    # ------------------------------------------------------------ F_mob
    @property
    def travel(self) -> float:
        """mm of push over which the force must not rise (the F_mob rule)."""
        if math.isfinite(self.plateau_travel):
            return self.plateau_travel
        return PLATEAU_TRAVEL * self.params.diameter

    @property
    def mobilized(self) -> tuple[int, bool]:
        """(output of F_mob, whether the force stopped rising within the push)."""
        return mobilized(self.displacement, self.piston, self.travel, self.plateau_rise)

    @property
    def force(self) -> float:
        """F_mob (N): where the force has stopped rising; 0 for a column not held."""
        if not self.held:
            return 0.0
        if not len(self.piston):
            return math.nan
        return float(self.piston[self.mobilized[0]])

    @property
    def force_onset(self) -> float:
        """The piston force at the onset of continuous sliding (N)."""
        if not self.held:
            return 0.0
        return float(self.piston[self.onset]) if self.onset is not None else math.nan

    @property
    def sigma_load(self) -> float:
        return self.force / self.params.area

    @property
    def band(self) -> tuple[float, float]:
        if self.onset is None or self.onset + 1 >= len(self.piston):
            return (math.nan, math.nan)
        after = self.piston[self.onset :]
        return (float(np.percentile(after, 5)), float(np.percentile(after, 95)))

    # ------------------------------------------------------------ checks
    @property
    def max_overlap(self) -> float:
        return max(s.max_overlap for s in self.samples)

    @property
    def weight(self) -> float:
        return self.samples[-1].weight

    @property
    def weight_term(self) -> float:
        """The weight as the piston sees it: against an upward push, with a downward one."""
        return self.weight if self.direction == "up" else -self.weight

    def inertial_number(self) -> float:
        """I = (v / d) d sqrt(rho_s / P): the shear rate of a slip layer one grain thick at the
        wall, P the mean axial stress at the onset (or the end)."""
        if not len(self.piston):
            return math.nan
        i = self.onset if self.onset is not None else len(self.piston) - 1
        pressure = 0.5 * (self.piston[i] + self.top_force) / self.params.area * 1e6  # Pa
        if pressure <= 0:
            return math.inf
        return self.speed * 1e-3 * math.sqrt(self.packing.solid_density / pressure)

    def static_residual(self) -> np.ndarray:
        """F - friction - far-end force -+ weight at every output (N): the grains' inertia."""
        return self.piston - self.wall - self.top - self.weight_term

    def balance_errors(self) -> tuple[float, float]:
        """Largest relative errors: engine force sum, and static balance F = friction +
        far-end force +- weight (the inertia of the grains), over the piston force."""
        scale = np.maximum(np.abs(self.piston), self.weight)
        engine = max(
            (
                abs(s.bottom + s.tube + s.plate + s.disc - s.weight - s.total) / sc
                for s, sc in zip(self.samples, scale, strict=True)
            ),
            default=0.0,
        )
        static = np.abs(self.static_residual()) / scale
        return float(engine), float(static.max(initial=0.0))

    # ------------------------------------------------------------ the wall
    def wall_stress_rise(self, state: str = "onset") -> float:
        """The wall's mean radial stress at ``state`` over the one before the push."""
        if "before" not in self.profiles or state not in self.profiles:
            return math.nan
        return stress_rise(self.profiles["before"], self.profiles[state])

    def wall_states(self) -> dict[str, Any]:
        """Each stored profile with its mean stresses, K and mobilized wall friction over
        the column's interior (more than 2 d from its ends)."""
        out: dict[str, Any] = {}
        for name, q in self.profiles.items():
            inner = q.interior(2.0 * self.params.diameter)
            occupied = q.occupied
            out[name] = {
                **q.to_dict(),
                "sigma_r_mean": float(q.sigma_r[occupied].mean()) if occupied.any() else math.nan,
                "K": q.lateral_ratio(inner),
                "wall_friction": q.wall_friction(inner),
            }
            if q.contacts is not None:
                out[name]["coordination_number_mean"] = q.coordination(inner)
        return out

    def _force_fields(self) -> dict[str, Any]:
        index, stopped = self.mobilized if len(self.piston) else (0, False)
        fields = {
            "force": self.force,
            "sigma_load": self.sigma_load,
            "force_onset": self.force_onset,
            "force_plateau": bool(stopped),
            "mobilized_displacement": float(self.displacement[index])
            if len(self.displacement)
            else math.nan,
            "force_definition": {
                "rule": "largest force up to the end of the first travel after which "
                "it did not rise by more than the tolerance",
                "travel": self.travel,
                "travel_diameters": self.travel / self.params.diameter,
                "rise": self.plateau_rise,
            },
        }
        if self.reduction is not None:
            radius = self.reduction["column.radius"][0]
            fields.update(
                force=None,
                reduced_column_force=self.force,
                case_force_estimate=self.sigma_load * math.pi * radius**2,
                sigma_load_assumption=REDUCED_ASSUMPTION,
            )
        return fields

    def to_dict(self) -> dict[str, Any]:
        p = self.params
        engine, static = self.balance_errors()
        low, high = self.band
        far = "top_weight" if self.direction == "up" else "bottom_support"
        before = self.profiles.get("before")
        return {
            "particles": self.packing.particles,
            **self._force_fields(),
            "curve": {
                "displacement": self.displacement.tolist(),
                "force": self.piston.tolist(),
                "wall_friction": self.wall.tolist(),
                "far_end_force": self.top.tolist(),
                "slip": self.slip.tolist(),
                "wall_normal_force": self.wall_normal.tolist(),
            },
            "wall_radial_stress_rise": self.wall_stress_rise("onset"),
            "wall_radial_stress_rise_mobilized": self.wall_stress_rise("mobilized"),
            "wall_stress_profile": self.wall_states(),
            "packing_fraction": self.packing.packing_fraction,
            "coordination_number": before.coordination(before.interior(2 * p.diameter))
            if before is not None
            else math.nan,
            "inertial_number": self.inertial_number(),
            "max_overlap": self.max_overlap,
            "direction": self.direction,
            "held": self.held,
            "reduced": self.reduction is not None,
            "reduction": self.reduction,
            "unit_weight_used": p.unit_weight,
            "unit_weight_source": p.unit_weight_source,
            "stick_slip_band": [low, high],
            "force_max": float(self.piston.max()) if len(self.piston) else 0.0,
            "sliding": self.onset is not None,
            "weight": self.weight,
            "far_end": far,
            "far_end_force_constant": self.top_force,
            "top_force": self.top_force if self.direction == "up" else 0.0,
            "support_force": self.top_force if self.direction == "down" else 0.0,
            "speed": self.speed,
            "force_balance_error": engine,
            "static_balance_error": static,
            "history": self.history,
            "height": self.packing.height,
            "radius": p.radius,
            "length": p.length,
            "diameter": p.diameter,
            "stiffness": p.stiffness,
            "timestep": self.timestep,
            "steps": self.steps,
            "seed": p.seed,
            "units": {
                "force": "N",
                "sigma_load": "MPa",
                "displacement": "mm",
                "speed": "mm/s",
                "max_overlap": "fraction of the mean diameter",
                "height": "mm",
                "radius": "mm",
                "length": "mm",
                "diameter": "mm",
                "stiffness": "N/mm",
                "timestep": "s",
                "z": "mm",
                "sigma_r": "MPa",
                "tau": "MPa",
                "sigma_z": "MPa",
                "travel": "mm",
            },
        }
