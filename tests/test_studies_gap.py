"""The side-by-side table of the mechanisms behind the measured 3-5 x (granucol.studies.gap)."""

from __future__ import annotations

import json
import math

import numpy as np
import pytest

from granucol.cases import load_case
from granucol.studies import gap

MESH = {"mesh.nr": 8, "mesh.nz": 16}


@pytest.fixture(scope="module")
def case():
    return load_case("alumina-pmma")


@pytest.fixture(scope="module")
def reference(case):
    from granucol.mobilization.janssen import janssen_mobilization

    return float(janssen_mobilization(case)["sigma_load"])


def test_reference_is_eq_6_7_at_the_case_support(case, reference):
    K = case.material.nu / (1 - case.material.nu)
    growth = math.exp(2 * case.wall.mu * K * case.column.length / case.column.radius)
    assert reference == pytest.approx(case.loading.support * growth, rel=1e-12)


def test_dilating_wall_rows_janssen_closed_form_and_monotonic_fe(case, reference):
    rows = gap.dilation_rows(case, reference, limits=(0.0, 0.02, 0.05), fe_mesh=MESH)
    E, nu, R, mu = case.material.E, case.material.nu, case.column.radius, case.wall.mu
    K, G = nu / (1 - nu), E / (2 * (1 + nu))
    growth = math.exp(2 * mu * K * case.column.length / R)
    for dr in (0.0, 0.02, 0.05):
        (j,) = [r for r in rows
                if r.model.startswith("Janssen") and f"Delta r {dr:g} mm" in r.inputs]
        rise = 4 * G * dr / (2 * R)  # the ICP rise 4 G Delta r / D
        expected = (case.loading.support + rise / K) * growth - rise / K
        assert j.sigma_load == pytest.approx(expected, rel=1e-9)
        assert j.ratio == pytest.approx(j.sigma_load / reference, rel=1e-12)
    for model in ("FE elastic", "FE cap (8 x 16), preloaded"):
        values = [r.sigma_load for r in rows if r.model.startswith(model)
                  and ("preloaded" in r.model) == ("preloaded" in model)]
        assert len(values) == 3
        assert np.all(np.diff(values) > 0), (model, values)
    # without dilation the preloaded cap reloads elastically: the elastic column's force
    (pre0,) = [r for r in rows if "preloaded" in r.model and "Delta r 0 mm" in r.inputs]
    (el0,) = [r for r in rows if r.model.startswith("FE elastic") and "Delta r 0 mm" in r.inputs]
    assert pre0.sigma_load == pytest.approx(el0.sigma_load, rel=1e-6)


def test_held_rows_fe_and_slices_agree_and_scale_with_the_preload(case, reference):
    rows = gap.held_rows(case, reference, preloads=(0.1, 0.2), nu_ur=(0.15,))
    fe = [r for r in rows if r.model.startswith("FE")]
    sl = [r for r in rows if r.model == "slice model"]
    assert len(fe) == len(sl) == 4  # two caps x two preloads
    for a, b in zip(fe, sl, strict=True):
        assert a.inputs == b.inputs
        assert a.sigma_load > 0 and a.note == ""
        assert a.sigma_load == pytest.approx(b.sigma_load, rel=0.10)
    # the locked-in state is linear in the preload (c = 0, X0 = 0: positively homogeneous)
    for i in (0, 2):
        assert fe[i + 1].sigma_load == pytest.approx(2 * fe[i].sigma_load, rel=0.03)


def test_dem_rows_are_the_exponent_of_the_stored_mu_k(case, reference):
    from granucol.dem.report_data import report_data

    data = report_data(case)
    rows = gap.dem_rows(case, reference, data)
    test_row = [r for r in rows if r.model == "DEM Janssen test"][0]
    mu_k = data["janssen_test"]["mu_K"]
    assumed = case.wall.mu * case.material.nu / (1 - case.material.nu)
    factor = math.exp(2 * (mu_k - assumed) * case.column.length / case.column.radius)
    assert test_row.ratio == pytest.approx(factor, rel=1e-12)
    push = gap.dem_push_mu_k(data)
    assert push is not None and 0.05 < push < 1.0


def test_the_real_grains_row_is_the_exponent_of_the_coarse_graining_line(case, reference):
    from granucol.studies.coarse_graining import stored_study

    study = stored_study()
    slope = 2 * case.column.length / case.column.radius
    assumed = case.wall.mu * case.material.nu / (1 - case.material.nu)
    (row,) = gap.coarse_graining_rows(case, reference, assumed, slope, study)
    mu_k = study["extrapolation"]["mu_K_effective"]["value"]
    assert row.ratio == pytest.approx(math.exp(slope * (mu_k - assumed)), rel=1e-12)
    assert row.sigma_load == pytest.approx(reference * row.ratio)
    # the real grains' mu K lies below the coarse grains': the study's line falls with d
    coarse = max(study["per_diameter"], key=lambda r: r["diameter"])
    assert mu_k < coarse["mu_K_effective"]["mean"]
    assert row.model.startswith(gap.MATERIAL_MODELS)  # a model of the material


def test_verdict_takes_the_largest_plausible_ratio_and_the_band():
    rows = [gap.GapRow("m", "FE elastic", "a", "x", 1.0, 6.0, plausible=False),
            gap.GapRow("m", "FE elastic", "b", "x", 1.0, 3.5),
            gap.GapRow("m", "FE cap", "c", "x", 1.0, 1.2),
            gap.GapRow("n", "slice model", "d", "y", 1.0, 2.9)]
    v = {d["mechanism"]: d for d in gap.verdict(rows)}
    assert v["m"]["largest_ratio"] == 3.5 and v["m"]["reaches_band"]
    assert v["m"]["material_model"]["ratio"] == 1.2
    assert not v["m"]["material_model_reaches_band"]
    assert not v["n"]["reaches_band"]


def test_cli_json_out_and_bad_mesh(cli, tmp_path, monkeypatch):
    calls = []

    def small_table(c, *, dem=True, fe_mesh=None, on_row=None):
        calls.append(fe_mesh)
        ref = 0.04
        rows = gap.support_rows(c, ref, fe_mesh)
        return gap.GapTable(c.name, ref, rows, gap.verdict(rows))

    monkeypatch.setattr(gap, "gap_table", small_table)
    code, out, err = cli("mobilize", "gap", "--mesh", "8x16", "--json", "--out",
                         str(tmp_path / "o"))
    assert code == 0, err
    payload = json.loads(out)
    assert calls == [MESH]
    assert payload["measured_band"] == [3.0, 5.0]
    assert [r["model"] for r in payload["rows"]][0] == "Janssen (eq 6.7)"
    assert json.loads((tmp_path / "o" / "gap.json").read_text())["rows"] == payload["rows"]
    header = (tmp_path / "o" / "gap.csv").read_text().splitlines()[0]
    assert header.startswith("mechanism,model,inputs,unmeasured,sigma_load_MPa,ratio")
    code, out, err = cli("mobilize", "gap", "--mesh", "8", "--out", str(tmp_path / "bad"))
    assert code == 2
    assert "--mesh" in err and "Traceback" not in err and out == ""
    assert not (tmp_path / "bad").exists()
