"""Discrete element cross-check on LAMMPS (GRANULAR package): the column as grains.

``fill`` pours a packing, ``janssen`` runs the classic Janssen test and fits
mu K, ``mobilize`` pushes the column from the bottom (thesis Fig 4.14) or the top. Every entry
point takes a validated :class:`granucol.cases.Case` and returns plain
results; :func:`dem_mobilization` is the one function a study calls (a
dict of scalars per packing seed). LAMMPS is optional (``granucol[dem]``):
without it every entry point raises :class:`LammpsMissing`, an
:class:`~granucol.errors.InputError` whose message is the install line.
"""

from __future__ import annotations

import math
import time
from collections.abc import Callable

from granucol import janssen as janssen_closed_form
from granucol.dem.column import Packing, Sample
from granucol.dem.engine import INSTALL_HINT, LammpsMissing, available, load_lammps
from granucol.dem.params import DemParameters, parameters, test_top_stress

__all__ = ["INSTALL_HINT", "LammpsMissing", "Packing", "Sample", "available", "dem_mobilization",
           "fill_case", "janssen_case", "janssen_payload", "mobilize_case", "mobilize_payload",
           "parameters", "reduced_case", "speed_check", "DEM_OUTPUT_UNITS"]

Callback = Callable[[Sample], None] | None


def fill_case(case, mode: str = "janssen", threads: int = 1, on_block: Callback = None
              ) -> tuple[DemParameters, Packing]:
    """Parameters for ``mode`` and a settled packing of the case's column; refuses (exit 2)
    grains wider than the tube and a column beyond ``dem.grain_limit`` or the memory
    available (:mod:`granucol.dem.limits`) before any work."""
    from granucol.dem.limits import check_run

    check_run(case, mode)
    load_lammps()
    p = parameters(case, mode)
    from granucol.dem.packing import fill

    start = time.perf_counter()
    packing = fill(p, threads=threads, on_block=on_block)
    packing.info["seconds"] = time.perf_counter() - start
    return p, packing


def fill_payload(p: DemParameters, packing: Packing) -> dict:
    return {"particles": packing.particles, "height": packing.height,
            "packing_fraction": packing.packing_fraction,
            "solid_density": packing.solid_density * 1e-3,  # g/cm^3
            "mass": packing.weight / 9.80665 * 1e3,  # g
            "unit_weight_used": p.unit_weight, "unit_weight_source": p.unit_weight_source,
            "stiffness": p.stiffness, "stiffness_rule": p.stiffness_rule,
            "timestep": packing.info.get("timestep"), "steps": packing.info.get("steps"),
            "max_overlap": packing.info.get("max_overlap"), "seed": packing.seed,
            "seconds": packing.info.get("seconds"),
            "units": {"height": "mm", "mass": "g", "solid_density": "g/cm^3",
                      "unit_weight_used": "N/mm^3", "stiffness": "N/mm", "timestep": "s",
                      "max_overlap": "fraction of the mean diameter"}}


def janssen_case(case, stages: int = 8, threads: int = 1, on_block: Callback = None,
                 snapshot=None, packing: Packing | None = None, on_packing=None):
    """Fill (unless ``packing`` is given; ``on_packing(packing)`` is called with a new one),
    then the Janssen test; returns the :class:`JanssenTest`."""
    from granucol.dem.janssen_test import janssen_test

    if packing is None:
        p, packing = fill_case(case, "janssen", threads=threads, on_block=on_block)
        if on_packing is not None:
            on_packing(packing)
    else:
        p = parameters(case, "janssen")
    start = time.perf_counter()
    result = janssen_test(p, packing, stages=stages, threads=threads, on_block=on_block,
                          snapshot=snapshot)
    result.seconds = time.perf_counter() - start  # type: ignore[attr-defined]
    return result


