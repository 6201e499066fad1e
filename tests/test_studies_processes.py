"""``--scheduler processes``: this process and forked processes from one queue, no Dask."""

import json
import multiprocessing
import os
import threading
from concurrent.futures.process import BrokenProcessPool

import numpy as np
import pytest

from granucol import studies
from granucol.cases import load_case
from granucol.errors import InputError
from granucol.studies import processes
from granucol.studies import running as study_running

pytestmark = pytest.mark.skipif(not processes.available(), reason="needs fork (Linux)")


def _tiny_fem():
    case = load_case().with_overrides({"material.model": "elastic", "mesh.nr": 4,
                                       "mesh.nz": 8})
    samples = studies.sweep_samples({"column.length": [60.0, 90.0, 120.0, 150.0, 180.0,
                                                       210.0]})
    return case, samples


def _with_pids(monkeypatch):
    """evaluate_sample that also reports the process that computed the sample."""
    original = study_running.evaluate_sample

    def evaluate(*args):
        result = original(*args)
        result["outputs"]["pid"] = float(os.getpid())
        return result

    monkeypatch.setattr(study_running, "evaluate_sample", evaluate)


def _no_workers_left():
    assert multiprocessing.active_children() == []
    assert processes._EVALUATE is None  # the parent never holds a study's evaluate
    assert not [t for t in threading.enumerate() if t.name == "granucol-process-feeder"]


@pytest.mark.parametrize("workers", [2, 3])
def test_forked_processes_give_the_numbers_of_an_inline_run(monkeypatch, tmp_path, workers,
                                                            share_every_sample):
    _with_pids(monkeypatch)
    case, samples = _tiny_fem()
    progress = []
    forked = studies.run_study("sweep", "fem", case, samples, workers=workers, store=tmp_path,
                               scheduler="processes",
                               on_progress=lambda done, total: progress.append(done))
    _no_workers_left()
    inline = studies.run_study("sweep", "fem", case, samples, scheduler="inline")
    assert forked.executor == "processes"
    assert f"{workers - 1} forked process" in forked.executor_reason
    here, there = (int(forked.executor_reason.split("; ")[1].split()[0]),
                   int(forked.executor_reason.split(", ")[-1].split()[0]))
    assert here + there == len(samples) - 1
    pids = set(forked.column("pid"))
    assert float(os.getpid()) in pids and len(pids) >= 2  # here and in a forked worker
    assert all(o["ok"] for o in forked.outputs)
    for name in ("force", "sigma_load", "newton_iterations", "force_balance_error"):
        np.testing.assert_array_equal(forked.column(name), inline.column(name))
    assert progress == list(range(len(samples) + 1))  # every sample recorded, in this process
    # a longer column holds more by wall friction: the force grows with the length
    assert np.all(np.diff(inline.column("force")) > 0)
    # every sample was stored by this process: a resume computes nothing
    resumed = studies.run_study("sweep", "fem", case, samples, workers=2, store=tmp_path,
                                scheduler="processes")
    assert "stored" in resumed.executor_reason
    np.testing.assert_array_equal(resumed.column("force"), inline.column("force"))


def test_cheap_samples_are_not_worth_a_fork_and_the_reason_says_so(monkeypatch):
    case = load_case()
    samples = studies.sweep_samples({"column.length": [75.0, 150.0, 225.0, 300.0]})
    result = studies.run_study("sweep", "janssen", case, samples, workers=2,
                               executor="processes")
    assert result.executor == "inline"  # sub-millisecond samples: not worth handing over
    assert "shorter than the ~0.005 s that handing a sample" in result.executor_reason

    def ten_ms(case):
        import time

        time.sleep(0.01)
        return studies.METHODS["janssen"](case)

    monkeypatch.setitem(studies.METHODS, "ten-ms", ten_ms)
    few = studies.run_study("sweep", "ten-ms", case, samples, workers=2, executor="processes")
    # long enough to hand over, but the 2 x 10 ms left after the two timed ones do not
    # repay a fork
    assert few.executor == "inline"
    assert "less than the ~0.1 s forking the workers takes" in few.executor_reason
    one = studies.run_study("sweep", "janssen", case, samples, workers=1,
                            executor="processes")
    assert one.executor == "inline" and one.executor_reason == "1 worker: inline"


def _fails_with(monkeypatch, defect, error, match=None):
    """A tiny FEM study on 2 processes whose evaluate_sample runs ``defect(is_worker)``
    first ends with ``error`` and leaves no worker, feeder or evaluate behind."""
    case, samples = _tiny_fem()
    parent, original = os.getpid(), study_running.evaluate_sample

    def evaluate(*args):
        defect(os.getpid() != parent)
        return original(*args)

    monkeypatch.setattr(study_running, "evaluate_sample", evaluate)
    with pytest.raises(error, match=match):
        studies.run_study("sweep", "fem", case, samples, workers=2, scheduler="processes")
    _no_workers_left()


def test_a_defect_on_a_forked_worker_ends_the_study(monkeypatch, share_every_sample):
    def defect(is_worker):
        if is_worker:
            raise TypeError("a coding error in a worker")

    _fails_with(monkeypatch, defect, TypeError, "coding error in a worker")


