"""Drucker-Prager and Drucker-Prager cap: returns, consistent tangents, yield conditions."""

from __future__ import annotations

import math

import numpy as np
import pytest
from hypothesis import HealthCheck, example, given, settings
from hypothesis import strategies as st

from granucol.cases import load_case
from granucol.constitutive import (
    DruckerPrager,
    DruckerPragerCap,
    drucker_prager_constants,
    from_case,
)
from granucol.constitutive.base import (
    REGIME_APEX,
    REGIME_CAP,
    REGIME_CONE,
    REGIME_CORNER,
    REGIME_ELASTIC,
    STATUS_HELD_TANGENT,
    STATUS_ORIGIN_TANGENT,
    invariants,
)
from granucol.constitutive.cap_returns import _cap_residual, _cap_return
from granucol.constitutive.returns import STAGNATION_TOL

PHI = math.radians(37.0)


@pytest.fixture(scope="module")
def cap() -> DruckerPragerCap:
    return from_case(load_case("alumina-pmma"), "cap")  # type: ignore[return-value]


@pytest.fixture(scope="module")
def dp() -> DruckerPrager:
    return from_case(load_case("alumina-pmma"), "drucker-prager")  # type: ignore[return-value]


def fd_tangent(mat, stress, state, dstrain, h=1e-7):
    """Central finite difference of stress_new with respect to the strain increment."""
    n = dstrain.shape[1]
    out = np.zeros((dstrain.shape[0], n, n))
    for j in range(n):
        e = np.zeros(n)
        e[j] = h
        sp, _, _, _ = mat.update(stress, state, dstrain + e)
        sm, _, _, _ = mat.update(stress, state, dstrain - e)
        out[:, :, j] = (sp - sm) / (2 * h)
    return out


def hydro(p: float, ncomp: int = 4) -> np.ndarray:
    s = np.zeros((1, ncomp))
    s[0, :3] = -p
    return s


# ------------------------------------------------------------------ constants


def test_outer_cone_reference_constants():
    alpha, k = drucker_prager_constants(PHI, 0.0, "outer")
    assert alpha == pytest.approx(0.29, abs=0.001)  # thesis 5.2.1: alpha = 0.29, 16.16 deg
    assert math.degrees(math.atan(alpha)) == pytest.approx(16.16, abs=0.02)
    assert k == 0.0
    a_in, _ = drucker_prager_constants(PHI, 0.0, "inner")
    a_ps, _ = drucker_prager_constants(PHI, 0.0, "plane-strain")
    assert a_ps < a_in < alpha
    _, k1 = drucker_prager_constants(PHI, 0.01, "outer")
    assert k1 == pytest.approx(6 * 0.01 * math.cos(PHI) / (math.sqrt(3) * (3 - math.sin(PHI))))


def test_outer_cone_matches_mohr_coulomb_in_triaxial_compression():
    # on the compression meridian the outer cone is the Mohr-Coulomb surface:
    # sigma1/sigma3 = (1 + sin phi)/(1 - sin phi) with c = 0
    from granucol.constitutive.driver import triaxial_failure_stress

    alpha, _ = drucker_prager_constants(PHI, 0.0, "outer")
    q = triaxial_failure_stress(0.05, alpha)
    assert q / 0.05 == pytest.approx((1 + math.sin(PHI)) / (1 - math.sin(PHI)), rel=1e-12)


# ------------------------------------------------------------------ regimes + tangents


def _cap_cases():
    """(name, stress, state [eps_v_p, X, regime], dstrain, expected regime)."""
    s0 = hydro(0.05)
    return [
        ("elastic", s0, [0.0, 0.15, 0], [5e-4, 0.0, 0.0, 0.0], REGIME_ELASTIC),
        ("cap", s0, [0.0, 0.15, 0], [-0.002, -0.004, -0.001, 0.001], REGIME_CAP),
        ("cap-hydrostatic", s0, [0.0, 0.15, 0], [-0.001, -0.001, -0.001, 0.0], REGIME_CAP),
        ("cone", s0, [0.0, 0.6, 0], [0.003, -0.006, 0.003, 0.001], REGIME_CONE),
        ("corner", s0, [0.0, 0.2, 0], [0.006, -0.006, 0.002, 0.001], REGIME_CORNER),
        ("apex", s0, [0.0, 0.15, 0], [0.01, 0.01, 0.01, 0.0], REGIME_APEX),
    ]


