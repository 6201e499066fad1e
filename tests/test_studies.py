import math

import numpy as np
import pytest
from scipy import stats

from granucol import janssen, studies
from granucol.cases import load_case
from granucol.errors import InputError


def test_sweep_is_the_product_grid_and_matches_direct_calls():
    case = load_case()
    grid = studies.parse_vary(["loading.support=2kPa,6kPa,0.010MPa",
                               "column.length=75mm,15cm"])
    assert grid == {"loading.support": [0.002, 0.006, 0.01], "column.length": [75.0, 150.0]}
    samples = studies.sweep_samples(grid)
    assert len(samples) == 6
    result = studies.run_study("sweep", "janssen", case, samples, scheduler="inline")
    K = 0.32 / 0.68
    for s, row in zip(samples, result.rows(), strict=True):
        expected = janssen.mobilization_stress(s.overrides["loading.support"], 0.0, K, 0.36,
                                               37.5, s.overrides["column.length"])
        assert row["sigma_load"] == pytest.approx(expected, rel=1e-12)
        assert row["force"] == pytest.approx(expected * math.pi * 37.5**2, rel=1e-12)


def test_montecarlo_reproduces_declared_distributions_and_correlation():
    case = load_case("alumina-pmma-scatter")
    samples = studies.montecarlo_samples(case, n=4000, seed=1)
    mu = np.array([s.overrides["wall.mu"] for s in samples])
    sup = np.array([s.overrides["loading.support"] for s in samples])
    nu = np.array([s.overrides["material.nu"] for s in samples])
    assert mu.mean() == pytest.approx(0.36, rel=0.01) and mu.std() == pytest.approx(0.036, rel=0.05)
    assert sup.mean() == pytest.approx(0.010, rel=0.02)
    assert sup.std() == pytest.approx(0.0025, rel=0.06)
    assert nu.mean() == pytest.approx(0.32, abs=1e-3)
    # Gaussian copula with rho = 0.3 gives a Spearman rank correlation of 6/pi asin(rho/2)
    rho_s = stats.spearmanr(mu, sup).statistic
    assert rho_s == pytest.approx(6 / math.pi * math.asin(0.15), abs=0.04)
    assert abs(stats.spearmanr(mu, nu).statistic) < 0.05
    again = studies.montecarlo_samples(case, n=4000, seed=1)
    assert [s.overrides for s in again[:5]] == [s.overrides for s in samples[:5]]


def test_same_day_scatter_case_gives_about_30_percent():
    case = load_case("alumina-pmma-scatter")
    result = studies.run_study("montecarlo", "janssen", case,
                               studies.montecarlo_samples(case), scheduler="inline")
    cov = studies.summary(result.column("force"))["cov"]
    assert 0.25 < cov < 0.40  # thesis 4.4: ~30 % scatter within a day


def test_quantile_confidence_interval_covers_the_true_quantile():
    rng = np.random.default_rng(3)
    hits = 0
    for _ in range(200):
        q = studies.quantile_with_ci(rng.uniform(size=300), 0.95, 0.95)
        hits += q["ci_low"] <= 0.95 <= q["ci_high"]
    assert hits / 200 >= 0.9  # nominal 95 % coverage (conservative order statistics)


def test_resume_recomputes_only_missing_samples(tmp_path):
    case = load_case()
    samples = studies.sweep_samples(studies.parse_vary(["column.length=75mm,150mm,225mm"]))
    first = studies.run_study("sweep", "janssen", case, samples, store=tmp_path,
                              scheduler="inline")
    records = sorted(tmp_path.glob("*.json"))
    assert len(records) == 3
    records[0].unlink()
    starts = []
    second = studies.run_study("sweep", "janssen", case, samples, store=tmp_path,
                               scheduler="inline",
                               on_progress=lambda done, total: starts.append(done))
    assert starts[0] == 2  # two samples were already finished
    np.testing.assert_array_equal(first.column("force"), second.column("force"))


