"""Coulomb contact on the rigid tube wall r = R (thesis 2.1, 5.4.1, 6.2.1): two laws.

Per wall node the normal force lambda_n >= 0 (compression) and the
tangential force lambda_t (on the body, +z) are the unknowns of the wall.
A :class:`ContactLaw` says, for one Newton iterate, which wall dofs it
constrains, how it changes the residual and the Newton matrix, and how its
contact set evolves; the Newton loop (:mod:`granucol.fem.newton`) knows no
more than that. The set of an iterate is a :class:`WallSet` passed from
call to call (the laws hold no state).

:class:`ExactCoulomb` (a primal-dual active set = semi-smooth Newton on the
nodal contact forces, Hueeber-Stadler-Wohlmuth 2008 for 1D Coulomb), with
c > 0 a scaling in N/mm and s the slip increment of the step:

- open   if lambda_n + c u_r <= 0: lambda_n = lambda_t = 0
- stick  if |lambda_t - c s| <= mu lambda_n: u_r = 0, s = 0
- slip   otherwise: u_r = 0, lambda_t = sigma mu(p) lambda_n, sigma = sign(lambda_t - c s)

Closed u_r and stuck u_z become Dirichlet conditions; a slip node's axial
equation becomes ``g_z - sigma phi(-g_r) = 0`` (phi = mu(p) lambda_n), a row
combination that keeps the sparsity pattern. The traps of such codes are
handled deliberately: the normal and tangential predictors use the same c
(the mean diagonal stiffness of the wall dofs), so forces and c * u are of
one scale; a node whose status flips repeatedly within an increment gets a
hysteresis band (active-set ping-pong); a slipping node keeps its direction
within the increment, and a converged slip along its own friction force is
sent back through stick; a wall node whose u_z is held by a platen or
support carries no friction (its axial reaction belongs to the face), and
one whose u_r is held by a rough face stays closed. A dilating wall
(:mod:`granucol.fem.dilation`) adds the layer's dilation to the gap: a closed node's
constraint is ``u_r = -g_dil`` and the opening test ``lambda_n + c (u_r + g_dil) <= 0``.

:class:`PenaltyCoulomb` (as ABAQUS's): lambda_n = k_n <u_r>, elastic stick
with stiffness k_t = k_n and the return map |lambda_t| <= mu lambda_n.
"""

from __future__ import annotations

import dataclasses
from dataclasses import dataclass
from typing import TYPE_CHECKING, Protocol

import numpy as np

from granucol.fem import dilation
from granucol.fem.state import OPEN, SLIP, STICK, SolverState
from granucol.fem.wall_slots import column_slots, csr_position, row_slots

if TYPE_CHECKING:
    from granucol.fem.assembly import Assembler
    from granucol.fem.problem import WallContact


@dataclass(frozen=True)
class WallDofs:
    """The wall nodes (top first), their dofs and tributary areas, and what holds them."""

    nodes: np.ndarray
    area: np.ndarray  # mm^2
    normal_free: np.ndarray  # u_r not held by a face: unilateral contact applies
    tangent_free: np.ndarray  # u_z not held: friction applies
    corner: np.ndarray  # u_z moved by a platen or held by a support (face corners)

    @property
    def wr(self) -> np.ndarray:
        return 2 * self.nodes

    @property
    def wz(self) -> np.ndarray:
        return 2 * self.nodes + 1

    @classmethod
    def of(cls, nodes: np.ndarray, area: np.ndarray, is_dirichlet: np.ndarray,
           face_uz: np.ndarray) -> WallDofs:  # fmt: skip
        return cls(nodes=nodes, area=area, normal_free=~is_dirichlet[2 * nodes],
                   tangent_free=~is_dirichlet[2 * nodes + 1], corner=face_uz[2 * nodes + 1])


@dataclass(frozen=True)
class WallSet:
    """The contact set of one Newton iterate: status, slip direction, status flips so far."""

    status: np.ndarray  # OPEN / STICK / SLIP per wall node
    sigma: np.ndarray  # direction of lambda_t on slipping nodes (+-1)
    flips: np.ndarray  # status changes within the increment (ping-pong hysteresis)


