"""FE mobilization after a load history: homogeneity, frictionless wall, force balance,
today's path, the cap model and a column that falls out."""

import json
import math

import pytest

from granucol import mobilization
from granucol.cases import load_case
from granucol.mobilization.history import fem as hfem

COARSE = {"mesh.nr": 8, "mesh.nz": 16, "material.model": "elastic"}
AREA = math.pi * 37.5**2
WEIGHT = "0.69 g/cm^3"


def _case(**over):
    return load_case().with_overrides({**COARSE, **over})


def _run(**over):
    return mobilization.fem_mobilization(_case(**over))


@pytest.fixture(scope="module")
def partial():
    """Elastic, preload P and 2P released by half, free bottom (the column lets go)."""
    return [_run(**{"history.preload": p, "history.release": 0.5, "history.bottom": "free"})
            for p in (0.05, 0.1)]


def _check_balance(result, tol=1e-8):
    for row in result.history_rows():
        assert row["force_balance_error"] < tol, row
    incs = [i for s in result.stages for i in s.increments]
    scale = max(max(abs(i.top_force), abs(i.bottom_force), i.weight) for i in incs)
    for stage in result.stages:
        for inc in stage.increments:  # bookkeeping: top + weight = bottom + wall friction
            total = inc.top_force + inc.weight - inc.bottom_force - inc.wall_friction_force
            assert abs(total) <= 1e-8 * scale


def test_support_without_preload_and_weight_takes_todays_path():
    case = _case(**{"history.bottom": "support", "history.preload": 0.0})
    assert not hfem.history_given(case)
    today = mobilization.fem_mobilization(case)
    assert isinstance(today, mobilization.FemMobilization)
    # the release fraction means nothing without a preload: bit-identical
    again = _run(**{"history.release": 0.3})
    assert again.sigma_load == today.sigma_load and again.steps == today.steps
    friction = sum(today.wall["friction_force"])
    assert today.force == pytest.approx(0.010 * AREA + friction, rel=1e-8)


def test_weightless_elastic_free_bottom_is_homogeneous_in_the_preload(partial):
    a, b = partial
    assert not a.held and not b.held and a.sigma_load == b.sigma_load == 0.0
    assert a.failed_stage == b.failed_stage == "free"
    # elastic + Coulomb has no other scale: every stage's forces double, and the column
    # lets go at the same fraction of the support removal
    for ra, rb in zip(a.history_rows(), b.history_rows(), strict=True):
        for key in ("top_stress", "bottom_reaction", "wall_normal_force",
                    "wall_friction_force"):
            assert rb[key] == pytest.approx(2 * ra[key], rel=1e-6, abs=1e-9), (ra["stage"], key)
        assert rb["reached"] == ra["reached"]
    # it lets go where Janssen's support model says a top stress p' needs a bottom stress
    # p' exp(-2 mu K L / R): the bottom reaction at the last converged increment is near it
    p_rel, K = 0.025, 0.32 / 0.68
    needed = p_rel * math.exp(-2 * 0.36 * K * 150 / 37.5) * AREA
    assert a.history_rows()[-1]["bottom_reaction"] == pytest.approx(needed, rel=0.1)
    _check_balance(a)
    assert a.locked_in_wall_normal_force > 0  # preload and mu > 0: locked in after release


def test_full_release_elastic_free_bottom_slides_at_zero_force():
    results = [_run(**{"history.preload": p, "history.bottom": "free"}) for p in (0.05, 0.1)]
    for r in results:
        # elastic unloading keeps sigma_r / sigma_z at the loading ratio: like Janssen's
        # sigma_U = 0 the whole column unloads, the wall opens, nothing is locked in
        assert not r.held and r.slides_at_zero_force and r.sigma_load == 0.0
        assert abs(r.locked_in_wall_normal_force) < 1e-9 * 0.05 * AREA
        _check_balance(r)
    assert results[1].sigma_load == 2 * results[0].sigma_load


def test_no_preload_free_bottom_slides_at_zero_force():
    r = _run(**{"history.bottom": "free"})
    assert not r.held and r.slides_at_zero_force and r.sigma_load == 0.0 and r.force == 0.0
    d = r.to_dict()
    assert d["held"] is False and d["not_held"]["reason"] == "slides at zero force"


