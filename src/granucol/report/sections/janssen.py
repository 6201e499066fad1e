"""The Janssen section: eqs 2.12-2.14, Figs 2.9, 6.20 and 6.21 (Janssen lines)."""

from __future__ import annotations

import numpy as np

from granucol.cases import Case
from granucol.report.model import Row, Section, fmt


def janssen_section(case: Case, quick: bool = False) -> Section:
    from granucol import janssen
    from granucol.mobilization import janssen_curves, janssen_mobilization
    from granucol.plots import janssen as jplots

    ds = janssen.profile(case)
    column = janssen.column_from_case(case)
    sec = Section(
        "Janssen's analysis",
        f"K = {column.K:.4f} ({case.janssen.K}), mu = {case.wall.mu:g}, "
        f"R = {case.column.radius:g} mm, L = {case.column.length:g} mm, "
        f"surcharge {case.loading.surcharge:g} MPa (eqs 2.12-2.14).",
    )
    sec.figures.append(("Fig 2.9: Janssen stresses along the depth", jplots.stress_profile(ds)))
    supports, vs_s, lengths, vs_l = janssen_curves(case, [0.002, 0.006, 0.010],
                                                   np.linspace(0.0, 250.0, 51))
    sec.figures.append(("Fig 6.20 (Janssen line): mobilization stress vs support stress",
                        jplots.mobilization_lines(supports, vs_s, "support stress [MPa]",
                                                  f"L = {case.column.length:g} mm")))
    sec.figures.append(("Fig 6.21 (Janssen line): mobilization stress vs column length",
                        jplots.mobilization_lines(lengths, vs_l, "column length [mm]",
                                                  f"support {case.loading.support:g} MPa")))
    result = janssen_mobilization(case)
    sec.tables.append((
        "Mobilization (eq 6.7)", ["support [MPa]", "sigma_load [MPa]", "force [N]"],
        [[fmt(s), fmt(v), fmt(v * column.area)] for s, v in zip(supports, vs_s, strict=True)],
    ))
    thesis = {0.010: "0.0388", 0.006: "0.0233", 0.002: "0.0078"}
    if case.column.length == 150.0 and case.wall.mu == 0.36 and case.column.radius == 37.5:
        for s, v in zip(supports, vs_s, strict=True):
            sec.rows.append(Row("Fig 6.18", f"Janssen sigma_load, support {s:g} MPa",
                                thesis[float(s)], fmt(v)))
    sec.text += (f" Mobilization of this case: sigma_load = {fmt(result.sigma_load)} MPa, "
                 f"F = {fmt(result.force)} N.")
    return sec