class ContactLaw(Protocol):
    """What the Newton loop asks of a wall law (all arrays per wall node or per dof)."""

    dofs: WallDofs
    c: float  # the scaling of the predictors / the penalty stiffness (N/mm)

    def initial_set(self, start: SolverState) -> WallSet:
        """The set at the start of an increment (that of the converged ``start``)."""

    def next_set(self, first: bool, u: np.ndarray, g: np.ndarray, wset: WallSet,
                 start: SolverState, f_ext: np.ndarray) -> tuple[WallSet, bool]:  # fmt: skip
        """The set of the iterate ``u`` (out-of-balance ``g``) and whether it changed."""

    def constrain(self, mask: np.ndarray, target: np.ndarray, wset: WallSet,
                  start: SolverState) -> None:  # fmt: skip
        """Add the law's constraints to the Dirichlet ``mask`` and ``target`` (in place)."""

    def residual(self, u: np.ndarray, g: np.ndarray, wset: WallSet,
                 start: SolverState) -> tuple[np.ndarray, tuple[float, ...]]:  # fmt: skip
        """The effective residual (free rows) and the norms of wall forces not in g's
        constrained rows (part of the force scale of the stopping test)."""

    def add_tangent(self, data: np.ndarray, u: np.ndarray, g: np.ndarray, wset: WallSet,
                    start: SolverState) -> None:  # fmt: skip
        """Add the law's linearization to the Newton matrix's CSR ``data`` (in place)."""

    def reverse(self, u: np.ndarray, wset: WallSet, start: SolverState,
                early: bool = False) -> WallSet | None:  # fmt: skip
        """At convergence: a set that must be tried further (None: accept the iterate);
        ``early``: the same within the iterations of a creeping Newton (see
        ``SolverOptions.early_reversal``)."""

    def complete_step(self, du: np.ndarray, u: np.ndarray, wset: WallSet,
                      start: SolverState) -> np.ndarray:  # fmt: skip
        """The Newton step ``du`` of the free dofs and the constraints' targets completed by
        the constraints that move with free dofs (a dilating wall; else ``du`` itself)."""

    def forces(self, u: np.ndarray, g: np.ndarray, wset: WallSet,
               start: SolverState) -> tuple[np.ndarray, np.ndarray, np.ndarray]:  # fmt: skip
        """lambda_n, lambda_t and the status of the converged iterate."""

    def configured(self, c: float, chatter_tol: float) -> ContactLaw:
        """The same law with the scaling c (N/mm) and hysteresis band ``chatter_tol``."""


