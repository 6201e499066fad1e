"""This process and forked worker processes from one queue, without Dask (``--scheduler
processes``; Linux, where processes can be forked).

The first sample runs here and is timed, as with ``auto``; it also loads the method's
compiled kernels, which the workers then inherit. When the work left per process exceeds
:data:`STARTUP_S` (what forking the workers costs), ``workers - 1`` processes are forked from
this one (a :class:`concurrent.futures.ProcessPoolExecutor` with the ``fork`` start method):
they need no import and no warm-up, and each holds one sample at a time while this process
computes the others from the same queue. Results are recorded here, as they come, so a
store and a progress bar behave as inline.

Why beside Dask: Dask's import in this process (about 0.5 s of Python, which takes the GIL
from the sample computed meanwhile) and a worker's start cost about 0.9 s, which short
samples do not repay (docs/studies.md). The default stays the Dask LocalCluster.
"""

from __future__ import annotations

import collections
import contextlib
import multiprocessing
import queue
import threading
import time
from collections.abc import Sequence
from concurrent.futures import FIRST_COMPLETED, Future, ProcessPoolExecutor, wait

from granucol.errors import InputError
from granucol.studies.executors import Evaluate, Ran, Record, decide, default_workers, run_inline

#: what forking the workers costs, in seconds of one process, with a margin (measured: a
#: pool of one forked worker, its first trivial result and its shutdown, 7-12 ms after
#: granucol and a FEM sample are loaded, on 2 shared cores)
STARTUP_S = 0.1

#: the study's evaluate while its workers run: set before they are forked, so that they
#: inherit it (a closure cannot be pickled; the workers get only the sample's index)
_EVALUATE: Evaluate | None = None


def available() -> bool:
    return "fork" in multiprocessing.get_all_start_methods()


def _evaluate_forked(i: int):
    assert _EVALUATE is not None, "a worker forked outside run_processes"
    return _EVALUATE(i)


def run_processes(todo: Sequence[int], evaluate: Evaluate, record: Record,
                  workers: int | None) -> Ran:
    """The first sample here; the rest here and on ``workers - 1`` forked processes, or
    inline where forking does not pay (:func:`granucol.studies.executors.decide`)."""
    if not available():
        raise InputError("'processes' needs the fork start method (Linux); use the default "
                         "or an address", field="scheduler")
    n = workers or default_workers()
    if n < 2 or len(todo) < 2:
        return run_inline(todo, evaluate, record, "1 worker: inline" if n < 2 else
                          f"{len(todo)} sample{'s' if len(todo) != 1 else ''} to compute: "
                          "inline")
    start = time.perf_counter()
    record(todo[0], evaluate(todo[0]))
    rest = collections.deque(todo[1:])
    parallel, reason = decide(time.perf_counter() - start, len(rest), n, STARTUP_S,
                              "forking the workers takes",
                              ("forked process", "forked processes"))
    if not parallel:
        return run_inline(list(rest), evaluate, record, reason)
    here = _share(rest, evaluate, record, n - 1)
    return Ran("processes", f"{reason}; {here} computed here, {len(todo) - 1 - here} on the "
                            "workers")


def _share(rest: collections.deque, evaluate: Evaluate, record: Record, forks: int) -> int:
    """Compute ``rest`` here and on ``forks`` forked processes; the count computed here.

    A feeder thread hands a worker its next sample the moment it returns one (it waits
    without the GIL), so no worker idles while this process computes; results are recorded
    in this thread only.
    """
    global _EVALUATE
    _EVALUATE = evaluate
    lock = threading.Lock()
    finished: queue.Queue[tuple[int, Future]] = queue.Queue()

    def take() -> int | None:
        with lock:
            return rest.popleft() if rest else None

    def feed(pool: ProcessPoolExecutor, running: dict[Future, int]) -> None:
        while True:
            while len(running) < forks and (i := take()) is not None:
                running[pool.submit(_evaluate_forked, i)] = i
            if not running:
                return
            done, _ = wait(list(running), return_when=FIRST_COMPLETED)
            for future in done:
                finished.put((running.pop(future), future))

    here = 0
    try:
        with ProcessPoolExecutor(max_workers=forks,
                                 mp_context=multiprocessing.get_context("fork")) as pool:
            # the workers are forked at the first submit, in this thread, before any other
            # thread of this function runs
            running = {pool.submit(_evaluate_forked, i): i
                       for i in [take()] if i is not None}
            feeder = threading.Thread(target=feed, args=(pool, running), daemon=True,
                                      name="granucol-process-feeder")
            feeder.start()
            while True:
                while not finished.empty():
                    i, future = finished.get()
                    record(i, future.result())
                i = take()
                if i is not None:
                    record(i, evaluate(i))
                    here += 1
                elif feeder.is_alive() or not finished.empty():
                    with contextlib.suppress(queue.Empty):
                        i, future = finished.get(timeout=0.05)
                        record(i, future.result())
                else:
                    break
    finally:
        with lock:  # after an error nothing more is handed out
            rest.clear()
        _EVALUATE = None
    return here
