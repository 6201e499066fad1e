"""The discrete element section: the column as grains (LAMMPS) against Janssen and the FEM.

By default the DEM data are the small run bundled with granucol
(:func:`granucol.dem.report_data.report_data`, no LAMMPS needed, seconds); ``full=True``
(``granucol report --dem``) runs the cross-check on the report's case, reduced as
``granucol dem mobilize`` reduces it. The FEM counterparts are computed in this run, at
the heights the grains settled to, on coarse meshes.
"""

from __future__ import annotations

import math

from granucol.cases import Case
from granucol.report.model import Row, Section, fmt

#: the fractions of the (reduced) column length of the full cross-check
FULL_FRACTIONS = (0.5, 0.75, 1.0)
FEM_MESH_NR = 6
FEM_ELEMENT_HEIGHT = 5.0  # mm: nz = L / 5 (at least 8)


def _fem_case(base: Case, data: dict, height: float, model: str) -> Case:
    """The continuum column of a DEM run: same tube, height, unit weight and far end."""
    over: dict = {"column.length": height, "column.radius": data["radius"],
                  "material.model": model, "material.unit_weight": data["unit_weight_used"],
                  "loading.direction": data["direction"], "mesh.nr": FEM_MESH_NR,
                  "mesh.nz": max(8, round(height / FEM_ELEMENT_HEIGHT))}
    if data["direction"] == "up":  # the DEM's dead load on top is the FE support stress
        over.update({"history.bottom": "support", "history.preload": 0.0,
                     "loading.support": data["top_stress"]})
    return base.with_overrides(over)


def _fem_forces(base: Case, data: dict, heights: list[float], models: list[str]) -> dict:
    from granucol.errors import ConvergenceError
    from granucol.mobilization import fem_mobilization

    out: dict[str, list[float]] = {}
    for model in models:
        values = []
        for h in heights:
            try:
                values.append(fem_mobilization(_fem_case(base, data, h, model)).force)
            except ConvergenceError:
                values.append(math.nan)
        out[model] = values
    return out


def _full_data(case: Case) -> tuple[dict, Case, dict | None]:
    from granucol import dem
    from granucol.dem.report_data import report_data

    run, reduction = dem.reduced_case(case, reduce=True)  # minutes, not hours
    lengths = [round(f * run.column.length, 1) for f in FULL_FRACTIONS]
    return report_data(run, stored=False, lengths=lengths), run, reduction


def _source(data: dict, reduction: dict | None) -> str:
    """Where the DEM numbers come from (the stored run, or this run and its reduction)."""
    if data.get("stored"):
        over = ", ".join(f"{k} = {v}" for k, v in data.get("overrides", {}).items())
        return (f"The DEM numbers are the small run stored with granucol (case '{data['case']}'"
                f" with {over}; computed once in {data['seconds']:.0f} s; no LAMMPS needed "
                "here), not a run of this report's case: `granucol report --dem` runs the "
                "cross-check on the case (minutes to an hour).")
    source = (f"The DEM numbers were computed in this run on the case '{data['case']}' "
              f"({data['seconds']:.0f} s)")
    if reduction:
        source += (f", reduced to R = {reduction['column.radius'][1]:g} mm, L = "
                   f"{reduction['column.length'][1]:g} mm ({reduction['reason']}; kept: "
                   f"{reduction['kept']})")
    return source + "."


def _ratios(values) -> str:
    return ", ".join("n/a" if not math.isfinite(q) else f"{q:.2f}" for q in values)


def _band_note(runs: list[dict]) -> str:
    """What the stick-slip band is beside F_mob, and the DEM points inside their own band."""
    inside = []
    for r in runs:
        low, high = r["stick_slip_band"]
        force = r["force"]
        if math.isfinite(low) and math.isfinite(high) and force < high:
            inside.append(f"L = {r['height']:.0f} mm (F_mob {force:.3g} N within its band "
                          f"{low:.3g}-{high:.3g} N)")
    note = (" F_mob of the grains is the largest piston force up to where the force stopped "
            "rising (no rise above 2 % over the next 0.5 d of push); the stick-slip band is "
            "the 5-95 % range of the force after the onset of continuous sliding, a different "
            "quantity: F_mob, the largest output average, lies at or above the band's top, "
            "the force at the onset within it or below.")
    if inside:
        note += " Here F_mob lies within the band at " + "; ".join(inside) + "."
    return note


