"""The thesis's FE problems, built from a validated case (thesis 6.1.2, 6.2.1).

- :func:`long_column`: the long weightless elastic column (R = 37.5 mm,
  L = 350 mm, 50 x 350 Q4, sigma_0 = 0.1 MPa on top, frictional wall,
  Figs 6.2-6.9), compared with the Fourier-Bessel solution of 6.1.1 over the
  upper Lcyl = ``column.length`` (150 mm) by
  :func:`granucol.validation.fourier_bessel.compare_fourier_bessel`.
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
from granucol.fem.state import LoadPath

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
        raise InputError(f"must be > 0, got {length:g} mm", field="length")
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


def wall_of(case: Any, method: str) -> WallContact:
    """The tube wall of the case: ``wall.mu``, and ``wall.dilation_angle`` /
    ``wall.dilation_limit`` (a dilating wall, exact contact only)."""
    if method not in ("exact", "penalty"):
        raise InputError(f"must be exact or penalty, got {method!r}", field="contact")
    w = case.wall
    dilation = {"dilation_angle": w.dilation_angle, "dilation_limit": w.dilation_limit}
    if w.dilation_angle > 0 and w.dilation_limit > 0 and method != "exact":
        raise InputError("a dilating wall needs the exact contact, got --contact penalty",
                         field="wall.dilation_angle")
    return WallContact(mu=w.mu, method=method, **dilation)  # type: ignore[arg-type]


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
        wall=wall_of(case, contact),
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
        raise InputError(f"must be > 0, got {displacement:g} mm", field="displacement")
    mesh = mesh_from_case(case, length, UNIAXIAL_MESH)
    material = material_of(case, model)
    elastic = getattr(material, "name", "") == "elastic"
    n = steps if steps is not None else (1 if elastic else 20)
    if n < 1:
        raise InputError(f"must be >= 1, got {n}", field="steps")
    problem = Problem(
        mesh=mesh,
        material=material,
        wall=wall_of(case, contact),
        top=Face.platen(displacement, rough=top_rough),
        bottom=Face.support(),
        body_force=case.material.unit_weight,
    )
    return Setup(problem, LoadPath.steps(n, dt_min=1e-4 / n), "uniaxial strain test, platen")