@dataclass(frozen=True)
class _Coulomb:
    """What both laws share: the wall, its dofs, the scaling c and the friction force.

    ``chatter_tol`` (relative to the wall force scale) is the hysteresis band of
    the exact law's status switches.
    """

    wall: WallContact | None
    dofs: WallDofs
    c: float
    chatter_tol: float = 1e-9

    def configured(self, c: float, chatter_tol: float) -> _Coulomb:
        if c == self.c and chatter_tol == self.chatter_tol:
            return self
        return dataclasses.replace(self, c=float(c), chatter_tol=float(chatter_tol))

    def complete_step(self, du, u, wset, start):
        return du

    def initial_set(self, start: SolverState) -> WallSet:
        return WallSet(status=start.status.copy(),
                       sigma=np.where(start.lam_t != 0, np.sign(start.lam_t), 1.0),
                       flips=np.zeros(start.status.size, dtype=np.int64))  # fmt: skip

    def friction_force(self, lam_n: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """phi = mu(p) lambda_n and d phi / d lambda_n at nodal normal forces."""
        if self.wall is None:
            z = np.zeros_like(lam_n)
            return z, z
        p = np.maximum(lam_n, 0.0) / self.dofs.area
        mu, dmu = self.wall.friction(p)
        return mu * np.maximum(lam_n, 0.0), mu + dmu * p

    def corner_friction(self, lam_n: np.ndarray, u: np.ndarray, start_u: np.ndarray,
                        status: np.ndarray) -> tuple[np.ndarray, np.ndarray]:  # fmt: skip
        """Friction at face-corner wall nodes, whose axial motion the face prescribes.

        Such a node slides with the platen: its slip s is known, so Coulomb
        friction is -sign(s) mu(p) lambda_n, split off the node's axial reaction
        (which otherwise would count it as platen force). A node that does not
        move (a support) is stuck with an indeterminate friction: 0, all of its
        axial reaction goes to the support.
        """
        corner, wz = self.dofs.corner, self.dofs.wz
        lam_t = np.zeros(self.dofs.nodes.size)
        if not np.any(corner):
            return lam_t, status
        s = u[wz] - start_u[wz]
        scale = max(float(np.max(np.abs(u), initial=0.0)), 1e-300)
        moving = corner & (np.abs(s) > 1e-12 * scale) & (lam_n > 0) & (status != OPEN)
        phi, _ = self.friction_force(lam_n)
        lam_t[moving] = -np.sign(s[moving]) * phi[moving]
        status = status.copy()
        status[moving] = SLIP
        return lam_t, status

    def _with_corners(self, lam_n, lam_t, status, u, start):
        if self.wall is None or not np.any(self.dofs.corner):
            return lam_n, lam_t, status
        lam_t = np.asarray(lam_t, dtype=float).copy()
        corner_t, status = self.corner_friction(lam_n, u, start.u, status)
        lam_t[self.dofs.corner] = corner_t[self.dofs.corner]
        return lam_n, lam_t, status


#: the slip along its own friction force, relative to the wall's largest slip of the increment,
#: past which an early reversal sends a slipping node through stick
REVERSAL_SLIP = 1e-2


@dataclass(frozen=True)
class ExactCoulomb(_Coulomb):
    """Signorini + Coulomb exactly: a primal-dual active set on the nodal forces.

    ``slot_r``, ``slot_z``, ``slot_owner``: the CSR positions of the u_r and
    u_z rows of each wall node (identical column lists) and the node they
    belong to, for the slip rows' combination; ``col_r``, ``col_z``, ``col_owner`` the
    same for the u_r and u_z columns (a dilating wall's elimination of u_r). With no wall
    (``wall=None``, no nodes) every set operation is empty: the law is then no contact at all.
    """

    slot_r: np.ndarray = dataclasses.field(default_factory=lambda: np.zeros(0, np.int64))
    slot_z: np.ndarray = dataclasses.field(default_factory=lambda: np.zeros(0, np.int64))
    slot_owner: np.ndarray = dataclasses.field(default_factory=lambda: np.zeros(0, np.int64))
    col_r: np.ndarray = dataclasses.field(default_factory=lambda: np.zeros(0, np.int64))
    col_z: np.ndarray = dataclasses.field(default_factory=lambda: np.zeros(0, np.int64))
    col_owner: np.ndarray = dataclasses.field(default_factory=lambda: np.zeros(0, np.int64))

    @property
    def dilating(self) -> bool:
        return self.wall is not None and self.wall.dilating

    def dilation(self, uz: np.ndarray, wset: WallSet,
                 start: SolverState) -> tuple[np.ndarray, np.ndarray]:  # fmt: skip
        """g_dil and d g_dil / d u_z per wall node at the wall u_z values ``uz``."""
        return dilation.gap(self.wall, self.dofs, uz, start, wset)

    def _slope(self, u: np.ndarray, wset: WallSet, start: SolverState) -> np.ndarray:
        """g' of the nodes whose u_r constraint moves with their free u_z (0 elsewhere)."""
        slope = self.dilation(u[self.dofs.wz], wset, start)[1]
        return np.where(dilation.coupled(self.dofs, wset), slope, 0.0)

    def wall_forces(self, g: np.ndarray, wset: WallSet) -> tuple[np.ndarray, np.ndarray]:
        """lambda_n, lambda_t of the set: the reactions of its constraints, slip at phi."""
        d = self.dofs
        closed = wset.status != OPEN
        lam_n = np.where(closed, -g[d.wr], 0.0)
        lam_t = np.where(closed & d.tangent_free, g[d.wz], 0.0)
        slip = wset.status == SLIP
        if np.any(slip):
            phi, _ = self.friction_force(lam_n)
            lam_t = np.where(slip & d.tangent_free, wset.sigma * phi, lam_t)
        return lam_n, lam_t

    def next_set(self, first, u, g, wset, start, f_ext):
        if first:
            return wset, True
        d, c = self.dofs, self.c
        status = wset.status
        lam_n, lam_t = self.wall_forces(g, wset)
        f_scale = max(np.max(np.abs(lam_n), initial=0.0), np.max(np.abs(f_ext)), 1e-300)
        tol = self.chatter_tol * f_scale * np.where(wset.flips >= 3, 1e3, 1.0)
        s = u[d.wz] - start.u[d.wz]
        pn = lam_n + c * u[d.wr]
        if self.dilating:  # the gap is -u_r - g_dil; a closed node's violation of u_r =
            # -g_dil is the linearization error of g_dil (the step closes it), not a gap
            g_dil = self.dilation(u[d.wz], wset, start)[0]
            pn = np.where(status != OPEN, lam_n, lam_n + c * (u[d.wr] + g_dil))
        # normal: hysteresis of tol around the switch
        open_now = np.where(status != OPEN, pn < -tol, pn <= tol) & d.normal_free
        xi = lam_t - c * s
        phi, _ = self.friction_force(np.maximum(pn, 0.0))
        over = np.abs(xi) - phi
        was_slip = status == SLIP
        slip_now = np.where(was_slip, over > -tol, over > tol) & d.tangent_free
        new = np.where(open_now, OPEN, np.where(slip_now, SLIP, STICK)).astype(np.int64)
        # a slipping node keeps its direction within the increment (flipping it with xi
        # makes the first increments of a soft material cycle); a converged slip against
        # its own friction force is caught by ``reverse`` and sent through stick
        sigma = np.where(was_slip & slip_now, wset.sigma, np.sign(xi))
        sigma[sigma == 0] = 1.0
        changed = new != status
        return WallSet(new, sigma, wset.flips + changed), bool(np.any(changed))

    def constrain(self, mask, target, wset, start):
        d = self.dofs
        closed = wset.status != OPEN
        mask[d.wr[closed]] = True
        stick = (wset.status == STICK) & d.tangent_free
        mask[d.wz[stick]] = True
        target[d.wr[closed & d.normal_free]] = 0.0
        target[d.wz[stick]] = start.u[d.wz[stick]]
        if self.dilating:  # u_r = -g_dil at the slip of the targets (a platen's for corners)
            g = self.dilation(target[d.wz], wset, start)[0]
            pressed = closed & d.normal_free
            target[d.wr[pressed]] = -g[pressed]

    def _slipping(self, wset: WallSet) -> np.ndarray:
        return np.flatnonzero((wset.status == SLIP) & self.dofs.tangent_free)

    def residual(self, u, g, wset, start):
        res = g.copy()
        slip = self._slipping(wset)
        if slip.size:
            d = self.dofs
            phi, _ = self.friction_force(-g[d.wr])
            res[d.wz[slip]] = g[d.wz[slip]] - wset.sigma[slip] * phi[slip]
        return res, ()

    def add_tangent(self, data, u, g, wset, start):
        slip = self._slipping(wset)
        if not slip.size:
            return
        _, dphi = self.friction_force(-g[self.dofs.wr])
        coef = np.zeros(self.dofs.nodes.size)
        coef[slip] = wset.sigma[slip] * dphi[slip]
        sel = coef[self.slot_owner] != 0.0
        data[self.slot_z[sel]] += coef[self.slot_owner[sel]] * data[self.slot_r[sel]]
        if self.dilating:  # u_r = -g_dil(u_z) eliminated: after the row combination
            dilation.couple_columns(data, self.col_r, self.col_z, self.col_owner,
                                    self._slope(u, wset, start))  # fmt: skip

    def complete_step(self, du, u, wset, start):
        if not self.dilating:
            return du
        return dilation.complete_step(du, self.dofs, self._slope(u, wset, start))

    def reverse(self, u, wset, start, early=False):
        """Slipping nodes that move along their friction force (sigma s > 0) go to stick.

        ``early`` (within the iterations, where the Newton creeps): only nodes that do so
        by more than ``REVERSAL_SLIP`` of the wall's largest slip, once per node and
        increment (``flips < 2``: a node that keeps changing cannot cycle).
        """
        d = self.dofs
        s = u[d.wz] - start.u[d.wz]
        s_scale = max(float(np.max(np.abs(s), initial=0.0)), 1e-300)
        tol = (REVERSAL_SLIP if early else 1e-9) * s_scale
        wrong = (wset.status == SLIP) & d.tangent_free & (wset.sigma * s > tol)
        if early:
            wrong &= wset.flips < 2
        if not np.any(wrong):
            return None
        status = np.where(wrong, STICK, wset.status).astype(np.int64)
        return WallSet(status, wset.sigma, wset.flips + wrong)

    def forces(self, u, g, wset, start):
        lam_n, lam_t = self.wall_forces(g, wset)
        return self._with_corners(lam_n, lam_t, wset.status, u, start)


@dataclass(frozen=True)
class PenaltyCoulomb(_Coulomb):
    """Penalty contact: lambda_n = k <u_r>, elastic stick k, slip at mu lambda_n.

    ``k = penalty * c``; ``entry_zr``: the CSR position of (u_z row, u_r
    column) of each wall node (the slip coupling); ``diag_pos``: the CSR
    position of each dof's diagonal entry.
    """

    entry_zr: np.ndarray = dataclasses.field(default_factory=lambda: np.zeros(0, np.int64))
    diag_pos: np.ndarray = dataclasses.field(default_factory=lambda: np.zeros(0, np.int64))

    def trial(self, u: np.ndarray, start: SolverState):
        """lambda_n, lambda_t, status, sigma, d phi / d lambda_n and k at ``u``."""
        d = self.dofs
        kn = self.wall.penalty * self.c
        pen = np.where(d.normal_free, np.maximum(u[d.wr], 0.0), 0.0)
        lam_n = kn * pen
        closed = pen > 0
        s = u[d.wz] - start.u[d.wz]
        trial = np.where(d.tangent_free, start.lam_t - kn * s, 0.0)
        phi, dphi = self.friction_force(lam_n)
        slip = (np.abs(trial) > phi) & closed
        sigma = np.sign(trial)
        lam_t = np.where(slip, sigma * phi, np.where(closed, trial, 0.0))
        status = np.where(~closed, OPEN, np.where(slip, SLIP, STICK)).astype(np.int64)
        return lam_n, lam_t, status, sigma, dphi, kn

    def next_set(self, first, u, g, wset, start, f_ext):
        status = self.trial(u, start)[2]
        changed = bool(np.any(status != wset.status)) or first
        return WallSet(status, wset.sigma, wset.flips), changed

    def constrain(self, mask, target, wset, start):
        return None  # the wall is a force of u, not a constraint

    def residual(self, u, g, wset, start):
        lam_n, lam_t = self.trial(u, start)[:2]
        res = g.copy()
        res[self.dofs.wr] += lam_n
        res[self.dofs.wz] -= lam_t
        return res, (float(np.linalg.norm(lam_n)), float(np.linalg.norm(lam_t)))

    def add_tangent(self, data, u, g, wset, start):
        d, diag = self.dofs, self.diag_pos
        _, _, st, sigma, dphi, kn = self.trial(u, start)
        data[diag[d.wr[st != OPEN]]] += kn
        data[diag[d.wz[st == STICK]]] += kn
        slip = np.flatnonzero(st == SLIP)
        if slip.size:
            # d(-lambda_t)/du_r = -sigma phi' kn in row u_z, column u_r
            data[self.entry_zr[slip]] += -sigma[slip] * dphi[slip] * kn

    def reverse(self, u, wset, start, early=False):
        return None

    def forces(self, u, g, wset, start):
        lam_n, lam_t, status = self.trial(u, start)[:3]
        held = ~self.dofs.normal_free
        if np.any(held):
            lam_n = lam_n.copy()
            lam_n[held] = -g[self.dofs.wr[held]]  # u_r held by a rough face: a reaction
            status = np.where(held, STICK, status)
        return self._with_corners(lam_n, lam_t, status, u, start)


def contact_law(wall: WallContact | None, dofs: WallDofs, c: float, asm: Assembler,
                diag_pos: np.ndarray) -> ContactLaw:  # fmt: skip
    """The law of ``wall`` on ``dofs`` with scaling ``c`` (no wall: exact over no nodes)."""
    if wall is not None and wall.method == "penalty":
        return PenaltyCoulomb(wall, dofs, c, entry_zr=csr_position(asm, dofs.wz, dofs.wr),
                              diag_pos=diag_pos)  # fmt: skip
    slot_r, slot_z, owner = row_slots(asm, dofs.nodes)
    law = ExactCoulomb(wall, dofs, c, slot_r=slot_r, slot_z=slot_z, slot_owner=owner)
    if wall is None or not wall.dilating:
        return law
    col_r, col_z, col_owner = column_slots(asm, dofs.nodes)
    return dataclasses.replace(law, col_r=col_r, col_z=col_z, col_owner=col_owner)
