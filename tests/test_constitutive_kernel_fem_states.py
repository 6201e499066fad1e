"""The cap update on states like those of the FE mobilization run.

In the column (case alumina-pmma: X0 = 0, no cohesion) most Gauss points are on the cap: the
uncompacted ones at the stress-free origin (X = 0, every compression is cap loading, the
trial far outside the cap), the others on the cap surface left by the last increment, with
increments from 1e-7 (converged iterations) to a few 1e-3 (first iterates, line-search
trials). On these states the cap return lies on the cap with X consistent with its plastic
volume change, its tangent is the derivative of its stress, its local solve (Halley's method,
``cap_returns._cap_return``) converges within its budget at the rate it claims, and the
compiled and plain-Python runs of the one source agree (stress, state, tangent to 1e-10,
status exactly) for every tangent kind.
"""

from __future__ import annotations

import numpy as np
import pytest

from granucol.cases import load_case
from granucol.constitutive import DruckerPragerCap, cap_returns, from_case, plasticity
from granucol.constitutive.base import REGIME_CAP, REGIME_ELASTIC, failed, invariants

pytest.importorskip("numba")


@pytest.fixture(scope="module")
def cap() -> DruckerPragerCap:
    return from_case(load_case("alumina-pmma"), "cap")  # type: ignore[return-value]


def update(mat, path, stress, state, dstrain, tangent="consistent"):
    with pytest.MonkeyPatch.context() as mp:
        mp.setenv("GRANUCOL_NUMBA", "0" if path == "python" else "1")
        assert (plasticity.kernel_module() is None) == (path == "python")
        return mat.update(stress, state, dstrain, tangent)


def fem_like_states(cap, rng, n):
    """40 % at the origin with X = 0; the others with X in [0.005, 0.03] MPa, on the cap
    (60 %, the regime column says so) or inside it; compressive strain increments of
    log-uniform size in [1e-7, 3e-3] with shear, 10 % zero."""
    X = np.where(rng.random(n) < 0.4, 0.0, rng.uniform(0.005, 0.03, n))
    L = cap.cap.L(X)
    theta = rng.uniform(0.0, 0.5 * np.pi, n)
    inside = np.where(rng.random(n) < 0.6, 1.0, rng.uniform(0.2, 0.95, n))
    xi = L + (X - L) * np.cos(theta) * inside
    t = (X - L) * np.sin(theta) * inside / cap.R
    d = rng.normal(size=(n, 4))
    d[:, :3] -= d[:, :3].mean(axis=1, keepdims=True)
    _, td, _ = invariants(d)
    stress = d * (t / np.where(td > 0, td, 1.0))[:, None]
    stress[:, :3] -= xi[:, None] / 3.0
    regime = np.where((inside == 1.0) & (X > 0), REGIME_CAP, REGIME_ELASTIC)
    state = np.column_stack([-cap.cap.kappa(X), X, regime])
    size = 10.0 ** rng.uniform(-7.0, np.log10(3e-3), n)
    de = rng.normal(size=(n, 4)) * 0.3
    de[:, :3] -= 1.0
    de *= size[:, None]
    de[rng.random(n) < 0.1] = 0.0
    return stress, state, de


def test_compiled_matches_plain_python_on_fem_like_states(cap):
    rng = np.random.default_rng(2024)
    stress, state, de = fem_like_states(cap, rng, 2000)
    for tangent in ("consistent", "prediction", "none"):
        s0, st0, d0, c0 = update(cap, "python", stress, state, de, tangent)
        s1, st1, d1, c1 = update(cap, "numba", stress, state, de, tangent)
        np.testing.assert_array_equal(c1, c0)
        np.testing.assert_array_equal(st1[:, 2], st0[:, 2])
        scale = np.abs(s0).max(axis=1) + 1e-4 * cap.E
        assert np.all(np.abs(s1 - s0).max(axis=1) <= 1e-10 * scale)
        assert np.all(np.abs(st1[:, :2] - st0[:, :2]) <= 1e-10 * np.abs(st0[:, :2]).max())
        if tangent == "none":
            assert d0 is None and d1 is None
        else:
            np.testing.assert_allclose(d1, d0, rtol=0, atol=1e-10 * cap.E)
    assert not failed(c0).any()
    assert np.mean(st0[:, 2] == REGIME_CAP) > 0.6  # mostly cap returns, as in the column


