"""``material.k0_nc``: the cap's R solved for the oedometric loading ratio (constitutive.k0_nc).

Physics checks: the closed-form ratio against the material's own update (finite differences
at a state on the cap) and the driver; the calibrated cap's oedometer against k0_nc at the
material point and in a frictionless FE column (no wall shear: sigma_r / sigma_z of the
section); where nu / (1 - nu) = k0_nc the elastic radial strain vanishes, so the plastic one
must too, a closed form independent of E, W, D; unloading is elastic in confined strain.
"""

from __future__ import annotations

import json
import math

import numpy as np
import pytest

from granucol.cases import load_case
from granucol.constitutive import DruckerPragerCap, driver, from_case
from granucol.constitutive import k0_nc as k0
from granucol.constitutive.oedometric import nu_ur_study, oedometric_ratios

ALPHA = from_case(load_case()).alpha  # phi = 37 deg, outer cone
REF = {"E": 15.0, "nu": 0.32, "alpha": ALPHA, "W": 0.28, "D": 7.25}


def _calibrated(k0_nc: float, nu: float, model: str = "cap"):
    case = load_case(
        overrides={"material.k0_nc": k0_nc, "material.nu": nu, "material.model": model}
    )
    return case, from_case(case)


def test_cone_ratio_is_where_the_confined_stress_meets_the_cone():
    K = k0.cone_ratio(ALPHA)
    xi, t = 1.0 + 2.0 * K, (1.0 - K) / math.sqrt(3.0)
    assert t == pytest.approx(ALPHA * xi, rel=1e-14)
    assert K == pytest.approx(0.2486, abs=1e-4)


def test_closed_form_ratio_is_the_fixed_point_of_the_material_update():
    """At a stress on the cap with the ratio the closed form gives at sigma_z = 0.05 MPa, a
    small confined strain increment of the material's own update moves the stress along
    that ratio (d sigma_r / d sigma_z = sigma_r / sigma_z): the path stays radial."""
    R, sigma = 2.0, 0.05
    K = k0.loading_ratio(R, REF["E"], REF["nu"], ALPHA, REF["W"], REF["D"], sigma)
    material = DruckerPragerCap(REF["E"], REF["nu"], ALPHA, 0.0, R, REF["W"], REF["D"])
    xi, t, L, X1 = k0._cap_point(K, R, ALPHA)
    X = X1 * sigma
    stress = np.array([[-K * sigma, -sigma, -K * sigma, 0.0]])
    state = np.array([[-float(material.cap.kappa(X)), X, 2.0]])
    f_cap = material.yield_functions(stress, np.array([X]))[1]
    assert abs(f_cap[0]) < 1e-12  # on the cap
    up = material.update(stress, state, np.array([[0.0, -1e-8, 0.0, 0.0]]))
    ds = up.stress[0] - stress[0]
    assert ds[0] / ds[1] == pytest.approx(K, rel=1e-5)
    # a ratio off the fixed point is pulled back towards it
    K_off = K - 0.01
    xi, t, L, X1 = k0._cap_point(K_off, R, ALPHA)
    stress = np.array([[-K_off * sigma, -sigma, -K_off * sigma, 0.0]])
    state = np.array([[-float(material.cap.kappa(X1 * sigma)), X1 * sigma, 2.0]])
    up = material.update(stress, state, np.array([[0.0, -1e-8, 0.0, 0.0]]))
    ds = up.stress[0] - stress[0]
    assert ds[0] / ds[1] > K


def test_reference_cap_loading_ratio_against_the_driver():
    """R = 1.4: the small-stress limit against the driver's first increment, the ratio at
    0.1 MPa against the driver's there (the path follows the slowly moving fixed point: a
    ratio off it is pulled back, see above); both about 0.33, not nu/(1-nu) = 0.47."""
    material = from_case(load_case())
    r = driver.oedometer(material, 0.1, 50)
    first = r.stress[1, 0] / r.stress[1, 1]
    limit = k0.loading_ratio(1.4, **REF)
    assert limit == pytest.approx(first, rel=1e-4)
    at_peak = k0.loading_ratio(1.4, **REF, sigma=0.1)
    assert at_peak == pytest.approx(r.stress[50, 0] / r.stress[50, 1], rel=2e-4)
    assert at_peak > limit  # the hardening stiffens: towards nu / (1 - nu)
    assert 0.32 < limit < 0.34 < k0.elastic_ratio(0.32)


