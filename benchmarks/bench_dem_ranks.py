"""DEM on 1 and 2 MPI ranks, paired (measures, asserts nothing).

    python benchmarks/bench_dem_ranks.py                  # the 150 mm reference column
    python benchmarks/bench_dem_ranks.py --length 75 --ranks 1 2 --repeat 2

The reference case (R = 37.5 mm, pushed down against its support, 6 mm grains) at
``--length``, unreduced (``dem.max_particles = 0``). The fill is timed on each rank count;
then one packing (the 1-rank fill's) is pushed on each rank count, in alternating order when
``--repeat`` > 1, so that both see the same packing and, in turn, the same load of a shared
machine. Each row gives the 1-minute load average before and after the run (the machine's
other work: on 2 cores a load above 0.5 takes a core from the ranks), the wall time, the
particle-steps per second and, for the push, F_mob and its stick-slip band. The rank
counts run through ``granucol.dem.ranks.OnRanks`` (mpiexec of the mpich wheel), one rank
in this process.
"""

from __future__ import annotations

import argparse
import json
import os
import time

from granucol.cases import load_case
from granucol.dem.ranks import engine


def _load() -> float:
    return round(os.getloadavg()[0], 2)


def timed(label: str, ranks: int, function, *args, **kwargs):
    before = _load()
    start = time.perf_counter()
    result = function(*args, **kwargs)
    seconds = time.perf_counter() - start
    return result, {
        "run": label,
        "ranks": ranks,
        "seconds": round(seconds, 2),
        "load_before": before,
        "load_after": _load(),
    }


def main() -> None:
    parser = argparse.ArgumentParser()
    parser.add_argument("--length", type=float, default=150.0)
    parser.add_argument("--radius", type=float, default=37.5)
    parser.add_argument("--ranks", type=int, nargs="*", default=[1, 2])
    parser.add_argument("--repeat", type=int, default=1)
    parser.add_argument("--no-fill", action="store_true", help="time the push only")
    args = parser.parse_args()
    case = load_case(
        "alumina-pmma",
        {
            "column.length": f"{args.length} mm",
            "column.radius": f"{args.radius} mm",
            "dem.max_particles": 0,
            "dem.grain_limit": 0,
        },
    )
    rows = []
    packing = None
    for ranks in args.ranks if not args.no_fill else args.ranks[:1]:
        (_, filled), row = timed("fill", ranks, engine(ranks).fill_case, case, "mobilize")
        row.update(
            particles=filled.particles,
            poured=filled.info["grains_poured"],
            steps=filled.info["steps"],
            packing_fraction=round(filled.packing_fraction, 4),
            rate=filled.info["grains_poured"] * filled.info["steps"] / row["seconds"],
        )
        rows.append(row)
        print(json.dumps(row), flush=True)
        packing = filled if packing is None else packing
    for k in range(args.repeat):
        for ranks in args.ranks if k % 2 == 0 else args.ranks[::-1]:
            result, row = timed("push", ranks, engine(ranks).mobilize_case, case, packing=packing)
            particles = result.packing.particles
            row.update(
                particles=particles,
                steps=result.steps,
                force=result.force,
                band=list(result.band),
                max_overlap=result.max_overlap,
                rate=particles * result.steps / row["seconds"],
            )
            rows.append(row)
            print(json.dumps(row), flush=True)
    print(
        f"{'run':<5} {'ranks':>5} {'grains':>7} {'steps':>8} {'s':>8} {'p-steps/s':>10} "
        f"{'F_mob N':>8} {'load':>11}"
    )
    for r in rows:
        force = f"{r['force']:.4g}" if "force" in r else ""
        print(
            f"{r['run']:<5} {r['ranks']:>5} {r['particles']:>7} {r['steps']:>8} "
            f"{r['seconds']:>8.1f} {r['rate']:>10.3g} {force:>8} "
            f"{r['load_before']:>5}-{r['load_after']:<5}"
        )


if __name__ == "__main__":
    main()
