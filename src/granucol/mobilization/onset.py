"""The onset of rigid sliding under a displacement-driven platen (thesis 6.3.2b).

A platen drives the loaded end; the column is mobilized when it moves as a rigid body, the
far end as fast as the loaded end (velocity ratio >= :data:`RIGID_RATIO` over a probe
increment). Used by :func:`granucol.mobilization.fem_mobilization` and by the push after a
load history (:mod:`granucol.mobilization.history.push`), both a :class:`PlatenRun`.

:func:`bracket_sliding` grows the platen increments until the far end follows;
:func:`locate_sliding` then narrows the bracket to ``tolerance`` (relative). A state
whose wall still has stuck nodes cannot slide rigidly (a stuck node does not move), so it
is classified without a probe increment; and since the onset is the platen displacement at
which the last stuck wall node reaches the Coulomb limit, the stick margins of the states
before it predict it (secant on the smallest margin ``mu lambda_n - |lambda_t|``). Each
prediction is checked from both sides; where a prediction fails the bracket is bisected,
so the bracket shrinks at least as fast as by bisection every other evaluation.
"""

from __future__ import annotations

import dataclasses
from collections.abc import Callable
from dataclasses import dataclass
from typing import Any

import numpy as np

from granucol.errors import ConvergenceError
from granucol.mobilization.fem_result import RIGID_RATIO

__all__ = ["PlatenRun", "Sliding", "bracket_sliding", "locate_sliding",
           "stick_margin"]


class PlatenRun:
    """A platen-driven run, t the platen displacement (mm): what the mobilization test and
    the push after a history share.

    Subclasses set ``problem`` and ``system`` (the platen-driven problem) and ``direction``
    (``down``: the top is the loaded end), and provide ``record(step)``, a record with
    ``top_displacement`` and ``bottom_displacement``.
    """

    problem: Any  # granucol.fem.Problem
    system: Any  # granucol.fem.System
    direction: str

    def advance(self, state, t_end: float, dt: float | None = None,
                min_fraction: float = 1e-4) -> list:  # fmt: skip
        """Converged steps from ``state`` to ``t_end`` (raises ConvergenceError).

        ``dt``: the increment (the first one is ``dt`` whatever increment the run that
        reached ``state`` would have taken next); None: the span, or the state's next
        increment where that is smaller. ``min_fraction`` of the span is the smallest
        increment before giving up (bisection probes use a large one: a failure there is an
        answer).
        """
        from granucol.fem import LoadPath, iter_solve

        span = t_end - state.t
        if dt is not None:  # the increment asked for, not the one the last run would take
            state = dataclasses.replace(state, dt=0.0)
        # plastic steps with a changing contact set take 10-20 Newton iterations; grow the
        # increment after any step that converged without a cut-back
        path = LoadPath(t_end=t_end, dt=dt or span, dt_min=max(span, 1e-300) * min_fraction,
                        dt_max=dt or span, easy_iterations=25, growth=2.0)
        return list(iter_solve(self.problem, path, start=state, system=self.system))

    def velocity_ratio(self, before, after) -> float:
        """Far-end over loaded-end displacement between two records."""
        d_top = after.top_displacement - before.top_displacement
        d_bot = after.bottom_displacement - before.bottom_displacement
        loaded, far = (d_top, d_bot) if self.direction == "down" else (d_bot, d_top)
        return far / loaded if loaded != 0 else 0.0

    def step_at(self, state):
        """A state as a step (no increment: its reactions only, at the state's t)."""
        from granucol.fem import StepResult

        g = self.system.evaluate(state.u, state, state.t, "none").g
        reactions = self.system.reactions(g, state, state.t)
        return StepResult(step=state.step, t=state.t, dt=0.0, state=state, iterations=0,
                          residuals=[], reactions=reactions,
                          force_balance_error=reactions["force_balance_error"])


