"""Coarse graining of the DEM: the case's column at several grain diameters, several packings
at each, and what the numbers extrapolate to at the material's own grains.

The DEM runs grains larger than the real ones (6 mm against the 1.85 mm alumina spheres of
the thesis, section 4.1) because the cost grows as the grain count over the time step,
about d^-4 at a fixed overlap target. What coarse grains keep and what they do not is in
docs/dem.md ("Coarse graining"); this study measures, rather than argues, how the numbers
a user reads move with d at the case's tube (R / d the variable):

- ``mu_K_effective``: the mu K of the constant-K Janssen column that needs the push's F_mob
  (:func:`granucol.dem.push_mu_k`), the number that carries the DEM's force to any length;
- ``force`` (F_mob where the force stopped rising) and ``force_onset``;
- ``wall_radial_stress_rise``: the wall's radial stress at the onset over that before the
  push (the DEM's dilating wall);
- ``K_before``: sigma_r(wall) / sigma_z before the push (the fill's lateral ratio);
- ``packing_fraction``, ``coordination_number``.

Each (diameter, seed) pair is one sample of the study machinery
(:func:`granucol.studies.running.run_study`, method ``dem``): stored and resumed from a
folder, run on forked processes, Dask, or one after the other.

The extrapolation (:func:`extrapolate`) is an ordinary least-squares line in d through
every sample (each packing one point, so the seed scatter is the noise): the coarse-graining
error of a wall-bounded packing is, to first order, that of the layer of about one grain
diameter at the wall, whose share of the section is 2 d / R. Its value at
``dem.real_diameter`` comes with the standard error of the prediction and the 95 % interval
(Student t, n - 2 degrees of freedom); the slope's own interval says whether d matters at
all within the scatter. A line through two or three diameters cannot show curvature: the
interval is that of the line, not of the model.
"""

from __future__ import annotations

import math
from collections.abc import Callable, Sequence
from pathlib import Path
from typing import Any

import numpy as np

from granucol.errors import InputError

#: the grain diameters of the study (mm)
DIAMETERS = (6.0, 4.5, 3.0)
#: the numbers extrapolated, and their units
QUANTITIES: dict[str, str] = {
    "mu_K_effective": "1",
    "force": "N",
    "force_onset": "N",
    "wall_radial_stress_rise": "1",
    "K_before": "1",
    "packing_fraction": "1",
    "coordination_number": "1",
}
#: what a sample keeps besides the quantities
KEPT = ("particles", "seconds", "sigma_load", "weight", "height", "force_plateau", "held",
        "sliding", "stick_slip_low", "stick_slip_high", "inertial_number", "max_overlap")


def study_samples(case, diameters: Sequence[float], seeds: int):
    """One :class:`~granucol.studies.samples.Sample` per (diameter, seed): overrides
    ``dem.diameter`` and ``dem.seed`` (``dem.seed``, ``dem.seed + 1``, ...). The finest
    grains first: the longest samples start first, so that the cores are not left waiting
    for one of them at the end."""
    from granucol.studies.samples import Sample

    check_seeds(seeds)
    check_diameters(case, diameters)
    pairs = [(float(d), case.dem.seed + k) for d in sorted(diameters) for k in range(seeds)]
    return [Sample(i, {"dem.diameter": d, "dem.seed": s}, 0) for i, (d, s) in enumerate(pairs)]


def check_seeds(seeds: int) -> int:
    if not 1 <= seeds <= 100:
        raise InputError(f"must lie in [1, 100], got {seeds}", field="seeds")
    return seeds


def check_diameters(case, diameters: Sequence[float], limits: bool = True) -> None:
    """At least two distinct diameters, each one whose grains fit the tube and (``limits``)
    within dem.grain_limit and the memory; refused before any work."""
    from granucol.dem.limits import check_run, check_width

    values = [float(d) for d in diameters]
    if len(set(values)) < 2:
        raise InputError(f"needs at least two different diameters, got {values}",
                         field="diameters")
    if any(not (d > 0 and math.isfinite(d)) for d in values):
        raise InputError(f"must be > 0, got {values}", field="diameters")
    for d in values:
        one = case.with_overrides({"dem.diameter": d})
        if limits:
            check_run(one, "mobilize", f"dem coarse-grain at d = {d:g} mm")
        else:
            check_width(one)