def test_rigid_plastic_closed_form_where_elastic_ratio_equals_k0_nc():
    """nu / (1 - nu) = k0_nc: no elastic radial strain, so the cap's flow has no radial
    component, ``xi - L = R^2 t / (2 sqrt3)`` on the ellipse ``(xi - L)^2 + R^2 t^2 = R^2
    alpha^2 L^2``: a quadratic in R^2 whatever E, W, D."""
    K = 0.47
    nu = K / (1.0 + K)
    xi, t = 1.0 + 2.0 * K, (1.0 - K) / math.sqrt(3.0)
    c = t / (2.0 * math.sqrt(3.0))
    a2 = ALPHA**2
    roots = np.roots([a2 * c * c, -(2.0 * a2 * xi * c + t * t / 12.0), a2 * xi * xi - t * t])
    y = [r.real for r in roots if abs(r.imag) < 1e-12 and r.real > 0 and xi - c * r.real > 0]
    assert len(y) == 1
    for E, W, D in ((15.0, 0.28, 7.25), (1.0, 0.01, 50.0), (300.0, 0.5, 1.0)):
        assert k0.calibrate_R(K, E, nu, ALPHA, W, D) == pytest.approx(math.sqrt(y[0]), rel=1e-10)


@pytest.mark.parametrize("k0_nc", [0.35, 0.47, 0.6])
@pytest.mark.parametrize("nu", [0.1, 0.2, 0.32])
def test_calibrated_oedometer_gives_k0_nc(k0_nc, nu):
    case, material = _calibrated(k0_nc, nu)
    assert material.R == pytest.approx(k0.case_calibration(case).value)
    r = driver.oedometer(material, 0.1, 50)
    assert r.stress[1, 0] / r.stress[1, 1] == pytest.approx(k0_nc, rel=1e-3)
    assert r.stress[50, 0] / r.stress[50, 1] == pytest.approx(k0_nc, rel=0.02)
    assert set(r.regime[1:51]) == {"cap"}


def test_cap_thesis_is_calibrated_too():
    _, material = _calibrated(0.47, 0.2, "cap-thesis")
    r = driver.oedometer(material, 0.1, 50)
    assert r.stress[50, 0] / r.stress[50, 1] == pytest.approx(0.47, rel=0.02)


def test_without_k0_nc_the_case_R_is_used():
    case = load_case()
    assert case.material.k0_nc is None and k0.case_calibration(case) is None
    assert from_case(case).R == case.material.cap.R == 1.4
    back = case.with_overrides({"material.k0_nc": 0.5}).with_overrides({"material.k0_nc": None})
    assert from_case(back).R == 1.4


def test_unloading_locks_in_the_difference_of_the_ratios():
    """Confined unloading is elastic, d sigma_r = K_e d sigma_z: the stress left at
    sigma_z = 0 is (K_L - K_e) p_max where K_L > K_e (inside the cone at phi = 37 deg),
    none where K_L < K_e (the path meets the active cone and slides to the apex)."""
    for nu, held in ((0.15, True), (0.35, False)):
        _, material = _calibrated(0.47, nu)
        ratios = oedometric_ratios(material, 0.1, 50)
        K_e = nu / (1.0 - nu)
        if held:
            assert ratios.locked_in_ratio == pytest.approx(ratios.loading_ratio - K_e, abs=1e-9)
            assert ratios.end_regime == "elastic"
        else:
            assert ratios.locked_in_ratio == 0.0 and ratios.end_regime == "apex"
        assert ratios.locked_in_closed_form == pytest.approx(ratios.locked_in_ratio, abs=1e-9)


def test_nu_ur_study():
    """The case's cap keeps its ratio (0.33) whatever nu_ur; the calibrated one k0_nc."""
    study = nu_ur_study(load_case(), 0.47, (0.1, 0.2, 0.3), 0.1, 20)
    own = [row["case_cap"]["loading_ratio"] for row in study.rows]
    cal = [row["calibrated"]["loading_ratio"] for row in study.rows]
    assert max(own) - min(own) < 0.01 and 0.32 < min(own) < 0.34
    assert all(c == pytest.approx(0.47, rel=0.02) for c in cal)
    locked = [row["calibrated"]["locked_in_ratio"] for row in study.rows]
    assert locked == sorted(locked, reverse=True) and locked[1] == pytest.approx(0.22, abs=0.01)
    assert study.reference["loading_ratio"] == pytest.approx(own[0], abs=0.01)
    assert study.reference["elastic_ratio"] == pytest.approx(0.4706, abs=1e-4)


