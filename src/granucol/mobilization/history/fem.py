"""The finite-element load history of a column and the mobilization force after it.

Stages, each a sequence of converged increments with the state carried across
(:mod:`granucol.mobilization.history.stages`), on the mesh, material and exact Coulomb wall of the
mobilization test (thesis 6.3.2b):

1. ``fill`` (``material.unit_weight > 0``): the weight switched on gradually, the column
   resting on a bottom support face (u_z = 0), the top free;
2. ``preload`` (``history.preload > 0``): a uniform top stress raised to the preload;
3. ``release`` (``history.release > 0``): the top stress lowered to
   ``(1 - release) * preload``; the friction reverses through stick near the top;
4. the far end set for the test: ``free`` takes the bottom support away (its nodal
   reactions become forces ramped to zero); ``support`` replaces them by the uniform
   ``loading.support`` (down), or sets the top stress to ``loading.support`` (up, the
   weight on top of Fig 4.14, the bottom support staying until the push);
5. ``push``: a rigid platen put on the loaded end where it is (``down``: the top, ``up``:
   the bottom) driven until the column slides as a rigid body, located by bisection as in
   :func:`granucol.mobilization.fem_mobilization`.

A ``free`` stage that stops is a physical answer (a column that falls out when its support
is taken away) only where :func:`granucol.mobilization.history.driver.limit_state` shows the wall's
friction capacity used up at the load where it stopped (every wall node slipping): the
result says the column is not held, in which stage, and ``sigma_load = 0``. A column with
nothing in it and nothing on its far end slides at zero force: not held either
(``slides_at_zero_force``). Any other failure is a :class:`ConvergenceError`.

Modules: :mod:`.driver` the stages before the push, :mod:`.push` the platen and its
bisection, :mod:`.results` the result; this module composes them.

The history runs when one is given: ``history.preload > 0`` or ``history.bottom = "free"``.
Otherwise (support model, no preload, weight or not) :func:`fem_mobilization` takes
today's path unchanged.
"""

from __future__ import annotations

import math
import time

import numpy as np

from granucol.errors import InputError
from granucol.mobilization.history.driver import HistoryRun, history_given, run_history
from granucol.mobilization.history.push import (
    Onset,
    onset_scale,
    push_to_onset,
    slides_at_once,
    stress_free_and_unheld,
)
from granucol.mobilization.history.results import HistoryMobilization
from granucol.mobilization.history.stages import Increment

__all__ = ["HistoryMobilization", "history_given", "history_mobilization", "run_history"]


def history_mobilization(case, control: str = "displacement", contact: str = "exact",
                         rough_platen: bool = False, tolerance: float = 1e-4,
                         on_step=None) -> HistoryMobilization:
    """The mobilization force after the case's load history (module docstring).

    ``control`` must be ``"displacement"`` (a rigid platen put on the loaded end after
    the history; the force-controlled variant is not implemented for a history).
    """
    start_time = time.perf_counter()
    _check_options(control, contact, tolerance)
    run = run_history(case, contact, on_step=on_step)
    area = math.pi * case.column.radius**2
    locked, residual, plastic = _after_release(run)
    common = dict(case=case, stages=run.stages, area=area, locked_in_wall_normal_force=locked,
                  residual_wall=residual, plastic_strain_after_release=plastic,
                  mesh=(run.mesh.nr, run.mesh.nz),
                  material=getattr(run.material, "name", type(run.material).__name__))
    if not run.held:
        failed = next(s for s in run.stages if not s.held)
        reached = failed.end.t if failed.end is not None else 0.0
        return HistoryMobilization(held=False, failed_stage=failed.name,
                                   message=f"the column is not held: no equilibrium in stage "
                                           f"'{failed.name}' beyond {100 * reached:.3g} % of "
                                           "its load change (the wall's friction capacity "
                                           "used up)",
                                   solver_message=failed.message,
                                   push=None, push_steps=[], solver=run.counters.to_dict(),
                                   seconds=time.perf_counter() - start_time, **common)
    if stress_free_and_unheld(case, run):
        # nothing left in the column and nothing on its far end: it slides at zero force,
        # nothing holds it
        onset = slides_at_once(run, rough_platen)
        fem = _push_result(case, run, onset, control, area, common)
        fem.seconds = time.perf_counter() - start_time
        return HistoryMobilization(
            held=False, failed_stage=run.stages[-1].name, slides_at_zero_force=True,
            message="the column is not held: it slides at zero force (no wall pressure, "
                    "no weight and nothing on either end after the history)",
            push=fem, push_steps=onset.steps, seconds=fem.seconds,
            solver=run.counters.to_dict(), **common)
    E, nu = case.material.E, case.material.nu
    M = E * (1 - nu) / ((1 + nu) * (1 - 2 * nu))
    d_guess = onset_scale(case, run) * case.column.length / M
    onset = push_to_onset(run, rough_platen, tolerance, d_guess, on_step)
    fem = _push_result(case, run, onset, control, area, common)
    fem.seconds = time.perf_counter() - start_time
    return HistoryMobilization(held=True, failed_stage=None, message="", push=fem,
                               push_steps=onset.steps, seconds=fem.seconds,
                               solver=run.counters.to_dict(), **common)


