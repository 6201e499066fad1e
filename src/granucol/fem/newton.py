"""One load increment by Newton-Raphson with a line search (thesis 5.4.1).

Each increment solves equilibrium ``f_int(u) - f_ext(t) = wall forces``
with the material's algorithmic tangent (quadratic convergence) and a
backtracking line search on a merit: the free residual norm and the
violation of the current constraint set, so it also guards the iterations
in which the contact set changes. The wall enters only through the
:class:`~granucol.fem.contact.ContactLaw` of the system. Failure (an
exhausted iteration budget, non-finite values, a singular matrix) raises
:class:`~granucol.fem.state.NewtonFailure`: the caller cuts back.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass, field
from typing import Any

import numpy as np
import scipy.sparse as sp

from granucol.errors import ConvergenceError
from granucol.fem import linear
from granucol.fem.contact import ContactLaw, WallSet
from granucol.fem.state import SLIP, NewtonFailure, SolverOptions, SolverState
from granucol.fem.system import Evaluation, System

#: a line search that keeps less than CRAWL_STEP of the Newton step, CRAWL_ITERATIONS times in
#: a row, marks a Newton that creeps: with ``SolverOptions.early_reversal`` its contact set is
#: then checked for slip along its own friction force
CRAWL_STEP = 0.1
CRAWL_ITERATIONS = 5


@dataclass(frozen=True)
class Increment:
    """A converged increment: the new state, the iterations, residual norms and ``g``."""

    state: SolverState
    iterations: int
    residuals: list[float]
    g: np.ndarray  # f_int - f_ext at the solution: the reactions in its constrained rows


@dataclass(frozen=True)
class IncrementLog:
    """One increment tried: its load parameter, the free residual norm (N) of every iterate,
    the force scale of the stopping test (N) and whether it converged."""

    t_start: float
    t: float
    residuals: list[float]
    force_scale: float
    converged: bool

    @property
    def iterations(self) -> int:
        return max(len(self.residuals) - 1, 0)


@dataclass(frozen=True)
class _Linearization:
    residual: np.ndarray  # effective residual (free rows meaningful)
    mask: np.ndarray  # constrained dofs: Dirichlet and the wall's constraints
    du_c: np.ndarray  # the displacement that closes the constraints (0 off the mask)
    force_norms: tuple[float, ...]  # wall forces not in g's constrained rows


def _linearize(system: System, law: ContactLaw, u: np.ndarray, ev: Evaluation, wset: WallSet,
               start: SolverState, t: float) -> _Linearization:  # fmt: skip
    mask = system.is_dirichlet.copy()
    target = system.dirichlet_target(u, t)
    law.constrain(mask, target, wset, start)
    res, norms = law.residual(u, ev.g, wset, start)
    return _Linearization(res, mask, np.where(mask, target - u, 0.0), norms)


def _merit(k: float, rnorm: float, gap: np.ndarray) -> float:
    """``sqrt(||r_free||^2 + (k ||gap||)^2)``, k the mean diagonal stiffness (N/mm)."""
    return float(np.hypot(rnorm, k * np.linalg.norm(gap)))


def line_search(trial: Callable[[float], tuple[float, Any]], r0: float, full: tuple[float, Any],
                max_trials: int) -> tuple[float, Any]:  # fmt: skip
    """Backtrack along a Newton step until the merit drops (Armijo, 1e-4).

    ``trial(a)`` evaluates the merit at the fraction ``a`` of the step and
    returns it with whatever the caller needs of that point; ``full`` is that
    pair at ``a = 1`` and ``r0`` the merit at ``a = 0``. Each new ``a`` is the
    minimizer of the quadratic through ``r0``, the slope ``-r0^2`` (a Newton
    step) and the last trial, kept within [0.1 a, 0.5 a]. Returns the best
    point's ``(a, payload)``.
    """
    r_try, payload = full
    best = (r_try, 1.0, payload)
    a = 1.0
    for _ in range(max_trials):
        if best[0] <= (1.0 - 1e-4 * best[1]) * r0 or r0 == 0.0:
            break
        denom = r_try**2 - r0**2 + 2 * a * r0**2
        a_new = a * r0**2 / denom if denom > 0 else 0.5 * a
        a = float(np.clip(a_new, 0.1 * a, 0.5 * a))
        r_try, payload = trial(a)
        if r_try < best[0]:
            best = (r_try, a, payload)
    return best[1], best[2]


def solve_linear(system: System, K: sp.csr_matrix, lin: _Linearization,
                 symmetric: bool) -> np.ndarray:  # fmt: skip
    """The Newton step: K du = -r on the free dofs, du = du_c on the constrained ones."""
    mask, du_c = lin.mask, lin.du_c
    rhs_c = np.where(mask, du_c, 0.0)
    b = -lin.residual - K @ rhs_c
    b[mask] = rhs_c[mask]
    data = K.data * system.kept_entries(mask)
    data[system.diag_pos[mask]] = 1.0
    A = sp.csr_matrix((data, K.indices, K.indptr), shape=K.shape)
    try:
        x = linear.solve(A, b, system.solver, symmetric=symmetric, band=system.band)
    except np.linalg.LinAlgError as exc:
        raise NewtonFailure(f"linear solve failed ({exc})") from exc
    except RuntimeError as exc:  # SuperLU: "Factor is exactly singular"
        if "singular" not in str(exc).lower():
            raise
        raise NewtonFailure(f"singular Newton matrix ({exc})") from exc
    if not np.all(np.isfinite(x)):
        raise NewtonFailure("linear solve returned non-finite values (singular system?)")
    return x


def _converged(opts: SolverOptions, rnorm: float, f_ref: float, lin: _Linearization,
               u: np.ndarray, roundoff: float, length: float) -> bool:  # fmt: skip
    """Free residual within the tolerances, constraints closed to 1e-12 of the displacement
    (of 1e-15 of the body's size where the body has come back to rest: a full release)."""
    gap = float(np.max(np.abs(lin.du_c), initial=0.0))
    scale_u = max(float(np.max(np.abs(u), initial=0.0)), 1e-3 * length)
    return rnorm <= max(opts.rtol, roundoff) * f_ref + opts.atol and gap <= 1e-12 * scale_u


def increment(system: System, opts: SolverOptions, start: SolverState, t: float) -> Increment:
    """Equilibrium at load parameter ``t`` from the converged ``start`` (raises NewtonFailure).

    Counted in ``system.counters``: the increment, each Newton iteration and material update,
    and a failure (any :class:`~granucol.errors.ConvergenceError`).
    """
    counters = system.counters
    counters.increments += 1
    trace = _Trace()
    try:
        inc = _newton(system, opts, start, t, trace)
    except ConvergenceError:
        counters.failed_increments += 1
        trace.log(system, start, t, converged=False)
        raise
    trace.log(system, start, t, converged=True)
    return inc


@dataclass
class _Trace:
    """The residual norms of an increment's iterates and the last force scale."""

    residuals: list[float] = field(default_factory=list)
    force_scale: float = 0.0

    def log(self, system: System, start: SolverState, t: float, converged: bool) -> None:
        if system.increment_log is not None:
            system.increment_log.append(IncrementLog(start.t, t, list(self.residuals),
                                                     self.force_scale, converged))


def _newton(system: System, opts: SolverOptions, start: SolverState, t: float,
            trace: _Trace) -> Increment:  # fmt: skip
    law = system.contact_for(start, opts)
    k = system.merit_scale(start)
    u = start.u.copy()
    wset = law.initial_set(start)
    residuals = trace.residuals
    f_ext = system.f_ext(t)
    # the first iterate is the converged start (a zero increment): the material's prediction
    ev = system.evaluate(u, start, t, "prediction")
    roundoff = 64.0 * np.sqrt(system.n_dofs) * np.finfo(float).eps
    length = max(system.mesh.radius, system.mesh.length)
    crawled = 0  # consecutive line searches that kept less than CRAWL_STEP of the step
    for it in range(opts.max_iterations + 1):
        wset, changed = law.next_set(it == 0, u, ev.g, wset, start, f_ext)
        if opts.early_reversal and crawled >= CRAWL_ITERATIONS:
            reversed_set = law.reverse(u, wset, start, early=True)
            if reversed_set is not None:
                wset, changed, crawled = reversed_set, True, 0
        lin = _linearize(system, law, u, ev, wset, start, t)
        rnorm = float(np.linalg.norm(lin.residual[~lin.mask]))
        f_ref = max(float(np.linalg.norm(f_ext)), float(np.linalg.norm(ev.f_int)),
                    float(np.linalg.norm(ev.g[lin.mask])), *lin.force_norms)  # fmt: skip
        residuals.append(rnorm)
        trace.force_scale = f_ref
        if not changed and _converged(opts, rnorm, f_ref, lin, u, roundoff, length):
            reversed_set = law.reverse(u, wset, start)
            if reversed_set is None:
                return _finish(law, u, ev, wset, start, t, it, residuals, k)
            wset = reversed_set  # slip along the friction force: through stick, go on
            lin = _linearize(system, law, u, ev, wset, start, t)
        if it == opts.max_iterations:
            break
        if ev.tangent is None:  # a backtracked line-search point: its tangent now
            ev = system.evaluate(u, start, t)
        system.counters.newton_iterations += 1
        K = system.stiffness(ev.tangent, opts)
        law.add_tangent(K.data, u, ev.g, wset, start)
        du = solve_linear(system, K, lin, symmetric=not np.any(wset.status == SLIP))
        du = law.complete_step(du, u, wset, start)  # constraints that move with free dofs

        def trial(a: float, u=u, du=du, wset=wset) -> tuple[float, Any]:
            # the full step (taken most often) with its tangent; backtracked points with
            # stresses only (the accepted one gets its tangent below)
            u_a = u + a * du if a != 1.0 else u + du
            if a != 1.0:
                system.counters.line_search_trials += 1
            ev_a = system.evaluate(u_a, start, t, "consistent" if a == 1.0 else "none")
            lin_a = _linearize(system, law, u_a, ev_a, wset, start, t)
            return _merit(k, float(np.linalg.norm(lin_a.residual[~lin_a.mask])), lin_a.du_c), (
                u_a, ev_a)

        if opts.line_search and it > 0:
            a, (u, ev) = line_search(trial, _merit(k, rnorm, lin.du_c), trial(1.0),
                                     opts.max_line_search)  # fmt: skip
            crawled = crawled + 1 if a < CRAWL_STEP else 0
        else:
            u = u + du
            ev = system.evaluate(u, start, t)
        if not np.all(np.isfinite(u)):
            raise NewtonFailure("non-finite displacements")
    raise NewtonFailure(
        f"Newton did not converge in {opts.max_iterations} iterations at t = {t:.6g} "
        f"(residual {residuals[-1]:.3e}, first {residuals[0]:.3e})"
    )


def _finish(law: ContactLaw, u: np.ndarray, ev: Evaluation, wset: WallSet, start: SolverState,
            t: float, it: int, residuals: list[float], k: float) -> Increment:  # fmt: skip
    lam_n, lam_t, status = law.forces(u, ev.g, wset, start)
    wz = law.dofs.wz
    s = u[wz] - start.u[wz]
    state = SolverState(
        t=t,
        u=u,
        stress=ev.stress,
        state=ev.state,
        lam_n=np.asarray(lam_n, dtype=float),
        lam_t=np.asarray(lam_t, dtype=float),
        status=status,
        slip=start.slip + np.where(status == SLIP, s, 0.0),
        step=start.step + 1,
        dt=t - start.t,
        c_scale=law.c,
        k_scale=k,
        sliding=(0.0 if start.sliding is None else start.sliding) + np.abs(s),
    )
    return Increment(state, it, residuals, ev.g)
