"""The coarse-graining study (granucol.studies.coarse_graining, granucol dem coarse-grain)."""

from __future__ import annotations

import json
import math

import numpy as np
import pytest

from granucol.cases import load_case
from granucol.errors import InputError
from granucol.janssen import mobilization_stress
from granucol.studies.coarse_graining import (
    QUANTITIES,
    check_diameters,
    extrapolate,
    per_diameter,
    study_samples,
)

TINY = {"column.radius": "12 mm", "column.length": "30 mm", "history.bottom": "free",
        "loading.direction": "up"}


@pytest.fixture(scope="module")
def lammps():
    from granucol import dem

    if not dem.available():
        pytest.skip("LAMMPS is not installed (pip install 'granucol[dem]')")


# ------------------------------------------------------------------ the extrapolation
def test_a_line_through_exact_points_extrapolates_exactly():
    d = [6, 6, 4.5, 4.5, 3, 3]
    v = [0.3 - 0.02 * x for x in d]
    line = extrapolate(d, v, 1.85)
    assert line["value"] == pytest.approx(0.3 - 0.02 * 1.85)
    assert line["slope"] == pytest.approx(-0.02)
    assert line["residual_std"] == pytest.approx(0.0, abs=1e-12)
    assert line["samples"] == 6


def test_the_95_percent_interval_covers_the_true_value_95_percent_of_the_time():
    rng = np.random.default_rng(7)
    d = np.repeat([6.0, 4.5, 3.0], 2)
    truth = 0.25 - 0.01 * 1.85
    hits = 0
    trials = 2000
    for _ in range(trials):
        v = 0.25 - 0.01 * d + rng.normal(0, 0.02, d.size)
        lo, hi = extrapolate(d, v, 1.85)["ci95"]
        hits += lo <= truth <= hi
    # binomial standard error of the coverage at 2000 trials: 0.005
    assert abs(hits / trials - 0.95) < 0.015


def test_a_line_needs_three_finite_samples_and_two_diameters():
    assert math.isnan(extrapolate([6, 3], [0.2, 0.3], 1.85)["value"])
    assert math.isnan(extrapolate([6, 6, 6], [0.2, 0.3, 0.25], 1.85)["value"])
    line = extrapolate([6, 4.5, 3, 3], [0.2, 0.25, math.nan, 0.3], 1.85)
    assert line["samples"] == 3 and math.isfinite(line["value"])


def test_per_diameter_gives_each_diameters_seed_scatter():
    rows = [{"diameter": d, "seed": s, "particles": 100.0 / d, "seconds": 1.0,
             **{q: d + 0.1 * s for q in QUANTITIES}}
            for d in (3.0, 6.0) for s in (1, 2)]
    table = per_diameter(rows)
    assert [t["diameter"] for t in table] == [6.0, 3.0]
    assert table[0]["seeds"] == [1, 2]
    assert table[0]["force"]["mean"] == pytest.approx(6.15)
    assert table[0]["force"]["std"] == pytest.approx(0.1 / math.sqrt(2))
    assert table[1]["seconds"] == 2.0


# ------------------------------------------------------------------ the samples
def test_the_samples_are_every_diameter_on_every_seed():
    case = load_case("alumina-pmma", {**TINY, "dem.seed": 5})
    samples = study_samples(case, [6, 4], 3)
    pairs = [(s.overrides["dem.diameter"], s.overrides["dem.seed"]) for s in samples]
    # the finest grains, the longest samples, first
    assert pairs == [(4.0, 5), (4.0, 6), (4.0, 7), (6.0, 5), (6.0, 6), (6.0, 7)]


@pytest.mark.parametrize(("diameters", "field"), [([6, 6], "diameters"),
                                                   ([6, -1], "diameters"),
                                                   ([6, 30], "dem.diameter"),
                                                   ([6, 0.5], "dem.grain_limit")])
def test_diameters_that_cannot_run_are_refused_before_any_work(diameters, field):
    case = load_case("alumina-pmma", TINY)
    with pytest.raises(InputError) as info:
        check_diameters(case, diameters)
    assert info.value.field == field


