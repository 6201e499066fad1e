"""Benchmark: all six Fourier-Bessel fields for N = 50 on a 201 x 801 (r x z) grid.

Times the vectorized, exponentially scaled evaluation
(:meth:`FourierBesselSolution.fields_arrays`, one matrix product per field)
against a straightforward per-point loop over terms
(``fields_reference_loop`` of ``tests/fourier_bessel_reference.py``). The loop is timed on
a sub-grid and scaled to the full grid (it takes minutes there); pass
``--full-loop`` to run it on the whole grid. Prints, asserts nothing.

    python benchmarks/bench_fourier_bessel.py [--terms 50] [--repeat 5] [--full-loop]
"""

from __future__ import annotations

import argparse
import sys
import time
from pathlib import Path

import numpy as np

from granucol import fourier_bessel as fb

# the per-point reference implementation lives with the tests that use it
sys.path.insert(0, str(Path(__file__).resolve().parents[1] / "tests"))
from fourier_bessel_reference import fields_reference_loop  # noqa: E402


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--terms", type=int, default=50)
    parser.add_argument("--nr", type=int, default=201)
    parser.add_argument("--nz", type=int, default=801)
    parser.add_argument("--repeat", type=int, default=5)
    parser.add_argument("--loop-points", type=int, default=2000, help="points timed in the loop")
    parser.add_argument("--full-loop", action="store_true")
    args = parser.parse_args()

    problem = fb.FourierBesselProblem(
        radius=37.5,
        length=150.0,
        sampling_length=200.0,
        terms=args.terms,
        E=15.0,
        nu=0.32,
        mu=0.36,
        K=0.32 / 0.68,
        surcharge=0.1,
    )
    solution = fb.solve(problem)
    r = np.linspace(0.0, problem.radius, args.nr)
    z = np.linspace(0.0, problem.length, args.nz)
    points = r.size * z.size

    solution.fields_arrays(r, z)  # warm-up
    times = []
    for _ in range(args.repeat):
        t0 = time.perf_counter()
        fast = solution.fields_arrays(r, z)
        times.append(time.perf_counter() - t0)
    best = min(times)
    print(f"grid {args.nr} x {args.nz} = {points} points, N = {args.terms}, six fields")
    print(
        f"vectorized: best {best * 1e3:.1f} ms, median {np.median(times) * 1e3:.1f} ms "
        f"of {args.repeat} ({best / points * 1e9:.1f} ns per point)"
    )

    if args.full_loop:
        rl, zl = r, z
    else:  # a sub-grid with about loop_points points, spread over the whole domain
        nzl = max(2, int(round(np.sqrt(args.loop_points * args.nz / args.nr))))
        nrl = max(2, int(round(args.loop_points / nzl)))
        rl, zl = np.linspace(0, problem.radius, nrl), np.linspace(0, problem.length, nzl)
    t0 = time.perf_counter()
    slow = fields_reference_loop(solution, rl, zl)
    loop = time.perf_counter() - t0
    per_point = loop / (rl.size * zl.size)
    full = per_point * points
    label = "measured" if args.full_loop else f"extrapolated from {rl.size * zl.size} points"
    print(f"per-point loop: {per_point * 1e6:.1f} us per point, full grid {full:.1f} s ({label})")
    print(f"speed-up: {full / best:.0f}x")
    check = solution.fields_arrays(rl, zl)
    worst = max(
        float(np.max(np.abs(check[k] - slow[k])) / max(np.max(np.abs(slow[k])), 1e-300))
        for k in fb.FIELDS
    )
    print(f"max relative difference loop vs vectorized: {worst:.1e}")
    del fast


if __name__ == "__main__":
    main()
