"""Stages of a load history: each a sequence of converged increments, the state carried across.

A stage is a :class:`granucol.fem.Problem` on the mesh and material of the run, solved from
the last converged state of the stage before it with the load parameter t running from 0 to
1. Two things a :class:`~granucol.fem.Problem` alone cannot say are added by
:class:`StageSystem`, a :class:`granucol.fem.System` that composes the solver's own:

- an extra nodal force ramped linearly over the stage (``extra * (1 - t)``): a face's
  reactions at the end of one stage become forces that the next takes away gradually (the
  bottom support removed), or a face pressure that is released;
- offsets of the prescribed displacements: a platen put on a face that has moved starts
  where the face is (``u = u_0 + t * d``), so switching a face from a traction to a platen
  is continuous.

Everything is composition of the public solver (``f_ext``, ``dirichlet_values`` and
``reactions`` of :class:`~granucol.fem.System`); the contact, Newton and cut-back logic
are the solver's.
"""

from __future__ import annotations

import math
import time
from collections.abc import Callable
from dataclasses import dataclass, field
from typing import Any

import numpy as np

from granucol.errors import ConvergenceError
from granucol.fem import (
    OPEN,
    STICK,
    LoadPath,
    Problem,
    SolverState,
    StepResult,
    System,
    iter_solve,
)

__all__ = ["RETRY_TANGENT_FLOOR", "Increment", "StageResult", "StageSystem", "face_reactions",
           "record", "run_stage", "stage_start"]


class StageSystem(System):
    """A :class:`~granucol.fem.System` with a ramped extra nodal force and platen offsets.

    ``extra`` (n_dofs, N) acts with amplitude ``1 - t``: all of it at the start of the
    stage, nothing at its end. ``offset`` (n_dofs, mm) is added to every prescribed
    displacement (only its Dirichlet entries matter). Reactions count the extra force on
    the face it acts on (top or bottom nodes), so the face forces and the force balance
    include it.
    """

    def __init__(self, problem: Problem, extra: np.ndarray | None = None,
                 offset: np.ndarray | None = None, force_scale: float = 1e-300, **kw: Any):
        super().__init__(problem, **kw)
        self.force_scale = float(force_scale)
        self.extra = None if extra is None else np.asarray(extra, dtype=float)
        self.offset = None if offset is None else np.asarray(offset, dtype=float)

    def extra_amplitude(self, t: float) -> float:
        return 1.0 - t

    def f_ext(self, t: float) -> np.ndarray:
        f = super().f_ext(t)
        if self.extra is not None:
            f = f + self.extra_amplitude(t) * self.extra
        return f

    def dirichlet_values(self, t: float) -> np.ndarray:
        values = super().dirichlet_values(t)
        if self.offset is not None:
            values = values + self.offset[self.dir_dofs]
        return values

    #: a force (N) below which the forces of a stage are round-off (a column released to
    #: nothing): the floor of the relative force balance error
    force_scale: float = 1e-300

    def reactions(self, ev_g: np.ndarray, st: SolverState, t: float) -> dict[str, float]:
        r = dict(super().reactions(ev_g, st, t))
        if self.extra is not None:
            a = self.extra_amplitude(t)
            r["top"] += a * float(np.sum(self.extra[2 * self.top_nodes + 1]))
            r["bottom"] -= a * float(np.sum(self.extra[2 * self.bottom_nodes + 1]))
        imbalance = r["top"] + r["weight"] - r["bottom"] - r["wall_friction"] + r["other_axial"]
        scale = max(abs(r["top"]), abs(r["bottom"]), abs(r["wall_friction"]), abs(r["weight"]),
                    self.force_scale)
        r["imbalance"] = imbalance
        r["force_balance_error"] = abs(imbalance) / scale
        return r


def face_reactions(system: System, state: SolverState, nodes: np.ndarray) -> np.ndarray:
    """The axial nodal forces a face's Dirichlet conditions exert on the column (n_dofs, N).

    The out-of-balance ``f_int - f_ext`` at the converged state in the face's u_z rows: as
    an external force it holds the column exactly where the support held it.
    """
    g = system.evaluate(state.u, state, state.t, "none").g  # zero increment: the stresses
    out = np.zeros(system.n_dofs)
    dofs = 2 * np.asarray(nodes) + 1
    held = system.is_dirichlet[dofs]
    out[dofs[held]] = g[dofs[held]]
    return out


def stage_start(state: SolverState, system: System) -> SolverState:
    """The state at the start of a stage: t = 0, no increment size carried over.

    A wall node that is open but touches the wall (u_r = 0: it opened because its pressure
    went to zero, e.g. a column unloaded completely) starts the stage stuck, as every node
    of a fresh column does: with all nodes open a column whose far end is freed has a
    rigid axial mode and the first Newton matrix of the stage is singular.
    """
    s = state.copy()
    s.t, s.dt = 0.0, 0.0
    if system.wall_nodes.size:
        u_r = s.u[system.wr]
        scale = max(float(np.max(np.abs(s.u), initial=0.0)), 1e-300)
        grazing = (s.status == OPEN) & (u_r >= -1e-12 * scale) & system.normal_free
        s.status = np.where(grazing, STICK, s.status).astype(np.int64)
    return s


