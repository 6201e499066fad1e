"""What a run carries: the load path, solver options, converged states and results.

:class:`SolverState` is everything needed to continue from a converged
increment (a checkpoint, or the start of the next stage of a load history);
:class:`StepResult` adds the reactions and the Newton log of that increment;
:class:`Result` collects the steps of a solve and why it stopped.
"""

from __future__ import annotations

import dataclasses
from dataclasses import dataclass, field
from typing import TYPE_CHECKING, Any

import numpy as np

from granucol.errors import ConvergenceError

if TYPE_CHECKING:
    from granucol.fem.problem import Problem
    from granucol.fem.system import System

#: wall-node contact status (``SolverState.status``)
OPEN, STICK, SLIP = 0, 1, 2
STATUS_NAMES = ("open", "stick", "slip")


class NewtonFailure(ConvergenceError):
    """The solver's own signal that one increment did not converge (it is cut back).

    Raised for an exhausted iteration budget, non-finite displacements or
    material values, a singular Newton matrix, and a material update whose
    status reports a failed local integration (status < 0). A material may
    also raise :class:`granucol.errors.ConvergenceError`, which cuts back too. Anything
    else raised inside a material or the solver (a coding error) propagates
    unchanged.
    """


@dataclass(frozen=True)
class LoadPath:
    """Load parameter t from ``t_start`` to ``t_end`` in adaptive increments.

    ``dt`` is the first increment, ``dt_min`` the smallest before giving up,
    ``dt_max`` the largest (default ``dt``); increments grow by ``growth``
    after a step that took at most ``easy_iterations`` iterations and shrink
    by ``cutback`` on failure. ``times`` forces step ends at these t.
    """

    t_end: float = 1.0
    dt: float = 1.0
    dt_min: float = 1e-4
    dt_max: float | None = None
    growth: float = 1.5
    cutback: float = 0.25
    easy_iterations: int = 10
    t_start: float = 0.0
    times: tuple[float, ...] = ()

    @classmethod
    def steps(cls, n: int, t_end: float = 1.0, **kw: Any) -> LoadPath:
        """``n`` equal increments (cut back when needed)."""
        return cls(t_end=t_end, dt=t_end / n, dt_max=t_end / n, **kw)


@dataclass(frozen=True)
class SolverOptions:
    """Newton tolerances: ``||r_free|| <= max(rtol, roundoff) * F_ref + atol`` (N).

    ``F_ref`` is the largest of the norms of the external forces, the internal
    forces, the reactions of the constrained dofs and the wall forces, so the
    test scales with the problem; ``roundoff = 64 sqrt(n_dofs) eps`` is the
    floor below which a residual is round-off of the assembly (it only matters
    for an ``rtol`` near machine precision). ``rescue_iterations``: before an
    increment is given up at the minimum increment it is tried once more with
    this iteration budget (0: never). An increment whose first converged state
    slips along its own friction force must reverse those nodes and converge
    again, which the normal budget may not leave room for (the first increment
    of a soft column whose whole support stress acts at once).

    ``early_reversal`` (set for a second rescue, when the first fails): once the
    line search has kept less than a tenth of the Newton step five times in a
    row, slipping nodes that move along their own friction force by more than
    1 % of the wall's largest slip go through stick at once, not only at
    convergence. A slip direction taken from an early iterate can leave a
    contact set with no equilibrium near the iterates; the Newton then creeps
    towards one, and whether it arrives within the budget depends on the last
    bits of the linear algebra. The reversal ends the creep on every OpenBLAS
    kernel tried. It is neither the default nor the first rescue: the fill stage
    of a load history creeps for a few iterations too, converges in its first
    rescue, and cycles with the early reversal.
    """

    rtol: float = 1e-10
    atol: float = 1e-12
    max_iterations: int = 30
    rescue_iterations: int = 90
    early_reversal: bool = False
    line_search: bool = True
    max_line_search: int = 6
    linear_solver: str = "auto"
    chatter_tol: float = 1e-9
    tangent_floor: float = 1e-4
    tangent: str = "material"
    tangent_step: float = 1e-8


@dataclass
class SolverCounters:
    """What a system's solves actually ran: every increment tried (converged or cut back,
    bisection probes included), Newton iterations (one Newton matrix factorized and solved
    each), material updates and the line-search trials among them.

    A :class:`~granucol.fem.system.System` owns one; stages of a load history share one.
    """

    increments: int = 0
    failed_increments: int = 0
    newton_iterations: int = 0
    material_updates: int = 0
    line_search_trials: int = 0

    def copy(self) -> SolverCounters:
        return dataclasses.replace(self)

    def since(self, before: SolverCounters) -> SolverCounters:
        """The counts from ``before`` (an earlier copy) to now."""
        return SolverCounters(*(getattr(self, f.name) - getattr(before, f.name)
                                for f in dataclasses.fields(self)))

    def to_dict(self) -> dict[str, int]:
        return dataclasses.asdict(self)


