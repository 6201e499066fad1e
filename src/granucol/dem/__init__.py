"""Discrete element cross-check on LAMMPS (GRANULAR package): the column as grains.

``fill`` pours a packing, ``janssen`` runs the classic Janssen test and fits
mu K, ``mobilize`` pushes the column from the bottom (thesis Fig 4.14) or the top. Every entry
point takes a validated :class:`granucol.cases.Case`; :func:`janssen_case` and
:func:`mobilize_case` return typed results (:class:`JanssenTest`, :class:`MobilizeTest`,
:mod:`granucol.results`) whose ``to_dict()`` is the command's JSON;
:func:`dem_mobilization` is the one function a study calls (a dict of scalars per
packing seed). LAMMPS is optional (``granucol[dem]``):
without it every entry point raises :class:`LammpsMissing`, an
:class:`~granucol.errors.InputError` whose message is the install line.
"""

from __future__ import annotations

import math
import time
from collections.abc import Callable

from granucol._lazy import lazy_names
from granucol.dem.column import Packing, Sample
from granucol.dem.engine import INSTALL_HINT, LammpsMissing, available, load_lammps
from granucol.dem.params import DemParameters, parameters, test_top_stress

__all__ = ["INSTALL_HINT", "JanssenTest", "LammpsMissing", "MobilizeTest", "Packing", "Sample",
           "available", "dem_mobilization", "fill_case", "janssen_case", "janssen_payload",
           "mobilize_case", "mobilize_payload", "parameters", "reduced_case", "speed_check",
           "DEM_OUTPUT_UNITS", "REDUCE_PARTICLES"]

Callback = Callable[[Sample], None] | None

# the result classes, imported on first use (their modules import scipy; granucol._lazy)
__getattr__, __dir__ = lazy_names(
    __name__, {"janssen_test": ["JanssenTest"], "mobilize_test": ["MobilizeTest"]}
)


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
    result.seconds = time.perf_counter() - start
    return result


def janssen_payload(result) -> dict:
    """The JSON of ``dem janssen`` (``result.to_dict()``, :class:`JanssenTest`)."""
    return result.to_dict()


#: the grains a column is reduced to with ``--reduce`` when dem.max_particles is 0
REDUCE_PARTICLES = 800


def reduced_case(case, reduce: bool = False):
    """The case ``dem mobilize`` runs and what was reduced. By default the case's own
    column (R, L, ``dem.diameter``), never reduced; a smaller column only when asked:
    ``dem.max_particles`` > 0, or ``reduce`` (``--reduce``: to ``dem.max_particles``, or
    :data:`REDUCE_PARTICLES` grains when that is 0). A column whose estimated grain count
    exceeds the limit is then scaled down geometrically (R and L by the same factor) to
    that count. Kept: L/R and so the Janssen exponent 2 mu K L / R, the grains, the
    friction, the stresses (support, preload); reduced: R/d and the weight term
    gamma R / (2 mu K). ``None`` when nothing was reduced (the run is then the case's
    column; its force is the case's). A reduced run's force is another tube's: the result
    reports it as ``reduced_column_force`` (:mod:`granucol.dem.mobilize_result`)."""
    from granucol.dem.limits import check_width
    from granucol.dem.packing import grains_for

    check_width(case)  # before scaling R down, which would only make it worse
    limit = case.dem.max_particles or (REDUCE_PARTICLES if reduce else 0)
    p = parameters(case, "fill")
    estimate = grains_for(p, case.column.length)
    if limit == 0 or estimate <= limit:
        return case, None
    scale = (limit / estimate) ** (1.0 / 3.0)
    radius = round(case.column.radius * scale, 1)
    length = round(case.column.length * radius / case.column.radius, 1)
    reduced = case.with_overrides({"column.radius": radius, "column.length": length})
    q = parameters(reduced, "fill")
    asked = (f"dem.max_particles = {limit}" if case.dem.max_particles
             else f"--reduce ({limit} grains)")
    return reduced, {"column.radius": [case.column.radius, radius],
                     "column.length": [case.column.length, length],
                     "scale": radius / case.column.radius,
                     "particles_estimated": [estimate, grains_for(q, length)],
                     "kept": "L/R (2 mu K L / R), grains, friction, stresses",
                     "reason": f"more than {limit} grains, reduced as asked ({asked}); "
                               "without --reduce and with dem.max_particles = 0 (the "
                               "default) the case's column runs"}


