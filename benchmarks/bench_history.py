"""Time of the full load history (fill, preload, release, bottom stage, push) and Newton
iterations per stage, for the reference case (75 x 25, cap by default).

    python benchmarks/bench_history.py [--model cap] [--nr 75 --nz 25] [--preload 0.05]
        [--release 0.5] [--bottom free|support] [--unit-weight 6.77e-6]

The reference case is weightless; the default adds the measured unit weight of the
alumina (0.69 g/cm^3 = 6.77e-6 N/mm^3) so that the fill stage runs. Measures; asserts nothing.
"""

from __future__ import annotations

import argparse
import time

from granucol.cases import load_case
from granucol.mobilization import fem_mobilization


def main() -> None:
    parser = argparse.ArgumentParser()
    parser.add_argument("--model", default="cap")
    parser.add_argument("--nr", type=int, default=75)
    parser.add_argument("--nz", type=int, default=25)
    parser.add_argument("--preload", type=float, default=0.05)
    parser.add_argument("--release", type=float, default=0.5)
    parser.add_argument("--bottom", default="free")
    parser.add_argument("--unit-weight", type=float, default=6.77e-6)
    args = parser.parse_args()
    case = load_case().with_overrides({
        "material.model": args.model, "mesh.nr": args.nr, "mesh.nz": args.nz,
        "history.preload": args.preload, "history.release": args.release,
        "history.bottom": args.bottom, "material.unit_weight": args.unit_weight})
    start = time.perf_counter()
    result = fem_mobilization(case)
    seconds = time.perf_counter() - start
    print(f"load history, {args.model}, {args.nr} x {args.nz}: preload {args.preload:g} MPa, "
          f"release {args.release:g}, bottom {args.bottom}, unit weight {args.unit_weight:g}")
    print(f"  {seconds:.1f} s in all, held: {result.held}, sigma_load = "
          f"{result.sigma_load:.6g} MPa, locked-in wall normal force "
          f"{result.locked_in_wall_normal_force:.6g} N")
    for row in result.history_rows():
        print(f"  {row['stage']:>8}: {row['increments']:3d} increments, "
              f"{row['newton_iterations']:4d} Newton iterations "
              f"({row['newton_iterations'] / max(row['increments'], 1):.1f} per increment), "
              f"{row.get('seconds', float('nan')):.1f} s, held {row['held']}, force balance "
              f"{row['force_balance_error']:.1e}")


if __name__ == "__main__":
    main()
