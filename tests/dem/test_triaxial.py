"""The DEM triaxial test (granucol.dem.triaxial_test) and the friction calibration.

Closed forms first (no LAMMPS): the mobilized friction angle of a stress state, the random
gas without overlaps, the root find on a known phi_peak(mu), the stored calibration. Then
small periodic cubes (100-120 grains, seconds each): the isotropic state holds the imposed
stress, measured two ways; phi grows with the particle friction; the calibration hits its
target. A default-size run is marked slow.
"""

from __future__ import annotations

import json
import math
import sys

import numpy as np
import pytest

from granucol.cases import load_case
from granucol.cli import run
from granucol.dem import engine
from granucol.dem import triaxial_calibration as cal
from granucol.dem import triaxial_stored as stored
from granucol.dem.triaxial_cell import random_gas
from granucol.dem.triaxial_test import (
    TriaxialSettings,
    friction_angle,
    solid_density,
    strain_rate,
    triaxial_case,
    triaxial_parameters,
)
from granucol.errors import InputError

CASE = load_case("alumina-pmma")
#: small and fast: 120 grains (a cube of about 5 d), sheared to 6 % axial strain
SMALL = TriaxialSettings(grains=120, max_strain=0.06)
#: one sample for every particle friction: compressed with the friction 0.1 (a cube of 100
#: grains compressed without friction can order, solid fraction 0.644, and be twice as strong)
FIXED = TriaxialSettings(grains=120, max_strain=0.04, preparation_friction=0.1)


# ------------------------------------------------------------------ closed forms
def test_friction_angle_is_mohr_coulomb():
    # sigma_1 = 3 sigma_3: sin phi = 2 / 4, phi = 30 deg; isotropic: 0
    assert friction_angle(np.array([3.0]), np.array([1.0]))[0] == pytest.approx(30.0)
    assert friction_angle(np.array([2.0]), np.array([2.0]))[0] == 0.0
    phi = math.radians(37.0)
    s1 = (1 + math.sin(phi)) / (1 - math.sin(phi))
    assert friction_angle(np.array([s1]), np.array([1.0]))[0] == pytest.approx(37.0)


def test_random_gas_has_no_overlap_and_its_fraction():
    p = triaxial_parameters(CASE, 0.05)
    x, d, side = random_gas(p, 200, np.random.default_rng(3))
    assert (np.pi / 6 * d**3).sum() / side**3 == pytest.approx(0.12)
    assert d.min() >= p.d_min and d.max() <= p.d_max
    gap = x[:, None, :] - x[None, :, :]
    gap -= side * np.round(gap / side)  # the nearest periodic image
    dist = np.linalg.norm(gap, axis=2) - 0.5 * (d[:, None] + d[None, :])
    assert dist[~np.eye(len(d), dtype=bool)].min() > 0


def test_auto_stiffness_is_the_columns_rule_at_the_predicted_peak():
    p = triaxial_parameters(CASE, 0.05)
    s = math.sin(CASE.material.phi_rad)
    peak = 0.05 * (1 + s) / (1 - s)
    assert p.stiffness == pytest.approx(3.0 * peak * CASE.dem.diameter / 0.005)
    assert p.particle_friction == CASE.dem.particle_friction
    assert triaxial_parameters(CASE, 0.05, 0.3).particle_friction == 0.3


def test_the_test_is_self_similar_in_the_confining_stress():
    # dem.stiffness = "auto": kn / (p0 d) and the strain per time step are the same at any
    # p0 (with e and I fixed), so phi does not depend on the confining stress
    groups = []
    for p0 in (0.01, 0.1):
        settings = TriaxialSettings(confining=p0)
        p = triaxial_parameters(CASE, p0)
        groups.append(
            (
                p.stiffness / (p0 * p.diameter),
                strain_rate(p, settings) * p.timestep(solid_density(p)),
            )
        )
    assert groups[0] == pytest.approx(groups[1], rel=1e-12)


