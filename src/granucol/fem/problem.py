"""Boundary value problem of the column: faces, the rigid tube wall, body force.

Sign conventions: stresses and strains inside are tension-positive; the
loads a user gives (face pressures, platen displacements) and the wall
quantities reported are compression-positive, as in the thesis (ch. 6).
z is the depth below the loaded end (z = 0 top face, z = L bottom face).

Loads are scaled by the load parameter t of the load path: a ramped load is
``t * value``, an unramped (constant) load is ``value`` at every t, so a
constant bottom support stress and a platen driven by displacement can act
together (the mobilization test of thesis 6.3.2b).

The material is any :class:`granucol.constitutive.base.Material` (the one material
protocol of granucol): the solver asks it for the tangent it needs and cuts the increment
back where its status reports a failed local integration.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass, field
from typing import Literal

import numpy as np

from granucol.constitutive.base import Material
from granucol.fem.mesh import Mesh


@dataclass(frozen=True)
class Face:
    """Top (z = 0) or bottom (z = L) face.

    ``pressure``: uniform normal pressure on the face, compression-positive
    (MPa), pushing into the column. ``displacement``: a rigid platen moving
    into the column by this much (mm); 0 is a fixed support. ``rough``: the
    face also holds u_r = 0 (a rough platen; with a pressure, the mixed
    condition of the Fourier-Bessel solution, eq 6.2). A face carries a
    pressure or a displacement, not both.
    """

    pressure: float = 0.0
    displacement: float | None = None
    rough: bool = False
    ramp: bool = True

    def __post_init__(self) -> None:
        if self.displacement is not None and self.pressure != 0.0:
            raise ValueError("a face takes a pressure or a platen displacement, not both")

    @classmethod
    def free(cls) -> Face:
        return cls()

    @classmethod
    def traction(cls, pressure: float, rough: bool = False, ramp: bool = True) -> Face:
        return cls(pressure=float(pressure), rough=rough, ramp=ramp)

    @classmethod
    def platen(cls, displacement: float, rough: bool = False, ramp: bool = True) -> Face:
        return cls(displacement=float(displacement), rough=rough, ramp=ramp)

    @classmethod
    def support(cls, rough: bool = False) -> Face:
        return cls(displacement=0.0, rough=rough, ramp=False)

    def amplitude(self, t: float) -> float:
        return t if self.ramp else 1.0

    @property
    def holds_uz(self) -> bool:
        return self.displacement is not None


MuFunction = Callable[[np.ndarray], np.ndarray]


@dataclass(frozen=True)
class WallContact:
    """Rigid tube wall at r = R with unilateral contact and Coulomb friction (eq 2.1).

    ``mu``: a constant, or a function mu(p) of the contact pressure p (MPa,
    compression-positive), vectorized. ``method``: ``"exact"`` (a
    primal-dual active set / semi-smooth Newton on the nodal contact forces:
    no penetration, exact stick) or ``"penalty"`` (ABAQUS-like penalty
    contact with elastic slip; ``penalty`` scales the contact stiffness
    relative to the stiffness of the wall nodes).

    ``dilation_angle`` psi (deg) and ``dilation_limit`` Delta r (mm): a dilating wall
    (exact contact only). Where a wall node slips, the sheared layer at the wall thickens by
    ``min(tan(psi) |s|, Delta r)``, s the node's net slip since the start of the run; the
    rigid tube does not give way, so the column's boundary is pushed in by that much
    (:mod:`granucol.fem.dilation`). Either 0: no dilation, the plain Signorini condition.
    """

    mu: float | MuFunction = 0.0
    method: Literal["exact", "penalty"] = "exact"
    penalty: float = 1.0e3
    dilation_angle: float = 0.0
    dilation_limit: float = 0.0

    def __post_init__(self) -> None:
        if self.method not in ("exact", "penalty"):
            raise ValueError(f"unknown contact method {self.method!r}; use 'exact' or 'penalty'")
        if not callable(self.mu) and not self.mu >= 0:
            raise ValueError("mu must be >= 0")
        if self.penalty <= 0:
            raise ValueError("penalty factor must be > 0")
        if not 0 <= self.dilation_angle < 90:
            raise ValueError(f"dilation_angle must lie in [0, 90) deg, got {self.dilation_angle:g}")
        if not 0 <= self.dilation_limit < float("inf"):
            raise ValueError(f"dilation_limit must be finite and >= 0, got {self.dilation_limit:g}")
        if self.dilating and self.method != "exact":
            raise ValueError("a dilating wall needs the exact contact (method='exact')")

    @property
    def dilating(self) -> bool:
        """Whether slip dilates the wall layer (psi > 0 and Delta r > 0)."""
        return self.dilation_angle > 0 and self.dilation_limit > 0

    def friction(self, pressure: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """mu(p) and d mu / d p at the given pressures."""
        p = np.asarray(pressure, dtype=float)
        if not callable(self.mu):
            return np.full_like(p, float(self.mu)), np.zeros_like(p)
        h = 1e-7 * np.maximum(np.abs(p), 1e-3)
        mu = np.asarray(self.mu(p), dtype=float)
        dmu = (np.asarray(self.mu(p + h)) - np.asarray(self.mu(p - h))) / (2 * h)
        return mu, dmu


@dataclass(frozen=True)
class Problem:
    """Mesh + material + boundary conditions of an axisymmetric column.

    ``wall=None`` leaves the lateral surface r = R free. ``body_force`` is the
    unit weight (N/mm^3) acting in +z (down). ``prescribed`` adds Dirichlet
    conditions: (dofs, values), ramped with t (dof ``2 n`` is u_r of node n,
    ``2 n + 1`` its u_z). ``initial_stress`` (n_qp, 4) tension-positive.
    """

    mesh: Mesh
    material: Material
    wall: WallContact | None = None
    top: Face = field(default_factory=Face.free)
    bottom: Face = field(default_factory=Face.support)
    body_force: float = 0.0
    ramp_body_force: bool = True
    prescribed: tuple[np.ndarray, np.ndarray] | None = None
    initial_stress: np.ndarray | None = None
