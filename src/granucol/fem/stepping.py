"""Load stepping: adaptive increments with cut-back and growth (thesis 5.4.1).

:func:`iter_solve` yields every converged increment and can be stopped or
resumed from any :class:`~granucol.fem.state.SolverState`; :func:`solve`
collects them in a :class:`~granucol.fem.state.Result`. Non-convergence
never returns a number silently: past the minimum increment the solve stops
with a message and keeps every converged step. Only
:class:`~granucol.errors.ConvergenceError` (a
:class:`~granucol.fem.state.NewtonFailure`, or a material refusing an
increment) cuts back; any other exception is a defect and propagates.
"""

from __future__ import annotations

import dataclasses
from collections.abc import Callable, Iterator

from granucol.errors import ConvergenceError
from granucol.fem.newton import Increment, increment
from granucol.fem.problem import Problem
from granucol.fem.state import LoadPath, Result, SolverOptions, SolverState, StepResult
from granucol.fem.system import System

StepCallback = Callable[[StepResult], bool | None]
Log = Callable[[str], None]


def _system(problem: Problem, opts: SolverOptions, system: System | None) -> System:
    return system or System(problem, opts.linear_solver, opts.tangent, opts.tangent_step)


def _converged_increment(sys: System, opts: SolverOptions, path: LoadPath, state: SolverState,
                         t_target: float, log: Log | None,
                         ) -> tuple[Increment, float, int, float | None]:  # fmt: skip
    """The increment from ``state`` towards ``t_target``, cut back until it converges.

    Returns it with the load parameter reached, the number of cut-backs and
    the last cut-back increment (None without one). Before giving up at the
    minimum increment, the smallest one is tried once more with
    ``opts.rescue_iterations``, and if that fails too, with ``early_reversal`` as well.
    """
    cutbacks, cut_dt = 0, None
    attempt_opts = opts
    # the rescues of the minimum increment: a larger budget, then also the early reversal
    rescues = [] if opts.rescue_iterations <= opts.max_iterations else [
        dataclasses.replace(opts, max_iterations=opts.rescue_iterations),
        dataclasses.replace(opts, max_iterations=opts.rescue_iterations, early_reversal=True)]
    while True:
        try:
            return increment(sys, attempt_opts, state, t_target), t_target, cutbacks, cut_dt
        except ConvergenceError as exc:
            cutbacks += 1
            if log:
                log(f"step {state.step + 1}: cut back at t = {t_target:.6g} ({exc})")
            step = (t_target - state.t) * path.cutback
            if step < path.dt_min * (1 - 1e-9):
                if rescues:
                    attempt_opts = rescues.pop(0)
                    continue
                raise ConvergenceError(
                    f"no convergence at t = {t_target:.6g} with the minimum increment "
                    f"{path.dt_min:g} ({exc}); results kept up to t = {state.t:.6g} "
                    f"(step {state.step})"
                ) from exc
            t_target, cut_dt = state.t + step, step


def iter_solve(
    problem: Problem,
    path: LoadPath | None = None,
    options: SolverOptions | None = None,
    start: SolverState | None = None,
    system: System | None = None,
    log: Log | None = None,
) -> Iterator[StepResult]:
    """Yield a :class:`StepResult` per converged increment (a driver may stop at any time).

    Raises :class:`ConvergenceError` when an increment fails below
    ``path.dt_min`` (the steps yielded so far stay valid).
    """
    path = path or LoadPath()
    opts = options or SolverOptions()
    sys = _system(problem, opts, system)
    state = start.copy() if start is not None else sys.initial_state()
    if start is None and path.t_start:
        state.t = path.t_start
    dt_max = path.dt_max if path.dt_max is not None else path.dt
    dt = state.dt if (start is not None and state.dt > 0) else path.dt
    dt = min(dt, dt_max)
    t_eps = 1e-12 * max(abs(path.t_end), 1.0)
    marks = sorted(m for m in path.times if m > state.t + t_eps)
    while state.t < path.t_end - t_eps:
        t_target = min(state.t + dt, path.t_end)
        if marks and t_target > marks[0] - t_eps:
            t_target = marks[0]
        if path.t_end - t_target < 0.01 * dt:
            t_target = path.t_end
        inc, t_reached, cutbacks, cut_dt = _converged_increment(sys, opts, path, state,
                                                                t_target, log)  # fmt: skip
        if cut_dt is not None:
            dt = cut_dt
        if inc.iterations <= path.easy_iterations and cutbacks == 0:
            dt = min(dt * path.growth, dt_max)
        new_state = inc.state
        new_state.dt = dt
        if marks and abs(t_reached - marks[0]) <= t_eps:
            marks.pop(0)
        reactions = sys.reactions(inc.g, new_state, t_reached)
        t_prev, state = state.t, new_state
        yield StepResult(step=state.step, t=state.t, dt=state.t - t_prev, state=state,
                         iterations=inc.iterations, residuals=inc.residuals,
                         reactions=reactions, force_balance_error=reactions["force_balance_error"],
                         cutbacks=cutbacks)  # fmt: skip


def solve(
    problem: Problem,
    path: LoadPath | None = None,
    options: SolverOptions | None = None,
    start: SolverState | None = None,
    on_step: StepCallback | None = None,
    previous: list[StepResult] | None = None,
    log: Log | None = None,
    system: System | None = None,
) -> Result:
    """Solve along ``path``; ``on_step`` may return True to stop after a step.

    ``start`` continues from a saved state (a checkpoint), ``previous`` are the
    steps before it (kept in the result).

    A failure below the minimum increment does not raise: the result has
    ``converged = False``, the message, and every converged step.
    """
    opts = options or SolverOptions()
    sys = _system(problem, opts, system)
    result = Result(problem=problem, system=sys, steps=list(previous or []))
    try:
        for step in iter_solve(problem, path, opts, start=start, system=sys, log=log):
            result.steps.append(step)
            if on_step is not None and on_step(step):
                break
    except ConvergenceError as exc:
        result.converged = False
        result.message = str(exc)
    return result