@pytest.mark.parametrize("case", _cap_cases(), ids=lambda c: c[0])
def test_cap_consistent_tangent_matches_finite_differences(cap, case):
    _, stress, state, dstrain, regime = case
    state = np.array([state], dtype=float)
    dstrain = np.array([dstrain], dtype=float)
    new, st_new, tangent, _ = cap.update(stress, state, dstrain)
    assert int(st_new[0, 2]) == regime
    fd = fd_tangent(cap, stress, state, dstrain)
    scale = max(np.abs(fd).max(), 1e-12 * cap.E)
    if regime == REGIME_APEX:
        np.testing.assert_allclose(tangent, 0.0, atol=1e-12)
        np.testing.assert_allclose(fd, 0.0, atol=1e-8)
        return
    assert np.abs(tangent - fd).max() <= 1e-6 * scale


@pytest.mark.parametrize(
    "dstrain, regime",
    [
        ([1e-4, 0.0, 0.0, 0.0], REGIME_ELASTIC),
        ([0.003, -0.006, 0.003, 0.001], REGIME_CONE),
        ([0.01, 0.01, 0.01, 0.0], REGIME_APEX),
    ],
)
@pytest.mark.parametrize("ncomp", [4, 6])
def test_drucker_prager_tangent_and_regimes(dp, dstrain, regime, ncomp):
    stress = hydro(0.05, ncomp)
    de = np.zeros((1, ncomp))
    de[0, :4] = dstrain
    if ncomp == 6:
        de[0, 4:] = [0.4 * dstrain[3], -0.3 * dstrain[3]]
    state = dp.initial_state(1)
    new, st_new, tangent, _ = dp.update(stress, state, de)
    assert int(st_new[0, 1]) == regime
    fd = fd_tangent(dp, stress, state, de)
    assert np.abs(tangent - fd).max() <= 1e-6 * max(np.abs(fd).max(), 1.0)
    if regime == REGIME_CONE:
        f = dp.yield_function(new)
        assert abs(f[0]) <= 1e-10 * np.abs(new).max()
    if regime == REGIME_APEX:
        np.testing.assert_allclose(new, 0.0, atol=1e-15)  # cohesionless apex: stress free


def test_cap_tangent_3d(cap):
    stress = np.array([[-0.05, -0.06, -0.045, 0.002, -0.001, 0.003]])
    state = np.array([[0.0, 0.16, 0.0]])
    de = np.array([[-0.002, -0.004, -0.001, 0.001, 0.0005, -0.0007]])
    _, st_new, tangent, _ = cap.update(stress, state, de)
    assert int(st_new[0, 2]) == REGIME_CAP
    fd = fd_tangent(cap, stress, state, de)
    assert np.abs(tangent - fd).max() <= 1e-6 * np.abs(fd).max()


# ------------------------------------------------------------------ yield conditions


def _random_admissible(cap: DruckerPragerCap, rng: np.random.Generator, n: int):
    """Random stresses inside cone and cap, random cap positions X in [0, 0.6] MPa."""
    X = rng.uniform(0.0, 0.6, n)
    L = cap.cap.L(X)
    xi = rng.uniform(0.0, 1.0, n) * X
    t_cone = cap.k + cap.alpha * xi
    t_cap = np.sqrt(np.maximum((X - L) ** 2 - (xi - L) ** 2, 0.0)) / cap.R
    t_max = np.where(xi <= L, t_cone, t_cap)
    t = rng.uniform(0.0, 1.0, n) * t_max
    direction = rng.normal(size=(n, 4))
    direction[:, :3] -= direction[:, :3].mean(axis=1, keepdims=True)
    _, td, _ = invariants(direction)
    s = direction * (t / td)[:, None]
    s[:, :3] -= xi[:, None] / 3.0
    state = np.column_stack([np.zeros(n), X, np.zeros(n)])
    return s, state


def _check_admissible(cap, new, st_new, tol=STAGNATION_TOL):
    """Inside or on the surfaces, and on one after a plastic return, to ``tol`` of the stress.

    The default is the local solve's own contract: it accepts a residual of
    ``STAGNATION_TOL`` (1e-9) once its bracket has collapsed to round-off (the example of
    the hypothesis test below: a cap return at X = 8.6 MPa, a 5 % strain increment, ends
    1.3e-10 inside the cap).
    """
    assert np.all(np.isfinite(new)) and np.all(np.isfinite(st_new))
    f_cone, f_cap = cap.yield_functions(new, st_new[:, 1])
    i1, t, _ = invariants(new)
    scale = np.abs(i1) + t + 1e-300
    assert np.all(f_cone <= tol * scale + 1e-15)
    assert np.all(f_cap <= tol * scale + 1e-15)
    assert np.all(st_new[:, 1] >= 0.0)  # the cap never retreats past the origin
    plastic = st_new[:, 2] != REGIME_ELASTIC
    # on a plastic return the stress lies ON a surface
    on = np.maximum(f_cone, np.where(np.isfinite(f_cap), f_cap, -np.inf))
    assert np.all(np.abs(on[plastic & (t > 0)]) <= tol * scale[plastic & (t > 0)] + 1e-15)


