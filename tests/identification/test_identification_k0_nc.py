"""The K0_nc step of ``granucol fit``: K = sigma_r / sigma_z of the wall friction test.

Synthetic wall friction data drawn with a known constant K give it back within the reported
interval, and the cap calibrated to it loads an oedometer along that ratio; the shipped data
(generated with sigma_r = 0.47 x - 0.5 x^2) give the mean of 0.47 - 0.5 x over 0.04-0.16 MPa.
"""

from __future__ import annotations

import shutil
from importlib import resources
from pathlib import Path

import numpy as np
import pytest

from granucol.cases import load_case
from granucol.constitutive import driver, from_case
from granucol.identification import synthetic
from granucol.identification.friction import load_friction
from granucol.identification.k0_nc import step_for_case

DATA = Path(str(resources.files("granucol.identification").joinpath("data")))


@pytest.mark.parametrize(("K", "seed"), [(0.35, 1), (0.47, 2), (0.6, 3)])
def test_step_recovers_k0_nc_from_synthetic_data(tmp_path, K, seed):
    rng = np.random.default_rng(seed)
    cols = synthetic.friction(rng, radial_stress=lambda x: K * x)
    path = tmp_path / "friction.csv"
    path.write_text(synthetic.csv_text("friction", cols))
    fit = load_friction(path, synthetic.TUBE_RADIUS_MM)
    assert fit.K.contains(K)
    assert fit.K.value == pytest.approx(K, rel=0.08)
    step = step_for_case(fit.K, load_case(), nu=0.2)
    cal = step.calibration
    assert cal is not None and cal.k0_nc == fit.K.value and cal.nu_ur == 0.2
    # the cap with that R loads along the ratio (physics, not the number copied back)
    material = from_case(load_case(overrides={"material.nu": 0.2, "material.cap.R": cal.value}))
    r = driver.oedometer(material, 0.1, 40)
    assert r.stress[40, 0] / r.stress[40, 1] == pytest.approx(fit.K.value, rel=0.02)


def test_shipped_data_give_the_mean_of_the_generating_ratio():
    fit = load_friction(DATA / "friction.csv", synthetic.TUBE_RADIUS_MM)
    grid = np.linspace(0.04, 0.16, 201)
    generating = float(np.mean(synthetic.radial_stress_true(grid) / grid))  # 0.42
    assert fit.K.contains(generating)
    K, se = fit.K_of(np.array([0.04, 0.16]))
    assert np.all(se > 0) and K[0] > K[1]  # the concave regression: K falls with stress


def test_unreachable_k0_nc_sets_no_key():
    from granucol.identification.stats import Estimate

    step = step_for_case(Estimate.normal(0.2, 0.01, "test"), load_case())
    assert step.calibration is None and "cone's ratio" in step.message
    assert "k0_nc_calibration" not in step.to_dict() and "no cap" in step.line()


def test_fit_friction_reports_the_step(cli_json):
    data = cli_json("fit", "friction", str(DATA / "friction.csv"), "--set", "material.nu=0.2")
    step = data["k0_nc"]
    assert step["k0_nc"] == pytest.approx(data["K"]) and step["uncertainty"]["k0_nc"]["ci95"]
    cal = step["k0_nc_calibration"]
    assert cal["parameter"] == "material.cap.R" and cal["nu_ur"] == 0.2 and cal["value"] > 1.4


def test_fit_all_writes_k0_nc(cli_json, tmp_path):
    for name in ("friction.csv", "failure.csv"):
        shutil.copy(DATA / name, tmp_path / name)
    target = tmp_path / "c.toml"
    data = cli_json("fit", "all", str(tmp_path), "--write-case", str(target))
    assert data["case_keys"]["material.k0_nc"] == pytest.approx(data["friction"]["K"])
    case = load_case(target)
    assert case.material.k0_nc == pytest.approx(data["friction"]["K"], rel=1e-5)
    solved = data["k0_nc"]["k0_nc_calibration"]["value"]
    assert from_case(case).R == pytest.approx(solved, rel=1e-4)  # the fitted phi went in
