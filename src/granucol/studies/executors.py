"""Where a study's samples run: inline, on Dask, or here and on Dask workers together.

:func:`run_auto` (the default where processes cannot be forked, and ``--scheduler
distributed``; on Linux the default is :mod:`granucol.studies.processes`) runs the first
sample inline and times it, importing Dask meanwhile on the idle cores when that sample
takes a while. With
``workers`` computing processes (default: the cores), :func:`decide` estimates the work
left per process; when it is below :data:`STARTUP_S`, what a cluster costs to start, the
study stays inline and says so. Otherwise a ``LocalCluster`` of ``workers - 1`` worker
processes starts and this process keeps computing: it and the workers take the remaining
samples from one queue (each worker holds one sample at a time), so ``workers`` processes
compute and the cores are not oversubscribed, and no core idles while the cluster starts.

On Linux the workers are forked from this process, which has granucol (and the method's
compiled kernels) loaded already, so a worker is ready in a fraction of a second instead
of the seconds a fresh interpreter needs to import numpy, scipy and granucol. Forking in
the middle of a computation of another thread (a BLAS call, a compilation holding a lock)
can deadlock the child, so this process computes nothing from the decision until the
workers have been forked (a fraction of a second); their start-up then overlaps the
samples computed here.
"""

from __future__ import annotations

import collections
import contextlib
import logging
import multiprocessing
import os
import queue
import sys
import threading
import time
from collections.abc import Callable, Iterator, Sequence
from dataclasses import dataclass
from typing import Any

from granucol.errors import InputError

#: what a LocalCluster costs to start, in seconds of one process (Dask's import, about
#: 0.5-0.6 s, and a forked worker's start, 0.2-0.4 s, measured on 2 shared cores)
STARTUP_S = 1.0
#: the same rule for two processes, in seconds of inline work left (kept for callers)
INLINE_BELOW_S = 2 * STARTUP_S
#: import Dask in the background once the first sample has run this long (seconds)
SPECULATIVE_IMPORT_S = 0.3
#: a first sample shorter than this may be mostly warm-up (a Janssen sample in a fresh
#: process: 29-34 ms first, 0.1-0.3 ms after): the second is timed as well, here, and the
#: shorter time counts
WARM_CHECK_S = 0.1
#: samples shorter than this stay inline whatever their number: each sample handed to
#: another process costs this one up to about 1 ms (pickling, the pipe, the threads that
#: hand samples over taking the GIL). Measured on 2 cores, with a store: 2,000 Janssen Monte
#: Carlo samples (0.5 ms each) 0.98 s inline against 1.42-1.64 s forked; 800 samples of
#: pure-Python work of 1, 2 and 5 ms gain 1.16, 1.36 and 1.55 x. 5 ms keeps the margin.
MIN_SAMPLE_S = 0.005

#: Dask settings of a LocalCluster started here. Its scheduler and client share this
#: process with the samples computed in it, and every periodic callback takes the GIL
#: from them: the worker profiler samples its stacks every 10 ms, the event loops tick
#: every 20 ms, the system and memory monitors call psutil every 0.1-0.5 s.
QUIET_CLUSTER: dict[str, Any] = {
    "distributed.worker.profile.enabled": False,
    "distributed.admin.tick.interval": "1s",
    "distributed.admin.system-monitor.interval": "5s",
    "distributed.worker.memory.monitor-interval": "2s",
}

Evaluate = Callable[[int], dict[str, Any]]  # index of a sample -> its result record
Record = Callable[[int, dict[str, Any]], None]
Submit = Callable[[Any], Callable[[int], Any]]  # client -> (index -> its future)


@dataclass(frozen=True)
class Ran:
    """Where the samples of a call ran (``"inline"``, ``"dask"`` or ``"processes"``) and why."""

    executor: str
    reason: str


def default_workers() -> int:
    return max(1, len(os.sched_getaffinity(0)) if hasattr(os, "sched_getaffinity")
               else (os.cpu_count() or 1))


def run_inline(todo: Sequence[int], evaluate: Evaluate, record: Record,
               reason: str = "inline requested") -> Ran:
    for i in todo:
        record(i, evaluate(i))
    return Ran("inline", reason)


def too_few(n: int, todo: Sequence[int]) -> str | None:
    """Why ``n`` processes cannot share ``todo`` (one process, or one sample), or None."""
    if n < 2:
        return "1 worker: inline"
    if len(todo) < 2:
        return f"{len(todo)} sample{'s' if len(todo) != 1 else ''} to compute: inline"
    return None


