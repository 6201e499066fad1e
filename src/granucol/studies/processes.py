"""This process and forked worker processes from one queue, without Dask: the default
(``auto``) on Linux, where processes can be forked, and ``--scheduler processes``.

The first sample runs here and is timed; it also loads the method's
compiled kernels, which the workers then inherit. When the work left per process exceeds
:data:`STARTUP_S` (what forking the workers costs), ``workers - 1`` processes are forked from
this one (a :class:`concurrent.futures.ProcessPoolExecutor` with the ``fork`` start method):
they need no import and no warm-up, and each holds one sample at a time while this process
computes the others from the same queue. Results are recorded here, as they come, so a
store and a progress bar behave as inline.

Why not Dask here: Dask's import in this process (0.51 s of Python, which takes the GIL from
the sample computed meanwhile) and a worker's start cost a LocalCluster 0.9 s of a 2.7 s
study of short samples (docs/studies.md). The LocalCluster (:mod:`granucol.studies.executors`)
remains where fork is not available and with ``--scheduler distributed``.
"""

from __future__ import annotations

import collections
import contextlib
import ctypes
import multiprocessing
import queue
import signal
import sys
import threading
from collections.abc import Sequence
from concurrent.futures import FIRST_COMPLETED, Future, ProcessPoolExecutor, wait
from concurrent.futures.process import BrokenProcessPool

from granucol.errors import InputError
from granucol.studies.executors import (
    Evaluate,
    Ran,
    Record,
    decide,
    default_workers,
    fork_available,
    run_inline,
    time_first,
    too_few,
)

#: what forking the workers costs, in seconds of one process, with a margin (measured: a
#: pool of one forked worker, its first trivial result and its shutdown, 7-12 ms after
#: granucol and a FEM sample are loaded, on 2 shared cores)
STARTUP_S = 0.1

#: in a worker: the study's evaluate, handed over at the fork (a closure cannot be pickled;
#: the workers get only the sample's index)
_EVALUATE: Evaluate | None = None


def available() -> bool:
    return fork_available()


def _install(evaluate: Evaluate) -> None:
    """A worker's start: its evaluate, and its end when this process dies (a forked worker
    would otherwise wait on its inherited pipes for ever)."""
    global _EVALUATE
    _EVALUATE = evaluate
    # a progress bar shown here redirects these through itself: a worker's warning would
    # redraw the bar as it was at the fork
    sys.stdout, sys.stderr = sys.__stdout__, sys.__stderr__
    with contextlib.suppress(OSError, AttributeError):
        ctypes.CDLL(None, use_errno=True).prctl(1, int(signal.SIGTERM))  # PR_SET_PDEATHSIG


def _evaluate_forked(i: int):
    assert _EVALUATE is not None, "a worker started outside run_processes"
    return _EVALUATE(i)


def run_processes(todo: Sequence[int], evaluate: Evaluate, record: Record,
                  workers: int | None, long_samples: bool = False) -> Ran:
    """The first sample here; the rest here and on ``workers - 1`` forked processes (no more
    than there are samples left), or inline where forking does not pay
    (:func:`granucol.studies.executors.decide`). ``long_samples`` (a method whose every
    sample takes seconds or more): every sample shared out at once, none timed alone."""
    check_available()
    n = workers or default_workers()
    if (few := too_few(n, todo)) is not None:
        return run_inline(todo, evaluate, record, few)
    if long_samples:
        rest = collections.deque(todo)
        reason = "the method's samples are long: shared out at once"
    else:
        first_s, timed = time_first(todo, evaluate, record)
        rest = collections.deque(todo[timed:])
        parallel, reason = decide(first_s, len(rest), n, STARTUP_S,
                                  "forking the workers takes",
                                  ("forked process", "forked processes"))
        if not parallel:
            return run_inline(list(rest), evaluate, record, reason)
    left = len(rest)
    here = _share(rest, evaluate, record, min(n - 1, left))
    return Ran("processes", f"{reason}; {here} computed here, {left - here} on the workers")


def check_available(field: str = "scheduler") -> None:
    if not available():
        raise InputError("'processes' needs Linux (the fork start method); use the default, "
                         "'distributed' or a Dask scheduler address", field=field)


def _share(rest: collections.deque, evaluate: Evaluate, record: Record, forks: int) -> int:
    """Compute ``rest`` here and on ``forks`` forked processes; the count computed here.

    A feeder thread hands a worker its next sample the moment it returns one (it waits
    without the GIL), so no worker idles while this process computes; results are recorded
    in this thread only. On any error (a worker's exception, a killed worker, one here,
    Ctrl-C) nothing more is handed out, the queued samples are cancelled, and the error
    ends the study once the feeder has stopped.
    """
    lock = threading.Lock()
    finished: queue.Queue[tuple[int, Future]] = queue.Queue()

    def take() -> int | None:
        with lock:
            return rest.popleft() if rest else None

    def feed(pool: ProcessPoolExecutor, running: dict[Future, int]) -> None:
        while True:
            try:
                while len(running) < forks and (i := take()) is not None:
                    running[pool.submit(_evaluate_forked, i)] = i
            except (RuntimeError, BrokenProcessPool):  # shut down after an error
                pass
            if not running:
                return
            done, _ = wait(list(running), return_when=FIRST_COMPLETED)
            for future in done:
                finished.put((running.pop(future), future))

    here = 0
    with ProcessPoolExecutor(max_workers=forks, mp_context=multiprocessing.get_context("fork"),
                             initializer=_install, initargs=(evaluate,)) as pool:
        # the workers are forked at this first submit, in this thread, before the feeder
        running = {pool.submit(_evaluate_forked, i): i for i in [take()] if i is not None}
        feeder = threading.Thread(target=feed, args=(pool, running), daemon=True,
                                  name="granucol-process-feeder")
        feeder.start()
        try:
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
        except BaseException:
            with lock:  # nothing more is handed out
                rest.clear()
            pool.shutdown(wait=True, cancel_futures=True)  # the running samples end first
            feeder.join()
            raise
    return here
