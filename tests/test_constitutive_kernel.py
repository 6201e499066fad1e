"""The cap and Drucker-Prager updates, compiled (numba) and as plain Python: the same source.

The return algorithms are written once (``constitutive.returns``, ``constitutive.cap_returns``)
and run compiled or, with ``GRANUCOL_NUMBA=0`` or without numba, as plain Python. Over random
admissible states and increments hitting every regime, and for every tangent kind (the
prediction operator at zero increments after a plastic step included), both runs give the
same stress, state, tangent (to 1e-10: fused multiply-adds and library transcendentals differ
in round-off) and status. On both, the tangent is checked against finite differences of the
update itself, and the held tangent of the prediction operator against its definition.
"""

from __future__ import annotations

import subprocess
import sys

import numpy as np
import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

import granucol.constitutive
from granucol.cases import load_case
from granucol.constitutive import DruckerPragerCap, cap_returns, from_case, plasticity
from granucol.constitutive.base import (
    REGIME_APEX,
    REGIME_CAP,
    REGIME_CONE,
    REGIME_CORNER,
    REGIME_ELASTIC,
    STATUS_CONE_TO_CORNER,
    STATUS_HELD_TANGENT,
    STATUS_NEAR_CORNER,
    STATUS_ORIGIN_TANGENT,
    failed,
    invariants,
    status_bits,
)

pytest.importorskip("numba")

PATHS = ("python", "numba")
HYDRO = np.array([[-0.05, -0.05, -0.05, 0.0]])  # 0.05 MPa hydrostatic compression


@pytest.fixture(scope="module")
def cap() -> DruckerPragerCap:
    return from_case(load_case("alumina-pmma"), "cap")  # type: ignore[return-value]


@pytest.fixture(scope="module")
def cap_cohesive() -> DruckerPragerCap:
    mat = from_case(load_case("alumina-pmma"), "cap")
    return DruckerPragerCap(mat.E, mat.nu, mat.alpha, 0.01, mat.R, mat.W, mat.D, X0=0.05)


@pytest.fixture(scope="module")
def dp():
    return from_case(load_case("alumina-pmma"), "drucker-prager")


def update(mat, path, stress, state, dstrain, tangent="consistent"):
    """``mat.update`` compiled or as plain Python."""
    with pytest.MonkeyPatch.context() as mp:
        mp.setenv("GRANUCOL_NUMBA", "0" if path == "python" else "1")
        assert (plasticity.kernel_module() is None) == (path == "python")
        return mat.update(stress, state, dstrain, tangent)


def random_admissible(cap, rng, n, ncomp=4):
    """Stresses inside cone and cap, cap positions X in [R k, 0.6] MPa."""
    X = rng.uniform(cap.cap.x_min, 0.6, n)
    L = cap.cap.L(X)
    apex = -cap.k / cap.alpha
    xi = apex + rng.uniform(0.0, 1.0, n) * (X - apex)
    t_max = np.where(
        xi <= L,
        cap.k + cap.alpha * xi,
        np.sqrt(np.maximum((X - L) ** 2 - (xi - L) ** 2, 0.0)) / cap.R,
    )
    t = rng.uniform(0.0, 1.0, n) * np.maximum(t_max, 0.0)
    d = rng.normal(size=(n, ncomp))
    d[:, :3] -= d[:, :3].mean(axis=1, keepdims=True)
    _, td, _ = invariants(d)
    s = d * (t / td)[:, None]
    s[:, :3] -= xi[:, None] / 3.0
    return s, np.column_stack([rng.normal(size=n) * 1e-3, X, np.zeros(n)])


def random_increments(rng, n, ncomp=4):
    return rng.normal(size=(n, ncomp)) * rng.choice([1e-6, 1e-4, 1e-3, 1e-2], size=(n, 1))