def decide(first_s: float, remaining: int, processes: int, startup_s: float = STARTUP_S,
           starting: str = "a cluster takes to start",
           helpers: tuple[str, str] = ("Dask worker", "Dask workers")) -> tuple[bool, str]:
    """Whether ``processes`` processes pay for a cluster, and why (a sentence).

    ``first_s``: the measured time of a sample (:func:`time_first`); ``remaining``: samples
    left. A cluster pays when a sample takes at least :data:`MIN_SAMPLE_S` (below, handing
    it to another process costs more than it saves) and the work left per process exceeds
    its start-up cost. ``starting`` and ``helpers`` (singular, plural) name the start-up
    and the other processes in the sentence.
    """
    if processes < 2:
        return False, "1 worker: inline"
    if remaining < 1:
        return False, "no sample left after the first: inline"
    per_process = first_s * remaining / processes
    head = (f"{remaining} sample{'s' if remaining != 1 else ''} left at {first_s:.2g} s each, "
            f"{per_process:.2g} s per process on {processes}")
    if first_s < MIN_SAMPLE_S:
        return False, (f"{head}: each shorter than the ~{MIN_SAMPLE_S:g} s that handing a "
                       "sample to another process costs here, inline")
    if per_process < startup_s:
        return False, f"{head}: less than the ~{startup_s:g} s {starting}, inline"
    return True, (f"{head}: more than the ~{startup_s:g} s {starting}, this process and "
                  f"{processes - 1} {helpers[processes > 2]}")


def time_first(todo: Sequence[int], evaluate: Evaluate, record: Record) -> tuple[float, int]:
    """Compute and time the first sample here, and the second too when the first took less
    than :data:`WARM_CHECK_S` (it may have been mostly warm-up); the shorter time and how
    many samples were computed."""
    start = time.perf_counter()
    record(todo[0], evaluate(todo[0]))
    seconds = time.perf_counter() - start
    if seconds >= WARM_CHECK_S or len(todo) < 3:
        return seconds, 1
    start = time.perf_counter()
    record(todo[1], evaluate(todo[1]))
    return min(seconds, time.perf_counter() - start), 2


def fork_available() -> bool:
    """Linux with the fork start method (fork is unsafe on macOS)."""
    return sys.platform.startswith("linux") and "fork" in multiprocessing.get_all_start_methods()


def _start_method() -> str | None:
    """``fork`` where it is safe and available (Linux), else Dask's default."""
    return "fork" if fork_available() else None


class _Forks:
    """Counts the forks of this process (``os.register_at_fork``), so that the main thread
    can wait, computing nothing, until a cluster's workers have been forked."""

    def __init__(self) -> None:
        self.count = 0
        self.changed = threading.Condition()
        if hasattr(os, "register_at_fork"):
            os.register_at_fork(after_in_parent=self._forked, after_in_child=self._reset)

    def _forked(self) -> None:
        with self.changed:
            self.count += 1
            self.changed.notify_all()

    def _reset(self) -> None:  # a lock another thread held at the fork stays held: renew
        self.changed = threading.Condition()

    def wait(self, since: int, n: int, done: threading.Event) -> None:
        """Until ``n`` forks after count ``since`` happened, or ``done`` is set."""
        with self.changed:
            while self.count - since < n and not done.is_set():
                self.changed.wait(0.05)


FORKS = _Forks()


@contextlib.contextmanager
def dask_client(scheduler: str | None, workers: int | None) -> Iterator[Any]:
    """A client of a new LocalCluster (``scheduler`` None) or of the scheduler at an address."""
    import dask
    from dask.distributed import Client, LocalCluster

    logging.getLogger("distributed").setLevel(logging.ERROR)
    cluster = None
    if scheduler is None:
        method = _start_method()
        config = dict(QUIET_CLUSTER)
        if method:
            config["distributed.worker.multiprocessing-method"] = method
        with dask.config.set(config):
            cluster = LocalCluster(n_workers=workers or default_workers(), threads_per_worker=1,
                                   processes=True, dashboard_address=None,
                                   silence_logs=logging.ERROR)
        client = Client(cluster, set_as_default=False)
    else:
        try:
            client = Client(scheduler, timeout="10s", set_as_default=False)
        except (OSError, TimeoutError, ValueError) as exc:
            raise InputError(f"cannot reach the Dask scheduler: {exc}", field="scheduler") \
                from None
    try:
        yield client
    finally:
        client.close()
        if cluster is not None:
            cluster.close()


def gather(futures: dict[Any, int], record: Record) -> None:
    """Record each future's result as it completes."""
    from dask.distributed import as_completed

    loop = next(iter(futures)).client.loop if futures else None
    for future in as_completed(list(futures), loop=loop):
        record(futures[future], future.result())


def run_dask(todo: Sequence[int], submit: Submit, record: Record, scheduler: str | None,
             workers: int | None) -> Ran:
    """Every sample on Dask: the scheduler at an address, or a new LocalCluster."""
    with dask_client(scheduler, workers) as client:
        one = submit(client)
        gather({one(i): i for i in todo}, record)
    where = (f"the Dask scheduler at {scheduler}" if scheduler is not None else
             f"a LocalCluster of {workers or default_workers()} workers")
    return Ran("dask", f"executor dask requested: {len(todo)} samples on {where}")


