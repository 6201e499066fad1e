"""Where a study's samples run: inline, on Dask, or inline until a Dask cluster is up.

``auto`` (the default without a scheduler address) runs the first sample inline and
times it, importing Dask meanwhile on the idle cores when that sample takes a while. When
the rest would take less than :data:`INLINE_BELOW_S` inline, the study stays inline.
Otherwise one ``LocalCluster`` is started and runs all the remaining samples of the call.
On Linux its worker processes are forked from this process, which has granucol imported
already, so a worker is ready in a fraction of a second instead of the seconds a fresh
interpreter needs to import numpy, scipy and granucol. The fork happens while no other
thread of this process computes: forking in the middle of a BLAS call can deadlock the
child, which is why the cluster is not started in the background while samples run.
"""

from __future__ import annotations

import contextlib
import logging
import multiprocessing
import os
import sys
import threading
import time
from collections.abc import Callable, Iterator, Sequence
from typing import Any

from granucol.errors import InputError

#: stay inline when the remaining samples would take less than this inline (seconds)
INLINE_BELOW_S = 2.0
#: import Dask in the background once the first sample has run this long (seconds)
SPECULATIVE_IMPORT_S = 0.3

Evaluate = Callable[[int], dict[str, Any]]  # index of a sample -> its result record
Record = Callable[[int, dict[str, Any]], None]
Submit = Callable[[Any, Sequence[int]], dict[Any, int]]  # (client, indices) -> future: index


def default_workers() -> int:
    return max(1, len(os.sched_getaffinity(0)) if hasattr(os, "sched_getaffinity")
               else (os.cpu_count() or 1))


def run_inline(todo: Sequence[int], evaluate: Evaluate, record: Record) -> str:
    for i in todo:
        record(i, evaluate(i))
    return "inline"


def _start_method() -> str | None:
    """``fork`` where it is safe and available (Linux), else Dask's default."""
    if sys.platform.startswith("linux") and "fork" in multiprocessing.get_all_start_methods():
        return "fork"
    return None


@contextlib.contextmanager
def dask_client(scheduler: str | None, workers: int | None) -> Iterator[Any]:
    """A client of a new LocalCluster (``scheduler`` None) or of the scheduler at an address."""
    import dask
    from dask.distributed import Client, LocalCluster

    logging.getLogger("distributed").setLevel(logging.ERROR)
    cluster = None
    if scheduler is None:
        method = _start_method()
        config = {"distributed.worker.multiprocessing-method": method} if method else {}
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
             workers: int | None) -> str:
    with dask_client(scheduler, workers) as client:
        gather(submit(client, list(todo)), record)
    return "dask"


def _import_dask() -> None:
    import dask.distributed  # noqa: F401  (about a second, on an idle core)


def run_auto(todo: Sequence[int], evaluate: Evaluate, submit: Submit, record: Record,
             workers: int | None, inline_below_s: float = INLINE_BELOW_S,
             on_warning: Callable[[str], None] | None = None) -> str:
    """The first sample inline; the rest inline when that is cheaper, else on a new cluster."""
    n = workers or default_workers()
    if n < 2 or len(todo) < 2:
        return run_inline(todo, evaluate, record)
    importer = threading.Timer(SPECULATIVE_IMPORT_S, _import_dask)
    importer.daemon = True
    importer.start()
    start = time.perf_counter()
    record(todo[0], evaluate(todo[0]))
    rest = list(todo[1:])
    importer.cancel()
    if (time.perf_counter() - start) * len(rest) < inline_below_s:
        return run_inline(rest, evaluate, record)
    if importer.is_alive():
        importer.join()
    with contextlib.ExitStack() as stack:
        try:  # forked here, while no other thread of this process computes
            client = stack.enter_context(dask_client(None, n))
        except Exception as exc:  # no cluster on this machine: the study still runs
            if on_warning is not None:
                on_warning(f"the Dask cluster did not start ({exc}): running inline")
            return run_inline(rest, evaluate, record)
        gather(submit(client, rest), record)
    return "dask"