class _Fake:
    """A triaxial test whose phi_peak is a known function of the particle friction."""

    def __init__(self, mu: float):
        self.mu = mu

    def to_dict(self) -> dict:
        phi = 10.0 + 40.0 * self.mu / (0.4 + self.mu)  # rising, saturating
        return {
            "particle_friction": self.mu,
            "phi_peak": phi,
            "phi_cs": phi - 5,
            "strain_at_peak": 0.05,
            "peak_reached": True,
            "dilatancy_cs": 0.0,
            "inertial_number": 1e-3,
            "lateral_stress_error": 0.01,
            "seconds": 0.0,
            "isotropic": {"solid_fraction": 0.6, "coordination_number": 5.0},
        }


def test_calibration_root_find_hits_the_target(monkeypatch):
    monkeypatch.setattr(
        cal, "triaxial_case", lambda case, settings, friction, on_block: _Fake(friction)
    )
    result = cal.calibrate(CASE, target=30.0, tolerance=0.05)
    exact = 0.4  # 10 + 40 mu / (0.4 + mu) = 30
    d = result.to_dict()
    assert d["converged"] and d["reachable"]
    assert abs(d["closest"]["phi_peak"] - 30.0) <= 0.05
    assert d["particle_friction"] == pytest.approx(exact, abs=0.01)
    assert len(d["runs"]) <= 8


def test_rolling_calibration_varies_the_rolling_resistance_at_the_case_friction(monkeypatch):
    class _Rolled(_Fake):
        def to_dict(self) -> dict:
            d = super().to_dict()  # phi_peak a known function of mu_r here
            return {**d, "particle_friction": 0.5, "rolling_friction": self.mu}

    seen = []

    def fake(case, settings, friction=None, on_block=None):
        assert friction is None  # the case's particle friction
        seen.append(case.dem.rolling_friction)
        return _Rolled(case.dem.rolling_friction)

    monkeypatch.setattr(cal, "triaxial_case", fake)
    d = cal.calibrate(CASE, target=30.0, tolerance=0.05, knob="rolling_friction").to_dict()
    assert d["knob"] == "rolling_friction" and d["bracket"] == [0.0, 0.6]
    assert seen[:2] == [0.0, 0.6]
    assert d["converged"] and d["rolling_friction"] == pytest.approx(0.4, abs=0.01)
    assert d["particle_friction"] == 0.5


def test_calibration_reports_an_unreachable_target(monkeypatch):
    monkeypatch.setattr(
        cal, "triaxial_case", lambda case, settings, friction, on_block: _Fake(friction)
    )
    d = cal.calibrate(CASE, target=45.0).to_dict()  # phi_peak(1.0) = 38.6
    assert not d["reachable"] and not d["converged"] and d["particle_friction"] is None
    assert d["closest"]["particle_friction"] == 1.0 and len(d["runs"]) == 2


def test_stored_calibration_interpolates_and_refuses(monkeypatch):
    rows = [
        {"particle_friction": mu, "phi_peak": p}
        for mu, p in [(0.1, 15.0), (0.5, 25.0), (1.0, 30.0)]
    ]
    data = {
        "inputs": stored.inputs(CASE),
        "table": rows,
        "calibration": {"target_phi": 37.0, "converged": False},
    }
    monkeypatch.setattr(stored, "load_stored", lambda: data)
    case = CASE.with_overrides({"material.phi": "20 deg"})
    assert stored.stored_friction(case) == pytest.approx(0.3)
    with pytest.raises(InputError, match="dem.particle_friction") as err:
        stored.stored_friction(CASE)  # 37 deg: above every stored phi_peak
    assert "15.0-30.0 deg" in str(err.value)
    with pytest.raises(InputError, match="dem.spread"):
        stored.stored_friction(case.with_overrides({"dem.spread": 0.2}))
    data["calibration"] = {"target_phi": 37.0, "converged": True, "particle_friction": 0.77}
    assert stored.stored_friction(CASE) == 0.77


