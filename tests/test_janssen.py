import math

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st
from scipy.integrate import quad

from granucol import janssen as j
from granucol.cases import load_case
from granucol.errors import InputError

R, L, MU = 37.5, 150.0, 0.36
K_ELASTIC = 0.32 / 0.68


# ------------------------------------------------------------ thesis numbers
@pytest.mark.parametrize("support", [0.010, 0.006, 0.002])
def test_mobilization_closed_form_to_1e9(support):
    expected = support * math.exp(2 * MU * K_ELASTIC * L / R)  # eq 6.7
    assert j.mobilization_stress(support, 0.0, K_ELASTIC, MU, R, L) == pytest.approx(
        expected, rel=1e-9)


@pytest.mark.parametrize(
    ("support", "thesis"), [(0.010, 0.0388), (0.006, 0.0233), (0.002, 0.0078)],
)
def test_thesis_mobilization_numbers(support, thesis):
    # Fig 6.18 prints three digits; they follow from K = nu/(1-nu) = 0.4706 ...
    from_elastic = j.mobilization_stress(support, 0.0, K_ELASTIC, MU, R, L)
    assert round(from_elastic, 4) == pytest.approx(thesis, abs=1e-12)
    # ... not from the rounded K = 0.47 (eq 6.7 evaluated here, independently of the
    # implementation), whose fourth digit is one lower
    with_047 = support * math.exp(2 * MU * 0.47 * L / R)
    assert j.mobilization_stress(support, 0.0, 0.47, MU, R, L) == pytest.approx(with_047, rel=1e-12)
    assert round(with_047, 4) == pytest.approx(thesis - 0.0001, abs=1e-12)


def test_k_rules():
    phi = math.radians(37.0)
    s = math.sin(phi)
    assert j.k_value("elastic", nu=0.32) == pytest.approx(0.4705882352941)
    assert j.k_value("rankine-active", phi_rad=phi) == pytest.approx((1 - s) / (1 + s))
    assert j.k_value("rankine-passive", phi_rad=phi) == pytest.approx((1 + s) / (1 - s))
    assert j.k_value("jaky", phi_rad=phi) == pytest.approx(1 - s)
    assert j.k_value("en1991-4", phi_rad=phi) == pytest.approx(1.1 * (1 - s))
    # Walker/AS 3774 reduces to Rankine active for a frictionless wall and grows with mu
    assert j.k_value("as3774", phi_rad=phi, mu=0.0) == pytest.approx((1 - s) / (1 + s))
    assert j.k_value("as3774", phi_rad=phi, mu=0.36) > j.k_value("as3774", phi_rad=phi, mu=0.0)
    with pytest.raises(InputError) as info:
        j.k_value("as3774", phi_rad=phi, mu=0.8)  # mu > tan(37 deg)
    assert info.value.field == "wall.mu"


# ------------------------------------------------------------ equilibrium
def test_closed_form_satisfies_slice_equilibrium_and_force_balance():
    gamma, s0, K = 6.8e-6, 0.05, K_ELASTIC
    z = np.linspace(0.0, L, 2001)
    s = j.sigma_z(z, s0, gamma, K, MU, R)
    ds = np.gradient(s, z, edge_order=2)
    residual = ds - (gamma - 2.0 / R * MU * K * s)  # eq 2.10
    assert np.max(np.abs(residual)) < 1e-9
    # whole column: top force + weight = bottom force + wall friction
    area, perimeter = math.pi * R**2, 2 * math.pi * R
    friction, _ = quad(lambda x: j.tau_w(x, s0, gamma, K, MU, R), 0.0, L, epsabs=1e-14)
    bottom = float(j.sigma_z(L, s0, gamma, K, MU, R))
    balance = s0 * area + gamma * area * L - bottom * area - friction * perimeter
    assert abs(balance) < 1e-10 * s0 * area
    np.testing.assert_allclose(j.sigma_r(z, s0, gamma, K, MU, R), K * s)
    np.testing.assert_allclose(j.tau_w(z, s0, gamma, K, MU, R), MU * K * s)


def test_wall_shear_tends_to_gamma_r_over_2():
    gamma = 6.77e-6
    deep = 200 * R
    closed = float(j.tau_w(deep, 0.1, gamma, K_ELASTIC, MU, R))
    assert closed == pytest.approx(gamma * R / 2, rel=1e-9)  # eq 2.16
    column = j.JanssenColumn(R, lambda z: np.full_like(z, K_ELASTIC), MU, gamma)
    assert float(column.tau_w(np.array([deep]), 0.1)[0]) == pytest.approx(gamma * R / 2, rel=1e-8)


