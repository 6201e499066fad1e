"""The result of a mobilization after a load history: the stages, the push and the JSON."""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Any

import numpy as np

from granucol.mobilization.history.push import PUSH_STAGE
from granucol.mobilization.history.stages import Increment, StageResult
from granucol.results import Result

__all__ = ["HistoryMobilization"]


@dataclass
class HistoryMobilization(Result):
    """The mobilization after a load history (compression-positive; MPa, N, mm).

    ``to_dict()`` is the JSON of ``granucol mobilize --method fem`` with a history: the
    push's keys (:class:`~granucol.mobilization.FemMobilization`) and the history's.
    """

    case: Any
    stages: list[StageResult]
    held: bool
    failed_stage: str | None
    message: str
    push: Any  # granucol.mobilization.FemMobilization of the push, None when not held
    area: float
    locked_in_wall_normal_force: float
    residual_wall: dict[str, Any]  # wall profile after the release (z, sigma_r, tau)
    plastic_strain_after_release: float  # max |eps_v_p| (0 for an elastic column)
    push_steps: list[Increment]
    seconds: float
    mesh: tuple[int, int]
    material: str
    control: str = "displacement"
    solver_message: str = ""
    # a column with nothing in it and nothing on its far end: it slides at zero force, and is
    # not held (held False, sigma_load 0, the push's zero-force onset kept)
    slides_at_zero_force: bool = False
    # what the whole history and push ran (granucol.fem.SolverCounters.to_dict)
    solver: dict[str, int] = field(default_factory=dict)

    # the attributes of FemMobilization that studies, the CLI and the plots read
    @property
    def sigma_load(self) -> float:
        return self.push.sigma_load if self.push is not None and self.held else 0.0

    @property
    def force(self) -> float:
        return self.push.force if self.push is not None and self.held else 0.0

    @property
    def force_balance_error(self) -> float:
        errors = [s.end.force_balance_error for s in self.stages if s.end is not None]
        if self.push is not None:
            errors.append(self.push.force_balance_error)
        return max(errors, default=0.0)

    @property
    def newton_iterations(self) -> int:
        if self.solver:
            return self.solver["newton_iterations"]
        total = sum(s.newton_iterations for s in self.stages)
        return total + (self.push.newton_iterations if self.push is not None else 0)

    def __getattr__(self, name: str) -> Any:  # wall, loading_surface, steps, ...: the push's
        if name.startswith("_") or name == "push":
            raise AttributeError(name)
        push = self.__dict__.get("push")
        if push is None:
            raise AttributeError(f"{name}: the column is not held, there is no push")
        return getattr(push, name)

    def curve(self) -> dict[str, list[float]]:
        return self.push.curve() if self.push is not None else {
            k: [] for k in ("top_displacement", "top_force", "bottom_displacement",
                            "bottom_force", "loading_force")}

    def history_curve(self) -> dict[str, list]:
        """Load-displacement of the whole history, push included (N, mm, +z down)."""
        rows = [i for s in self.stages for i in s.increments] + list(self.push_steps)
        return {"stage": [i.stage for i in rows], "t": [i.t for i in rows],
                "top_force": [i.top_force for i in rows],
                "bottom_force": [i.bottom_force for i in rows],
                "wall_normal_force": [i.wall_normal_force for i in rows],
                "wall_friction_force": [i.wall_friction_force for i in rows],
                "top_displacement": [i.top_displacement for i in rows],
                "bottom_displacement": [i.bottom_displacement for i in rows]}

    def history_rows(self) -> list[dict[str, Any]]:
        rows = [s.to_dict(self.area) for s in self.stages]
        if self.push is not None and self.push_steps:
            end = self.push_steps[-1]
            rows.append({"stage": PUSH_STAGE, "top_stress": end.top_force / self.area,
                         "bottom_reaction": end.bottom_force,
                         "wall_normal_force": end.wall_normal_force,
                         "wall_friction_force": end.wall_friction_force, "weight": end.weight,
                         "top_displacement": end.top_displacement,
                         "bottom_displacement": end.bottom_displacement,
                         "force_balance_error": self.push.force_balance_error, "held": True,
                         "reached": 1.0, "increments": len(self.push_steps),
                         "newton_iterations": self.push.newton_iterations})
        return rows

    def to_dict(self) -> dict[str, Any]:
        c = self.case
        if self.push is not None:
            out = self.push.to_dict()
            if not self.held:  # slides at zero force
                out.update(sigma_load=0.0, force=0.0)
        else:
            out = {"method": "fem", "sigma_load": 0.0, "force": 0.0,
                   "support": c.loading.support, "length": c.column.length,
                   "direction": c.loading.direction, "control": self.control,
                   "curve": self.curve(), "steps": 0, "material": self.material,
                   "mesh": list(self.mesh), "units": {"stress": "MPa", "force": "N",
                                                      "length": "mm"}}
        out.update({
            "force_balance_error": self.force_balance_error,
            "newton_iterations": self.newton_iterations,
            **({"steps": self.solver["increments"], "solver": dict(self.solver)}
               if self.solver else {}),
            "seconds": self.seconds,
            "held": self.held,
            "slides_at_zero_force": self.slides_at_zero_force,
            "history": self.history_rows(),
            "history_input": {"preload": c.history.preload, "release": c.history.release,
                              "bottom": c.history.bottom,
                              "unit_weight": c.material.unit_weight},
            "locked_in_wall_normal_force": self.locked_in_wall_normal_force,
            "locked_in_friction_capacity": c.wall.mu * self.locked_in_wall_normal_force,
            "plastic_strain_after_release": self.plastic_strain_after_release,
            "residual_wall": self.residual_wall,
            "history_curve": self.history_curve(),
        })
        if not self.held:
            out["not_held"] = {"stage": self.failed_stage, "message": self.message,
                               "reason": ("slides at zero force" if self.slides_at_zero_force
                                          else "limit state"),
                               "solver": self.solver_message}
        from granucol.mobilization.history.janssen import janssen_history

        j = janssen_history(c)
        out["janssen_history"] = {k: v for k, v in j.to_dict().items()
                                  if not isinstance(v, np.ndarray)}
        out["slice_history"] = _slice_history(c)
        return out


def _slice_history(case) -> dict[str, Any]:
    """The slice model with the locked-in lateral stress of the same history (its scalars
    and stages; :mod:`granucol.mobilization.history.slices`), or why it has none."""
    from granucol.errors import ConvergenceError, InputError
    from granucol.mobilization.history.slices import slice_history

    try:
        s = slice_history(case).to_dict()
    except (ConvergenceError, InputError) as exc:
        return {"method": "slices", "error": str(exc)}
    return {k: v for k, v in s.items() if k not in ("z", "profiles")}
