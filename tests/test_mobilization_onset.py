"""Locating the onset of rigid sliding (granucol.mobilization.onset) and the supported start."""

import math
import types

import numpy as np
import pytest

from granucol.cases import load_case
from granucol.fem import STICK
from granucol.mobilization import RIGID_RATIO
from granucol.mobilization.fem import MobilizationRun, fem_mobilization
from granucol.mobilization.onset import PlatenRun, bracket_sliding, locate_sliding, stick_margin

COARSE = {"mesh.nr": 8, "mesh.nz": 16}


def _case(**over):
    return load_case().with_overrides({**COARSE, **over})


def _onset(case, predictions: int, tolerance: float = 1e-4):
    """The onset found with ``predictions`` secant predictions (0: plain bisection)."""
    run = MobilizationRun(case, "displacement", "exact", rough_platen=False)
    first = run.step_at(run.supported_start())
    E, nu = case.material.E, case.material.nu
    M = E * (1 - nu) / ((1 + nu) * (1 - 2 * nu))
    d_guess = 0.027 * case.column.length / M
    lo, hi = bracket_sliding(run, first, d_guess, 0.5 * case.column.length)
    before = run.system.counters.copy()
    found = locate_sliding(run, lo, hi, tolerance, predictions=predictions)
    return found, run.system.counters.since(before), run


@pytest.mark.parametrize("model", ["elastic", "cap"])
def test_secant_prediction_finds_the_bisection_onset_with_fewer_increments(model):
    case = _case(**{"material.model": model})
    by_bisection, cost_bisection, _ = _onset(case, predictions=0)
    by_secant, cost_secant, run = _onset(case, predictions=3)
    for found in (by_bisection, by_secant):
        a, b = found.bracket
        assert b - a <= 1e-4 * b  # the bracket closed to the tolerance
        assert found.rigid_ratio >= RIGID_RATIO  # the onset state slides rigidly
        assert math.isinf(stick_margin(run.system, found.step.state))  # no node stuck
    # the same onset to the tolerance (each probe state is reached from another deforming
    # state, so the brackets need not overlap exactly: the path dependence of friction)
    b = by_bisection.bracket[1]
    assert by_secant.bracket[1] == pytest.approx(b, rel=2e-4)
    assert by_secant.record.loaded_force == pytest.approx(by_bisection.record.loaded_force,
                                                          rel=2e-4)
    assert cost_secant.increments < cost_bisection.increments


@pytest.mark.parametrize("model", ["elastic", "cap"])
def test_bracket_takes_one_increment_per_step_growing_geometrically(model):
    """Each bracket step is one increment of ``growth`` times the last (none is split by
    the step size the solver would take next), and the platen is where each record says
    it is."""
    case = _case(**{"material.model": model})
    run = MobilizationRun(case, "displacement", "exact", rough_platen=False)
    first = run.step_at(run.supported_start())
    d_guess = 0.02
    seen = []
    lo, hi = bracket_sliding(run, first, d_guess, 0.5 * case.column.length,
                             lambda step, rec: seen.append((step, rec)),
                             first_fraction=0.2, growth=1.75)
    assert run.system.counters.failed_increments == 0  # no cut-back: the sizes are the plan
    t = [first.t] + [step.t for step, _ in seen]
    increments = np.diff(t)
    expected = np.minimum(0.2 * d_guess * 1.75 ** np.arange(len(increments)), 4 * d_guess)
    np.testing.assert_allclose(increments, expected, rtol=1e-12)
    for step, rec in seen:  # the platen moved by t: the top's displacement is prescribed
        assert rec.top_displacement == pytest.approx(step.t, rel=1e-12)
    assert lo[0].t < hi[0].t  # a deforming state below a sliding one


class _FakePlaten:
    """A platen run whose increments above ``hardest`` fail once and converge as the solver's
    cut-back by 4 and regrowth by 2 would: dt / 4, dt / 4, dt / 2. Its far end follows the
    platen rigidly from ``onset`` on."""

    direction = "down"

    def __init__(self, hardest: float, onset: float):
        from granucol.fem import SolverCounters

        self.system = types.SimpleNamespace(counters=SolverCounters())
        self.hardest, self.onset, self.planned = hardest, onset, []

    def advance(self, state, t_end, dt=None, min_fraction=1e-4):
        self.planned.append(dt)
        sizes, cutbacks = [dt], 0
        if dt > self.hardest:
            self.system.counters.failed_increments += 1
            sizes, cutbacks = [dt / 4, dt / 4, dt / 2], 1
        steps, t = [], state.t
        for k, size in enumerate(sizes):
            t += size
            steps.append(types.SimpleNamespace(t=t, dt=size, cutbacks=cutbacks if k == 0 else 0,
                                               state=types.SimpleNamespace(t=t)))
        return steps

    def record(self, step):
        return types.SimpleNamespace(top_displacement=step.t,
                                     bottom_displacement=max(0.0, step.t - self.onset))

    velocity_ratio = PlatenRun.velocity_ratio


def _bracket_of(drive, monkeypatch, margin):
    import granucol.mobilization.onset as onset

    monkeypatch.setattr(onset, "stick_margin", lambda system, state: margin(state.t))
    start = types.SimpleNamespace(t=0.0, state=types.SimpleNamespace(t=0.0))
    return bracket_sliding(drive, start, 1.0, 100.0, first_fraction=0.1, growth=2.0)