def test_the_stored_calibration_is_physical():
    data = stored.load_stored()
    assert data["regenerate"] == stored.REGENERATE and data["lammps_version"] > 0
    for name in ("table", "table_dense"):
        rows = sorted(data[name], key=lambda row: row["particle_friction"])
        assert [row["particle_friction"] for row in rows] == sorted(cal.TABLE)
        assert all(row["inertial_number"] <= 1e-3 * (1 + 1e-9) for row in rows)
        assert all(row["lateral_stress_error"] < 0.1 for row in rows)
    # one dense sample sheared with each friction: friction strengthens it, a peak above the
    # critical state, dilating at the end
    dense = [row["phi_peak"] for row in data["table_dense"]]
    assert all(a < b for a, b in zip(dense, dense[1:], strict=False))
    assert all(row["phi_peak"] > row["phi_cs"] for row in data["table_dense"])
    # compressed with its own friction the sample is looser the higher the friction, and
    # phi_peak levels off: rising within the scatter between packings (1.3 deg at mu 0.5,
    # seeds 1-3), 4 deg at least from 0.1 to 0.5
    poured = sorted(data["table"], key=lambda row: row["particle_friction"])
    peaks = [row["phi_peak"] for row in poured]
    assert all(b > a - 2.0 for a, b in zip(peaks, peaks[1:], strict=False))
    assert peaks[3] > peaks[0] + 4.0
    fractions = [row["solid_fraction"] for row in poured]
    assert all(a > b for a, b in zip(fractions, fractions[1:], strict=False))
    c = data["calibration"]
    if c["converged"]:
        assert abs(c["closest"]["phi_peak"] - c["target_phi"]) <= c["tolerance"]
    else:  # not reachable: the target lies outside phi_peak at the ends of the bracket
        assert not c["reachable"]
        ends = [run["phi_peak"] for run in c["runs"][:2]]
        assert c["target_phi"] > max(ends) + c["tolerance"] or c["target_phi"] < min(ends)


def test_calibrated_friction_of_the_reference_case_is_refused(capsys):
    # 37 deg lies above every stored phi_peak (spheres without rolling resistance): exit 2
    code = run(["dem", "triaxial", "--set", "dem.particle_friction=calibrated"])
    err = capsys.readouterr().err.strip().splitlines()
    assert code == 2 and len(err) == 1 and "dem.particle_friction" in err[0]
    assert "37 deg" in err[0]
    # inside the stored table: the friction of the first row pair that brackets phi
    case = load_case(
        "alumina-pmma", {"dem.particle_friction": "calibrated", "material.phi": "18 deg"}
    )
    from granucol.dem.params import parameters

    mu = parameters(case).particle_friction
    assert 0.1 < mu < 0.2


