"""The stages of a load history before the push: fill, preload, release and the far end.

Each stage is a sequence of converged increments from the state of the stage before
(:mod:`.stages`); :func:`run_history` chains them on the mesh, material and exact Coulomb
wall of the mobilization test (thesis 6.3.2b). What each stage does is told in :mod:`.fem`.
"""

from __future__ import annotations

import dataclasses
import math
import re
from collections.abc import Callable
from dataclasses import dataclass, field
from typing import Any

import numpy as np

from granucol.errors import ConvergenceError
from granucol.mobilization.history.stages import (
    Increment,
    StageResult,
    StageSystem,
    face_reactions,
    run_stage,
)

__all__ = ["HistoryRun", "detached", "failed_at", "history_given", "limit_state", "run_history"]


def history_given(case) -> bool:
    """True when the case states a history (a preload, or a free bottom)."""
    return case.history.preload > 0 or case.history.bottom == "free"


@dataclass
class HistoryRun:
    """The stages before the push, and what the push needs to continue."""

    case: Any
    mesh: Any
    material: Any
    wall: Any
    stages: list[StageResult] = field(default_factory=list)
    top_after: float = 0.0  # the top stress left for the test (MPa)
    bottom_after: float | None = None  # the far-end bottom stress in the test (None: held)
    on_step: Callable[[Increment], None] | None = None
    counters: Any = None  # granucol.fem.SolverCounters shared by every stage and the push

    def __post_init__(self) -> None:
        if self.counters is None:
            from granucol.fem import SolverCounters

            self.counters = SolverCounters()

    @property
    def held(self) -> bool:
        return all(s.held for s in self.stages)

    @property
    def state(self):
        return self.stages[-1].state

    def problem(self, top, bottom, body_ramp: bool):
        from granucol.fem import Problem

        return Problem(mesh=self.mesh, material=self.material, wall=self.wall, top=top,
                       bottom=bottom, body_force=self.case.material.unit_weight,
                       ramp_body_force=body_ramp)

    def system(self, top, bottom, body_ramp: bool = False, extra=None,
               offset=None) -> StageSystem:
        """The stage system of a top and bottom face (the weight constant unless ramped)."""
        c = self.case
        area = math.pi * c.column.radius**2
        scale = 1e-6 * area * max(c.history.preload, c.loading.support,
                                  c.material.unit_weight * c.column.length, 1e-6 * c.material.E)
        earlier = self.stages[-1].system if self.stages else None  # same mesh: its assembler
        return StageSystem(self.problem(top, bottom, body_ramp), extra=extra, offset=offset,
                           force_scale=scale, counters=self.counters,
                           assembler=earlier.asm if earlier is not None else None)

    def offset_of(self, nodes: np.ndarray) -> np.ndarray:
        """The current axial displacements of ``nodes`` (a platen put on where they are)."""
        offset = np.zeros(self.mesh.n_dofs)
        if self.stages:
            offset[2 * nodes + 1] = self.state.u[2 * nodes + 1]
        return offset

    def go(self, name: str, system: StageSystem, fail_is_answer: bool = False) -> bool:
        """Run one stage from the last state; a failure is an error unless it is an answer.

        ``fail_is_answer``: a stage that stops is an answer (the column is not held) only
        where :func:`limit_state` shows that the wall's friction capacity is used up at the
        load where it stopped; any other failure raises.
        """
        before = self.stages[-1].end if self.stages else None
        state = self.stages[-1].state if self.stages else system.initial_state()
        if fail_is_answer:  # the second try only where the first is not the limit state
            result = run_stage(name, system, state, on_step=self.on_step, tries=("solver",))
            if not result.held and limit_state(self, before, result) is None:
                result = run_stage(name, system, state, on_step=self.on_step,
                                   tries=("retry",))
        else:
            result = run_stage(name, system, state, on_step=self.on_step)
        self.stages.append(result)
        if not result.held:
            reason = limit_state(self, before, result) if fail_is_answer else None
            if reason is None:
                raise ConvergenceError(f"history stage '{name}' did not converge: "
                                       f"{result.message}")
            result.message = f"{reason} ({result.message})"
        return result.held

    def bottom_reactions(self) -> np.ndarray | None:
        """The nodal reactions of the bottom face after the last stage (None before any)."""
        if not self.stages:
            return None
        last = self.stages[-1]
        return face_reactions(last.system, last.state, self.mesh.bottom_nodes)


def run_history(case, contact: str = "exact",
                on_step: Callable[[Increment], None] | None = None) -> HistoryRun:
    """Fill, preload, release and the far-end stage of the case (:mod:`.fem`)."""
    from granucol.fem.problems import material_of, mesh_from_case, wall_of
    from granucol.mobilization.fem_result import MOBILIZATION_MESH

    mesh = mesh_from_case(case, case.column.length, MOBILIZATION_MESH)
    run = HistoryRun(case, mesh, material_of(case), wall_of(case, contact), on_step=on_step)
    top_now = _load_stages(run)
    _far_end_stage(run, top_now)
    return run


def _load_stages(run: HistoryRun) -> float:
    """Fill, preload and release (those the case asks for); returns the top stress left."""
    from granucol.fem import Face

    h = run.case.history
    p, p_rel = h.preload, (1.0 - h.release) * h.preload
    support = Face.support()
    top_now = 0.0
    if run.case.material.unit_weight > 0:
        run.go("fill", run.system(Face.free(), support, body_ramp=True))
    if p > 0:
        run.go("preload", run.system(Face.traction(p), support))
        top_now = p
        if h.release > 0:
            system = run.system(Face.traction(p_rel, ramp=False), support)
            system.extra = (p - p_rel) * system.f_top
            run.go("release", system)
            top_now = p_rel
    return top_now