# ------------------------------------------------------------------ the CLI
def test_bad_input_exits_2_naming_the_option(cli_refused):
    sets = [a for k, v in TINY.items() for a in ("--set", f"{k}={v}")]
    assert "--diameters" in cli_refused("dem", "coarse-grain", *sets, "--diameters", "6,abc")
    assert "--seeds" in cli_refused("dem", "coarse-grain", *sets, "--seeds", "0")
    assert "dem.max_particles" in cli_refused("dem", "coarse-grain", *sets,
                                          "--set", "dem.max_particles=500")
    assert "--executor" in cli_refused("dem", "coarse-grain", *sets, "--executor", "bogus")
    assert "--workers" in cli_refused("dem", "coarse-grain", *sets, "--workers", "0")
    # the seeds are named first, even where a diameter would exceed dem.grain_limit
    assert "--seeds" in cli_refused("dem", "coarse-grain", "--seeds", "0")


@pytest.mark.usefixtures("lammps")
def test_the_study_of_a_small_column_measures_and_resumes(cli_json, tmp_path):
    """Two diameters, two packings each, of a 12 mm tube pushed up with no top weight:
    every packing's F_mob carries its weight and more (the wall's friction), mu K of the
    push reproduces F_mob through the Janssen column with weight, the line through two
    diameters passes through their means, and a rerun reads every sample back."""
    sets = [a for k, v in TINY.items() for a in ("--set", f"{k}={v}")]
    args = ["dem", "coarse-grain", *sets, "--set", "dem.inertial_number=0.005",
            "--diameters", "6,4 mm", "--seeds", "2", "--out", str(tmp_path)]
    payload = cli_json(*args)
    assert payload["failed"] == []
    assert len(payload["samples"]) == 4
    gamma = None
    for row in payload["samples"]:
        assert row["force"] > row["weight"]  # the wall's friction holds the column down
        area = math.pi * 12.0**2
        gamma = row["weight"] / (area * row["height"])
        again = mobilization_stress(0.0, gamma, row["mu_K_effective"], 1.0, 12.0,
                                    row["height"], "up") * area
        assert again == pytest.approx(row["force"], rel=1e-6)
        assert 0.3 < row["packing_fraction"] < 0.7
    table = payload["per_diameter"]
    assert [t["diameter"] for t in table] == [6.0, 4.0]
    assert table[1]["particles"] > 2 * table[0]["particles"]  # (6/4)^3 = 3.4 x the grains
    line = payload["extrapolation"]["mu_K_effective"]
    means = {t["diameter"]: t["mu_K_effective"]["mean"] for t in table}
    slope = (means[6.0] - means[4.0]) / 2.0
    assert line["slope"] == pytest.approx(slope)
    assert line["value"] == pytest.approx(means[4.0] + slope * (1.85 - 4.0))
    assert payload["real_grains"]["diameter"] == 1.85
    assert (tmp_path / "coarse-graining.csv").exists()
    assert (tmp_path / "coarse-graining.png").exists()
    stored = json.loads((tmp_path / "coarse-graining.json").read_text())
    assert stored["samples"] == payload["samples"]
    again = cli_json(*args)
    assert again["executor"] == "inline"  # every sample was stored: nothing computed
    assert again["samples"] == payload["samples"]


# ------------------------------------------------------------------ the stored study
@pytest.mark.parametrize("name", ["smooth", "rolling"])
def test_the_stored_study_is_physical_and_its_lines_are_those_of_its_packings(name):
    """A bundled study (python -m granucol.studies.coarse_graining NAME): every packing's F_mob
    carries its weight and the wall's friction, its mu K reproduces F_mob through the
    Janssen column with weight, the grain count scales as d^-3, and each extrapolation is
    the least-squares line through the stored packings."""
    from granucol.studies.coarse_graining import STORED, STORED_SEEDS, stored_study

    study = stored_study(name)
    assert study is not None
    assert study["overrides"] == STORED[name][1]
    assert study["seeds"] == STORED_SEEDS and study["failed"] == []
    radius, area = study["radius"], math.pi * study["radius"] ** 2
    rows = study["samples"]
    assert len(rows) == len(study["diameters"]) * STORED_SEEDS
    for row in rows:
        assert row["force"] > row["weight"]
        assert row["force_plateau"] == 1.0 and row["held"] == 1.0
        gamma = row["weight"] / (area * row["height"])
        sigma = mobilization_stress(0.0, gamma, row["mu_K_effective"], 1.0, radius,
                                    row["height"], "up")
        assert sigma * area == pytest.approx(row["force"], rel=1e-6)
        assert row["max_overlap"] < 0.02  # the contacts stay stiff (fraction of d)
        assert 0.45 < row["packing_fraction"] < 0.65
    table = {t["diameter"]: t for t in study["per_diameter"]}
    coarse, fine = max(table), min(table)
    ratio = table[fine]["particles"] / table[coarse]["particles"]
    assert ratio == pytest.approx((coarse / fine) ** 3, rel=0.25)
    for key, line in study["extrapolation"].items():
        again = extrapolate([r["diameter"] for r in rows],
                            [math.nan if r[key] is None else r[key] for r in rows],
                            study["real_diameter"])
        assert line["value"] == pytest.approx(again["value"])
        assert line["ci95"][0] < line["value"] < line["ci95"][1]



