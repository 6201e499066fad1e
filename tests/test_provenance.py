"""Synthetic example data are labelled "synthetic" wherever they are plotted, never "measured"."""

from importlib import resources

import numpy as np
import pytest

from granucol import mobilization
from granucol.provenance import data_label, is_synthetic

SYNTHETIC_MOBILIZATION = resources.files("granucol") / "data" / "mobilization-synthetic.csv"
LAB = resources.files("granucol") / "identification" / "data"


@pytest.fixture(autouse=True)
def _close_figures():
    yield
    import matplotlib.pyplot as plt

    plt.close("all")


def _legend(fig) -> list[str]:
    return [t.get_text() for ax in fig.axes if ax.get_legend() for t in ax.get_legend().texts]


def test_shipped_example_files_are_recognised_as_synthetic(tmp_path):
    assert is_synthetic(SYNTHETIC_MOBILIZATION)
    for name in ("friction", "oedometer", "triaxial", "failure", "flowmeter", "weight_volume"):
        assert is_synthetic(LAB / f"{name}.csv"), name
    real = tmp_path / "real.csv"
    real.write_text("# tests of 2024-05-02, lab B\nlength_mm,mobilization_stress_MPa\n"
                    "75,0.02\n150,0.04\n# synthetic comment after the header does not count\n")
    assert not is_synthetic(real) and data_label(real) == "measured"
    assert not is_synthetic(tmp_path / "missing.csv")


def test_mobilization_fit_and_study_plots_label_synthetic_points(tmp_path):
    from granucol.cases import load_case
    from granucol.plots import mobilization as mplots

    case = load_case().with_overrides({"loading.direction": "up"})
    data = mobilization.read_measurements(SYNTHETIC_MOBILIZATION, case.column.radius)
    assert data.synthetic and data.label == "synthetic"
    fit = mobilization.fit_measurements(case, data)
    lengths = np.linspace(0.0, 250.0, 11)
    fig = mplots.measurements_vs_length(data, fit, lengths, lengths, lengths, 0.01)
    labels = _legend(fig)
    series = [lab for lab in labels if lab.startswith(("synthetic", "measured"))]
    assert series and all(lab.startswith("synthetic 2006-") for lab in series)
    assert not any("measured" in lab for lab in labels)

    import xarray as xr

    ds = xr.Dataset({"sigma_load": ("sample", [0.02, 0.04])},
                    coords={"column.length": ("sample", [75.0, 150.0], {"units": "mm"})})
    fig = mplots.study_lines(ds, "column.length", {"column.length": [75.0, 150.0]},
                             (data.length, data.sigma_load), measured_label=data.label)
    assert "synthetic" in _legend(fig) and "measured" not in _legend(fig)


def test_lab_fit_figures_of_synthetic_files_say_so(cli, tmp_path, monkeypatch):
    from granucol.plots import identification as plots

    seen = []
    original = plots.friction_radial

    def spy(fit):
        fig = original(fit)
        seen.append((_legend(fig), fig.axes[0].get_title()))
        return fig

    monkeypatch.setattr(plots, "friction_radial", spy)
    code, out, err = cli("fit", "friction", str(LAB / "friction.csv"), "--out",
                         str(tmp_path / "one"))
    assert code == 0, err
    code, out, err = cli("fit", "all", str(LAB), "--out", str(tmp_path / "all"))
    assert code == 0, err
    assert len(seen) == 2
    for labels, title in seen:
        assert "synthetic sensor readings" in labels and "SYNTHETIC" in title


def test_lab_plots_of_real_data_are_not_called_synthetic(tmp_path):
    from granucol.identification.failure import load_failure
    from granucol.plots import identification as plots

    real = tmp_path / "failure.csv"
    real.write_text("\n".join(line for line in (LAB / "failure.csv").read_text().splitlines()
                              if not line.startswith("#")) + "\n")
    fit = load_failure(real)
    with plots.data_source(real):
        fig = plots.mohr_circles(fit)
    assert "failure circles" in _legend(fig) and "SYNTHETIC" not in fig.axes[0].get_title()
    with plots.data_source(LAB / "failure.csv"):
        fig = plots.mohr_circles(fit)
    assert "synthetic failure circles" in _legend(fig)
    # the envelope of the fit passes through or below every circle's top (Mohr-Coulomb)
    tan_phi = np.tan(np.radians(fit.phi_deg.value))
    centre = 0.5 * (fit.cell_pressure + fit.peak_axial_stress)
    radius = 0.5 * (fit.peak_axial_stress - fit.cell_pressure)
    distance = (fit.cohesion.value + tan_phi * centre) / np.sqrt(1 + tan_phi**2)
    assert np.median(distance / radius) == pytest.approx(1.0, abs=0.1)


def test_points_on_a_janssen_line_must_say_what_they_are():
    from granucol.plots import janssen as jplots

    with pytest.raises(TypeError):
        jplots.mobilization_lines([0.002, 0.01], [0.008, 0.04], "x", "t",
                                  measured=([0.002], [0.009]))
    fig = jplots.mobilization_lines([0.002, 0.01], [0.008, 0.04], "x", "t",
                                    measured=([0.002], [0.009]), points_label="FEM (cap)")
    assert "FEM (cap)" in _legend(fig)
