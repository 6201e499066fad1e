"""DEM on 1 and 2 MPI ranks, paired (measures, asserts nothing).

    python benchmarks/bench_dem_ranks.py                  # the 150 mm reference column
    python benchmarks/bench_dem_ranks.py --save-packing P.npz --no-push
    python benchmarks/bench_dem_ranks.py --packing P.npz --travel 0.5 --repeat 2
    python benchmarks/bench_dem_ranks.py --length 75 --ranks 1 2 --repeat 2

The reference case (R = 37.5 mm, pushed down against its support, 6 mm grains) at
``--length``, unreduced. The fill is timed on each rank count (unless ``--packing`` gives a
packing, an npz as ``--save-packing`` writes it); then one packing (the 1-rank fill's, or
the given one) is pushed on each rank count, in alternating order when ``--repeat`` > 1, so
that both see the same packing and, in turn, the same load of a shared machine. The push is
``dem mobilize``'s (to F_mob), or with ``--travel MM`` its history and that much push (the
same steps on every rank count: a throughput measurement). Each row gives the 1-minute load
average before and after the run (the machine's other work: on 2 cores a load above 0.5
takes a core from the ranks), the wall time, the particle-steps per second and, for a full
push, F_mob and its stick-slip band. Several ranks run through
``granucol.dem.ranks.OnRanks`` / ``call`` (mpiexec of the mpich wheel), one rank in this
process.
"""

from __future__ import annotations

import argparse
import json
import os
import time

import numpy as np

from granucol.cases import load_case
from granucol.dem.column import Packing
from granucol.dem.params import parameters, test_top_stress
from granucol.dem.ranks import call, engine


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


def short_push(case, packing, ranks: int, travel: float):
    """The history of ``case`` and ``travel`` mm of push, as mobilize_case sets it up."""
    h = case.history
    kwargs = {
        "direction": case.loading.direction,
        "top_stress": test_top_stress(case),
        "support": case.loading.support if h.bottom == "support" else None,
        "preload": h.preload,
        "release": h.release,
        "max_displacement": travel,
    }
    p = parameters(case, "mobilize")
    target = "granucol.dem.mobilize_test:mobilize_test"
    if ranks == 1:
        from granucol.dem.mobilize_test import mobilize_test

        return mobilize_test(p, packing, **kwargs)
    return call(ranks, target, p, packing, **kwargs)[0]


def _save(path: str, packing: Packing) -> None:
    np.savez(
        path,
        positions=packing.positions,
        diameters=packing.diameters,
        solid_density=packing.solid_density,
        height=packing.height,
        packing_fraction=packing.packing_fraction,
        seed=packing.seed,
    )


def _read(path: str) -> Packing:
    with np.load(path) as data:
        return Packing(
            np.array(data["positions"]),
            np.array(data["diameters"]),
            float(data["solid_density"]),
            float(data["height"]),
            float(data["packing_fraction"]),
            int(data["seed"]),
        )


def fills(case, ranks: list[int], rows: list) -> Packing:
    packing = None
    for n in ranks:
        (_, filled), row = timed("fill", n, engine(n).fill_case, case, "mobilize")
        poured, steps = filled.info["grains_poured"], filled.info["steps"]
        row.update(
            particles=filled.particles,
            poured=poured,
            steps=steps,
            packing_fraction=round(filled.packing_fraction, 4),
            rate=poured * steps / row["seconds"],
        )
        rows.append(row)
        print(json.dumps(row), flush=True)
        packing = filled if packing is None else packing
    return packing


def pushes(case, packing: Packing, ranks: list[int], repeat: int, travel, rows: list) -> None:
    for k in range(repeat):
        for n in ranks if k % 2 == 0 else ranks[::-1]:
            if travel is None:
                result, row = timed("push", n, engine(n).mobilize_case, case, packing=packing)
            else:
                result, row = timed(f"push {travel:g} mm", n, short_push, case, packing, n, travel)
            particles = result.packing.particles
            row.update(
                particles=particles,
                steps=result.steps,
                max_overlap=result.max_overlap,
                rate=particles * result.steps / row["seconds"],
            )
            if travel is None:
                row.update(force=result.force, band=list(result.band))
            else:
                row["piston_end"] = float(result.piston[-1])
            rows.append(row)
            print(json.dumps(row), flush=True)


def main() -> None:
    parser = argparse.ArgumentParser()
    parser.add_argument("--length", type=float, default=150.0)
    parser.add_argument("--radius", type=float, default=37.5)
    parser.add_argument("--ranks", type=int, nargs="*", default=[1, 2])
    parser.add_argument("--repeat", type=int, default=1)
    parser.add_argument("--packing", help="an npz packing to push (no fill)")
    parser.add_argument("--save-packing", help="store the 1-rank fill's packing (npz)")
    parser.add_argument("--no-push", action="store_true")
    parser.add_argument("--travel", type=float, help="mm of push after the history")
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
    rows: list = []
    packing = _read(args.packing) if args.packing else fills(case, args.ranks, rows)
    if args.save_packing:
        _save(args.save_packing, packing)
    if not args.no_push:
        pushes(case, packing, args.ranks, args.repeat, args.travel, rows)
    print(
        f"{'run':<14} {'ranks':>5} {'grains':>7} {'steps':>8} {'s':>8} {'p-steps/s':>10} "
        f"{'F_mob N':>8} {'load':>11}"
    )
    for r in rows:
        force = f"{r['force']:.4g}" if "force" in r else ""
        print(
            f"{r['run']:<14} {r['ranks']:>5} {r['particles']:>7} {r['steps']:>8} "
            f"{r['seconds']:>8.1f} {r['rate']:>10.3g} {force:>8} "
            f"{r['load_before']:>5}-{r['load_after']:<5}"
        )


if __name__ == "__main__":
    main()
