"""Numerical checks of the Fourier-Bessel solution (thesis ch. 3, 6.1.1).

Physics, not self-copied numbers: equilibrium and Hooke's law by finite
differences, the boundary conditions, the slice balance against Janssen,
convergence rates in N, agreement with an independent unscaled per-point
implementation, robustness for extreme N/L/R, and the thesis's published
numbers (Janssen error ~3 %, < 0.5 % after two iterations, K -> 0.48-0.49).
"""

from __future__ import annotations

import json

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from fourier_bessel_reference import fields_reference_loop
from granucol import fourier_bessel as fb
from granucol import janssen
from granucol.cases import load_case
from granucol.errors import InputError

R, LCYL = 37.5, 150.0
NU, E, MU, S0 = 0.32, 15.0, 0.36, 0.1
K0 = NU / (1 - NU)


def problem(**changes) -> fb.FourierBesselProblem:
    base = dict(
        radius=R,
        length=LCYL,
        sampling_length=200.0,
        terms=50,
        E=E,
        nu=NU,
        mu=MU,
        K=K0,
        surcharge=S0,
    )
    return fb.FourierBesselProblem(**{**base, **changes})


@pytest.fixture(scope="module")
def thesis_solution() -> fb.FourierBesselSolution:
    return fb.solve(problem())


def gauss_average(solution, z, order=48):
    """Cross-section average of sigma_z by Gauss-Legendre in r (independent of the closed form)."""
    x, w = np.polynomial.legendre.leggauss(order)
    rq = 0.5 * solution.problem.radius * (1 + x)
    wq = 0.5 * solution.problem.radius * w
    sz = solution.fields_arrays(rq, z, ("sigma_z",))["sigma_z"]
    return (2.0 / solution.problem.radius**2) * (rq * wq) @ sz


# ------------------------------------------------------------ construction


def test_from_case_uses_the_case_and_janssen_k():
    case = load_case("alumina-pmma")
    P = fb.from_case(case)
    assert (P.radius, P.length, P.sampling_length, P.terms) == (R, LCYL, 200.0, 50)
    assert P.K == pytest.approx(janssen.k_value("elastic", nu=NU))
    assert fb.from_case(case, terms=7, sampling_length=300.0).terms == 7


@pytest.mark.parametrize(
    ("changes", "field"),
    [
        ({"terms": 0}, "fourier_bessel.terms"),
        ({"sampling_length": 150.0}, "fourier_bessel.sampling_length"),
        ({"sampling_length": 100.0}, "fourier_bessel.sampling_length"),
        ({"nu": 0.5}, "material.nu"),
        ({"nu": -1.0}, "material.nu"),
        ({"E": 0.0}, "material.E"),
        ({"surcharge": 0.0}, "loading.surcharge"),
    ],
)
def test_bad_input_names_the_field(changes, field):
    with pytest.raises(InputError) as info:
        problem(**changes)
    assert info.value.field == field


def test_sampling_length_checked_against_overridden_column_length():
    case = load_case("alumina-pmma", {"column.length": "250 mm"})
    with pytest.raises(InputError) as info:
        fb.from_case(case)
    assert info.value.field == "fourier_bessel.sampling_length"


# ----------------------------------------------------- boundary conditions


def test_top_surcharge_and_wall_conditions(thesis_solution):
    r = np.linspace(0, R, 41)
    z = np.linspace(0, LCYL, 61)
    f = thesis_solution.fields_arrays(r, z)
    np.testing.assert_allclose(f["sigma_z"][:, 0], S0, rtol=0, atol=1e-15)  # eq 3.87
    assert np.max(np.abs(f["u_r"][-1])) < 1e-16  # eq 3.88, round-off
    assert np.max(np.abs(f["u_r"][:, 0])) < 1e-16  # sin(0): no radial slip under the platen
    assert abs(thesis_solution.wall([LCYL])["u_z"][0]) < 1e-14  # rigid shift, section 6.1.1
    assert np.abs(f["u_z"][-1, -1]) < 1e-14
    np.testing.assert_allclose(f["tau_rz"][0], 0.0, atol=1e-15)  # symmetry axis


