"""16 FEM mobilization samples inline and on a 2-worker Dask LocalCluster: the speed-up.

    python benchmarks/bench_studies_dask.py [--model elastic] [--nr 30 --nz 25] [--repeat 3]

Measures; asserts nothing. Each Dask run starts its own LocalCluster: the start-up is in
its time, as a command pays it. The default executor (``auto``) runs the first samples
inline while the cluster starts and hands the rest over once it is up. Runs alternate
(inline, Dask, inline, ...) after one warm-up sample, and the medians are compared: the
machine may be shared and noisy. ``--ceiling`` also times the samples split over as many
independent processes as workers, started together: the speed-up this machine allows at
the moment (below 2 when other programs use the cores), against which Dask's is judged.
"""

from __future__ import annotations

import argparse
import statistics
import subprocess
import sys
import time

import numpy as np

from granucol import mobilization, studies
from granucol.cases import load_case


def main() -> None:
    parser = argparse.ArgumentParser()
    parser.add_argument("--model", default="elastic")
    parser.add_argument("--nr", type=int, default=30)
    parser.add_argument("--nz", type=int, default=25)
    parser.add_argument("--workers", type=int, default=2)
    parser.add_argument("--repeat", type=int, default=1)
    parser.add_argument("--ceiling", action="store_true")
    parser.add_argument("--part", type=int, default=None, help=argparse.SUPPRESS)
    args = parser.parse_args()
    case = load_case().with_overrides({"material.model": args.model, "mesh.nr": args.nr,
                                       "mesh.nz": args.nz})
    grid = {"loading.support": list(np.linspace(0.002, 0.010, 4)),
            "column.length": [75.0, 120.0, 150.0, 225.0]}
    samples = studies.sweep_samples(grid)
    mobilization.fem_mobilization(case)  # warm-up: first-call costs are no one's
    if args.part is not None:  # one of the independent processes of --ceiling
        start = time.perf_counter()
        studies.run_study("sweep", "fem", case, samples[args.part::args.workers],
                          scheduler="inline")
        print(time.perf_counter() - start)
        return
    times: dict[str, list[float]] = {"inline": [], "dask": []}
    forces = {}
    for _ in range(args.repeat):
        for mode in ("inline", "dask"):
            start = time.perf_counter()
            result = studies.run_study("sweep", "fem", case, samples, workers=args.workers,
                                       scheduler="inline" if mode == "inline" else None)
            times[mode].append(time.perf_counter() - start)
            forces[mode] = result.column("force")
            ok = sum(1 for o in result.outputs if o.get("ok"))
            print(f"{len(samples)} FEM samples ({args.model}, {args.nr} x {args.nz}), {mode:>6}"
                  f" (executor {result.executor}, {args.workers} workers): "
                  f"{times[mode][-1]:.1f} s ({ok} ok)", flush=True)
    same = np.array_equal(forces["inline"], forces["dask"], equal_nan=True)
    inline, dask = statistics.median(times["inline"]), statistics.median(times["dask"])
    print(f"median inline {inline:.1f} s, Dask {dask:.1f} s: speed-up {inline / dask:.2f} "
          f"(start-up included; identical forces: {same})")
    if args.ceiling:
        argv = [sys.executable, __file__, "--model", args.model, "--nr", str(args.nr), "--nz",
                str(args.nz), "--workers", str(args.workers)]
        start = time.perf_counter()
        procs = [subprocess.Popen([*argv, "--part", str(i)], stdout=subprocess.PIPE, text=True)
                 for i in range(args.workers)]
        slowest = max(float(p.communicate()[0].split()[-1]) for p in procs)
        print(f"ceiling: {args.workers} independent processes take {slowest:.1f} s "
              f"(wall {time.perf_counter() - start:.1f} s with their imports): at most "
              f"{inline / slowest:.2f} x on this machine now")


if __name__ == "__main__":
    main()
