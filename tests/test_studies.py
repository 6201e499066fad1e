import math
import sys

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
    dask = studies.run_study("sweep", "janssen", case, samples, workers=2, executor="dask")
    assert inline.executor == "inline" and dask.executor == "dask"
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
    # eq 6.7 with K = nu / (1 - nu) of the reference case (nu 0.32, mu 0.36, R 37.5, L 150 mm)
    janssen_law = 0.010 * math.exp(2 * 0.36 * (0.32 / 0.68) * 150.0 / 37.5)
    assert data["results"][1]["sigma_load"] == pytest.approx(janssen_law, rel=1e-9)
    assert data["results"][0]["sigma_load"] == pytest.approx(janssen_law / 5, rel=1e-9)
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


# ------------------------------------------------------------------ failures, store, units


def _read_csv(path):
    import csv

    with open(path, encoding="utf-8", newline="") as handle:
        return list(csv.DictReader(handle))


def test_failed_sample_keeps_its_reason_in_json_netcdf_csv_and_output(cli, tmp_path):
    import json

    import xarray as xr

    # 2 mu K L / R > 700 at L = 100 m: exp overflows, the sample fails at run time
    args = ("study", "sweep", "--vary", "column.length=75mm,100000mm", "--scheduler",
            "inline", "--out", str(tmp_path))
    code, out, err = cli(*args, "--json")
    assert code == 0, err
    data = json.loads(out)
    good, bad = data["results"]
    # the good sample is the weightless Janssen law with K = nu / (1 - nu)
    expected = janssen.mobilization_stress(0.010, 0.0, 0.32 / 0.68, 0.36, 37.5, 75.0)
    assert good["ok"] and good["error"] is None
    assert good["sigma_load"] == pytest.approx(expected, rel=1e-12)
    assert not bad["ok"] and "overflows" in bad["error"] and bad["sigma_load"] is None
    with xr.open_dataset(data["dataset"], engine="h5netcdf") as ds:
        assert ds["error"].values[0] == "" and "overflows" in str(ds["error"].values[1])
        assert list(ds["ok"].values) == [True, False] and np.isnan(ds["force"].values[1])
    rows = _read_csv(data["csv"])
    assert rows[0]["error"] == "" and "overflows" in rows[1]["error"]
    assert rows[1]["ok"] == "false" and rows[1]["sigma_load_MPa"] == ""
    assert float(rows[0]["sigma_load_MPa"]) == pytest.approx(expected, rel=1e-12)
    code, out, err = cli(*args)  # people see the reason too
    assert code == 0, err
    assert "1 failed" in out and "column.length = 100000 mm) failed:" in out
    assert "overflows" in out


def _slow_janssen(case):
    import time

    time.sleep(0.25)  # stands in for an analysis that pays for a cluster
    return studies.METHODS["janssen"](case)


def test_auto_executor_stays_inline_when_a_cluster_cannot_pay():
    case = load_case()
    samples = studies.sweep_samples({"column.length": [75.0, 150.0, 225.0, 300.0]})
    result = studies.run_study("sweep", "janssen", case, samples, workers=2)
    assert result.executor == "inline"  # microseconds per sample: no cluster started
    one = studies.run_study("sweep", "janssen", case, samples, workers=1)
    assert one.executor == "inline"
    np.testing.assert_array_equal(result.column("force"), one.column("force"))


@pytest.mark.skipif(not sys.platform.startswith("linux"), reason="forked workers inherit "
                    "the stand-in method only on Linux")
def test_auto_executor_hands_the_rest_to_a_cluster_and_gives_the_inline_numbers(monkeypatch):
    monkeypatch.setitem(studies.METHODS, "slow", _slow_janssen)
    case = load_case()
    samples = studies.sweep_samples({"column.length": list(np.linspace(60.0, 240.0, 16))})
    warnings = []
    auto = studies.run_study("sweep", "slow", case, samples, workers=2,
                             scheduler="distributed", on_warning=warnings.append)
    assert auto.executor == "dask" and warnings == []
    assert "this process and 1 Dask worker" in auto.executor_reason
    inline = studies.run_study("sweep", "janssen", case, samples, scheduler="inline")
    np.testing.assert_array_equal(auto.column("force"), inline.column("force"))
    # the law itself, sample by sample (independent of the study machinery)
    for s, force in zip(samples, auto.column("force"), strict=True):
        expected = janssen.mobilization_stress(0.010, 0.0, 0.32 / 0.68, 0.36, 37.5,
                                               s.overrides["column.length"])
        assert force == pytest.approx(expected * math.pi * 37.5**2, rel=1e-12)


