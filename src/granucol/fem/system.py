"""The discretized column: loads, Dirichlet sets, the wall dofs, evaluation and reactions.

A :class:`System` is built once per :class:`~granucol.fem.problem.Problem`
and is not changed by a solve: everything a Newton iteration needs from it
(load vectors at t, the constrained dofs, the material evaluation at a
displacement, the contact law) is a function of its arguments. The contact
and merit scalings are computed here, once, from the stiffness at the
initial state.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any

import numpy as np

from granucol.constitutive.base import TangentKind, failed
from granucol.fem import linear
from granucol.fem.assembly import Assembler, weak_points
from granucol.fem.contact import ContactLaw, WallDofs, contact_law
from granucol.fem.fingerprint import fingerprint_components, fingerprint_hash
from granucol.fem.problem import Problem
from granucol.fem.state import (
    OPEN,
    STICK,
    NewtonFailure,
    SolverCounters,
    SolverOptions,
    SolverState,
)


@dataclass(frozen=True, slots=True)
class Evaluation:
    """The material state at a trial displacement: stresses, tangent, out-of-balance force.

    ``g = f_int - f_ext``: its free rows are the residual, its constrained rows
    the reactions (wall forces included).
    """

    stress: np.ndarray
    state: np.ndarray
    tangent: np.ndarray | None  # None where the evaluation asked for no tangent
    g: np.ndarray
    f_int: np.ndarray


def _dirichlet_sets(problem: Problem) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """(dofs, values at amplitude 1, ramped with t) of the axis, rough faces, platens, extras."""
    mesh = problem.mesh
    dofs: list[np.ndarray] = [2 * mesh.axis_nodes]
    vals: list[np.ndarray] = [np.zeros(mesh.axis_nodes.size)]
    ramps: list[np.ndarray] = [np.zeros(mesh.axis_nodes.size, dtype=bool)]
    for face, nodes, sign in ((problem.top, mesh.top_nodes, 1.0),
                              (problem.bottom, mesh.bottom_nodes, -1.0)):  # fmt: skip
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
    return d[keep], v[keep], rmp[keep]


class System:
    """The discretized problem: assembler, load vectors, Dirichlet and wall dof sets."""

    def __init__(
        self,
        problem: Problem,
        linear_solver: str = "auto",
        tangent: str = "material",
        tangent_step: float = 1e-8,
        counters: SolverCounters | None = None,
        assembler: Assembler | None = None,
    ):
        if tangent not in ("material", "numerical"):
            raise ValueError(f"tangent must be 'material' or 'numerical', got {tangent!r}")
        self.tangent_mode = tangent
        #: what the solves on this system ran (shared by the stages of a load history)
        self.counters = counters if counters is not None else SolverCounters()
        #: where a list, every increment tried appends an IncrementLog (ABAQUS's .msg file)
        self.increment_log: list | None = None
        self.tangent_step = float(tangent_step)
        self.problem = problem
        self.mesh = mesh = problem.mesh
        # a system on the same mesh (the stages of one run) hands over its assembler
        same_mesh = assembler is not None and assembler.mesh is mesh
        self.asm = assembler if same_mesh else Assembler(mesh)
        self.linear_solver = linear_solver
        #: the Newton matrices' pattern in band storage, where a band solver may be used
        self.band = self.asm.band_layout() if linear_solver in ("auto", "band") else None
        self.solver = linear.resolve(linear_solver, self.band)
        self.n_dofs = nd = mesh.n_dofs
        self.top_nodes, self.bottom_nodes = mesh.top_nodes, mesh.bottom_nodes
        self.f_top = self.asm.pressure_load(mesh.top_edges, 1.0, +1.0)
        self.f_bottom = self.asm.pressure_load(mesh.bottom_edges, 1.0, -1.0)
        self.f_body = self.asm.body_force(1.0)
        self.dir_dofs, self.dir_vals, self.dir_ramp = _dirichlet_sets(problem)
        self.is_dirichlet = np.zeros(nd, dtype=bool)
        self.is_dirichlet[self.dir_dofs] = True
        self.face_uz = np.zeros(nd, dtype=bool)
        for face, nodes in ((problem.top, self.top_nodes), (problem.bottom, self.bottom_nodes)):
            if face.holds_uz:
                self.face_uz[2 * nodes + 1] = True
        # CSR helpers on the fixed pattern
        indptr = self.asm._indptr
        self.row_of = np.repeat(np.arange(nd), np.diff(indptr))
        self.col_of = self.asm._indices.astype(np.int64)
        diag = np.flatnonzero(self.row_of == self.col_of)
        self.diag_pos = np.empty(nd, dtype=np.int64)
        self.diag_pos[self.row_of[diag]] = diag
        # the wall
        self.wall = problem.wall
        wn = mesh.wall_nodes if self.wall is not None else np.zeros(0, dtype=np.int64)
        self.dofs = WallDofs.of(wn, self.asm.nodal_areas(mesh.wall_edges)[wn],
                                self.is_dirichlet, self.face_uz)  # fmt: skip
        self._d_el = np.asarray(problem.material.elastic_tangent(4), dtype=float)
        self._d_el_norm = float(np.abs(self._d_el).max())
        # a material whose tangent never changes (linear elasticity): its stiffness is
        # assembled once, with the scales, and only copied for each Newton matrix
        self._constant_tangent = (bool(getattr(problem.material, "constant_tangent", False))
                                  and tangent == "material")
        self._k_constant = None
        self._kept: tuple[np.ndarray, np.ndarray] | None = None  # see kept_entries
        self.c_scale, self.k_scale = self._scales()
        self.contact: ContactLaw = contact_law(self.wall, self.dofs, self.c_scale, self.asm,
                                               self.diag_pos)  # fmt: skip

    # the wall dof sets, by their historical names
    wall_nodes = property(lambda self: self.dofs.nodes)
    wr = property(lambda self: self.dofs.wr)
    wz = property(lambda self: self.dofs.wz)
    wall_area = property(lambda self: self.dofs.area)
    normal_free = property(lambda self: self.dofs.normal_free)  # unilateral contact applies
    tangent_free = property(lambda self: self.dofs.tangent_free)  # friction applies
    corner = property(lambda self: self.dofs.corner)  # u_z moved by a platen or held

    def _scales(self) -> tuple[float, float]:
        """(c, k) in N/mm from the stiffness at the initial state (the prediction operator).

        c, the mean diagonal of the wall's u_r rows, makes the contact predictors
        ``lambda + c u`` and the penalty stiffness unit-consistent; k, the mean
        diagonal, weighs the constraint violation in the line-search merit.
        """
        start = self.initial_state(scaled=False)
        _, _, tangent = self._update(start, np.zeros((self.asm.n_qp, 4)), "prediction")
        K0 = self.asm.stiffness(tangent, compiled=False)  # once: not worth loading numba
        if self._constant_tangent:  # the stiffness of every Newton matrix (no floor applies)
            self._k_constant = K0
        diag = np.abs(K0.diagonal())
        k = float(np.mean(diag)) if diag.size else 0.0
        c = float(np.mean(K0.diagonal()[self.wr])) if self.wall_nodes.size else 0.0
        return c, k

    def contact_for(self, state: SolverState, opts: SolverOptions) -> ContactLaw:
        """The contact law with the scaling the state carries (that of the run's first
        system, so a resumed run or a later stage keeps it) and the options' hysteresis."""
        c = state.c_scale if state.k_scale != 0.0 else self.c_scale
        return self.contact.configured(c, opts.chatter_tol)

    def merit_scale(self, state: SolverState) -> float:
        """k of the line-search merit (N/mm): the state's, else the system's."""
        return state.k_scale if state.k_scale != 0.0 else self.k_scale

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

    def dirichlet_target(self, u: np.ndarray, t: float) -> np.ndarray:
        """``u`` with the Dirichlet dofs at their values at t."""
        target = u.copy()
        target[self.dir_dofs] = self.dirichlet_values(t)
        return target

    def fingerprint_components(
        self, path: Any = None, options: SolverOptions | None = None
    ) -> dict[str, str]:
        """Every input that changes the result, as ``{dotted name: canonical text}``.

        See :mod:`granucol.fem.fingerprint`; ``path`` and ``options`` are the
        load path and solver options of the run (a checkpoint is only valid for
        the same ones).
        """
        solver = {"linear_solver": self.solver, "tangent": self.tangent_mode,
                  "tangent_step": self.tangent_step}  # fmt: skip
        return fingerprint_components(self.problem, path, options, solver)

    def fingerprint(self, path: Any = None, options: SolverOptions | None = None) -> str:
        """A hash of :meth:`fingerprint_components` (identifies a run for checkpoints)."""
        return fingerprint_hash(self.fingerprint_components(path, options))

    def initial_state(self, scaled: bool = True) -> SolverState:
        """The state before the first increment: the initial stresses and the first guess
        of the wall's active set.

        The guess is "stuck", except for a stress-free column of a material with a
        constant tangent (linear elasticity) with a face that holds u_z, which presses on
        no wall node yet and starts open: the 50 x 350 long column then converges in 4
        Newton iterations instead of 6. Without such a face the open wall would leave the
        column its axial rigid-body motion (a singular first Newton matrix: the
        force-controlled mobilization); an elasto-plastic cohesionless column keeps the
        stuck guess too: started open, Newton can wander to the stress-free apex (the cap
        uniaxial test with a numerical tangent converged to zero stress).
        """
        mat = self.problem.material
        nq = self.asm.n_qp
        stress = (
            np.zeros((nq, 4))
            if self.problem.initial_stress is None
            else np.array(self.problem.initial_stress, dtype=float).reshape(nq, 4)
        )
        nw = self.wall_nodes.size
        status = np.full(nw, STICK, dtype=np.int64)
        p = self.problem
        held = p.top.holds_uz or p.bottom.holds_uz
        if self._constant_tangent and held and p.initial_stress is None:
            status[self.dofs.normal_free & self.dofs.tangent_free] = OPEN
        return SolverState(
            t=0.0,
            u=np.zeros(self.n_dofs),
            stress=stress,
            state=np.asarray(mat.initial_state(nq), dtype=float),
            lam_n=np.zeros(nw),
            lam_t=np.zeros(nw),
            status=status,
            slip=np.zeros(nw),
            c_scale=self.c_scale if scaled else 0.0,
            k_scale=self.k_scale if scaled else 0.0,
            sliding=np.zeros(nw),
        )

    # ------------------------------------------------------------- evaluation
    def evaluate(self, u: np.ndarray, start: SolverState, t: float,
                 tangent: TangentKind = "consistent") -> Evaluation:  # fmt: skip
        """Material update from ``start`` to ``u`` and the out-of-balance force at t.

        ``tangent`` is what the caller needs (see :class:`~granucol.constitutive.base.Material`):
        ``"prediction"`` at the first iterate of an increment (``u = start.u``),
        ``"consistent"`` at the later iterates, ``"none"`` where only stresses and forces are
        needed (``Evaluation.tangent`` is then None). A point whose local integration failed
        raises :class:`NewtonFailure`: the increment is cut back, never accepted.
        """
        deps = self.asm.strain(u - start.u)  # the strain is linear in u
        self.counters.material_updates += 1
        stress, state, d = self._update(start, deps, tangent)
        if not (np.all(np.isfinite(stress)) and (d is None or np.all(np.isfinite(d)))):
            raise NewtonFailure("material update returned non-finite values")
        f_int = self.asm.internal_force(stress)
        return Evaluation(stress, state, d, f_int - self.f_ext(t), f_int)

    def _update(self, start: SolverState, deps: np.ndarray, tangent: TangentKind):
        """The material update from ``start`` by ``deps`` with the tangent the options ask for."""
        material = self.problem.material
        numerical = self.tangent_mode == "numerical" and tangent != "none"
        asked = "none" if (numerical or self._constant_tangent) else tangent
        up = material.update(start.stress, start.state, deps, asked)
        if np.any(failed(up.status)):
            bad = np.flatnonzero(failed(up.status))
            raise NewtonFailure(
                f"local integration failed at {bad.size} of {deps.shape[0]} points "
                f"(first: point {bad[0]}, status {int(up.status[bad[0]])})"
            )
        d = up.tangent
        if self._constant_tangent and tangent != "none":  # one (4, 4) for every point
            d = np.broadcast_to(self._d_el, (deps.shape[0], *self._d_el.shape))
        if numerical:
            # forward differences of the update itself: the algorithmic tangent of any
            # material, e.g. one that returns only a continuum tangent (cap-thesis)
            h = self.tangent_step
            d = np.empty((deps.shape[0], 4, 4))
            for j in range(4):
                dj = deps.copy()
                dj[:, j] += h
                sj = material.update(start.stress, start.state, dj, "none").stress
                d[:, :, j] = (sj - up.stress) / h
        return up.stress, up.state, d

    def stiffness(self, tangent: np.ndarray, opts: SolverOptions):
        """The material stiffness of a Newton matrix (a new CSR matrix: callers add to it).

        Assembled from :meth:`newton_tangent`, or, for a material with a constant tangent,
        copied from the one :meth:`_scales` assembled with the system.
        """
        if self._k_constant is None:
            return self.asm.stiffness(self.newton_tangent(tangent, opts))
        return self._k_constant.copy()

    def newton_tangent(self, tangent: np.ndarray, opts: SolverOptions) -> np.ndarray:
        """The tangent for the Newton matrix: a floor where it vanishes.

        At the apex of a cohesionless cone the algorithmic tangent is zero and
        a patch of such points makes K singular; there (||D|| below
        ``opts.tangent_floor`` of the elastic one) the matrix uses
        ``tangent_floor * D_elastic``. Residuals are untouched, so the
        converged solution is the same; only the rate near such points drops.
        A node held only by apex points (the bottom wall corner of the
        mobilization test) otherwise gets Newton steps of 1e2-1e3 mm that the
        line search can only reject; 0.1 is too stiff (the first increment of
        the mobilization test fails), 1e-4 converges fastest.
        """
        weak = weak_points(tangent, opts.tangent_floor * self._d_el_norm)
        if not np.any(weak):
            return tangent
        out = tangent.copy()
        out[weak] += opts.tangent_floor * self._d_el
        return out

    def kept_entries(self, mask: np.ndarray) -> np.ndarray:
        """1.0 for the Newton matrix entries in a free row and a free column, else 0.0
        (``mask``: the constrained dofs); the last mask's is kept, as the contact set of
        an increment settles after its first iterations."""
        last = self._kept
        if last is not None and np.array_equal(last[0], mask):
            return last[1]
        free = ~mask
        kept = (free[self.row_of] & free[self.col_of]).astype(float)
        self._kept = (mask.copy(), kept)
        return kept

    def reactions(self, ev_g: np.ndarray, st: SolverState, t: float) -> dict[str, float]:
        """Face, wall and body forces of a converged state (N, see :class:`StepResult`)."""
        p = self.problem
        top, bot = self.top_nodes, self.bottom_nodes
        corner = self.corner
        react = np.where(self.is_dirichlet, ev_g, 0.0)
        react[self.wr] = 0.0  # wall r-reactions are wall normal forces
        react[self.wz[~corner]] = 0.0
        react[self.wz[corner]] -= st.lam_t[corner]  # corner friction is wall force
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
        # friction at the face-corner wall nodes (part of wall_friction), which the face's own
        # force includes: a platen pushes its corner node against that friction too
        top_corner = np.isin(self.wall_nodes, top) & corner
        bottom_corner = np.isin(self.wall_nodes, bot) & corner
        wall_normal = float(st.lam_n.sum())
        imbalance = top_force + weight - bottom_force - wall_friction + float(other)
        scale = max(abs(top_force), abs(bottom_force), abs(wall_friction), abs(weight), 1e-300)
        return {
            "top": top_force,
            "bottom": bottom_force,
            "wall_normal": wall_normal,
            "wall_friction": wall_friction,
            "weight": weight,
            "top_corner_friction": -float(st.lam_t[top_corner].sum()),
            "bottom_corner_friction": -float(st.lam_t[bottom_corner].sum()),
            "other_axial": float(other),
            "imbalance": imbalance,
            "force_balance_error": abs(imbalance) / scale,
        }
