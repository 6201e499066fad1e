"""The slice model with the locked-in lateral stress: closed forms, force balance, and the
held free-bottom column against the FE history."""

import math

import numpy as np
import pytest

from granucol import janssen, mobilization
from granucol.cases import load_case
from granucol.mobilization.history.locked_in import LateralRule
from granucol.mobilization.history.slices import slice_history

R, L, MU, P = 37.5, 150.0, 0.36, 0.1
AREA = math.pi * R**2
FREE = {"history.bottom": "free", "history.preload": P, "history.release": 1.0}
COARSE = {"mesh.nr": 8, "mesh.nz": 16}


def _linear(K_L: float, K_e: float) -> LateralRule:
    """A rule with the constant loading ratio K_L (no cone): the closed forms' rule."""
    return LateralRule(K_e, np.array([0.0, 1.0]), np.array([0.0, K_L]))


def _case(**over):
    return load_case().with_overrides(over)


def _held_stress(K_L: float, K_e: float, length: float = L) -> float:
    """The push of a weightless column released fully with a free bottom."""
    return P * (1.0 - math.exp(-2.0 * MU * (K_L - K_e) * length / R))


@pytest.mark.parametrize("K_L, K_e", [(0.34, 0.18), (0.33, 0.25), (0.47, 0.25)])
def test_held_column_closed_form(K_L, K_e):
    """Loading p exp(-z/lam); the free end's zone sigma_L(z) - sigma_L(L) exp(k K_e (L - z))
    (k = 2 mu / R); the push p [1 - exp(-2 mu (K_L - K_e) L / R)]."""
    s = slice_history(_case(**FREE), rule=_linear(K_L, K_e))
    assert s.held and not s.slides_at_zero_force
    assert s.sigma_load == pytest.approx(_held_stress(K_L, K_e), rel=1e-6)
    k, z = 2 * MU / R, s.z
    loaded = P * np.exp(-k * K_L * z)
    np.testing.assert_allclose(s.profiles["preload"]["sigma_z"], loaded, rtol=1e-6)
    below = z >= s.z_free
    free = loaded - loaded[-1] * np.exp(k * K_e * (L - z))
    np.testing.assert_allclose(
        s.profiles["free"]["sigma_z"][below], free[below], rtol=1e-5, atol=1e-9 * P
    )
    # the locked-in radial stress at the free end: (K_L - K_e) sigma_L(L)
    assert s.profiles["free"]["sigma_r"][-1] == pytest.approx((K_L - K_e) * loaded[-1], rel=1e-6)
    # weightless and released fully: the release's profile in its zone
    upper = z < (s.z_release if s.z_release is not None else L + 1)
    release = P * (K_L - K_e) / (K_L + K_e) * (np.exp(k * K_e * z) - np.exp(-k * K_L * z))
    np.testing.assert_allclose(
        s.profiles["release"]["sigma_z"][upper], release[upper], rtol=1e-5, atol=1e-9 * P
    )


@pytest.mark.parametrize("length", [150.0, 300.0])
def test_a_partial_release_is_held_where_the_closed_form_says(length):
    """Held iff release >= exp(-2 mu (K_L - K_e) L / R); the push does not depend on it."""
    K_L, K_e = 0.34, 0.18
    edge = math.exp(-2 * MU * (K_L - K_e) * length / R)
    for release, held in ((edge + 0.01, True), (edge - 0.01, False)):
        s = slice_history(
            _case(**{**FREE, "history.release": release, "column.length": length}),
            rule=_linear(K_L, K_e),
        )
        assert s.held is held
        if held:
            assert s.sigma_load == pytest.approx(_held_stress(K_L, K_e, length), rel=1e-6)


@pytest.mark.parametrize("direction", ["down", "up"])
@pytest.mark.parametrize("gamma", [0.0, 6.9e-6])
@pytest.mark.parametrize("over", [{}, {"history.preload": 0.05, "history.release": 0.5}])
def test_elastic_support_model_is_janssen(over, gamma, direction):
    """Elastic: sigma_r = K_e sigma_z on every branch, so the push is eq 6.7 (with the
    weight, both directions) with K_e, whatever the history."""
    case = _case(
        **{
            "material.model": "elastic",
            "material.unit_weight": gamma,
            "loading.direction": direction,
            **over,
        }
    )
    s = slice_history(case)
    K = 0.32 / 0.68
    expected = janssen.mobilization_stress(0.010, gamma, K, MU, R, L, direction)
    assert s.held and s.sigma_load == pytest.approx(expected, rel=1e-6)


