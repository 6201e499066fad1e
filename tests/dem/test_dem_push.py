"""The top push (loading.direction = down), the load history and the quasi-static check, on
small columns (R = 12 mm, d = 6 mm, about 80-110 grains)."""

import json
import math

import numpy as np
import pytest
from dem_cases import small_case

from granucol import dem
from granucol.cli import run

pytestmark = pytest.mark.usefixtures("lammps_available")

SUPPORT = 0.001  # MPa
DOWN = {"column__length": "40 mm", "loading__direction": "down",
        "history__bottom": "support", "loading__support": f"{SUPPORT} MPa"}
#: one push speed for both (the default speed grows with the preload)
SPEED = 4.0  # mm/s


@pytest.fixture(scope="module")
def pushed():
    return dem.mobilize_case(small_case(**DOWN), speed=SPEED)


@pytest.fixture(scope="module")
def preloaded():
    return dem.mobilize_case(small_case(**DOWN, history__preload="0.002 MPa"), speed=SPEED)


def _check_balance(result):
    engine, _ = result.balance_errors()
    assert engine < 1e-10  # piston + wall + support - weight = sum of forces on the grains
    # piston + weight = wall friction + support, to the inertia of the grains
    static = np.abs(result.static_residual()) / np.maximum(result.piston, result.weight)
    assert np.median(static) < 0.05
    assert result.max_overlap < 0.01


def test_top_push_on_a_constant_support(pushed):
    area = math.pi * 12.0**2
    assert pushed.direction == "down" and pushed.held and pushed.onset is not None
    _check_balance(pushed)
    # the bottom disc is held by the constant support force throughout the push
    assert pushed.top_force == pytest.approx(SUPPORT * area)
    assert np.median(pushed.top) == pytest.approx(SUPPORT * area, rel=0.05)
    # the wall friction resists the push: F = friction + support - weight > support - weight
    assert pushed.force > SUPPORT * area - pushed.weight
    assert np.median(pushed.wall[pushed.onset:]) > 0
    # the piston moves down, the bottom follows once sliding (slip keeps pace)
    after = pushed.displacement[-1] - pushed.displacement[pushed.onset]
    assert pushed.slip[-1] - pushed.slip[pushed.onset] >= 0.8 * after - 0.03
    stages = [h["stage"] for h in pushed.history]
    assert stages == ["seat", "support"]


def test_preload_and_release_before_the_push(pushed, preloaded):
    """The preload is carried by the bottom and the wall, all of it is released, and the
    push then mobilizes the wall as without it. (Whether the released preload locks in a
    larger force is not decided in this tube, four grains wide: seeds 1 and 2 give F_mob =
    3.32 / 2.47 N without the preload and 2.17 / 4.80 N with it; the seed scatter is larger
    than the effect.)"""
    area = math.pi * 12.0**2
    stages = {h["stage"]: h for h in preloaded.history}
    assert list(stages) == ["seat", "preload", "release", "support"]
    pre = stages["preload"]
    assert pre["top_force"] == pytest.approx(0.002 * area)
    # the preload is carried by the bottom and the wall (+ the weight on the bottom)
    assert pre["bottom_reaction"] + pre["wall_friction_force"] == pytest.approx(
        pre["top_force"] + preloaded.weight, rel=0.05)
    assert stages["release"]["top_force"] == 0.0  # release = 1: all of it removed
    _check_balance(preloaded)
    for result in (pushed, preloaded):
        assert result.force > SUPPORT * area - result.weight  # the wall resists the push
        assert result.to_dict()["force_plateau"]


def test_free_bottom_column_that_slides_out_is_not_held():
    result = dem.mobilize_case(small_case(column__length="30 mm", loading__direction="down",
                                          history__bottom="free"), speed=SPEED)
    assert not result.held
    assert result.force == 0.0 and result.sigma_load == 0.0
    removed = result.history[-1]
    assert removed["stage"] == "bottom removed" and removed["bottom_drop"] > 3.0


def test_quasi_static_check_at_two_speeds(tmp_path, capsys):
    code = run(["dem", "mobilize", "--case", "alumina-pmma", "--set", "column.radius=12 mm",
                "--set", "column.length=30 mm", "--set", "history.bottom=free",
                "--set", "loading.direction=up", "--inertial-number", "5e-3",
                "--check-speed", "--json", "--out", str(tmp_path)])
    assert code == 0
    payload = json.loads(capsys.readouterr().out)
    assert payload["reduced"] is False
    assert payload["speed_half"] == pytest.approx(payload["speed"] / 2)
    assert payload["inertial_number"] < 1e-2
    assert payload["inertial_number_half_speed"] < payload["inertial_number"]
    # quasi-static: halving the speed changes F_mob by less than the stick-slip band
    lo, hi = payload["stick_slip_band"]
    assert abs(payload["force_half_speed"] - payload["force"]) <= max(hi - lo, 0.25 * hi)
    assert payload["max_overlap"] < 0.01
    assert (tmp_path / "dem-mobilize.nc").exists()


@pytest.mark.slow
@pytest.mark.long
def test_reference_case_reduced_when_asked(capsys):
    """`granucol dem mobilize --reduce` on the reference case (direction down, constant
    support): the tube scaled down to about 600 grains, a few minutes on one core; its
    force is reported as the reduced column's, only sigma_load is carried over."""
    assert run(["dem", "mobilize", "--reduce", "--json"]) == 0
    payload = json.loads(capsys.readouterr().out)
    assert payload["direction"] == "down" and payload["reduced"] is True
    radius = payload["reduction"]["column.radius"][1]
    assert payload["reduction"]["column.length"][1] / radius == pytest.approx(4.0, rel=0.01)
    assert payload["held"] and payload["sliding"] and payload["max_overlap"] < 0.01
    assert payload["force"] is None and payload["reduced_column_force"] > 0
    assert payload["reduced_column_force"] > payload["support_force"]  # the wall resists
    assert payload["case_force_estimate"] == pytest.approx(
        payload["sigma_load"] * math.pi * 37.5**2)
    assert payload["inertial_number"] < 2e-3
