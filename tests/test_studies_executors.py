"""Where a study's samples run: the rule that picks the executor, the queue this process
shares with Dask workers, and the same numbers whichever executor computes them."""

import concurrent.futures
import contextlib
import sys
import threading

import numpy as np
import pytest

from granucol import studies
from granucol.cases import load_case
from granucol.studies import executors


def test_a_cluster_pays_only_when_the_work_per_process_exceeds_its_start_up():
    start = executors.STARTUP_S
    # 15 samples of 1 s on 2 processes: 7.5 s each, far above the start-up
    parallel, reason = executors.decide(1.0, 15, 2)
    assert parallel and "7.5 s per process on 2" in reason and "1 Dask worker" in reason
    # the same work on 4 processes: 3 workers beside this one
    assert "3 Dask workers" in executors.decide(1.0, 15, 4)[1]
    # 10 ms per sample, 15 of them: inline, and the reason says what was compared
    parallel, reason = executors.decide(1e-2, 15, 2)
    assert not parallel and "less than" in reason and reason.endswith("inline")
    # the boundary: the work per process equal to the start-up pays, a little less does not
    assert executors.decide(start, 2, 2)[0]
    assert not executors.decide(0.99 * start, 2, 2)[0]
    assert not executors.decide(100.0, 15, 1)[0]  # one worker: nothing to share
    assert not executors.decide(100.0, 0, 2)[0]  # nothing left
    assert executors.INLINE_BELOW_S == pytest.approx(2 * start)  # the 2-process rule


def test_cheap_samples_stay_inline_and_the_result_and_note_say_why(tmp_path):
    case = load_case()
    samples = studies.sweep_samples({"column.length": [75.0, 150.0, 225.0, 300.0]})
    notes = []
    result = studies.run_study("sweep", "janssen", case, samples, workers=2, store=tmp_path,
                               on_note=notes.append)
    assert result.executor == "inline" and "shorter than" in result.executor_reason
    assert notes == [f"executor inline: {result.executor_reason}"]
    stored = studies.run_study("sweep", "janssen", case, samples, workers=2, store=tmp_path)
    assert stored.executor == "inline" and "stored" in stored.executor_reason
    forced = studies.run_study("sweep", "janssen", case, samples, executor="inline")
    assert forced.executor_reason == "inline requested"
    np.testing.assert_array_equal(stored.column("force"), forced.column("force"))


class _ThreadClient:
    """Stands in for a Dask client: the "workers" are threads (no Dask, no processes)."""

    def __init__(self, workers):
        self.pool = concurrent.futures.ThreadPoolExecutor(workers)
        self.threads = set()

    def scatter(self, data, broadcast=False):
        return data

    def submit(self, function, *args, key=None, pure=None):
        def run():
            self.threads.add(threading.get_ident())
            return function(*args)
        return self.pool.submit(run)


def _fake_cluster(clients, fail=False):
    @contextlib.contextmanager
    def dask_client(scheduler, workers):
        if fail:
            raise OSError("no sockets here")
        client = _ThreadClient(workers)
        clients.append(client)
        try:
            yield client
        finally:
            client.pool.shutdown()
    return dask_client


def _slow_fourier_bessel(case):
    import time

    time.sleep(0.02)  # long enough that this process and the "workers" all take samples
    return studies.METHODS["fourier-bessel"](case)


def test_this_process_and_the_workers_share_one_queue(monkeypatch, share_every_sample):
    clients = []
    monkeypatch.setattr(executors, "dask_client", _fake_cluster(clients))
    monkeypatch.setitem(studies.METHODS, "slow", _slow_fourier_bessel)
    case = load_case()
    samples = studies.sweep_samples({"column.length": list(np.linspace(60.0, 240.0, 12))})
    seen = []
    auto = studies.run_study("sweep", "slow", case, samples, workers=3, scheduler="distributed",
                             on_progress=lambda done, total: seen.append(done))
    assert auto.executor == "dask" and "2 Dask workers" in auto.executor_reason
    words = auto.executor_reason.rsplit("; ", 1)[1].split()  # "N computed here, M on ..."
    here, there = int(words[0]), int(words[3])
    assert here >= 1 and there >= 1 and here + there == len(samples) - 1  # the first: inline
    assert seen == list(range(len(samples) + 1))  # every sample recorded exactly once
    assert len(clients) == 1 and len(clients[0].threads) >= 1
    inline = studies.run_study("sweep", "fourier-bessel", case, samples, scheduler="inline")
    np.testing.assert_array_equal(auto.column("force"), inline.column("force"))


def test_a_cluster_that_cannot_start_leaves_the_study_inline_with_a_warning(monkeypatch,
                                                                             share_every_sample):
    monkeypatch.setattr(executors, "dask_client", _fake_cluster([], fail=True))
    case = load_case()
    samples = studies.sweep_samples({"column.length": [75.0, 150.0, 225.0]})
    warnings = []
    result = studies.run_study("sweep", "janssen", case, samples, workers=2,
                               scheduler="distributed", on_warning=warnings.append)
    assert result.executor == "inline" and "did not start" in result.executor_reason
    assert len(warnings) == 1 and "no sockets here" in warnings[0]
    inline = studies.run_study("sweep", "janssen", case, samples, scheduler="inline")
    np.testing.assert_array_equal(result.column("force"), inline.column("force"))


