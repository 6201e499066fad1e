"""``dem export`` / ``dem collect``: the push as LAMMPS decks run by ``mpiexec -n 2 lmp``
(no granucol on the ranks) and read back; ``--dry-run`` (small columns, R = 12 mm)."""

import json
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest
from dem_cases import small_case

from granucol import dem
from granucol.cli import run
from granucol.dem.cluster import export_case
from granucol.dem.collect import read_data, read_vars, result
from granucol.dem.limits import cost, estimate
from granucol.dem.packing import grains_for, initial_positions
from granucol.dem.ranks import mpiexec

CASE = {"column__length": "30 mm"}
SPEED = 4.0  # mm/s


def lmp(folder: Path, script: str, ranks: int) -> None:
    """``mpiexec -n RANKS lmp -in SCRIPT`` in ``folder``: LAMMPS alone, as on a cluster."""
    command = [
        mpiexec(),
        "-n",
        str(ranks),
        str(Path(sys.executable).parent / "lmp"),
        "-in",
        script,
        "-log",
        f"log.{script}",
        "-screen",
        "none",
    ]
    done = subprocess.run(command, cwd=folder, capture_output=True, text=True, timeout=1500)
    assert done.returncode == 0, (folder / f"log.{script}").read_text()[-2000:]


def test_export_writes_the_job_and_the_seeds_start(tmp_path):
    case = small_case(**CASE)
    manifest = export_case(case, tmp_path, ranks=4, nodes=2)
    for name in ("in.fill", "in.push", "pour.data", "job.slurm", "run-local.sh"):
        assert (tmp_path / name).exists()
    job = (tmp_path / "job.slurm").read_text()
    assert "#SBATCH --ntasks=4" in job and "#SBATCH --nodes=2" in job
    assert job.index('srun "$LMP" -in in.fill') < job.index('srun "$LMP" -in in.push')
    # the job starts the fill from granucol's own lattice of the seed
    p = dem.parameters(case, "mobilize")
    count = grains_for(p, p.length)
    x, d = initial_positions(p, count, np.random.default_rng(p.seed))
    types, diameters, positions = read_data(tmp_path / "pour.data")
    assert len(types) == count == manifest["estimate"]["grains"]
    assert np.allclose(positions, x, rtol=0, atol=1e-9) and np.allclose(diameters, d, atol=1e-9)
    assert manifest["push"]["direction"] == "up" and not manifest["push"]["plate"]


def test_dry_run_prints_grains_steps_and_core_hours(capsys):
    code = run(["dem", "mobilize", "--dry-run", "--json", "--ranks", "8"])
    assert code == 0
    payload = json.loads(capsys.readouterr().out)
    reference = dem.parameters(load_reference(), "mobilize")
    assert payload["grains"] == estimate(load_reference(), "mobilize")["grains"]
    assert payload["wall_hours"] == pytest.approx(payload["core_hours"] / 8)
    # the steps are the simulated time over the time step: the fill settles for longer than
    # the free fall of its top grain, the push covers its travel at its speed
    fall = np.sqrt(2 * reference.length * 1e-3 / 9.80665)
    assert payload["fill_steps"] * payload["fill_timestep"] > 1.5 * fall
    travel = 0.03 * reference.length + 1.5 * reference.diameter
    assert payload["push_steps"] * payload["push_timestep"] > travel / payload["push_speed"]
    # the real grains: (6 / 1.85)^3 = 34 times the grains, more steps (a smaller time step)
    real = payload["real_grains"]
    assert real["diameter"] == 1.85
    assert real["grains"] / payload["grains"] == pytest.approx((6 / 1.85) ** 3, rel=0.1)
    assert real["core_hours"] > 30 * payload["core_hours"]
    assert cost(load_reference(), "mobilize")["core_hours"] == payload["core_hours"]


def load_reference():
    from granucol.cases import load_case

    return load_case("alumina-pmma")


