"""Time of the reference FEM mobilization analysis and Newton iterations per step.

    python benchmarks/bench_mobilization.py [--model cap] [--nr 75 --nz 25] [--control ...]

Measures; asserts nothing.
"""

from __future__ import annotations

import argparse
import time

from granucol.cases import load_case
from granucol.mobilization import fem_mobilization, janssen_mobilization


def main() -> None:
    parser = argparse.ArgumentParser()
    parser.add_argument("--model", default="cap")
    parser.add_argument("--nr", type=int, default=75)
    parser.add_argument("--nz", type=int, default=25)
    parser.add_argument("--control", default="displacement")
    parser.add_argument("--support", type=float, default=0.010)
    args = parser.parse_args()
    case = load_case().with_overrides({"material.model": args.model, "mesh.nr": args.nr,
                                       "mesh.nz": args.nz, "loading.support": args.support})
    start = time.perf_counter()
    result = fem_mobilization(case, control=args.control)
    seconds = time.perf_counter() - start
    steps = len(result.steps)
    print(f"FEM mobilization, {args.model}, {args.nr} x {args.nz}, {args.control} control, "
          f"support {args.support:g} MPa")
    print(f"  sigma_load = {result.sigma_load:.6g} MPa (Janssen "
          f"{janssen_mobilization(case)['sigma_load']:.6g}), F = {result.force:.6g} N")
    print(f"  {seconds:.1f} s, {steps} converged steps, {result.newton_iterations} Newton "
          f"iterations ({result.newton_iterations / max(steps, 1):.1f} per step), "
          f"force balance {result.force_balance_error:.1e}")


if __name__ == "__main__":
    main()