def _check_options(control: str, contact: str, tolerance: float) -> None:
    if control != "displacement":
        raise InputError("a load history is pushed by a platen: use --control displacement",
                         field="control")
    if contact not in ("exact", "penalty"):
        raise InputError(f"must be 'exact' or 'penalty', got {contact!r}", field="contact")
    if not 0 < tolerance < 0.1:
        raise InputError(f"must lie in (0, 0.1), got {tolerance:g}", field="tolerance")


def _after_release(run: HistoryRun) -> tuple[float, dict, float]:
    """Locked-in wall normal force, residual wall profile and plastic strain after the
    release (the last stage before the far-end stage)."""
    from granucol.fem.results import face_section, wall_profile

    before_far = run.stages[-2] if len(run.stages) >= 2 else None
    if before_far is None or before_far.last_step is None:
        return 0.0, {}, 0.0
    locked = before_far.end.wall_normal_force
    wall = wall_profile(before_far.system, before_far.last_step)
    residual = {k: wall[k] for k in ("z", "sigma_r", "tau", "status")}
    sec = face_section(before_far.system, before_far.state.stress, "bottom")
    residual["bottom_sigma_z"] = sec["sigma_z"]
    residual["bottom_r"] = sec["r"]
    names = tuple(getattr(run.material, "state_names", ()))
    plastic = (float(np.max(np.abs(before_far.state.state[:, names.index("eps_v_p")])))
               if "eps_v_p" in names else 0.0)
    return locked, residual, plastic


def _push_result(case, run: HistoryRun, onset: Onset, control: str, area: float, common):
    """The push as a :class:`granucol.mobilization.FemMobilization` (seconds left at 0)."""
    from granucol.fem.results import face_section, wall_profile
    from granucol.mobilization.fem_result import FemMobilization, FemStep

    push, onset_step = onset.push, onset.step
    r = onset_step.reactions
    loaded_end = "top" if push.direction == "down" else "bottom"
    wall = wall_profile(push.system, onset_step)
    loaded = face_section(push.system, onset_step.state.stress, loaded_end)

    def fem_step(i: Increment) -> FemStep:
        return FemStep(i.t, push.loaded(i), i.top_force, i.bottom_force, i.top_displacement,
                       i.bottom_displacement, i.slip_fraction, i.iterations,
                       i.force_balance_error)

    force = push.loaded(onset.record)
    return FemMobilization(
        control=control, direction=push.direction, sigma_load=force / area, force=force,
        support=case.loading.support if run.bottom_after or push.direction == "up" else 0.0,
        length=case.column.length, radius=case.column.radius,
        force_balance_error=r["force_balance_error"], onset=onset_step.t,
        bracket=onset.bracket, rigid_ratio=onset.rigid_ratio,
        steps=[fem_step(i) for i in onset.steps],
        wall={k: wall[k] for k in ("z", "sigma_r", "tau", "status", "slip", "u_z",
                                    "normal_force", "friction_force")},
        loading_surface={"r": loaded["r"], "sigma_z": loaded["sigma_z"]},
        newton_iterations=onset.newton_iterations,
        seconds=0.0, material=common["material"], mesh=common["mesh"],
        loaded_corner_friction=r[f"{loaded_end}_corner_friction"])
