"""The thesis's FE problems, built from a validated case (thesis 6.1.2, 6.2.1).

- :func:`long_column`: the long weightless elastic column (R = 37.5 mm,
  L = 350 mm, 50 x 350 Q4, sigma_0 = 0.1 MPa on top, frictional wall,
  Figs 6.2-6.9), compared with the Fourier-Bessel solution of 6.1.1 over the
  upper Lcyl = ``column.length`` (150 mm) by :func:`compare_fourier_bessel`.
  The top face carries the uniform surcharge with u_r = 0 (the rigid platen
  of eq 6.2, the condition the Fourier-Bessel series satisfies), the bottom
  face z = L rests on a smooth support.
- :func:`uniaxial_strain`: the 50 mm sample (20 x 25) pushed 0.5 mm by a
  rigid platen (Fig 6.10), bottom on a smooth support, frictional wall;
  elastic or the case's material. Measured loading-end stress 0.071 MPa
  (6.2.2, Fig 6.12).
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any

import numpy as np

from granucol.errors import InputError
from granucol.fem.mesh import Mesh, structured_mesh
from granucol.fem.problem import Face, Problem, WallContact
from granucol.fem.results import nodal_stress, section_mean, wall_profile
from granucol.fem.solver import LoadPath, Result
from granucol.signs import compression_from_tension

LONG_COLUMN_LENGTH = 350.0  # mm, thesis 6.1.2
LONG_COLUMN_MESH = (50, 350)
UNIAXIAL_LENGTH = 50.0  # mm, thesis 6.2.1
UNIAXIAL_MESH = (20, 25)
UNIAXIAL_DISPLACEMENT = 0.5  # mm
MEASURED_LOADING_END_STRESS = 0.071  # MPa, thesis 6.2.2 (from the piston force)


def mesh_from_case(case: Any, length: float, default: tuple[int, int]) -> Mesh:
    """The ``[mesh]`` section applied to (0, R) x (0, length)."""
    m = case.mesh
    nr = m.nr if m.nr is not None else default[0]
    nz = m.nz if m.nz is not None else default[1]
    if not (length > 0 and np.isfinite(length)):
        raise InputError(f"must be > 0, got {length:g} mm", field="--length")
    return structured_mesh(
        case.column.radius,
        length,
        nr,
        nz,
        element=m.element,
        integration=m.integration,
        grade_r=m.grade_r,
        grade_z=m.grade_z,
    )


def _wall(case: Any, method: str) -> WallContact:
    if method not in ("exact", "penalty"):
        raise InputError(f"must be exact or penalty, got {method!r}", field="--contact")
    return WallContact(mu=case.wall.mu, method=method)  # type: ignore[arg-type]


def material_of(case: Any, model: str | None = None) -> Any:
    """The material of the case (``granucol.constitutive.from_case``)."""
    from granucol import constitutive

    try:
        return constitutive.from_case(case, model) if model else constitutive.from_case(case)
    except NotImplementedError as exc:
        raise InputError(str(exc), field="material.model") from None


@dataclass(frozen=True)
class Setup:
    problem: Problem
    path: LoadPath
    description: str


def long_column(
    case: Any, length: float = LONG_COLUMN_LENGTH, contact: str = "exact", top_rough: bool = True
) -> Setup:
    """The long elastic column of 6.1.2 (always linear elastic, E and nu of the case)."""
    from granucol.constitutive import LinearElastic

    mesh = mesh_from_case(case, length, LONG_COLUMN_MESH)
    problem = Problem(
        mesh=mesh,
        material=LinearElastic(case.material.E, case.material.nu),
        wall=_wall(case, contact),
        top=Face.traction(case.loading.surcharge, rough=top_rough),
        bottom=Face.support(),
        body_force=case.material.unit_weight,
    )
    return Setup(problem, LoadPath(dt=1.0), "long elastic column, surcharge on top")


def uniaxial_strain(
    case: Any,
    model: str | None = None,
    length: float = UNIAXIAL_LENGTH,
    displacement: float = UNIAXIAL_DISPLACEMENT,
    steps: int | None = None,
    contact: str = "exact",
    top_rough: bool = True,
) -> Setup:
    """The uniaxial strain test of 6.2.1: a rigid platen pushes the top by ``displacement``."""
    if not (displacement > 0 and np.isfinite(displacement)):
        raise InputError(f"must be > 0, got {displacement:g} mm", field="--displacement")
    mesh = mesh_from_case(case, length, UNIAXIAL_MESH)
    material = material_of(case, model)
    elastic = getattr(material, "name", "") == "elastic"
    n = steps if steps is not None else (1 if elastic else 20)
    if n < 1:
        raise InputError(f"must be >= 1, got {n}", field="--steps")
    problem = Problem(
        mesh=mesh,
        material=material,
        wall=_wall(case, contact),
        top=Face.platen(displacement, rough=top_rough),
        bottom=Face.support(),
        body_force=case.material.unit_weight,
    )
    return Setup(problem, LoadPath.steps(n, dt_min=1e-4 / n), "uniaxial strain test, platen")


# ------------------------------------------------------------ Fourier-Bessel comparison


def compare_fourier_bessel(case: Any, result: Result, depth: float | None = None) -> dict[str, Any]:
    """Field-by-field comparison of the FE solution with the exact Fourier-Bessel series.

    Over 0 <= z <= Lcyl (``column.length``, the 150 mm of Fig 6.3), on the
    mesh's node lines. Both compression-positive; u_z of both is shifted so
    that u_z(R, Lcyl) = 0 (6.1.1, eq 6.5). Returns the grids, both fields,
    and the error norms relative to sigma_0: section mean sigma_z and wall
    shear (the issue's "within a few percent"), with the corner region
    z < 2 % of Lcyl excluded from the max norms.
    """
    from granucol import fourier_bessel as fb

    sys_ = result.system
    mesh = sys_.mesh
    step = result.last
    lcyl = float(depth if depth is not None else case.column.length)
    if lcyl > mesh.length:
        raise InputError(
            f"must not exceed the FE column length {mesh.length:g} mm", field="column.length"
        )
    fbp = fb.from_case(case)
    sol = fb.solve(fbp)
    nodes = mesh.nodes
    sel = nodes[:, 1] <= lcyl + 1e-9
    r_lines = np.unique(np.round(nodes[sel, 0], 12))
    z_lines = np.unique(np.round(nodes[sel, 1], 12))
    # FE nodal fields on the (r, z) grid
    index = {(round(r, 9), round(z, 9)): k for k, (r, z) in enumerate(nodes)}
    grid = np.array([[index.get((round(r, 9), round(z, 9)), -1) for z in z_lines] for r in r_lines])
    ok = grid >= 0
    g = np.where(ok, grid, 0)
    sn = nodal_stress(sys_, step.state.stress)
    u = step.state.u.reshape(-1, 2)
    fe = {
        "sigma_r": compression_from_tension(sn[g, 0]),
        "sigma_theta": compression_from_tension(sn[g, 2]),
        "sigma_z": compression_from_tension(sn[g, 1]),
        "tau_rz": compression_from_tension(sn[g, 3]),
        "u_r": u[g, 0],
        "u_z": u[g, 1],
    }
    k_ref = int(np.argmin(np.abs(nodes[mesh.wall_nodes, 1] - lcyl)))
    fe["u_z"] = fe["u_z"] - u[mesh.wall_nodes[k_ref], 1]
    for key in fe:
        fe[key] = np.where(ok, fe[key], np.nan)
    exact = sol.fields_arrays(r_lines, z_lines)
    s0 = case.loading.surcharge
    diff = {k: fe[k] - exact[k] for k in fe}
    # section mean and wall shear along the depth
    sec = section_mean(sys_, step.state.stress)
    zs = sec["z"][sec["z"] <= lcyl]
    mean_fe = sec["sigma_z_mean"][: zs.size]
    mean_fb = sol.mean_sigma_z(zs)
    wall = wall_profile(sys_, step)
    zw = wall["z"]
    wsel = zw <= lcyl + 1e-9
    wall_fb = sol.wall(zw[wsel])
    tau_fe, tau_fb = wall["tau"][wsel], wall_fb["tau_rz"]
    sr_fe, sr_fb = wall["sigma_r"][wsel], wall_fb["sigma_r"]
    away = zw[wsel] >= 0.02 * lcyl

    def rel(a: np.ndarray, b: np.ndarray, scale: float) -> float:
        return float(np.max(np.abs(a - b)) / scale) if a.size else float("nan")

    tau_scale = float(np.max(np.abs(tau_fb)))
    errors = {
        "section_sigma_z_mean_max_rel": rel(mean_fe, mean_fb, s0),
        "section_sigma_z_mean_max_rel_local": float(np.max(np.abs(mean_fe / mean_fb - 1.0))),
        "wall_tau_max_rel": rel(tau_fe[away], tau_fb[away], tau_scale),
        "wall_tau_l2_rel": float(
            np.linalg.norm(tau_fe[away] - tau_fb[away]) / np.linalg.norm(tau_fb[away])
        ),
        "wall_sigma_r_max_rel": rel(sr_fe[away], sr_fb[away], float(np.max(np.abs(sr_fb)))),
        "fields_max_abs_over_sigma0": {
            k: float(np.nanmax(np.abs(diff[k])) / s0)
            for k in ("sigma_r", "sigma_theta", "sigma_z", "tau_rz")
        },
        "fields_rms_over_sigma0": {
            k: float(np.sqrt(np.nanmean(diff[k] ** 2)) / s0)
            for k in ("sigma_r", "sigma_theta", "sigma_z", "tau_rz")
        },
        "u_z_max_abs_mm": float(np.nanmax(np.abs(diff["u_z"]))),
        "u_r_max_abs_mm": float(np.nanmax(np.abs(diff["u_r"]))),
    }
    errors["same_shear"] = _same_shear(fbp, sys_, step, lcyl, fe, r_lines, z_lines, s0)
    return {
        "r": r_lines,
        "z": z_lines,
        "fe": fe,
        "exact": exact,
        "diff": diff,
        "section": {"z": zs, "fe": mean_fe, "exact": mean_fb},
        "wall": {
            "z": zw[wsel],
            "tau_fe": tau_fe,
            "tau_exact": tau_fb,
            "sigma_r_fe": sr_fe,
            "sigma_r_exact": sr_fb,
        },
        "errors": errors,
        "length": lcyl,
    }


def _same_shear(fbp, sys_, step, lcyl, fe, r_lines, z_lines, s0) -> dict[str, float]:
    """FE against the exact series for the FE's own wall shear: a true discretization error.

    The Fourier-Bessel solution with the nodal FE wall friction (linear between nodes,
    ``max(terms, 200)`` terms) solves the same boundary value problem as the FE model
    (top sigma_0 with u_r = 0, u_r(R) = 0, the same tau(R, z)), so their difference goes
    to zero under mesh refinement, unlike the difference to the Janssen-shear series
    (a different wall condition). Compared away from both ends: 5 %..80 % of Lcyl.
    """
    from granucol import fourier_bessel as fb

    wall = wall_profile(sys_, step)
    zw, tau = wall["z"], wall["tau"]

    def shear(z: np.ndarray) -> np.ndarray:
        return np.interp(z, zw, tau)

    problem = fbp.with_(terms=max(int(fbp.terms), 200))
    sol = fb.solve(problem, shear=shear, breakpoints=zw[zw < problem.sampling_length])
    zsel = (z_lines >= 0.05 * lcyl) & (z_lines <= 0.8 * lcyl)
    exact = sol.fields_arrays(r_lines, z_lines[zsel])
    out: dict[str, float] = {"terms": float(problem.terms)}
    for key in ("sigma_r", "sigma_z", "tau_rz"):
        d = fe[key][:, zsel] - exact[key]
        out[f"{key}_max_over_sigma0"] = float(np.nanmax(np.abs(d)) / s0)
        out[f"{key}_rms_over_sigma0"] = float(np.sqrt(np.nanmean(d**2)) / s0)
    uz = fe["u_z"][:, zsel]
    uz_ex = exact["u_z"]
    d = (uz - uz[-1:, :1]) - (uz_ex - uz_ex[-1:, :1])  # same reference point (R, first z)
    out["u_z_max_abs_mm"] = float(np.nanmax(np.abs(d)))
    out["u_z_rms_mm"] = float(np.sqrt(np.nanmean(d**2)))
    return out
