"""Material-point driver: thesis single-element tests (5.4) against closed forms."""

from __future__ import annotations

import math

import numpy as np
import pytest

from granucol.cases import load_case
from granucol.constitutive import from_case
from granucol.constitutive.driver import (
    STRAIN,
    STRESS,
    Segment,
    hydrostatic,
    oedometer,
    read_path_csv,
    run_path,
    triaxial,
    triaxial_failure_stress,
)
from granucol.constitutive.thesis_cap import ThesisCap
from granucol.errors import InputError

CASE = load_case("alumina-pmma")


@pytest.fixture(scope="module")
def cap():
    return from_case(CASE, "cap")


@pytest.fixture(scope="module")
def thesis():
    return from_case(CASE, "cap-thesis")


def closed_form_eps_v(p: np.ndarray, K: float, W: float, D: float) -> np.ndarray:
    """Integrated eq 5.43 (hydrostatic-stress form of eq 4.14), compression positive.

    dp / d eps_v = 1 / (1/K + W D exp(-D p))  ->  eps_v = p/K + W (1 - exp(-D p)).
    """
    return p / K + W * (1.0 - np.exp(-D * p))


def test_hydrostatic_follows_apparent_bulk_modulus_and_fig_5_8(cap):
    res = hydrostatic(cap, 0.1, 50)
    p = -res.I1 / 3.0
    eps = -res.eps_v
    load = slice(0, 51)
    np.testing.assert_allclose(
        eps[load], closed_form_eps_v(p[load], cap.K, cap.W, cap.D), rtol=1e-10, atol=1e-14
    )
    # Fig 5.8: total volumetric strain roughly 0.13-0.15 at p = 0.1 MPa
    assert 0.13 <= eps[50] <= 0.155
    assert eps[50] == pytest.approx(0.1 / cap.K + 0.28 * (1 - math.exp(-0.725)), rel=1e-10)
    # unloading and reloading are elastic with slope dI1/deps_v = 3K
    unload = slice(50, 151)
    slope = np.diff(res.I1[unload]) / np.diff(res.eps_v[unload])
    np.testing.assert_allclose(slope, 3.0 * cap.K, rtol=1e-8)
    assert set(res.regime[51:151]) == {"elastic"}
    # the plastic strain stays after unloading; reloading returns to the same point
    assert -res.eps_v_plastic[100] == pytest.approx(0.28 * (1 - math.exp(-0.725)), rel=1e-10)
    np.testing.assert_allclose(res.strain[150], res.strain[50], rtol=1e-10)
    assert max(res.newton_iterations) <= 6  # mixed-control Newton with the consistent tangent


def test_hydrostatic_apparent_modulus_is_eq_5_43(cap):
    res = hydrostatic(cap, 0.1, 400)
    p = -res.I1[:401] / 3.0
    eps = -res.eps_v[:401]
    k_app = np.diff(p) / np.diff(eps)
    pm = 0.5 * (p[1:] + p[:-1])
    expected = 1.0 / (1.0 / cap.K + cap.W * cap.D * np.exp(-cap.D * pm))
    np.testing.assert_allclose(k_app, expected, rtol=1e-4)


def test_drucker_prager_triaxial_fails_at_the_analytic_stress():
    dp = from_case(CASE, "drucker-prager")
    res = triaxial(dp, 0.05, 40)
    q = triaxial_failure_stress(0.05, dp.alpha, dp.k)
    sz = -res.stress[:, 1]
    assert sz.max() == pytest.approx(q, rel=1e-10)
    failed = np.array(res.regime) == "cone"
    assert failed.sum() >= 5
    np.testing.assert_allclose(sz[failed], q, rtol=1e-10)  # flows at constant stress
    np.testing.assert_allclose(res.stress[40:, 0], -0.05, rtol=1e-10)  # constant cell pressure
    # associated cone flow dilates
    assert np.all(np.diff(res.eps_v_plastic[failed]) > 0)


def test_cap_triaxial_fails_on_the_cone_fig_5_10(cap):
    res = triaxial(cap, 0.05, 50)
    q = triaxial_failure_stress(0.05, cap.alpha, cap.k)
    sz = -res.stress[:, 1]
    # the cap hardens during shear and the stress approaches the cone-cap corner from below
    assert sz.max() <= q * (1 + 1e-10)
    assert sz[-1] == pytest.approx(q, rel=0.01)
    assert np.all(np.diff(sz[50:]) >= -1e-10)
    np.testing.assert_allclose(res.stress[50:, 0], -0.05, rtol=1e-9)
    # during shear the cap compacts (Fig 5.9: shear contributes to compaction)
    assert res.eps_v_plastic[-1] < res.eps_v_plastic[50] - 0.05
    assert res.X[-1] > res.X[50]


