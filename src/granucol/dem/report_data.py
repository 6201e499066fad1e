"""Data of the report's "Discrete element cross-check" section, stored or recomputed.

:func:`report_data` returns, without running LAMMPS, the bundled small run
(``granucol/dem/data/report-run.json``): F_mob against L from DEM at a few
lengths with the Janssen closed forms (mu K assumed = wall.mu x K, and mu K
fitted by the DEM Janssen test), the Janssen saturation curve with its fit,
and the force-displacement curves. :func:`generate` recomputes it for any
case (``granucol report --dem``, or to refresh the stored file with
:func:`regenerate`). Units: N, mm, MPa, g.
"""

from __future__ import annotations

import json
import math
import time
from collections.abc import Sequence
from importlib import resources
from pathlib import Path

import numpy as np

from granucol import janssen as closed_form

STORED = "report-run.json"
#: the stored run: the reference tube narrowed to R = 15 mm (R/d = 2.5, about 60-180 grains),
#: pushed up with its own weight only (the thesis's upside-down test, no top weight)
STORED_OVERRIDES = {"column.radius": "15 mm", "loading.direction": "up",
                    "history.bottom": "free", "dem.max_particles": 0}
STORED_LENGTHS = (30.0, 60.0, 90.0)
STORED_INERTIAL = 5e-3


def stored_path() -> Path:
    return Path(str(resources.files("granucol.dem") / "data" / STORED))


def report_data(case=None, *, stored: bool = True, lengths: Sequence[float] | None = None,
                inertial: float = STORED_INERTIAL) -> dict:
    """The section's data: the bundled run (``stored``, no LAMMPS; ``case`` is then ignored
    and the data say which case they are of) or a new run of ``case`` at ``lengths``."""
    if stored:
        data = json.loads(stored_path().read_text())
        data["stored"] = True
        return data
    if case is None:
        raise ValueError("a case is needed to run the DEM cross-check")
    return generate(case, lengths or STORED_LENGTHS, inertial=inertial)


def janssen_forces(lengths: np.ndarray, top_stress: float, unit_weight: float, K: float,
                   mu: float, radius: float, direction: str) -> np.ndarray:
    """F_mob (N) of the Janssen law with weight (eq 6.7 generalized) at ``lengths``."""
    area = math.pi * radius**2
    return np.array([closed_form.mobilization_stress(top_stress, unit_weight, K, mu, radius,
                                                     float(L), direction) * area
                     for L in lengths])


def generate(case, lengths: Sequence[float] = STORED_LENGTHS, *,
             inertial: float = STORED_INERTIAL, janssen_stages: int = 6,
             on_block=None) -> dict:
    """Run the cross-check on ``case``: a Janssen test on the longest column, then a push at
    each of ``lengths`` (mm), each with its own packing (``dem.seed``)."""
    from granucol import dem
    from granucol.dem.params import test_top_stress

    start = time.perf_counter()
    longest = max(lengths)
    test = dem.janssen_case(case.with_overrides({"column.length": longest}),
                            stages=janssen_stages, on_block=on_block)
    jp = dem.janssen_payload(test)
    runs = []
    for length in lengths:
        result = dem.mobilize_case(case.with_overrides({"column.length": float(length)}),
                                   inertial=inertial, on_block=on_block)
        pl = dem.mobilize_payload(result)
        runs.append({k: pl[k] for k in ("particles", "force", "sigma_load", "height", "weight",
                                        "force_max", "stick_slip_band", "inertial_number",
                                        "max_overlap", "static_balance_error", "held",
                                        "sliding", "speed", "force_onset", "force_plateau",
                                        "mobilized_displacement",
                                        "wall_radial_stress_rise")}
                    | {"length": float(length), "curve": {
                        "displacement": pl["curve"]["displacement"],
                        "force": pl["curve"]["force"]}})
    p = test.params
    mu, K = p.wall_friction, p.K
    fitted_K = test.mu_K / mu if mu > 0 else math.nan
    grid = np.linspace(0.0, 1.1 * longest, 45)
    top = test_top_stress(case)
    direction = case.loading.direction
    heights = np.array(jp["curve"]["height"])
    return {
        "case": case.name, "direction": direction, "radius": p.radius, "diameter": p.diameter,
        "seed": p.seed, "unit_weight_used": p.unit_weight,
        "unit_weight_source": p.unit_weight_source, "top_stress": top,
        "inertial_number_target": inertial, "stored": False,
        "seconds": time.perf_counter() - start,
        "mobilization": runs,
        "janssen_law": {
            "length": grid.tolist(),
            "force_assumed": janssen_forces(grid, top, p.unit_weight, K, mu, p.radius,
                                            direction).tolist(),
            "force_fitted": janssen_forces(grid, top, p.unit_weight, fitted_K, mu, p.radius,
                                           direction).tolist(),
            "mu_K_assumed": mu * K, "mu_K_fitted": test.mu_K},
        "janssen_test": {
            "particles": jp["particles"], "mu_K": jp["mu_K"], "mu_K_ci": jp["mu_K_ci"],
            "janssen_length": jp["janssen_length"],
            "height": jp["curve"]["height"], "mass": jp["curve"]["mass"],
            "apparent_mass": jp["curve"]["apparent_mass"],
            "apparent_mass_fit": (np.array(jp["curve"]["mass"]) * _ratio(
                heights, test.decay_rate)).tolist(),
            "max_overlap": jp["max_overlap"], "K": jp["K"],
            "wall_friction": jp["wall_friction"], "mu_K_wall": jp["mu_K_wall"]},
        "units": {"force": "N", "sigma_load": "MPa", "length": "mm", "height": "mm",
                  "displacement": "mm", "mass": "g", "radius": "mm", "diameter": "mm",
                  "unit_weight_used": "N/mm^3", "top_stress": "MPa", "speed": "mm/s"},
    }


