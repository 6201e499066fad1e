"""Each fit recovers the generating parameters of the synthetic data within its 95 % interval."""

import math
from importlib import resources
from pathlib import Path

import numpy as np
import pytest

from granucol.identification import elastic, failure, friction, hardening, synthetic
from granucol.identification import weight_volume as wv
from granucol.identification.tables import Column, Table

DATA = Path(str(resources.files("granucol.identification").joinpath("data")))
TRUE = synthetic.TRUE


def table(columns, name="mem.csv", metadata=None) -> Table:
    cols = {k: np.asarray(v, dtype=float) for k, v in columns.items()}
    n = len(next(iter(cols.values())))
    return Table(Path(name), cols, metadata or {}, np.arange(2, n + 2))


def fits_of(data, seed=0):
    """Every fit of one generated data set (dict name -> (estimate, true value))."""
    fr = friction.fit_friction(table(data["friction"]), synthetic.TUBE_RADIUS_MM)
    oe = elastic.fit_oedometer(table(data["oedometer"]))
    tr = elastic.fit_triaxial(table(data["triaxial"]))
    mc = failure.fit_mohr_coulomb(table(data["failure"]))
    w = wv.fit_weight_volume(table(data["weight_volume"]))
    true_wv = wv.weight_volume_relations(100.0, TRUE["fill_depth_mm"], 75.0, 1.8)
    return {
        "mu": (fr.mu, TRUE["mu"]),
        "M": (oe.modulus, TRUE["M"]),
        "E": (tr.modulus, TRUE["E"]),
        "nu": (elastic.poisson_estimate(tr.modulus, oe.modulus),
               elastic.poisson_from_E_M(TRUE["E"], TRUE["M"])),
        "phi": (mc.phi_deg, TRUE["phi_deg"]),
        "c": (mc.cohesion, TRUE["cohesion"]),
        "alpha": (mc.alpha, 0.2897675275039681),
        "void_ratio": (w.void_ratio, float(true_wv["void_ratio"])),
        "porosity": (w.porosity, float(true_wv["porosity"])),
        "density": (w.density_g_per_cm3, float(true_wv["density_g_per_cm3"])),
    }


def test_shipped_files_are_the_seeded_generator_output():
    data = synthetic.generate(synthetic.SEED)
    for name, fname in synthetic.FILES.items():
        text = (DATA / fname).read_text(encoding="utf-8")
        assert text == synthetic.csv_text(name, data[name], synthetic.SEED), fname
        assert text.startswith("# SYNTHETIC")


def test_shipped_data_fits_recover_generating_values():
    fr = friction.load_friction(DATA / "friction.csv", synthetic.TUBE_RADIUS_MM)
    oe = elastic.load_oedometer(DATA / "oedometer.csv")
    tr = elastic.load_triaxial(DATA / "triaxial.csv")
    mc = failure.load_failure(DATA / "failure.csv")
    fl = hardening.load_flowmeter(DATA / "flowmeter.csv")
    w = wv.load_weight_volume(DATA / "weight_volume.csv")
    assert fr.mu.contains(0.36)
    assert oe.modulus.contains(21.5) and len(oe.branches) == 10
    assert tr.modulus.contains(15.0) and len(tr.branches) == 3
    assert mc.phi_deg.contains(37.0) and mc.cohesion.contains(0.0)
    assert mc.alpha.contains(0.2897675275039681)
    assert fl.W.contains(0.28) and fl.D.contains(7.25)
    true_wv = wv.weight_volume_relations(100.0, 32.8, 75.0, 1.8)
    assert w.void_ratio.contains(float(true_wv["void_ratio"]))
    assert w.porosity.contains(float(true_wv["porosity"]))
    assert w.density_g_per_cm3.contains(float(true_wv["density_g_per_cm3"]))
    nu = elastic.poisson_estimate(tr.modulus, oe.modulus)
    assert nu.contains(elastic.poisson_from_E_M(15.0, 21.5))


