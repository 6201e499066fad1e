"""Incremental Newton-Raphson with contact on the rigid wall (thesis 5.4.1, 6.1.2, 6.2.1).

Each load increment solves equilibrium ``f_int(u) - f_ext(t) = wall forces``
with the material's algorithmic tangent (quadratic convergence), a
backtracking line search on a merit (the free residual norm and the
violation of the current constraint set, so it also guards the iterations
in which the contact set changes), automatic cut-back of the increment on
failure and growth after easy increments. Non-convergence
never returns a number silently: past the minimum increment the solve stops
with a message and keeps every converged step.

Wall contact, exact method (a primal-dual active set = semi-smooth Newton
on the nodal contact forces, Hueeber-Stadler-Wohlmuth 2008 for 1D Coulomb):
per wall node the normal force lambda_n >= 0 (compression) and the
tangential force lambda_t (on the body, +z) satisfy, with c > 0 a scaling
in N/mm and s the slip increment of the step,

- open   if lambda_n + c u_r <= 0: lambda_n = lambda_t = 0
- stick  if |lambda_t - c s| <= mu lambda_n: u_r = 0, s = 0
- slip   otherwise: u_r = 0, lambda_t = sigma mu(p) lambda_n, sigma = sign(lambda_t - c s)

Closed u_r and stuck u_z become Dirichlet conditions; a slip node's axial
equation becomes ``g_z - sigma phi(-g_r) = 0`` (phi = mu(p) lambda_n), a row
combination that keeps the sparsity pattern. The traps of such codes are
handled deliberately: the normal and tangential predictors use the same c
(the mean diagonal stiffness of the wall dofs), so forces and c * u are of
one scale; a node whose status flips repeatedly within an increment gets a
hysteresis band (active-set ping-pong); a wall node whose u_z is held by a
platen or support carries no friction (its axial reaction belongs to the
face), and one whose u_r is held by a rough face stays closed.

Penalty method (as ABAQUS's): lambda_n = k_n <u_r>, elastic stick with
stiffness k_t and the return map |lambda_t| <= mu lambda_n.
"""

from __future__ import annotations

import hashlib
from collections.abc import Callable, Iterator
from dataclasses import dataclass, field
from typing import Any

import numpy as np
import scipy.sparse as sp

from granucol.errors import ConvergenceError
from granucol.fem import linear
from granucol.fem.assembly import Assembler
from granucol.fem.problem import Problem

OPEN, STICK, SLIP = 0, 1, 2
STATUS_NAMES = ("open", "stick", "slip")


@dataclass(frozen=True)
class LoadPath:
    """Load parameter t from ``t_start`` to ``t_end`` in adaptive increments.

    ``dt`` is the first increment, ``dt_min`` the smallest before giving up,
    ``dt_max`` the largest (default ``dt``); increments grow by ``growth``
    after a step that took at most ``easy_iterations`` iterations and shrink
    by ``cutback`` on failure. ``times`` forces step ends at these t.
    """

    t_end: float = 1.0
    dt: float = 1.0
    dt_min: float = 1e-4
    dt_max: float | None = None
    growth: float = 1.5
    cutback: float = 0.25
    easy_iterations: int = 10
    t_start: float = 0.0
    times: tuple[float, ...] = ()

    @classmethod
    def steps(cls, n: int, t_end: float = 1.0, **kw: Any) -> LoadPath:
        """``n`` equal increments (cut back when needed)."""
        return cls(t_end=t_end, dt=t_end / n, dt_max=t_end / n, **kw)


@dataclass(frozen=True)
class SolverOptions:
    """Newton tolerances: ``||r_free|| <= rtol * F_ref + atol`` (N)."""

    rtol: float = 1e-10
    atol: float = 1e-12
    max_iterations: int = 30
    line_search: bool = True
    max_line_search: int = 6
    linear_solver: str = "auto"
    chatter_tol: float = 1e-9
    tangent_floor: float = 1e-4
    tangent: str = "material"
    tangent_step: float = 1e-8


@dataclass
class SolverState:
    """Everything needed to continue from a converged step (a checkpoint)."""

    t: float
    u: np.ndarray
    stress: np.ndarray
    state: np.ndarray
    lam_n: np.ndarray
    lam_t: np.ndarray
    status: np.ndarray
    slip: np.ndarray
    step: int = 0
    dt: float = 0.0

    def copy(self) -> SolverState:
        return SolverState(
            self.t,
            self.u.copy(),
            self.stress.copy(),
            self.state.copy(),
            self.lam_n.copy(),
            self.lam_t.copy(),
            self.status.copy(),
            self.slip.copy(),
            self.step,
            self.dt,
        )

    def arrays(self) -> dict[str, np.ndarray]:
        return {
            "t": np.array(self.t),
            "u": self.u,
            "stress": self.stress,
            "state": self.state,
            "lam_n": self.lam_n,
            "lam_t": self.lam_t,
            "status": self.status,
            "slip": self.slip,
            "step": np.array(self.step),
            "dt": np.array(self.dt),
        }

    @classmethod
    def from_arrays(cls, d: dict[str, np.ndarray]) -> SolverState:
        return cls(
            float(d["t"]),
            np.array(d["u"]),
            np.array(d["stress"]),
            np.array(d["state"]),
            np.array(d["lam_n"]),
            np.array(d["lam_t"]),
            np.array(d["status"]).astype(np.int64),
            np.array(d["slip"]),
            int(d["step"]),
            float(d["dt"]),
        )


