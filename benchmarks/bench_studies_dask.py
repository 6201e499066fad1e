"""16 FEM mobilization samples on one Dask worker and on two: the speed-up.

    python benchmarks/bench_studies_dask.py [--model elastic] [--nr 30 --nz 25]

Measures; asserts nothing. Each run starts its own LocalCluster (start-up included).
"""

from __future__ import annotations

import argparse
import time

import numpy as np

from granucol import studies
from granucol.cases import load_case


def main() -> None:
    parser = argparse.ArgumentParser()
    parser.add_argument("--model", default="elastic")
    parser.add_argument("--nr", type=int, default=30)
    parser.add_argument("--nz", type=int, default=25)
    args = parser.parse_args()
    case = load_case().with_overrides({"material.model": args.model, "mesh.nr": args.nr,
                                       "mesh.nz": args.nz})
    grid = {"loading.support": list(np.linspace(0.002, 0.010, 4)),
            "column.length": [75.0, 120.0, 150.0, 225.0]}
    samples = studies.sweep_samples(grid)
    times = {}
    for workers in (1, 2):
        start = time.perf_counter()
        result = studies.run_study("sweep", "fem", case, samples, workers=workers)
        times[workers] = time.perf_counter() - start
        ok = sum(1 for o in result.outputs if o.get("ok"))
        print(f"{len(samples)} FEM samples ({args.model}, {args.nr} x {args.nz}) on {workers} "
              f"worker(s): {times[workers]:.1f} s ({ok} ok)")
    print(f"speed-up with 2 workers: {times[1] / times[2]:.2f}")


if __name__ == "__main__":
    main()
