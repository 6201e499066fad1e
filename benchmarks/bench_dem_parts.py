"""Where a DEM fill and push spend their time (measures, asserts nothing).

    python benchmarks/bench_dem_parts.py --length 40          # the reference tube, 40 mm
    python benchmarks/bench_dem_parts.py --length 150 --travel 0.3

Fills the reference case's column (R = 37.5 mm, 6 mm grains, ``dem.seed``) of ``--length``
mm, then pushes it in ``loading.direction`` (down on the constant support) by ``--travel``
mm, and prints for each: the wall time, the CPU time, the particle-steps per second (grains
x steps over the wall and over the CPU time) and the time per part: LAMMPS's ``run``
commands, the other LAMMPS commands, granucol's reading of a sample (``Column.sample``, the
largest overlap included), the wall profile's reading (``Probes.profile``, where the code
has it) and the stopping rule (the onset and plateau checks). The parts are timed by
wrapping those functions, so the script runs unchanged on an older tree (``PYTHONPATH=
/tmp/base/src python benchmarks/bench_dem_parts.py``): pair it with the code it is compared
against on the same machine, alternating, with the load (``uptime``) noted.
"""

from __future__ import annotations

import argparse
import importlib
import os
import time
from collections import defaultdict

TIMES: dict[str, float] = defaultdict(float)
CALLS: dict[str, int] = defaultdict(int)


def _wrap(owner, name: str, label: str) -> None:
    original = getattr(owner, name)

    def timed(*args, **kwargs):
        start = time.perf_counter()
        try:
            return original(*args, **kwargs)
        finally:
            TIMES[label] += time.perf_counter() - start
            CALLS[label] += 1

    setattr(owner, name, timed)


def _wrap_lammps() -> None:
    import lammps.core

    original = lammps.core.lammps.command

    def command(self, cmd):
        start = time.perf_counter()
        try:
            return original(self, cmd)
        finally:
            label = "lammps run" if cmd.lstrip().startswith("run") else "lammps other commands"
            TIMES[label] += time.perf_counter() - start
            CALLS[label] += 1

    lammps.core.lammps.command = command


def instrument() -> None:
    """Wrap the parts (those the tree has)."""
    from granucol.dem import column

    _wrap_lammps()
    _wrap(column.Column, "sample", "sample (granucol)")
    _wrap(column.Column, "max_overlap", "largest overlap (inside sample)")
    mobilize = importlib.import_module("granucol.dem.mobilize_test")
    _wrap(mobilize, "sliding_onset", "stopping rule")
    try:
        profiles = importlib.import_module("granucol.dem.profiles")
        plateau = importlib.import_module("granucol.dem.plateau")
    except ImportError:
        return
    _wrap(profiles.Probes, "profile", "wall profile")
    _wrap(plateau.PlateauSearch, "check", "stopping rule")


def report(title: str, seconds: float, cpu: float, particle_steps: float) -> None:
    print(
        f"{title}: {seconds:.1f} s wall, {cpu:.1f} s CPU, {particle_steps / seconds:.3g} "
        f"particle-steps/s (wall), {particle_steps / cpu:.3g} (CPU); load "
        f"{os.getloadavg()[0]:.2f}",
        flush=True,
    )
    for label in sorted(TIMES, key=TIMES.get, reverse=True):
        print(
            f"  {label:34s} {TIMES[label]:8.2f} s  {100 * TIMES[label] / seconds:5.1f} %  "
            f"({CALLS[label]} calls)",
            flush=True,
        )
    TIMES.clear()
    CALLS.clear()


def main() -> None:
    parser = argparse.ArgumentParser()
    parser.add_argument("--length", type=float, default=40.0)
    parser.add_argument("--travel", type=float, default=0.3, help="push travel, mm")
    parser.add_argument("--seed", type=int, default=1)
    args = parser.parse_args()
    from granucol import dem
    from granucol.cases import load_case
    from granucol.dem.mobilize_test import mobilize_test
    from granucol.dem.packing import fill
    from granucol.dem.params import test_top_stress

    instrument()
    case = load_case("alumina-pmma", {"column.length": f"{args.length} mm", "dem.seed": args.seed})
    dem.load_lammps()
    p = dem.parameters(case, "mobilize")
    print(f"granucol from {dem.__file__}; R = {p.radius} mm, L = {p.length} mm", flush=True)
    wall, cpu = time.perf_counter(), time.process_time()
    packing = fill(p)
    wall, cpu = time.perf_counter() - wall, time.process_time() - cpu
    grains = packing.info["grains_poured"]
    report(
        f"fill: {grains} grains poured, {packing.particles} kept, {packing.info['steps']} steps",
        wall,
        cpu,
        grains * packing.info["steps"],
    )
    support = case.loading.support if case.history.bottom == "support" else None
    wall, cpu = time.perf_counter(), time.process_time()
    result = mobilize_test(
        p,
        packing,
        direction=case.loading.direction,
        top_stress=test_top_stress(case),
        support=support,
        max_displacement=args.travel,
    )
    wall, cpu = time.perf_counter() - wall, time.process_time() - cpu
    report(
        f"push {case.loading.direction} by {args.travel} mm (history stages included): "
        f"{packing.particles} grains, {result.steps} steps, force at the end "
        f"{result.piston[-1]:.4g} N",
        wall,
        cpu,
        packing.particles * result.steps,
    )


if __name__ == "__main__":
    main()