def test_force_balance_of_the_held_column_converges():
    """top force = wall shear integral + bottom force (0: free) after each stage; the
    error is the trapezoid's over the jumps of the shear, O(h)."""
    case = _case(**{**FREE, "material.nu": 0.15})
    errors = []
    for points in (2001, 8001):
        s = slice_history(case, points=points)
        assert s.held
        for stage in s.stages:
            top, bottom = stage.top_stress * AREA, stage.bottom_stress * AREA
            errors.append(abs(top - bottom - stage.wall_friction_force) / (P * AREA))
        push = s.stages[-1]
        assert push.stage == "push" and push.bottom_stress == 0.0
        assert push.wall_friction_force == pytest.approx(MU * push.wall_normal_force, rel=1e-12)
    coarse, fine = max(errors[:4]), max(errors[4:])
    assert coarse < 1e-3 and fine < 0.35 * coarse


@pytest.fixture(scope="module")
def fe_and_slices():
    out = {}
    for nu in (0.1, 0.15, 0.2):
        case = _case(**FREE, **COARSE, **{"material.nu": nu})
        out[nu] = (mobilization.fem_mobilization(case), slice_history(case))
    return out


@pytest.mark.parametrize("nu", [0.1, 0.15, 0.2])
def test_held_free_bottom_column_fe_within_10_percent_of_the_slice_model(fe_and_slices, nu):
    """nu_ur <= 0.2: held by both, F_mob within 10 % (measured 0.26 %, 0.82 %, 3.4 %), and
    the slice model's number the closed form of its own K_L, K_e to 1 %."""
    fe, s = fe_and_slices[nu]
    assert fe.held and s.held
    assert fe.force == pytest.approx(s.force, rel=0.10)
    assert s.sigma_load == pytest.approx(_held_stress(s.K_L, s.K_e), rel=0.01)
    # the FE push: its top force is all wall friction (nothing on the free bottom)
    push = fe.history_rows()[-1]
    assert push["stage"] == "push" and abs(push["bottom_reaction"]) <= 1e-9 * fe.force
    assert fe.force == pytest.approx(sum(fe.wall["friction_force"]), rel=1e-6)
    assert fe.force_balance_error < 1e-6


@pytest.mark.parametrize("release", [0.5, 1.0])
def test_nu_032_is_not_held_by_either(release):
    case = _case(**{**FREE, **COARSE, "history.release": release})
    fe, s = mobilization.fem_mobilization(case), slice_history(case)
    assert not fe.held and not s.held and fe.sigma_load == s.sigma_load == 0.0
    assert fe.slides_at_zero_force is s.slides_at_zero_force is (release == 1.0)
    assert s.locked_in_ratio == 0.0  # K_e = 0.47 > K_L: unloads to the cone and to zero


def test_a_passive_cone_bound_leaves_the_free_end_nothing():
    """phi = 36 deg (2 sqrt3 alpha < 1): sigma_r <= A sigma_z, so sigma_z = 0 at the free
    end carries no radial stress and the slice equation's only solution from it is zero."""
    s = slice_history(_case(**{**FREE, "material.nu": 0.15, "material.phi": "36 deg"}))
    assert s.passive_ratio is not None and s.passive_ratio > 50
    assert not s.held and s.slides_at_zero_force


@pytest.mark.parametrize("preload", [0.1, 0.0])
def test_with_weight_the_preloaded_column_is_held_and_the_filled_one_falls_out(preload):
    """0.69 g/cm^3: after the preload the locked-in friction mu c at the free end exceeds
    the weight (FE within 10 % of the slice model, measured 0.991); after the fill alone
    it does not (tension at the free end: not held by either)."""
    over = {
        **FREE,
        **COARSE,
        "material.nu": 0.15,
        "history.preload": preload,
        "material.unit_weight": "0.69 g/cm^3",
    }
    fe, s = mobilization.fem_mobilization(_case(**over)), slice_history(_case(**over))
    assert fe.held is s.held is (preload > 0)
    if preload:
        assert fe.force == pytest.approx(s.force, rel=0.10)
        assert fe.force_balance_error < 1e-6
