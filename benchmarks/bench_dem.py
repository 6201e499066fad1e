"""DEM throughput and cost (measures, asserts nothing).

    python benchmarks/bench_dem.py                      # particle-steps/s, 1 and 2 OpenMP threads
    python benchmarks/bench_dem.py --scaling 20 40 80   # fill throughput against the grain count
    python benchmarks/bench_dem.py --mobilize 75 150 --radius 37.5   # dem mobilize time at L (mm)

Particle-steps per second are measured on a settling fill of the reference tube
(R = 37.5 mm, 6 mm grains) of height --height. ``--mobilize`` times the whole
``dem mobilize`` (fill, history, push) of the reference case at those lengths and
``--radius``, unreduced (``dem.max_particles = 0``), with ``--direction``. The cost of
the real grains (1.85 mm) is extrapolated in docs/dem.md from these numbers. The machine
may be shared: the numbers are wall-clock times of one process.
"""

from __future__ import annotations

import argparse
import time

from granucol import dem
from granucol.cases import load_case
from granucol.dem.packing import fill


def throughput(height: float, threads: int, radius: float = 37.5) -> tuple[int, float, float]:
    case = load_case("alumina-pmma", {"column.length": f"{height} mm",
                                      "column.radius": f"{radius} mm"})
    p = dem.parameters(case)
    start = time.perf_counter()
    packing = fill(p, threads=threads)
    seconds = time.perf_counter() - start
    poured = packing.info["grains_poured"]
    return poured, seconds, poured * packing.info["steps"] / seconds


def mobilize(length: float, radius: float, direction: str, inertial: float) -> dict:
    case = load_case("alumina-pmma", {"column.length": f"{length} mm",
                                      "column.radius": f"{radius} mm",
                                      "loading.direction": direction,
                                      "dem.max_particles": 0})
    start = time.perf_counter()
    result = dem.mobilize_case(case, inertial=inertial)
    seconds = time.perf_counter() - start
    return {"length": length, "radius": radius, "particles": result.packing.particles,
            "force": result.force, "steps": result.steps, "seconds": seconds,
            "fill_seconds": result.packing.info.get("seconds", float("nan")),
            "rate": result.packing.particles * result.steps / seconds,
            "max_overlap": result.max_overlap, "sigma_load": result.sigma_load}


def main() -> None:
    parser = argparse.ArgumentParser()
    parser.add_argument("--height", type=float, default=40.0)
    parser.add_argument("--threads", type=int, nargs="*", default=[1, 2])
    parser.add_argument("--scaling", type=float, nargs="*", default=[])
    parser.add_argument("--mobilize", type=float, nargs="*", default=[])
    parser.add_argument("--radius", type=float, default=37.5)
    parser.add_argument("--direction", default="down")
    parser.add_argument("--inertial-number", type=float, default=1e-3)
    args = parser.parse_args()
    for threads in args.threads:
        n, seconds, rate = throughput(args.height, threads)
        print(f"fill {n} grains, {threads} thread(s): {seconds:.1f} s, "
              f"{rate:.3g} particle-steps/s", flush=True)
    for height in args.scaling:
        n, seconds, rate = throughput(height, 1)
        print(f"scaling: fill {n} grains ({height:g} mm), 1 thread: {seconds:.1f} s, "
              f"{rate:.3g} particle-steps/s", flush=True)
    for length in args.mobilize:
        r = mobilize(length, args.radius, args.direction, args.inertial_number)
        print(f"mobilize {args.direction} R = {r['radius']:g} mm, L = {length:g} mm: "
              f"{r['particles']} grains, F = {r['force']:.4g} N, {r['steps']} steps, "
              f"{r['seconds']:.1f} s (fill {r['fill_seconds']:.1f} s included), "
              f"{r['rate']:.3g} particle-steps/s, sigma_load {r['sigma_load']:.4g} MPa, "
              f"max overlap {100 * r['max_overlap']:.2f} % of d, "
              f"CPU {time.process_time():.0f} s so far", flush=True)


if __name__ == "__main__":
    main()
