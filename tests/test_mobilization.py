import json
import math

import numpy as np
import pytest

from granucol import janssen, mobilization
from granucol.cases import load_case

R = 37.5


def _write(path, rows, header):
    path.write_text(header + "\n" + "\n".join(",".join(str(v) for v in r) for r in rows) + "\n")
    return path


@pytest.mark.parametrize("direction,gamma", [("down", 0.0), ("up", 0.0), ("up", 6.77e-6)])
def test_fit_recovers_exact_mu_k_with_known_support(tmp_path, direction, gamma):
    q = 0.3
    case = load_case().with_overrides({"loading.direction": direction,
                                       "material.unit_weight": gamma})
    rows = []
    for length in (75.0, 150.0, 225.0):
        for support in (0.002, 0.01):
            s = janssen.mobilization_stress(support, gamma, q, 1.0, R, length, direction)
            rows.append((length, support, repr(s)))
    path = _write(tmp_path / "m.csv", rows, "length_mm,support_MPa,mobilization_stress_MPa")
    fit = mobilization.fit_measurements(case, mobilization.read_measurements(path, R))
    assert fit.mu_K.value == pytest.approx(q, rel=1e-8)
    assert fit.support is None
    assert fit.log_residual_std < 1e-8


@pytest.mark.parametrize("q", [0.21, 0.35, 0.6])
def test_fit_of_a_weight_only_push_up_recovers_mu_k(tmp_path, q):
    """Pushed up with no top weight (support 0, as the DEM push): the column's weight alone
    sets sigma_load = gamma R / (2 mu K) [exp(2 mu K L / R) - 1]; the fit starts from the
    case's mu K, not from log(0)."""
    gamma = 6.77e-6
    case = load_case().with_overrides({"loading.direction": "up", "material.unit_weight": gamma})
    rows = []
    for length in (75.0, 150.0, 225.0):
        s = gamma * R / (2 * q) * math.expm1(2 * q * length / R)
        assert s == pytest.approx(janssen.mobilization_stress(0.0, gamma, q, 1.0, R, length, "up"))
        rows.append((length, 0.0, repr(s)))
    path = _write(tmp_path / "m.csv", rows, "length_mm,support_MPa,mobilization_stress_MPa")
    fit = mobilization.fit_measurements(case, mobilization.read_measurements(path, R))
    assert fit.mu_K.value == pytest.approx(q, rel=1e-8)


def test_fit_recovers_mu_k_and_support_from_several_lengths(tmp_path):
    q, support = 0.25, 0.004
    rows = [(length, repr(support * math.exp(2 * q * length / R)))
            for length in (75.0, 150.0, 225.0)]
    path = _write(tmp_path / "m.csv", rows, "length_mm,mobilization_stress_MPa")
    fit = mobilization.fit_measurements(load_case(), mobilization.read_measurements(path, R))
    assert fit.mu_K.value == pytest.approx(q, rel=1e-8)
    assert fit.support.value == pytest.approx(support, rel=1e-8)


def test_synthetic_scattered_data_fit_covers_the_truth():
    case = load_case().with_overrides({"loading.direction": "up"})
    hits = 0
    for seed in range(100):
        rows = mobilization.synthetic_measurements(mu_K=0.34, seed=seed)
        data = mobilization.Measurements(
            "synthetic", np.array([r["length_mm"] for r in rows]),
            np.array([r["mobilization_stress_MPa"] for r in rows]),
            np.array([r["top_weight_N"] / (math.pi * R**2) for r in rows]),
            tuple(r["series"] for r in rows))
        fit = mobilization.fit_measurements(case, data)
        hits += fit.mu_K.contains(0.34)
        assert fit.ratio_to_case > 3  # the synthetic set is ~4x the prediction, as in 4.4
    assert hits >= 88  # nominal 95 % coverage; P(hits < 88) = 0.5 % for a correct interval


def test_shipped_synthetic_file_is_labelled_and_fits(cli, tmp_path):
    from importlib import resources

    path = resources.files("granucol") / "data" / "mobilization-synthetic.csv"
    assert "SYNTHETIC" in path.read_text().splitlines()[0]
    code, out, err = cli("mobilize", "fit", str(path), "--set", "loading.direction=up",
                         "--json", "--out", str(tmp_path))
    assert code == 0, err
    data = json.loads(out)
    lo, hi = data["mu_K_uncertainty"]["ci95"]
    assert lo < 0.34 < hi
    assert 3 < data["measured_over_case_prediction"] < 6
    assert (tmp_path / "mobilization_fit.png").exists()


def test_series_labels_stay_with_their_rows(tmp_path):
    # a separator row of empty cells between the days: the labels are read with the numbers
    # (one pass through the table reader), so each row keeps its own day and lines count
    path = tmp_path / "m.csv"
    path.write_text("# provenance: two days\nlength_mm,mobilization_stress_MPa,series\n"
                    "75,0.01, day 1\n,,\n150,0.02,day 2\n225,0.03,\n")
    data = mobilization.read_measurements(path, R)
    assert data.series == ("day 1", "day 2", "")
    assert list(data.length) == [75.0, 150.0, 225.0]
    no_labels = _write(tmp_path / "n.csv", [(75, 0.01), (150, 0.02)],
                       "length_mm,mobilization_stress_MPa")
    assert mobilization.read_measurements(no_labels, R).series == ("", "")