def test_grains_of_the_case_friction_angle_lean_less_on_the_wall():
    """Rolling resistance (phi_peak 37 deg against the smooth spheres' 21.5 deg) lowers the
    lateral ratio, as K0 = 1 - sin(phi) does (Jaky), and with it the push's mu K, at every
    diameter of the same seeds."""
    import math as m

    from granucol.studies.coarse_graining import stored_study

    smooth, rolling = stored_study("smooth"), stored_study("rolling")
    for a, b in zip(smooth["per_diameter"], rolling["per_diameter"], strict=True):
        assert a["diameter"] == b["diameter"]
        assert b["mu_K_effective"]["mean"] < a["mu_K_effective"]["mean"]
        assert b["packing_fraction"]["mean"] < a["packing_fraction"]["mean"]  # looser
        if a["K_before"]["mean"] is not None:
            assert b["K_before"]["mean"] < a["K_before"]["mean"]
            jaky = (1 - m.sin(m.radians(37.0))) / (1 - m.sin(m.radians(21.5)))
            ratio = b["K_before"]["mean"] / a["K_before"]["mean"]
            assert ratio == pytest.approx(jaky, abs=0.15)  # 0.67-0.68 measured, 0.63 by Jaky


def test_the_table_for_people_shows_each_diameter_and_the_real_grains(capsys):
    """What `dem coarse-grain` prints without --json, from a stored study (whose numbers
    not measured, such as K of a column too short for an interior slice, read as null)."""
    from granucol.cli.common import Outputs
    from granucol.cli.dem_coarse import _render
    from granucol.studies.coarse_graining import stored_study

    study = stored_study("rolling")
    _render(study, Outputs(None))
    out = capsys.readouterr().out
    assert "rolling resistance 0.55" in out
    for row in study["per_diameter"]:
        assert f"{row['diameter']:7.3g}" in out
    assert "at d = 1.85 mm" in out and "the real grains: " in out
    line = study["extrapolation"]["mu_K_effective"]
    assert f"mu_K_effective: {line['value']:.4g}" in out


def test_dry_run_prices_the_case_column_even_beyond_the_grain_limit(cli_json, cli_refused):
    """--dry-run: each diameter's grains and core-hours (an upper bound) and the study's, for
    the case's own 150 mm column too, whose 3 mm grains dem.grain_limit would refuse."""
    payload = cli_json("dem", "coarse-grain", "--dry-run", "--seeds", "3", "--workers", "2")
    rows = {r["diameter"]: r for r in payload["per_diameter"]}
    assert sorted(rows) == [3.0, 4.5, 6.0]
    assert rows[3.0]["grains"] > 20_000  # beyond the default dem.grain_limit: still priced
    # the grain count scales as d^-3 (the same column)
    assert rows[3.0]["grains"] / rows[6.0]["grains"] == pytest.approx(8.0, rel=0.1)
    for r in rows.values():
        assert r["core_hours"] == pytest.approx(3 * r["core_hours_per_sample"])
    assert payload["core_hours"] == pytest.approx(sum(r["core_hours"] for r in rows.values()))
    assert payload["wall_hours"] == pytest.approx(payload["core_hours"] / 2)
    assert payload["samples"] == 9
    assert "--seeds" in cli_refused("dem", "coarse-grain", "--dry-run", "--seeds", "0")