def assert_same(mat, reference, result, tol=1e-10):
    """Stress, state and tangent of two updates agree to ``tol`` (relative to their scale),
    the status exactly."""
    (s0, st0, d0, c0), (s1, st1, d1, c1) = reference, result
    np.testing.assert_array_equal(c1, c0)
    stress_scale = np.abs(s0).max() + 1e-4 * mat.E
    np.testing.assert_allclose(s1, s0, rtol=0, atol=tol * stress_scale)
    np.testing.assert_array_equal(st1[:, -1], st0[:, -1])  # the regime
    for j in range(st0.shape[1] - 1):
        np.testing.assert_allclose(st1[:, j], st0[:, j], rtol=0, atol=tol * np.abs(st0).max())
    assert (d0 is None) == (d1 is None)
    if d0 is not None:
        np.testing.assert_allclose(d1, d0, rtol=0, atol=tol * mat.E)


def compare(mat, stress, state, dstrain, tangent="consistent"):
    reference = update(mat, "python", stress, state, dstrain, tangent)
    result = update(mat, "numba", stress, state, dstrain, tangent)
    assert_same(mat, reference, result)
    return reference


# ------------------------------------------------------------------ agreement


@pytest.mark.parametrize("ncomp", [4, 6])
@pytest.mark.parametrize("which", ["cap", "cap_cohesive"])
def test_compiled_matches_plain_python_in_every_regime(request, which, ncomp):
    mat = request.getfixturevalue(which)
    rng = np.random.default_rng(7)
    stress, state = random_admissible(mat, rng, 1500, ncomp)
    de = random_increments(rng, 1500, ncomp)
    s1, st1, _, status = compare(mat, stress, state, de)
    assert not failed(status).any()
    regimes = set(np.unique(st1[:, 2]).astype(int))
    assert regimes == {REGIME_ELASTIC, REGIME_CONE, REGIME_CAP, REGIME_CORNER, REGIME_APEX}
    for tangent in ("prediction", "none"):
        compare(mat, stress, state, de, tangent)
    # the first Newton iteration of the next increment: the prediction after a plastic step
    _, _, _, status0 = compare(mat, s1, st1, np.zeros_like(de), "prediction")
    plastic = np.isin(st1[:, 2], (REGIME_CONE, REGIME_CAP, REGIME_CORNER))
    assert np.mean(status_bits(status0[plastic]) & STATUS_HELD_TANGENT != 0) > 0.9


@settings(
    max_examples=20, deadline=None, suppress_health_check=[HealthCheck.function_scoped_fixture]
)
@given(
    seed=st.integers(0, 2**32 - 1),
    magnitude=st.floats(1e-9, 5e-2),
    steps=st.integers(1, 3),
    cohesive=st.booleans(),
)
def test_hypothesis_compiled_matches_plain_python_along_random_paths(
    cap, cap_cohesive, seed, magnitude, steps, cohesive
):
    mat = cap_cohesive if cohesive else cap
    rng = np.random.default_rng(seed)
    stress, state = random_admissible(mat, rng, 32)
    for _ in range(steps):
        de = rng.normal(size=(32, 4)) * magnitude
        de[rng.random(32) < 0.2] = 0.0  # zero increments: the held tangents
        compare(mat, stress, state, de, "prediction")
        stress, state, _, _ = compare(mat, stress, state, de)


def test_compiled_matches_plain_python_at_the_stress_free_origin():
    """X0 = 0, c = 0: the prediction at the origin is the cap tangent."""
    mat = from_case(load_case("alumina-pmma", {"material.cap.X0": 0.0}), "cap")
    z = np.zeros((3, 4))
    compare(mat, z, mat.initial_state(3), z)
    _, _, _, status = compare(mat, z, mat.initial_state(3), z, "prediction")
    assert np.all(status & STATUS_ORIGIN_TANGENT)


def test_compiled_matches_plain_python_beside_the_corner_line(cap):
    """A cap trial at round-off distance from the corner line ``xi = L`` takes the corner
    return in both runs; a cone trial whose return crosses the retreating cap too."""
    X = 0.3
    L = float(cap.cap.L(X))
    t = 2.0 * (cap.k + cap.alpha * L)
    stress = np.zeros((2, 4))
    stress[:, :3] = -np.array([[L * (1 + 1e-14)], [0.9 * L]]) / 3.0
    stress[:, 3] = t
    state = np.array([[0.0, X, 0.0], [0.0, X, 0.0]])
    z = np.zeros((2, 4))
    _, st1, _, status = compare(cap, stress, state, z)
    assert np.all(st1[:, 2] == REGIME_CORNER)
    assert status[0] & STATUS_NEAR_CORNER
    assert status[1] & STATUS_CONE_TO_CORNER