def test_oedometer_cap_is_soft_and_k0_is_fixed_by_the_cap(cap):
    res = oedometer(cap, 0.1, 50)
    assert -res.stress[50, 1] == pytest.approx(0.1, rel=1e-10)
    # THESIS-DIGEST errata: ~10 % axial strain to reach 0.1 MPa, K0 ~ 0.33 (not 0.47)
    assert 0.08 <= -res.strain[50, 1] <= 0.13
    k0 = res.stress[50, 0] / res.stress[50, 1]
    assert 0.30 <= k0 <= 0.36
    el = oedometer(from_case(CASE, "elastic"), 0.1, 5)
    assert el.stress[5, 0] / el.stress[5, 1] == pytest.approx(0.32 / 0.68)
    m_modulus = 15.0 * 0.68 / (1.32 * 0.36)  # constrained modulus M = 21.5 MPa
    assert -el.strain[5, 1] == pytest.approx(0.1 / m_modulus, rel=1e-12)


def test_results_converge_as_increments_are_refined(cap):
    """1, 10, 100, 1000 increments on a strain-driven shear-compression path."""
    start = hydrostatic(cap, 0.05, 5)
    target = (0.004, -0.03, 0.004, 0.01)
    ctrl = (STRAIN,) * 4

    def run(n):
        r = run_path(
            cap,
            [Segment(target, ctrl, n)],
            initial_stress=start.stress[5],
            initial_state=start.state[5],
        )
        return r.stress[-1], r.state[-1]

    ref_s, ref_state = run(4000)
    errors = []
    for n in (1, 10, 100, 1000):
        s, state = run(n)
        errors.append(np.abs(s - ref_s).max())
    assert errors[0] > errors[1] > errors[2] > errors[3]
    assert errors[3] < 1e-3 * np.abs(ref_s).max()
    # first order (backward Euler) in the increment size once refined
    assert errors[2] / errors[3] > 5.0


def test_mixed_control_newton_is_quadratic_for_the_cap(cap):
    res = triaxial(cap, 0.05, 20)
    assert max(res.newton_iterations) <= 8


# ------------------------------------------------------------------ cap vs cap-thesis


@pytest.mark.parametrize(
    "preset, tol_eps",
    [
        (lambda m: hydrostatic(m, 0.1, 20), 0.02),
        (lambda m: oedometer(m, 0.1, 20), 0.02),
    ],
    ids=["hydrostatic", "oedometer"],
)
def test_implicit_cap_matches_cap_thesis(cap, thesis, preset, tol_eps):
    a, b = preset(cap), preset(thesis)
    assert a.stress.shape == b.stress.shape
    # stated tolerance 2 %: the thesis algorithm's regula falsi stops at 0.1 % of the cone
    # strength (CONV) in each of 10 sub-steps, so the driver accepts 1 % stress residuals
    np.testing.assert_allclose(b.eps_v, a.eps_v, rtol=tol_eps, atol=1e-6)
    np.testing.assert_allclose(b.stress, a.stress, atol=0.02 * 0.1)
    # at the peak the difference is 0.4-0.6 % (measured); stated: 1 %
    assert abs(b.eps_v[20] - a.eps_v[20]) <= 0.01 * abs(a.eps_v[20])


def test_implicit_cap_matches_cap_thesis_triaxial(cap, thesis):
    a, b = triaxial(cap, 0.05, 20), triaxial(thesis, 0.05, 20)
    # stated tolerance: 5 % of the failure stress, 5 % in volumetric strain
    q = triaxial_failure_stress(0.05, cap.alpha)
    assert np.abs(a.stress - b.stress).max() <= 0.05 * q
    assert abs(b.eps_v[-1] - a.eps_v[-1]) <= 0.05 * abs(a.eps_v[-1])


def test_tight_cap_thesis_converges_to_the_implicit_cap(cap):
    tight = ThesisCap(cap.E, cap.nu, cap.alpha, cap.k, R=cap.R, W=cap.W, D=cap.D, conv=1e-9)
    a, b = oedometer(cap, 0.1, 10), oedometer(tight, 0.1, 10)
    np.testing.assert_allclose(b.stress, a.stress, atol=1e-5)
    np.testing.assert_allclose(b.strain, a.strain, rtol=1e-4, atol=1e-7)


# ------------------------------------------------------------------ CSV paths


