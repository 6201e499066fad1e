"""What a DEM run will cost, estimated before any work, and the limits that refuse a run.

The grain count is the fill's own (:func:`granucol.dem.packing.grains_for`: the grains
poured for the column length, 8 % above the packing fraction 0.62 it assumes), plus the
spheres of the rigid plate and bottom disc of a push. The memory is a fixed part and a
part per particle, measured here on LAMMPS 22Jul2025 (one process, ``units si``,
``atom_style sphere``, resident memory from ``/proc/self/statm``): a column set up and run
one block, with the arrays of the overlap check, adds 1.38 / 1.06 / 0.85 kB per grain at
18,000 / 37,000 / 163,000 grains (a fixed 8 MiB of the LAMMPS instance spread over them),
and 60,000 steps of settling added 8 % to a fill of 1,036 grains. Taken as
:data:`BYTES_PER_PARTICLE` = 2 kB above :data:`BASE_BYTES` = 256 MiB (the process before
its grains: the peak of a tiny ``dem janssen --out`` run is 245 MB, of the reference case's
3,159 grains 245 MB too).

Refused (exit 2, one line):

- a grain wider than the tube: the largest diameter d (1 + spread) at least 2 R;
- more grains than ``dem.grain_limit`` (0: no limit), naming the estimate and its memory;
- an estimate above the memory this machine has available (``MemAvailable``), whatever
  the limit.
"""

from __future__ import annotations

import math
from pathlib import Path

from granucol.errors import InputError

#: bytes per particle (grain or plate sphere) a LAMMPS run of granucol needs, with a margin
BYTES_PER_PARTICLE = 2048
#: bytes of a DEM process before its grains: Python, numpy, scipy, LAMMPS, and the writers of
#: --out (measured peaks of tiny runs: 127 MB dem fill, 163 MB dem janssen, 245 MB with --out)
BASE_BYTES = 256 * 2**20


def _disc_spheres(radius: float, spacing: float) -> int:
    """About the spheres of :func:`granucol.dem.bodies.hex_disc` (closed form, no loop)."""
    if spacing <= 0:
        return 0
    lattice = math.pi * radius**2 / (math.sqrt(3) / 2 * spacing**2)
    return int(lattice + 2 * math.pi * radius / spacing) + 3


def estimate(case, mode: str = "fill") -> dict:
    """Estimated grains, particles (with the plate and disc of a push) and bytes of memory."""
    from granucol.dem.packing import grains_for
    from granucol.dem.params import parameters

    p = parameters(case, "fill")
    grains = grains_for(p, case.column.length)
    bodies = 0
    if mode == "mobilize":  # a top plate of d spheres and a bottom disc of d/2 ones at most
        bodies = _disc_spheres(p.radius, p.diameter) + _disc_spheres(p.radius, p.diameter / 2)
    particles = grains + bodies
    return {"grains": grains, "particles": particles,
            "memory_bytes": BASE_BYTES + BYTES_PER_PARTICLE * particles}


def _available_bytes() -> int | None:
    """MemAvailable of /proc/meminfo (None where there is none)."""
    try:
        text = Path("/proc/meminfo").read_text(encoding="ascii")
    except OSError:
        return None
    for line in text.splitlines():
        if line.startswith("MemAvailable:"):
            return int(line.split()[1]) * 1024
    return None


def _size(n: float) -> str:
    return f"{n / 2**30:.3g} GiB" if n >= 2**30 else f"{n / 2**20:.0f} MiB"


def check_width(case) -> None:
    """Exit 2 when the largest grain does not fit into the tube (d (1 + spread) >= 2 R)."""
    d, spread, radius = case.dem.diameter, case.dem.spread, case.column.radius
    largest = d * (1.0 + spread)
    if largest >= 2.0 * radius:
        raise InputError(
            f"grains up to d (1 + spread) = {largest:g} mm do not fit the tube of diameter "
            f"2 R = {2 * radius:g} mm (column.radius); take a smaller dem.diameter",
            field="dem.diameter")


def check_run(case, mode: str = "fill", command: str = "the DEM fill") -> dict:
    """Refuse (exit 2) a run whose grains do not fit, or that exceeds ``dem.grain_limit`` or
    the machine's available memory; returns :func:`estimate`."""
    check_width(case)
    cost = estimate(case, mode)
    limit = case.dem.grain_limit
    grains, memory = cost["grains"], cost["memory_bytes"]
    if limit and grains > limit:
        raise InputError(
            f"{command} would pour about {grains:,} grains (about {_size(memory)} of memory), "
            f"more than dem.grain_limit = {limit:,}; take a larger dem.diameter or a smaller "
            f"column, or raise the limit (--set dem.grain_limit={grains}) to run it knowingly",
            field="dem.grain_limit")
    available = _available_bytes()
    if available is not None and memory > available:
        raise InputError(
            f"{command} would pour about {grains:,} grains and need about {_size(memory)} "
            f"of memory, more than the {_size(available)} this machine has available",
            field="dem.grain_limit")
    return cost