@dataclass
class Sliding:
    """The onset: the first sliding state found, its record, the bracket and the ratio."""

    step: Any  # granucol.fem.StepResult
    record: Any
    bracket: tuple[float, float]
    rigid_ratio: float  # far-end / loaded-end velocity just after the onset


def stick_margin(system, state) -> float:
    """The smallest ``mu(p) lambda_n - |lambda_t|`` (N) over stuck frictional wall nodes
    (inf where none is stuck): how far the state is from its last wall node slipping."""
    from granucol.fem import STICK

    stuck = (state.status == STICK) & system.dofs.tangent_free & (state.lam_n > 0)
    if not np.any(stuck):
        return float("inf")
    phi, _ = system.contact.friction_force(state.lam_n)
    return float(np.min((phi - np.abs(state.lam_t))[stuck]))


def bracket_sliding(drive: PlatenRun, first, d_guess: float, limit: float,
                    on_step: Callable[[Any, Any], None] | None = None,
                    first_fraction: float = 0.2, growth: float = 1.75):
    """Growing platen increments from the step ``first`` until the far end follows.

    The first increment is ``first_fraction`` of ``d_guess`` (an estimate of the onset
    displacement), each next ``growth`` times the last, at most 4 ``d_guess``; each is one
    increment unless it is cut back, and after a cut-back the next is ``growth`` times the
    largest increment of the step that converged. The defaults come from a measured grid
    (docs/mobilization.md): the one point that keeps the reference case's force within 1e-4
    of the earlier default's, its line-search trials below 10 % and its median Newton count
    at 5 (cheaper points miss one of these; 0.15 x 2.0 also cuts back at 150 x 50).

    Returns ``(lo, hi)``, (step, record) pairs: ``lo`` deforms, ``hi`` slides (the increment
    after it is rigid). A column that slides at once (the first increment is rigid and no
    wall node of ``first`` is stuck: every pressed wall node already at the Coulomb limit,
    or a frictionless wall) returns ``lo`` and ``hi`` both ``first``: the onset is at the
    start, F_mob the loaded-end force of ``first``. ``on_step(step, record)`` sees every
    loading step. Raises ConvergenceError when nothing slides before the platen reaches
    ``limit``.
    """
    trail = [(first, drive.record(first))]
    dt = first_fraction * d_guess
    while trail[-1][0].t < limit:
        try:
            new = drive.advance(trail[-1][0].state, trail[-1][0].t + dt, dt)
        except ConvergenceError as exc:
            raise ConvergenceError(f"mobilization run stopped before sliding: {exc}") from exc
        before = len(trail)
        for s in new:
            rec = drive.record(s)
            trail.append((s, rec))
            if on_step is not None:
                on_step(s, rec)
        # the first rigid increment of the step (a cut-back step has several): the state
        # before it slides unless a wall node of it is still stuck (the onset then lies
        # within the increment)
        for k in range(before, len(trail)):
            if drive.velocity_ratio(trail[k - 1][1], trail[k][1]) >= RIGID_RATIO:
                if np.isfinite(stick_margin(drive.system, trail[k - 1][0].state)):
                    return trail[k - 1], trail[k]
                return trail[max(k - 2, 0)], trail[k - 1]
        if any(s.cutbacks for s in new):
            dt = max(s.dt for s in new)  # cut back: grow from what converged, not what failed
        dt = min(dt * growth, 4 * d_guess)
    raise ConvergenceError("the column did not slide within a displacement of L / 2")


@dataclass
class _Bracket:
    lo: Any  # (step, record) that deforms
    hi: Any  # (step, record) that slides
    margins: list[tuple[float, float]]  # (t, stick margin) of deforming states, by t

    @property
    def a(self) -> float:
        return self.lo[0].t

    @property
    def b(self) -> float:
        return self.hi[0].t


def _slides(drive: PlatenRun, reached, probe: float) -> bool:
    """Whether the column moves rigidly from ``reached`` on (a probe increment)."""
    if np.isfinite(stick_margin(drive.system, reached.state)):
        return False  # a stuck wall node does not move: no rigid motion
    after = drive.advance(reached.state, reached.t + probe)[-1]
    return drive.velocity_ratio(drive.record(reached), drive.record(after)) >= RIGID_RATIO