@pytest.mark.parametrize("content,needle", [
    ("length_mm,mobilization_stress_MPa\n75,0.01\n", "too few"),
    ("length_mm,stress_MPa\n75,0.01\n150,0.02\n", "mobilization_stress_MPa"),
    ("length_cm,mobilization_stress_MPa\n7.5,0.01\n15,0.02\n", "wrong unit"),
    ("length_mm,mobilization_stress_MPa\n75,abc\n150,0.02\n", "row 1"),
    ("length_mm,mobilization_stress_MPa\n-75,0.01\n150,0.02\n", "row 1"),
    ("length_mm,support_MPa,top_weight_N,mobilization_stress_MPa\n75,0.01,1,0.02\n"
     "150,0.01,1,0.03\n", "not both"),
    ("length_mm,mobilization_stress_MPa\n75,0.01\n75,0.02\n75,0.03\n", "two column lengths"),
])
def test_malformed_measurements_exit_2(cli, tmp_path, content, needle):
    path = tmp_path / "bad.csv"
    path.write_text(content)
    code, out, err = cli("mobilize", "fit", str(path), "--json")
    assert code == 2 and out == ""
    assert len(err.strip().splitlines()) == 1 and needle in err and str(path) in err


def test_fourier_bessel_mobilization_uses_the_improved_k_profile():
    case = load_case()
    result = mobilization.fourier_bessel_mobilization(case)
    z, K = np.asarray(result["K_z"]["z"]), np.asarray(result["K_z"]["K"])
    assert K[0] == pytest.approx(0.4706, abs=2e-3) and 0.48 < K[-1] < 0.49  # Fig 3.14
    # weightless, pushed down: sigma_load = s exp((2 mu / R) int_0^L K dz)
    integral = np.trapezoid(K, z)
    expected = 0.01 * math.exp(2 * 0.36 / R * integral)
    assert result["sigma_load"] == pytest.approx(expected, rel=1e-3)
    janssen_value = mobilization.janssen_mobilization(case)["sigma_load"]
    assert janssen_value < result["sigma_load"] < 0.01 * math.exp(2 * 0.36 * K.max() * 4)


def test_mobilize_study_overlays_measurements(cli, tmp_path):
    from importlib import resources

    path = resources.files("granucol") / "data" / "mobilization-synthetic.csv"
    code, out, err = cli("mobilize", "study", "--method", "janssen", "--scheduler", "inline",
                         "--vary", "column.length=75mm,150mm,225mm", "--measurements", str(path),
                         "--set", "loading.direction=up", "--out", str(tmp_path), "--json")
    assert code == 0, err
    rows = json.loads(out)["results"]
    assert [r["column.length"] for r in rows] == [75.0, 150.0, 225.0]
    assert (tmp_path / "mobilization_study_column_length.png").exists()
    code, out, err = cli("mobilize", "study", "--method", "janssen", "--scheduler", "inline",
                         "--measurements", str(tmp_path / "missing.csv"), "--out",
                         str(tmp_path / "x"), "--json")
    assert code == 2 and "missing.csv" in err


def _csv_rows(path):
    import csv

    with open(path, encoding="utf-8", newline="") as handle:
        return list(csv.DictReader(handle))


def test_mobilize_study_with_an_undefined_janssen_value_reports_it(cli, tmp_path):
    # at L = 100 m, 2 mu K L / R > 700: neither the sample nor the Janssen line has a value
    args = ("mobilize", "study", "--method", "janssen", "--scheduler", "inline", "--vary",
            "column.length=75mm,100000mm", "--out", str(tmp_path))
    code, out, err = cli(*args)
    assert code == 0, err
    assert "Janssen undefined" in out and "overflows" in out and "1 failed" in out
    code, out, err = cli(*args, "--json")
    assert code == 0, err
    good, bad = json.loads(out)["results"]
    expected = 0.010 * math.exp(2 * 0.36 * (0.32 / 0.68) * 75.0 / R)  # eq 6.7, weightless
    assert good["sigma_load"] == pytest.approx(expected, rel=1e-12)
    assert good["sigma_load_janssen"] == pytest.approx(expected, rel=1e-12)
    assert bad["sigma_load_janssen"] is None and "overflows" in bad["error"]
    rows = _csv_rows(tmp_path / "mobilization_study_janssen.csv")
    assert rows[1]["sigma_load_janssen_MPa"] == "" and "overflows" in rows[1]["error"]
    assert float(rows[0]["sigma_load_janssen_MPa"]) == pytest.approx(expected, rel=1e-12)


