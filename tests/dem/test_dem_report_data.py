"""The report section's DEM data: the bundled run, read without LAMMPS."""

import math

import numpy as np
import pytest

from granucol.dem import report_data as rd


@pytest.fixture(scope="module")
def data():
    return rd.report_data()


def test_stored_run_loads_without_lammps_and_says_what_it_is(data):
    assert data["stored"] is True
    assert data["overrides"]["column.radius"] == "15 mm"
    assert data["direction"] == "up" and data["radius"] == 15.0
    assert "0.69 g/cm^3" in data["unit_weight_source"]
    assert len(data["mobilization"]) == len(rd.STORED_LENGTHS)


def test_push_force_grows_with_length_and_carries_the_weight(data):
    runs = sorted(data["mobilization"], key=lambda r: r["height"])
    forces = np.array([r["force"] for r in runs])
    assert np.all(np.diff(forces) > 0)
    for r in runs:
        assert r["held"] and r["sliding"]
        assert r["force"] > r["weight"]  # up: F = wall friction + weight (no top weight)
        assert r["max_overlap"] < 0.01 and r["inertial_number"] < 1e-2
        assert r["sigma_load"] == pytest.approx(r["force"] / (math.pi * 15.0**2))
        assert len(r["curve"]["displacement"]) == len(r["curve"]["force"]) > 5


def test_janssen_curves_are_consistent(data):
    law = data["janssen_law"]
    L = np.array(law["length"])
    gamma, R = data["unit_weight_used"], data["radius"]
    # no top weight: F = gamma A (e^{aL} - 1) / a -> the weight gamma A L for small L
    assert law["force_assumed"][0] == 0.0
    assert law["force_assumed"][1] == pytest.approx(gamma * math.pi * R**2 * L[1], rel=0.05)
    assert law["mu_K_fitted"] == data["janssen_test"]["mu_K"]
    test = data["janssen_test"]
    lo, hi = test["mu_K_ci"]
    assert lo <= test["mu_K"] <= hi
    apparent, mass = np.array(test["apparent_mass"]), np.array(test["mass"])
    assert np.all(apparent <= mass * 1.02)  # the wall carries part of the weight
    assert np.array(test["apparent_mass_fit"]) == pytest.approx(apparent, rel=0.3)
    assert test["max_overlap"] < 0.01


def test_figure_has_the_three_panels(data):
    import matplotlib

    matplotlib.use("Agg")
    fig = rd.figure(data)
    assert len(fig.axes) == 3
    assert len(fig.axes[2].lines) == len(data["mobilization"])


def test_F_mob_above_its_stick_slip_band_is_drawn_as_it_is_and_explained(data):
    """F_mob is the largest force up to where the force stopped rising, the band 5-95 % of
    the force after the onset: F_mob lies at or above the band's top, the onset force (90 %
    of the median after it at least) above 0.9 x its low end."""
    import matplotlib

    matplotlib.use("Agg")
    from granucol.plots.dem import force_vs_length
    from granucol.report.sections.dem import _band_note

    runs = sorted(data["mobilization"], key=lambda r: r["height"])
    for r in runs:
        low, high = r["stick_slip_band"]
        assert r["force"] >= high and r["force_plateau"]
        assert r["force"] == max(r["curve"]["force"])  # pushed only to where it stopped
        assert 0.9 * low <= r["force_onset"] <= r["force"]
        force = np.array(r["curve"]["force"])
        after = force[np.argmin(np.abs(force - r["force_onset"])):]
        assert np.percentile(after, [5, 95]) == pytest.approx([low, high], rel=1e-9)
    note = _band_note(runs)
    assert "stopped rising" in note and "at or above the band's top" in note
    assert "within its band" not in note
    fig = force_vs_length(runs, data["janssen_law"], {})
    ax = fig.axes[0]
    (bars,) = [c for c in ax.collections if len(c.get_segments()) == len(runs)]
    for seg, r in zip(bars.get_segments(), runs, strict=True):  # the band as it is
        assert sorted(seg[:, 1]) == pytest.approx(sorted(r["stick_slip_band"]))
        assert seg[0, 0] == pytest.approx(r["height"])
    dots = [line for line in ax.lines if line.get_marker() == "o"]
    assert dots[0].get_ydata() == pytest.approx([r["force"] for r in runs])