def _text(data: dict, reduction: dict | None, heights: list[float], ratio_assumed: list,
          fem: dict[str, list[float]]) -> str:
    law, test = data["janssen_law"], data["janssen_test"]
    direction, top, gamma = data["direction"], data["top_stress"], data["unit_weight_used"]
    forces = [r["force"] for r in sorted(data["mobilization"], key=lambda r: r["height"])]
    ratio_fem = {m: [f / v for f, v in zip(forces, fem[m], strict=True)] for m in fem}
    return (
        f"{_source(data, reduction)} Tube R = {data['radius']:g} mm, grains d = "
        f"{data['diameter']:g} mm, pushed {direction}, {top:g} MPa on the far end "
        f"({'top weight' if direction == 'up' else 'bottom support'}); bulk density "
        f"{gamma / 9.80665 * 1e6:.3g} g/cm^3, {data['unit_weight_source']}. The DEM "
        f"Janssen test gives mu K = {test['mu_K']:.3f} [{test['mu_K_ci'][0]:.3f}, "
        f"{test['mu_K_ci'][1]:.3f}] (Janssen length {test['janssen_length']:.3g} mm, "
        f"{test['particles']} grains) against mu K = {law['mu_K_assumed']:.3f} assumed "
        "(wall mu x K). F_mob of the grains is " + _ratios(ratio_assumed)
        + " x the Janssen law with weight and the assumed mu K at L = "
        + ", ".join(f"{h:.0f}" for h in heights) + " mm, and "
        + "; ".join(f"{_ratios(ratio_fem[m])} x the FEM ({m}, computed here at the same "
                    "heights, tube, weight and far end, coarse mesh)" for m in fem)
        + "."
        + _band_note(sorted(data["mobilization"], key=lambda r: r["height"]))
        + (" No support stress anywhere: the weight alone loads the column, for the grains "
           "and for the continua." if top == 0 else "")
        + "".join(f" The FEM ({m}) did not converge at L = "
                  + ", ".join(f"{h:.0f}" for h, f in zip(heights, fem[m], strict=True)
                              if not math.isfinite(f)) + " mm (n/a)."
                  for m in fem if not all(math.isfinite(f) for f in fem[m])))


def dem_section(case: Case, quick: bool = False, full: bool = False) -> Section:
    from granucol.dem.report_data import janssen_forces, report_data, stored_case
    from granucol.plots import dem as dplots

    if full:
        data, base, reduction = _full_data(case)
    else:
        data, base, reduction = report_data(), stored_case(), None
    runs = sorted(data["mobilization"], key=lambda r: r["height"])
    law = data["janssen_law"]
    heights = [r["height"] for r in runs]
    mu = base.wall.mu
    janssen = {name: janssen_forces(heights, data["top_stress"], data["unit_weight_used"],
                                    law[f"mu_K_{name}"] / mu, mu, data["radius"],
                                    data["direction"]) for name in ("assumed", "fitted")}
    models = list(dict.fromkeys(["elastic", base.material.model]))
    fem = _fem_forces(base, data, heights, models)
    ratio_assumed = [r["force"] / a for r, a in zip(runs, janssen["assumed"], strict=True)]
    sec = Section("Discrete element cross-check (LAMMPS, section 7.3)",
                  _text(data, reduction, heights, ratio_assumed, fem))
    header = ["L [mm]", "grains", "DEM F_mob [N]", "stick-slip band [N]",
              "Janssen, mu K assumed [N]", "Janssen, mu K fitted [N]"]
    header += [f"FEM {m} [N]" for m in models] + ["DEM / Janssen assumed"]
    body = []
    for i, r in enumerate(runs):
        low, high = r["stick_slip_band"]
        body.append([f"{r['height']:.1f}", str(r["particles"]), fmt(r["force"], 4),
                     f"{low:.3g}-{high:.3g}", fmt(float(janssen["assumed"][i]), 4),
                     fmt(float(janssen["fitted"][i]), 4)]
                    + [fmt(fem[m][i], 4) for m in models] + [f"{ratio_assumed[i]:.2f}"])
    sec.tables.append(("F_mob against L: DEM, Janssen with weight, FEM", header, body))
    fem_lines = {f"FEM ({m}, this run)": (heights, fem[m]) for m in models}
    sec.figures += [
        ("F_mob against L: DEM (dots: F_mob, the largest force up to where it stopped "
         "rising; bars: the stick-slip band, 5-95 % of the force after the onset of sliding, "
         "below the dot), Janssen with weight (mu K assumed and fitted), FEM",
         dplots.force_vs_length(runs, law, fem_lines)),
        ("Janssen saturation curve of the grains",
         dplots.janssen_saturation(data["janssen_test"])),
        ("DEM force-displacement curves", dplots.force_displacement(runs, data["direction"]))]
    if not data.get("stored"):  # only numbers computed in this run enter the table
        sec.rows.append(Row("6.3.3", f"measured / predicted F_mob; ours: DEM / Janssen with "
                            f"weight (mu K assumed) at L = {heights[-1]:.0f} mm", "3 to 5",
                            f"{ratio_assumed[-1]:.2f}"))
    return sec