@pytest.mark.parametrize(
    "args, field",
    [
        (["--grains", "10"], "--grains"),
        (["--confining", "5 mm"], "--confining"),
        (["--confining", "-1 MPa"], "--confining"),
        (["--inertial-number", "0.5"], "--inertial-number"),
        (["--max-strain", "2"], "--max-strain"),
        (["--tolerance", "0"], "--tolerance"),
        (["--preparation-friction", "-0.1"], "--preparation-friction"),
        (["--set", "dem.particle_friction=-1"], "dem.particle_friction"),
        (["--set", "dem.rolling_friction=1.5"], "dem.rolling_friction"),
        (["--calibrate", "--calibrate-rolling"], "--calibrate-rolling"),
    ],
)
def test_bad_input_exits_2_naming_the_field(capsys, args, field):
    assert run(["dem", "triaxial", *args]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and field in err[0]


def test_missing_lammps_exits_2_with_install_line(monkeypatch, capsys, tmp_path):
    monkeypatch.setattr(engine, "_lammps_module", None)
    monkeypatch.setitem(sys.modules, "lammps", None)  # import lammps -> ImportError
    assert run(["dem", "triaxial", "--json", "--out", str(tmp_path / "out")]) == 2
    captured = capsys.readouterr()
    assert captured.out == "" and "pip install 'granucol[dem]'" in captured.err
    assert not (tmp_path / "out").exists()


# --------------------------------------------------------------------- LAMMPS runs
def test_cli_json_and_out(lammps_available, capsys, tmp_path):
    args = ["dem", "triaxial", "--grains", "60", "--max-strain", "0.02", "--json"]
    assert run([*args, "--out", str(tmp_path)]) == 0
    payload = json.loads(capsys.readouterr().out)
    assert payload == json.loads((tmp_path / "dem-triaxial.json").read_text())
    assert payload["grains"] == 60 and payload["particle_friction"] == 0.5
    assert payload["curve"]["axial_strain"][-1] >= 0.02
    assert payload["phi_peak"] == max(payload["curve"]["phi"])


def test_isotropic_state_holds_the_confining_stress(lammps_available):
    result = triaxial_case(CASE, SMALL)
    iso = result.isotropic
    p0 = SMALL.confining
    normal = np.array(iso["stress"][:3])
    # the servo stops within 1 % of p0; measured one block later, at rest, the packing has
    # crept by up to 2 % (500 grains: -1.8 % in x)
    assert np.abs(normal / p0 - 1).max() < 0.02
    assert iso["p"] == pytest.approx(p0, rel=0.01)
    # the same mean stress from the overlaps alone: sum kn delta |l| / (3 V)
    assert iso["p_geometry"] == pytest.approx(iso["p"], rel=0.005)
    # no imposed deviator: what is left is the packing's frozen-in shear (~ 1 / sqrt(N))
    assert iso["deviator"] < 0.25 * p0
    assert iso["coordination_number"] > 3.5  # jammed: at least the frictional minimum
    d = result.to_dict()
    assert d["inertial_number"] == pytest.approx(1e-3)
    assert d["kinetic_ratio"] < 1e-3  # quasi-static: kinetic stress << contact stress
    assert d["lateral_stress_error"] < 0.1


def test_phi_grows_with_the_particle_friction(lammps_available):
    peaks = [triaxial_case(CASE, FIXED, friction=mu).phi_peak for mu in (0.05, 0.2, 0.8)]
    assert peaks[0] < peaks[1] < peaks[2]
    assert 5.0 < peaks[0] < 20.0 and peaks[2] < 40.0  # spheres: no rolling resistance


def test_rolling_resistance_raises_the_friction_angle(lammps_available):
    """dem.rolling_friction: the grains' rolling resisted (a torque of at most mu_r Fn R_eff)
    take a larger stress ratio at the same particle friction; 0 is the smooth spheres."""
    peaks = [triaxial_case(CASE.with_overrides({"dem.rolling_friction": mu_r}), FIXED,
                           friction=0.5).phi_peak for mu_r in (0.0, 0.3)]
    assert peaks[1] > peaks[0] + 3.0


def test_the_rolling_resistance_enters_the_grain_contacts_only():
    from granucol.dem.deck import contacts, hooke
    from granucol.dem.params import parameters

    p = parameters(CASE.with_overrides({"dem.rolling_friction": 0.2}), "janssen")
    assert "rolling sds" not in hooke(p, 0.3)  # the walls
    assert "rolling sds" in contacts(p, 1e-6) and " 0.2 damping" in contacts(p, 1e-6)
    smooth = parameters(CASE, "janssen")
    assert "rolling" not in contacts(smooth, 1e-6)


def test_calibration_hits_its_target_on_a_small_sample(lammps_available):
    result = cal.calibrate(CASE, FIXED, target=18.0, tolerance=1.0, max_runs=6)
    d = result.to_dict()
    assert d["converged"], d["runs"]
    assert abs(d["closest"]["phi_peak"] - 18.0) <= 1.0
    assert 0.1 < d["particle_friction"] < 1.0


@pytest.mark.slow
def test_default_sample_friction_angles(lammps_available):
    result = triaxial_case(CASE, TriaxialSettings(preparation_friction=0.0), friction=0.5)
    d = result.to_dict()
    assert d["isotropic"]["solid_fraction"] > 0.62  # frictionless preparation: dense
    assert d["isotropic"]["deviator"] < 0.15 * d["confining"]
    # dense sample: a peak, then softening towards the critical state with dilation
    assert d["phi_peak"] > d["phi_cs"] + 2.0 and d["dilatancy_cs"] < 0
    assert d["lateral_stress_error"] < 0.05
