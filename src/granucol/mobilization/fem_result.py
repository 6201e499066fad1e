"""The result of the finite-element mobilization test (Figs 6.16-6.19) and its constants.

Kept apart from :mod:`granucol.mobilization.fem` (which drives the test and hands a load
history to :mod:`granucol.mobilization.history`) so that the history can build the same
result without importing the driver back.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Any

from granucol.results import Result

__all__ = ["MOBILIZATION_MESH", "RIGID_RATIO", "FemMobilization", "FemStep"]

MOBILIZATION_MESH = (75, 25)  # thesis 6.3.2b: 75 radial x 25 axial CAX4
RIGID_RATIO = 0.995  # far-end / loaded-end velocity at which the column moves as a rigid body


@dataclass
class FemStep:
    """One converged state of the mobilization run (forces N, displacements mm)."""

    t: float  # loaded-end displacement (displacement control) or stress (force control)
    loaded_force: float
    top_force: float
    bottom_force: float
    top_displacement: float
    bottom_displacement: float
    slip_fraction: float
    iterations: int
    force_balance_error: float


@dataclass
class FemMobilization(Result):
    """Result of :func:`fem_mobilization` (compression-positive; MPa, N, mm).

    ``to_dict()`` is the JSON of ``granucol mobilize --method fem`` (:mod:`granucol.results`);
    ``result["sigma_load"]`` reads it as Janssen's result reads.
    """

    control: str
    direction: str
    sigma_load: float
    force: float
    support: float
    length: float
    radius: float
    force_balance_error: float
    onset: float  # loaded-end displacement (or stress) at the onset of sliding
    bracket: tuple[float, float]
    rigid_ratio: float  # far-end / loaded-end velocity just after the onset (1 = rigid)
    steps: list[FemStep]
    wall: dict[str, Any]  # wall profile at the onset (Fig 6.19)
    loading_surface: dict[str, Any]  # sigma_z over r at the loaded end (Fig 6.18)
    newton_iterations: int
    seconds: float
    material: str
    mesh: tuple[int, int]
    # wall friction at the loaded face's corner wall node (N): part of ``force`` (the platen
    # pushes that node against it) and of the wall friction
    loaded_corner_friction: float = 0.0
    # what the run actually ran (granucol.fem.SolverCounters.to_dict): every increment tried
    # (converged, cut back, bisection probes), Newton iterations, material updates
    solver: dict[str, int] = field(default_factory=dict)

    def curve(self) -> dict[str, list[float]]:
        return {
            "top_displacement": [s.top_displacement for s in self.steps],
            "top_force": [s.top_force for s in self.steps],
            "bottom_displacement": [s.bottom_displacement for s in self.steps],
            "bottom_force": [s.bottom_force for s in self.steps],
            "loading_force": [s.loaded_force for s in self.steps],
        }

    def to_dict(self) -> dict[str, Any]:
        return {
            "method": "fem",
            "sigma_load": self.sigma_load,
            "force": self.force,
            "support": self.support,
            "length": self.length,
            "direction": self.direction,
            "control": self.control,
            "force_balance_error": self.force_balance_error,
            "curve": self.curve(),
            "wall_slip_fraction": [s.slip_fraction for s in self.steps],
            "onset": self.onset,
            "onset_bracket": list(self.bracket),
            "rigid_ratio": self.rigid_ratio,
            "wall": self.wall,
            "loading_surface": self.loading_surface,
            "newton_iterations": self.newton_iterations,
            # every increment run (failed ones and bisection probes included), as
            # newton_iterations counts every iteration; the curve has curve_points states
            "steps": self.solver.get("increments", len(self.steps)),
            "curve_points": len(self.steps),
            "solver": dict(self.solver),
            "seconds": self.seconds,
            "material": self.material,
            "mesh": list(self.mesh),
            "loaded_corner_friction_force": self.loaded_corner_friction,
            "units": {"stress": "MPa", "force": "N", "length": "mm"},
        }