def test_after_a_cut_back_the_bracket_grows_from_what_converged(monkeypatch):
    drive = _FakePlaten(hardest=0.5, onset=3.0)
    lo, hi = _bracket_of(drive, monkeypatch, lambda t: math.inf)
    # 0.8 fails and converges as 0.2 + 0.2 + 0.4: the next is 2 x 0.4 (the largest that
    # converged), not 2 x 0.8 (which fails again) nor 2 x 0.2
    assert drive.planned[:5] == pytest.approx([0.1, 0.2, 0.4, 0.8, 0.8])
    # t: 0.1 0.3 0.7 | 0.9 1.1 1.5 | 1.7 1.9 2.3 | 2.5 2.7 3.1 | 3.3 3.5 3.9. Every increment
    # of a cut-back step is checked, not only its last: 2.7 -> 3.1 crosses the onset and
    # 3.1 -> 3.3 is the first rigid one; the last increment alone would give 3.3 - 3.5
    assert (lo[0].t, hi[0].t) == pytest.approx((2.7, 3.1))


def test_a_stuck_state_before_the_first_rigid_increment_brackets_that_increment(monkeypatch):
    """A state with a stuck wall node cannot slide: the onset lies within the increment."""
    drive = _FakePlaten(hardest=0.5, onset=3.0)
    lo, hi = _bracket_of(drive, monkeypatch, lambda t: 1.0 if t < 3.2 else math.inf)
    assert (lo[0].t, hi[0].t) == pytest.approx((3.1, 3.3))


def test_stick_margin_is_the_distance_to_the_coulomb_limit():
    case = _case(**{"material.model": "elastic"})
    run = MobilizationRun(case, "displacement", "exact", rough_platen=False)
    first = run.step_at(run.supported_start())
    seen = []
    bracket_sliding(run, first, 0.05, 0.5 * case.column.length,
                    lambda step, rec: seen.append(step.state))
    def stuck_of(state):
        return (state.status == STICK) & run.system.dofs.tangent_free & (state.lam_n > 0)

    # a state before the onset: part of the wall still stuck
    state = next(s for s in seen if stuck_of(s).any()).copy()
    stuck = stuck_of(state)
    expected = np.min(case.wall.mu * state.lam_n[stuck] - np.abs(state.lam_t[stuck]))
    margin = stick_margin(run.system, state)
    assert margin == pytest.approx(expected, rel=1e-12)
    assert margin > 0  # a stuck node lies inside the Coulomb cone
    state.status[:] = 2  # every node slipping: nothing stuck
    assert math.isinf(stick_margin(run.system, state))


@pytest.mark.parametrize("direction", ["down", "up"])
def test_the_supported_start_carries_the_support_with_the_platen_held(direction):
    case = _case(**{"material.model": "cap", "loading.direction": direction})
    run = MobilizationRun(case, "displacement", "exact", rough_platen=False)
    state = run.supported_start()
    step = run.step_at(state)
    area = math.pi * case.column.radius**2
    support = case.loading.support * area
    far = step.reactions["bottom"] if direction == "down" else step.reactions["top"]
    assert far == pytest.approx(support, rel=1e-9)  # the support stress acts in full
    loaded_nodes = run.system.top_nodes if direction == "down" else run.system.bottom_nodes
    assert np.all(state.u[2 * loaded_nodes + 1] == 0.0)  # the platen has not moved
    assert state.t == 0.0 and step.force_balance_error < 1e-8


def test_reference_run_has_no_failed_increment_and_counts_what_it_ran():
    r = fem_mobilization(_case(**{"material.model": "cap"}))
    d = r.to_dict()
    assert d["solver"]["failed_increments"] == 0
    assert d["steps"] == d["solver"]["increments"] > d["curve_points"] == len(r.steps)
    assert d["newton_iterations"] == d["solver"]["newton_iterations"]
    # every converged curve point's iterations are among them, and the probes' besides
    assert d["newton_iterations"] > sum(s.iterations for s in r.steps)
    assert d["solver"]["material_updates"] > d["newton_iterations"]


@pytest.mark.parametrize("model", ["elastic", "cap"])
def test_frictionless_wall_slides_at_once_at_the_support_stress(model):
    """mu = 0: nothing holds the column but the far end, so the platen moves it rigidly from
    the start and the loaded-end stress is the support stress (a closed form)."""
    case = _case(**{"material.model": model, "wall.mu": 0.0})
    r = fem_mobilization(case)
    assert r.bracket[0] == 0.0 and r.onset == r.bracket[1] <= 1e-3 * case.column.length
    assert r.rigid_ratio >= RIGID_RATIO
    assert r.sigma_load == pytest.approx(case.loading.support, rel=1e-10)
    assert abs(sum(r.wall["friction_force"])) <= 1e-12 * r.force


def test_kept_preload_slides_at_once_with_the_wall_at_its_coulomb_limit():
    """A preload kept on (release 0): after the support stage every pressed wall node is
    at its Coulomb limit, so the push slides at once; the loaded-end force is the support
    force plus the fully mobilized friction mu N (weightless)."""
    area = math.pi * 37.5**2
    case = _case(**{"history.preload": 0.05, "history.release": 0.0})
    r = fem_mobilization(case)
    assert r.held and r.bracket[0] == 0.0 and r.rigid_ratio >= RIGID_RATIO
    friction, normal = sum(r.wall["friction_force"]), sum(r.wall["normal_force"])
    assert friction == pytest.approx(case.wall.mu * normal, rel=1e-6)
    assert r.force == pytest.approx(case.loading.support * area + friction, rel=1e-8)
    assert r.sigma_load > case.loading.support
