"""The finite-element mobilization test of a case (thesis 6.3.2b, Figs 6.16-6.19).

A column R x L on the frictional tube wall carries the support stress at the far end and
is pushed at the loaded end until it slides. Two ways to find the onset:

- displacement control: the support stress is applied first, the platen held
  (:meth:`MobilizationRun.supported_start`); then a rigid platen drives the loaded end,
  growing increments bracket the onset of rigid sliding and the stick margins of the wall
  locate it (:mod:`granucol.mobilization.onset`);
- force control (the thesis's procedure): the loaded-end stress is raised until no
  equilibrium exists (:func:`_bracket_equilibrium`), a bisection on that stress locates the
  last stress with a converged solution (:func:`_bisect_equilibrium`).

A case with a load history (a preload, a free bottom) goes to :mod:`granucol.mobilization.history`.
"""

from __future__ import annotations

import math
import time
from collections.abc import Callable
from dataclasses import dataclass, field
from typing import Any

import numpy as np

from granucol.errors import ConvergenceError, InputError
from granucol.mobilization.fem_result import (
    MOBILIZATION_MESH,
    RIGID_RATIO,
    FemMobilization,
    FemStep,
)
from granucol.mobilization.janssen import janssen_estimate
from granucol.mobilization.onset import PlatenRun, bracket_sliding, locate_sliding

__all__ = ["MOBILIZATION_MESH", "RIGID_RATIO", "FemMobilization", "FemStep", "MobilizationRun",
           "fem_mobilization"]


class MobilizationRun(PlatenRun):
    """Builds the FE mobilization problem of a case and drives it (thesis 6.3.2b)."""

    def __init__(self, case, control: str, contact: str, rough_platen: bool):
        from granucol.fem import Face, Problem, System
        from granucol.fem.problems import material_of, mesh_from_case, wall_of

        if control not in ("displacement", "force"):
            raise InputError(f"must be 'displacement' or 'force', got {control!r}",
                             field="control")
        if contact not in ("exact", "penalty"):
            raise InputError(f"must be 'exact' or 'penalty', got {contact!r}", field="contact")
        self.case, self.control = case, control
        self.direction = case.loading.direction
        self.mesh = mesh_from_case(case, case.column.length, MOBILIZATION_MESH)
        self.material = material_of(case)  # zero apex tangents: the solver's tangent floor
        support = case.loading.support
        hold = Face.traction(support, ramp=False)
        if control == "displacement":
            push = Face.platen(1.0, rough=rough_platen)  # t = loaded-end displacement (mm)
        else:
            push = Face.traction(1.0, rough=rough_platen)  # t = loaded-end stress (MPa)
        top, bottom = (push, hold) if self.direction == "down" else (hold, push)
        self.problem = Problem(mesh=self.mesh, material=self.material,
                               wall=wall_of(case, contact),
                               top=top, bottom=bottom, body_force=case.material.unit_weight,
                               ramp_body_force=False)
        self.system = System(self.problem)
        self.area = math.pi * case.column.radius**2

    def supported_start(self):
        """The state with the support stress (and the weight) on, the platen still held.

        The support is ramped in its own stage before the platen moves: applied at once
        together with the first platen increment, the first increment of a cap column fails
        and is cut back (150 x 50: five times, half of the run). A stage that does not
        converge within two increments (a soft column under a small support, whose
        stress-free start has no stiffness to speak of) is given up: the run then starts
        from the stress-free state and the support acts with the first platen increment.
        """
        from granucol.fem import OPEN, Face, LoadPath, Problem, SolverOptions, System, iter_solve

        p = self.problem
        start = self.system.initial_state()
        push, hold = (p.top, p.bottom) if self.direction == "down" else (p.bottom, p.top)
        if not (hold.pressure or p.body_force):
            return start
        held = Face.platen(0.0, rough=push.rough)
        ramped = Face.traction(hold.pressure, rough=hold.rough, ramp=True)
        top, bottom = (held, ramped) if self.direction == "down" else (ramped, held)
        stage = Problem(mesh=p.mesh, material=p.material, wall=p.wall, top=top, bottom=bottom,
                        body_force=p.body_force, ramp_body_force=True)
        system = System(stage, counters=self.system.counters, assembler=self.system.asm)
        path = LoadPath(t_end=1.0, dt=0.5, dt_max=1.0, dt_min=0.125, growth=2.0,
                        easy_iterations=25)
        # the active set starts open: a stress-free column presses on no wall node. From
        # the initial guess "stuck" the whole wall switches in the first iteration and the
        # line search creeps (18 iterations, 29 trials; 225 mm on 75 x 4 does not converge);
        # from "open" it takes 9 and none (8 on 75 x 4)
        stage_start = start.copy()
        stage_start.status[system.dofs.normal_free] = OPEN
        try:
            last = list(iter_solve(stage, path, SolverOptions(rescue_iterations=0),
                                   start=stage_start, system=system))[-1]
        except ConvergenceError:
            return start
        state = last.state.copy()
        state.t, state.dt, state.step = 0.0, 0.0, 0
        return state

    def record(self, step) -> FemStep:
        from granucol.fem import SLIP

        sys_ = self.system
        u = step.state.u
        top_u = float(np.mean(u[2 * sys_.top_nodes + 1]))
        bot_u = float(np.mean(u[2 * sys_.bottom_nodes + 1]))
        status = step.state.status[sys_.tangent_free]
        slip = float(np.mean(status == SLIP)) if status.size else 0.0
        r = step.reactions
        loaded = r["top"] if self.direction == "down" else r["bottom"]
        return FemStep(step.t, loaded, r["top"], r["bottom"], top_u, bot_u, slip,
                       step.iterations, step.force_balance_error)