def test_random_increments_land_on_the_yield_surfaces(cap):
    rng = np.random.default_rng(42)
    stress, state = _random_admissible(cap, rng, 4000)
    de = rng.normal(size=(4000, 4)) * rng.choice([1e-5, 1e-3, 1e-2], size=(4000, 1))
    new, st_new, tangent, _ = cap.update(stress, state, de)
    _check_admissible(cap, new, st_new)
    codes = set(np.unique(st_new[:, 2]).astype(int))
    assert codes == {0, 1, 2, 3, 4}  # every regime visited
    assert np.all(np.isfinite(tangent))


@settings(
    max_examples=60, deadline=None, suppress_health_check=[HealthCheck.function_scoped_fixture]
)
@given(
    seed=st.integers(0, 2**32 - 1),
    magnitude=st.floats(1e-8, 5e-2),
    steps=st.integers(1, 4),
)
@example(seed=1805174, magnitude=0.049999999999999996, steps=3)  # the cap at X = 8.6 MPa
def test_hypothesis_random_paths_stay_admissible(cap, seed, magnitude, steps):
    rng = np.random.default_rng(seed)
    stress, state = _random_admissible(cap, rng, 16)
    for _ in range(steps):
        de = rng.normal(size=(16, 4)) * magnitude
        stress, state, tangent, _ = cap.update(stress, state, de)
        _check_admissible(cap, stress, state)
        assert np.all(np.isfinite(tangent))


def test_update_does_not_modify_inputs(cap):
    rng = np.random.default_rng(3)
    stress, state = _random_admissible(cap, rng, 50)
    de = rng.normal(size=(50, 4)) * 1e-3
    copies = stress.copy(), state.copy(), de.copy()
    cap.update(stress, state, de)
    for a, b in zip((stress, state, de), copies, strict=True):
        np.testing.assert_array_equal(a, b)


# ------------------------------------------------------------------ local Newton


def test_local_solve_converges_at_least_quadratically(cap):
    """The cap return's residual ``r`` (eq 5.25 at the iterate, :func:`_cap_residual`) after
    each evaluation of the local solve (budgets 1, 2, ...: an unconverged return keeps its
    last iterate): down to 1e-14 of the trial stress within 6 evaluations, at the cubic
    rate of Halley's steps, ``e_{k+1} <= C e_k^3``, above round-off."""
    stress = hydro(0.05)
    de = np.array([[-0.004, -0.012, -0.002, 0.003]])
    i1, t_tr, _ = invariants(stress + de @ cap.elastic_tangent(4).T)
    xi_tr, t_tr = float(-i1[0]), float(t_tr[0])
    X_n, p = 0.15, cap.cap
    scale = xi_tr + t_tr
    history = []
    for budget in range(1, 11):
        ret = _cap_return(xi_tr, t_tr, X_n, cap.K, cap.G, p.alpha, p.k, p.R, p.W, p.D, budget,
                          True)  # fmt: skip
        dX = ret[7] - X_n
        r = _cap_residual(dX, xi_tr - p.L(X_n), X_n - p.L(X_n), t_tr,
                          math.exp(-p.D * X_n / 3.0), cap.K, cap.G, p.R, p.W, p.D, p.dL)[0]
        history.append(abs(r) / scale)
        if ret[8]:
            break
    assert ret[8] and len(history) <= 6 and history[-1] <= 1e-14, history
    pairs = [(a, b) for a, b in zip(history[:-1], history[1:], strict=True)
             if a < 0.05 and b > 1e-15]  # fmt: skip
    assert len(pairs) >= 2, history
    for a, b in pairs:
        assert b <= 30.0 * a**3, history


def test_cone_return_keeps_the_cap_behind_the_origin(cap):
    # large dilatant shear from a lightly consolidated state: the cap retreats to L = 0
    stress = hydro(0.01)
    state = np.array([[0.0, 0.03, 0.0]])
    de = np.array([[0.05, -0.02, 0.05, 0.04]])
    new, st_new, _, _ = cap.update(stress, state, de)
    assert st_new[0, 1] == pytest.approx(cap.cap.x_min)
    np.testing.assert_allclose(new, 0.0, atol=1e-14)  # c = 0: only the origin is admissible


