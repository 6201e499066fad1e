"""The DEM on two MPI ranks (mpiexec of the mpich wheel): the same packing from the same
seed, the same physics, global sums over both ranks' atoms (small columns, R = 12 mm)."""

import json

import numpy as np
import pytest
from dem_cases import small_case

from granucol import dem
from granucol.cli import run
from granucol.dem import deck
from granucol.dem.column import local_overlap
from granucol.dem.ranks import OnRanks

pytestmark = pytest.mark.usefixtures("lammps_available")

CASE = {"column__length": "30 mm"}
SPEED = 4.0  # mm/s


@pytest.fixture(scope="module")
def one_rank():
    return dem.fill_case(small_case(**CASE))


@pytest.fixture(scope="module")
def two_ranks():
    return OnRanks(2).fill_case(small_case(**CASE))


def test_same_seed_same_packing_on_two_ranks(one_rank, two_ranks):
    p, serial = one_rank
    _, split = two_ranks
    # the same rank count gives the same packing, grain for grain
    _, again = OnRanks(2).fill_case(small_case(**CASE))
    assert np.array_equal(again.positions, split.positions)
    assert np.array_equal(again.diameters, split.diameters)
    # one and two ranks pour the same grains from the same lattice; the settling is chaotic
    # (the force sums' order differs), so they agree in what the packing is, not grain by grain
    assert split.info["grains_poured"] == serial.info["grains_poured"]
    assert abs(split.particles - serial.particles) <= 0.05 * serial.particles
    assert split.packing_fraction == pytest.approx(serial.packing_fraction, rel=0.03)
    assert split.height == pytest.approx(serial.height, rel=0.05)
    # gathered from both ranks: every grain once, inside the tube, resting above the bottom
    assert len(np.unique(split.positions, axis=0)) == split.particles
    rho = np.hypot(split.positions[:, 0], split.positions[:, 1])
    assert np.all(rho + split.diameters / 2 <= p.radius * (1 + 0.01))
    assert np.all(split.positions[:, 2] > 0)
    # the density follows the packing reached: the bulk unit weight is the case's on both
    assert split.bulk_unit_weight(p.radius) == pytest.approx(p.unit_weight, rel=1e-9)
    assert split.info["max_overlap"] < 0.01


@pytest.mark.slow  # two ranks against one: a comparison within the stick-slip band of one packing,
# whose trajectories part at round-off (minutes on a loaded 2-core machine)
def test_push_on_two_ranks_agrees_with_one_rank(one_rank):
    """The same packing pushed up on one and on two ranks: the same weight and grains (the
    global sums), the force balance of both ranks' atoms, F_mob within the stick-slip band."""
    case = small_case(**CASE)
    _, packing = one_rank
    serial = dem.mobilize_case(case, speed=SPEED, packing=packing)
    split = OnRanks(2).mobilize_case(case, speed=SPEED, packing=packing)
    assert split.weight == pytest.approx(serial.weight, rel=1e-12)
    assert split.packing.particles == serial.packing.particles
    # bottom + tube + plate - weight = the sum of the forces on both ranks' grains; a
    # contact between grains of two ranks keeps its tangential history on both, each rank
    # integrating it for its own grain (newton off, which the history needs), so action and
    # reaction agree to rounding only and the sums balance to ~1e-6, not 1e-15
    engine, _ = split.balance_errors()
    assert engine < 1e-5
    static = np.median(np.abs(split.static_residual()) / split.piston)
    assert static < 0.05  # piston = wall friction + weight, to the grains' inertia
    assert split.onset is not None and serial.onset is not None
    # F_mob is the largest force up to where the force stopped rising (the top of the
    # stick-slip band): the two agree to within the band's width
    lo, hi = serial.band
    lo2, hi2 = split.band
    assert abs(split.force - serial.force) <= max(hi - lo, hi2 - lo2)
    assert lo <= split.force_onset <= hi and lo2 <= serial.force_onset <= hi2
    assert split.max_overlap < 0.01


def test_ranks_option_and_case_key_are_checked(capsys):
    assert run(["dem", "fill", "--ranks", "0"]) == 2
    assert "--ranks" in capsys.readouterr().err
    assert run(["dem", "mobilize", "--set", "dem.ranks=0"]) == 2
    assert "dem.ranks" in capsys.readouterr().err


def test_fill_command_on_two_ranks(capsys):
    code = run(
        [
            "dem",
            "fill",
            "--json",
            "--ranks",
            "2",
            "--set",
            "column.radius=12mm",
            "--set",
            "column.length=20mm",
        ]
    )
    assert code == 0
    payload = json.loads(capsys.readouterr().out)
    assert payload["particles"] > 10
    assert payload["max_overlap"] < 0.01


def test_overlap_of_a_ranks_own_atoms_with_its_ghosts():
    """Two grains of d = 2 mm at 1.9 mm: an overlap of 0.1 mm, seen by a rank that owns one
    of them (the other its ghost); a rank that owns neither leaves it to the others."""
    x = np.array([[0.0, 0.0, 5.0], [0.0, 0.0, 6.9]])
    r = np.array([1.0, 1.0])
    types = np.array([1, 1])
    assert local_overlap(x, r, types, 1, 10.0, True) == pytest.approx(0.1)
    assert local_overlap(x, r, types, 0, 10.0, True) == 0.0
    # the tube (R = 10 mm) and the bottom plane z = 0
    wall = np.array([[9.5, 0.0, 0.8]])
    assert local_overlap(wall, r[:1], types[:1], 1, 10.0, True) == pytest.approx(0.5)
    assert local_overlap(wall, r[:1], types[:1], 1, 10.0, False) == pytest.approx(0.5)
    assert local_overlap(wall - [0, 0, 0.6], r[:1], types[:1], 1, 10.0, True) == pytest.approx(0.8)
    # the spheres of one rigid plate never touch each other
    assert local_overlap(x, r, np.array([2, 2]), 2, 10.0, False) == 0.0


def test_id_ranges():
    assert deck.id_ranges(np.array([5, 1, 2, 3, 9, 10])) == "1:3 5 9:10"
    assert deck.id_ranges(np.array([], int)) == ""
