"""16 FEM mobilization samples inline and on 2 workers, start-up included: the speed-up.

    python benchmarks/bench_studies_dask.py [--model elastic] [--nr 30 --nz 25] [--repeat 3]
                                            [--ceiling]

Measures; asserts nothing. The parallel runs, each with ``--workers 2``: the default executor
(``auto``; on Linux this process and one process forked from it, without Dask:
``granucol.studies.processes``), and ``--scheduler distributed`` (this process and one forked Dask
worker of a LocalCluster, the default where fork is not available). Both run the first sample inline
and time it, then, when the work left pays, take the remaining samples from one queue with this
process (two computing processes in all); each run starts its own workers, so the start-up is in its
time, as a command pays it. Runs alternate (inline, auto, distributed[, ceiling], inline, ...) after
one warm-up sample, and medians are compared: the machine may be shared and noisy. ``--ceiling``
also times the samples on as many warm processes as workers, forked from this one after the warm-up
and taking the samples from one shared counter (no Dask, no import, no start-up): the speed-up this
machine allows at the moment with this order of the samples (below 2 when other programs or a shared
cache slow two processes).
``--timeline`` prints when each sample finished.
"""

from __future__ import annotations

import argparse
import multiprocessing
import os
import statistics
import time

# one BLAS thread, as the granucol command sets it: with two, the inline run competes with
# itself for the second core and is slower (3.6 s against 4.0-5.5 s measured), and every
# parallel run oversubscribes the cores
os.environ.setdefault("OPENBLAS_NUM_THREADS", "1")

import numpy as np  # noqa: E402

from granucol import mobilization, studies  # noqa: E402
from granucol.cases import load_case  # noqa: E402
from granucol.studies.running import evaluate_sample  # noqa: E402


def _ceiling(case, samples, workers: int) -> float:
    """The samples on ``workers`` warm processes forked from this one, taking them from one
    shared counter (no Dask, no start-up, no import): what any executor could reach here."""
    context = multiprocessing.get_context("fork")
    taken, go = context.Value("i", 0), context.Event()
    base = case.model_dump()

    def work() -> None:
        go.wait()
        while True:
            with taken.get_lock():
                i, taken.value = taken.value, taken.value + 1
            if i >= len(samples):
                return
            evaluate_sample("fem", base, samples[i].overrides, samples[i].seed)

    processes = [context.Process(target=work) for _ in range(workers)]
    for process in processes:
        process.start()
    start = time.perf_counter()
    go.set()
    for process in processes:
        process.join()
    return time.perf_counter() - start


def main() -> None:
    parser = argparse.ArgumentParser()
    parser.add_argument("--model", default="elastic")
    parser.add_argument("--nr", type=int, default=30)
    parser.add_argument("--nz", type=int, default=25)
    parser.add_argument("--workers", type=int, default=2)
    parser.add_argument("--repeat", type=int, default=1)
    parser.add_argument("--ceiling", action="store_true")
    parser.add_argument("--timeline", action="store_true")
    args = parser.parse_args()
    case = load_case().with_overrides({"material.model": args.model, "mesh.nr": args.nr,
                                       "mesh.nz": args.nz})
    grid = {"loading.support": list(np.linspace(0.002, 0.010, 4)),
            "column.length": [75.0, 120.0, 150.0, 225.0]}
    samples = studies.sweep_samples(grid)
    mobilization.fem_mobilization(case)  # warm-up: first-call costs are no one's
    label = f"{len(samples)} FEM samples ({args.model}, {args.nr} x {args.nz})"
    modes = ("inline", "auto", "distributed")
    times: dict[str, list[float]] = {mode: [] for mode in (*modes, "ceiling")}
    forces = {}
    for _ in range(args.repeat):
        for mode in modes:
            stamps: list[float] = []
            start = time.perf_counter()
            result = studies.run_study(
                "sweep", "fem", case, samples, workers=args.workers,
                scheduler=None if mode == "auto" else mode,
                on_progress=lambda done, total, at=stamps: at.append(time.perf_counter()))
            times[mode].append(time.perf_counter() - start)
            forces[mode] = result.column("force")
            ok = sum(1 for o in result.outputs if o.get("ok"))
            print(f"{label}, {mode:>11}: {times[mode][-1]:.1f} s ({ok} ok; executor "
                  f"{result.executor}: {result.executor_reason})", flush=True)
            if args.timeline:
                print("  finished at " + " ".join(f"{t - start:.1f}" for t in stamps[1:]))
        if args.ceiling:
            times["ceiling"].append(_ceiling(case, samples, args.workers))
            print(f"{label}, ceiling: {times['ceiling'][-1]:.1f} s ({args.workers} warm "
                  "processes from one queue, no start-up)", flush=True)
    same = all(np.array_equal(forces["inline"], forces[m], equal_nan=True) for m in modes)
    inline, auto = statistics.median(times["inline"]), statistics.median(times["auto"])
    dask = statistics.median(times["distributed"])
    pairs = ", ".join(f"{i / a:.2f}" for i, a in zip(times["inline"], times["auto"],
                                                        strict=True))
    print(f"median of {args.repeat}: inline {inline:.1f} s, {args.workers} workers "
          f"(default) {auto:.1f} s (start-up included): speed-up {inline / auto:.2f} "
          f"(pairs {pairs}); --scheduler distributed {dask:.1f} s: {inline / dask:.2f} "
          f"(identical forces: {same})")
    if args.ceiling:
        ceiling = statistics.median(times["ceiling"])
        print(f"ceiling: {args.workers} warm processes {ceiling:.1f} s: at most "
              f"{inline / ceiling:.2f} x on this machine now; {args.workers} workers reach "
              f"{ceiling / auto:.0%} of it")


if __name__ == "__main__":
    main()