def test_a_defect_here_ends_the_study_and_leaves_nothing(monkeypatch, share_every_sample):
    calls = []

    def defect(is_worker):
        if not is_worker:
            calls.append(1)
            if len(calls) == 2:  # the first sample passes: the workers are forked
                raise TypeError("a coding error here")

    _fails_with(monkeypatch, defect, TypeError, "coding error here")


def test_a_killed_worker_ends_the_study_and_leaves_nothing(monkeypatch, share_every_sample):
    def defect(is_worker):
        if is_worker:
            os._exit(3)  # as the kernel's OOM killer would end it

    _fails_with(monkeypatch, defect, BrokenProcessPool)


@pytest.mark.parametrize(("options", "field"), [
    ({"executor": "processes", "scheduler": "tcp://127.0.0.1:8786"}, "executor"),
    ({"executor": "dask", "scheduler": "processes"}, "scheduler"),
    ({"executor": "inline", "scheduler": "processes"}, "scheduler"),
])
def test_processes_with_another_executor_or_an_address_is_refused(options, field):
    case, samples = _tiny_fem()
    with pytest.raises(InputError) as error:
        studies.run_study("sweep", "fem", case, samples, **options)
    assert error.value.field == field


def test_without_fork_processes_is_refused_before_anything_runs(monkeypatch, cli, tmp_path):
    monkeypatch.setattr(processes, "available", lambda: False)
    code, out, err = cli("study", "sweep", "--vary", "loading.support=0.002,0.010",
                         "--scheduler", "processes", "--out", str(tmp_path), "--json")
    assert code == 2 and out == ""
    assert err.strip().count("\n") == 0 and "--scheduler" in err and "Linux" in err


def test_study_cli_with_forked_processes(cli, tmp_path):
    code, out, err = cli("study", "sweep", "--vary", "loading.support=0.002,0.006,0.010",
                         "--scheduler", "processes", "--workers", "2", "--out",
                         str(tmp_path), "--json")
    assert code == 0, err
    data = json.loads(out)
    # three Janssen samples are too short to hand over: inline, and the JSON says why
    assert data["executor"] == "inline" and "handing a sample" in data["executor_reason"]
    forces = [r["sigma_load"] for r in data["results"]]
    assert forces == pytest.approx([0.2 * forces[2], 0.6 * forces[2], forces[2]], rel=1e-12)


def test_the_default_is_the_forked_processes_and_a_localcluster_where_fork_is_missing(
        monkeypatch, share_every_sample):
    """``auto`` with no scheduler: forked processes where fork is available; without fork
    (macOS, Windows) the Dask LocalCluster, as ``--scheduler distributed`` everywhere."""
    from granucol.studies import executors

    case, samples = _tiny_fem()
    _with_pids(monkeypatch)
    default = studies.run_study("sweep", "fem", case, samples, workers=2)
    _no_workers_left()
    assert default.executor == "processes" and "1 forked process" in default.executor_reason
    assert len(set(default.column("pid"))) == 2  # this process and one fork computed samples
    chosen = []
    monkeypatch.setattr(executors, "run_auto",
                        lambda *args, **kw: chosen.append(kw) or executors.Ran("dask", "x"))
    studies.run_study("sweep", "fem", case, samples, workers=2, scheduler="distributed")
    monkeypatch.setattr(processes, "available", lambda: False)
    no_fork = studies.run_study("sweep", "fem", case, samples, workers=2)
    assert len(chosen) == 2 and no_fork.executor == "dask"


@pytest.mark.parametrize("executor", ["inline", "dask", "processes"])
def test_distributed_takes_no_other_executor(executor):
    case, samples = _tiny_fem()
    with pytest.raises(InputError) as error:
        studies.run_study("sweep", "fem", case, samples, scheduler="distributed",
                          executor=executor)
    assert error.value.field == "executor"


def test_a_study_progress_bar_runs_no_thread_that_could_hold_a_lock_at_a_fork(monkeypatch):
    """rich's refresh thread writes to stderr under its locks; forked at that moment, a
    worker would keep them held for good. A study's bar is redrawn at its updates instead."""
    import sys

    from granucol.cli.common import progress

    monkeypatch.setattr(sys.stderr, "isatty", lambda: True, raising=False)
    before = set(threading.enumerate())
    with progress(disable=False, forks=True) as bar:
        task = bar.add_task("study", total=2)
        bar.update(task, completed=1, refresh=True)
        assert set(threading.enumerate()) == before
    with progress(disable=False) as bar:  # an FEM run's bar keeps refreshing on its own
        assert len(set(threading.enumerate()) - before) == 1


@pytest.mark.parametrize("word", ["distributd", "Distributed", "dask"])
def test_a_mistyped_scheduler_word_is_refused_not_taken_for_an_address(cli, tmp_path, word):
    case, samples = _tiny_fem()
    with pytest.raises(InputError) as error:
        studies.run_study("sweep", "fem", case, samples, scheduler=word)
    assert error.value.field == "scheduler" and "tcp://host:8786" in error.value.message
    code, out, err = cli("study", "sweep", "--vary", "loading.support=0.002,0.010",
                         "--scheduler", word, "--out", str(tmp_path / "o"), "--json")
    assert code == 2 and out == "" and err.strip().count("\n") == 0
    assert "--scheduler" in err and not (tmp_path / "o").exists()


