"""DEM physics on small columns (R = 12 mm, d = 6 mm, 100-200 grains)."""

import math

import numpy as np
import pytest
from dem_cases import small_case

from granucol import dem
from granucol.dem.janssen_test import janssen_test
from granucol.dem.packing import fill

pytestmark = pytest.mark.usefixtures("lammps_available")


@pytest.fixture(scope="module")
def janssen_small():
    return dem.janssen_case(small_case(column__length="100 mm"), stages=6)


@pytest.fixture(scope="module")
def mobilized():
    return dem.mobilize_case(small_case(column__length="60 mm"), inertial=5e-3)


def test_fill_same_seed_same_packing_other_seed_other_packing():
    p = dem.parameters(small_case(column__length="30 mm"))
    a, b = fill(p), fill(p)
    assert a.particles == b.particles
    assert np.array_equal(a.positions, b.positions)
    other = fill(dem.parameters(small_case(column__length="30 mm", dem__seed=2)))
    assert other.particles != a.particles or not np.allclose(other.positions, a.positions)
    assert a.info["max_overlap"] < 0.01
    # the bulk unit weight is the one asked for (the density follows the packing reached)
    assert a.bulk_unit_weight(12.0) == pytest.approx(p.unit_weight, rel=1e-9)


def test_janssen_force_balance_and_overlap(janssen_small):
    engine, static = janssen_small.balance_errors()
    assert engine < 1e-10  # bottom + wall - weight = sum of forces on the grains
    assert static < 0.03  # quasi-static: bottom + wall friction = weight
    assert janssen_small.max_overlap < 0.01


def test_janssen_saturation(janssen_small):
    stages = sorted(janssen_small.stages, key=lambda s: s.height)
    apparent = np.array([s.bottom_force for s in stages])
    weight = np.array([s.weight for s in stages])
    ratio = apparent / weight
    assert ratio[0] > 0.6 and ratio[-1] < 0.45  # the wall carries more and more
    # grows, then saturates: the top half of the column adds little to the bottom force
    half = len(stages) // 2
    assert apparent[-1] - apparent[half] < 0.5 * (apparent[half] - apparent[0]) + 0.1 * apparent[-1]
    assert 0.1 < janssen_small.mu_K < 0.5
    lo, hi = janssen_small.mu_K_ci
    assert lo <= janssen_small.mu_K <= hi


def test_frictionless_wall_transmits_the_whole_weight():
    case = small_case(column__length="50 mm", wall__mu=0.0)
    p, packing = dem.fill_case(case)
    result = janssen_test(p, packing, stages=3, relax_time=0.03, measure_time=0.03)
    for stage in result.stages:
        assert stage.bottom_force == pytest.approx(stage.weight, rel=0.02)
        assert abs(stage.wall_force) < 1e-12
    assert result.mu_K < 0.01


def test_mobilize_balance_overlap_and_jamming(mobilized):
    payload = dem.mobilize_payload(mobilized)
    assert payload["sliding"]
    assert payload["force_balance_error"] < 1e-10
    # piston = wall friction + weight (+ top weight 0): to the inertia of the grains
    mean_static = np.median(np.abs(mobilized.piston - mobilized.wall - mobilized.weight)
                            / mobilized.piston)
    assert mean_static < 0.05
    assert payload["max_overlap"] < 0.01
    assert payload["force"] > 2 * payload["weight"]  # jammed: the wall holds several weights
    assert payload["sigma_load"] == pytest.approx(payload["force"] / (math.pi * 144))
    lo, hi = payload["stick_slip_band"]
    assert lo <= hi and payload["inertial_number"] < 0.01


def test_study_function_returns_scalars_and_pickles():
    import pickle

    assert pickle.loads(pickle.dumps(dem.dem_mobilization)) is dem.dem_mobilization
    out = dem.dem_mobilization(small_case(column__length="30 mm"))
    assert set(out) == set(dem.DEM_OUTPUT_UNITS)
    assert all(isinstance(v, float) for v in out.values())
    assert out["force"] > 0 and out["particles"] > 10
    assert out["held"] == 1.0 and out["reduced"] == 0.0 and out["max_overlap"] < 0.01


@pytest.mark.slow
def test_janssen_mu_K_at_twice_the_particle_count(janssen_small):
    """mu K of 100 mm against 200 mm of the same tube: within 40 % (measured: 0.185 and
    0.243, seed 1; the short column spans only ~4 Janssen lengths)."""
    big = dem.janssen_case(small_case(column__length="200 mm"), stages=6)
    assert big.packing.particles > 1.8 * janssen_small.packing.particles
    assert big.mu_K == pytest.approx(janssen_small.mu_K, rel=0.4)


@pytest.mark.slow
def test_coarse_graining_keeps_the_unit_weight_and_mu_K():
    """Janssen test in an R = 18 mm tube with 6 mm and 4.5 mm grains (459 and 1113 grains,
    seed 1; about 40 s): the bulk unit weight is the same by construction, mu K agrees within
    35 % (measured 0.249 and 0.201)."""
    results = {}
    for d in ("6 mm", "4.5 mm"):
        case = small_case(column__radius="18 mm", column__length="100 mm", dem__diameter=d)
        results[d] = dem.janssen_case(case, stages=6)
    coarse, fine = results["6 mm"], results["4.5 mm"]
    assert fine.packing.particles > 2 * coarse.packing.particles
    for r in (coarse, fine):
        assert r.packing.bulk_unit_weight(18.0) == pytest.approx(r.params.unit_weight, rel=1e-9)
        assert r.max_overlap < 0.01
    assert fine.mu_K == pytest.approx(coarse.mu_K, rel=0.35)
