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


def test_a_point_below_its_own_stick_slip_band_is_drawn_as_it_is_and_explained(data):
    """F_mob is the force at the onset, the band 5-95 % of the force after it: the onset is
    accepted at 90 % of the median after it, so F_mob >= 0.9 x the band's low end, and may
    lie below the band (the stored L = 27 mm run: 0.224 N against 0.229-0.261 N)."""
    import matplotlib

    matplotlib.use("Agg")
    from granucol.plots.dem import force_vs_length
    from granucol.report.sections.dem import _band_note

    runs = sorted(data["mobilization"], key=lambda r: r["height"])
    below = [r for r in runs if r["force"] < r["stick_slip_band"][0]]
    assert [round(r["height"]) for r in below] == [27]
    for r in runs:
        low, high = r["stick_slip_band"]
        assert 0.9 * low <= r["force"] <= high
        after = np.array(r["curve"]["force"])[np.argmin(np.abs(
            np.array(r["curve"]["force"]) - r["force"])):]
        assert np.percentile(after, [5, 95]) == pytest.approx([low, high], rel=1e-9)
    note = _band_note(runs)
    assert "L = 27 mm (F_mob 0.224 N below its band 0.229-0.261 N)" in note
    assert "onset" in note and "90 %" in note
    fig = force_vs_length(runs, data["janssen_law"], {})
    ax = fig.axes[0]
    (bars,) = [c for c in ax.collections if len(c.get_segments()) == len(runs)]
    for seg, r in zip(bars.get_segments(), runs, strict=True):  # the band as it is
        assert sorted(seg[:, 1]) == pytest.approx(sorted(r["stick_slip_band"]))
        assert seg[0, 0] == pytest.approx(r["height"])
    dots = [line for line in ax.lines if line.get_marker() == "o"]
    assert dots[0].get_ydata() == pytest.approx([r["force"] for r in runs])
