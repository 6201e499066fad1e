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