@dataclass
class Increment:
    """One converged increment (forces N compression-positive, displacements mm, +z down)."""

    stage: str
    t: float
    top_force: float
    bottom_force: float
    wall_normal_force: float
    wall_friction_force: float  # on the column, positive upwards (resisting a downward motion)
    weight: float
    top_displacement: float
    bottom_displacement: float
    slip_fraction: float
    iterations: int
    force_balance_error: float
    imbalance: float

    @property
    def loaded_force(self) -> float:  # the CLI's progress line reads it
        return self.top_force


def record(stage: str, system: System, step: StepResult) -> Increment:
    u = step.state.u
    status = step.state.status[system.tangent_free]
    r = step.reactions
    return Increment(
        stage=stage, t=step.t, top_force=r["top"], bottom_force=r["bottom"],
        wall_normal_force=r["wall_normal"], wall_friction_force=r["wall_friction"],
        weight=r["weight"],
        top_displacement=float(np.mean(u[2 * system.top_nodes + 1])),
        bottom_displacement=float(np.mean(u[2 * system.bottom_nodes + 1])),
        slip_fraction=float(np.mean(status == 2)) if status.size else 0.0,
        iterations=step.iterations, force_balance_error=step.force_balance_error,
        imbalance=r["imbalance"])


@dataclass
class StageResult:
    """A stage: its converged increments, whether it found equilibrium to its end."""

    name: str
    increments: list[Increment] = field(default_factory=list)
    held: bool = True
    message: str = ""
    seconds: float = 0.0
    state: SolverState | None = None  # the last converged state (not serialized)
    system: System | None = None
    last_step: StepResult | None = None

    @property
    def newton_iterations(self) -> int:
        return sum(i.iterations for i in self.increments)

    @property
    def end(self) -> Increment | None:
        return self.increments[-1] if self.increments else None

    def to_dict(self, area: float) -> dict[str, Any]:
        e = self.end
        nan = math.nan
        return {
            "stage": self.name,
            "top_stress": e.top_force / area if e else nan,
            "bottom_reaction": e.bottom_force if e else nan,
            "wall_normal_force": e.wall_normal_force if e else nan,
            "wall_friction_force": e.wall_friction_force if e else nan,
            "weight": e.weight if e else nan,
            "top_displacement": e.top_displacement if e else nan,
            "bottom_displacement": e.bottom_displacement if e else nan,
            "force_balance_error": e.force_balance_error if e else nan,
            "held": self.held,
            "reached": e.t if e else 0.0,  # fraction of the stage's load change applied
            "increments": len(self.increments),
            "newton_iterations": self.newton_iterations,
            "seconds": self.seconds,
            **({"message": self.message} if self.message else {}),
        }


#: the tangent floor of a stage's second try (:func:`run_stage`), against the solver's 1e-4
RETRY_TANGENT_FLOOR = 1e-2


def run_stage(name: str, system: System, state: SolverState, increments: int = 4,
              min_fraction: float = 1e-3,
              on_step: Callable[[Increment], None] | None = None,
              tries: tuple[str, ...] = ("solver", "retry")) -> StageResult:
    """Solve one stage from ``state`` (t = 0 to 1); a failure is recorded, not raised.

    The result has ``held = False`` and the solver's message when an increment does not
    converge above ``min_fraction`` of the stage; every converged increment is kept. A
    stage that stops is solved once more from its start (the first try's increments
    dropped) with the Newton matrix's tangent floor at :data:`RETRY_TANGENT_FLOOR` of the
    elastic stiffness (the material points whose tangent is weaker: a cap column unloaded
    towards zero stress, near the apex of its cone). The floor changes the Newton matrix
    only, not the residual: a converged state is an equilibrium to the same tolerance
    either way. The second try's absolute tolerance is 1e-10 of the history's largest load
    (``1e-4 * force_scale`` of a :class:`StageSystem`), against the solver's 1e-12 N.
    ``tries``: which of the two (``"solver"``, ``"retry"``) to run, in order.
    """
    from granucol.fem import SolverOptions

    start_time = time.perf_counter()
    result = StageResult(name, system=system, state=state)
    first = stage_start(state, system)
    # resumed from the first try's last state the second try stalls where the first did
    # (measured: the cap's full release on 75 x 25); from the start it converges
    # the second try also judges the residual against the loads of the history (the
    # system's force scale is 1e-6 of the largest), not only against the forces left in the
    # column, which vanish at a full release (50 x 150: the Newton stalls at a residual of
    # 4.6e-10 N at t = 0.988 of the release otherwise)
    retry = SolverOptions(tangent_floor=RETRY_TANGENT_FLOOR,
                          atol=max(SolverOptions.atol,
                                   1e-4 * getattr(system, "force_scale", 0.0)))
    for options in [{"solver": None, "retry": retry}[kind] for kind in tries]:
        result.increments, result.state, result.last_step = [], state, None
        path = LoadPath(t_end=1.0, dt=1.0 / increments, dt_max=1.0 / increments,
                        dt_min=min_fraction, easy_iterations=25, growth=2.0)
        try:
            for step in iter_solve(system.problem, path, options, start=first, system=system):
                inc = record(name, system, step)
                result.increments.append(inc)
                result.state, result.last_step = step.state, step
                if on_step is not None:
                    on_step(inc)
        except ConvergenceError as exc:
            result.held, result.message = False, str(exc)
            continue
        result.held, result.message = True, ""
        break
    result.seconds = time.perf_counter() - start_time
    return result