@dataclass
class Trace:
    """The steps a run reports (its load-displacement curve)."""

    on_step: Callable[[FemStep], None] | None = None
    steps: list[FemStep] = field(default_factory=list)

    def emit(self, run: MobilizationRun, step) -> FemStep:
        """Record a step of the loading (not of a bisection probe) and report it."""
        rec = run.record(step)
        self.add(rec)
        return rec

    def add(self, rec: FemStep) -> None:
        if self.on_step is not None:
            self.on_step(rec)
        self.steps.append(rec)


@dataclass
class Onset:
    """Where the column slides: the state, its record (displacement control) and bracket."""

    state: Any  # granucol.fem.SolverState
    record: FemStep | None
    bracket: tuple[float, float]
    rigid_ratio: float


def fem_mobilization(
    case,
    control: str = "displacement",
    contact: str = "exact",
    rough_platen: bool = False,
    tolerance: float = 1e-4,
    on_step=None,
) -> FemMobilization:
    """The FE mobilization test of Figs 6.16-6.17 for a case.

    A column R x L on the frictional tube wall (exact Coulomb contact by
    default) carries the constant support stress at the far end and is pushed
    at the loaded end (``down``: top, Fig 6.16; ``up``: bottom with the
    support as a weight on top, Fig 4.14, the unit weight switched on).

    ``control = "displacement"``: the support stress is applied with the
    platen held, then a rigid platen drives the loaded end; the column is
    mobilized when it moves as a rigid body, the far end as fast as the loaded
    end (velocity ratio >= 0.995 over a probe increment). The onset is
    bracketed by the adaptive loading and located on the platen displacement
    to ``tolerance`` (relative; :func:`granucol.mobilization.onset.locate_sliding`);
    F_mob is the loaded end reaction there. The result's ``solver`` counts
    everything the run solved (:class:`granucol.fem.SolverCounters`).
    ``control = "force"``: the thesis's procedure, the loaded-end stress is
    raised until no equilibrium exists, bracketed by bisection between the
    last stress with and the first without a converged solution. Both give the same force (tests).
    """
    start_time = time.perf_counter()
    if not 0 < tolerance < 0.1:
        raise InputError(f"must lie in (0, 0.1), got {tolerance:g}", field="tolerance")
    from granucol.mobilization.history import fem as history_fem

    if history_fem.history_given(case):  # a preload or a free bottom: granucol.mobilization.history
        return history_fem.history_mobilization(case, control, contact, rough_platen,
                                                tolerance, on_step)
    run = MobilizationRun(case, control, contact, rough_platen)
    sigma_j = janssen_estimate(case)
    trace = Trace(on_step)
    if control == "displacement":
        E, nu = case.material.E, case.material.nu
        M = E * (1 - nu) / ((1 + nu) * (1 - 2 * nu))
        first = run.step_at(run.supported_start())
        trace.add(run.record(first))
        # first increments of a fifth of the elastic estimate of the onset displacement
        d_guess = sigma_j * case.column.length / M
        lo, hi = bracket_sliding(run, first, d_guess, 0.5 * case.column.length,
                                 lambda s, rec: trace.add(rec))
        found = locate_sliding(run, lo, hi, tolerance, scale=d_guess)
        onset = Onset(found.step.state, found.record, found.bracket, found.rigid_ratio)
    else:
        good, a, b = _bracket_equilibrium(run, trace, run.system.initial_state(), sigma_j)
        onset = _bisect_equilibrium(run, trace, good, a, b, tolerance)
    return _result(run, trace, onset, time.perf_counter() - start_time)