@pytest.mark.parametrize(
    "state, dstrain, regime",
    [
        ([0.0, 0.15, 0.0], [-0.002, -0.004, -0.001, 0.001], REGIME_CAP),
        ([0.0, 0.6, 0.0], [0.003, -0.006, 0.003, 0.001], REGIME_CONE),
    ],
)
def test_thesis_continuum_tangent_is_the_small_step_limit(cap, state, dstrain, regime):
    """cap-thesis returns the continuum tangent: the limit of the algorithmic one as de -> 0."""
    thesis = from_case(load_case("alumina-pmma"), "cap-thesis")
    s0 = hydro(0.05)
    st0 = np.array([state])
    de = np.array([dstrain])
    s1, st1, _, _ = cap.update(s0, st0, de)
    _, a, d_alg, _ = cap.update(s1, st1, 1e-7 * de)
    _, b, d_con, _ = thesis.update(s1, st1, 1e-7 * de)
    assert int(a[0, 2]) == int(b[0, 2]) == regime
    assert np.abs(d_alg - d_con).max() <= 1e-3 * np.abs(d_alg).max()


def test_cohesion_and_initial_cap():
    """c > 0 (k > 0, apex in tension, cap limit X >= R k) and X0 > 0: same guarantees."""
    case = load_case("alumina-pmma", {"material.cohesion": "0.01 MPa", "material.cap.X0": "0.3"})
    mat = from_case(case, "cap")
    assert mat.k > 0 and mat.initial_state(1)[0, 1] == pytest.approx(0.3)
    rng = np.random.default_rng(5)
    stress, state = _random_admissible(mat, rng, 2000)
    state[:, 1] = np.maximum(state[:, 1], mat.cap.x_min)
    de = rng.normal(size=(2000, 4)) * rng.choice([1e-5, 1e-3, 1e-2], size=(2000, 1))
    new, st_new, tangent, _ = mat.update(stress, state, de)
    _check_admissible(mat, new, st_new)
    assert np.all(st_new[:, 1] >= mat.cap.x_min)
    for code in range(5):
        idx = np.flatnonzero(st_new[:, 2] == code)[:5]
        assert idx.size
        fd = fd_tangent(mat, stress[idx], state[idx], de[idx])
        assert np.abs(fd - tangent[idx]).max() <= 1e-6 * max(np.abs(fd).max(), 1.0)
    # hydrostatic loading is elastic until the cap at X0 = 0.3 (p = 0.1)
    from granucol.constitutive.driver import hydrostatic

    res = hydrostatic(mat, 0.15, 30)
    p = -res.I1[:31] / 3
    assert set(np.array(res.regime[:31])[p < 0.1 - 1e-9]) == {"elastic"}
    assert set(np.array(res.regime[:31])[p > 0.1 + 1e-9]) == {"cap"}


def test_apex_tangent_is_exactly_zero():
    """At the stress-free apex of a cohesionless cone the consistent tangent is zero (no
    patch in the material: the FE solver floors its Newton matrix, docs/fem.md)."""
    mat = from_case(load_case("alumina-pmma"), "cap")
    de = np.array([[0.01, 0.01, 0.01, 0.0]])
    stress = hydro(0.05)
    state = np.array([[0.0, 0.15, 0.0]])
    _, st_new, d0, status = mat.update(stress, state, de)
    assert int(st_new[0, 2]) == REGIME_APEX and status[0] == 0
    np.testing.assert_array_equal(d0, 0.0)
    assert not hasattr(mat, "apex_stiffness")


@pytest.mark.parametrize(("x_max", "magnitude"), [(0.6, 0.5), (1e-9, 1e-9), (5000.0, 0.5)])
def test_thesis_cap_random_increments_stay_admissible(x_max, magnitude):
    """cap-thesis from random admissible states with large (tension) increments, at the
    reference scale, at 1e-9 MPa and where the hardening saturates (5000 MPa): finite, no
    floating-point warnings, and no stress beyond the apex (the linearized corner of a tension
    trial once landed at I1 > 0 with sqrt(J2) = 0, 29 % outside the cone)."""
    import warnings

    thesis = from_case(load_case("alumina-pmma"), "cap-thesis")
    rng = np.random.default_rng(1)
    stress, state = _random_admissible(thesis, rng, 2000)
    stress *= x_max / 0.6
    state[:, 1] *= x_max / 0.6
    de = rng.normal(size=(2000, 4)) * magnitude
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        new, st_new, tangent, _ = thesis.update(stress, state, de)
    assert np.all(np.isfinite(new)) and np.all(np.isfinite(tangent))
    f_cone, f_cap = thesis.yield_functions(new, st_new[:, 1])
    i1, t, _ = invariants(new)
    scale = np.abs(i1) + t + 1e-300
    assert np.all(f_cone <= 1e-10 * scale)
    # the regula falsi stops at 0.1 % of the cone strength (CONV)
    assert np.all(np.where(np.isfinite(f_cap), f_cap, -1.0) <= 1e-3 * scale)
    assert np.all(st_new[:, 1] >= 0.0)