def janssen_payload(result) -> dict:
    p = result.params
    engine, static = result.balance_errors()
    assumed = p.mu_K_assumed
    return {
        "particles": result.packing.particles,
        "janssen_length": result.janssen_length,
        "mu_K": result.mu_K,
        "mu_K_ci": list(result.mu_K_ci),
        "curve": {"height": [s.height for s in result.stages],
                  "mass": [s.weight / 9.80665 * 1e3 for s in result.stages],
                  "apparent_mass": [s.bottom_force / 9.80665 * 1e3 for s in result.stages],
                  "wall_force": [s.wall_force for s in result.stages],
                  "particles": [s.particles for s in result.stages]},
        "closed_form": {"mu_K_assumed": assumed, "K": p.K, "mu": p.wall_friction,
                        "janssen_length_assumed": p.radius / (2 * assumed) if assumed > 0
                        else math.inf,
                        "apparent_mass_assumed": [
                            float(janssen_closed_form.sigma_z(s.height, 0.0, s.weight / (
                                p.area * s.height), p.K, p.wall_friction, p.radius)) * p.area
                            / 9.80665 * 1e3 for s in result.stages]},
        "unit_weight_used": p.unit_weight, "unit_weight_source": p.unit_weight_source,
        "max_overlap": result.max_overlap, "force_balance_error": engine,
        "static_balance_error": static, "wall_speed": result.wall_speed,
        "stiffness": p.stiffness, "timestep": result.timestep, "steps": result.steps,
        "seed": p.seed,
        "units": {"janssen_length": "mm", "height": "mm", "mass": "g", "wall_force": "N",
                  "wall_speed": "mm/s", "unit_weight_used": "N/mm^3", "stiffness": "N/mm"},
    }


def reduced_case(case):
    """The case ``dem mobilize`` runs and what was reduced: a column whose estimated grain
    count exceeds ``dem.max_particles`` (0: never) is scaled down geometrically (R and L by
    the same factor) to that count. Kept: L/R and so the Janssen exponent 2 mu K L / R, the
    grains, the friction, the stresses (support, preload); reduced: R/d and the weight term
    gamma R / (2 mu K). ``None`` when nothing was reduced."""
    from granucol.dem.limits import check_width
    from granucol.dem.packing import grains_for

    check_width(case)  # before scaling R down, which would only make it worse
    limit = case.dem.max_particles
    p = parameters(case, "fill")
    estimate = grains_for(p, case.column.length)
    if limit == 0 or estimate <= limit:
        return case, None
    scale = (limit / estimate) ** (1.0 / 3.0)
    radius = round(case.column.radius * scale, 1)
    length = round(case.column.length * radius / case.column.radius, 1)
    reduced = case.with_overrides({"column.radius": radius, "column.length": length})
    q = parameters(reduced, "fill")
    return reduced, {"column.radius": [case.column.radius, radius],
                     "column.length": [case.column.length, length],
                     "scale": radius / case.column.radius,
                     "particles_estimated": [estimate, grains_for(q, length)],
                     "kept": "L/R (2 mu K L / R), grains, friction, stresses",
                     "reason": f"more than dem.max_particles = {limit} grains; "
                               "--set dem.max_particles=0 runs the full column"}


def mobilize_case(case, threads: int = 1, speed: float | None = None, inertial: float = 1e-3,
                  on_block: Callback = None, packing: Packing | None = None, on_packing=None):
    """Fill (unless ``packing`` is given; ``on_packing(packing)`` is called with a new one),
    then the push of ``loading.direction``; returns the :class:`MobilizeTest`. The case is
    used as given (see :func:`reduced_case`)."""
    from granucol.dem.mobilize_test import mobilize_test

    if packing is None:
        p, packing = fill_case(case, "mobilize", threads=threads, on_block=on_block)
        if on_packing is not None:
            on_packing(packing)
    else:
        p = parameters(case, "mobilize")
    h = case.history
    support = case.loading.support if h.bottom == "support" else None
    start = time.perf_counter()
    result = mobilize_test(p, packing, direction=case.loading.direction,
                           top_stress=test_top_stress(case), support=support,
                           preload=h.preload, release=h.release, speed=speed,
                           inertial=inertial, threads=threads, on_block=on_block)
    result.seconds = time.perf_counter() - start  # type: ignore[attr-defined]
    return result


