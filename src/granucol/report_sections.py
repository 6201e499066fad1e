"""Report sections beyond Janssen: each runs one reference analysis of the thesis.

Every number placed in the reproduction table is computed here, in this run.
"""

from __future__ import annotations

import numpy as np

from granucol.cases import Case
from granucol.report import Row, Section, _fmt


def fourier_bessel_section(case: Case, quick: bool = False) -> Section:
    from granucol import fourier_bessel as fb
    from granucol.plots import fourier_bessel as plots

    problem = fb.from_case(case)
    z = np.linspace(0.0, problem.length, 151 if quick else 301)
    improvement = fb.improve(problem, max(case.fourier_bessel.iterations, 2), z=z)
    sec = Section(
        "Fourier-Bessel exact elastic solution (chapter 3, section 6.1.1)",
        f"N = {problem.terms}, sampling length L = {problem.sampling_length:g} mm, "
        f"Lcyl = {problem.length:g} mm, nu = {problem.nu:g}, mu = {problem.mu:g}; Janssen-shear "
        "wall condition (eq 3.91) and the K(z) improvement iteration of Fig 3.13 (exponential "
        "regression, z in cm).",
    )
    first, last = improvement.iterations[0], improvement.final
    upper = z <= 100.0  # Figs 3.14 / 3.15 show 0-10 cm
    err0 = np.abs(first.mu_close[upper] / problem.mu - 1)
    err2 = np.abs(last.mu_close[upper] / problem.mu - 1)
    sec.figures += [
        ("Fig 3.8: the first eigenfunctions", plots.eigenfunctions(problem)),
        ("Fig 3.12: mu_close of the Janssen-shear solution",
         plots.mu_close(z, first.mu_close, problem.mu, f"N = {problem.terms}")),
        ("Fig 3.14: improved K(z)", plots.k_functions(improvement, problem.K)),
        ("Fig 3.15: mu_close after the iterations", plots.improved_mu_close(improvement,
                                                                            problem.mu)),
    ]
    if not quick:
        sec.figures += [("Fig 3.10: sampling error", plots.sampling_error(problem)),
                        ("Fig 3.11: truncation error", plots.truncation_error(problem))]
        r = np.linspace(0.0, problem.radius, 31)
        fields = first.solution.fields(r, z)
        for name, (prefix, _, _) in plots.FIELD_FIGURES.items():
            sec.figures.append((f"{prefix.replace('fig', 'Fig ').replace('_', '.')}: {name}",
                                plots.field_surface(fields, name)))
    thesis_setting = (problem.radius, problem.length, problem.sampling_length, problem.terms,
                      problem.nu, problem.mu) == (37.5, 150.0, 200.0, 50, 0.32, 0.36)
    if thesis_setting:
        k_at = np.interp([50.0, 100.0], z, last.K)
        sec.rows += [
            Row("Fig 3.12", "Janssen error of mu_close, 0-10 cm (max / mean)", "about 3 %",
                f"{100 * err0.max():.2f} % / {100 * err0.mean():.2f} %"),
            Row("Fig 3.15", f"error after {last.index} iterations, 0-10 cm (max / mean)",
                "< 0.5 %", f"{100 * err2.max():.2f} % / {100 * err2.mean():.2f} %"),
            Row("Fig 3.14", "improved K at z = 5 cm / 10 cm", "0.48-0.49",
                f"{k_at[0]:.4f} / {k_at[1]:.4f}"),
            Row("section 3.6.1", "section mean sigma_z at Lcyl (N = 50)", "> 0",
                f"{_fmt(float(first.solution.mean_sigma_z(np.array([problem.length]))[0]))} MPa"),
        ]
    sec.text += (f" Janssen error 0-10 cm: max {100 * err0.max():.2f} % before, "
                 f"{100 * err2.max():.2f} % after {last.index} iterations.")
    return sec