# ------------------------------------------------------------ generalized ODE
@pytest.mark.parametrize("gamma", [0.0, 6.8e-6, 2e-4])
def test_ode_agrees_with_closed_form(gamma):
    const = j.JanssenColumn(R, K_ELASTIC, MU, gamma)
    ode = j.JanssenColumn(R, lambda z: np.full_like(z, K_ELASTIC), lambda s: 0 * s + MU, gamma)
    z = np.linspace(0.0, 4 * L, 57)
    np.testing.assert_allclose(ode.sigma_z(z, 0.1), const.sigma_z(z, 0.1), rtol=1e-8)
    for direction in ("down", "up"):
        for length in (75.0, 150.0, 225.0):
            a = ode.mobilization_stress(0.01, length, direction)
            b = const.mobilization_stress(0.01, length, direction)
            assert a == pytest.approx(b, rel=1e-8)


def test_stress_dependent_friction_against_bernoulli_solution():
    # mu = m0 + m1 sigma_r: d sigma/dz = -(2K/R)(m0 + m1 K sigma) sigma, a Bernoulli ODE
    m0, m1, s0 = 0.3, 2.0, 0.1
    column = j.JanssenColumn(R, K_ELASTIC, lambda sr: m0 + m1 * sr)
    z = np.linspace(0.0, L, 31)
    b = 2 * K_ELASTIC * m0 / R
    exact = s0 * np.exp(-b * z) / (1 + K_ELASTIC * m1 / m0 * s0 * (1 - np.exp(-b * z)))
    np.testing.assert_allclose(column.sigma_z(z, s0), exact, rtol=1e-9)


def test_depth_dependent_k_against_closed_form():
    K0, K1, s0 = 0.4706, 2e-4, 0.1
    column = j.JanssenColumn(R, lambda z: K0 + K1 * z, MU)
    z = np.linspace(0.0, L, 31)
    exact = s0 * np.exp(-2 * MU / R * (K0 * z + K1 * z**2 / 2))
    np.testing.assert_allclose(column.sigma_z(z, s0), exact, rtol=1e-9)


# ------------------------------------------------------------ mobilization, both directions
@pytest.mark.parametrize("direction", ["down", "up"])
def test_mobilization_profile_meets_both_ends_and_balances_forces(direction):
    gamma, support = 1e-5, 0.004
    column = j.JanssenColumn(R, K_ELASTIC, MU, gamma)
    load = column.mobilization_stress(support, L, direction)
    z = np.linspace(0.0, L, 3001)
    s = column.mobilization_profile(z, support, L, direction)
    top, bottom = (load, support) if direction == "down" else (support, load)
    assert s[0] == pytest.approx(top, rel=1e-9)
    assert s[-1] == pytest.approx(bottom, rel=1e-9)
    # friction opposes the motion: down -> acts up on the column, up -> acts down
    area, perimeter = math.pi * R**2, 2 * math.pi * R
    friction = np.trapezoid(MU * K_ELASTIC * s, z) * perimeter
    weight = gamma * area * L
    sign = 1.0 if direction == "down" else -1.0
    balance = top * area + weight - bottom * area - sign * friction
    assert abs(balance) < 1e-6 * load * area


def test_weight_helps_a_push_down_and_hinders_a_push_up():
    dry = j.mobilization_stress(0.01, 0.0, K_ELASTIC, MU, R, L, "down")
    heavy = 6.8e-6
    assert j.mobilization_stress(0.01, heavy, K_ELASTIC, MU, R, L, "down") < dry
    assert j.mobilization_stress(0.01, heavy, K_ELASTIC, MU, R, L, "up") > dry
    assert j.mobilization_stress(0.01, 0.0, K_ELASTIC, MU, R, L, "up") == pytest.approx(dry)


def test_mobilization_linear_in_support_exponential_in_length():
    s = [j.mobilization_stress(x, 0.0, K_ELASTIC, MU, R, L) for x in (0.002, 0.006, 0.010)]
    assert s[1] - s[0] == pytest.approx(s[2] - s[1], rel=1e-12)
    lengths = np.array([75.0, 150.0, 225.0])
    logs = np.log([j.mobilization_stress(0.01, 0.0, K_ELASTIC, MU, R, x) for x in lengths])
    slope = np.polyfit(lengths, logs, 1)[0]
    assert slope == pytest.approx(2 * MU * K_ELASTIC / R, rel=1e-12)