@pytest.mark.usefixtures("lammps_available")
def test_exported_fill_gives_the_packing_of_the_seed(tmp_path):
    """in.fill run by lmp alone: the grains of the seed settled, cut to the column length,
    the density set from the packing fraction reached (the bulk unit weight the case's)."""
    case = small_case(column__length="20 mm")
    export_case(case, tmp_path, ranks=1)
    lmp(tmp_path, "in.fill", 1)
    p, here = dem.fill_case(case, "mobilize")
    values = read_vars(tmp_path / "packing.vars")
    types, diameters, positions = read_data(tmp_path / "packing.data")
    grains = len(types)
    assert abs(grains - here.particles) <= max(2, 0.05 * here.particles)
    assert values["phi"] == pytest.approx(here.packing_fraction, rel=0.05)
    weight = values["density"] * np.pi / 6 * ((diameters * 1e-3) ** 3).sum() * 9.80665
    bulk = weight / (p.area * values["height"])
    assert bulk == pytest.approx(p.unit_weight, rel=1e-6)
    rho = np.hypot(positions[:, 0], positions[:, 1])
    assert np.all(rho + diameters / 2 <= p.radius * 1.01) and np.all(positions[:, 2] > 0)


@pytest.mark.slow  # two ranks against one: a comparison within the stick-slip band of one packing,
# whose trajectories part at round-off (minutes on a loaded 2-core machine)
@pytest.mark.usefixtures("lammps_available")
def test_exported_push_on_two_ranks_gives_the_force_of_dem_mobilize(tmp_path, capsys):
    """The same packing pushed by dem mobilize (one rank, granucol) and by the exported
    deck on two ranks (lmp alone), read back by dem collect: F_mob within the stick-slip
    band's width, the force balance over both ranks' grains, the same weight and grains."""
    case = small_case(**CASE)
    _, packing = dem.fill_case(case, "mobilize")
    live = dem.mobilize_case(case, speed=SPEED, packing=packing)
    export_case(case, tmp_path, ranks=2, packing=packing, speed=SPEED)
    lmp(tmp_path, "in.push", 2)
    deck = result(tmp_path)
    assert deck.packing.particles == live.packing.particles
    assert deck.weight == pytest.approx(live.weight, rel=1e-9)
    # bottom + tube + plate - weight = the sum of the forces on both ranks' grains; a
    # contact between grains of two ranks keeps its tangential history on both, each rank
    # integrating it for its own grain (newton off, which the history needs), so action and
    # reaction agree to rounding only and the sums balance to ~1e-6, not 1e-15
    engine, _ = deck.balance_errors()
    assert engine < 1e-5
    static = np.median(np.abs(deck.static_residual()) / deck.piston)
    assert static < 0.05  # piston = wall friction + weight, to the grains' inertia
    # F_mob is the largest force up to where the force stopped rising (the top of the
    # stick-slip band): the two agree to within the band's width, the onsets within the bands
    lo, hi = live.band
    lo2, hi2 = deck.band
    assert abs(deck.force - live.force) <= max(hi - lo, hi2 - lo2)
    assert lo <= deck.force_onset <= hi and lo2 <= live.force_onset <= hi2
    assert deck.max_overlap < 0.01
    # the command: the same JSON keys as dem mobilize, written to the folder
    assert run(["dem", "collect", str(tmp_path), "--json"]) == 0
    payload = json.loads(capsys.readouterr().out)
    assert set(live.to_dict()) <= set(payload)
    assert payload["force"] == pytest.approx(deck.force)
    assert (tmp_path / "dem-mobilize.json").exists() and (tmp_path / "dem-mobilize.nc").exists()


def test_collect_of_an_unfinished_job_exits_2(tmp_path, capsys):
    export_case(small_case(**CASE), tmp_path)
    assert run(["dem", "collect", str(tmp_path)]) == 2
    assert "has the job run to its end" in capsys.readouterr().err