def _far_end_stage(run: HistoryRun, top_now: float) -> None:
    """The far end set for the test: a free bottom, or the support model of the direction."""
    from granucol.fem import Face

    case, mesh = run.case, run.mesh
    if case.history.bottom == "free" and run.stages and detached(run, top_now):
        # nothing touches the wall and nothing loads the column: taking the (unloaded)
        # support away changes nothing, and the column has a rigid axial mode (a solve
        # would be singular); the push needs no force
        last = run.stages[-1]
        end = dataclasses.replace(last.end, stage="free", iterations=0)
        run.stages.append(StageResult("free", [end], state=last.state, system=last.system,
                                      last_step=last.last_step))
        run.top_after, run.bottom_after = top_now, 0.0
    elif case.history.bottom == "free":
        # the bottom support's reactions become forces ramped to zero; the top keeps the
        # stress left on it: the column hangs on its wall stresses (or falls out)
        run.go("free", run.system(Face.traction(top_now, ramp=False), Face.free(),
                                  extra=run.bottom_reactions()), fail_is_answer=True)
        run.top_after, run.bottom_after = top_now, 0.0
    elif case.loading.direction == "down":
        # the support model after a history: the top platen put on where the top is (it
        # holds the column, as in the thesis's test), the bottom reactions ramped to the
        # uniform support stress
        s = case.loading.support
        run.go("support", run.system(Face.platen(0.0), Face.traction(s) if s > 0 else Face.free(),
                                     extra=run.bottom_reactions(),
                                     offset=run.offset_of(mesh.top_nodes)))
        run.top_after, run.bottom_after = top_now, s
    else:
        # up with the support model: the top stress set to the weight on top of Fig 4.14,
        # the bottom support staying until the bottom platen takes over
        s = case.loading.support
        system = run.system(Face.traction(s), Face.support())
        system.extra = top_now * system.f_top if top_now else None
        run.go("support", system)
        run.top_after, run.bottom_after = s, None


def detached(run: HistoryRun, top_stress: float) -> bool:
    """No wall pressure anywhere, no weight and no stress on the top: nothing holds or
    loads the column (it may keep self-equilibrated stresses inside)."""
    c = run.case
    if c.material.unit_weight > 0 or top_stress or not run.stages:
        return False
    area = math.pi * c.column.radius**2
    scale = 1e-12 * area * max(c.history.preload, c.loading.support, 1e-6 * c.material.E)
    return float(np.max(np.abs(run.state.lam_n), initial=0.0)) <= scale


_FAILED_AT = re.compile(r"no convergence at t = ([0-9.eE+-]+)")


def failed_at(message: str) -> float | None:
    """The load parameter of the increment that did not converge, from the solver's message."""
    m = _FAILED_AT.search(message)
    return float(m.group(1)) if m else None


def limit_state(run: HistoryRun, before, result: StageResult) -> str | None:
    """Why a stage that stopped is the column's limit state, or None where it is not shown.

    The friction the wall must carry (the demand: top force + weight - bottom force, the
    converged states' wall friction) and what it can carry (the capacity: mu(p) times each
    wall node's normal force, summed) are followed over the stage's last two converged
    states (the stage before's end at t = 0 where the stage has one). Shown: the capacity
    falls short of the demand at a converged state, or the gap capacity - demand shrinks and
    its linear extrapolation reaches zero before the load parameter of the increment that
    did not converge (every wall node then slips and the column has no equilibrium: its
    rigid axial mode). Otherwise (a Newton failure with friction to spare) None.
    """
    points = ([before] if before is not None else []) + list(result.increments)
    if not points:
        return None
    t_fail = failed_at(result.message)
    if t_fail is None:
        return None
    mu = result.system.problem.wall.mu if result.system is not None else 0.0
    state = result.state
    phi, _ = result.system.contact.friction_force(state.lam_n)
    free = result.system.tangent_free
    total_n = float(np.sum(np.maximum(state.lam_n[free], 0.0)))
    ratio = float(np.sum(phi[free])) / total_n if total_n > 0 else float(mu)
    ts = ([0.0] if before is not None else []) + [p.t for p in result.increments]
    gaps = [ratio * p.wall_normal_force - abs(p.wall_friction_force) for p in points]
    scale = max(max(abs(p.wall_friction_force), ratio * abs(p.wall_normal_force),
                    abs(p.top_force), abs(p.bottom_force), p.weight) for p in points)
    scale = max(scale, 1e-300)
    words = ("the column is not held: the wall friction needed reaches the wall's Coulomb "
             "capacity (every wall node slipping, the column's rigid mode)")
    if gaps[-1] <= 1e-9 * scale:
        return f"{words} at t = {ts[-1]:.6g} of stage '{result.name}'"
    if len(gaps) < 2 or ts[-1] <= ts[-2] or gaps[-1] >= gaps[-2]:
        return None
    t_zero = ts[-1] + gaps[-1] * (ts[-1] - ts[-2]) / (gaps[-2] - gaps[-1])
    if t_zero <= t_fail * (1 + 1e-9):
        return (f"{words} at t = {t_zero:.6g} of stage '{result.name}' (extrapolated from "
                f"the last converged increments; friction {points[-1].wall_friction_force:.4g}"
                f" N of {ratio * points[-1].wall_normal_force:.4g} N at t = {ts[-1]:.6g})")
    return None