@pytest.mark.parametrize("release", [1.0, 0.5])
def test_frictionless_wall_locks_nothing_in(release):
    r = _run(**{"wall.mu": 0.0, "history.preload": 0.05, "history.release": release,
                "history.bottom": "free"})
    assert r.sigma_load == 0.0
    preload = r.history_rows()[0]
    # no friction: the bottom carries all of the top force (a physical check)
    assert preload["wall_friction_force"] == 0.0
    assert preload["bottom_reaction"] == pytest.approx(0.05 * AREA, rel=1e-10)
    if release == 1.0:
        assert r.slides_at_zero_force and abs(r.locked_in_wall_normal_force) < 1e-9 * 0.05 * AREA
    else:
        assert not r.held  # the stress left on top pushes it out of the tube
        assert not r.slides_at_zero_force and "Coulomb capacity" in r.stages[-1].message


def test_weighted_column_with_free_bottom_falls_out():
    r = _run(**{"material.unit_weight": WEIGHT, "history.preload": 0.05,
                "history.bottom": "free"})
    assert not r.held and r.failed_stage == "free" and r.sigma_load == 0.0
    fill = r.history_rows()[0]
    assert fill["stage"] == "fill"
    # the fill stage: the weight is carried by the bottom support and the wall friction
    assert fill["weight"] == pytest.approx(6.766e-6 * 150 * AREA, rel=1e-3)
    assert fill["bottom_reaction"] + fill["wall_friction_force"] == pytest.approx(
        fill["weight"], rel=1e-10)
    assert 0 < fill["bottom_reaction"] < fill["weight"]
    d = r.to_dict()
    assert d["held"] is False and d["not_held"]["stage"] == "free"


def test_cli_reports_a_column_that_is_not_held(cli):
    args = ["mobilize", "--method", "fem", "--json"]
    for key, value in {**COARSE, "history.preload": "0.05 MPa", "history.release": 0.5,
                       "history.bottom": "free"}.items():
        args += ["--set", f"{key}={value}"]
    code, out, err = cli(*args)
    assert code == 0, err
    data = json.loads(out)
    assert data["held"] is False and data["sigma_load"] == 0.0
    assert "not held" in err and "'free'" in err
    assert [r["stage"] for r in data["history"]] == ["preload", "release", "free"]
    assert set(data["history"][0]) >= {"stage", "top_stress", "bottom_reaction",
                                      "wall_normal_force", "wall_friction_force"}
    assert data["locked_in_wall_normal_force"] > 0


@pytest.fixture(scope="module")
def cap_runs():
    cap = {"material.model": "cap"}
    by_preload = [_run(**cap, **{"history.preload": p}) for p in (0.0125, 0.025, 0.05)]
    short = _run(**cap, **{"history.preload": 0.05, "column.length": "75 mm", "mesh.nz": 8})
    return by_preload, short


def test_cap_grows_with_preload_and_length_and_keeps_plastic_strain(cap_runs):
    by_preload, short = cap_runs
    values = [r.sigma_load for r in by_preload]
    assert values[0] < values[1] < values[2]
    assert short.sigma_load < by_preload[-1].sigma_load
    for r in by_preload:
        assert r.plastic_strain_after_release > 0
        _check_balance(r)
    # preloaded beyond the onset stress, the cap column reloads elastically: it needs the
    # elastic column's force, not the virgin cap's (about 0.7 of it)
    elastic = _run(**{"history.preload": 0.0})
    virgin = _run(**{"material.model": "cap"})
    assert by_preload[-1].sigma_load == pytest.approx(elastic.sigma_load, rel=0.01)
    assert virgin.sigma_load < 0.8 * by_preload[-1].sigma_load


@pytest.mark.slow
def test_reference_mesh_cap_history():
    r = mobilization.fem_mobilization(load_case().with_overrides(
        {"history.preload": 0.05, "history.release": 0.5}))
    assert r.held and r.sigma_load > 0 and r.locked_in_wall_normal_force > 0
    _check_balance(r)
