"""The FEM sections: the long elastic column (6.1.2) and the uniaxial strain test (6.2)."""

from __future__ import annotations

import numpy as np

from granucol.cases import Case
from granucol.report.model import Row, Section, fmt, mesh_text


def fem_long_column_section(case: Case, quick: bool = False) -> Section:
    from granucol.fem import solve
    from granucol.fem.problems import LONG_COLUMN_MESH, long_column
    from granucol.plots import fem as fplots
    from granucol.validation.fourier_bessel import compare_fourier_bessel

    c = case.with_overrides({"mesh.nr": 10, "mesh.nz": 70}) if quick else case
    setup = long_column(c)
    result = solve(setup.problem, setup.path)
    result.raise_if_failed()
    frictionless = c.wall.mu == 0  # no wall shear: its relative errors have no scale
    with np.errstate(invalid="ignore" if frictionless else "warn"):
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
    sec.meshes.append(("FEM long elastic column",
                       mesh_text(mesh.nr, mesh.nz, mesh.rule.kind, mesh.rule.integration)))
    figures = fplots.long_column_fields(cmp)
    for name, fig in figures.items():
        sec.figures.append((f"{name.replace('_', ' ')}: FE, Fourier-Bessel, difference", fig))
    sec.figures.append(("Section mean sigma_z and wall stresses along the depth",
                        fplots.long_column_profiles(cmp)))
    if (mesh.nr, mesh.nz) == LONG_COLUMN_MESH:
        sec.rows += [
            Row("Figs 6.3-6.9", "FE vs Fourier-Bessel: section mean sigma_z (max, % of sigma_0)",
                "fits very well", f"{100 * e['section_sigma_z_mean_max_rel']:.2f} %"),
        ]
        if not frictionless:
            sec.rows.append(Row("Figs 6.3-6.9", "FE vs Fourier-Bessel: wall shear (max / L2)",
                                "fits very well", f"{100 * e['wall_tau_max_rel']:.2f} % / "
                                f"{100 * e['wall_tau_l2_rel']:.2f} %"))
    return sec


def fem_uniaxial_section(case: Case, quick: bool = False) -> Section:
    from granucol.fem import solve
    from granucol.fem.problems import MEASURED_LOADING_END_STRESS, uniaxial_strain
    from granucol.fem.results import face_section, loading_end_sigma_z_mean, summary
    from granucol.plots import fem as fplots

    c = case.with_overrides({"mesh.nr": 10, "mesh.nz": 12}) if quick else case
    model = c.material.model if c.material.model != "cap-thesis" else "cap"
    profiles, values = {}, {}
    mesh = None
    for name in dict.fromkeys([model, "elastic"]):
        setup = uniaxial_strain(c, model=name)
        mesh = setup.problem.mesh
        result = solve(setup.problem, setup.path)
        result.raise_if_failed()
        values[name] = loading_end_sigma_z_mean(result.system, result.last)
        profiles[name] = {**summary(result),
                          "top": face_section(result.system, result.last.state.stress)}
    m = MEASURED_LOADING_END_STRESS
    sec = Section(
        "FEM uniaxial strain test (section 6.2, Figs 6.10-6.14)",
        "50 mm sample pushed 0.5 mm by a rigid platen on the frictional wall; measured "
        f"loading-end stress {m:g} MPa. Elastic: {fmt(values['elastic'])} MPa "
        f"({values['elastic'] / m:.2f} x measured); {model}: {fmt(values[model])} MPa "
        f"({values[model] / m:.3f} x). The thesis's '40 times' cannot follow from E = 15 MPa "
        "(errata); the stated cap parameters are far too soft at these stresses.",
    )
    assert mesh is not None
    sec.meshes.append(("FEM uniaxial strain test",
                       mesh_text(mesh.nr, mesh.nz, mesh.rule.kind, mesh.rule.integration)))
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