def test_mobilize_study_shows_and_stores_why_a_fem_sample_failed(cli, tmp_path, monkeypatch):
    import xarray as xr

    from granucol import studies
    from granucol.errors import ConvergenceError

    def fem(case):  # stands in for the FEM run: one grid point does not converge
        if case.column.length > 200 and case.loading.support > 0.008:
            raise ConvergenceError("increment 1: residual 3e-12 above the tolerance")
        return studies.METHODS["janssen"](case)

    monkeypatch.setitem(studies.METHODS, "fem", fem)
    args = ("mobilize", "study", "--scheduler", "inline", "--vary",
            "loading.support=0.002,0.010", "--vary", "column.length=75mm,225mm",
            "--out", str(tmp_path))
    code, out, err = cli(*args)
    assert code == 0, err
    assert "4 samples, 1 failed" in out
    assert "loading.support = 0.01 MPa, column.length = 225 mm) failed: no convergence" in out
    code, out, err = cli(*args, "--json")
    rows = json.loads(out)["results"]
    assert [r["ok"] for r in rows] == [True, True, True, False]
    assert "residual 3e-12" in rows[3]["error"] and rows[3]["sigma_load"] is None
    for row in rows[:3]:  # the others are the Janssen law itself (the stand-in)
        assert row["sigma_load"] == pytest.approx(row["sigma_load_janssen"], rel=1e-12)
    with xr.open_dataset(tmp_path / "mobilization_study_fem.nc", engine="h5netcdf") as ds:
        assert "residual 3e-12" in str(ds["error"].values[3])
    assert "residual 3e-12" in _csv_rows(tmp_path / "mobilization_study_fem.csv")[3]["error"]
    code, out, err = cli(*args, "--fresh")  # recomputes, and still says why
    assert code == 0 and "failed: no convergence" in out


def test_mobilize_study_with_a_k_rule_grid(cli, tmp_path):
    code, out, err = cli("mobilize", "study", "--method", "janssen", "--scheduler", "inline",
                         "--vary", "janssen.K=jaky,elastic", "--out", str(tmp_path))
    assert code == 0, err
    code, out, err = cli("mobilize", "study", "--method", "janssen", "--scheduler", "inline",
                         "--vary", "janssen.K=jaky,elastic", "--out", str(tmp_path), "--json")
    jaky, elastic = json.loads(out)["results"]
    k_jaky = 1 - math.sin(math.radians(37.0))
    assert jaky["sigma_load"] == pytest.approx(0.010 * math.exp(2 * 0.36 * k_jaky * 150 / R),
                                               rel=1e-12)
    assert elastic["sigma_load"] == pytest.approx(
        0.010 * math.exp(2 * 0.36 * (0.32 / 0.68) * 150 / R), rel=1e-12)


@pytest.mark.parametrize("args,needle", [
    (["--workers", "0"], "--workers"),
    (["--measurements", "missing.csv"], "missing.csv"),
    (["--vary", "column.length=3kg"], "column.length"),
])
def test_mobilize_study_bad_input_writes_nothing(cli, tmp_path, args, needle):
    out_dir = tmp_path / "o"
    code, out, err = cli("mobilize", "study", "--method", "janssen", "--scheduler", "inline",
                         *args, "--out", str(out_dir), "--json")
    assert code == 2 and out == "" and needle in err and len(err.strip().splitlines()) == 1
    assert not out_dir.exists()


def test_known_support_without_a_support_column_exits_2(cli, tmp_path):
    path = tmp_path / "no-support.csv"
    path.write_text("length_mm,mobilization_stress_MPa\n75,0.02\n150,0.04\n225,0.09\n")
    code, out, err = cli("mobilize", "fit", str(path), "--known-support", "--json",
                         "--out", str(tmp_path / "o"))
    assert code == 2 and out == "" and len(err.strip().splitlines()) == 1
    assert "--known-support" in err and "support_MPa" in err and str(path) in err
    assert not (tmp_path / "o").exists()
    # the same file with --fit-support fits log sigma = log s + (2 mu K / R) L
    code, out, err = cli("mobilize", "fit", str(path), "--fit-support", "--json")
    assert code == 0, err
    assert json.loads(out)["support"] > 0


def test_mobilize_commands_close_the_figures_they_wrote(cli, tmp_path):
    """pyplot keeps every open figure: commands run in-process must not pile them up."""
    from granucol.plots import pyplot

    plt = pyplot()
    plt.close("all")
    code, _, err = cli("mobilize", "--method", "janssen", "--out", str(tmp_path / "a"))
    assert code == 0, err
    assert len(list((tmp_path / "a").glob("*.png"))) == 3  # figs 2.9, 6.20, 6.21
    code, _, err = cli("mobilize", "study", "--method", "janssen", "--scheduler", "inline",
                       "--vary", "wall.mu=0.3,0.4", "--out", str(tmp_path / "b"))
    assert code == 0, err
    assert list((tmp_path / "b").glob("*.png"))
    from importlib import resources

    data = resources.files("granucol") / "data" / "mobilization-synthetic.csv"
    code, _, err = cli("mobilize", "fit", str(data), "--set", "loading.direction=up",
                       "--out", str(tmp_path / "c"))
    assert code == 0, err
    assert (tmp_path / "c" / "mobilization_fit.png").exists()
    assert plt.get_fignums() == []