# ------------------------------------------------------------------ command line


def test_point_oedometer_json_reports_the_solved_R(cli_json):
    data = cli_json(
        "point",
        "oedometer",
        "--set",
        "material.k0_nc=0.47",
        "--set",
        "material.nu=0.2",
        "--increments",
        "20",
    )
    cal = data["k0_nc_calibration"]
    assert cal["parameter"] == "material.cap.R" and cal["k0_nc"] == 0.47
    assert cal["case_value"] == 1.4 and cal["nu_ur"] == 0.2
    assert cal["value"] == pytest.approx(k0.calibrate_R(0.47, 15.0, 0.2, ALPHA, 0.28, 7.25))
    s = np.array(data["stress"])
    assert s[20, 0] / s[20, 1] == pytest.approx(0.47, rel=0.02)
    assert data["oedometric_ratios"]["loading_ratio"] == pytest.approx(s[20, 0] / s[20, 1])
    plain = cli_json("point", "oedometer", "--increments", "20")
    assert "k0_nc_calibration" not in plain
    assert plain["oedometric_ratios"]["loading_ratio"] == pytest.approx(0.332, abs=0.002)


def test_case_show_echoes_the_calibration(cli, tmp_path):
    code, out, err = cli("case", "show", "--set", "material.k0_nc=0.47")
    assert code == 0, err
    assert "k0_nc = 0.47" in out and "material.cap.R = 2.6347" in out
    path = tmp_path / "k.toml"
    path.write_text(out)
    code, out, err = cli("case", "show", str(path), "--json")
    assert code == 0, err
    data = json.loads(out)
    assert data["k0_nc_calibration"]["value"] == pytest.approx(2.6347, abs=1e-4)
    assert data["internal"]["material"]["cap"]["R"] == 1.4


def test_frictionless_fe_column_gives_k0_nc(cli_json):
    """Uniaxial strain in a frictionless tube (wall.mu = 0): sigma_r at the wall over the
    section's sigma_z is the oedometric ratio, 0.47 +- 2 % (pushed 5 mm: sigma_z 0.07 MPa)."""
    data = cli_json(
        "fem",
        "uniaxial-strain",
        "--set",
        "wall.mu=0",
        "--set",
        "material.k0_nc=0.47",
        "--set",
        "material.nu=0.1",
        "--displacement",
        "5mm",
    )
    assert data["converged"]
    wall, section = data["wall"], data["section"]
    sigma_z = np.interp(wall["z"], section["z"], section["sigma_z_mean"])
    ratio = np.asarray(wall["sigma_r"]) / sigma_z
    assert np.allclose(ratio, 0.47, rtol=0.02)
    assert np.ptp(section["sigma_z_mean"]) < 1e-9 * max(section["sigma_z_mean"])  # no shear
    assert data["k0_nc_calibration"]["parameter"] == "material.cap.R"


@pytest.mark.parametrize(
    ("value", "text"),
    [
        ("0.2", "cone's ratio 0.2486"),
        ("1", "must be < 1"),
        ("0.9999999", "not reached"),
        ("-0.1", "must be > 0"),
        ("x", "not a number"),
    ],
)
def test_bad_k0_nc_exits_2(cli, value, text):
    code, out, err = cli("point", "oedometer", "--set", f"material.k0_nc={value}")
    assert code == 2 and out == ""
    assert len(err.strip().splitlines()) == 1 and "material.k0_nc" in err and text in err


def test_k0_nc_needs_cohesionless_cap(cli):
    code, _, err = cli(
        "janssen", "--set", "material.k0_nc=0.47", "--set", "material.cohesion=0.01MPa"
    )
    assert code == 2 and "material.k0_nc" in err and "cohesion" in err


def test_point_nu_ur_command(cli_json, cli):
    data = cli_json("point", "nu-ur", "--nu-ur", "0.15,0.3", "--increments", "10")
    assert data["k0_nc"] == pytest.approx(0.32 / 0.68)  # the case's Janssen K by default
    assert [row["nu_ur"] for row in data["rows"]] == [0.15, 0.3]
    for row in data["rows"]:
        assert row["calibrated"]["loading_ratio"] == pytest.approx(data["k0_nc"], rel=0.02)
    code, _, err = cli("point", "nu-ur", "--k0-nc", "0.1")
    assert code == 2 and "--k0-nc" in err
    code, _, err = cli("point", "nu-ur", "--nu-ur", "0.6")
    assert code == 2 and "--nu-ur" in err
