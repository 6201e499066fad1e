"""The long elastic column (thesis 6.1.2) against Fourier-Bessel and under mesh refinement."""

import numpy as np
import pytest

from granucol.cases import load_case
from granucol.fem import solve
from granucol.fem.problems import long_column
from granucol.fem.results import section_mean, wall_profile
from granucol.validation.fourier_bessel import compare_fourier_bessel


def _run(nr, nz, element="q4", **sets):
    case = load_case("alumina-pmma", {"mesh.nr": nr, "mesh.nz": nz, "mesh.element": element,
                                      **sets})  # fmt: skip
    setup = long_column(case)
    res = solve(setup.problem, setup.path)
    assert res.converged
    return case, res


@pytest.mark.parametrize("element", ["q4", "q8"])
def test_against_fourier_bessel_coarse(element):
    """Mean sigma_z and wall shear within a few percent of the exact series (0..150 mm)."""
    case, res = _run(8, 56, element)
    cmp = compare_fourier_bessel(case, res)
    e = cmp["errors"]
    assert e["section_sigma_z_mean_max_rel"] < 0.025
    assert e["wall_tau_l2_rel"] < 0.03
    assert e["wall_sigma_r_max_rel"] < 0.03
    assert e["fields_rms_over_sigma0"]["sigma_z"] < 0.01
    # below the loaded face the section stress starts at the surcharge and decays as Janssen's
    # closed form with K = nu / (1 - nu) (the series is not needed this close to the face)
    sec = section_mean(res.system, res.last.state.stress)
    near = sec["z"] < 10.0
    nu, mu, R = case.material.nu, case.wall.mu, case.column.radius
    janssen = case.loading.surcharge * np.exp(-2 * mu * nu / (1 - nu) * sec["z"][near] / R)
    np.testing.assert_allclose(sec["sigma_z_mean"][near], janssen, rtol=0.03)  # Q4: one per row


def test_wall_friction_is_coulomb_along_the_slipping_wall():
    _, res = _run(8, 56)
    w = wall_profile(res.system, res.last)
    slip = np.array(w["status"]) == "slip"
    assert slip.mean() > 0.95
    np.testing.assert_allclose(w["tau"][slip], 0.36 * w["sigma_r"][slip], rtol=1e-9)


def _profiles(nr, nz, element="q4"):
    _, res = _run(nr, nz, element)
    sec = section_mean(res.system, res.last.state.stress)
    w = wall_profile(res.system, res.last)
    zq = np.linspace(20.0, 150.0, 27)
    return np.interp(zq, sec["z"], sec["sigma_z_mean"]), np.interp(zq, w["z"], w["tau"])


@pytest.mark.slow
def test_mesh_convergence_q4():
    """Successive refinements: the FE mean sigma_z and wall shear converge (self-convergence)."""
    levels = [(4, 28), (8, 56), (16, 112), (32, 224)]
    prof = [_profiles(*lv) for lv in levels]
    d_mean = [np.max(np.abs(prof[k + 1][0] - prof[k][0])) for k in range(len(levels) - 1)]
    d_tau = [np.max(np.abs(prof[k + 1][1] - prof[k][1])) for k in range(len(levels) - 1)]
    print("max change of mean sigma_z per refinement [MPa]:", d_mean)
    print("max change of wall tau per refinement [MPa]:", d_tau)
    assert d_mean[-1] < d_mean[0] and d_tau[-1] < d_tau[0]
    assert d_mean[-1] / d_mean[-2] < 0.7 and d_tau[-1] / d_tau[-2] < 0.7


@pytest.mark.slow
def test_thesis_mesh_50_x_350_against_fourier_bessel():
    case, res = _run(50, 350)
    e = compare_fourier_bessel(case, res)["errors"]
    print(e)
    assert e["section_sigma_z_mean_max_rel"] < 0.02
    assert e["wall_tau_l2_rel"] < 0.03


def _same_shear(nr, nz):
    case, res = _run(nr, nz)
    return compare_fourier_bessel(case, res)["errors"]["same_shear"]


def test_converges_to_the_exact_solution_of_its_own_wall_shear():
    """FE vs the exact series for the FE's own wall friction (the same BVP): the difference
    falls under refinement, u_z at second order (the Janssen-shear difference does not)."""
    coarse, fine = _same_shear(5, 35), _same_shear(10, 70)
    assert fine["u_z_rms_mm"] < coarse["u_z_rms_mm"] / 3.0
    assert fine["sigma_z_rms_over_sigma0"] < coarse["sigma_z_rms_over_sigma0"] / 2.0
    assert fine["sigma_r_rms_over_sigma0"] < coarse["sigma_r_rms_over_sigma0"] / 2.0


@pytest.mark.slow
def test_same_shear_convergence_rates():
    levels = [(5, 35), (10, 70), (20, 140), (40, 280)]
    errs = [_same_shear(*lv) for lv in levels]
    for key in ("u_z_rms_mm", "sigma_z_rms_over_sigma0", "sigma_r_rms_over_sigma0"):
        e = np.array([x[key] for x in errs])
        rates = np.log2(e[:-1] / e[1:])
        print(key, e, "rates", rates)
        assert np.all(rates > 1.0)


def test_frictionless_wall_against_fourier_bessel_is_finite():
    """mu = 0: no wall shear on either side; the comparison's errors are finite (relative to
    sigma_0 where the exact shear vanishes) and the column carries the surcharge unchanged."""
    import warnings

    with warnings.catch_warnings():
        warnings.simplefilter("error", RuntimeWarning)
        case, res = _run(4, 28, **{"wall.mu": 0.0})
        e = compare_fourier_bessel(case, res)["errors"]
    assert np.isfinite(e["wall_tau_max_rel"]) and np.isfinite(e["wall_tau_l2_rel"])
    assert e["wall_tau_max_rel"] < 1e-9 and e["wall_sigma_r_max_rel"] < 1e-6
    sec = section_mean(res.system, res.last.state.stress)
    np.testing.assert_allclose(sec["sigma_z_mean"], case.loading.surcharge, rtol=1e-9)