def test_kernel_cap_return_lies_on_the_cap_and_hardens_with_its_compaction(cap):
    rng = np.random.default_rng(7)
    stress, state, de = fem_like_states(cap, rng, 5000)
    s1, st1, _, status = update(cap, "numba", stress, state, de)
    on_cap = st1[:, 2] == REGIME_CAP
    assert on_cap.sum() > 2000 and not failed(status).any()
    _, f_cap = cap.yield_functions(s1[on_cap], st1[on_cap, 1])
    i1, t, _ = invariants(s1[on_cap])
    assert np.all(np.abs(f_cap) <= 1e-12 * (np.abs(i1) + t))
    # hardening law: the plastic volume change is the change of compaction kappa(X)
    d_kappa = cap.cap.kappa(st1[on_cap, 1]) - cap.cap.kappa(state[on_cap, 1])
    d_epv = st1[on_cap, 0] - state[on_cap, 0]
    np.testing.assert_allclose(-d_epv, d_kappa, rtol=1e-9, atol=1e-15)
    assert np.all(st1[on_cap, 1] > state[on_cap, 1])  # cap loading compacts


def test_kernel_tangent_is_the_derivative_of_its_stress_on_fem_like_states(cap):
    """Central differences of the kernel's own stress (step 1e-9 of strain) against its
    consistent tangent, at the points whose regime does not change within the step."""
    rng = np.random.default_rng(11)
    stress, state, de = fem_like_states(cap, rng, 600)
    de[np.abs(de).max(axis=1) < 1e-5] = -1e-4  # away from the kink of a zero increment
    _, st1, tangent, _ = update(cap, "numba", stress, state, de)
    h = 1e-9
    fd = np.zeros_like(tangent)
    same = np.ones(len(de), dtype=bool)
    for j in range(4):
        e = np.zeros(4)
        e[j] = h
        up = update(cap, "numba", stress, state, de + e, "none")
        down = update(cap, "numba", stress, state, de - e, "none")
        fd[:, :, j] = (up.stress - down.stress) / (2 * h)
        same &= (up.state[:, 2] == st1[:, 2]) & (down.state[:, 2] == st1[:, 2])
    assert same.mean() > 0.95 and np.mean(st1[same, 2] == REGIME_CAP) > 0.5
    err = np.abs(tangent - fd).max(axis=(1, 2))[same]
    assert np.all(err <= 1e-5 * cap.E)


def _cap_returns_only(cap, stress, state, de):
    """The points the full-budget kernel returns to the cap (converged)."""
    full = update(cap, "numba", stress, state, de)
    keep = (full.state[:, 2] == REGIME_CAP) & ~failed(full.status)
    return stress[keep], state[keep], de[keep]


def _converged_by_budget(cap, stress, state, de, budgets):
    """Which points converge with each ``local_maxit`` (kernel), and the full-budget update."""
    full = update(cap, "numba", stress, state, de)
    limited = from_case(load_case("alumina-pmma"), "cap")
    out = {}
    for maxit in budgets:
        limited.local_maxit = maxit
        up = update(limited, "numba", stress, state, de)
        ok = ~failed(up.status)
        assert np.all(up.state[:, 2] == REGIME_CAP)  # a failed return is not re-routed
        scale = np.abs(full.stress).max(axis=1, keepdims=True)
        assert np.all(np.abs(up.stress - full.stress)[ok] <= 1e-12 * scale[ok])
        out[maxit] = ok
    return full, out


def test_kernel_cap_return_within_its_iteration_budget_only(cap):
    """The kernel's first evaluations are not followed by the convergence test, but the
    budget ``local_maxit`` still counts every evaluation and nothing is accepted unchecked:
    a larger budget never loses a point a smaller one converged (a point converged during
    the unchecked steps keeps its dX), and a converged point's stress is that of the full
    budget. From the stress-free origin no return converges with 1 or 2 evaluations;
    Halley's cubic rate converges most FE-like cap points within 4 (Newton: about a third)."""
    rng = np.random.default_rng(5)
    stress, state, de = fem_like_states(cap, rng, 6000)
    budgets = (1, 2, 3, 4, 5, 8)
    stress, state, de = _cap_returns_only(cap, stress, state, de)
    _, ok = _converged_by_budget(cap, stress, state, de, budgets)
    for a, b in zip(budgets, budgets[1:], strict=False):
        assert np.all(ok[b] | ~ok[a]), f"budget {b} lost points that {a} converged"
    origin = (state[:, 1] == 0.0) & (np.abs(de).max(axis=1) > 1e-4)
    assert origin.sum() > 500 and not ok[2][origin].any()
    assert ok[4].mean() > 0.85 and ok[8].all()