def test_a_defect_on_a_worker_ends_the_study(monkeypatch, share_every_sample):
    clients = []
    monkeypatch.setattr(executors, "dask_client", _fake_cluster(clients))
    calls = []

    def broken(case):  # the first sample (inline) works, a later one is a defect
        calls.append(case.column.length)
        if len(calls) > 1:
            raise RuntimeError("a defect")
        return studies.METHODS["janssen"](case)

    monkeypatch.setitem(studies.METHODS, "broken", broken)
    samples = studies.sweep_samples({"column.length": [75.0, 150.0, 225.0, 300.0]})
    with pytest.raises(RuntimeError, match="a defect"):
        studies.run_study("sweep", "broken", load_case(), samples, workers=2,
                          scheduler="distributed")


@pytest.mark.skipif(not sys.platform.startswith("linux"), reason="forked Dask workers")
def test_a_tiny_fem_study_gives_the_same_numbers_here_and_on_a_dask_worker(share_every_sample):
    case = load_case().with_overrides({"material.model": "elastic", "mesh.nr": 4,
                                       "mesh.nz": 8})
    samples = studies.sweep_samples({"column.length": [60.0, 90.0, 120.0, 150.0]})
    auto = studies.run_study("sweep", "fem", case, samples, workers=2, scheduler="distributed")
    assert auto.executor == "dask" and "1 Dask worker" in auto.executor_reason
    inline = studies.run_study("sweep", "fem", case, samples, scheduler="inline")
    assert all(o["ok"] for o in inline.outputs)
    for name in ("force", "sigma_load", "newton_iterations", "force_balance_error"):
        np.testing.assert_array_equal(auto.column(name), inline.column(name))
    # a longer column holds more by wall friction: the force grows with the length
    assert np.all(np.diff(inline.column("force")) > 0)


def test_a_cluster_started_here_keeps_its_periodic_work_off_the_samples():
    """The LocalCluster of ``dask_client`` shares this process (scheduler, client) and its
    workers' (profiler, monitors) with the samples: its settings must reach the worker
    process, which is where the statistical profiler would sample every 10 ms."""
    import dask

    def settings() -> dict:
        return {key: dask.config.get(key) for key in executors.QUIET_CLUSTER}

    def every_ms(dask_scheduler=None, dask_worker=None) -> dict:
        server = dask_scheduler or dask_worker
        return {name: pc.callback_time for name, pc in server.periodic_callbacks.items()}

    with executors.dask_client(None, 1) as client:
        on_worker = next(iter(client.run(settings).values()))
        worker_every = next(iter(client.run(every_ms).values()))
        scheduler_every = client.run_on_scheduler(every_ms)
    assert on_worker == executors.QUIET_CLUSTER
    assert worker_every["memory_monitor"] == 2000 and worker_every["monitor"] == 5000
    assert "profile" not in worker_every  # no statistical profiler on the worker
    # the scheduler runs in this process: its loop ticks and samples psutil less often
    assert scheduler_every["tick"] == 1000 and scheduler_every["monitor"] == 5000
    assert dask.config.get("distributed.worker.profile.enabled") is True  # set only there
    # Dask's own defaults are what the settings quieten (a renamed key would be a no-op)
    for key in executors.QUIET_CLUSTER:
        assert dask.config.get(key) != executors.QUIET_CLUSTER[key]


def test_samples_too_short_to_hand_over_stay_inline_however_many():
    # 100,000 samples of 1 ms: 50 s per process, yet each costs about as much to hand over
    parallel, reason = executors.decide(1e-3, 100_000, 2)
    assert not parallel and "shorter than" in reason and reason.endswith("inline")
    assert executors.decide(executors.MIN_SAMPLE_S, 100_000, 2)[0]


def test_a_short_first_sample_is_timed_again_warm():
    import time

    def timed(durations):
        recorded = []

        def evaluate(i):
            time.sleep(durations[i])
            return {"ok": True}

        seconds, count = executors.time_first(list(range(len(durations))), evaluate,
                                              lambda i, r: recorded.append(i))
        assert recorded == list(range(count))  # each computed sample recorded, in order
        return seconds, count

    # a first sample of warm-up (imports, caches), then the real cost: the shorter counts
    seconds, count = timed([0.05, 0.002, 0.002, 0.002])
    assert count == 2 and 0.002 <= seconds < 0.05
    # a first sample long enough to stand for the others is timed alone
    assert timed([1.2 * executors.WARM_CHECK_S, 0.0, 0.0])[1] == 1
    assert timed([0.0, 0.0])[1] == 1  # two samples: the second is the rest of the study


def test_a_study_of_cheap_samples_behind_a_slow_first_stays_inline(monkeypatch):
    """A first sample slowed by warm-up must not make thousands of cheap samples look worth
    sharing (measured before this rule: 5,000 Janssen samples 1.4 x slower forked)."""
    calls = []

    def warming_janssen(case):
        import time

        calls.append(1)
        if len(calls) == 1:
            time.sleep(0.03)  # 30 ms once: 2,000 samples would look like 30 s per process
        return {"sigma_load": 0.02, "force": 88.0}  # then at once, as a warm Janssen sample

    monkeypatch.setitem(studies.METHODS, "warming", warming_janssen)
    samples = studies.sweep_samples({"column.length": list(np.linspace(60.0, 240.0, 2000))})
    result = studies.run_study("sweep", "warming", load_case(), samples, workers=2)
    assert result.executor == "inline" and "shorter than" in result.executor_reason
    assert result.executor_reason.startswith("1998 samples left")  # two timed here