# ------------------------------------------------------------ bounds and spring
def test_bounds_bracket_the_nominal_value_at_the_corners_when_weightless():
    b = j.mobilization_bounds(0.01, 0.0, R, L, (0.30, 0.42), K_range=(0.40, 0.55))
    nominal = j.mobilization_stress(0.01, 0.0, K_ELASTIC, MU, R, L)
    assert b.min < nominal < b.max
    assert b.min == pytest.approx(j.mobilization_stress(0.01, 0.0, 0.40, 0.30, R, L), rel=1e-9)
    assert b.max == pytest.approx(j.mobilization_stress(0.01, 0.0, 0.55, 0.42, R, L), rel=1e-9)


def test_bounds_from_phi_range_with_a_rule():
    phi = (math.radians(33), math.radians(41))
    b = j.mobilization_bounds(0.01, 0.0, R, L, (0.3, 0.4), phi_range_rad=phi, K_rule="jaky")
    corners = [j.mobilization_stress(0.01, 0.0, 1 - math.sin(p), m, R, L)
               for p in phi for m in (0.3, 0.4)]
    assert b.min == pytest.approx(min(corners), rel=1e-9)
    assert b.max == pytest.approx(max(corners), rel=1e-9)


def test_spring_design_keeps_the_bed_compressed_and_inverts():
    column = j.JanssenColumn(R, K_ELASTIC, MU, 0.0)
    d = column.spring_design(0.01, L, safety_factor=1.0)
    z = np.linspace(0, L, 501)
    assert np.min(column.sigma_z(z, d.top_stress)) == pytest.approx(0.01, rel=1e-12)
    assert d.force == pytest.approx(d.top_stress * math.pi * R**2)
    assert column.compressed_length(d.top_stress, 0.01) == pytest.approx(L, rel=1e-12)
    d2 = column.spring_design(0.01, L, safety_factor=1.5)
    assert d2.force == pytest.approx(1.5 * d.force)


def test_spring_design_with_heavy_material_is_bounded_by_the_top():
    gamma = 1e-3  # gamma/a above sigma_min: stress grows with depth, the top is critical
    column = j.JanssenColumn(R, K_ELASTIC, MU, gamma)
    d = column.spring_design(0.01, L)
    assert d.top_stress_required == pytest.approx(0.01)
    assert math.isinf(column.compressed_length(0.02, 0.01))


def test_spring_design_general_matches_closed_form():
    closed = j.JanssenColumn(R, K_ELASTIC, MU, 6.8e-6).spring_design(0.01, L)
    general = j.JanssenColumn(R, lambda z: 0 * z + K_ELASTIC, MU, 6.8e-6).spring_design(0.01, L)
    assert general.top_stress_required == pytest.approx(closed.top_stress_required, rel=1e-7)


# ------------------------------------------------------------ zero axial stress, section 3.6
@settings(max_examples=300, deadline=None)
@given(
    s0=st.floats(1e-9, 1.0),
    gamma=st.floats(0.0, 1e-3),
    K=st.floats(0.01, 3.0),
    mu=st.floats(0.0, 1.0),
    radius=st.floats(1.0, 1000.0),
    depth_in_radii=st.floats(0.0, 50.0),
)
def test_axial_stress_never_reaches_zero_at_finite_depth(s0, gamma, K, mu, radius,
                                                         depth_in_radii):
    z = depth_in_radii * radius
    value = float(j.sigma_z(z, s0, gamma, K, mu, radius))
    assert value > 0.0
    a = j.decay_rate(K, mu, radius)
    asymptote = gamma / a if a > 0 else math.inf
    assert value >= min(s0, asymptote) * (1 - 1e-12)  # monotonic between sigma_0 and gamma/a


def test_profile_dataset_from_case():
    ds = j.profile(load_case(), points=11)
    assert ds["sigma_z"].attrs["sign_convention"] == "compression-positive"
    assert float(ds["sigma_z"][0]) == pytest.approx(0.1)
    assert ds.attrs["K"] == pytest.approx(K_ELASTIC)


# ------------------------------------------------------------- wall regime
@pytest.mark.parametrize(("mu", "phi_deg", "regime"),
                         [(0.36, 37.0, "wall-slip"), (0.75, 37.0, "wall-slip"),
                          (0.76, 37.0, "internal-shear"), (0.9, 37.0, "internal-shear"),
                          (0.0, 0.0, "wall-slip"), (0.1, 0.0, "internal-shear")])
def test_wall_regime_compares_mu_with_tan_phi(mu, phi_deg, regime):
    # tan 37 deg = 0.7536: a wall friction angle atan(mu) above phi shears the material
    result = j.wall_regime(mu, math.radians(phi_deg))
    assert result.regime == regime
    assert result.tan_phi == pytest.approx(math.tan(math.radians(phi_deg)))
    assert result.to_dict() == {"wall_regime": regime, "tan_phi": result.tan_phi}