def test_wall_shear_is_the_janssen_shear(thesis_solution):
    """eq 3.91, compression-positive: tau_rz(R, z) = mu K sigma_0 exp(-2 mu K z / R)."""
    z = np.linspace(0, LCYL, 301)
    exact = janssen.tau_w(z, S0, 0.0, K0, MU, R)
    tau = thesis_solution.fields_arrays([R], z, ("tau_rz",))["tau_rz"][0]
    assert np.max(np.abs(tau - exact)) < 0.01 * exact.max()
    np.testing.assert_allclose(thesis_solution.wall(z)["tau_rz"], tau, rtol=1e-12, atol=1e-16)
    assert np.all(tau[:-1] > 0)  # the wall pushes the pushed column up


@pytest.mark.parametrize(
    "changes",
    [{}, {"radius": 0.01}, {"terms": 2000, "sampling_length": 151.0},
     {"radius": 2000.0, "sampling_length": 150.5, "terms": 2000}],
    ids=["thesis", "tiny-radius", "N2000-short-L", "large-R"],
)
def test_wall_values_are_the_fields_at_the_wall(changes):
    """solution.wall uses the Bessel ratios at r = R exactly (q = 1), the grid evaluation the
    scaled ratios at r = R: both are the same stresses and displacements, to round-off of the
    largest alpha R (small alpha R, where rho^2 overflows; large alpha R, where terms cancel)."""
    s = fb.solve(problem(**changes))
    z = np.linspace(0, LCYL, 41)
    wall = s.wall(z)
    grid = s.fields_arrays([s.problem.radius], z)
    assert set(wall) == set(fb.FIELDS) - {"u_r"}
    for name, values in wall.items():
        scale = np.abs(grid[name]).max()
        np.testing.assert_allclose(values, grid[name][0], rtol=0, atol=1e-12 * scale)
    only = s.wall(z, ("tau_rz",))
    assert set(only) == {"tau_rz"} and np.array_equal(only["tau_rz"], wall["tau_rz"])


def test_closed_form_transform_equals_quadrature():
    P = problem(terms=200)
    alpha = fb.alphas(P.terms, P.sampling_length)
    closed = fb.janssen_shear_coefficients(alpha, P.sampling_length, S0, MU, K0, R)
    quad = fb.cosine_coefficients(lambda z: janssen.tau_w(z, S0, 0.0, K0, MU, R), alpha, 200.0)
    np.testing.assert_allclose(quad, closed, rtol=1e-10, atol=1e-16)


# ------------------------------------------------------ equilibrium, Hooke


def test_equilibrium_and_hooke_by_finite_differences(thesis_solution):
    """eqs 3.19-3.20 and 3.21-3.24 on the evaluated fields (central differences)."""
    h = 1e-3
    r0 = np.array([5.0, 17.0, 30.0, 36.0])
    z0 = np.array([3.0, 40.0, 90.0, 140.0])
    s = thesis_solution

    def at(dr, dz):
        return s.fields_arrays(r0 + dr, z0 + dz)

    c, rp, rm, zp, zm = at(0, 0), at(h, 0), at(-h, 0), at(0, h), at(0, -h)

    def d_r(name):
        return (rp[name] - rm[name]) / (2 * h)

    def d_z(name):
        return (zp[name] - zm[name]) / (2 * h)

    rr = r0[:, None]
    scale = S0 / R
    # compression-positive stresses: the same equations with all stresses negated
    eq_r = d_r("sigma_r") + d_z("tau_rz") + (c["sigma_r"] - c["sigma_theta"]) / rr
    eq_z = d_r("tau_rz") + d_z("sigma_z") + c["tau_rz"] / rr
    assert np.max(np.abs(eq_r)) < 1e-6 * scale
    assert np.max(np.abs(eq_z)) < 1e-6 * scale
    # Hooke with tension-positive stresses = -compression-positive
    st = {k: -c[k] for k in fb.STRESS_FIELDS}
    eps_r = (st["sigma_r"] - NU * (st["sigma_theta"] + st["sigma_z"])) / E
    eps_t = (st["sigma_theta"] - NU * (st["sigma_r"] + st["sigma_z"])) / E
    eps_z = (st["sigma_z"] - NU * (st["sigma_r"] + st["sigma_theta"])) / E
    gamma = st["tau_rz"] * 2 * (1 + NU) / E
    strain = S0 / E
    assert np.max(np.abs(d_r("u_r") - eps_r)) < 1e-6 * strain
    assert np.max(np.abs(c["u_r"] / rr - eps_t)) < 1e-9 * strain
    assert np.max(np.abs(d_z("u_z") - eps_z)) < 1e-6 * strain
    assert np.max(np.abs(d_z("u_r") + d_r("u_z") - gamma)) < 1e-6 * strain