def _ratio(heights: np.ndarray, a: float) -> np.ndarray:
    from granucol.dem.janssen_test import ratio_model

    return ratio_model(heights, a)


def stored_case():
    from granucol.cases import load_case

    return load_case("alumina-pmma", STORED_OVERRIDES)


def regenerate(path: str | Path | None = None) -> Path:
    """Recompute the bundled run (a few minutes on one core) and write it atomically."""
    from granucol.io import atomic_path

    target = Path(path) if path is not None else stored_path()
    data = generate(stored_case(), STORED_LENGTHS)
    data["overrides"] = {k: str(v) for k, v in STORED_OVERRIDES.items()}
    target.parent.mkdir(parents=True, exist_ok=True)
    with atomic_path(target) as tmp:
        Path(tmp).write_text(json.dumps(data, indent=1, allow_nan=True) + "\n")
    return target


def figure(data: dict | None = None):
    """The section's figure (matplotlib): F_mob against L (DEM and the Janssen law with mu K
    assumed and fitted), the Janssen saturation curve, the force-displacement curves."""
    import matplotlib.pyplot as plt

    data = report_data() if data is None else data
    fig, (ax_l, ax_j, ax_u) = plt.subplots(1, 3, figsize=(12, 3.6), layout="constrained")
    law = data["janssen_law"]
    ax_l.plot(law["length"], law["force_assumed"], "k--",
              label=f"Janssen, mu K = {law['mu_K_assumed']:.3f} (assumed)")
    ax_l.plot(law["length"], law["force_fitted"], "k-",
              label=f"Janssen, mu K = {law['mu_K_fitted']:.3f} (DEM Janssen test)")
    runs = data["mobilization"]
    heights = [r["height"] for r in runs]
    forces = [r["force"] for r in runs]
    bands = np.array([r["stick_slip_band"] for r in runs], float).T
    ax_l.errorbar(heights, forces, yerr=[np.subtract(forces, bands[0]).clip(0),
                                         np.subtract(bands[1], forces).clip(0)],
                  fmt="o", color="C3", capsize=3, label="DEM (stick-slip band)")
    ax_l.set(xlabel="column length L [mm]", ylabel="F_mob [N]")
    ax_l.legend(fontsize="small")
    test = data["janssen_test"]
    ax_j.plot(test["height"], test["mass"], "k:", label="mass")
    ax_j.plot(test["height"], test["apparent_mass"], "o", color="C0", label="DEM apparent mass")
    order = np.argsort(test["height"])
    ax_j.plot(np.array(test["height"])[order], np.array(test["apparent_mass_fit"])[order],
              "C0-", label=f"fit, lambda = {test['janssen_length']:.3g} mm")
    ax_j.set(xlabel="fill height [mm]", ylabel="mass [g]")
    ax_j.legend(fontsize="small")
    for r in runs:
        ax_u.plot(r["curve"]["displacement"], r["curve"]["force"],
                  label=f"L = {r['height']:.0f} mm")
    ax_u.set(xlabel="piston displacement [mm]", ylabel="piston force [N]")
    ax_u.legend(fontsize="small")
    source = "stored run" if data.get("stored") else "this run"
    fig.suptitle(f"DEM cross-check ({source}): R = {data['radius']:g} mm, "
                 f"d = {data['diameter']:g} mm, pushed {data['direction']}", fontsize="medium")
    return fig


if __name__ == "__main__":  # python -m granucol.dem.report_data: refresh the stored run
    print(regenerate())
