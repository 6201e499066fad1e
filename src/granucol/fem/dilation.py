"""A dilating wall layer: the gap of the exact Coulomb contact gains the layer's dilation.

Where a wall node slips, the granular layer sheared at the wall dilates: its thickness grows
by tan(psi) per unit slip until it saturates at Delta r (the interface dilation of pile
engineering's constant-normal-stiffness tests, Boulon & Foray 1986; Lehane, Jardine, Bond &
Frank 1993). The rigid tube does not give way, so the column's boundary is pushed in by

    g_dil(kappa) = min(tan(psi) |kappa|, Delta r),

and the Signorini condition of a closed wall node (thesis eq 2.1 with the gap -u_r) becomes
``u_r + g_dil = 0`` (gap ``-u_r - g_dil >= 0``), its opening test
``lambda_n + c (u_r + g_dil) <= 0``: the contact carries the normal force this closure
needs.

**The slip kappa** of a wall node is the distance it has slid along the wall since the start
of the run: :attr:`~granucol.fem.state.SolverState.sliding` at the increment's start (the sum
over the converged increments of |u_z(end) - u_z(start)|; the tube is rigid, so a wall node's
u_z is its tangential displacement relative to the wall) plus the slide ``|s|``, ``s = u_z -
u_z(start)``, of the current increment. A stuck node does not move, so its kappa stays; a
face-corner node's follows its platen; a node that has come away from the wall counts its
motion too. A monotonic push sees tan(psi) times the total sliding; a reversal dilates
further (the layer does not contract again), so the support stage of the mobilization test,
which slides the lower wall up, leaves that part of the layer dilated when the push slides
it down. psi = 0 or Delta r = 0 is no dilation: the contact law then takes its plain code
path.

Within an increment a slipping node counts only its slip in its own direction (opposite to
its friction force), ``max(-sigma s, 0)``: at a converged state that is ``|s|`` (a slip
along its own friction force is sent back through stick), and the iterates do not meet a
second, spurious root where a node slides the wrong way because that too would dilate and
raise its friction (measured: increments of the elastic reference column that cycled between
that root and stick until they were cut back).

**Linearization.** A slipping node's u_z is free, so its constraint couples u_r to u_z:
``du_r = -(u_r + g_dil) - g' du_z`` with ``g' = d g_dil / d u_z = tan(psi) sign(s)``,
s = u_z - u_z(start), below the limit and 0 at it (at s = 0 the direction opposite to the
friction force, the way the node slips). The Newton matrix eliminates u_r by this relation:
the node's u_z column gains ``-g'`` times its u_r column (:func:`couple_columns`; the two
columns have the same rows, so the sparsity pattern stays), the constraint's own part
``-(u_r + g_dil)`` is the Dirichlet target of u_r, and after the solve the step's u_r is
completed by ``-g' du_z`` (:func:`complete_step`). Newton keeps its quadratic rate
(tests/fem/test_fem_dilation.py).
"""

from __future__ import annotations

import math
from typing import TYPE_CHECKING

import numpy as np

from granucol.fem.state import SLIP, SolverState

if TYPE_CHECKING:
    from granucol.fem.contact import WallDofs, WallSet
    from granucol.fem.problem import WallContact


def gap(wall: WallContact, dofs: WallDofs, uz: np.ndarray, start: SolverState,
        wset: WallSet) -> tuple[np.ndarray, np.ndarray]:  # fmt: skip
    """g_dil (mm) and d g_dil / d u_z per wall node at the wall u_z values ``uz`` of the
    increment from ``start`` with the contact set ``wset`` (module docstring)."""
    tan_psi = math.tan(math.radians(wall.dilation_angle))
    limit = float(wall.dilation_limit)
    s = uz - start.u[dofs.wz]
    slipping = (wset.status == SLIP) & dofs.tangent_free
    ahead = -wset.sigma * s  # a slipping node's slip in its own direction
    slid = np.where(slipping, np.maximum(ahead, 0.0), np.abs(s))
    direction = np.where(slipping, np.where(ahead >= 0, -wset.sigma, 0.0), np.sign(s))
    free = tan_psi * ((0.0 if start.sliding is None else start.sliding) + slid)
    return np.minimum(free, limit), np.where(free < limit, tan_psi * direction, 0.0)


def coupled(dofs: WallDofs, wset: WallSet) -> np.ndarray:
    """The wall nodes whose u_r constraint moves with their own u_z: slipping nodes whose
    u_r no face holds."""
    return (wset.status == SLIP) & dofs.tangent_free & dofs.normal_free


def couple_columns(data: np.ndarray, col_r: np.ndarray, col_z: np.ndarray,
                   owner: np.ndarray, slope: np.ndarray) -> None:  # fmt: skip
    """Column z of each node -= ``slope`` (g' per wall node) times its column r, in place."""
    coef = -slope[owner]
    sel = coef != 0.0
    data[col_z[sel]] += coef[sel] * data[col_r[sel]]


def complete_step(du: np.ndarray, dofs: WallDofs, slope: np.ndarray) -> np.ndarray:
    """The step with each coupled node's u_r completed by ``-g' du_z``."""
    out = du.copy()
    out[dofs.wr] -= slope * du[dofs.wz]
    return out