def test_wall_regime_of_case():
    c = load_case()
    assert j.wall_regime_of_case(c).regime == "wall-slip"
    rough = c.with_overrides({"wall.mu": 0.9})
    assert j.wall_regime_of_case(rough).rough_wall
    assert "tan(material.phi)" in j.wall_regime_of_case(rough).warning()


# ------------------------------------------------- an overflow names its cause
@pytest.mark.parametrize(("mu", "K", "radius", "length", "field"),
                         [(1000.0, K_ELASTIC, R, L, "wall.mu"),
                          (MU, K_ELASTIC, 0.001, L, "column.radius"),
                          (MU, K_ELASTIC, R, 1e6, "column.length"),
                          (MU, 1e4, R, L, "janssen.K")])
def test_overflow_names_the_key_that_caused_it(mu, K, radius, length, field):
    assert 2 * mu * K * length / radius > j.MAX_EXPONENT  # each really overflows exp
    with pytest.raises(InputError) as info:
        j.mobilization_stress(0.01, 0.0, K, mu, radius, length)
    assert info.value.field == field


def test_overflow_in_bounds_names_the_range():
    with pytest.raises(InputError) as info:
        j.mobilization_bounds(0.01, 0.0, R, L, mu_range=(0.3, 1000.0), K_range=(0.4, 0.5))
    assert info.value.field == "mu_range"


def test_k_rule_k0_nc_takes_the_measured_loading_ratio(cli):
    """janssen.K = "k0_nc": K is material.k0_nc (the cap's loading ratio, nu then nu_ur), and
    the mobilization stress is eq 6.7 with it; without material.k0_nc it exits 2."""
    import math

    from granucol.janssen.column import case_k
    from granucol.mobilization.janssen import janssen_mobilization

    case = load_case("alumina-pmma", {"janssen.K": "k0_nc", "material.k0_nc": 0.47,
                                      "material.nu": 0.2})
    assert case_k(case) == 0.47
    s = janssen_mobilization(case)["sigma_load"]
    c = case.column
    assert s == pytest.approx(case.loading.support * math.exp(2 * 0.36 * 0.47 * c.length
                                                             / c.radius), rel=1e-12)
    code, out, err = cli("janssen", "--set", "janssen.K=k0_nc", "--json")
    assert code == 2 and out == ""
    assert "janssen.K" in err and "material.k0_nc" in err


# ------------------------------------------------------------ the effective mu K (eq 6.7 backwards)
@pytest.mark.parametrize("direction", ["up", "down"])
@pytest.mark.parametrize("support", [0.0, 1e-4, 2e-3])
@pytest.mark.parametrize("mu_k", [0.02, 0.2, 0.9])
def test_effective_mu_k_inverts_the_janssen_column_with_weight(direction, support, mu_k):
    gamma, radius, length = 6.8e-6, 37.5, 150.0
    if direction == "down" and support == 0.0:
        pytest.skip("a column pushed down onto no support slides under its own weight")
    sigma = j.mobilization_stress(support, gamma, mu_k, 1.0, radius, length, direction)
    frictionless = support + (gamma if direction == "up" else -gamma) * length
    if sigma <= frictionless:  # down with a small support: below the frictionless value
        assert j.effective_mu_k(sigma, support, gamma, radius, length, direction) == 0.0
        return
    found = j.effective_mu_k(sigma, support, gamma, radius, length, direction)
    assert found == pytest.approx(mu_k, rel=1e-9)


def test_effective_mu_k_of_a_weightless_column_is_eq_6_7_read_backwards():
    # gamma = 0: sigma_load = sigma_sup exp(2 mu K L / R)
    radius, length, support = 37.5, 150.0, 0.01
    sigma = support * math.exp(2 * 0.34 * length / radius)
    assert j.effective_mu_k(sigma, support, 0.0, radius, length, "up") == pytest.approx(0.34)


def test_effective_mu_k_is_zero_for_the_weight_alone_and_nan_beyond_reach():
    gamma, radius, length = 6.8e-6, 37.5, 150.0
    assert j.effective_mu_k(gamma * length, 0.0, gamma, radius, length, "up") == 0.0
    assert math.isnan(j.effective_mu_k(1e300, 0.0, gamma, radius, length, "up"))
    with pytest.raises(InputError, match="up"):
        j.effective_mu_k(1.0, 0.0, gamma, radius, length, "sideways")