def material_point_section(case: Case, quick: bool = False) -> Section:
    from granucol import constitutive
    from granucol.constitutive import driver
    from granucol.plots import constitutive as cplots

    material = constitutive.from_case(case, "cap" if case.material.model == "elastic"
                                      else case.material.model)
    n = 25 if quick else 50
    hydro = driver.hydrostatic(material, 0.1, n)
    tri = driver.triaxial(material, 0.05, n)
    oedo = driver.oedometer(material, 0.1, n)
    ev_peak = float(np.max(-hydro.eps_v))
    sec = Section(
        "Material-point tests (section 5.4, Figs 5.7-5.10, Fig 4.9)",
        f"Model '{material.name}' with E = {case.material.E:g} MPa, nu = {case.material.nu:g}, "
        f"phi = {case.material.phi:g} deg, W = {case.material.cap.W:g}, "
        f"D = {case.material.cap.D:g} /MPa, R = {case.material.cap.R:g}.",
    )
    sec.figures += [
        ("Fig 5.7: isotropic consolidation, stress path and caps",
         cplots.meridional(hydro, material, "hydrostatic load-unload-reload")),
        ("Fig 5.8: volumetric strain of the isotropic consolidation",
         cplots.volumetric(hydro, "p = 0.1 MPa")),
        ("Fig 5.9: triaxial test after consolidation to 0.05 MPa",
         cplots.meridional(tri, material, "triaxial, cell pressure 0.05 MPa")),
        ("Fig 5.10: triaxial stress-strain", cplots.stress_strain(tri, "triaxial")),
        ("Fig 4.9 (model): uniaxial strain load-unload", cplots.stress_strain(oedo, "oedometer")),
    ]
    alpha, k = float(getattr(material, "alpha", 0.0)), float(getattr(material, "k", 0.0))
    cone = k - alpha * float(tri.I1[-1])  # sqrt(J2) of the cone at the final I1 (eq 5.14)
    on_cone = float(tri.sqrtJ2[-1]) / cone if cone > 0 else float("nan")
    oedo_strain = float(-oedo.strain[np.argmax(-oedo.stress[:, 1]), 1])
    sec.rows += [
        Row("Fig 5.8", "total volumetric strain at p = 0.1 MPa", "0.13-0.15", f"{ev_peak:.4f}"),
        Row("Fig 5.10", "triaxial at p = 0.05 MPa fails on", "the cone",
            f"sqrt(J2) = {on_cone:.3f} of the cone's (final regime '{tri.regime[-1]}')"),
        Row("Fig 4.9 / errata", "axial strain of the cap to reach 0.1 MPa in uniaxial strain",
            "about 2 % measured", f"{100 * oedo_strain:.2f} % (model)"),
    ]
    return sec


def fem_long_column_section(case: Case, quick: bool = False) -> Section:
    from granucol.fem import solve
    from granucol.fem.problems import LONG_COLUMN_MESH, compare_fourier_bessel, long_column
    from granucol.plots import fem as fplots

    c = case.with_overrides({"mesh.nr": 10, "mesh.nz": 70}) if quick else case
    setup = long_column(c)
    result = solve(setup.problem, setup.path)
    result.raise_if_failed()
    cmp = compare_fourier_bessel(c, result)
    e = cmp["errors"]
    mesh = setup.problem.mesh
    sec = Section(
        "FEM long elastic column against Fourier-Bessel (section 6.1.2, Figs 6.2-6.9)",
        f"R = {mesh.radius:g} mm, L = {mesh.length:g} mm, {mesh.nr} x {mesh.nz} "
        f"{mesh.rule.kind.upper()}, sigma_0 = {c.loading.surcharge:g} MPa on a rough top, exact "
        f"Coulomb wall; compared over 0-{cmp['length']:g} mm. Force balance error "
        f"{result.last.force_balance_error:.1e}.",
    )
    figures = fplots.long_column_fields(cmp)
    for name, fig in figures.items():
        sec.figures.append((f"{name.replace('_', ' ')}: FE, Fourier-Bessel, difference", fig))
    sec.figures.append(("Section mean sigma_z and wall stresses along the depth",
                        fplots.long_column_profiles(cmp)))
    if (mesh.nr, mesh.nz) == LONG_COLUMN_MESH:
        sec.rows += [
            Row("Figs 6.3-6.9", "FE vs Fourier-Bessel: section mean sigma_z (max, % of sigma_0)",
                "fits very well", f"{100 * e['section_sigma_z_mean_max_rel']:.2f} %"),
            Row("Figs 6.3-6.9", "FE vs Fourier-Bessel: wall shear (max / L2)", "fits very well",
                f"{100 * e['wall_tau_max_rel']:.2f} % / {100 * e['wall_tau_l2_rel']:.2f} %"),
        ]
    return sec


