"""The locked-in lateral stress of a confined slice against the material point driver."""

import math

import numpy as np
import pytest

from granucol import constitutive
from granucol.cases import load_case
from granucol.constitutive.driver import STRAIN, STRESS, Segment, oedometer, run_path
from granucol.mobilization.history.locked_in import (
    cone_bounds,
    lateral_rule,
    oedometer_unloading,
)

P = 0.1


def _case(**over):
    return load_case().with_overrides(over)


@pytest.mark.parametrize(
    "phi, nu",
    [
        ("37 deg", 0.1),
        ("37 deg", 0.15),
        ("37 deg", 0.2),
        ("37 deg", 0.25),
        ("37 deg", 0.32),
        ("30 deg", 0.1),
        ("33 deg", 0.2),
    ],
)
def test_unloading_closed_form_is_the_oedometer_of_the_material_point(phi, nu):
    """sigma_r = max(K_L p - K_e (p - sigma_z), a sigma_z), min A sigma_z: the driver's
    unloading leg (elastic, then the active cone for nu = 0.32, the passive cone for
    phi < 36.87 deg)."""
    case = _case(**{"material.nu": nu, "material.phi": phi})
    point = oedometer(constitutive.from_case(case), P, 50)
    rule = lateral_rule(case, P, "oedometer", 50)
    unload = -point.stress[50:]
    predicted = oedometer_unloading(rule, P, unload[:, 1])
    assert np.max(np.abs(predicted - unload[:, 0])) <= 1e-12 * P
    K_e = nu / (1 - nu)
    assert rule.K_e == pytest.approx(K_e, rel=1e-14)
    # the elastic part by itself: d sigma_r = K_e d sigma_z
    assert unload[1, 0] - unload[0, 0] == pytest.approx(
        K_e * (unload[1, 1] - unload[0, 1]), rel=1e-9
    )


def test_cone_bounds_closed_forms():
    """Active a = (1 - sqrt3 alpha)/(1 + 2 sqrt3 alpha) = 0.2486 at 37 deg (outer cone); no
    passive bound where 2 sqrt3 alpha > 1; A = 7 at 30 deg."""
    alpha37, _ = constitutive.drucker_prager_constants(math.radians(37.0), 0.0)
    (a, b), passive = cone_bounds(alpha37)
    assert a == pytest.approx(0.24858, abs=1e-5) and b == 0.0 and passive is None
    assert 2 * math.sqrt(3) * alpha37 > 1
    alpha30, _ = constitutive.drucker_prager_constants(math.radians(30.0), 0.0)
    (A, B) = cone_bounds(alpha30)[1]
    assert A == pytest.approx(7.0, rel=1e-12) and B == 0.0
    # on the bounds the cone function is zero: sqrt(J2) = alpha I1 (compression-positive)
    for alpha, ratio in ((alpha37, a), (alpha30, A)):
        sz, sr = 1.0, ratio
        assert abs(sz - sr) / math.sqrt(3) == pytest.approx(alpha * (sz + 2 * sr), rel=1e-12)


def test_active_cone_met_where_the_closed_form_says():
    """nu = 0.32: the elastic line meets a at sigma_z = p (K_L - K_e) / (a - K_e)."""
    case = _case(**{"material.nu": 0.32})
    rule = lateral_rule(case, P, "oedometer", 50)
    K_L, K_e, a = rule.K_L(P), rule.K_e, rule.active[0]
    s_cone = P * (K_L - K_e) / (a - K_e)
    assert 0.6 * P < s_cone < 0.65 * P
    above, below = 1.0001 * s_cone, 0.9999 * s_cone
    assert oedometer_unloading(rule, P, above) > a * above
    assert oedometer_unloading(rule, P, below) == pytest.approx(a * below, rel=1e-12)


@pytest.mark.parametrize("nu", [0.15, 0.32])
def test_wall_loading_curve_is_the_point_sheared_to_the_coulomb_limit(nu):
    """The "wall" curve: a confined point with tau = mu sigma_r at the end; with mu = 0 it
    is the oedometer's."""
    case = _case(**{"material.nu": nu})
    rule = lateral_rule(case, P, "wall", 50)
    K = rule.K_L(P)
    mu = case.wall.mu
    path = Segment((0.0, -P, 0.0, mu * K * P), (STRAIN, STRESS, STRAIN, STRESS), 50)
    end = run_path(constitutive.from_case(case), [path]).stress[-1]
    assert -end[0] / P == pytest.approx(K, rel=1e-8)  # its own ratio: the fixed point
    assert end[3] == pytest.approx(mu * (-end[0]), rel=1e-8)  # the Coulomb limit
    oed = lateral_rule(case, P, "oedometer", 50).K_L(P)
    assert 1.03 * oed < K < 1.06 * oed  # the shear raises the cap's ratio by 3-6 %
    frictionless = lateral_rule(_case(**{"material.nu": nu, "wall.mu": 0.0}), P, "wall", 50)
    assert frictionless.K_L(P) == pytest.approx(oed, rel=1e-12)


def test_elastic_rule_locks_nothing_in():
    case = _case(**{"material.model": "elastic", "material.nu": 0.15})
    rule = lateral_rule(case, P)
    K_e = 0.15 / 0.85
    assert rule.K_L(P) == pytest.approx(K_e, rel=1e-9) and rule.active is None
    assert oedometer_unloading(rule, P, 0.0) == pytest.approx(0.0, abs=1e-12 * P)


def test_unknown_loading_path_is_an_input_error():
    from granucol.errors import InputError

    with pytest.raises(InputError, match="wall, oedometer"):
        lateral_rule(_case(), P, "sheared")