def test_intervals_have_roughly_their_coverage():
    """Over 40 independent data sets the 95 % intervals cover the truth >= 85 % of the time.

    (A single fixed seed misses a 95 % interval one time in twenty; the coverage is the test.)
    """
    hits: dict[str, int] = {}
    n = 40
    for seed in range(100, 100 + n):
        for name, (est, true) in fits_of(synthetic.generate(seed)).items():
            hits[name] = hits.get(name, 0) + est.contains(true)
    for name, count in hits.items():
        assert count >= 0.85 * n, (name, count)


def test_flowmeter_bootstrap_coverage():
    """20 data sets: the bootstrap 95 % intervals of W and D cover the truth >= 80 % of the time."""
    n, hits = 20, np.zeros(2)
    for seed in range(200, 200 + n):
        data = synthetic.generate(seed)["flowmeter"]
        fit = hardening.fit_flowmeter(table(data), synthetic.SPECIMEN_VOLUME_MM3, n_bootstrap=50)
        hits += [fit.W.contains(0.28), fit.D.contains(7.25)]
    assert np.all(hits >= 0.8 * n), hits


# ------------------------------------------------------------- noise-free physics


def test_simpson_integral_of_the_exact_flow_is_eq_4_14():
    """Integrating Q = V0 W D exp(-D p) dp/dt over a linear ramp gives eq 4.14 (Simpson, h^4)."""
    V0, W, D, rate = 2.0e5, 0.28, 7.25, 0.4 / 600
    errors = []
    for dt in (20.0, 10.0):
        t = np.arange(0, 600 + 1e-9, dt)
        q = V0 * W * D * np.exp(-D * rate * t) * rate
        eps = hardening.plastic_volumetric_strain(t, q, V0)
        errors.append(np.max(np.abs(eps - hardening.hardening_law(rate * t, W, D))))
    assert errors[1] < 1e-6
    assert errors[0] / errors[1] > 10  # fourth order: ~16


def test_flowmeter_noise_free_recovers_exactly_also_from_nonzero_start():
    V0, W, D, rate = 2.0e5, 0.3, 5.0, 0.001
    t = np.arange(0, 500 + 1e-9, 1.0)
    p = 0.05 + rate * t
    q = V0 * W * D * np.exp(-D * p) * rate * 60 / 1000  # mL/min
    fit = hardening.fit_flowmeter(
        table({"time_s": t, "flow_rate_mL_per_min": q, "cell_pressure_MPa": p}), V0,
        n_bootstrap=20)
    assert fit.W.value == pytest.approx(W, rel=1e-6)
    assert fit.D.value == pytest.approx(D, rel=1e-6)


def test_mohr_coulomb_exact_circles_with_cohesion():
    phi, c = 30.0, 0.02
    s3 = np.array([0.05, 0.1, 0.2, 0.3])
    n_phi = (1 + math.sin(math.radians(phi))) / (1 - math.sin(math.radians(phi)))
    s1 = s3 * n_phi + 2 * c * math.sqrt(n_phi)
    fit = failure.fit_mohr_coulomb(table({"cell_pressure_MPa": s3, "peak_axial_stress_MPa": s1}))
    assert fit.phi_deg.value == pytest.approx(phi, abs=1e-8)
    assert fit.cohesion.value == pytest.approx(c, abs=1e-10)


def test_negative_intercept_is_clipped_to_zero_cohesion():
    s3 = np.array([0.05, 0.1, 0.2, 0.3])
    s1 = 4.0 * s3 - 0.02  # would need c < 0
    fit = failure.fit_mohr_coulomb(table({"cell_pressure_MPa": s3, "peak_axial_stress_MPa": s1}))
    assert fit.cohesion.value == 0.0 and fit.cohesion.ci95[0] == 0.0


def test_friction_noise_free_constant_mu():
    x = np.repeat([0.04, 0.08, 0.12, 0.16], 4)
    sr = synthetic.radial_stress_true(x)
    area = math.pi * 4.75**2
    wall = 2 * math.pi * 37.5 * 50.0
    fit = friction.fit_friction(table({
        "axial_stress_MPa": x, "sensor_depth_mm": np.tile([10, 20, 30, 40], 4),
        "sensor_radial_force_N": sr * area, "critical_tube_weight_N": 0.36 * sr * wall,
    }), 37.5)
    assert fit.mu.value == pytest.approx(0.36, rel=1e-10)
    mu, _ = fit.mu_of(np.linspace(0.04, 0.16, 7))
    np.testing.assert_allclose(mu, 0.36, rtol=1e-10)
    assert fit.test_axial_stress.size == 4  # rows of one test counted once