def test_library_errors_name_parameters_and_case_keys_not_flags():
    case = load_case("alumina-pmma-scatter")
    with pytest.raises(InputError) as exc:
        studies.check_seed(-1)
    assert exc.value.field == "seed"
    with pytest.raises(InputError) as exc:
        studies.montecarlo_samples(case, n=1)
    assert exc.value.field == "n"
    with pytest.raises(InputError) as exc:
        studies.montecarlo_samples(case.with_overrides({"uncertainty.samples": 1}))
    assert exc.value.field == "uncertainty.samples"
    with pytest.raises(InputError) as exc:
        studies.sobol_samples(case, n=100)
    assert exc.value.field == "n"
    with pytest.raises(InputError) as exc:
        studies.method_function("magic")
    assert exc.value.field == "method"
    with pytest.raises(InputError) as exc:
        studies.parse_vary([])
    assert exc.value.field == "vary"
    with pytest.raises(InputError) as exc:
        studies.quantile_with_ci(np.arange(10.0), 1.5)
    assert exc.value.field == "probability"


@pytest.mark.parametrize(("args", "flag"), [
    (["--seed", "-1"], "--seed"), (["--samples", "1"], "--samples"),
    (["--method", "magic"], "--method"), (["--probability", "1.5"], "--probability"),
    (["--set", "uncertainty.samples=1"], "uncertainty.samples"),
])
def test_cli_errors_still_name_the_option(cli, tmp_path, args, flag):
    code, out, err = cli("study", "montecarlo", *args, "--scheduler", "inline", "--out",
                         str(tmp_path / "o"), "--json")
    assert code == 2 and out == ""
    assert err.startswith(f"error: {flag}:"), err


def test_every_registered_method_declares_its_outputs_with_units():
    for name, method in studies.METHODS.items():
        assert isinstance(method, studies.StudyMethod) and method.name == name
        assert method.outputs["sigma_load"] == "MPa" and method.outputs["force"] == "N"
    result = studies.METHODS["janssen"](load_case())
    assert set(result) == {"sigma_load", "force"}
    # N = MPa mm^2: the declared units are consistent with the returned numbers
    assert result["force"] == pytest.approx(result["sigma_load"] * math.pi * 37.5**2)


def test_a_method_that_omits_a_declared_output_is_a_defect_not_a_failed_sample(monkeypatch):
    broken = studies.StudyMethod("broken", lambda case: {"force": 1.0}, {"sigma_load": "MPa",
                                                                        "force": "N"})
    monkeypatch.setitem(studies.METHODS, "broken", broken)
    samples = studies.sweep_samples({"column.length": [75.0]})
    with pytest.raises(KeyError, match="sigma_load"):
        studies.run_study("sweep", "broken", load_case(), samples, scheduler="inline")


def test_a_second_study_into_a_held_folder_exits_2_naming_the_holder(cli, tmp_path):
    import subprocess

    folder = tmp_path / "o"
    script = ("import sys, time\nfrom granucol.io import hold_folder\n"
              "with hold_folder(sys.argv[1]):\n    print('held', flush=True)\n"
              "    time.sleep(60)\n")
    holder = subprocess.Popen([sys.executable, "-c", script, str(folder)],
                              stdout=subprocess.PIPE, text=True)
    try:
        assert holder.stdout.readline().strip() == "held"
        code, out, err = cli("study", "sweep", "--vary", "column.length=75mm", "--scheduler",
                             "inline", "--out", str(folder), "--json")
    finally:
        holder.kill()
        holder.wait()
    assert code == 2 and out == "" and "in use by another granucol run" in err
    assert f"pid {holder.pid}" in err and err.startswith("error: --out:")
    assert not list(folder.glob("*.nc")) and not (folder / "samples-sweep-janssen").exists()


def test_study_json_says_where_the_samples_ran(cli, tmp_path):
    import json

    code, out, err = cli("study", "sweep", "--vary", "column.length=75mm,150mm",
                         "--out", str(tmp_path), "--json")
    assert code == 0, err
    assert json.loads(out)["executor"] == "inline"  # two Janssen samples: not worth a cluster
    code, out, err = cli("study", "sweep", "--vary", "column.length=75mm,150mm",
                         "--out", str(tmp_path))
    assert "executor: inline" in out