def _continued_tangent_check(mat, stress, state, de, h=1e-9):
    """After a plastic step ``de``, the prediction at a zero increment keeps the stress and
    returns the tangent of continued loading: a forward difference along ``de``."""
    s1, st1, _, _ = mat.update(stress, state, de)
    s0, st0, d0, status = mat.update(s1, st1, np.zeros_like(de), "prediction")
    np.testing.assert_array_equal(s0, s1)
    assert np.all(status & STATUS_HELD_TANGENT)
    direction = de / np.linalg.norm(de, axis=1, keepdims=True)
    sp, _, _, _ = mat.update(s1, st1, h * direction)
    forward = (sp - s1) / h
    predicted = np.einsum("nij,nj->ni", d0, direction)
    scale = np.abs(mat.elastic_tangent(4)).max()
    assert np.abs(forward - predicted).max() <= 1e-5 * scale
    # the consistent tangent of the zero increment is the elastic one (the derivative for
    # unloading), which is far off for continued loading
    _, _, d_c, status_c = mat.update(s1, st1, np.zeros_like(de), "consistent")
    np.testing.assert_allclose(d_c[0], mat.elastic_tangent(4), rtol=1e-12, atol=1e-12)
    assert status_c[0] == 0
    elastic = direction @ mat.elastic_tangent(4).T
    assert np.abs(forward - elastic).max() > 1e-2 * scale
    # the prediction depends on the start only, not on the increment it is asked with
    _, _, d_p, _ = mat.update(s1, st1, 0.5 * de, "prediction")
    np.testing.assert_allclose(d_p, d0, rtol=0, atol=1e-12 * scale)
    return st1, st0


@pytest.mark.parametrize(
    ("regime", "X", "de"),
    [
        (REGIME_CAP, 0.4, [0.0, 0.0, 0.0, 0.02]),
        (REGIME_CONE, 0.6, [1e-3, 1e-3, 1e-3, 0.01]),
        (REGIME_CORNER, 0.6, [0.0, 0.0, 0.0, 0.04]),
    ],
)
def test_prediction_continues_the_last_regime(cap, regime, X, de):
    """At dstrain = 0 a point left on the yield surface sits on a kink of the update; the
    prediction operator (what the solver asks for at the first iterate of an increment) is
    the tangent of the regime of the last step, checked against a one-sided difference for
    continued loading; the state is unchanged but for the regime of this (elastic) update."""
    state = np.array([[0.0, X, 0.0]])
    st1, st0 = _continued_tangent_check(cap, hydro(0.1), state, np.array([de]))
    assert int(st1[0, 2]) == regime and int(st0[0, 2]) == REGIME_ELASTIC
    np.testing.assert_array_equal(st0[:, :2], st1[:, :2])


def test_prediction_at_the_cap_origin():
    """X0 = 0, c = 0: no elastic domain, so the stress-free start is cap loading for any
    compression; its prediction operator is the cap's for hydrostatic compression (what the
    FE system's contact scales and first iterate need: not the elastic tangent)."""
    mat = from_case(load_case("alumina-pmma", {"material.cap.X0": 0.0}), "cap")
    assert mat.X0 == 0.0 and mat.k == 0.0
    z = np.zeros((1, 4))
    _, st0, d0, status = mat.update(z, mat.initial_state(1), z, "prediction")
    assert status[0] & STATUS_ORIGIN_TANGENT
    assert int(st0[0, 2]) == REGIME_ELASTIC  # the stress-free state is kept
    h = 1e-6
    de = h * np.array([[-1.0, -1.0, -1.0, 0.0]])
    sp, stp, _, _ = mat.update(z, mat.initial_state(1), de)
    assert int(stp[0, 2]) == REGIME_CAP
    np.testing.assert_allclose(d0[0] @ de[0], sp[0], rtol=1e-5)
