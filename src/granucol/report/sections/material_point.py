"""The material-point section: hydrostatic, triaxial and oedometer tests (section 5.4)."""

from __future__ import annotations

import numpy as np

from granucol.cases import Case
from granucol.report.model import Row, Section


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
    R = float(getattr(material, "R", case.material.cap.R))
    calibrated = (
        f" (R solved for material.k0_nc = {case.material.k0_nc:g}; nu is the unloading-"
        "reloading Poisson ratio)" if case.material.k0_nc is not None else ""
    )
    sec = Section(
        "Material-point tests (section 5.4, Figs 5.7-5.10, Fig 4.9)",
        f"Model '{material.name}' with E = {case.material.E:g} MPa, nu = {case.material.nu:g}, "
        f"phi = {case.material.phi:g} deg, W = {case.material.cap.W:g}, "
        f"D = {case.material.cap.D:g} /MPa, R = {R:.4g}{calibrated}.",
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