def fem_uniaxial_section(case: Case, quick: bool = False) -> Section:
    from granucol.fem import solve
    from granucol.fem.problems import MEASURED_LOADING_END_STRESS, uniaxial_strain
    from granucol.fem.results import face_section, loading_end_sigma_z_mean, summary
    from granucol.plots import fem as fplots

    c = case.with_overrides({"mesh.nr": 10, "mesh.nz": 12}) if quick else case
    model = c.material.model if c.material.model != "cap-thesis" else "cap"
    profiles, values = {}, {}
    for name in dict.fromkeys([model, "elastic"]):
        setup = uniaxial_strain(c, model=name)
        result = solve(setup.problem, setup.path)
        result.raise_if_failed()
        values[name] = loading_end_sigma_z_mean(result.system, result.last)
        profiles[name] = {**summary(result),
                          "top": face_section(result.system, result.last.state.stress)}
    m = MEASURED_LOADING_END_STRESS
    sec = Section(
        "FEM uniaxial strain test (section 6.2, Figs 6.10-6.14)",
        "50 mm sample pushed 0.5 mm by a rigid platen on the frictional wall; measured "
        f"loading-end stress {m:g} MPa. Elastic: {_fmt(values['elastic'])} MPa "
        f"({values['elastic'] / m:.2f} x measured); {model}: {_fmt(values[model])} MPa "
        f"({values[model] / m:.3f} x). The thesis's '40 times' cannot follow from E = 15 MPa "
        "(errata); the stated cap parameters are far too soft at these stresses.",
    )
    sec.figures.append(("Figs 6.11-6.14: wall, axis and section profiles",
                        fplots.uniaxial_strain(profiles, m)))
    if not quick:
        sec.rows += [
            Row("6.2.3, Fig 6.12", "elastic loading-end stress / measured 0.071 MPa", "40",
                f"{values['elastic'] / m:.2f}"),
            Row("6.2.3, Fig 6.12", f"{model} loading-end stress / measured",
                "within a few percent (1.0)", f"{values[model] / m:.3f}"),
        ]
    return sec


def mobilization_section(case: Case, quick: bool = False) -> Section:
    from granucol import mobilization
    from granucol.plots import janssen as jplots
    from granucol.plots import mobilization as mplots

    c = case.with_overrides({"mesh.nr": 15, "mesh.nz": 25}) if quick else case
    supports = (0.002, 0.006, 0.010)
    results = {s: mobilization.fem_mobilization(c.with_overrides({"loading.support": s}))
               for s in supports}
    ref = results[0.010] if c.loading.support != 0.010 else results[c.loading.support]
    janssen_values = {s: mobilization.janssen_mobilization(
        c.with_overrides({"loading.support": s}))["sigma_load"] for s in supports}
    sec = Section(
        "Mobilization force by FEM (section 6.3, Figs 6.16-6.21, 4.16)",
        f"Material '{ref.material}', mesh {ref.mesh[0]} x {ref.mesh[1]}, rigid platen driven by "
        "displacement, constant bottom support, exact Coulomb wall; onset of rigid sliding "
        f"located by bisection. Force balance at the onset {ref.force_balance_error:.1e}.",
    )
    figures = mplots.fem_figures(c.with_overrides({"loading.support": 0.010}), ref)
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
                                      [results[s].sigma_load for s in supports]))))
    header = ["support", "Janssen", f"FEM ({ref.material})", "FEM / Janssen"]
    elastic = {}
    if ref.material != "elastic":
        elastic = {s: mobilization.fem_mobilization(c.with_overrides(
            {"loading.support": s, "material.model": "elastic"})) for s in supports}
        header += ["FEM (elastic)", "elastic / Janssen"]
    body = []
    for s in supports:
        row = [f"{s:g}", _fmt(janssen_values[s]), _fmt(results[s].sigma_load),
               f"{results[s].sigma_load / janssen_values[s]:.3f}"]
        if elastic:
            row += [_fmt(elastic[s].sigma_load), f"{elastic[s].sigma_load / janssen_values[s]:.3f}"]
        body.append(row)
    sec.tables.append(("Mobilization stress [MPa] (Fig 6.18)", header, body))
    thesis_fem = {0.010: "0.0380", 0.006: "0.0234", 0.002: "0.0087 (printed 0.087)"}
    if not quick and c.column.length == 150.0:
        for s in supports:
            sec.rows.append(Row("Fig 6.18", f"FEM ({ref.material}) sigma_load, support {s:g} MPa",
                                thesis_fem[s], _fmt(results[s].sigma_load)))
            if elastic:
                sec.rows.append(Row("Fig 6.18", f"FEM (elastic) sigma_load, support {s:g} MPa",
                                    thesis_fem[s], _fmt(elastic[s].sigma_load)))
    return sec