def extrapolate(diameters: Sequence[float], values: Sequence[float], target: float) -> dict:
    """The least-squares line value = a + b d through the finite samples, at d = ``target``:
    the value, its standard error and 95 % interval (Student t, n - 2 degrees of freedom),
    the slope b with its 95 % interval, and the residual standard deviation. With fewer than
    three samples, or one diameter, the line is not determined: NaN, with the reason."""
    from scipy import stats

    d = np.asarray(diameters, float)
    v = np.asarray(values, float)
    keep = np.isfinite(d) & np.isfinite(v)
    d, v = d[keep], v[keep]
    n = len(v)
    nan = math.nan
    empty = {"value": nan, "standard_error": nan, "ci95": [nan, nan], "slope": nan,
             "slope_ci95": [nan, nan], "residual_std": nan, "samples": n, "target": target}
    if n < 3 or len(np.unique(d)) < 2:
        return {**empty, "note": "fewer than three samples or one diameter: no line"}
    fit = stats.linregress(d, v)
    slope, intercept, se_slope = float(fit.slope), float(fit.intercept), float(fit.stderr)
    sxx = float(((d - d.mean()) ** 2).sum())
    s = se_slope * math.sqrt(sxx)  # the residual standard deviation, n - 2 degrees of freedom
    t = float(stats.t.ppf(0.975, n - 2))
    value = intercept + slope * target
    se = s * math.sqrt(1.0 / n + (target - d.mean()) ** 2 / sxx)
    return {"value": value, "standard_error": se, "ci95": [value - t * se, value + t * se],
            "slope": slope, "slope_ci95": [slope - t * se_slope, slope + t * se_slope],
            "residual_std": s, "samples": n, "target": target,
            "note": "least-squares line in d through every packing"}


def rolling_friction(study: dict) -> float:
    """The rolling resistance a study's grains had (its JSON's ``rolling_friction``, or its
    overrides' for a study stored before that key; 0: smooth spheres)."""
    value = study.get("rolling_friction")
    if value is None:
        value = study.get("overrides", {}).get("dem.rolling_friction", 0.0)
    return float(value)


def per_diameter(rows: Sequence[dict]) -> list[dict]:
    """The seed scatter at each diameter (:func:`granucol.dem.seeds.spread` of each
    quantity), largest diameter first."""
    from granucol.dem.seeds import spread

    out = []
    for d in sorted({r["diameter"] for r in rows}, reverse=True):
        at = [r for r in rows if r["diameter"] == d]
        out.append({"diameter": d, "seeds": [r["seed"] for r in at],
                    "particles": spread([r["particles"] for r in at])["mean"],
                    "seconds": float(sum(r["seconds"] for r in at)),
                    **{q: spread([r[q] for r in at]) for q in QUANTITIES}})
    return out


def sample_rows(result) -> list[dict]:
    """One row per finished sample: its diameter, seed, the quantities and what is kept."""
    rows = []
    for sample, record in zip(result.samples, result.outputs, strict=True):
        if not record.get("ok"):
            continue
        outputs = record["outputs"]
        rows.append({"diameter": float(sample.overrides["dem.diameter"]),
                     "seed": int(sample.overrides["dem.seed"]),
                     **{k: outputs.get(k, math.nan) for k in (*QUANTITIES, *KEPT)}})
    return rows


def failures(result) -> list[dict]:
    return [{"diameter": s.overrides["dem.diameter"], "seed": s.overrides["dem.seed"],
             "error": r.get("error", "not run")}
            for s, r in zip(result.samples, result.outputs, strict=True) if not r.get("ok")]


def summarize(case, rows: Sequence[dict]) -> dict:
    """Per diameter, the seed scatter; per quantity, the line through every packing and its
    value at the case's ``dem.real_diameter``; the real grains' cost."""
    from granucol.dem.limits import cost

    target = float(case.dem.real_diameter)
    lines = {q: extrapolate([r["diameter"] for r in rows], [r[q] for r in rows], target)
             for q in QUANTITIES}
    real = cost(case.with_overrides({"dem.diameter": target}), "mobilize")
    return {"per_diameter": per_diameter(rows), "extrapolation": lines,
            "real_grains": {"diameter": target, "grains": real["grains"],
                            "steps": real["steps"], "core_hours": real["core_hours"]}}


def study_cost(case, diameters: Sequence[float], seeds: int,
               workers: int | None = None) -> dict:
    """What the study would cost, run nothing (:func:`granucol.dem.limits.cost` of each
    diameter's column: the grains, the steps and the core-hours of a sample, an upper bound
    for the push; times ``seeds``), and the wall hours on ``workers`` processes (default: the
    cores) when the samples spread evenly."""
    from granucol.dem.limits import cost
    from granucol.studies.executors import default_workers

    check_seeds(seeds)
    check_diameters(case, diameters, limits=False)  # a dry run prices what the limit refuses
    rows = []
    for d in sorted({float(x) for x in diameters}, reverse=True):
        one = cost(case.with_overrides({"dem.diameter": d}), "mobilize")
        rows.append({"diameter": d, "grains": one["grains"], "steps": one["steps"],
                     "core_hours_per_sample": one["core_hours"],
                     "core_hours": one["core_hours"] * seeds})
    total = float(sum(r["core_hours"] for r in rows))
    n = workers or default_workers()
    return {"dry_run": True, "samples": len(rows) * seeds, "seeds": seeds,
            "per_diameter": rows, "core_hours": total, "workers": n,
            "wall_hours": total / n,
            "units": {"diameter": "mm", "core_hours": "h of one core at the measured rates "
                      "(the push at its full travel: an upper bound)"}}