@dataclass
class SolverState:
    """Everything needed to continue from a converged step (a checkpoint)."""

    t: float
    u: np.ndarray
    stress: np.ndarray
    state: np.ndarray
    lam_n: np.ndarray
    lam_t: np.ndarray
    status: np.ndarray
    slip: np.ndarray
    step: int = 0
    dt: float = 0.0
    # the scalings of the system the run started on (System.c_scale, System.k_scale; 0:
    # take the system's): the contact predictor / penalty stiffness c (N/mm) and the
    # line-search merit's k (N/mm). They travel with the state, so a resumed run or the
    # next stage of a load history keeps the same values.
    c_scale: float = 0.0
    k_scale: float = 0.0
    # per wall node the sliding distance along the wall so far (mm): the sum over the
    # converged increments of |u_z(end) - u_z(start)| (a dilating wall's slip,
    # granucol.fem.dilation); None where a state was saved without it (zeros)
    sliding: np.ndarray | None = None

    def copy(self) -> SolverState:
        return SolverState(
            self.t,
            self.u.copy(),
            self.stress.copy(),
            self.state.copy(),
            self.lam_n.copy(),
            self.lam_t.copy(),
            self.status.copy(),
            self.slip.copy(),
            self.step,
            self.dt,
            self.c_scale,
            self.k_scale,
            None if self.sliding is None else self.sliding.copy(),
        )

    def arrays(self) -> dict[str, np.ndarray]:
        return {
            "t": np.array(self.t),
            "u": self.u,
            "stress": self.stress,
            "state": self.state,
            "lam_n": self.lam_n,
            "lam_t": self.lam_t,
            "status": self.status,
            "slip": self.slip,
            "step": np.array(self.step),
            "dt": np.array(self.dt),
            "c_scale": np.array(self.c_scale),
            "k_scale": np.array(self.k_scale),
            **({} if self.sliding is None else {"sliding": self.sliding}),
        }

    @classmethod
    def from_arrays(cls, d: dict[str, np.ndarray]) -> SolverState:
        return cls(
            float(d["t"]),
            np.array(d["u"]),
            np.array(d["stress"]),
            np.array(d["state"]),
            np.array(d["lam_n"]),
            np.array(d["lam_t"]),
            np.array(d["status"]).astype(np.int64),
            np.array(d["slip"]),
            int(d["step"]),
            float(d["dt"]),
            float(d["c_scale"]) if "c_scale" in d else 0.0,
            float(d["k_scale"]) if "k_scale" in d else 0.0,
            np.array(d["sliding"]) if "sliding" in d else None,
        )


@dataclass
class StepResult:
    """A converged increment: fields, wall quantities, reactions and the Newton log.

    ``reactions`` (N): ``top`` and ``bottom`` are the axial forces the faces
    exert on the column, compression-positive (pushing into it);
    ``wall_normal`` the total wall normal force; ``wall_friction`` the total
    wall friction on the column, positive upwards (-z, resisting a downward
    motion); ``weight`` the body force resultant (+z). ``force_balance_error``
    is |top + weight - bottom - wall_friction| / max of their magnitudes.
    A platen's force ``top`` / ``bottom`` is all the face exerts, so it includes the
    push against the wall friction of its corner wall node (which slides with it);
    that friction, ``top_corner_friction`` / ``bottom_corner_friction`` (N, positive
    resisting a downward motion, like ``wall_friction``), is part of
    ``wall_friction``.
    """

    step: int
    t: float
    dt: float
    state: SolverState
    iterations: int
    residuals: list[float]
    reactions: dict[str, float]
    force_balance_error: float
    cutbacks: int = 0


@dataclass
class Result:
    """All converged steps of a solve, and why it stopped."""

    problem: Problem
    system: System
    steps: list[StepResult] = field(default_factory=list)
    converged: bool = True
    message: str = ""

    @property
    def last(self) -> StepResult:
        if not self.steps:
            raise ConvergenceError(self.message or "no converged step")
        return self.steps[-1]

    def raise_if_failed(self) -> None:
        if not self.converged:
            raise ConvergenceError(self.message)
