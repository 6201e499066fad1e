"""The load history on ordinary inputs: every cell of preload x release x far end x material
returns an answer whose forces balance, and the reference mesh releases to zero stress."""

import itertools
import math

import pytest

from granucol import mobilization
from granucol.cases import load_case
from granucol.mobilization import RIGID_RATIO

AREA = math.pi * 37.5**2
COARSE = {"mesh.nr": 8, "mesh.nz": 16}
PRELOADS = (0.0, 0.0125, 0.05, 0.1, 0.2)
RELEASES = (0.0, 0.25, 0.5, 1.0)
CELLS = list(itertools.product(("elastic", "cap"), ("support", "free"), PRELOADS, RELEASES))


def _check(case, r) -> None:
    """The physics of one cell's answer (raises on a broken one)."""
    support, mu = case.loading.support, case.wall.mu
    assert r.force_balance_error < 1e-8
    if case.history.bottom == "support":  # the support model: held, a push is needed
        assert getattr(r, "held", True)
        assert r.rigid_ratio >= RIGID_RATIO  # the onset moves the column rigidly
        friction = sum(r.wall["friction_force"])
        # loaded-end force = support force + wall friction (weightless), friction > 0 with
        # mu > 0 and at most the Coulomb capacity of the wall
        assert r.force == pytest.approx(support * AREA + friction, rel=1e-6)
        assert 0 < friction <= mu * sum(r.wall["normal_force"]) * (1 + 1e-6)
        assert r.sigma_load > support
    else:  # a free bottom: nothing on the far end, the column is never held
        assert not r.held and r.sigma_load == 0.0 and r.force == 0.0
        p_left = (1 - case.history.release) * case.history.preload
        if p_left > 0:  # a stress left on top pushes it out: the limit state, shown
            assert not r.slides_at_zero_force
            assert "Coulomb capacity" in r.stages[-1].message
        d = r.to_dict()
        assert d["held"] is False and d["not_held"]["reason"] in ("limit state",
                                                                  "slides at zero force")


def _run(model, bottom, preload, release):
    case = load_case().with_overrides({**COARSE, "material.model": model,
                                       "history.bottom": bottom, "history.preload": preload,
                                       "history.release": release})
    return case, mobilization.fem_mobilization(case)


def test_cap_column_half_released_from_twice_the_preload_slides_at_once():
    """A cap row of the failing inputs (it slid at once and the push probed nothing)."""
    case, r = _run("cap", "support", 0.1, 0.5)
    _check(case, r)
    assert r.bracket[0] == 0.0  # every pressed wall node at its limit after the support stage


@pytest.mark.slow
@pytest.mark.parametrize(("model", "bottom", "preload", "release"), CELLS)
def test_every_cell_of_the_history_grid_answers(model, bottom, preload, release):
    """8 x 16: every cell exits 0 (measured: none needs the documented exit 3)."""
    case, r = _run(model, bottom, preload, release)
    _check(case, r)


@pytest.mark.slow
@pytest.mark.parametrize("model", ["cap", "elastic"])
def test_full_release_reaches_zero_stress_on_the_reference_mesh(model):
    """75 x 25: the release to zero stress arrives (the wall unloads to round-off), and the
    push after it needs at least the support force."""
    case = load_case().with_overrides({"material.model": model, "history.preload": 0.05})
    r = mobilization.fem_mobilization(case)
    release = next(s for s in r.stages if s.name == "release")
    assert release.held and release.end.t == 1.0
    assert abs(release.end.top_force) <= 1e-9 * 0.05 * AREA
    assert abs(release.end.wall_normal_force) <= 1e-9 * 0.05 * AREA
    assert r.held and r.push.force_balance_error < 1e-8
    # every stage balances (top + weight = bottom + wall friction) to 1e-9 of the preload
    # force: at zero stress its relative error is against a round-off floor instead
    for stage in r.stages:
        assert abs(stage.end.imbalance) <= 1e-9 * 0.05 * AREA, stage.name
    friction = sum(r.wall["friction_force"])
    assert r.force == pytest.approx(case.loading.support * AREA + friction, rel=1e-6)


@pytest.mark.parametrize("sets", [{"wall.mu": "0"},
                                  {"history.preload": "0.05MPa", "history.release": "0"}])
def test_cli_answers_a_column_that_slides_at_once(cli, sets):
    """Rows of the inputs that crashed (IndexError, exit 1): exit 0 with a rigid onset at the
    start; frictionless, the support stress (nothing else holds the column)."""
    import json

    args = ["mobilize", "--method", "fem", "--json"]
    for key, value in {**COARSE, **sets}.items():
        args += ["--set", f"{key}={value}"]
    code, out, err = cli(*args)
    assert code == 0, err
    data = json.loads(out)
    assert data["onset_bracket"][0] == 0.0 and data["rigid_ratio"] >= RIGID_RATIO
    if "wall.mu" in sets:
        assert data["sigma_load"] == pytest.approx(data["support"], rel=1e-10)
    else:
        assert data["held"] is True and data["sigma_load"] > data["support"]
