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

:func:`cost` estimates the steps and core-hours of a run (``--dry-run``) from the measured
throughput (:data:`FILL_RATE`, :data:`PUSH_RATE`) and the simulated time of the fill
(1.5 free-fall times of the highest grain, :data:`FILL_SETTLE` at least, plus
:data:`FILL_AGAIN`, as measured) and of the push (its stages at their longest and the full
travel 0.03 L + 1.5 d at the push speed: an upper bound, since ``dem mobilize`` and an
exported job stop once the force has stopped rising).

Refused (exit 2, one line):

- a grain wider than the tube: the largest diameter d (1 + spread) at least 2 R;
- more grains than ``dem.grain_limit`` (0: no limit), naming the estimate and its memory;
- an estimate above the memory this machine has available (``MemAvailable``), whatever
  the limit.
"""

from __future__ import annotations

import math
from pathlib import Path

import numpy as np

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


#: particle-steps per second of one core (LAMMPS 22Jul2025 on this machine's cores, with the
#: Python between blocks): the fill of R = 37.5 mm, L = 40 mm (1,036 grains) runs at 4.0-4.2e6
#: per CPU second; the push of the 150 mm reference column at PUSH_RATE
FILL_RATE = 4.1e6
PUSH_RATE = 3.0e6
#: s simulated by a fill: its first stage lasts 1.5 free-fall times of the highest poured
#: grain or until it has settled, FILL_SETTLE at least, its second FILL_AGAIN (measured: 80 and
#: 1,036 grains 0.38-0.39 s, the 150 mm reference column, 3,885 poured, 0.474 s: 1.5 x 0.283 s
#: + 0.05 s)
FILL_SETTLE, FILL_AGAIN = 0.33, 0.05
#: the packing fraction a fill reaches (0.51-0.56 measured from 6 mm grains in R = 12-37.5 mm)
PHI_PACKED = 0.55
#: the longest stages of a push (s): up with a plate (per load stage), up without, down
#: (seat + support or bottom removed), and per preload (apply + release)
STAGE_TIME = {"up_stage": 0.5, "up_rest": 0.2, "down": 0.6, "preload": 1.0}


def cost(case, mode: str = "mobilize", stages: int = 8) -> dict:
    """Grains, particles, steps and core-hours of ``case``'s fill and its test: for
    "mobilize" the push (the stages at their longest, the push to its full travel), for
    "janssen" the ``stages`` fill heights (0.05 s to settle and 0.05 s measured each, the
    column cut from its full height down to 2 d)."""
    from granucol.dem.engine import GRAVITY
    from granucol.dem.mobilize_test import default_speed
    from granucol.dem.packing import (
        _DENSITY_PER_UNIT_WEIGHT,
        PHI_GUESS,
        grains_for,
        initial_positions,
    )
    from granucol.dem.params import parameters, test_top_stress

    p = parameters(case, mode)
    grains = grains_for(p, case.column.length)
    x, _ = initial_positions(p, grains, np.random.default_rng(p.seed))
    fall = math.sqrt(2 * float(x[:, 2].max()) * 1e-3 / GRAVITY)
    density = p.unit_weight * _DENSITY_PER_UNIT_WEIGHT / PHI_GUESS
    fill_steps = math.ceil((max(1.5 * fall, FILL_SETTLE) + FILL_AGAIN) / p.timestep(density))
    out = {"diameter": p.diameter, "grains": grains, "particles": grains,
           "fill_steps": fill_steps, "fill_timestep": p.timestep(density),
           "push_steps": 0, "fill_core_hours": grains * fill_steps / FILL_RATE / 3600}
    if mode == "mobilize":
        particles = estimate(case, mode)["particles"]
        from granucol.dem.column import Packing

        height = case.column.length
        packed = density * PHI_GUESS / PHI_PACKED  # the solid density of the packing reached
        packing = Packing(np.zeros((0, 3)), np.zeros(0), packed, height, PHI_PACKED, p.seed)
        speed = default_speed(p, packing, case.dem.inertial_number)
        h = case.history
        if case.loading.direction == "down":
            stages = STAGE_TIME["down"]
        elif test_top_stress(case) > 0 or h.preload > 0:
            stages = STAGE_TIME["up_stage"] * (2 if h.preload > 0 else 1)
        else:
            stages = STAGE_TIME["up_rest"]
        stages += STAGE_TIME["preload"] if h.preload > 0 and case.loading.direction == "down" else 0
        travel = 0.03 * height + 1.5 * p.diameter
        dt = p.timestep(packed)
        out.update(particles=particles, push_speed=speed, push_timestep=dt,
                   push_steps=math.ceil((stages + travel / speed) / dt),
                   push_core_hours=particles * math.ceil((stages + travel / speed) / dt)
                   / PUSH_RATE / 3600)
    if mode == "janssen":
        dt = p.timestep(density * PHI_GUESS / PHI_PACKED)
        steps = stages * math.ceil(0.1 / dt)
        share = 0.5 * (1 + 2 * p.diameter / case.column.length)  # the mean of the cut heights
        out.update(push_steps=steps, push_timestep=dt,
                   push_core_hours=grains * share * steps / PUSH_RATE / 3600)
    out["core_hours"] = out["fill_core_hours"] + out.get("push_core_hours", 0.0)
    out["steps"] = out["fill_steps"] + out["push_steps"]
    return out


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