def test_drucker_prager_compiled_matches_plain_python(dp):
    rng = np.random.default_rng(11)
    for ncomp in (4, 6):
        stress = rng.normal(size=(2000, ncomp)) * 0.02
        stress[:, :3] -= 0.05
        state = np.zeros((2000, 2))
        de = random_increments(rng, 2000, ncomp)
        reference = update(dp, "python", stress, state, de)
        assert_same(dp, reference, update(dp, "numba", stress, state, de))
        assert set(np.unique(reference[1][:, 1]).astype(int)) == {
            REGIME_ELASTIC,
            REGIME_CONE,
            REGIME_APEX,
        }


def test_status_marks_the_held_tangents(cap):
    rng = np.random.default_rng(5)
    stress, state = random_admissible(cap, rng, 2000)
    s1, st1, _, _ = update(cap, "numba", stress, state, random_increments(rng, 2000))
    _, st0, d0, status = update(cap, "numba", s1, st1, np.zeros_like(s1), "prediction")
    held = (status & STATUS_HELD_TANGENT) != 0
    assert held.any()
    assert np.all(st0[held, 2] == REGIME_ELASTIC)  # the state: this (elastic) update's regime
    # the consistent tangent of the zero increment is the elastic one at those points
    _, _, d_c, status_c = update(cap, "numba", s1, st1, np.zeros_like(s1))
    elastic = np.broadcast_to(cap.elastic_tangent(4), d_c[held].shape)
    np.testing.assert_allclose(d_c[held], elastic, atol=1e-12)
    assert not np.any(status_c & STATUS_HELD_TANGENT)
    assert np.abs(d0[held] - d_c[held]).max() > 1e-2 * cap.E
    _, t, _ = invariants(s1)
    on_cone_or_corner = np.isin(st1[:, 2], (REGIME_CONE, REGIME_CORNER)) & (t > 0)
    assert on_cone_or_corner.any()
    assert np.all(held[on_cone_or_corner])


# ------------------------------------------------------------------ physics on both runs


def fd_tangent(mat, path, stress, state, dstrain, h=1e-7):
    n = dstrain.shape[1]
    out = np.zeros((dstrain.shape[0], n, n))
    for j in range(n):
        e = np.zeros(n)
        e[j] = h
        sp = update(mat, path, stress, state, dstrain + e, "none").stress
        sm = update(mat, path, stress, state, dstrain - e, "none").stress
        out[:, :, j] = (sp - sm) / (2 * h)
    return out


@pytest.mark.parametrize("path", PATHS)
@pytest.mark.parametrize(
    ("X", "dstrain", "regime"),
    [
        (0.15, [-0.002, -0.004, -0.001, 0.001], REGIME_CAP),
        (0.15, [-0.001, -0.001, -0.001, 0.0], REGIME_CAP),
        (0.6, [0.003, -0.006, 0.003, 0.001], REGIME_CONE),
        (0.2, [0.006, -0.006, 0.002, 0.001], REGIME_CORNER),
        (0.15, [5e-4, 0.0, 0.0, 0.0], REGIME_ELASTIC),
    ],
)
def test_consistent_tangent_matches_finite_differences(cap, path, X, dstrain, regime):
    state = np.array([[0.0, X, 0.0]])
    de = np.array([dstrain])
    _, st1, tangent, status = update(cap, path, HYDRO, state, de)
    assert int(st1[0, 2]) == regime and not failed(status).any()
    fd = fd_tangent(cap, path, HYDRO, state, de)
    assert np.abs(tangent - fd).max() <= 1e-6 * np.abs(fd).max()


@pytest.mark.parametrize("path", PATHS)
def test_random_tangents_match_finite_differences(cap, path):
    """Away from the regime boundaries (where the update is not differentiable) the
    tangent of every point is the derivative of its own stress update."""
    rng = np.random.default_rng(3)
    stress, state = random_admissible(cap, rng, 400)
    de = rng.normal(size=(400, 4)) * 3e-3
    _, st1, tangent, _ = update(cap, path, stress, state, de)
    fd = fd_tangent(cap, path, stress, state, de, h=1e-8)
    # the regime of a point must not change within the difference step
    same = np.ones(400, dtype=bool)
    for sign in (1, -1):
        for j in range(4):
            e = np.zeros(4)
            e[j] = sign * 1e-8
            same &= update(cap, path, stress, state, de + e)[1][:, 2] == st1[:, 2]
    assert same.mean() > 0.95
    err = np.abs(tangent - fd).max(axis=(1, 2))[same]
    assert np.all(err <= 1e-5 * cap.E)


