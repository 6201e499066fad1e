"""Peak detection, the Janssen fit and the parameters, without the engine."""

import math

import numpy as np
import pytest
from dem_cases import small_case

from granucol.dem.janssen_test import fit_decay_rate, ratio_model
from granucol.dem.mobilize_test import sliding_onset
from granucol.dem.params import THESIS_UNIT_WEIGHT, parameters


def test_fit_recovers_the_janssen_decay_rate():
    h = np.linspace(10, 150, 8)
    a = 1 / 40.0
    rng = np.random.default_rng(0)
    ratio = ratio_model(h, a) * (1 + 0.005 * rng.standard_normal(h.size))
    fitted, (lo, hi) = fit_decay_rate(h, ratio)
    assert fitted == pytest.approx(a, rel=0.03)
    assert lo < a < hi


def test_frictionless_ratio_is_one():
    assert np.allclose(ratio_model(np.array([1.0, 100.0]), 0.0), 1.0)
    fitted, _ = fit_decay_rate(np.linspace(10, 100, 5), np.ones(5))
    assert fitted < 1e-6


def test_onset_of_continuous_sliding():
    u = np.linspace(0, 2, 201)
    # elastic loading up to u = 1 (no slip), then the top follows the push with stick-slip
    slip = np.where(u < 1, 0.0, (u - 1) + 0.01 * np.sin(40 * u) * (u > 1))
    force = np.minimum(u, 1.0)
    i = sliding_onset(u, slip, tolerance=0.03, min_run=0.3, force=force)
    assert i is not None and u[i] == pytest.approx(1.0, abs=0.05)  # within the tolerance
    assert sliding_onset(u, np.zeros_like(u), tolerance=0.03, min_run=0.3) is None


def test_weightless_case_uses_the_thesis_unit_weight_and_auto_stiffness_grows_with_length():
    short = parameters(small_case(column__length="60 mm"), "mobilize")
    long = parameters(small_case(column__length="120 mm"), "mobilize")
    assert short.unit_weight == pytest.approx(0.69e-3 * 9.80665e-3 * 1e-3 * 1e3)
    assert short.unit_weight == THESIS_UNIT_WEIGHT
    assert "0.69 g/cm^3" in short.unit_weight_source
    assert long.stiffness > 2 * short.stiffness  # exponential in L
    # the auto rule: the largest contact force 3 sigma d^2 squeezes d by target_overlap
    assert short.stiffness * 0.005 * 6.0 == pytest.approx(3 * short.expected_stress * 36)
    assert math.isfinite(short.timestep(1200.0))


def test_the_case_column_runs_by_default_and_a_reduced_one_only_when_asked():
    from granucol.cases import load_case
    from granucol.dem import REDUCE_PARTICLES, reduced_case
    from granucol.dem.packing import grains_for

    case = load_case("alumina-pmma")
    assert case.dem.max_particles == 0
    assert reduced_case(case) == (case, None)  # the 37.5 mm x 150 mm column itself
    run, info = reduced_case(case, reduce=True)
    assert info is not None and info["column.length"] == [150.0, run.column.length]
    assert "--reduce" in info["reason"]
    assert run.column.length / run.column.radius == pytest.approx(150 / 37.5, rel=2e-3)
    assert grains_for(parameters(run, "fill"), run.column.length) <= REDUCE_PARTICLES * 1.02
    # the stresses, grains and friction are the case's
    assert (run.loading.support, run.dem.diameter, run.wall.mu) == (
        case.loading.support, case.dem.diameter, case.wall.mu)
    # dem.max_particles set: reduced to it without --reduce
    small, named = reduced_case(case.with_overrides({"dem.max_particles": 400}))
    assert named is not None and "dem.max_particles = 400" in named["reason"]
    assert small.column.radius < run.column.radius
    tiny = small_case(column__length="60 mm")
    assert reduced_case(tiny, reduce=True) == (tiny, None)  # below the count: as it is


def test_down_push_stiffness_is_sized_for_the_support_and_the_preload():
    support = parameters(small_case(column__length="40 mm", loading__direction="down",
                                    history__bottom="support",
                                    loading__support="0.001 MPa"), "mobilize")
    preload = parameters(small_case(column__length="40 mm", loading__direction="down",
                                    history__bottom="support", loading__support="0.001 MPa",
                                    history__preload="0.005 MPa"), "mobilize")
    assert preload.expected_stress > 4 * support.expected_stress > 4 * 0.001