@dataclass
class StepResult:
    """A converged increment: fields, wall quantities, reactions and the Newton log.

    ``reactions`` (N): ``top`` and ``bottom`` are the axial forces the faces
    exert on the column, compression-positive (pushing into it);
    ``wall_normal`` the total wall normal force; ``wall_friction`` the total
    wall friction on the column, positive upwards (-z, resisting a downward
    motion); ``weight`` the body force resultant (+z). ``force_balance_error``
    is |top + weight - bottom - wall_friction| / max of their magnitudes.
    """

    step: int
    t: float
    dt: float
    state: SolverState
    iterations: int
    residuals: list[float]
    reactions: dict[str, float]
    force_balance_error: float
    cutbacks: int = 0


class _Evaluation:
    __slots__ = ("stress", "state", "tangent", "g", "f_int")

    def __init__(self, stress, state, tangent, g, f_int):
        self.stress, self.state, self.tangent, self.g, self.f_int = (
            stress,
            state,
            tangent,
            g,
            f_int,
        )


class System:
    """The discretized problem: assembler, load vectors, Dirichlet and wall dof sets."""

    def __init__(
        self,
        problem: Problem,
        linear_solver: str = "auto",
        tangent: str = "material",
        tangent_step: float = 1e-8,
    ):
        if tangent not in ("material", "numerical"):
            raise ValueError(f"tangent must be 'material' or 'numerical', got {tangent!r}")
        self.tangent_mode = tangent
        self.tangent_step = float(tangent_step)
        self.problem = problem
        mesh = problem.mesh
        self.mesh = mesh
        self.asm = Assembler(mesh)
        self.solver = linear.resolve(linear_solver)
        nd = mesh.n_dofs
        self.n_dofs = nd
        top, bot = mesh.top_nodes, mesh.bottom_nodes
        self.top_nodes, self.bottom_nodes = top, bot
        self.f_top = self.asm.pressure_load(mesh.top_edges, 1.0, +1.0)
        self.f_bottom = self.asm.pressure_load(mesh.bottom_edges, 1.0, -1.0)
        self.f_body = self.asm.body_force(1.0)
        # Dirichlet: (dof, value at amplitude 1, kind) kind 0 = constant, 1 = face top, ...
        dofs: list[np.ndarray] = [2 * mesh.axis_nodes]
        vals: list[np.ndarray] = [np.zeros(mesh.axis_nodes.size)]
        ramps: list[np.ndarray] = [np.zeros(mesh.axis_nodes.size, dtype=bool)]
        for face, nodes, sign in ((problem.top, top, 1.0), (problem.bottom, bot, -1.0)):
            if face.rough:
                dofs.append(2 * nodes)
                vals.append(np.zeros(nodes.size))
                ramps.append(np.zeros(nodes.size, dtype=bool))
            if face.holds_uz:
                dofs.append(2 * nodes + 1)
                vals.append(np.full(nodes.size, sign * float(face.displacement)))
                ramps.append(np.full(nodes.size, face.ramp))
        if problem.prescribed is not None:
            pd, pv = problem.prescribed
            dofs.append(np.asarray(pd, dtype=np.int64))
            vals.append(np.asarray(pv, dtype=float))
            ramps.append(np.ones(len(pd), dtype=bool))
        d = np.concatenate(dofs)
        v = np.concatenate(vals)
        rmp = np.concatenate(ramps)
        # later entries win on duplicates
        _, last = np.unique(d[::-1], return_index=True)
        keep = d.size - 1 - last
        self.dir_dofs = d[keep]
        self.dir_vals = v[keep]
        self.dir_ramp = rmp[keep]
        self.is_dirichlet = np.zeros(nd, dtype=bool)
        self.is_dirichlet[self.dir_dofs] = True
        self.face_uz = np.zeros(nd, dtype=bool)
        for face, nodes in ((problem.top, top), (problem.bottom, bot)):
            if face.holds_uz:
                self.face_uz[2 * nodes + 1] = True
        # wall
        wall = problem.wall
        self.wall = wall
        wn = mesh.wall_nodes if wall is not None else np.zeros(0, dtype=np.int64)
        self.wall_nodes = wn
        self.wr, self.wz = 2 * wn, 2 * wn + 1
        self.wall_area = self.asm.nodal_areas(mesh.wall_edges)[wn]
        self.normal_free = ~self.is_dirichlet[self.wr]  # unilateral contact applies
        self.tangent_free = ~self.is_dirichlet[self.wz]  # friction applies
        # wall nodes moved axially by a platen or held by a support (face corners)
        self.corner = self.face_uz[self.wz]
        # CSR helpers on the fixed pattern
        indptr, indices = self.asm._indptr, self.asm._indices
        self.row_of = np.repeat(np.arange(nd), np.diff(indptr))
        self.col_of = indices.astype(np.int64)
        diag = np.flatnonzero(self.row_of == self.col_of)
        self.diag_pos = np.empty(nd, dtype=np.int64)
        self.diag_pos[self.row_of[diag]] = diag
        # slot pairs (row u_r, row u_z) of each wall node: identical column lists
        rs, zs, owner = [], [], []
        for k, n in enumerate(wn):
            a0, a1 = indptr[2 * n], indptr[2 * n + 1]
            b0, b1 = indptr[2 * n + 1], indptr[2 * n + 2]
            if a1 - a0 != b1 - b0:  # pragma: no cover - pattern invariant
                raise AssertionError("u_r and u_z rows of a node differ in pattern")
            rs.append(np.arange(a0, a1))
            zs.append(np.arange(b0, b1))
            owner.append(np.full(a1 - a0, k))
        self.slot_r = np.concatenate(rs) if rs else np.zeros(0, dtype=np.int64)
        self.slot_z = np.concatenate(zs) if zs else np.zeros(0, dtype=np.int64)
        self.slot_owner = np.concatenate(owner) if owner else np.zeros(0, dtype=np.int64)
        self.c_scale = 0.0  # contact scaling, set from the first stiffness
        self.k_scale = 0.0  # stiffness scale of the line-search merit (N/mm), likewise
        el = getattr(problem.material, "elastic_tangent", None)
        self._d_el = np.asarray(el(4), dtype=float) if callable(el) else None
        self._d_el_norm = float(np.abs(self._d_el).max()) if self._d_el is not None else 0.0

    # ------------------------------------------------------------------ loads
    def f_ext(self, t: float) -> np.ndarray:
        p = self.problem
        f = p.top.pressure * p.top.amplitude(t) * self.f_top
        f = f + p.bottom.pressure * p.bottom.amplitude(t) * self.f_bottom
        if p.body_force:
            f = f + p.body_force * (t if p.ramp_body_force else 1.0) * self.f_body
        return f

    def dirichlet_values(self, t: float) -> np.ndarray:
        return np.where(self.dir_ramp, t, 1.0) * self.dir_vals

    def fingerprint(self) -> str:
        """Identifies the discretization for checkpoints."""
        p = self.problem
        h = hashlib.sha256()
        h.update(self.mesh.nodes.tobytes())
        h.update(self.mesh.elements.tobytes())
        h.update(repr((self.mesh.rule, p.top, p.bottom, p.body_force)).encode())
        h.update(repr(p.wall).encode())
        h.update(_material_key(p.material).encode())
        return h.hexdigest()[:16]

    def initial_state(self) -> SolverState:
        mat = self.problem.material
        nq = self.asm.n_qp
        stress = (
            np.zeros((nq, 4))
            if self.problem.initial_stress is None
            else np.array(self.problem.initial_stress, dtype=float).reshape(nq, 4)
        )
        nw = self.wall_nodes.size
        return SolverState(
            t=0.0,
            u=np.zeros(self.n_dofs),
            stress=stress,
            state=np.asarray(mat.initial_state(nq), dtype=float),
            lam_n=np.zeros(nw),
            lam_t=np.zeros(nw),
            status=np.full(nw, STICK, dtype=np.int64),
            slip=np.zeros(nw),
        )

    # ------------------------------------------------------------- evaluation
    def evaluate(self, u: np.ndarray, start: SolverState, t: float) -> _Evaluation:
        deps = self.asm.strain(u) - self.asm.strain(start.u)
        material = self.problem.material
        stress, state, tangent = material.update(start.stress, start.state, deps)
        if self.tangent_mode == "numerical":
            # forward differences of the update itself: the algorithmic tangent of any
            # material, e.g. one that returns only a continuum tangent (cap-thesis)
            h = self.tangent_step
            tangent = np.empty((deps.shape[0], 4, 4))
            for j in range(4):
                d = deps.copy()
                d[:, j] += h
                sj, _, _ = material.update(start.stress, start.state, d)
                tangent[:, :, j] = (sj - stress) / h
        if not (np.all(np.isfinite(stress)) and np.all(np.isfinite(tangent))):
            raise FloatingPointError("material update returned non-finite values")
        f_int = self.asm.internal_force(stress)
        return _Evaluation(stress, state, tangent, f_int - self.f_ext(t), f_int)

    def corner_friction(
        self, lam_n: np.ndarray, u: np.ndarray, start_u: np.ndarray, status: np.ndarray
    ) -> tuple[np.ndarray, np.ndarray]:
        """Friction at face-corner wall nodes, whose axial motion the face prescribes.

        Such a node slides with the platen: its slip s is known, so Coulomb
        friction is -sign(s) mu(p) lambda_n, split off the node's axial reaction
        (which otherwise would count it as platen force). A node that does not
        move (a support) is stuck with an indeterminate friction: 0, all of its
        axial reaction goes to the support.
        """
        lam_t = np.zeros(self.wall_nodes.size)
        if not np.any(self.corner):
            return lam_t, status
        s = u[self.wz] - start_u[self.wz]
        scale = max(float(np.max(np.abs(u), initial=0.0)), 1e-300)
        moving = self.corner & (np.abs(s) > 1e-12 * scale) & (lam_n > 0) & (status != OPEN)
        phi, _ = self.friction_force(lam_n)
        lam_t[moving] = -np.sign(s[moving]) * phi[moving]
        status = status.copy()
        status[moving] = SLIP
        return lam_t, status

    def newton_tangent(self, tangent: np.ndarray, opts: SolverOptions) -> np.ndarray:
        """The tangent for the Newton matrix: a floor where it vanishes.

        At the apex of a cohesionless cone the algorithmic tangent is zero and
        a patch of such points makes K singular; there (||D|| below
        ``opts.tangent_floor`` of the elastic one) the matrix uses
        ``tangent_floor * D_elastic``. Residuals are untouched, so the
        converged solution is the same; only the rate near such points drops.
        The default 1e-4 (was 1e-6): a node held only by apex points (the
        bottom wall corner of the mobilization test, an element 0.5 mm wide on
        the 75 x 25 mesh) otherwise gets Newton steps of 1e2-1e3 mm that the
        line search can only reject; 1e-4 halves the time of that run, 0.1
        is too stiff (the first increment fails).
        """
        if self._d_el is None:
            return tangent
        size = np.abs(tangent).reshape(tangent.shape[0], -1).max(axis=1)
        weak = size < opts.tangent_floor * self._d_el_norm
        if not np.any(weak):
            return tangent
        out = tangent.copy()
        out[weak] += opts.tangent_floor * self._d_el
        return out

    def friction_force(self, lam_n: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """phi = mu(p) lambda_n and d phi / d lambda_n at nodal normal forces."""
        if self.wall is None:
            z = np.zeros_like(lam_n)
            return z, z
        p = np.maximum(lam_n, 0.0) / self.wall_area
        mu, dmu = self.wall.friction(p)
        return mu * np.maximum(lam_n, 0.0), mu + dmu * p

    def reactions(self, ev_g: np.ndarray, st: SolverState, t: float) -> dict[str, float]:
        p = self.problem
        top, bot = self.top_nodes, self.bottom_nodes
        react = np.where(self.is_dirichlet, ev_g, 0.0)
        react[self.wr] = 0.0  # wall r-reactions are wall normal forces
        react[self.wz[~self.corner]] = 0.0
        react[self.wz[self.corner]] -= st.lam_t[self.corner]  # corner friction is wall force
        f_top = p.top.pressure * p.top.amplitude(t) * self.f_top
        f_bot = p.bottom.pressure * p.bottom.amplitude(t) * self.f_bottom
        top_force = float(np.sum(f_top[2 * top + 1] + react[2 * top + 1]))
        bottom_force = -float(np.sum(f_bot[2 * bot + 1] + react[2 * bot + 1]))
        weight = (
            float(p.body_force * (t if p.ramp_body_force else 1.0) * self.f_body.sum())
            if p.body_force
            else 0.0
        )
        other = np.where(self.is_dirichlet & ~self.face_uz, react, 0.0)[1::2].sum()
        wall_friction = -float(st.lam_t.sum())
        wall_normal = float(st.lam_n.sum())
        imbalance = top_force + weight - bottom_force - wall_friction + float(other)
        scale = max(abs(top_force), abs(bottom_force), abs(wall_friction), abs(weight), 1e-300)
        return {
            "top": top_force,
            "bottom": bottom_force,
            "wall_normal": wall_normal,
            "wall_friction": wall_friction,
            "weight": weight,
            "other_axial": float(other),
            "imbalance": imbalance,
            "force_balance_error": abs(imbalance) / scale,
        }


def _material_key(material: Any) -> str:
    """A stable description of a material (its repr unless that is an address)."""
    text = repr(material)
    if " at 0x" not in text:
        return text
    items = sorted(
        (k, v) for k, v in vars(material).items() if isinstance(v, int | float | str | tuple)
    )
    return f"{type(material).__name__}{items}"


def _merge_sets(sys: System, status: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Constrained dof mask and the wall indices with slip coupling."""
    mask = sys.is_dirichlet.copy()
    if sys.wall is not None and sys.wall.method == "exact":
        closed = status != OPEN
        mask[sys.wr[closed]] = True
        stick = (status == STICK) & sys.tangent_free
        mask[sys.wz[stick]] = True
    return mask, np.flatnonzero((status == SLIP) & sys.tangent_free)


class _Newton:
    """One increment from ``start`` to load parameter ``t``."""

    def __init__(self, sys: System, opts: SolverOptions, start: SolverState, t: float):
        self.sys, self.opts, self.start, self.t = sys, opts, start, t

    # -------------------------------------------------------- contact (exact)
    def _exact_forces(self, ev: _Evaluation, status: np.ndarray):
        sys = self.sys
        g = ev.g
        closed = status != OPEN
        lam_n = np.where(closed, -g[sys.wr], 0.0)
        lam_t = np.where(closed & sys.tangent_free, g[sys.wz], 0.0)
        slip = status == SLIP
        if np.any(slip):
            phi, _ = sys.friction_force(lam_n)
            lam_t = np.where(slip & sys.tangent_free, self.sigma * phi, lam_t)
        return lam_n, lam_t

    def _update_status(self, u, lam_n, lam_t, status, flips, f_scale):
        sys = self.sys
        c = sys.c_scale
        tol = self.opts.chatter_tol * f_scale * np.where(flips >= 3, 1e3, 1.0)
        s = u[sys.wz] - self.start.u[sys.wz]
        pn = lam_n + c * u[sys.wr]
        new = status.copy()
        # normal: hysteresis of tol around the switch
        closed = status != OPEN
        open_now = np.where(closed, pn < -tol, pn <= tol)
        open_now &= sys.normal_free
        xi = lam_t - c * s
        phi, _ = sys.friction_force(np.maximum(pn, 0.0))
        over = np.abs(xi) - phi
        was_slip = status == SLIP
        slip_now = np.where(was_slip, over > -tol, over > tol)
        slip_now &= sys.tangent_free
        new = np.where(open_now, OPEN, np.where(slip_now, SLIP, STICK))
        # a slipping node keeps its direction within the increment (flipping it with xi
        # makes the first increments of a soft material cycle); a converged slip against
        # its own friction force is caught in ``run`` and sent through stick
        sigma = np.where(was_slip & slip_now, self.sigma, np.sign(xi))
        sigma[sigma == 0] = 1.0
        return new.astype(np.int64), sigma

    def _wrong_direction(self, u: np.ndarray, status: np.ndarray) -> np.ndarray:
        """Slipping nodes that move along their friction force (sigma * s > 0)."""
        sys = self.sys
        s = u[sys.wz] - self.start.u[sys.wz]
        tol = 1e-9 * max(float(np.max(np.abs(s), initial=0.0)), 1e-300)
        return (status == SLIP) & sys.tangent_free & (self.sigma * s > tol)

    # ---------------------------------------------------------- contact (penalty)
    def _penalty(self, u):
        sys = self.sys
        kn = sys.wall.penalty * sys.c_scale
        kt = kn
        pen = np.where(sys.normal_free, np.maximum(u[sys.wr], 0.0), 0.0)
        lam_n = kn * pen
        closed = pen > 0
        s = u[sys.wz] - self.start.u[sys.wz]
        trial = np.where(sys.tangent_free, self.start.lam_t - kt * s, 0.0)
        phi, dphi = sys.friction_force(lam_n)
        slip = (np.abs(trial) > phi) & closed
        sigma = np.sign(trial)
        lam_t = np.where(slip, sigma * phi, np.where(closed, trial, 0.0))
        status = np.where(~closed, OPEN, np.where(slip, SLIP, STICK)).astype(np.int64)
        return lam_n, lam_t, status, sigma, dphi, kn, kt

    # ------------------------------------------------------------ system
    def _residual_and_matrix(self, ev, status, need_matrix=True):
        """Effective residual (free rows meaningful) and matrix data on the fixed pattern."""
        sys = self.sys
        res = ev.g.copy()
        K = sys.asm.stiffness(sys.newton_tangent(ev.tangent, self.opts)) if need_matrix else None
        data = K.data if K is not None else None
        mask, slip_idx = _merge_sets(sys, status)
        extra = None
        if sys.wall is not None and sys.wall.method == "exact" and slip_idx.size:
            lam_n = -ev.g[sys.wr]
            phi, dphi = sys.friction_force(lam_n)
            res[sys.wz[slip_idx]] = ev.g[sys.wz[slip_idx]] - self.sigma[slip_idx] * phi[slip_idx]
            if data is not None:
                coef = np.zeros(sys.wall_nodes.size)
                coef[slip_idx] = self.sigma[slip_idx] * dphi[slip_idx]
                sel = coef[sys.slot_owner] != 0.0
                data[sys.slot_z[sel]] += coef[sys.slot_owner[sel]] * data[sys.slot_r[sel]]
        elif sys.wall is not None and sys.wall.method == "penalty":
            lam_n, lam_t, st, sigma, dphi, kn, kt = self._penalty(self._u)
            res[sys.wr] += lam_n
            res[sys.wz] -= lam_t
            extra = (lam_n, lam_t, st)
            if data is not None:
                closed = st != OPEN
                d = sys.diag_pos
                data[d[sys.wr[closed]]] += kn
                stick = st == STICK
                data[d[sys.wz[stick]]] += kt
                slip = np.flatnonzero(st == SLIP)
                if slip.size:
                    # d(-lambda_t)/du_r = -sigma phi' kn in row u_z, column u_r
                    coef = np.zeros(sys.wall_nodes.size)
                    coef[slip] = -sigma[slip] * dphi[slip] * kn
                    pos = self._entry(sys.wz[slip], sys.wr[slip])
                    data[pos] += coef[slip]
        return res, K, mask, extra

    def _entry(self, rows: np.ndarray, cols: np.ndarray) -> np.ndarray:
        indptr, indices = self.sys.asm._indptr, self.sys.asm._indices
        out = np.empty(rows.size, dtype=np.int64)
        for k, (r, c) in enumerate(zip(rows, cols, strict=True)):
            a, b = indptr[r], indptr[r + 1]
            out[k] = a + int(np.searchsorted(indices[a:b], c))
        return out

    def _solve(self, K: sp.csr_matrix, res: np.ndarray, mask: np.ndarray, du_c: np.ndarray):
        sys = self.sys
        free = ~mask
        rhs_c = np.where(mask, du_c, 0.0)
        b = -res - K @ rhs_c
        b[mask] = rhs_c[mask]
        data = K.data.copy()
        data *= free[sys.row_of] & free[sys.col_of]
        data[sys.diag_pos[mask]] = 1.0
        A = sp.csr_matrix((data, K.indices, K.indptr), shape=K.shape)
        symmetric = self._symmetric
        x = linear.solve(A, b, sys.solver, symmetric=symmetric)
        if not np.all(np.isfinite(x)):
            raise FloatingPointError("linear solve returned non-finite values (singular system?)")
        return x

    def _targets(self, u: np.ndarray, status: np.ndarray, mask: np.ndarray) -> np.ndarray:
        sys = self.sys
        target = u.copy()
        target[sys.dir_dofs] = sys.dirichlet_values(self.t)
        if sys.wall is not None and sys.wall.method == "exact":
            closed = (status != OPEN) & sys.normal_free
            target[sys.wr[closed]] = 0.0
            stick = (status == STICK) & sys.tangent_free
            target[sys.wz[stick]] = self.start.u[sys.wz[stick]]
        return np.where(mask, target - u, 0.0)

    # ------------------------------------------------------------ driver
    def run(self) -> tuple[SolverState, int, list[float], np.ndarray]:
        sys, opts, start = self.sys, self.opts, self.start
        u = start.u.copy()
        status = start.status.copy()
        self.sigma = np.where(start.lam_t != 0, np.sign(start.lam_t), 1.0)
        flips = np.zeros(status.size, dtype=np.int64)
        residuals: list[float] = []
        f_ext = sys.f_ext(self.t)
        exact = sys.wall is not None and sys.wall.method == "exact"
        self._u = u
        ev = sys.evaluate(u, start, self.t)
        if sys.k_scale == 0.0:
            K0 = sys.asm.stiffness(ev.tangent)
            diag = np.abs(K0.diagonal())
            sys.k_scale = float(np.mean(diag)) if diag.size else 0.0
            if sys.c_scale == 0.0 and sys.wall_nodes.size:
                sys.c_scale = float(np.mean(K0.diagonal()[sys.wr]))
        lam_n = lam_t = np.zeros(status.size)
        for it in range(opts.max_iterations + 1):
            self._u = u
            set_changed = it == 0
            if exact:
                lam_n, lam_t = self._exact_forces(ev, status)
                f_scale = max(np.max(np.abs(lam_n), initial=0.0), np.max(np.abs(f_ext)), 1e-300)
                if it > 0:
                    new, sigma = self._update_status(u, lam_n, lam_t, status, flips, f_scale)
                    changed = new != status
                    flips += changed
                    status, self.sigma = new, sigma
                    set_changed = bool(np.any(changed))
                else:
                    set_changed = True
            res, _, mask, extra = self._residual_and_matrix(ev, status, need_matrix=False)
            if extra is not None:
                new = extra[2]
                set_changed = bool(np.any(new != status)) or it == 0
                status = new
            du_c = self._targets(u, status, mask)
            rnorm = float(np.linalg.norm(res[~mask]))
            f_ref = max(
                float(np.linalg.norm(f_ext)),
                float(np.linalg.norm(ev.f_int)),
                float(np.linalg.norm(ev.g[mask])),
            )
            residuals.append(rnorm)
            gap = float(np.max(np.abs(du_c), initial=0.0))
            scale_u = max(float(np.max(np.abs(u), initial=0.0)), 1e-300)
            if (
                not set_changed
                and rnorm <= opts.rtol * f_ref + opts.atol
                and gap <= 1e-12 * scale_u
            ):
                wrong = self._wrong_direction(u, status) if exact else None
                if wrong is not None and np.any(wrong):
                    # slip along the friction force: reverse through stick and go on
                    status = np.where(wrong, STICK, status).astype(np.int64)
                    flips += wrong
                    continue_ = True
                    res, _, mask, extra = self._residual_and_matrix(ev, status, need_matrix=False)
                    du_c = self._targets(u, status, mask)
                else:
                    continue_ = False
            else:
                continue_ = None
            if continue_ is False:
                self.final_g = ev.g
                return self._finish(u, ev, status, lam_n, lam_t, extra), it, residuals, flips
            if it == opts.max_iterations:
                break
            self._symmetric = not (np.any(status == SLIP) and sys.wall is not None)
            if sys.wall is not None and sys.wall.method == "penalty":
                self._symmetric = self._symmetric and not np.any(status == SLIP)
            _, K, _, _ = self._residual_and_matrix(ev, status)  # K only when needed
            du = self._solve(K, res, mask, du_c)
            alpha, ev_new = 1.0, None
            u_try = u + du
            self._u = u_try
            ev_new = sys.evaluate(u_try, start, self.t)
            # the merit adds to the free residual the violation of the constraints of the
            # current set (a stuck node away from its position, a closed node off the wall, a
            # platen not yet at its value): a merit also right after a change of the contact
            # set, which the Newton step closes exactly, so the full step is not taken blind
            # there (penalty: the residual is a function of u alone, a merit at any status)
            if opts.line_search and it > 0:
                r_try = self._merit(ev_new, status, u_try)
                best = (r_try, 1.0, ev_new, u_try)
                r0 = self._merit_value(rnorm, du_c)
                a = 1.0
                for _ in range(opts.max_line_search):
                    if best[0] <= (1.0 - 1e-4 * best[1]) * r0 or r0 == 0.0:
                        break
                    # quadratic interpolation of ||r||^2 on [0, a], safeguarded
                    denom = r_try**2 - r0**2 + 2 * a * r0**2
                    a_new = a * r0**2 / denom if denom > 0 else 0.5 * a
                    a = float(np.clip(a_new, 0.1 * a, 0.5 * a))
                    u_try = u + a * du
                    self._u = u_try
                    ev_try = sys.evaluate(u_try, start, self.t)
                    r_try = self._merit(ev_try, status, u_try)
                    if r_try < best[0]:
                        best = (r_try, a, ev_try, u_try)
                _, alpha, ev_new, u_try = best
            u = u_try
            ev = ev_new
            if not np.all(np.isfinite(u)):
                raise FloatingPointError("non-finite displacements")
            _ = alpha
        raise ConvergenceError(
            f"Newton did not converge in {opts.max_iterations} iterations at t = {self.t:.6g} "
            f"(residual {residuals[-1]:.3e}, first {residuals[0]:.3e})"
        )

    def _merit(self, ev, status, u) -> float:
        self._u = u
        res, _, mask, _ = self._residual_and_matrix(ev, status, need_matrix=False)
        return self._merit_value(float(np.linalg.norm(res[~mask])), self._targets(u, status, mask))

    def _merit_value(self, rnorm: float, gap: np.ndarray) -> float:
        """``sqrt(||r_free||^2 + (k ||gap||)^2)``, k the mean diagonal stiffness (N/mm)."""
        k = self.sys.k_scale
        return float(np.hypot(rnorm, k * np.linalg.norm(gap)))

    def _finish(self, u, ev, status, lam_n, lam_t, extra) -> SolverState:
        sys, start = self.sys, self.start
        if extra is not None:
            lam_n, lam_t = extra[0], extra[1]
        elif sys.wall is not None:
            lam_n, lam_t = self._exact_forces(ev, status)
        s = u[sys.wz] - start.u[sys.wz] if sys.wall is not None else np.zeros(0)
        if sys.wall is not None and sys.wall.method == "penalty" and not np.all(sys.normal_free):
            lam_n = np.asarray(lam_n, dtype=float).copy()
            held = ~sys.normal_free
            lam_n[held] = -ev.g[sys.wr[held]]  # u_r held by a rough face: a reaction
            status = np.where(held, STICK, status)
        if sys.wall is not None and np.any(sys.corner):
            lam_t = np.asarray(lam_t, dtype=float).copy()
            corner_t, status = sys.corner_friction(lam_n, u, start.u, status)
            lam_t[sys.corner] = corner_t[sys.corner]
        return SolverState(
            t=self.t,
            u=u,
            stress=ev.stress,
            state=ev.state,
            lam_n=np.asarray(lam_n, dtype=float),
            lam_t=np.asarray(lam_t, dtype=float),
            status=status,
            slip=start.slip + np.where(status == SLIP, s, 0.0),
            step=start.step + 1,
            dt=self.t - start.t,
        )


StepCallback = Callable[[StepResult], bool | None]


def iter_solve(
    problem: Problem,
    path: LoadPath | None = None,
    options: SolverOptions | None = None,
    start: SolverState | None = None,
    system: System | None = None,
    log: Callable[[str], None] | None = None,
) -> Iterator[StepResult]:
    """Yield a :class:`StepResult` per converged increment (a driver may stop at any time).

    Raises :class:`ConvergenceError` when an increment fails below
    ``path.dt_min`` (the steps yielded so far stay valid).
    """
    path = path or LoadPath()
    opts = options or SolverOptions()
    sys = system or System(problem, opts.linear_solver, opts.tangent, opts.tangent_step)
    state = start.copy() if start is not None else sys.initial_state()
    if start is None and path.t_start:
        state.t = path.t_start
    dt_max = path.dt_max if path.dt_max is not None else path.dt
    dt = state.dt if (start is not None and state.dt > 0) else path.dt
    dt = min(dt, dt_max)
    t_eps = 1e-12 * max(abs(path.t_end), 1.0)
    marks = sorted(m for m in path.times if m > state.t + t_eps)
    while state.t < path.t_end - t_eps:
        t_target = min(state.t + dt, path.t_end)
        if marks and t_target > marks[0] - t_eps:
            t_target = marks[0]
        if path.t_end - t_target < 0.01 * dt:
            t_target = path.t_end
        cutbacks = 0
        while True:
            try:
                newton = _Newton(sys, opts, state, t_target)
                new_state, iters, residuals, _ = newton.run()
                break
            except (ConvergenceError, FloatingPointError, ArithmeticError, ValueError,
                    np.linalg.LinAlgError, RuntimeError) as exc:  # fmt: skip
                step = t_target - state.t
                cutbacks += 1
                if log:
                    log(f"step {state.step + 1}: cut back at t = {t_target:.6g} ({exc})")
                step *= path.cutback
                if step < path.dt_min * (1 - 1e-9):
                    raise ConvergenceError(
                        f"no convergence at t = {t_target:.6g} with the minimum increment "
                        f"{path.dt_min:g} ({exc}); results kept up to t = {state.t:.6g} "
                        f"(step {state.step})"
                    ) from exc
                t_target = state.t + step
                dt = step
        ev_g = newton.final_g
        reactions = sys.reactions(ev_g, new_state, t_target)
        if iters <= path.easy_iterations and cutbacks == 0:
            dt = min(dt * path.growth, dt_max)
        new_state.dt = dt
        if marks and abs(t_target - marks[0]) <= t_eps:
            marks.pop(0)
        t_prev = state.t
        state = new_state
        yield StepResult(
            step=state.step,
            t=state.t,
            dt=state.t - t_prev,
            state=state,
            iterations=iters,
            residuals=residuals,
            reactions=reactions,
            force_balance_error=reactions["force_balance_error"],
            cutbacks=cutbacks,
        )


@dataclass
class Result:
    """All converged steps of a solve, and why it stopped."""

    problem: Problem
    system: System
    steps: list[StepResult] = field(default_factory=list)
    converged: bool = True
    message: str = ""

    @property
    def last(self) -> StepResult:
        if not self.steps:
            raise ConvergenceError(self.message or "no converged step")
        return self.steps[-1]

    def raise_if_failed(self) -> None:
        if not self.converged:
            raise ConvergenceError(self.message)


def solve(
    problem: Problem,
    path: LoadPath | None = None,
    options: SolverOptions | None = None,
    start: SolverState | None = None,
    on_step: StepCallback | None = None,
    previous: list[StepResult] | None = None,
    log: Callable[[str], None] | None = None,
    system: System | None = None,
) -> Result:
    """Solve along ``path``; ``on_step`` may return True to stop after a step.

    ``start`` continues from a saved state (a checkpoint), ``previous`` are the
    steps before it (kept in the result).

    A failure below the minimum increment does not raise: the result has
    ``converged = False``, the message, and every converged step.
    """
    opts = options or SolverOptions()
    sys = system or System(problem, opts.linear_solver, opts.tangent, opts.tangent_step)
    result = Result(problem=problem, system=sys, steps=list(previous or []))
    try:
        for step in iter_solve(problem, path, opts, start=start, system=sys, log=log):
            result.steps.append(step)
            if on_step is not None and on_step(step):
                break
    except ConvergenceError as exc:
        result.converged = False
        result.message = str(exc)
    return result


__all__ = [
    "LoadPath",
    "OPEN",
    "Result",
    "SLIP",
    "STATUS_NAMES",
    "STICK",
    "SolverOptions",
    "SolverState",
    "StepResult",
    "System",
    "iter_solve",
    "solve",
]
