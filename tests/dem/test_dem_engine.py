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
    # the auto stiffness aims at 0.5 % of d at the expected stress; the jamming peaks of this
    # push, a tube four grains wide pushed fast (I = 5e-3) to its plateau, reach about twice
    assert payload["max_overlap"] < 0.015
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


# ------------------------------------------------------------------ what the wall sees


def test_janssen_section_stress_is_in_equilibrium_with_the_wall_and_the_weight(janssen_small):
    """sigma_z of each slice from the grains' contact virial against the section force of
    the grains above it (their weight minus the wall's upward force on them) over the
    area: two measurements, one equilibrium (mean over the interior within 10 %)."""
    payload = janssen_small.to_dict()
    q = janssen_small.stages[0].profile
    inner = q.interior(2 * 6.0)
    profile = payload["profiles"]
    virial = np.array(profile["sigma_z"])
    balance = np.array(profile["sigma_z_equilibrium"])
    occupied_inner = inner[q.occupied]
    assert virial[occupied_inner].mean() == pytest.approx(balance[occupied_inner].mean(),
                                                          rel=0.1)
    # the wall's axial force summed over the slices is the tube's force on the grains
    stage = janssen_small.stages[0]
    assert q.wall_shear.sum() == pytest.approx(stage.wall_force, rel=0.05)


def test_janssen_wall_friction_is_bounded_by_coulomb_and_K_is_separated(janssen_small):
    payload = janssen_small.to_dict()
    mu = janssen_small.params.wall_friction
    # every wall contact carries |f_t| <= mu f_n: the slices' axial shear at most mu sigma_r
    assert 0 < payload["wall_friction"] <= mu * (1 + 1e-9)
    for value in payload["stages_wall"]["wall_friction"]:
        assert math.isnan(value) or value <= mu * (1 + 1e-9)
    # K and the wall friction multiply to the wall's mu K, which agrees with the mu K fitted
    # to the apparent masses (the same wall, two measurements; loose: R/d = 2)
    assert payload["mu_K_wall"] == pytest.approx(payload["K"] * payload["wall_friction"])
    assert payload["mu_K_wall"] == pytest.approx(payload["mu_K"], rel=0.5)
    assert 2.0 < payload["coordination_number"] < 8.0
    assert 0.4 < payload["packing_fraction"] < 0.7


def test_janssen_wall_stress_profile_is_K_times_the_section_stress(janssen_small):
    """Janssen's sigma_r = K sigma_z slice by slice at the stored K (the interior slices;
    the slices of a tube only four grains wide scatter: within 35 % in the mean)."""
    payload = janssen_small.to_dict()
    q = janssen_small.stages[0].profile
    inner = q.interior(2 * 6.0)
    k = janssen_small.stages[0].wall(6.0)["K"]
    sr, sz = q.sigma_r[inner], q.sigma_z[inner]
    assert np.abs(sr - k * sz).sum() / sr.sum() < 0.35
    assert payload["K"] > 0 and payload["profiles"]["z"] == sorted(payload["profiles"]["z"])


def test_push_force_balance_with_the_wall_shear_profile(mobilized):
    """Up, no top weight: F_mob = the wall's shear summed over the slices + the weight, at
    the output of F_mob (to the grains' inertia)."""
    i, stopped = mobilized.mobilized
    q = mobilized.profiles["mobilized"]
    wall = -q.wall_shear.sum()  # the tube's axial force on the grains, against the push
    assert mobilized.piston[i] == pytest.approx(wall + mobilized.top[i] + mobilized.weight,
                                                rel=0.05)
    assert mobilized.wall_normal[i] == pytest.approx(q.wall_normal.sum())


def test_push_raises_the_wall_stress_and_F_mob_is_where_the_force_stopped(mobilized):
    from granucol.dem.plateau import plateau_index

    payload = mobilized.to_dict()
    # the push compresses the column: the wall's radial stress rises from its rest value
    assert payload["wall_radial_stress_rise"] > 1.0
    assert payload["wall_radial_stress_rise_mobilized"] > 1.0
    before = payload["wall_stress_profile"]["before"]
    assert before["sigma_r_mean"] > 0 and 2.0 < payload["coordination_number"] < 8.0
    # F_mob: the largest force up to the end of the first travel with no rise above 2 %, or,
    # where the force still rose when the push reached its end, the largest of the record
    u, f = mobilized.displacement, mobilized.piston
    travel, rise = mobilized.travel, mobilized.plateau_rise
    assert travel == pytest.approx(0.5 * 6.0)
    i = plateau_index(u, f, travel, rise)
    if payload["force_plateau"]:
        end = np.searchsorted(u, u[i] + travel * (1 + 1e-12), side="right")
        assert u[-1] >= u[i] + travel * (1 - 1e-9)
        assert f[i + 1:end].max() <= (1 + rise) * f[:i + 1].max()
        assert payload["force"] == pytest.approx(f[:end].max())
    else:
        assert i is None and payload["force"] == payload["force_max"]
        assert u[-1] >= 0.03 * mobilized.packing.height + 1.5 * 6.0  # pushed to the end
    assert payload["force_onset"] <= payload["force"] <= payload["force_max"]
    assert payload["radius"] == 12.0 and payload["length"] == 60.0


def test_a_relaxation_stopped_by_lammps_ends_where_a_check_per_block_ends(monkeypatch):
    """Column.relax runs up to RELAX_CHUNK blocks per call, fix halt stopping the run at the
    first block end at rest: the fill ends at the same step, grain for grain, as with one
    block per call (and after a halted run the next runs advance: LAMMPS's timer reset)."""
    from granucol.dem import column

    p = dem.parameters(small_case(column__length="30 mm"))
    chunked = fill(p)
    monkeypatch.setattr(column, "RELAX_CHUNK", 1)
    single = fill(p)
    assert chunked.info["steps"] == single.info["steps"]
    assert np.array_equal(chunked.positions, single.positions)
    # the settled state: kinetic energy per grain below 1e-4 m g d
    with column.Column(p, chunked.positions, chunked.diameters, chunked.solid_density) as c:
        sample = c.relax(max_time=0.05, min_time=0.0)
        assert c.settled(sample)
        before = c.session.time
        c.run_block()
        assert c.session.time > before
