"""Cap calibration against an oedometer curve with the material-point driver."""

from importlib import resources
from pathlib import Path

import numpy as np
import pytest

from granucol.cases import load_case
from granucol.identification import cap
from granucol.identification.elastic import OEDOMETER_COLUMNS
from granucol.identification.tables import Table, read_table

DATA = Path(str(resources.files("granucol.identification").joinpath("data")))
FIXED = cap.ElasticPlastic.from_case(load_case("alumina-pmma"))


def driven_table(W, D, noise=0.0, seed=0) -> Table:
    """An oedometer record made by the driver itself (loading), with elastic unloading."""
    s, e = cap.oedometer_curve(FIXED, W, D, 1.4, 0.1, 40)
    s, e = s[::3], e[::3].copy()
    e += noise * np.random.default_rng(seed).standard_normal(e.size) * (s > 0)
    M = FIXED.E * (1 - FIXED.nu) / ((1 + FIXED.nu) * (1 - 2 * FIXED.nu))
    su = np.linspace(s[-1], 0, 6)[1:]
    eu = e[-1] - (s[-1] - su) / M
    strain, stress = np.concatenate([e, eu]), np.concatenate([s, su])
    return Table(Path("driven.csv"), {"axial_strain": strain, "axial_stress_MPa": stress},
                 {}, np.arange(2, strain.size + 2))


def test_noise_free_driven_curve_is_recovered():
    calib = cap.calibrate_cap(driven_table(0.05, 20.0), FIXED, start=(0.28, 7.25, 1.4))
    # exact up to the linear interpolation between the fit's 40 driver increments
    assert calib.W.value == pytest.approx(0.05, rel=2e-3)
    assert calib.D.value == pytest.approx(20.0, rel=2e-3)
    assert calib.rms_strain < 1e-5


def test_noisy_driven_curve_is_recovered_within_the_interval():
    calib = cap.calibrate_cap(driven_table(0.05, 20.0, noise=2e-4, seed=3), FIXED,
                              start=(0.28, 7.25, 1.4))
    assert calib.W.contains(0.05), calib.W
    assert calib.D.contains(20.0), calib.D
    assert calib.W.ci95[1] - calib.W.ci95[0] > 0


def test_flowmeter_cap_is_about_five_times_too_soft_in_uniaxial_strain():
    """THESIS-DIGEST errata: W = 0.28, D = 7.25 need ~10 % axial strain where Fig 4.9 has ~2 %."""
    table = read_table(DATA / "oedometer.csv", OEDOMETER_COLUMNS)
    calib = cap.calibrate_cap(table, FIXED)
    report = cap.compare_with_flowmeter(calib, 0.28, 7.25)
    assert report["measured_axial_strain_at_peak"] == pytest.approx(0.02, abs=0.002)
    assert 0.08 < report["flowmeter_cap_axial_strain_at_peak"] < 0.14
    assert 4.0 < report["strain_ratio_flowmeter_over_measured"] < 7.0
    # the calibrated cap reproduces the measured peak strain
    assert report["oedometer_cap_axial_strain_at_peak"] == pytest.approx(
        report["measured_axial_strain_at_peak"], rel=0.05)
    assert calib.W.value < 0.28 and calib.D.value > 7.25