def coarse_graining(
    case,
    diameters: Sequence[float] = DIAMETERS,
    seeds: int = 2,
    *,
    store: str | Path | None = None,
    executor: str = "auto",
    workers: int | None = None,
    on_progress: Callable[[int, int], None] | None = None,
    on_note: Callable[[str], None] | None = None,
) -> dict:
    """Run the study on ``case`` (its R, L, direction, history; never reduced) and return
    its JSON: the inputs, every sample, the per-diameter scatter, the extrapolation."""
    from granucol.studies.running import run_study

    if case.dem.max_particles:
        raise InputError("the study runs the case's own column: set it to 0",
                         field="dem.max_particles")
    samples = study_samples(case, diameters, seeds)
    result = run_study("coarse-graining", "dem", case, samples, store=store,
                       executor=executor, workers=workers, on_progress=on_progress,
                       on_note=on_note)
    rows = sample_rows(result)
    return {
        "case": case.name,
        "radius": case.column.radius,
        "length": case.column.length,
        "direction": case.loading.direction,
        "inertial_number": case.dem.inertial_number,
        "particle_friction": case.dem.particle_friction,
        "rolling_friction": case.dem.rolling_friction,
        "diameters": [float(d) for d in diameters],
        "seeds": seeds,
        "real_diameter": float(case.dem.real_diameter),
        "samples": rows,
        "failed": failures(result),
        **summarize(case, rows),
        "executor": result.executor,
        "units": {"force": "N", "force_onset": "N", "diameter": "mm", "radius": "mm",
                  "length": "mm", "seconds": "s", "core_hours": "h of one core"},
    }


# ------------------------------------------------------------------ the stored studies
#: the report's stored study: the reference tube (R = 37.5 mm), shortened to L = 37.5 mm so
#: that 3 mm grains (about 6,000) run here, pushed up with no top weight
STORED_OVERRIDES = {"column.length": "37.5 mm", "loading.direction": "up",
                    "history.bottom": "free", "dem.inertial_number": 0.005}
#: the rolling resistance whose triaxial test gives the case's 37 deg (0.51-0.58 within the
#: 500-grain sample's scatter, docs/dem.md): the middle of that range
CALIBRATED_ROLLING = 0.55
#: the stored studies by name: smooth spheres, and grains with the case's friction angle
STORED = {
    "smooth": ("coarse-graining.json", STORED_OVERRIDES),
    "rolling": ("coarse-graining-rolling.json",
                {**STORED_OVERRIDES, "dem.rolling_friction": CALIBRATED_ROLLING}),
}
STORED_SEEDS = 3


def stored_path(name: str = "smooth") -> Path:
    return Path(__file__).with_name("data") / STORED[name][0]


def stored_study(name: str = "smooth") -> dict[str, Any] | None:
    """A stored study (``name`` a key of :data:`STORED`; regenerated by ``python -m
    granucol.studies.coarse_graining NAME [STORE]``), or None where it has not been
    generated."""
    import json

    path = stored_path(name)
    return json.loads(path.read_text()) if path.exists() else None


def regenerate(name: str = "smooth", path: str | Path | None = None,
               store: str | Path | None = None, diameters: Sequence[float] = DIAMETERS,
               seeds: int = STORED_SEEDS) -> Path:
    """Run the stored study ``name`` on the reference case and write it (atomically)."""
    import time

    from granucol.cases import load_case
    from granucol.io import write_json

    overrides = STORED[name][1]
    case = load_case("alumina-pmma", overrides)
    start = time.perf_counter()
    payload = coarse_graining(case, diameters, seeds, store=store,
                              on_note=lambda line: print(line, flush=True))
    payload["overrides"] = dict(overrides)
    payload["seconds"] = time.perf_counter() - start
    target = Path(path) if path is not None else stored_path(name)
    write_json(target, payload)
    return target


if __name__ == "__main__":  # pragma: no cover - the stored studies' generator
    import sys

    args = sys.argv[1:]
    print(regenerate(args[0] if args else "smooth", store=args[1] if len(args) > 1 else None))