def test_csv_path(tmp_path, cap):
    path = tmp_path / "path.csv"
    path.write_text(
        "# hydrostatic then strain-driven shear\n"
        "rr,zz,tt,rz,ctrl_rr,ctrl_zz,ctrl_tt,ctrl_rz,increments\n"
        "-0.05,-0.05,-0.05,0,s,s,s,e,10\n"
        "-0.05,-0.08,-0.05,0,s,e,s,e,10\n",
        encoding="utf-8",
    )
    segs = read_path_csv(path)
    assert [s.increments for s in segs] == [10, 10]
    assert segs[1].control == (STRESS, STRAIN, STRESS, STRAIN)
    res = run_path(cap, segs)
    assert res.stress.shape == (21, 4)
    assert res.strain[-1, 1] == pytest.approx(-0.08)
    np.testing.assert_allclose(res.stress[:, 0], res.stress[:, 2])


@pytest.mark.parametrize(
    "text",
    [
        "rr,zz,tt\n1,2,3\n",
        "rr,zz,tt,rz,ctrl_rr,ctrl_zz,ctrl_tt,ctrl_rz\n0,0,0,0,x,e,e,e\n",
        "rr,zz,tt,rz,ctrl_rr,ctrl_zz,ctrl_tt,ctrl_rz\n0,a,0,0,e,e,e,e\n",
        "rr,zz,tt,rz,ctrl_rr,ctrl_zz,ctrl_tt,ctrl_rz\n",
    ],
)
def test_csv_path_bad_input(tmp_path, text):
    path = tmp_path / "bad.csv"
    path.write_text(text, encoding="utf-8")
    with pytest.raises(InputError):
        read_path_csv(path)


def test_stress_control_tolerance_does_not_scale_with_E():
    """A stiff material (E = 1500 MPa) with cap-thesis's loose 1 % tolerance: the stress
    targets of 0.1 MPa must still be met to about 1 % at every increment (a tolerance floor
    proportional to E would accept the unloaded state at the first increments)."""
    stiff = from_case(load_case("alumina-pmma", {"material.E": "1500 MPa"}), "cap-thesis")
    n = 20
    res = hydrostatic(stiff, 0.1, n)
    up = 0.1 * np.arange(1, n + 1) / n
    target = np.concatenate([[0.0], up, 0.1 - up, up])
    np.testing.assert_allclose(-res.I1 / 3.0, target, atol=1e-2 * 0.1)


def test_cap_thesis_is_finite_where_the_hardening_saturates():
    """At 1000 MPa, kappa'(X) = W D/3 exp(-D X/3) underflows to 0 (saturated compaction,
    eps_v^p -> W): the sub-stepped update and its continuum tangent must stay finite, and the
    plastic volumetric strain must approach -W."""
    import warnings

    mat = from_case(CASE, "cap-thesis")
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        hyd = hydrostatic(mat, 1000.0, 20)
        oed = oedometer(mat, 1000.0, 20)
    for res in (hyd, oed):
        assert np.all(np.isfinite(res.stress)) and np.all(np.isfinite(res.strain))
    assert -oed.eps_v_plastic[20] == pytest.approx(mat.cap.W, rel=1e-6)
    assert -hyd.I1[20] / 3.0 == pytest.approx(1000.0, rel=2e-2)


def test_line_search_recovers_an_overshooting_newton_step():
    """Auxetic elasticity (nu = -0.9, G = 42 K): the first full Newton step on the
    stress-controlled cell pressure overshoots past the cone apex, where the tangent
    degenerates (without the backtracking line search Newton failed at the first shear
    increment). The path must still reach the analytic Drucker-Prager failure stress and
    flow there at the held cell pressure."""
    mat = from_case(load_case("alumina-pmma", {"material.nu": -0.9}), "drucker-prager")
    res = triaxial(mat, 0.05, 20)
    q = triaxial_failure_stress(0.05, mat.alpha, mat.k)
    assert -res.stress[-1, 1] == pytest.approx(q, rel=1e-9)
    np.testing.assert_allclose(-res.stress[:, [0, 2]][-20:], 0.05, rtol=1e-9)
    assert res.regime[-1] == "cone"


def test_csv_path_with_a_byte_order_mark(tmp_path):
    """Spreadsheet exports start with a UTF-8 BOM; the header must still be recognized."""
    path = tmp_path / "bom.csv"
    path.write_bytes(
        b"\xef\xbb\xbfrr,zz,tt,rz,ctrl_rr,ctrl_zz,ctrl_tt,ctrl_rz,increments\n"
        b"0,-0.01,0,0,e,e,e,e,4\n"
    )
    (seg,) = read_path_csv(path)
    assert seg.target == (0.0, -0.01, 0.0, 0.0) and seg.increments == 4