def _bracket_equilibrium(run: MobilizationRun, trace: Trace, state, sigma_j: float):
    """Force control: from the balanced state (loaded-end stress = support stress -/+ weight
    stress, no wall friction needed) raise the loaded-end stress until no equilibrium exists.

    Returns the last converged state, its stress and the first stress without a solution.
    """
    case = run.case
    weight_stress = case.material.unit_weight * case.column.length
    t0 = (max(case.loading.support - weight_stress, 0.0) if run.direction == "down"
          else case.loading.support + weight_stress)
    good = state
    good.t = t0
    a = t0
    dt = max(sigma_j - t0, sigma_j) / 10
    while True:
        target = good.t + dt
        try:
            new_steps = run.advance(good, target, dt)
        except ConvergenceError:
            return good, a, target
        for s in new_steps:
            trace.emit(run, s)
            good = s.state
        a = good.t
        dt *= 1.5
        if a > 1e3 * sigma_j:
            raise ConvergenceError("no loss of equilibrium found (force control)")


def _bisect_equilibrium(run: MobilizationRun, trace: Trace, good, a: float, b: float,
                        tolerance: float) -> Onset:
    """Force control: bisect the loaded-end stress between the last stress with and the
    first without a converged solution (a failed probe is an answer, not an error)."""
    while (b - a) > tolerance * b:
        mid = 0.5 * (a + b)
        try:
            reached = run.advance(good, mid, min_fraction=0.25)
        except ConvergenceError:
            b = mid
            continue
        good, a = reached[-1].state, mid
    return Onset(good, None, (a, b), float("nan"))


def _result(run: MobilizationRun, trace: Trace, onset: Onset, seconds: float
            ) -> FemMobilization:
    """The onset state as a result: reactions, wall profile and loaded-face stresses."""
    from granucol.fem.results import face_section, wall_profile

    state = onset.state
    step_at = run.step_at(state)
    reactions = step_at.reactions
    rec = run.record(step_at)
    if onset.record is None:  # force control: the bisection's last state ends the curve
        trace.steps.append(rec)
    loaded_end = "top" if run.direction == "down" else "bottom"
    wall = wall_profile(run.system, step_at)
    loaded = face_section(run.system, state.stress, loaded_end)
    case = run.case
    return FemMobilization(
        control=run.control, direction=run.direction, sigma_load=rec.loaded_force / run.area,
        force=rec.loaded_force, support=case.loading.support, length=case.column.length,
        radius=case.column.radius, force_balance_error=reactions["force_balance_error"],
        onset=state.t, bracket=onset.bracket, rigid_ratio=onset.rigid_ratio,
        steps=trace.steps,
        wall={k: wall[k] for k in ("z", "sigma_r", "tau", "status", "slip", "u_z",
                                    "normal_force", "friction_force")},
        loading_surface={"r": loaded["r"], "sigma_z": loaded["sigma_z"]},
        newton_iterations=run.system.counters.newton_iterations, seconds=seconds,
        solver=run.system.counters.to_dict(),
        material=getattr(run.material, "name", type(run.material).__name__),
        mesh=(run.mesh.nr, run.mesh.nz),
        loaded_corner_friction=reactions[f"{loaded_end}_corner_friction"])
