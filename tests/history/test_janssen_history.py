"""Janssen's slice model after a preload and a release: closed forms against the slice ODE."""

import math

import numpy as np
import pytest
from scipy.integrate import solve_ivp

from granucol.cases import load_case
from granucol.mobilization.history import janssen as jh

R, MU, K, KU, GAMMA, L = 37.5, 0.36, 0.47, 0.8, 6.77e-6, 150.0
LAM, LAM_U = R / (2 * MU * K), R / (2 * MU * KU)


def _ode(p0, gamma, rate_sign, lam):
    # d sigma / dz = gamma - (2 / R) tau, tau = rate_sign * sigma * R / (2 lam)
    sol = solve_ivp(lambda z, s: [gamma - rate_sign * s[0] / lam], (0.0, L), [p0],
                    rtol=1e-12, atol=1e-15, dense_output=True)
    return sol.sol


@pytest.mark.parametrize("gamma", [0.0, GAMMA])
def test_loading_and_unloading_profiles_solve_the_slice_equation(gamma):
    z = np.linspace(0.0, L, 31)
    loaded = _ode(0.05, gamma, +1.0, LAM)(z)[0]
    np.testing.assert_allclose(jh.loading_profile(z, 0.05, gamma, LAM), loaded, rtol=1e-9)
    unloaded = _ode(0.01, gamma, -1.0, LAM_U)(z)[0]  # friction reversed: tau = -mu K_u sigma
    np.testing.assert_allclose(jh.unloading_profile(z, 0.01, gamma, LAM_U), unloaded, rtol=1e-9)


def test_reversal_depth_closed_form_weightless():
    p, p_rel = 0.05, 0.02
    z_star = jh.reversal_depth(p, p_rel, 0.0, LAM, LAM_U, 1e6)
    assert z_star == pytest.approx(math.log(p / p_rel) / (1 / LAM + 1 / LAM_U), rel=1e-14)
    # sigma_z is continuous at z*
    assert jh.unloading_profile(z_star, p_rel, 0.0, LAM_U) == pytest.approx(
        jh.loading_profile(z_star, p, 0.0, LAM), rel=1e-12)


def test_reversal_depth_with_weight_is_continuous_and_inside():
    p, p_rel = 0.05, 0.0  # full release: with weight z* is finite
    z_star = jh.reversal_depth(p, p_rel, GAMMA, LAM, LAM_U, 1e4)
    assert 0 < z_star < 1e4
    assert jh.unloading_profile(z_star, p_rel, GAMMA, LAM_U) == pytest.approx(
        jh.loading_profile(z_star, p, GAMMA, LAM), rel=1e-9)


def test_no_release_gives_the_loading_profile():
    z = np.linspace(0.0, L, 11)
    for gamma in (0.0, GAMMA):
        assert jh.reversal_depth(0.05, 0.05, gamma, LAM, LAM_U, L) == 0.0
        np.testing.assert_array_equal(jh.residual_profile(z, 0.05, 0.05, gamma, LAM, LAM_U, L),
                                      jh.loading_profile(z, 0.05, gamma, LAM))
    # and a vanishing release tends to it
    small = jh.residual_profile(z, 0.05, 0.05 * (1 - 1e-9), 0.0, LAM, LAM_U, L)
    np.testing.assert_allclose(small, jh.loading_profile(z, 0.05, 0.0, LAM), rtol=1e-8)


def _case(**over):
    return load_case().with_overrides({"janssen.K": K, **over})


@pytest.mark.parametrize("over", [
    {"history.preload": 0.05, "history.release": 0.6},
    {"history.preload": 0.05, "history.release": 1.0, "material.unit_weight": GAMMA},
    {"history.preload": 0.05, "history.release": 0.3, "material.unit_weight": GAMMA},
])
def test_residual_state_is_in_equilibrium(over):
    h = jh.janssen_history(_case(**over), K_unload=KU)
    area = math.pi * R**2
    # top + weight = bottom + wall friction (friction on the column, + upwards)
    top = h.release_stress * area
    balance = top + h.weight - h.bottom_stress_residual * area - h.wall_friction_force
    assert abs(balance) <= 1e-10 * (top + h.weight + h.bottom_stress_residual * area)
    assert h.locked_in_wall_normal_force > 0
    # wall friction reverses (downwards on the column) above z*, upwards below
    assert np.all(h.tau_residual[h.z < h.z_star] <= 0)
    assert np.all(h.tau_residual[h.z > h.z_star] >= 0)


def test_push_after_history_janssen():
    sup = jh.janssen_history(_case(**{"history.preload": 0.05}))
    # the support model forgets the history (friction fully mobilized at the onset)
    from granucol.mobilization import janssen_mobilization

    assert sup.held and sup.sigma_load == janssen_mobilization(_case())["sigma_load"]
    # free bottom: weightless and fully released -> zero push; otherwise not held
    free = jh.janssen_history(_case(**{"history.preload": 0.05, "history.bottom": "free"}))
    assert not free.held and free.slides_at_zero_force and free.sigma_load == 0.0
    assert np.all(free.sigma_residual == 0.0)  # sigma_U = 0: the degenerate full release
    for over in ({"history.release": 0.5}, {"material.unit_weight": GAMMA}):
        h = jh.janssen_history(_case(**{"history.preload": 0.05, "history.bottom": "free",
                                        **over}))
        assert not h.held and h.sigma_load == 0.0


@pytest.mark.parametrize("over", [{"history.release": 0.5}, {}, {"material.unit_weight": GAMMA}])
def test_janssen_with_a_free_bottom_reports_the_free_bottom_answer(over):
    """With a free bottom the far-end stress is zero, not loading.support: integrating the
    slice equilibrium up from sigma_z(L) = 0 with friction proportional to sigma_z leaves
    sigma_z = 0 (weightless) or negative (weight): no top stress is held, no push is needed."""
    from granucol.mobilization import janssen_mobilization

    case = _case(**{"history.preload": 0.05, "history.bottom": "free", **over})
    r = janssen_mobilization(case)
    assert r["held"] is False and r["sigma_load"] == 0.0 and r["force"] == 0.0
    assert r["support"] == 0.0 and r["bottom"] == "free" and "free bottom" in r["reason"]
    assert r["slides_at_zero_force"] is (not over)  # weightless, fully released
    # the support model of the same case needs a push (what it reported before)
    supported = janssen_mobilization(case.with_overrides({"history.bottom": "support"}))
    assert supported["sigma_load"] > case.loading.support
