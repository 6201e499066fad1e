"""Time of the reference FEM mobilization analysis and what it ran: increments, Newton
iterations per increment, material updates, line-search trials, and the Newton log.

    python benchmarks/bench_mobilization.py [--model cap] [--nr 75 --nz 25] [--control ...]
        [--repeat 1] [--log]

``--log`` prints every increment tried with its relative residuals (free residual norm over
the force scale of the stopping test), the convergence exponents of its last iterates,
log(r_k+1) / log(r_k) (2 in the limit of quadratic convergence), and the ratios
r_k+1 / r_k^2 (bounded for quadratic convergence). Measures; asserts nothing.
"""

from __future__ import annotations

import argparse
import math
import statistics
import time

from granucol.cases import load_case
from granucol.mobilization import fem_mobilization, janssen_mobilization


def _small(rel: list[float]) -> list[float]:
    """The relative residuals after the first Newton step below 1e-2 and above round-off."""
    return [r for r in rel[1:] if 1e-12 < r < 1e-2]


def _exponents(rel: list[float]) -> list[float]:
    """log r_k+1 / log r_k over :func:`_small` (2 in the limit of quadratic convergence)."""
    small = _small(rel)
    return [math.log(b) / math.log(a) for a, b in zip(small, small[1:], strict=False)
            if a < 1 and b > 0]


def _constants(rel: list[float]) -> list[float]:
    """r_k+1 / r_k^2 over :func:`_small`: bounded where the convergence is quadratic (the
    exponents reach 2 only as r_k -> 0), growing where it is slower."""
    small = _small(rel)
    return [b / a**2 for a, b in zip(small, small[1:], strict=False)]


def _logged_run(case, control: str):
    """The run with every System's increment log switched on (the logs, and the result)."""
    import granucol.fem.system as fem_system

    logs: list = []
    original = fem_system.System.__init__

    def with_log(self, *args, **kwargs):
        original(self, *args, **kwargs)
        self.increment_log = logs

    fem_system.System.__init__ = with_log
    try:
        result = fem_mobilization(case, control=control)
    finally:
        fem_system.System.__init__ = original
    return result, logs


def main() -> None:
    parser = argparse.ArgumentParser()
    parser.add_argument("--model", default="cap")
    parser.add_argument("--nr", type=int, default=75)
    parser.add_argument("--nz", type=int, default=25)
    parser.add_argument("--control", default="displacement")
    parser.add_argument("--support", type=float, default=0.010)
    parser.add_argument("--repeat", type=int, default=1)
    parser.add_argument("--log", action="store_true")
    args = parser.parse_args()
    case = load_case().with_overrides({"material.model": args.model, "mesh.nr": args.nr,
                                       "mesh.nz": args.nz, "loading.support": args.support})
    times = []
    for _ in range(args.repeat):
        start = time.perf_counter()
        result = fem_mobilization(case, control=args.control)
        times.append(time.perf_counter() - start)
    _, logs = _logged_run(case, args.control)
    s = result.solver
    per_increment = [log.iterations for log in logs if log.converged]
    print(f"FEM mobilization, {args.model}, {args.nr} x {args.nz}, {args.control} control, "
          f"support {args.support:g} MPa")
    print(f"  sigma_load = {result.sigma_load:.8g} MPa (Janssen "
          f"{janssen_mobilization(case)['sigma_load']:.6g}), F = {result.force:.8g} N, "
          f"force balance {result.force_balance_error:.1e}")
    print(f"  {statistics.median(times):.2f} s (median of {len(times)}, in-process), "
          f"{s['increments']} increments ({s['failed_increments']} failed), "
          f"{s['newton_iterations']} Newton iterations, median "
          f"{statistics.median(per_increment):g} per converged increment, "
          f"{s['material_updates']} material updates of which {s['line_search_trials']} "
          f"line-search trials ({100 * s['line_search_trials'] / s['material_updates']:.0f} %)")
    if args.log:
        for k, log in enumerate(logs):
            rel = [r / log.force_scale for r in log.residuals] if log.force_scale else []
            ex = ", ".join(f"{e:.1f}" for e in _exponents(rel))
            cs = ", ".join(f"{c:.0e}" for c in _constants(rel))
            print(f"  {k + 1:3d} t {log.t_start:.5g} -> {log.t:.5g} "
                  f"{'ok  ' if log.converged else 'FAIL'} {log.iterations:2d} it: "
                  + " ".join(f"{r:.0e}" for r in rel)
                  + (f"   [exponents {ex}; r_k+1 / r_k^2 {cs}]" if ex else ""))


if __name__ == "__main__":
    main()