def test_unloading_branches_of_a_multi_cycle_path_with_noise():
    rng = np.random.default_rng(0)
    load = np.concatenate([np.linspace(0, 1, 20), np.linspace(1, 0.2, 10)[1:],
                           np.linspace(0.2, 1.5, 15)[1:], np.linspace(1.5, 0, 12)[1:]])
    noisy = load + 0.005 * rng.standard_normal(load.size)
    branches = elastic.find_unloading_branches(noisy)
    assert len(branches) == 2
    (a1, b1), (a2, b2) = branches
    assert abs(a1 - 19) <= 1 and abs(b1 - 29) <= 1 and abs(a2 - 42) <= 1 and b2 == load.size
    assert elastic.find_unloading_branches(np.linspace(0, 1, 30)) == []


def test_unloading_slope_is_the_modulus_in_noise_free_data():
    strain = np.concatenate([np.linspace(0, 0.02, 21), 0.02 - np.linspace(0, 0.1, 11)[1:] / 21.5])
    stress = np.concatenate([(np.linspace(0, 0.02, 21) / 0.02) ** 2 * 0.1,
                             0.1 - np.linspace(0, 0.1, 11)[1:]])
    fit = elastic.fit_oedometer(table({"axial_strain": strain, "axial_stress_MPa": stress}))
    assert fit.modulus.value == pytest.approx(21.5, rel=1e-9)


def test_tables_reject_wrong_units(tmp_path):
    from granucol.errors import InputError
    from granucol.identification.tables import read_table

    p = tmp_path / "x.csv"
    p.write_text("axial_strain,axial_stress_kPa\n0,1\n")
    with pytest.raises(InputError, match="axial_stress_kPa.*axial_stress_MPa"):
        read_table(p, [Column("axial_strain"), Column("axial_stress", "MPa")])


@pytest.mark.parametrize("factor", [1e-6, 1e6])
def test_fits_are_equivariant_under_a_change_of_stress_scale(factor):
    """Dimensional consistency: all stresses (and forces) times f gives the same phi, mu, W
    and moduli times f, D divided by f. Absolute tolerances inside a fit (least-squares
    steps, cut-off singular values of a Vandermonde matrix) would break this at 1e-6."""
    data = synthetic.generate(synthetic.SEED)
    mc = failure.fit_mohr_coulomb(table(data["failure"]))
    fr = friction.fit_friction(table(data["friction"]), synthetic.TUBE_RADIUS_MM)
    oe = elastic.fit_oedometer(table(data["oedometer"]))
    stress_cols = {"cell_pressure_MPa", "peak_axial_stress_MPa", "axial_stress_MPa",
                   "sensor_radial_force_N", "critical_tube_weight_N"}

    def scaled(name):
        return table({k: (np.asarray(v) * factor if k in stress_cols else v)
                      for k, v in data[name].items()})

    mc_f = failure.fit_mohr_coulomb(scaled("failure"))
    fr_f = friction.fit_friction(scaled("friction"), synthetic.TUBE_RADIUS_MM)
    oe_f = elastic.fit_oedometer(scaled("oedometer"))
    assert mc_f.phi_deg.value == pytest.approx(mc.phi_deg.value, rel=1e-6)
    assert mc_f.phi_deg.stderr == pytest.approx(mc.phi_deg.stderr, rel=1e-4)
    assert mc_f.cohesion.stderr == pytest.approx(factor * mc.cohesion.stderr, rel=1e-4)
    assert fr_f.mu.value == pytest.approx(fr.mu.value, rel=1e-9)
    assert fr_f.mu.stderr == pytest.approx(fr.mu.stderr, rel=1e-6)
    assert oe_f.modulus.value == pytest.approx(factor * oe.modulus.value, rel=1e-9)