def test_an_address_takes_no_local_executor():
    case, samples = _tiny_fem()
    for executor in ("inline", "processes"):
        with pytest.raises(InputError) as error:
            studies.run_study("sweep", "fem", case, samples, scheduler="tcp://127.0.0.1:1",
                              executor=executor)
        assert error.value.field == "executor"


_FORK_THREADS: list[set[threading.Thread]] | None = None


def _threads_at_fork() -> None:
    if _FORK_THREADS is not None:
        _FORK_THREADS.append(set(threading.enumerate()))


os.register_at_fork(before=_threads_at_fork)


def test_a_study_command_forks_with_no_other_thread_and_workers_write_past_the_bar(
        monkeypatch, cli, tmp_path, share_every_sample):
    """Under a terminal (the bar shown), the study command starts no thread before it forks
    its worker (in a fresh ``granucol`` process the forking thread is then the only one;
    here earlier tests may have left idle ones); the worker writes to the real stderr, not
    through the bar it inherited."""
    import sys

    global _FORK_THREADS
    original = study_running.evaluate_sample

    def evaluate(*args):
        result = original(*args)
        result["outputs"]["force_balance_error"] = float(sys.stderr is sys.__stderr__)
        result["outputs"]["newton_iterations"] = float(os.getpid())
        return result

    monkeypatch.setattr(study_running, "evaluate_sample", evaluate)
    monkeypatch.setattr(sys.stderr, "isatty", lambda: True, raising=False)
    before = set(threading.enumerate())
    _FORK_THREADS = []
    try:
        code, out, err = cli("study", "sweep", "--method", "fem", "--set",
                             "material.model=elastic", "--set", "mesh.nr=4", "--set",
                             "mesh.nz=8", "--vary", "column.length=60,90,120,150,180",
                             "--workers", "2", "--out", str(tmp_path))
        forks = list(_FORK_THREADS)
    finally:
        _FORK_THREADS = None
    assert code == 0, err
    assert "executor: processes" in out and "5/5" in err  # the bar was drawn, to the end
    assert forks and all(at_fork <= before for at_fork in forks), [
        sorted(t.name for t in at_fork - before) for at_fork in forks]
    import csv

    with open(tmp_path / "study_sweep_fem.csv", encoding="utf-8") as handle:
        rows = list(csv.DictReader(handle))
    by_worker = {float(r["newton_iterations"]) != os.getpid(): float(r["force_balance_error"])
                 for r in rows}
    assert by_worker == {True: 1.0, False: 0.0}  # a worker writes to the real stderr


def test_a_study_bar_counts_every_sample_but_redraws_at_most_every_tenth_of_a_second():
    from granucol.cli.common import REDRAW_S, study_progress

    class Bar:
        def __init__(self):
            self.calls = []

        def update(self, task, completed, refresh):
            self.calls.append((completed, refresh))

    import time

    bar = Bar()
    on_progress = study_progress(bar, task=0)
    start = time.monotonic()
    for done in range(5001):  # thousands of sub-millisecond samples
        on_progress(done, 5000)
    elapsed = time.monotonic() - start
    assert [c for c, _ in bar.calls] == list(range(5001))  # the count is always right
    redraws = [c for c, refresh in bar.calls if refresh]
    assert redraws[0] == 0 and redraws[-1] == 5000  # drawn at once and at the end
    assert len(redraws) <= 2 + elapsed / REDRAW_S  # one per interval, not one per sample


def test_long_samples_are_shared_out_at_once_none_timed_alone():
    """A method whose samples are long (a DEM run): the first sample is not computed alone
    to time it; both processes start at once, each sample is computed once."""
    import time

    stamps: dict[int, tuple[float, float, int]] = {}
    ran = []

    def evaluate(i: int) -> dict:
        start = time.monotonic()
        time.sleep(0.3)
        return {"ok": True, "outputs": {"start": start, "end": time.monotonic(),
                                        "pid": float(os.getpid())}}

    def record(i: int, result: dict) -> None:
        o = result["outputs"]
        stamps[i] = (o["start"], o["end"], int(o["pid"]))
        ran.append(i)

    out = processes.run_processes([0, 1], evaluate, record, workers=2, long_samples=True)
    _no_workers_left()
    assert sorted(ran) == [0, 1]
    assert "long" in out.reason and out.executor == "processes"
    (s0, e0, p0), (s1, e1, p1) = stamps[0], stamps[1]
    assert p0 != p1  # one here, one on the forked process
    assert max(s0, s1) < min(e0, e1)  # both ran at the same time


def test_the_dem_method_declares_long_samples():
    from granucol.studies.methods import METHODS

    assert METHODS["dem"].long_samples
    assert not METHODS["janssen"].long_samples