# --------------------------------------------------- slice balance, Janssen


def test_section_average_equals_janssen_sigma_z(thesis_solution):
    """The cross-section mean of sigma_z is the Janssen sigma_z (eq 2.12) at every depth."""
    z = np.linspace(0, LCYL, 151)
    avg = gauss_average(thesis_solution, z)
    # exact slice balance with the series shear: round-off
    np.testing.assert_allclose(avg, thesis_solution.mean_sigma_z(z), rtol=1e-12, atol=1e-15)
    # and Janssen itself up to the (tiny) truncation error of the shear series
    exact = janssen.sigma_z(z, S0, 0.0, K0, MU, R)
    assert np.max(np.abs(avg - exact)) < 1e-4 * S0


def test_section_average_converges_like_n_to_the_minus_two():
    z = np.linspace(0, LCYL, 301)
    exact = janssen.sigma_z(z, S0, 0.0, K0, MU, R)
    ns = np.array([25, 50, 100, 200])
    errors = [np.max(np.abs(fb.solve(problem(terms=int(n))).mean_sigma_z(z) - exact)) for n in ns]
    slope = np.polyfit(np.log(ns), np.log(errors), 1)[0]
    assert slope < -1.8


def test_wall_shear_truncation_error_converges_like_one_over_n():
    """Interior error of the cosine series (kink at 0, jump of the odd extension at L)."""
    z = np.linspace(10, 100, 361)
    exact = janssen.tau_w(z, S0, 0.0, K0, MU, R)
    ns = np.array([50, 100, 200, 400])
    errors = [np.max(np.abs(fb.solve(problem(terms=int(n))).wall(z)["tau_rz"] - exact)) for n in ns]
    slope = np.polyfit(np.log(ns), np.log(errors), 1)[0]
    assert -1.2 < slope < -0.8


def test_sampling_error_grows_towards_l():
    """Fig 3.10: the series must vanish at z = L while the Janssen shear does not."""
    s = fb.solve(problem(terms=20))
    assert abs(s.wall([200.0])["tau_rz"][0]) < 1e-15
    near_end = np.linspace(185, 199, 50)
    inner = np.linspace(20, 100, 50)
    err = lambda zz: np.abs(s.wall(zz)["tau_rz"] - janssen.tau_w(zz, S0, 0.0, K0, MU, R))  # noqa: E731
    assert err(near_end).max() > 5 * err(inner).max()


# --------------------------------------------------------------- numerics


def test_vectorized_equals_unscaled_per_point_loop(thesis_solution):
    r = np.linspace(0, R, 6)
    z = np.linspace(0, LCYL, 7)
    fast = thesis_solution.fields_arrays(r, z)
    slow = fields_reference_loop(thesis_solution, r, z)
    for name in fb.FIELDS:
        np.testing.assert_allclose(
            fast[name], slow[name], rtol=1e-11, atol=1e-13 * np.abs(slow[name]).max()
        )


@pytest.mark.parametrize(
    ("terms", "sampling_length", "radius"),
    [(2000, 151.0, 37.5), (2000, 150.5, 2000.0), (2000, 3000.0, 37.5), (1, 151.0, 0.5)],
)
def test_no_overflow_for_many_terms_short_l_large_r(terms, sampling_length, radius):
    s = fb.solve(problem(terms=terms, sampling_length=sampling_length, radius=radius))
    r = np.linspace(0, radius, 21)
    z = np.linspace(0, LCYL, 31)
    f = s.fields_arrays(r, z)
    assert all(np.isfinite(v).all() for v in f.values())
    assert np.max(np.abs(f["u_r"][-1])) <= 1e-14 * max(1.0, np.max(np.abs(f["u_z"])))
    assert np.isfinite(fb.mu_close(s, z)).all()


