"""The push after a load history: a platen on the loaded end, driven to rigid sliding.

The platen is put on the loaded end where it is after the history (``down``: the top,
``up``: the bottom). The onset of rigid sliding is bracketed by growing increments and
located as in :func:`granucol.mobilization.fem_mobilization`
(:mod:`granucol.mobilization.onset`).
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Any

from granucol.mobilization.history.driver import HistoryRun, detached
from granucol.mobilization.history.stages import Increment, record, stage_start
from granucol.mobilization.janssen import janssen_estimate
from granucol.mobilization.onset import PlatenRun, bracket_sliding, locate_sliding

__all__ = ["PUSH_STAGE", "Onset", "Push", "onset_scale", "push_to_onset", "slides_at_once",
           "stress_free_and_unheld"]

PUSH_STAGE = "push"


class Push(PlatenRun):
    """The platen on the loaded end, started where that end is after the history."""

    def __init__(self, run: HistoryRun, rough_platen: bool):
        from granucol.fem import Face

        self.run = run
        self.direction = run.case.loading.direction
        platen = Face.platen(1.0, rough=rough_platen)  # t = loaded-end displacement (mm)
        if self.direction == "down":
            bottom = (Face.traction(run.bottom_after, ramp=False) if run.bottom_after
                      else Face.free())
            top, nodes = platen, run.mesh.top_nodes
        else:
            top = Face.traction(run.top_after, ramp=False) if run.top_after else Face.free()
            bottom, nodes = platen, run.mesh.bottom_nodes
        offset = run.offset_of(nodes)
        if rough_platen:
            offset[2 * nodes] = run.state.u[2 * nodes]
        self.system = run.system(top, bottom, offset=offset)
        self.problem = self.system.problem
        self.start = stage_start(run.state, self.system)

    def record(self, step) -> Increment:
        return record(PUSH_STAGE, self.system, step)

    def loaded(self, inc: Increment) -> float:
        return inc.top_force if self.direction == "down" else inc.bottom_force

    def start_step(self):
        """The history's last state as a step of the push (t = 0)."""
        return self.step_at(self.start)


@dataclass
class Onset:
    """Where the push slides: the step, its record and how it was found."""

    push: Push
    step: Any  # granucol.fem.StepResult at the onset
    record: Increment
    steps: list[Increment]  # the increments of the push up to the bracket
    bracket: tuple[float, float]  # platen displacements (mm) around the onset
    rigid_ratio: float  # far-end / loaded-end velocity just after the onset
    newton_iterations: int


def push_to_onset(run: HistoryRun, rough_platen: bool, tolerance: float, d_guess: float,
                  on_step=None) -> Onset:
    """Drive the platen to the onset of rigid sliding (:mod:`granucol.mobilization.onset`)."""
    push = Push(run, rough_platen)
    before = push.system.counters.copy()
    first = push.start_step()
    steps: list[Increment] = [push.record(first)]

    def seen(step, inc: Increment) -> None:
        steps.append(inc)
        if on_step is not None:
            on_step(inc)

    lo, hi = bracket_sliding(push, first, d_guess, 0.5 * push.run.case.column.length, seen)
    found = locate_sliding(push, lo, hi, tolerance, scale=d_guess)
    ran = push.system.counters.since(before)
    return Onset(push, found.step, found.record, steps, found.bracket, found.rigid_ratio,
                 ran.newton_iterations)


def slides_at_once(run: HistoryRun, rough_platen: bool) -> Onset:
    """The onset of a column with nothing in it and nothing on its far end: at the start.

    A rigid translation is an equilibrium at zero force (no wall pressure, no friction).
    """
    push = Push(run, rough_platen)
    onset_step = push.start_step()
    onset = push.record(onset_step)
    onset.top_force = onset.bottom_force = 0.0  # round-off of a stress-free column
    return Onset(push, onset_step, onset, [onset], (0.0, 0.0), 1.0, 0)


def stress_free_and_unheld(case, run: HistoryRun) -> bool:
    """Detached (:func:`~granucol.mobilization.history.driver.detached`) with nothing on the
    far end: it slides at zero force."""
    far = run.bottom_after if case.loading.direction == "down" else run.top_after
    loaded = run.top_after if case.loading.direction == "down" else 0.0
    return not far and detached(run, loaded)


def onset_scale(case, run: HistoryRun) -> float:
    """A stress scale of the onset for the first push increments (MPa)."""
    locked = run.stages[-1].end.wall_normal_force if run.stages[-1].end else 0.0
    area = math.pi * case.column.radius**2
    scale = max(case.wall.mu * locked / area, case.history.preload, run.top_after, 1e-6)
    if run.bottom_after:
        scale = max(scale, janssen_estimate(case))
    return scale
