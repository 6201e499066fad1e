"""The mobilization section: the force by FEM against Janssen (section 6.3)."""

from __future__ import annotations

from granucol.cases import Case
from granucol.report.model import Row, Section, fmt, mesh_text


def mobilization_section(case: Case, quick: bool = False) -> Section:
    from granucol import figure_data, mobilization
    from granucol.plots import janssen as jplots
    from granucol.plots import mobilization as mplots

    c = case.with_overrides({"mesh.nr": 15, "mesh.nz": 25}) if quick else case
    supports = (0.002, 0.006, 0.010)
    results = {s: mobilization.fem_mobilization(c.with_overrides({"loading.support": s}))
               for s in supports}
    ref = results[0.010]
    janssen_values = {s: mobilization.janssen_mobilization(
        c.with_overrides({"loading.support": s})).sigma_load for s in supports}
    sec = Section(
        "Mobilization force by FEM (section 6.3, Figs 6.16-6.21, 4.16)",
        f"Material '{ref.material}', mesh {ref.mesh[0]} x {ref.mesh[1]}, rigid platen driven by "
        "displacement, constant bottom support, exact Coulomb wall; onset of rigid sliding "
        f"located by bisection. Force balance at the onset {ref.force_balance_error:.1e}.",
    )
    sec.meshes.append(("Mobilization force by FEM", mesh_text(
        ref.mesh[0], ref.mesh[1], c.mesh.element, c.mesh.integration)))
    figures = mplots.fem_figures(ref, figure_data.janssen_reference(
        c.with_overrides({"loading.support": 0.010})))
    captions = {"fig6_18_loading_surface.png": "Fig 6.18: axial stress over the loading surface",
                "fig6_19_wall_shear.png": "Fig 6.19: wall shear along the depth",
                "fig4_16_load_displacement.png": "Fig 4.16: load-displacement curves"}
    for name, fig in figures.items():
        sec.figures.append((captions[name], fig))
    sec.figures.append(("Fig 6.20: mobilization stress vs support stress (FEM points, Janssen "
                        "line)", jplots.mobilization_lines(
                            list(supports), [janssen_values[s] for s in supports],
                            "support stress [MPa]", f"L = {c.column.length:g} mm",
                            measured=(list(supports),
                                      [results[s].sigma_load for s in supports]),
                            points_label=f"FEM ({ref.material})")))
    header = ["support", "Janssen", f"FEM ({ref.material})", "FEM / Janssen"]
    elastic = {}
    if ref.material != "elastic":
        elastic = {s: mobilization.fem_mobilization(c.with_overrides(
            {"loading.support": s, "material.model": "elastic"})) for s in supports}
        header += ["FEM (elastic)", "elastic / Janssen"]
    body = []
    for s in supports:
        row = [f"{s:g}", fmt(janssen_values[s]), fmt(results[s].sigma_load),
               f"{results[s].sigma_load / janssen_values[s]:.3f}"]
        if elastic:
            row += [fmt(elastic[s].sigma_load), f"{elastic[s].sigma_load / janssen_values[s]:.3f}"]
        body.append(row)
    sec.tables.append(("Mobilization stress [MPa] (Fig 6.18)", header, body))
    thesis_fem = {0.010: "0.0380", 0.006: "0.0234", 0.002: "0.0087 (printed 0.087)"}
    if not quick and c.column.length == 150.0:
        for s in supports:
            sec.rows.append(Row("Fig 6.18", f"FEM ({ref.material}) sigma_load, support {s:g} MPa",
                                thesis_fem[s], fmt(results[s].sigma_load)))
            if elastic:
                sec.rows.append(Row("Fig 6.18", f"FEM (elastic) sigma_load, support {s:g} MPa",
                                    thesis_fem[s], fmt(elastic[s].sigma_load)))
    return sec