def test_finite_beyond_scipys_ive_range():
    """alpha_n R above ~1e10, where scipy's ive returns NaN (aspect ratios R / L of 1e7 and
    more: a 1e-6 mm slab with R = 37.5 mm, or R = 1e10 mm): the asymptotic branch keeps the
    fields finite, u_r(R) = 0 to round-off and the section average equal to the slice
    balance."""
    for changes in ({"length": 1e-6, "sampling_length": 2e-6, "terms": 2000},
                    {"radius": 1e10, "terms": 500}):
        P = problem(**changes)
        s = fb.solve(P)
        assert s.alpha[-1] * P.radius > 1e10
        r = np.linspace(0, P.radius, 11)
        z = np.linspace(0, P.length, 21)
        f = s.fields_arrays(r, z)
        assert all(np.isfinite(v).all() for v in f.values())
        # u_r(R) = X (p - rho) cancels terms of size X = alpha R: round-off is ~ eps X
        X_max = s.alpha[-1] * P.radius
        scale = max(1.0, np.max(np.abs(f["u_z"])))
        assert np.max(np.abs(f["u_r"][-1])) <= 1e-14 * X_max * scale
        np.testing.assert_allclose(gauss_average(s, z), s.mean_sigma_z(z), rtol=1e-6)


def test_dataset_has_coords_units_and_sign_convention(thesis_solution):
    ds = thesis_solution.fields(np.linspace(0, R, 5), np.linspace(0, LCYL, 7))
    assert set(ds.data_vars) == set(fb.FIELDS)
    assert ds["sigma_z"].dims == ("r", "z")
    assert ds["sigma_r"].attrs["units"] == "MPa" and ds["u_z"].attrs["units"] == "mm"
    assert ds.attrs["sign_convention"] == "compression-positive"
    assert ds["r"].attrs["units"] == "mm"


# ---------------------------------------------------------- zero axial stress


@pytest.mark.parametrize("terms", [1, 5, 50, 500, 2000])
@pytest.mark.parametrize("ratio", [1.01, 1.1, 1.333, 2.0, 10.0])
def test_sigma_z_at_column_end_stays_positive(terms, ratio):
    """Section 3.6.1: no finite length takes the whole surcharge, for any N and L."""
    s = fb.solve(problem(terms=terms, sampling_length=ratio * LCYL))
    sz = s.fields_arrays(np.linspace(0, R, 41), [LCYL], ("sigma_z",))["sigma_z"]
    assert np.all(sz > 0)
    assert s.mean_sigma_z([LCYL])[0] > 0


@settings(max_examples=60, deadline=None)
@given(terms=st.integers(1, 2000), ratio=st.floats(1.0001, 20.0))
def test_mean_sigma_z_at_column_end_positive_hypothesis(terms, ratio):
    """Thesis setting (mu = 0.36): the section mean at Lcyl stays positive for every N and L."""
    s = fb.solve(problem(terms=terms, sampling_length=ratio * LCYL))
    assert s.mean_sigma_z([LCYL])[0] > 0


@settings(max_examples=40, deadline=None)
@given(terms=st.integers(50, 2000), ratio=st.floats(1.0001, 20.0), mu=st.floats(0.01, 1.0))
def test_mean_sigma_z_positive_for_strong_friction_with_enough_terms(terms, ratio, mu):
    """With strong friction the Janssen value at Lcyl is small (2e-3 MPa for mu = 1) and a
    coarse series (N < ~30) can overshoot it (found by hypothesis: N = 1, L = 1.5 Lcyl,
    mu = 1 gives -2.4e-3 MPa); from N = 50 on the mean stays positive."""
    s = fb.solve(problem(terms=terms, sampling_length=ratio * LCYL, mu=mu))
    assert s.mean_sigma_z([LCYL])[0] > 0


def test_coarse_series_with_strong_friction_can_go_negative():
    s = fb.solve(problem(terms=1, sampling_length=1.5 * LCYL, mu=1.0))
    assert s.mean_sigma_z([LCYL])[0] < 0 < janssen.sigma_z(LCYL, S0, 0.0, K0, 1.0, R)