def _import_dask() -> None:
    import dask.distributed  # noqa: F401  (about half a second, on an idle core)


def run_auto(todo: Sequence[int], evaluate: Evaluate, submit: Submit, record: Record,
             workers: int | None, startup_s: float | None = None,
             on_warning: Callable[[str], None] | None = None) -> Ran:
    """The first sample inline; the rest inline when a cluster does not pay (:func:`decide`),
    else here and on ``workers - 1`` Dask workers from one queue (:class:`SharedQueue`)."""
    n = workers or default_workers()
    if (few := too_few(n, todo)) is not None:
        return run_inline(todo, evaluate, record, few)
    importer = threading.Timer(SPECULATIVE_IMPORT_S, _import_dask)
    importer.daemon = True
    importer.start()
    first_s, timed = time_first(todo, evaluate, record)
    importer.cancel()
    rest = list(todo[timed:])
    parallel, reason = decide(first_s, len(rest), n,
                              STARTUP_S if startup_s is None else startup_s)
    if not parallel:
        return run_inline(rest, evaluate, record, reason)
    shared = SharedQueue(rest, evaluate, submit, record, n - 1)
    shared.run()
    if shared.error is not None:  # no cluster on this machine: the study still ran
        if on_warning is not None:
            on_warning(f"the Dask cluster did not start ({shared.error}): ran inline")
        return Ran("inline", f"the Dask cluster did not start ({shared.error}): inline")
    return Ran("dask", f"{reason}; {shared.inline} computed here, {shared.remote} on the "
                       "workers")


class SharedQueue:
    """The remaining samples, computed by this process and ``workers`` Dask workers of a
    new LocalCluster: each takes the next sample from one queue when it is free (a worker
    holds one sample at a time). This process computes from the moment the workers have
    been forked; the cluster is started in a thread and closed when every sample is in."""

    def __init__(self, todo: Sequence[int], evaluate: Evaluate, submit: Submit,
                 record: Record, workers: int) -> None:
        self.pending = collections.deque(todo)
        self.evaluate, self.submit, self.record, self.workers = evaluate, submit, record, workers
        self.lock = threading.Lock()
        self.finished: queue.Queue[tuple[int, Any]] = queue.Queue()
        self.submitted = self.inline = self.remote = 0
        self.error: Exception | None = None
        self.started = threading.Event()
        self._one: Callable[[int], Any] | None = None
        self._stack = contextlib.ExitStack()

    def _take(self) -> int | None:
        with self.lock:
            return self.pending.popleft() if self.pending else None

    def _feed(self) -> None:
        """Hand the next pending sample to the cluster (a worker is free)."""
        with self.lock:
            if not self.pending or self._one is None:
                return
            i = self.pending.popleft()
            self.submitted += 1
            one = self._one
        try:
            future = one(i)
        except Exception:  # the client is closing: this process computes it instead
            with self.lock:
                self.submitted -= 1
                self.pending.appendleft(i)
            return
        future.add_done_callback(lambda f, i=i: self._done(i, f))

    def _done(self, i: int, future: Any) -> None:  # in Dask's callback thread
        self.finished.put((i, future))
        self._feed()

    def _start(self) -> None:  # in a thread of its own, while this process computes
        try:
            client = self._stack.enter_context(dask_client(None, self.workers))
            one = self.submit(client)
            with self.lock:
                self._one = one
            for _ in range(self.workers):
                self._feed()
        except Exception as exc:  # noqa: BLE001  (no cluster here: everything runs inline)
            self.error = exc
        finally:
            self.started.set()

    def _collect(self, timeout: float) -> bool:
        """Record one sample a worker finished; False when none came within ``timeout``."""
        try:
            i, future = self.finished.get(timeout=timeout) if timeout > 0 else \
                self.finished.get_nowait()
        except queue.Empty:
            return False
        self.record(i, future.result())
        self.remote += 1
        return True

    def run(self) -> None:
        forks = FORKS.count
        starter = threading.Thread(target=self._start, name="granucol-cluster-start",
                                   daemon=True)
        starter.start()
        if _start_method() == "fork":  # compute nothing while the workers are forked
            FORKS.wait(forks, self.workers, self.started)
        try:
            while True:
                while self._collect(0):
                    pass
                i = self._take()
                if i is not None:
                    self.record(i, self.evaluate(i))
                    self.inline += 1
                    continue
                with self.lock:
                    busy = self.submitted - self.remote
                if busy == 0:
                    break
                self._collect(0.05)
        finally:
            with self.lock:  # after an error nothing more is handed out
                self.pending.clear()
            starter.join()
            self._stack.close()