# ------------------------------------------------------------------ switching and imports


def test_flag_and_missing_numba_run_the_plain_functions(cap, monkeypatch):
    monkeypatch.setenv("GRANUCOL_NUMBA", "0")
    assert plasticity.kernel_module() is None
    monkeypatch.setenv("GRANUCOL_NUMBA", "1")
    kernel = plasticity.kernel_module()
    assert kernel.cap_update is not cap_returns.cap_update
    assert kernel.cap_update.py_func.__code__ is cap_returns.cap_update.__code__  # one source
    # numba not installed: the twins cannot be made and the plain functions run
    monkeypatch.setitem(sys.modules, "numba", None)
    monkeypatch.delitem(sys.modules, plasticity.LOOPS)
    monkeypatch.delattr(granucol.constitutive, "cap_returns")
    assert plasticity.kernel_module() is None
    rng = np.random.default_rng(0)
    stress, state = random_admissible(cap, rng, 10)
    assert np.all(np.isfinite(cap.update(stress, state, random_increments(rng, 10))[2]))


def test_the_plain_run_imports_no_numba():
    code = (
        "import os, sys, numpy as np; os.environ['GRANUCOL_NUMBA'] = '0'\n"
        "from granucol.cases import load_case\n"
        "from granucol.constitutive import from_case\n"
        "for model in ('drucker-prager', 'cap'):\n"
        "    mat = from_case(load_case('alumina-pmma'), model)\n"
        "    z = np.zeros((2, 4)); de = np.full((2, 4), -1e-3)\n"
        "    assert np.isfinite(mat.update(z, mat.initial_state(2), de).tangent).all()\n"
        "assert 'numba' not in sys.modules, 'numba imported'"
    )
    subprocess.run([sys.executable, "-c", code], check=True)


def test_a_fresh_process_loads_the_compiled_loops_from_the_cache(cap):
    """The twins are compiled with ``cache=True``: once this process has compiled (or
    loaded) them, a new one finds the machine code of its update loop in numba's cache."""
    rng = np.random.default_rng(1)
    stress, state = random_admissible(cap, rng, 4)
    update(cap, "numba", stress, state, random_increments(rng, 4))
    code = (
        "import numpy as np\n"
        "from granucol.cases import load_case\n"
        "from granucol.constitutive import from_case, plasticity\n"
        "mat = from_case(load_case('alumina-pmma'), 'cap')\n"
        "z = np.zeros((4, 4)); state = mat.initial_state(4); state[:, 1] = 0.2\n"
        "mat.update(z, state, np.full((4, 4), -1e-3))\n"
        "stats = plasticity.kernel_module().cap_update.stats\n"
        "print(sum(stats.cache_hits.values()), sum(stats.cache_misses.values()))"
    )
    done = subprocess.run([sys.executable, "-c", code], check=True, capture_output=True,
                          text=True)  # fmt: skip
    hits, misses = map(int, done.stdout.split())
    assert hits >= 1 and misses == 0, done.stdout


def test_importing_the_cli_does_not_import_numba():
    code = (
        "import sys, granucol.cli, granucol.constitutive; "
        "assert 'numba' not in sys.modules, 'numba imported'"
    )
    subprocess.run([sys.executable, "-c", code], check=True)


@pytest.mark.parametrize(
    ("X", "de"),
    [(0.15, [5e-4, 0, 0, 0]), (0.15, [-1e-3, -1e-3, -1e-3, 0]), (0.6, [3e-3, -6e-3, 3e-3, 1e-3])],
)
def test_plain_returns_report_status_zero(cap, X, de):
    state = np.array([[0.0, X, 0.0]])
    for path in PATHS:
        assert update(cap, path, HYDRO, state, np.array([de], dtype=float)).status[0] == 0