# ------------------------------------------------ mu_close and the iteration


def janssen_error(mu_close, z, upto=100.0):
    sel = z <= upto
    rel = np.abs(mu_close[sel] / MU - 1)
    return rel.mean(), rel.max()


@pytest.fixture(scope="module")
def improvement():
    return fb.improve(problem(), 2, z=np.linspace(0, LCYL, 301))


def test_thesis_janssen_error_about_three_percent(improvement):
    """Fig 3.12: mu_close of the Janssen-shear solution lies about 3 % below mu."""
    z = improvement.z
    mean, worst = janssen_error(improvement.iterations[0].mu_close, z)
    assert 0.02 < mean < 0.035 and worst < 0.04
    assert np.all(improvement.iterations[0].mu_close[z <= 100] < MU)


def test_thesis_two_iterations_below_half_a_percent(improvement):
    """Fig 3.15: two iterations bring mu_close within 0.5 % (mean over 0-10 cm)."""
    z = improvement.z
    errors = [janssen_error(it.mu_close, z)[0] for it in improvement.iterations]
    assert errors[2] < 0.005 and errors[1] < errors[0] / 5
    # the remaining max is the truncation ripple of N = 50 and shrinks with N
    fine = fb.improve(problem(terms=200), 2, z=z)
    assert janssen_error(fine.iterations[2].mu_close, z)[1] < 0.003


def test_thesis_k_function_rises_to_048_049(improvement):
    """Fig 3.14: K(z) starts at nu/(1-nu) and rises to about 0.48-0.49."""
    z = improvement.z
    for it in improvement.iterations[1:]:
        assert it.K[0] == pytest.approx(K0, abs=2e-3)
        assert 0.48 < it.K[z == 100.0][0] < 0.49
        assert np.all((it.K > 0.469) & (it.K < 0.49))


def test_k_closer_at_top_is_the_elastic_ratio(thesis_solution):
    """sigma_r(R, 0) is the uniform-compression value nu/(1-nu) sigma_0 exactly."""
    assert thesis_solution.wall([0.0])["sigma_r"][0] == pytest.approx(K0 * S0, rel=1e-14)


def test_profile_variant_converges_and_tolerance_stops_early():
    z = np.linspace(0, LCYL, 151)
    prof = fb.improve(problem(), 3, z=z, method="profile")
    errors = [janssen_error(it.mu_close, z)[0] for it in prof.iterations]
    assert errors[-1] < 0.005 and errors[1] < errors[0] / 5
    early = fb.improve(problem(), 10, z=z, tolerance=0.02)
    assert len(early.iterations) == 2  # iteration 0 above 2 %, iteration 1 below


def test_janssen_sigma_z_with_variable_k():
    z = np.linspace(0, 200, 41)
    const = fb.janssen_sigma_z_of_K(z, lambda zz: np.full_like(zz, K0), S0, MU, R)
    np.testing.assert_allclose(const, janssen.sigma_z(z, S0, 0.0, K0, MU, R), rtol=1e-13)
    reg = fb.fit_k_regression(z, 0.47 + 0.01 * (1 - np.exp(-z / 10)), scale=10.0)
    np.testing.assert_allclose(reg(z), 0.47 + 0.01 * (1 - np.exp(-z / 10)), atol=1e-12)
    numeric = fb.janssen_sigma_z_of_K(z, reg, S0, MU, R)
    closed = S0 * np.exp(-2 * MU / R * reg.integral(z))
    np.testing.assert_allclose(numeric, closed, rtol=1e-12)
    # and the slice ODE of the shared Janssen model with the same K(z) (DOP853)
    column = janssen.JanssenColumn(radius=R, K=reg, mu=MU)
    np.testing.assert_allclose(numeric, column.sigma_z(z, S0), rtol=1e-9)


# --------------------------------------------------------------------- CLI