def test_sobol_indices_of_the_weightless_janssen_force():
    # F = s exp(2 mu K L / R) pi R^2: with s and mu independent, log F is additive, and the
    # variance of F splits mostly to the wider input; the indices must sum to about 1
    case = load_case("alumina-pmma-scatter")
    problem, samples = studies.sobol_samples(case, n=512, seed=0)
    result = studies.run_study("sobol", "janssen", case, samples, scheduler="inline")
    idx = studies.sobol_indices(problem, result.column("force"))
    total_first = sum(v["S1"] for v in idx.values())
    assert 0.85 < total_first < 1.1
    assert idx["loading.support"]["ST"] > idx["wall.mu"]["ST"] > idx["material.nu"]["ST"]


def test_failed_samples_are_recorded_not_fatal():
    case = load_case()
    samples = studies.sweep_samples({"material.nu": [0.3, 0.6]})
    result = studies.run_study("sweep", "janssen", case, samples, scheduler="inline")
    assert result.outputs[0]["ok"] and not result.outputs[1]["ok"]
    assert "material.nu" in result.outputs[1]["error"]
    assert np.isnan(result.column("force")[1])


def test_dask_local_cluster_gives_the_inline_results():
    case = load_case()
    samples = studies.sweep_samples({"column.length": [75.0, 150.0, 225.0, 300.0]})
    inline = studies.run_study("sweep", "janssen", case, samples, scheduler="inline")
    dask = studies.run_study("sweep", "janssen", case, samples, workers=2)
    np.testing.assert_array_equal(inline.column("force"), dask.column("force"))
    ds = dask.to_dataset()
    assert ds.attrs["granucol_version"] and "column" in ds.attrs["case"]
    assert list(ds["column.length"].values) == [75.0, 150.0, 225.0, 300.0]


@pytest.mark.parametrize("bad", ["column.bogus=1,2", "column.length=3MPa", "column.length=",
                                 "nokey"])
def test_bad_vary(bad):
    with pytest.raises(InputError):
        studies.parse_vary([bad])


def test_study_cli_json(cli, tmp_path):
    import json

    code, out, err = cli("study", "sweep", "--vary", "loading.support=0.002,0.010",
                         "--scheduler", "inline", "--out", str(tmp_path), "--json")
    assert code == 0, err
    data = json.loads(out)
    assert [r["loading.support"] for r in data["results"]] == [0.002, 0.01]
    assert data["results"][1]["sigma_load"] == pytest.approx(0.038779, rel=1e-4)
    import xarray as xr

    with xr.open_dataset(data["dataset"], engine="h5netcdf") as ds:
        assert ds["force"].shape == (2,)
    code, out, err = cli("study", "montecarlo", "--samples", "32", "--scheduler", "inline",
                         "--out", str(tmp_path), "--json")
    assert code == 0, err
    data = json.loads(out)
    assert data["spring_force"]["value"] > data["summary"]["force"]["median"]


@pytest.mark.parametrize("args", [
    ["study", "sweep", "--vary", "column.nope=1"],
    ["study", "sweep"],
    ["study", "sweep", "--vary", "column.length=1,2", "--method", "magic"],
    ["study", "montecarlo", "--case", "alumina-pmma"],
    ["study", "montecarlo", "--probability", "1.5"],
    ["study", "sobol", "--samples", "100"],
])
def test_study_cli_bad_input(cli, tmp_path, args):
    code, out, err = cli(*args, "--scheduler", "inline", "--out", str(tmp_path / "o"), "--json")
    assert code == 2 and out == "" and len(err.strip().splitlines()) == 1, err