def test_importing_the_cli_imports_no_heavy_package():
    import subprocess
    import sys

    code = ("import sys, granucol.cli; heavy = [m for m in ('scipy.stats', 'xarray', "
            "'matplotlib', 'distributed', 'SALib') if m in sys.modules]; print(heavy)")
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True,
                         check=True).stdout.strip()
    assert out == "[]"


def _fake_fem(case):
    # the mobilization stress of a weightless column, with FEM-like diagnostics
    K = case.material.nu / (1 - case.material.nu)
    sigma = janssen.mobilization_stress(case.loading.support, 0.0, K, case.wall.mu,
                                        case.column.radius, case.column.length)
    return {"sigma_load": sigma, "force": sigma * math.pi * case.column.radius**2,
            "force_balance_error": 1e-12, "newton_iterations": 17.0}


def test_study_units_dimensionless_diagnostics_and_csv_headers(cli, tmp_path, monkeypatch):
    import json

    import xarray as xr

    monkeypatch.setitem(studies.METHODS, "fem", _fake_fem)
    code, out, err = cli("study", "sweep", "--method", "fem", "--vary",
                         "column.length=75mm,150mm", "--vary", "loading.support=6kPa",
                         "--scheduler", "inline", "--out", str(tmp_path), "--json")
    assert code == 0, err
    data = json.loads(out)
    with xr.open_dataset(data["dataset"], engine="h5netcdf") as ds:
        units = {name: ds[name].attrs.get("units") for name in
                 ("sigma_load", "force", "force_balance_error", "newton_iterations",
                  "column.length", "loading.support")}
        force, sigma = ds["force"].values, ds["sigma_load"].values
    assert units == {"sigma_load": "MPa", "force": "N", "force_balance_error": "1",
                     "newton_iterations": "1", "column.length": "mm", "loading.support": "MPa"}
    np.testing.assert_allclose(force, sigma * math.pi * 37.5**2, rtol=1e-12)  # N = MPa mm^2
    rows = _read_csv(data["csv"])
    assert list(rows[0]) == ["sample", "seed", "column_length_mm", "loading_support_MPa",
                             "sigma_load_MPa", "force_N", "force_balance_error",
                             "newton_iterations", "ok", "error"]
    assert [float(r["column_length_mm"]) for r in rows] == [75.0, 150.0]


def test_fresh_recomputes_instead_of_reusing_the_store(tmp_path):
    import json

    case = load_case()
    samples = studies.sweep_samples({"column.length": [75.0, 150.0]})
    first = studies.run_study("sweep", "janssen", case, samples, store=tmp_path,
                              scheduler="inline")
    for path in tmp_path.glob("*.json"):  # a stored result that is not what the law gives
        record = json.loads(path.read_text())
        record["result"]["outputs"]["force"] = 1.0
        path.write_text(json.dumps(record))
    resumed = studies.run_study("sweep", "janssen", case, samples, store=tmp_path,
                                scheduler="inline")
    assert list(resumed.column("force")) == [1.0, 1.0]  # a resume trusts the store
    fresh = studies.run_study("sweep", "janssen", case, samples, store=tmp_path,
                              scheduler="inline", fresh=True)
    np.testing.assert_array_equal(fresh.column("force"), first.column("force"))
    again = studies.run_study("sweep", "janssen", case, samples, store=tmp_path,
                              scheduler="inline")  # --fresh overwrote the store
    np.testing.assert_array_equal(again.column("force"), first.column("force"))


def test_store_key_includes_the_granucol_version(monkeypatch):
    import granucol

    base = load_case().model_dump()
    sample = studies.sweep_samples({"column.length": [75.0]})[0]
    key = sample.key("janssen", base)
    assert sample.key("janssen", base) == key  # stable
    monkeypatch.setattr(granucol, "__version__", "999.0")
    assert sample.key("janssen", base) != key