def test_cli_json_shape(cli_json):
    data = cli_json("fourier-bessel", "--points", "31", "--iterations", "1")
    assert {"z", "iterations", "terms", "sampling_length"} <= set(data)
    assert data["terms"] == 50 and data["sampling_length"] == 200.0
    assert len(data["z"]) == 31 and len(data["iterations"]) == 2
    for it in data["iterations"]:
        assert len(it["K"]) == 31 and len(it["mu_close"]) == 31
    assert data["iterations"][0]["K"] == [pytest.approx(K0)] * 31


def test_cli_options_override_case(cli_json):
    data = cli_json(
        "fourier-bessel",
        "--terms",
        "20",
        "--sampling-length",
        "25 cm",
        "--iterations",
        "0",
        "--points",
        "11",
    )
    assert data["terms"] == 20 and data["sampling_length"] == pytest.approx(250.0)
    assert len(data["iterations"]) == 1
    data = cli_json("fourier-bessel", "--set", "fourier_bessel.terms=30", "--iterations", "0")
    assert data["terms"] == 30


@pytest.mark.parametrize(
    "args",
    [
        ("--terms", "0"),
        ("--sampling-length", "150 mm"),
        ("--sampling-length", "3 s"),
        ("--set", "column.length=250mm"),
        ("--set", "material.nu=0.6"),
        ("--set", "fourier_bessel.terms=0"),
        ("--points", "1"),
        ("--iterations", "-1"),
        ("--method", "spline"),
        ("--set", "loading.surcharge=0MPa"),
    ],
)
def test_cli_bad_input_exits_2_with_one_line(cli, args):
    code, out, err = cli("fourier-bessel", *args)
    assert code == 2
    assert out == ""
    assert len(err.strip().splitlines()) == 1 and err.startswith("error:")
    if args[0] != "--set":  # an option's error names the option the user typed
        assert err.startswith(f"error: {args[0]}:"), err


def test_cli_out_writes_figures_and_netcdf(cli, tmp_path):
    import xarray as xr

    code, out, err = cli("fourier-bessel", "--points", "41", "--out", str(tmp_path), "--json")
    assert code == 0, err
    json.loads(out)
    names = {p.name for p in tmp_path.iterdir()}
    for fig in ("3_8", "3_9", "3_10", "3_11", "3_12", "3_14", "3_15", "6_4", "6_9"):
        assert any(n.startswith(f"fig{fig}_") and n.endswith(".png") for n in names), fig
    ds = xr.open_dataset(tmp_path / "fourier_bessel_fields.nc", engine="h5netcdf")
    assert set(fb.FIELDS) <= set(ds.data_vars) and ds.attrs["sign_convention"]
    assert not any(n.endswith(".tmp") for n in names)


# ------------------------------------------------ extreme but valid inputs


@pytest.mark.parametrize("method", ["regression", "profile"])
@pytest.mark.parametrize(
    "changes",
    [{"radius": 0.01}, {"mu": 100.0}, {"mu": 3.0}, {"mu": 3.0, "terms": 500}],
    ids=["tiny-radius", "mu-100", "mu-3", "mu-3-N500"],
)
def test_improvement_stays_finite_when_the_decay_is_not_resolved(changes, method):
    """A decay length far below the series resolution: sigma_z^J underflows (mu = 100 or
    R = 0.01 mm: exp(-5000)), the ratio of eq 3.119 is 0/0 there and the series can put the
    wall in tension. The iteration must still give finite K and mu_close, without warnings."""
    import warnings

    with warnings.catch_warnings():
        warnings.simplefilter("error")
        result = fb.improve(problem(**changes), iterations=2, method=method)
    for it in result.iterations:
        assert np.all(np.isfinite(it.K)) and np.all(np.isfinite(it.mu_close))
        assert np.isfinite(it.error(changes.get("mu", MU))["max"])


def test_frictionless_wall_is_uniform_compression_with_zero_error():
    """mu = 0: no wall shear, the polynomial state alone; mu_close = 0 exactly, the Janssen
    error is the absolute |mu_close| = 0 (not 0/0) and K_closer is nu/(1-nu) everywhere."""
    result = fb.improve(problem(mu=0.0), iterations=2)
    for it in result.iterations:
        assert it.error(0.0) == {"max": 0.0, "mean": 0.0}
        np.testing.assert_allclose(it.K, K0, rtol=1e-12)