def test_lognormal_montecarlo_matches_closed_form_quantiles():
    case = load_case().with_overrides({"uncertainty.parameters": {
        "loading.support": {"distribution": "lognormal", "mean": "0.010 MPa",
                            "std": "0.003 MPa"}}})
    samples = studies.montecarlo_samples(case, n=20000, seed=3)
    values = np.array([s.overrides["loading.support"] for s in samples])
    s2 = math.log1p(0.3**2)
    exact = stats.lognorm(s=math.sqrt(s2), scale=0.010 * math.exp(-s2 / 2))
    for q in (0.05, 0.5, 0.95):
        assert np.quantile(values, q) == pytest.approx(exact.ppf(q), rel=0.02)


def test_non_converging_sample_is_recorded_not_fatal(monkeypatch):
    from granucol.errors import ConvergenceError

    def flaky(case):
        if case.column.length > 200:
            raise ConvergenceError("no convergence at t = 0.5")
        return {"sigma_load": 1.0, "force": 2.0}

    monkeypatch.setitem(studies.METHODS, "flaky", flaky)
    samples = studies.sweep_samples({"column.length": [150.0, 225.0]})
    result = studies.run_study("sweep", "flaky", load_case(), samples, scheduler="inline")
    assert result.outputs[0]["ok"] and not result.outputs[1]["ok"]
    assert "no convergence" in result.outputs[1]["error"]


@pytest.mark.parametrize("args", [["--seed", "-1"], ["--seed", str(2**64)],
                                  ["--samples", "99999999999"],
                                  ["--set", "uncertainty.seed=-3"]])
def test_bad_seeds_and_counts_exit_2(cli, tmp_path, args):
    code, out, err = cli("study", "montecarlo", *args, "--scheduler", "inline", "--out",
                         str(tmp_path / "o"), "--json")
    assert code == 2 and out == "" and len(err.strip().splitlines()) == 1
    assert not (tmp_path / "o").exists()


def test_killed_study_resumes_without_recomputing(tmp_path):
    import json
    import os
    import signal
    import subprocess
    import sys
    import time

    lengths = ",".join(f"{x}mm" for x in range(60, 240, 10))  # 18 Fourier-Bessel samples
    argv = [sys.executable, "-c", "from granucol.cli import main; main()", "study", "sweep",
            "--method", "fourier-bessel", "--vary", f"column.length={lengths}",
            "--scheduler", "inline", "--out", str(tmp_path), "--json"]
    store = tmp_path / "samples-sweep-fourier-bessel"
    proc = subprocess.Popen(argv, stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
    deadline = time.time() + 60
    while time.time() < deadline and len(list(store.glob("*.json"))) < 4:
        time.sleep(0.05)
    os.kill(proc.pid, signal.SIGKILL)
    proc.wait()
    finished = len(list(store.glob("*.json")))
    assert 4 <= finished < 18
    assert not list(tmp_path.glob("*.nc"))  # the dataset is written only at the end
    starts = []
    case = load_case()
    samples = studies.sweep_samples(studies.parse_vary([f"column.length={lengths}"]))
    resumed = studies.run_study("sweep", "fourier-bessel", case, samples, store=store,
                                scheduler="inline", on_progress=lambda d, t: starts.append(d))
    assert starts[0] >= finished  # nothing already stored is computed again
    fresh = studies.run_study("sweep", "fourier-bessel", case, samples, scheduler="inline")
    np.testing.assert_array_equal(resumed.column("force"), fresh.column("force"))
    assert json.loads(next(store.glob("*.json")).read_text())["result"]["ok"]


def test_same_study_on_an_existing_dask_scheduler():
    import logging

    from dask.distributed import LocalCluster

    case = load_case()
    samples = studies.sweep_samples({"column.length": [75.0, 150.0, 225.0]})
    inline = studies.run_study("sweep", "janssen", case, samples, scheduler="inline")
    with LocalCluster(n_workers=1, threads_per_worker=1, processes=False,
                      dashboard_address=None, silence_logs=logging.ERROR) as cluster:
        remote = studies.run_study("sweep", "janssen", case, samples,
                                   scheduler=cluster.scheduler_address)
    np.testing.assert_array_equal(inline.column("force"), remote.column("force"))