def mobilize_case(case, threads: int = 1, speed: float | None = None,
                  inertial: float | None = None, on_block: Callback = None,
                  packing: Packing | None = None, on_packing=None):
    """Fill (unless ``packing`` is given; ``on_packing(packing)`` is called with a new one),
    then the push of ``loading.direction`` (at ``speed``, else at the inertial number
    ``inertial``, else the case's ``dem.inertial_number``); returns the
    :class:`MobilizeTest`. The case is used as given (see :func:`reduced_case`)."""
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
                           inertial=case.dem.inertial_number if inertial is None else inertial,
                           threads=threads, on_block=on_block)
    result.seconds = time.perf_counter() - start
    return result


def mobilize_payload(result, reduced: dict | None = None) -> dict:
    """The JSON of ``dem mobilize`` for ``result`` run on a case reduced as ``reduced`` says
    (:func:`reduced_case`): ``result.to_dict()`` with ``reduction = reduced``."""
    import dataclasses

    return dataclasses.replace(result, reduction=reduced).to_dict()


def speed_check(result, slow) -> dict:
    """The quasi-static check: the same packing pushed at half the speed."""
    return {"force_half_speed": slow.force, "speed_half": slow.speed,
            "inertial_number_half_speed": slow.inertial_number(),
            "speed_effect": (result.force - slow.force) / slow.force
            if slow.force else math.nan}


def push_mu_k(payload: dict) -> float:
    """The effective mu K of one push (:func:`granucol.janssen.effective_mu_k`): the constant-K
    Janssen column of the packing's height, radius and unit weight that needs the push's
    F_mob (``payload`` a ``dem mobilize`` JSON; its far-end load the top weight or the
    support). NaN for a column that did not slide."""
    from granucol.janssen import effective_mu_k

    if not payload.get("sliding") or payload.get("sigma_load") is None:
        return math.nan
    area = math.pi * payload["radius"] ** 2
    far = payload["far_end_force_constant"] / area
    return effective_mu_k(payload["sigma_load"], far, payload["unit_weight_used"],
                          payload["radius"], payload["height"], payload["direction"])


#: outputs of :func:`dem_mobilization` and their units (for the studies' method table)
DEM_OUTPUT_UNITS = {"force": "N", "reduced_column_force": "N", "force_onset": "N",
                    "sigma_load": "MPa", "force_max": "N", "force_plateau": "1",
                    "wall_radial_stress_rise": "1", "stick_slip_low": "N",
                    "stick_slip_high": "N", "weight": "N", "height": "mm", "particles": "1",
                    "inertial_number": "1", "max_overlap": "1", "static_balance_error": "1",
                    "sliding": "1", "held": "1", "reduced": "1", "seconds": "s",
                    "K_before": "1", "packing_fraction": "1", "coordination_number": "1",
                    "mu_K_effective": "1"}


def dem_mobilization(case) -> dict[str, float]:
    """One DEM mobilization of ``case`` (fill with ``dem.seed``, history, push in
    ``loading.direction``, reduced only as :func:`reduced_case` says): a dict of scalars
    for studies (:data:`DEM_OUTPUT_UNITS`; ``force`` nan and ``reduced_column_force`` the
    force of a reduced column). Top-level and picklable; each call opens and closes its own
    LAMMPS instance, so a Dask worker process runs one at a time."""
    run, reduction = reduced_case(case)
    result = mobilize_case(run)
    result.reduction = reduction
    payload = result.to_dict()
    keys = ("particles", "sigma_load", "inertial_number", "max_overlap", "force_max",
            "weight", "height", "static_balance_error", "force_onset",
            "wall_radial_stress_rise")
    out = {k: math.nan if payload[k] is None else float(payload[k]) for k in keys}
    out["force"] = math.nan if reduction is not None else float(result.force)
    out["reduced_column_force"] = float(result.force) if reduction is not None else math.nan
    out["stick_slip_low"], out["stick_slip_high"] = (float(v) for v in payload["stick_slip_band"])
    for flag in ("sliding", "held", "force_plateau"):
        out[flag] = float(payload[flag])
    before = payload["wall_stress_profile"].get("before", {})
    out["K_before"] = math.nan if before.get("K") is None else float(before["K"])
    for key in ("packing_fraction", "coordination_number"):
        out[key] = math.nan if payload.get(key) is None else float(payload[key])
    out["mu_K_effective"] = push_mu_k(payload)
    out["reduced"] = float(reduction is not None)
    out["seconds"] = float(getattr(result, "seconds", math.nan))
    return out