@pytest.mark.parametrize("garbage", [
    '{"method": "janssen", "result": {"ok": tr',  # truncated by a crash
    "[]",
    '{"result": 5}',
    '{"method": "janssen", "overrides": {"column.length": 75.0}, "seed": 0, '
    '"result": {"ok": true}}',
    b"\xff\xfe\x00garbage",
    "OTHER",  # a well-formed record of another sample under this key
])
def test_damaged_store_record_is_recomputed_with_a_warning(cli, tmp_path, garbage):
    import json

    args = ("study", "sweep", "--vary", "column.length=75mm,150mm", "--scheduler", "inline",
            "--out", str(tmp_path), "--json")
    code, out, err = cli(*args)
    assert code == 0, err
    expected = json.loads(out)["results"]
    records = sorted((tmp_path / "samples-sweep-janssen").glob("*.json"))
    target, other = records
    if garbage == "OTHER":
        target.write_text(other.read_text())
    elif isinstance(garbage, bytes):
        target.write_bytes(garbage)
    else:
        target.write_text(garbage)
    code, out, err = cli(*args)
    assert code == 0, err
    assert "warning" in err and "damaged" in err and "recomputed" in err
    assert json.loads(out)["results"] == expected  # the numbers of the law, not the garbage
    code, out, err = cli(*args)
    assert code == 0 and "warning" not in err  # the record was rewritten


def test_sobol_with_failed_samples_names_the_first_reason(cli, tmp_path, monkeypatch):
    from granucol.errors import ConvergenceError

    def flaky(case):
        if case.wall.mu > 0.42:
            raise ConvergenceError("residual 1e-3 after 30 iterations")
        return _fake_fem(case)

    monkeypatch.setitem(studies.METHODS, "flaky", flaky)
    code, out, err = cli("study", "sobol", "--method", "flaky", "--samples", "16",
                         "--scheduler", "inline", "--out", str(tmp_path / "o"), "--json")
    assert code == 2 and out == "" and len(err.strip().splitlines()) == 1
    assert "Sobol' samples failed" in err and "residual 1e-3" in err and "wall.mu = 0.4" in err


def test_fem_sweep_over_a_load_history_records_held_and_the_locked_in_force(cli, tmp_path):
    """A column that falls out is a physical answer (ok, held = 0, sigma_load = 0), not a
    failed sample; the wall normal force locked in by the release is the same whatever the
    far end does afterwards, close to Janssen's slice model of the release, and NaN without
    a history."""
    import json

    import xarray as xr

    from granucol.mobilization.history import janssen_history

    sets = {"material.model": "elastic", "mesh.nr": "6", "mesh.nz": "12",
            "history.release": "0.5"}
    args = ["study", "sweep", "--method", "fem", "--vary", "history.bottom=support,free",
            "--vary", "history.preload=0,0.05MPa", "--scheduler", "inline",
            "--out", str(tmp_path), "--json"]
    for key, value in sets.items():
        args += ["--set", f"{key}={value}"]
    code, out, err = cli(*args)
    assert code == 0, err
    data = json.loads(out)
    rows = {(r["history.bottom"], r["history.preload"]): r for r in data["results"]}
    assert all(r["ok"] for r in rows.values())  # not held is an answer, not a failure
    no_history, support = rows[("support", 0.0)], rows[("support", 0.05)]
    unloaded, fallen = rows[("free", 0.0)], rows[("free", 0.05)]
    assert no_history["held"] == 1 and no_history["locked_in_wall_normal_force"] is None  # NaN
    assert support["held"] == 1 and support["sigma_load"] > 0
    # nothing preloaded, weightless, free bottom: held by nothing, it slides at zero force,
    # which is not "held"
    assert unloaded["held"] == 0 and unloaded["sigma_load"] == 0
    assert unloaded["locked_in_wall_normal_force"] == pytest.approx(0.0, abs=1e-9)
    # half the preload left on top and no bottom: the column lets go (sigma_load = 0)
    assert fallen["held"] == 0 and fallen["sigma_load"] == 0 and fallen["force"] == 0
    locked = fallen["locked_in_wall_normal_force"]
    assert locked > 0 and support["locked_in_wall_normal_force"] == pytest.approx(locked,
                                                                                   rel=1e-9)
    case = load_case().with_overrides({**sets, "history.preload": 0.05})
    assert locked == pytest.approx(janssen_history(case).locked_in_wall_normal_force, rel=0.1)
    with xr.open_dataset(data["dataset"], engine="h5netcdf") as ds:
        assert ds["held"].attrs["units"] == "1"
        assert ds["locked_in_wall_normal_force"].attrs["units"] == "N"
    header = _read_csv(data["csv"])[0]
    assert "held" in header and "locked_in_wall_normal_force_N" in header
