"""granucol against CalculiX on small meshes (skipped without ccx; failed without it under CI)."""

import json

import numpy as np
import pytest

from granucol import load_case
from granucol.export import ContactSettings
from granucol.validation import calculix as vc

needs_ccx = pytest.mark.usefixtures("ccx")  # tests/export/conftest.py
TOLERANCE = vc.TOLERANCE


@pytest.fixture(scope="module")
def case():
    return load_case("alumina-pmma")


@needs_ccx
@pytest.mark.parametrize("problem", ["long-column", "uniaxial-strain"])
def test_static_problems_agree(case, problem):
    r = vc.compare_static(case, problem, ContactSettings())
    for x in r.comparisons:
        assert x.relative_difference < TOLERANCE, x


@needs_ccx
def test_mobilization_force_agrees(case):
    r = vc.compare_mobilization(case, ContactSettings())
    (x,) = r.comparisons
    assert x.relative_difference < TOLERANCE, x
    # and it is the sliding force, not the Janssen estimate (0.0388 MPa)
    assert x.calculix > 1.03 * 0.0388


@needs_ccx
def test_ccx_force_balance_and_wedge_artefact(case, tmp_path):
    """ccx's own numbers balance (top = bottom + wall friction), and the wedge acts as a
    narrower column (its wall on the chord at R cos 1 deg)."""
    c = vc._elastic_case(case, "long-column", None)
    from granucol.export import export_problem

    out = {}
    for corrected in (True, False):
        deck = export_problem(c, "long-column", "calculix", length=350.0,
                              contact=ContactSettings(wedge_correction=corrected))
        blocks = vc.parse_dat(vc.run_ccx(deck.text).dat)
        scale = deck.info["radial_scale"]
        top = -vc._total_y(blocks, "TOP", scale)
        bottom = vc._total_y(blocks, "BOTTOM", scale)
        tube = vc.last_block(blocks, "total force", "TUBE_INNER").rows[0]
        friction = tube[1] * vc.wedge_force_factor(scale)
        assert top == pytest.approx(np.pi * 37.5**2 * 0.1, rel=1e-6)  # the surcharge (7 digits)
        assert top - bottom == pytest.approx(friction, rel=1e-5)
        out[corrected] = bottom
    r = vc.compare_static(case, "long-column", ContactSettings())
    g = next(x.granucol for x in r.comparisons if "bottom" in x.quantity) * np.pi * 37.5**2
    # uncorrected ccx is a narrower column, with more friction per area: less reaches the bottom
    assert out[False] < out[True]
    assert abs(out[True] - g) < abs(out[False] - g)


@needs_ccx
def test_verify_cli_json(cli):
    code, stdout, stderr = cli("verify", "calculix", "--problem", "uniaxial-strain", "--json")
    assert code == 0, stderr
    data = json.loads(stdout)
    for x in data["comparisons"]:
        assert set(x) >= {"quantity", "granucol", "calculix", "relative_difference"}
    assert data["max_relative_difference"] < TOLERANCE
    assert data["wedge_correction"] is True


def test_verify_without_ccx_exits_2_with_one_line(cli, monkeypatch, tmp_path):
    monkeypatch.setenv("GRANUCOL_CCX", "no-such-ccx-binary")
    out = tmp_path / "out"
    code, stdout, stderr = cli("verify", "calculix", "--json", "--out", str(out))
    assert code == 2 and stdout == ""
    lines = stderr.strip().splitlines()
    assert len(lines) == 1 and "ccx" in lines[0]
    assert not out.exists()


def test_parse_dat_blocks():
    text = """
 forces (fx,fy,fz) for set TOP and time  0.1000000E+01

         1  1.0E-01 -2.0E-01  0.0E+00

 total force (fx,fy,fz) for set TOP and time  0.1000000E+01

        1.0E-01 -2.0E-01  0.0E+00
"""
    blocks = vc.parse_dat(text)
    assert [b.what for b in blocks] == ["forces", "total force"]
    assert vc.last_block(blocks, "total force", "top").rows[0, 1] == -0.2
    assert vc.final_time(blocks) == 1.0