def test_kernel_cap_return_beside_the_cap_converges_with_two_evaluations(cap):
    """Trials just outside the cap (a point on it, a strain increment of 1e-9) and tiny
    hydrostatic compressions (from the cap's hydrostatic point or the stress-free origin,
    where a Halley step lands on the root to round-off): most returns converge at their
    second evaluation, within a budget of 2 (one step unchecked, the test after the second),
    and keep converging with any larger budget (a step at round-off in the unchecked ones
    must not bisect away from the root)."""
    rng = np.random.default_rng(6)
    stress, state, de = fem_like_states(cap, rng, 6000)
    loaded = state[:, 2] == REGIME_CAP
    stress, state = stress[loaded], state[loaded]
    de = -1e-9 * np.abs(rng.normal(size=(stress.shape[0], 4)))
    X = np.concatenate([np.zeros(200), rng.uniform(0.005, 0.03, 200)])
    hydro = np.zeros((X.size, 4))
    hydro[:, :3] = -X[:, None] / 3.0
    size = 10.0 ** rng.uniform(-11.0, -7.0, X.size)
    hydro_de = np.zeros((X.size, 4))
    hydro_de[:, :3] = -size[:, None]
    hydro_state = np.column_stack([-cap.cap.kappa(X), X, np.where(X > 0, REGIME_CAP, 0)])
    stress = np.concatenate([stress, hydro])
    state = np.concatenate([state, hydro_state])
    de = np.concatenate([de, hydro_de])
    stress, state, de = _cap_returns_only(cap, stress, state, de)
    assert stress.shape[0] > 1000
    _, ok = _converged_by_budget(cap, stress, state, de, (2, 3, 4))
    assert ok[2].mean() > 0.7 and np.all(ok[3] | ~ok[2]) and ok[4].all()


def test_kernel_local_residual_derivatives_are_those_of_its_value(cap):
    """The scaled cap residual's slope and curvature, on which the local solve takes its
    Halley steps, against central differences of its value and of its slope along dX,
    between the start dX = 0 and the root (past it the residual soon leaves its valid range)."""
    kc = cap_returns
    p = cap.cap
    dL = 1.0 / (1.0 + p.R * p.alpha)
    checked = 0
    for X_n, xi_tr, t_tr in ((0.0, 0.05, 0.01), (0.02, 0.06, 0.004), (0.01, 0.012, 0.02),
                             (0.02, 0.03, 0.05)):  # fmt: skip
        L_n = p.L(X_n)
        e_n = np.exp(-p.D * X_n / 3.0)

        def value(dX, b0=xi_tr - L_n, c0=X_n - L_n, e_n=e_n, t_tr=t_tr):
            em1 = np.expm1(-p.D * dX / 3.0)
            return kc._scaled_residual(dX, em1, b0, c0, t_tr, e_n, cap.K, cap.G, p.R, p.W,
                                       p.D, dL)  # fmt: skip

        ret = kc._cap_return(xi_tr, t_tr, X_n, cap.K, cap.G, p.alpha, p.k, p.R, p.W, p.D, 60,
                             True)  # fmt: skip
        root = ret[7] - X_n
        assert ret[8] and root > 0 and abs(value(root)[0]) <= 1e-12 * (xi_tr + t_tr)
        for dX in np.linspace(0.0, 1.0, 6) * root:
            f, df, d2f, ok = value(dX)[:4]
            assert ok
            h = 1e-5 * root
            up, down = value(dX + h), value(dX - h)
            assert abs((up[0] - down[0]) / (2 * h) - df) <= 1e-7 * abs(df)
            assert abs((up[1] - down[1]) / (2 * h) - d2f) <= 1e-5 * abs(d2f)
            checked += 1
    assert checked == 24
