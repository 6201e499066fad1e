"""Janssen's slice model with a dilating wall: sigma_r = K sigma_z + Delta sigma_r at failure.

Delta sigma_r = 4 G Delta r / D (the ICP expression); the mobilization stress is the closed
form (sigma_sup + Delta sigma_r / K) exp(2 mu K L / R) - Delta sigma_r / K (weightless),
checked against the slice ODE, the force balance of the column and the CLI's JSON.
"""

import json
import math

import numpy as np
import pytest

from granucol import janssen as j
from granucol.cases import load_case
from granucol.cli import run
from granucol.errors import InputError
from granucol.mobilization import janssen_mobilization

R, L, MU = 37.5, 150.0, 0.36
K = 0.32 / 0.68
E, NU = 15.0, 0.32


def test_icp_rise_of_the_reference_tube():
    """4 G Delta r / D with G = E / (2 (1 + nu)) = 5.68 MPa, D = 75 mm: 0.00606 MPa at 0.02 mm."""
    rise = j.icp_stress_rise(E, NU, R, 0.02)
    assert rise == pytest.approx(4 * (15 / 2.64) * 0.02 / 75, rel=1e-14)
    assert round(rise, 5) == 0.00606
    # the cavity's stiffness 2 G / R against the solid cylinder's at a given sigma_z
    assert j.cylinder_stress_rise(E, NU, R, 0.02) / rise == pytest.approx((1 + NU) / (1 - NU))


@pytest.mark.parametrize("gamma", [0.0, 6.8e-6])
@pytest.mark.parametrize("direction", ["down", "up"])
def test_closed_form_against_the_slice_ode(direction, gamma):
    rise = 0.006
    exact = j.mobilization_stress(0.01, gamma, K, MU, R, L, direction, wall_stress_rise=rise)
    ode = j.JanssenColumn(R, K, lambda s: np.full_like(np.asarray(s, float), MU), gamma,
                          wall_stress_rise=rise)  # fmt: skip
    assert not ode.is_constant
    assert ode.mobilization_stress(0.01, L, direction) == pytest.approx(exact, rel=1e-9)
    if gamma == 0.0:  # the form of the issue: a support raised by Delta sigma_r / K
        growth = math.exp(2 * MU * K * L / R)
        assert exact == pytest.approx((0.01 + rise / K) * growth - rise / K, rel=1e-13)


@pytest.mark.parametrize("direction", ["down", "up"])
def test_mobilization_profile_balances_the_dilated_wall_friction(direction):
    gamma, support, rise = 1e-5, 0.004, 0.005
    column = j.JanssenColumn(R, K, MU, gamma, wall_stress_rise=rise)
    load = column.mobilization_stress(support, L, direction)
    z = np.linspace(0.0, L, 3001)
    s = column.mobilization_profile(z, support, L, direction)
    top, bottom = (load, support) if direction == "down" else (support, load)
    assert s[0] == pytest.approx(top, rel=1e-9)
    assert s[-1] == pytest.approx(bottom, rel=1e-9)
    area, perimeter = math.pi * R**2, 2 * math.pi * R
    friction = np.trapezoid(MU * (K * s + rise), z) * perimeter  # tau_w = mu sigma_r
    sign = 1.0 if direction == "down" else -1.0
    balance = top * area + gamma * area * L - bottom * area - sign * friction
    assert abs(balance) < 1e-6 * load * area


def test_rise_zero_is_eq_6_7_bit_for_bit_and_the_profile_without_it_unchanged():
    plain = j.mobilization_stress(0.01, 0.0, K, MU, R, L)
    assert j.mobilization_stress(0.01, 0.0, K, MU, R, L, wall_stress_rise=0.0) == plain
    column = j.JanssenColumn(R, K, MU, wall_stress_rise=0.006)
    z = np.linspace(0, L, 7)
    np.testing.assert_array_equal(column.sigma_z(z, 0.1), j.JanssenColumn(R, K, MU).sigma_z(z, 0.1))


def test_mobilization_grows_monotonically_with_the_dilation_limit():
    base = load_case().with_overrides({"wall.dilation_angle": "15 deg"})
    values = [janssen_mobilization(base.with_overrides({"wall.dilation_limit": dr})).sigma_load
              for dr in (0.0, 0.01, 0.02, 0.05)]  # fmt: skip
    assert values[0] == janssen_mobilization(load_case()).sigma_load
    assert all(b > a for a, b in zip(values, values[1:], strict=False))
    # linear in Delta r: (Delta sigma_r / K)(e^{aL} - 1) with Delta sigma_r proportional to it
    assert values[2] - values[0] == pytest.approx(2 * (values[1] - values[0]), rel=1e-12)
    assert round(values[2], 5) == 0.07584  # 1.96 x the no-dilation 0.03878
    no_angle = base.with_overrides({"wall.dilation_angle": 0.0, "wall.dilation_limit": 0.05})
    assert janssen_mobilization(no_angle).sigma_load == values[0]  # psi = 0: nothing dilates


def test_bounds_with_a_rise_are_the_corners_when_weightless():
    rise = 0.006
    b = j.mobilization_bounds(0.01, 0.0, R, L, (0.30, 0.42), K_range=(0.40, 0.55),
                              wall_stress_rise=rise)  # fmt: skip
    lo = j.mobilization_stress(0.01, 0.0, 0.40, 0.30, R, L, wall_stress_rise=rise)
    hi = j.mobilization_stress(0.01, 0.0, 0.55, 0.42, R, L, wall_stress_rise=rise)
    assert (b.min, b.max) == (lo, hi)
    assert b.at_min == {"mu": 0.30, "K": 0.40} and b.at_max == {"mu": 0.42, "K": 0.55}


def test_cli_json_reports_the_wall_stress_rise(capsys):
    code = run(["mobilize", "--method", "janssen", "--json", "--set", "wall.dilation_angle=15deg",
                "--set", "wall.dilation_limit=0.02mm"])  # fmt: skip
    assert code == 0
    out = json.loads(capsys.readouterr().out)
    dilation = out["dilation"]
    assert dilation["wall_stress_rise"] == pytest.approx(j.icp_stress_rise(E, NU, R, 0.02))
    assert dilation["shear_modulus"] == pytest.approx(E / (2 * (1 + NU)))
    assert (dilation["angle"], dilation["limit"]) == (15.0, 0.02)
    assert run(["mobilize", "--method", "janssen", "--json"]) == 0
    assert "dilation" not in json.loads(capsys.readouterr().out)


@pytest.mark.parametrize("setting, field", [
    ("wall.dilation_angle=90deg", "wall.dilation_angle"),
    ("wall.dilation_limit=-0.01mm", "wall.dilation_limit"),
])  # fmt: skip
def test_bad_dilation_inputs_exit_2_naming_the_key(capsys, setting, field):
    assert run(["mobilize", "--method", "janssen", "--json", "--set", setting]) == 2
    assert field in capsys.readouterr().err


def test_dilation_is_refused_with_a_free_bottom():
    case = load_case().with_overrides({"wall.dilation_angle": 15.0, "wall.dilation_limit": 0.02,
                                       "history.bottom": "free"})  # fmt: skip
    with pytest.raises(InputError) as err:
        janssen_mobilization(case)
    assert err.value.field == "wall.dilation_angle"