def _test(drive: PlatenRun, br: _Bracket, t: float, probe: float) -> bool:
    """Solve at platen displacement t from the bracket's deforming end; narrow the bracket."""
    reached = drive.advance(br.lo[0].state, t)[-1]
    if _slides(drive, reached, probe):
        br.hi = (reached, drive.record(reached))
        return True
    br.lo = (reached, drive.record(reached))
    br.margins.append((t, stick_margin(drive.system, reached.state)))
    return False


def _predicted(br: _Bracket) -> float | None:
    """The secant estimate of the last stuck node's slip from the two latest margins."""
    if len(br.margins) < 2:
        return None
    (t1, m1), (t2, m2) = br.margins[-2:]
    if not (np.isfinite(m1) and np.isfinite(m2)) or m1 <= m2 or t2 <= t1:
        return None
    t_star = t2 + m2 * (t2 - t1) / (m1 - m2)
    return t_star if br.a < t_star < br.b else None


def locate_sliding(drive: PlatenRun, lo, hi, tolerance: float, predictions: int = 3,
                   scale: float = 0.0) -> Sliding:
    """Narrow the bracket ``lo``-``hi`` to ``tolerance * b`` (module docstring).

    At most ``predictions`` secant predictions that miss are tried, then it bisects. The
    onset state is solved last from the final deforming state (an increment of at most
    the bracket width), as a bisection would reach it: a state on the plateau reached in
    one long increment carries that increment's discretization error.

    A bracket of zero width (``hi`` is ``lo``: the column slides at once) has its onset
    one probe increment of ``tolerance * scale`` after the start (``scale``: the platen
    displacement scale of the run, e.g. the estimate of the onset displacement; it must be
    > 0 for such a bracket): the state already sliding, so that a wall node whose axial
    motion the platen prescribes (the loaded face's corner) carries its friction, which it
    cannot before the platen moves. The rigid ratio is that of the probe increment.
    """
    if hi[0].t <= lo[0].t:
        if not scale > 0:
            raise ConvergenceError("the column slides at once: no platen displacement scale "
                                   "for the probe increment of the onset")
        start = lo[0]
        after = drive.advance(start.state, start.t + tolerance * scale)[-1]
        record = drive.record(after)
        return Sliding(after, record, (start.t, after.t),
                       drive.velocity_ratio(drive.record(start), record))
    br = _Bracket(lo, hi, [(lo[0].t, stick_margin(drive.system, lo[0].state))])
    floor = tolerance * br.b  # an onset at the start (a column that slides at once)
    misses = 0
    while (br.b - br.a) > tolerance * br.b and br.b > floor:
        probe, half = tolerance * br.b, 0.25 * tolerance * br.b
        t_star = _predicted(br) if misses < predictions else None
        if t_star is None:
            _test(drive, br, 0.5 * (br.a + br.b), probe)
        elif _test(drive, br, t_star + half, probe):  # checked from above, then below
            _test(drive, br, max(t_star - half, br.a + 1e-3 * (br.b - br.a)), probe)
        else:
            misses += 1
    probe = tolerance * max(br.b, floor)
    if br.lo[0].t < br.b and br.b > floor:
        reached = drive.advance(br.lo[0].state, br.b)[-1]
        found = _with_ratio(drive, reached, probe, br)
        if found.rigid_ratio >= RIGID_RATIO:
            return found
    return _with_ratio(drive, br.hi[0], probe, br)


def _with_ratio(drive: PlatenRun, step, probe: float, br: _Bracket) -> Sliding:
    record = drive.record(step)
    after = drive.advance(step.state, step.t + probe)[-1]
    return Sliding(step, record, (br.a, br.b), drive.velocity_ratio(record, drive.record(after)))