def mobilize_payload(result, reduced: dict | None = None) -> dict:
    p = result.params
    engine, static = result.balance_errors()
    low, high = result.band
    far = "top_weight" if result.direction == "up" else "bottom_support"
    return {
        "particles": result.packing.particles,
        "force": result.force,
        "sigma_load": result.sigma_load,
        "curve": {"displacement": result.displacement.tolist(),
                  "force": result.piston.tolist(), "wall_friction": result.wall.tolist(),
                  "far_end_force": result.top.tolist(), "slip": result.slip.tolist()},
        "inertial_number": result.inertial_number(),
        "max_overlap": result.max_overlap,
        "direction": result.direction, "held": result.held,
        "reduced": reduced is not None, "reduction": reduced,
        "unit_weight_used": p.unit_weight, "unit_weight_source": p.unit_weight_source,
        "stick_slip_band": [low, high],
        "force_max": float(result.piston.max()) if len(result.piston) else 0.0,
        "sliding": result.onset is not None,
        "weight": result.weight, "far_end": far, "far_end_force_constant": result.top_force,
        "top_force": result.top_force if result.direction == "up" else 0.0,
        "support_force": result.top_force if result.direction == "down" else 0.0,
        "speed": result.speed,
        "force_balance_error": engine, "static_balance_error": static,
        "history": result.history, "height": result.packing.height,
        "radius": p.radius, "diameter": p.diameter,
        "stiffness": p.stiffness, "timestep": result.timestep, "steps": result.steps,
        "seed": p.seed,
        "units": {"force": "N", "sigma_load": "MPa", "displacement": "mm", "speed": "mm/s",
                  "max_overlap": "fraction of the mean diameter", "height": "mm",
                  "radius": "mm", "diameter": "mm", "stiffness": "N/mm", "timestep": "s"},
    }


def speed_check(result, slow) -> dict:
    """The quasi-static check: the same packing pushed at half the speed."""
    return {"force_half_speed": slow.force, "speed_half": slow.speed,
            "inertial_number_half_speed": slow.inertial_number(),
            "speed_effect": (result.force - slow.force) / slow.force
            if slow.force else math.nan}


#: outputs of :func:`dem_mobilization` and their units (for the studies' method table)
DEM_OUTPUT_UNITS = {"force": "N", "sigma_load": "MPa", "force_max": "N",
                    "stick_slip_low": "N", "stick_slip_high": "N", "weight": "N",
                    "height": "mm", "particles": "1", "inertial_number": "1",
                    "max_overlap": "1", "static_balance_error": "1", "sliding": "1",
                    "held": "1", "reduced": "1", "seconds": "s"}


def dem_mobilization(case) -> dict[str, float]:
    """One DEM mobilization of ``case`` (fill with ``dem.seed``, history, push in
    ``loading.direction``, reduced as :func:`reduced_case` says): a dict of scalars for
    studies (:data:`DEM_OUTPUT_UNITS`). Top-level and picklable; each call opens and closes
    its own LAMMPS instance, so a Dask worker process runs one at a time."""
    run, reduction = reduced_case(case)
    result = mobilize_case(run)
    payload = mobilize_payload(result, reduction)
    keys = ("particles", "force", "sigma_load", "inertial_number", "max_overlap", "force_max",
            "weight", "height", "static_balance_error")
    out = {k: float(payload[k]) for k in keys}
    out["stick_slip_low"], out["stick_slip_high"] = (float(v) for v in payload["stick_slip_band"])
    out["sliding"] = float(payload["sliding"])
    out["held"] = float(payload["held"])
    out["reduced"] = float(reduction is not None)
    out["seconds"] = float(getattr(result, "seconds", math.nan))
    return out
