"""The DEM (granucol.dem, LAMMPS) as a study method: packings by Monte Carlo, on Dask."""

import json
import math
import sys

import numpy as np
import pytest

from granucol import studies
from granucol.cases import load_case
from granucol.errors import InputError

#: a narrow tube of 6 mm grains, about 50 grains: seconds per push
TINY = {"column.radius": "12 mm", "dem.diameter": "6 mm", "column.length": "30 mm",
        "loading.direction": "up", "history.bottom": "free"}


@pytest.fixture(scope="module")
def lammps():
    from granucol import dem

    if not dem.available():
        pytest.skip("LAMMPS is not installed (pip install 'granucol[dem]')")


def test_dem_method_declares_its_outputs_and_draws_a_packing_per_sample():
    from granucol.dem import DEM_OUTPUT_UNITS

    method = studies.METHODS["dem"]
    assert dict(method.outputs) == DEM_OUTPUT_UNITS
    assert method.outputs["force"] == "N" and method.outputs["sigma_load"] == "MPa"
    assert studies.seed_key("dem") == "dem.seed" and studies.seed_key("fem") is None
    # over packings only: the reference case declares no distribution, and needs none
    samples = studies.montecarlo_samples(load_case(), 8, 7, seed_key="dem.seed")
    seeds = [s.overrides["dem.seed"] for s in samples]
    assert len(set(seeds)) == 8 and all(1 <= s <= 900_000_000 for s in seeds)
    assert seeds == [s.overrides["dem.seed"] for s in
                     studies.montecarlo_samples(load_case(), 8, 7, seed_key="dem.seed")]
    assert load_case().with_overrides(samples[0].overrides).dem.seed == seeds[0]
    # declared distributions keep their draws; the packing seed comes on top
    scatter = load_case("alumina-pmma-scatter")
    plain = studies.montecarlo_samples(scatter, 4, 3)
    seeded = studies.montecarlo_samples(scatter, 4, 3, seed_key="dem.seed")
    assert [{k: v for k, v in s.overrides.items() if k != "dem.seed"} for s in seeded] == \
        [s.overrides for s in plain]
    with pytest.raises(InputError, match="uncertainty"):
        studies.montecarlo_samples(load_case(), 4, 3)  # a deterministic method needs them


def test_dem_study_without_lammps_exits_2_with_the_install_line(cli, tmp_path, monkeypatch):
    from granucol import dem

    def missing():
        raise dem.LammpsMissing()

    monkeypatch.setattr(dem, "load_lammps", missing)
    code, out, err = cli("study", "montecarlo", "--method", "dem", "--case", "alumina-pmma",
                         "--samples", "2", "--scheduler", "inline", "--out", str(tmp_path))
    assert code == 2 and "pip install 'granucol[dem]'" in err
    assert not list(tmp_path.rglob("*.json")) and not list(tmp_path.rglob("*.nc"))


@pytest.mark.slow  # about 25 s: a Dask cluster and three pushes of ~50 grains
def test_montecarlo_over_packings_on_dask(lammps):
    from granucol.dem import dem_mobilization

    case = load_case("alumina-pmma", TINY)
    samples = studies.montecarlo_samples(case, 2, 11, seed_key="dem.seed")
    result = studies.run_study("montecarlo", "dem", case, samples, workers=2, executor="dask")
    assert result.executor == "dask"
    assert all(o["ok"] for o in result.outputs), result.outputs
    force, weight = result.column("force"), result.column("weight")
    # pushed up with no top weight: piston = wall friction + weight, the wall carries some
    assert np.all(force > weight) and np.all(result.column("held") == 1)
    # the auto stiffness aims at 0.5 % of d at the expected stress; a tube four grains wide
    # pushed to its plateau jams at up to about twice it (1.10 % measured for one packing)
    assert np.all(result.column("max_overlap") < 0.015)
    # quasi-static: the push's inertial number at its target, and the grains' inertia (the
    # largest over the push, its stick-slip events included, which are dynamic: 9 % measured
    # for one packing) a small share of the piston force
    assert np.all(result.column("inertial_number") < 2e-3)
    assert np.all(result.column("static_balance_error") < 0.15)
    # two packings, two answers (the thesis saw 30 % between fillings)
    assert result.column("particles")[0] != result.column("particles")[1] or \
        force[0] != force[1]
    # the same packing seed in another process gives the same force
    again = dem_mobilization(case.with_overrides(samples[0].overrides))
    assert again["force"] == force[0] and again["particles"] == result.column("particles")[0]
    ds = result.to_dataset()
    assert ds["force"].attrs["units"] == "N" and ds["sigma_load"].attrs["units"] == "MPa"
    assert ds["height"].attrs["units"] == "mm"


@pytest.mark.slow  # about 6 s: three pushes of ~50 grains, one of them on a forked process
@pytest.mark.skipif(not sys.platform.startswith("linux"), reason="forked processes")
def test_the_default_executor_forks_a_process_that_runs_lammps_again(lammps,
                                                                      share_every_sample):
    """This process has initialized LAMMPS and its MPI when the worker is forked from it;
    the fork computes its packings and gives the inline numbers."""
    case = load_case("alumina-pmma", TINY)
    samples = studies.montecarlo_samples(case, 3, 11, seed_key="dem.seed")
    forked = studies.run_study("montecarlo", "dem", case, samples, workers=2)
    # DEM samples are long: all three shared out at once, none timed alone first
    assert forked.executor == "processes" and "samples are long" in forked.executor_reason
    here = int(forked.executor_reason.split("; ")[1].split()[0])
    assert 0 <= here < 3 and f"{3 - here} on the workers" in forked.executor_reason
    inline = studies.run_study("montecarlo", "dem", case, samples, scheduler="inline")
    assert all(o["ok"] for o in forked.outputs), forked.outputs
    np.testing.assert_array_equal(forked.column("force"), inline.column("force"))
    assert np.all(forked.column("force") > forked.column("weight"))  # friction holds some


@pytest.mark.slow  # about 80 s here: four pushes of 50-80 grains
def test_sweep_over_lengths_and_top_weights(lammps, cli, tmp_path):
    top = 0.001  # MPa on top (Fig 4.14's weight): 0.45 N on the 12 mm tube
    args = ["study", "sweep", "--method", "dem", "--case", "alumina-pmma",
            "--vary", "column.length=30mm,45mm", "--vary", f"loading.support=0,{top}MPa",
            "--scheduler", "inline", "--out", str(tmp_path), "--json"]
    for key, value in {**TINY, "history.bottom": "support"}.items():
        if key != "column.length":
            args += ["--set", f"{key}={value}"]
    code, out, err = cli(*args)
    assert code == 0, err
    rows = {(r["column.length"], r["loading.support"]): r for r in json.loads(out)["results"]}
    assert all(r["ok"] for r in rows.values())
    top_force = top * math.pi * 12.0**2
    for length in (30.0, 45.0):
        bare, loaded = rows[(length, 0.0)], rows[(length, top)]
        # the top weight is carried on top of the friction it adds, so the piston force grows
        # by more than the top weight (the contact stiffness follows the expected stress, so
        # the two packings differ by a grain or so: their scatter is well below 0.45 N)
        assert loaded["force"] - bare["force"] > 0.9 * top_force
    for weight in (0.0, top):
        assert rows[(45.0, weight)]["force"] > rows[(30.0, weight)]["force"]
