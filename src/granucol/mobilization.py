"""The mobilization force: the loading-end stress at which a column held by wall friction slides.

Thesis sections 3.6.3, 4.4 and 6.3. The Janssen route (eq 6.7, generalized
to a column with weight and to both directions) lives in
:mod:`granucol.janssen`; this module composes it (and the finite-element
route) into results for a :class:`granucol.cases.Case`.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np

from granucol import janssen
from granucol.errors import InputError

__all__ = ["MobilizationFit", "Measurements", "fit_measurements", "fourier_bessel_mobilization",
           "janssen_curves", "janssen_mobilization",
           "read_measurements"]


def janssen_mobilization(c, mu_range=None, k_range=None, phi_range=None) -> dict:
    """Janssen mobilization of a case as a JSON-ready dict (MPa, N, mm), optional bounds."""
    column = janssen.column_from_case(c)
    length = c.column.length
    sigma_load = column.mobilization_stress(c.loading.support, length, c.loading.direction)
    result = {
        "method": "janssen",
        "sigma_load": sigma_load,
        "force": sigma_load * column.area,
        "support": c.loading.support,
        "length": length,
        "direction": c.loading.direction,
        "K": column.K,
        "mu": c.wall.mu,
        "radius": c.column.radius,
        "unit_weight": c.material.unit_weight,
        "units": {"stress": "MPa", "force": "N", "length": "mm"},
    }
    if mu_range or k_range or phi_range:
        if phi_range and not isinstance(c.janssen.K, str):
            raise InputError("a phi range needs a phi-based K rule in janssen.K",
                             field="--phi-range")
        bounds = janssen.mobilization_bounds(
            c.loading.support, c.material.unit_weight, c.column.radius, length,
            mu_range=mu_range or (c.wall.mu, c.wall.mu),
            K_range=None if phi_range else (k_range or (column.K, column.K)),
            phi_range_rad=tuple(math.radians(p) for p in phi_range) if phi_range else None,
            K_rule=c.janssen.K if isinstance(c.janssen.K, str) else None,
            nu=c.material.nu, direction=c.loading.direction,
        )
        result["bounds"] = {
            "sigma_load_min": bounds.min, "sigma_load_max": bounds.max,
            "force_min": bounds.min * column.area, "force_max": bounds.max * column.area,
            "at_min": bounds.at_min, "at_max": bounds.at_max,
        }
    return result




def janssen_curves(case, supports=None, lengths=None):
    """Janssen lines of Figs 6.20 (against the support stress) and 6.21 (against L).

    Defaults: 13 supports up to 1.2 times the case's (at least 0.012 MPa) and 46 lengths up to
    225 mm (or the case's length). Returns (supports, sigma_load, lengths, sigma_load).
    """
    column = janssen.column_from_case(case)
    direction = case.loading.direction
    supports = (np.linspace(0.0, max(0.012, 1.2 * case.loading.support), 13)
                if supports is None else np.asarray(supports, dtype=float))
    lengths = (np.linspace(0.0, max(225.0, case.column.length), 46)
               if lengths is None else np.asarray(lengths, dtype=float))
    vs_support = np.array([column.mobilization_stress(s, case.column.length, direction)
                           for s in supports])
    vs_length = np.array([column.mobilization_stress(case.loading.support, x, direction)
                          for x in lengths])
    return supports, vs_support, lengths, vs_length


def fourier_bessel_mobilization(case) -> dict:
    """Mobilization with the depth-dependent K(z) of the Fourier-Bessel improvement (Fig 3.13).

    The K(z) profile of the exact elastic column under a top load (two or
    ``fourier_bessel.iterations`` passes of eq 3.119) is independent of the
    load's magnitude in linear elasticity; it replaces the constant K in the
    generalized Janssen slice equation, which is then solved for the
    mobilization stress. The sampling length is raised to 4/3 of the column
    length when the case's is too short (it is a numerical parameter).
    """
    from granucol import fourier_bessel as fb

    sampling = max(case.fourier_bessel.sampling_length, 4.0 / 3.0 * case.column.length)
    problem = fb.from_case(case, sampling_length=sampling).with_(surcharge=1.0)
    improvement = fb.improve(problem, max(case.fourier_bessel.iterations, 1))
    k_of_z = improvement.final.k_function
    column = janssen.JanssenColumn(case.column.radius, k_of_z, case.wall.mu,
                                   case.material.unit_weight)
    sigma_load = column.mobilization_stress(case.loading.support, case.column.length,
                                            case.loading.direction)
    z = improvement.z
    return {"method": "fourier-bessel", "sigma_load": sigma_load,
            "force": sigma_load * column.area, "support": case.loading.support,
            "length": case.column.length, "direction": case.loading.direction,
            "K_z": {"z": z, "K": k_of_z(z)}, "iterations": len(improvement.iterations) - 1,
            "sampling_length": sampling}


# ------------------------------------------------------------------ measurements
#: The measured-mobilization CSV format (header names carry the units; more columns may
#: follow). ``support_MPa`` or ``top_weight_N`` gives the support (down) or top-weight (up)
#: stress of each test; without either the support is fitted. ``series`` and ``date`` are
#: optional text columns used to group the points in plots.
MEASUREMENT_COLUMNS = ("length_mm", "mobilization_stress_MPa")


@dataclass(frozen=True)
class Measurements:
    """Measured mobilization tests (mm, MPa)."""

    path: str
    length: np.ndarray
    sigma_load: np.ndarray
    support: np.ndarray | None  # None: unknown, to be fitted
    series: tuple[str, ...]


def read_measurements(path: str | Path, radius: float) -> Measurements:
    """Read a measured-mobilization CSV (see :data:`MEASUREMENT_COLUMNS` and docs)."""
    from granucol.identification.tables import Column, read_table

    table = read_table(path, [Column("length", "mm"), Column("mobilization_stress", "MPa"),
                              Column("support", "MPa", required=False),
                              Column("top_weight", "N", required=False)], min_rows=2)
    name = str(path)
    if "support_MPa" in table and "top_weight_N" in table:
        raise InputError("give support_MPa or top_weight_N, not both", field=name)
    support = None
    if "support_MPa" in table:
        support = table["support_MPa"]
    elif "top_weight_N" in table:
        support = table["top_weight_N"] / (math.pi * radius**2)
    length, sigma = table["length_mm"], table["mobilization_stress_MPa"]
    for values, column in ((length, "length_mm"), (sigma, "mobilization_stress_MPa")):
        bad = np.nonzero(values <= 0)[0]
        if bad.size:
            raise InputError(f"{table.row_label(int(bad[0]))}, column '{column}': must be > 0",
                             field=name)
    if support is not None and np.any(support < 0):
        i = int(np.nonzero(support < 0)[0][0])
        raise InputError(f"{table.row_label(i)}: the support stress must be >= 0", field=name)
    series = _text_column(Path(path), ("series", "date"), len(length))
    return Measurements(name, length, sigma, support, series)


def _text_column(path: Path, names: tuple[str, ...], n: int) -> tuple[str, ...]:
    import csv

    lines = [line for line in path.read_text(encoding="utf-8-sig").splitlines()
             if line.strip() and not line.lstrip().startswith("#")]
    reader = csv.DictReader(lines)
    rows = list(reader)
    for name in names:
        if reader.fieldnames and name in reader.fieldnames:
            return tuple((r.get(name) or "").strip() for r in rows[:n])
    return ("",) * n


@dataclass(frozen=True)
class MobilizationFit:
    """Effective mu K (and support stress) fitted to measured mobilization stresses."""

    mu_K: Any  # identification.stats.Estimate
    support: Any | None
    predicted: np.ndarray
    log_residual_std: float
    ratio_to_case: float  # mean of measured / case prediction (thesis: 3-5)
    n: int

    def to_dict(self) -> dict[str, Any]:
        out = {"mu_K": self.mu_K.value, "mu_K_uncertainty": self.mu_K.to_dict(),
               "n": self.n, "predicted": self.predicted,
               "log_residual_std": self.log_residual_std,
               "measured_over_case_prediction": self.ratio_to_case}
        if self.support is not None:
            out["support"] = self.support.value
            out["support_uncertainty"] = self.support.to_dict()
        return out


def fit_measurements(case, data: Measurements, fit_support: bool | None = None
                     ) -> MobilizationFit:
    """Fit the effective mu K (and, where the data allows, the support) by least squares.

    The model is the Janssen mobilization stress of the case's direction and
    unit weight; residuals are taken in log space (the scatter of such tests
    is multiplicative: 30 % within a day, more between days). The support is
    fitted when the file gives none, or when ``fit_support`` asks for it (one
    common support for all rows); the covariance of the fit gives Student-t
    95 % intervals.
    """
    from scipy.optimize import least_squares

    from granucol.identification.stats import Estimate, covariance_from_jacobian

    radius, gamma = case.column.radius, case.material.unit_weight
    direction = case.loading.direction
    fit_s = data.support is None if fit_support is None else fit_support
    n_params = 2 if fit_s else 1
    if data.length.size <= n_params:
        raise InputError(f"needs more than {n_params} rows to fit {n_params} parameter(s)",
                         field=data.path)
    if fit_s and np.unique(data.length).size < 2:
        raise InputError("fitting mu K and the support needs at least two column lengths",
                         field=data.path)

    def model(params: np.ndarray) -> np.ndarray:
        q = params[0]
        s = np.full_like(data.length, params[1]) if fit_s else data.support
        a = 2.0 * q / radius
        growth = np.exp(a * data.length)
        weight = gamma * (data.length if a == 0 else np.expm1(a * data.length) / a)
        return s * growth + (weight if direction == "up" else -weight)

    def residuals(params: np.ndarray) -> np.ndarray:
        m = model(params)
        return np.log(np.maximum(m, 1e-300)) - np.log(data.sigma_load)

    # start from the weightless log-linear regression log sigma = log s + (2 q / R) L
    slope, intercept = np.polyfit(data.length, np.log(data.sigma_load)
                                  - (0.0 if fit_s else np.log(np.maximum(data.support, 1e-300))),
                                  1)
    q0 = max(slope * radius / 2.0, 1e-6)
    x0 = np.array([q0, math.exp(intercept)]) if fit_s else np.array([q0])
    lower = np.full(n_params, 1e-9)
    sol = least_squares(residuals, x0, bounds=(lower, np.full(n_params, np.inf)),
                        x_scale="jac", xtol=1e-14, ftol=1e-14, gtol=1e-14)
    cov = covariance_from_jacobian(sol.jac, sol.fun)
    dof = data.length.size - n_params
    q = Estimate.normal(float(sol.x[0]), float(math.sqrt(cov[0, 0])), "covariance", dof=dof,
                        lower=0.0)
    s_est = (Estimate.normal(float(sol.x[1]), float(math.sqrt(cov[1, 1])), "covariance",
                             dof=dof, lower=0.0) if fit_s else None)
    column = janssen.column_from_case(case)
    supports = (np.full_like(data.length, case.loading.support) if data.support is None
                else data.support)
    case_prediction = np.array([
        janssen.mobilization_stress(s, gamma, column.K, case.wall.mu, radius, length, direction)
        for s, length in zip(supports, data.length, strict=True)])
    ratio = float(np.mean(data.sigma_load / case_prediction))
    return MobilizationFit(q, s_est, model(sol.x), float(np.std(sol.fun, ddof=n_params)), ratio,
                           int(data.length.size))


def synthetic_measurements(mu_K: float = 0.34, radius: float = 37.5, seed: int = 2006,
                           scatter: float = 0.2) -> list[dict[str, Any]]:
    """SYNTHETIC mobilization tests (not measured): the thesis prints no raw data.

    Lengths 75 / 150 / 225 mm, top weights giving 0.002 / 0.006 / 0.010 MPa,
    three repeats on each of two days, weightless Janssen law with an
    effective ``mu_K`` (0.34: about four times the prediction of mu = 0.36,
    K = 0.47, as the thesis's experiments were 3-5 times higher) and a
    lognormal scatter of ``scatter`` (CoV) with median 1.
    """
    rng = np.random.default_rng(seed)
    area = math.pi * radius**2
    rows = []
    for day in ("2006-03-14", "2006-03-21"):
        for length in (75.0, 150.0, 225.0):
            for support in (0.002, 0.006, 0.010):
                for _ in range(3):
                    exact = support * math.exp(2 * mu_K * length / radius)
                    # multiplicative scatter about the law (median 1), as the log-space fit assumes
                    factor = float(rng.lognormal(0.0, math.sqrt(math.log1p(scatter**2))))
                    rows.append({"length_mm": length, "top_weight_N": round(support * area, 3),
                                 "mobilization_stress_MPa": round(exact * factor, 6),
                                 "series": day})
    return rows


# ------------------------------------------------------------------ FEM (Figs 6.16-6.21)
MOBILIZATION_MESH = (75, 25)  # thesis 6.3.2b: 75 radial x 25 axial CAX4
RIGID_RATIO = 0.995  # far-end / loaded-end velocity at which the column moves as a rigid body


@dataclass
class FemStep:
    """One converged state of the mobilization run (forces N, displacements mm)."""

    t: float  # loaded-end displacement (displacement control) or stress (force control)
    loaded_force: float
    top_force: float
    bottom_force: float
    top_displacement: float
    bottom_displacement: float
    slip_fraction: float
    iterations: int
    force_balance_error: float


@dataclass
class FemMobilization:
    """Result of :func:`fem_mobilization` (compression-positive; MPa, N, mm)."""

    control: str
    direction: str
    sigma_load: float
    force: float
    support: float
    length: float
    radius: float
    force_balance_error: float
    onset: float  # loaded-end displacement (or stress) at the onset of sliding
    bracket: tuple[float, float]
    rigid_ratio: float  # far-end / loaded-end velocity just after the onset (1 = rigid)
    steps: list[FemStep]
    wall: dict[str, Any]  # wall profile at the onset (Fig 6.19)
    loading_surface: dict[str, Any]  # sigma_z over r at the loaded end (Fig 6.18)
    newton_iterations: int
    seconds: float
    material: str
    mesh: tuple[int, int]

    def curve(self) -> dict[str, list[float]]:
        return {
            "top_displacement": [s.top_displacement for s in self.steps],
            "top_force": [s.top_force for s in self.steps],
            "bottom_displacement": [s.bottom_displacement for s in self.steps],
            "bottom_force": [s.bottom_force for s in self.steps],
            "loading_force": [s.loaded_force for s in self.steps],
        }

    def to_dict(self) -> dict[str, Any]:
        return {
            "method": "fem",
            "sigma_load": self.sigma_load,
            "force": self.force,
            "support": self.support,
            "length": self.length,
            "direction": self.direction,
            "control": self.control,
            "force_balance_error": self.force_balance_error,
            "curve": self.curve(),
            "wall_slip_fraction": [s.slip_fraction for s in self.steps],
            "onset": self.onset,
            "onset_bracket": list(self.bracket),
            "rigid_ratio": self.rigid_ratio,
            "wall": self.wall,
            "loading_surface": self.loading_surface,
            "newton_iterations": self.newton_iterations,
            "steps": len(self.steps),
            "seconds": self.seconds,
            "material": self.material,
            "mesh": list(self.mesh),
            "units": {"stress": "MPa", "force": "N", "length": "mm"},
        }


class _MobilizationRun:
    """Builds the FE mobilization problem of a case and drives it (thesis 6.3.2b)."""

    def __init__(self, case, control: str, contact: str, rough_platen: bool):
        from granucol.fem import Face, Problem, System, WallContact
        from granucol.fem.problems import material_of, mesh_from_case

        if control not in ("displacement", "force"):
            raise InputError(f"must be 'displacement' or 'force', got {control!r}",
                             field="--control")
        if contact not in ("exact", "penalty"):
            raise InputError(f"must be 'exact' or 'penalty', got {contact!r}", field="--contact")
        self.case, self.control = case, control
        self.direction = case.loading.direction
        self.mesh = mesh_from_case(case, case.column.length, MOBILIZATION_MESH)
        self.material = material_of(case)  # zero apex tangents: the solver's tangent floor
        support = case.loading.support
        hold = Face.traction(support, ramp=False)
        if control == "displacement":
            push = Face.platen(1.0, rough=rough_platen)  # t = loaded-end displacement (mm)
        else:
            push = Face.traction(1.0, rough=rough_platen)  # t = loaded-end stress (MPa)
        top, bottom = (push, hold) if self.direction == "down" else (hold, push)
        self.problem = Problem(mesh=self.mesh, material=self.material,
                               wall=WallContact(mu=case.wall.mu, method=contact),
                               top=top, bottom=bottom, body_force=case.material.unit_weight,
                               ramp_body_force=False)
        self.system = System(self.problem)
        self.area = math.pi * case.column.radius**2

    # ------------------------------------------------------------------ helpers
    def record(self, step) -> FemStep:
        sys_ = self.system
        u = step.state.u
        top_u = float(np.mean(u[2 * sys_.top_nodes + 1]))
        bot_u = float(np.mean(u[2 * sys_.bottom_nodes + 1]))
        status = step.state.status[sys_.tangent_free]
        slip = float(np.mean(status == 2)) if status.size else 0.0
        r = step.reactions
        loaded = r["top"] if self.direction == "down" else r["bottom"]
        return FemStep(step.t, loaded, r["top"], r["bottom"], top_u, bot_u, slip,
                       step.iterations, step.force_balance_error)

    def velocity_ratio(self, before: FemStep, after: FemStep) -> float:
        d_top = after.top_displacement - before.top_displacement
        d_bot = after.bottom_displacement - before.bottom_displacement
        loaded, far = (d_top, d_bot) if self.direction == "down" else (d_bot, d_top)
        return far / loaded if loaded != 0 else 0.0

    def advance(self, state, t_end: float, dt: float | None = None,
                min_fraction: float = 1e-4):
        """Converged steps from ``state`` to ``t_end`` (raises ConvergenceError).

        ``min_fraction`` of the span is the smallest increment before giving up
        (bisection probes use a large one: a failure there is an answer).
        """
        from granucol.fem import LoadPath, iter_solve

        span = t_end - state.t
        # plastic steps with a changing contact set take 10-20 Newton iterations; grow the
        # increment after any step that converged without a cut-back
        path = LoadPath(t_end=t_end, dt=dt or span, dt_min=max(span, 1e-300) * min_fraction,
                        dt_max=dt or span, easy_iterations=25, growth=2.0)
        return list(iter_solve(self.problem, path, start=state, system=self.system))


def _janssen_estimate(case) -> float:
    column = janssen.column_from_case(case)
    try:
        value = column.mobilization_stress(case.loading.support, case.column.length,
                                           case.loading.direction)
    except InputError:
        value = case.loading.support
    return max(value, case.loading.support, 1e-6)


def fem_mobilization(
    case,
    control: str = "displacement",
    contact: str = "exact",
    rough_platen: bool = False,
    tolerance: float = 1e-4,
    on_step=None,
) -> FemMobilization:
    """The FE mobilization test of Figs 6.16-6.17 for a case.

    A column R x L on the frictional tube wall (exact Coulomb contact by
    default) carries the constant support stress at the far end and is pushed
    at the loaded end (``down``: top, Fig 6.16; ``up``: bottom with the
    support as a weight on top, Fig 4.14, the unit weight switched on).

    ``control = "displacement"``: a rigid platen drives the loaded end; the
    column is mobilized when it moves as a rigid body, the far end as fast as
    the loaded end (velocity ratio >= 0.995 over a probe increment). The
    onset is bracketed by the adaptive loading and located by bisection on
    the platen displacement to ``tolerance`` (relative); F_mob is the loaded
    end reaction there. ``control = "force"``: the thesis's procedure, the
    loaded-end stress is raised until no equilibrium exists, bracketed by
    bisection between the last stress with and the first without a
    converged solution. Both give the same force (tests).
    """
    import time

    from granucol.errors import ConvergenceError
    from granucol.fem.results import face_section, wall_profile

    start_time = time.perf_counter()
    if not 0 < tolerance < 0.1:
        raise InputError(f"must lie in (0, 0.1), got {tolerance:g}", field="--tolerance")
    run = _MobilizationRun(case, control, contact, rough_platen)
    sigma_j = _janssen_estimate(case)
    E, nu = case.material.E, case.material.nu
    M = E * (1 - nu) / ((1 + nu) * (1 - 2 * nu))
    state = run.system.initial_state()
    steps_out: list[FemStep] = []
    newton = 0

    def emit(step) -> FemStep:
        nonlocal newton
        rec = run.record(step)
        newton += step.iterations
        if on_step is not None:
            on_step(rec)
        return rec

    if control == "displacement":
        # first increments of about a tenth of the elastic estimate of the onset displacement
        d_guess = sigma_j * case.column.length / M
        dt = d_guess / 10
        history = [(state, None)]
        lo = hi = None
        t = 0.0
        while t < 0.5 * case.column.length:
            try:
                new_steps = run.advance(history[-1][0], t + dt, dt)
            except ConvergenceError as exc:
                raise ConvergenceError(f"mobilization run stopped before sliding: {exc}") from exc
            for s in new_steps:
                rec = emit(s)
                history.append((s.state, rec))
                steps_out.append(rec)
            t = history[-1][0].t
            if len(history) >= 3 and history[-2][1] is not None:
                ratio = run.velocity_ratio(history[-2][1], history[-1][1])
                if ratio >= RIGID_RATIO:
                    lo_index = len(history) - 3
                    lo, hi = history[lo_index], history[-2]
                    break
            dt = min(dt * 1.5, 4 * d_guess)
        if lo is None:
            raise ConvergenceError("the column did not slide within a displacement of L / 2")
        lo_state, hi_state = lo[0], hi[0]
        a, b = lo_state.t, hi_state.t
        probe = tolerance * b
        best = hi
        while (b - a) > tolerance * b:
            mid = 0.5 * (a + b)
            reached = run.advance(lo_state, mid)[-1]
            probe_step = run.advance(reached.state, mid + probe)[-1]
            r_mid, r_probe = run.record(reached), run.record(probe_step)
            newton += reached.iterations + probe_step.iterations
            if run.velocity_ratio(r_mid, r_probe) >= RIGID_RATIO:
                b, best = mid, (reached.state, r_mid)
            else:
                a, lo_state = mid, reached.state
        onset_state, onset = best
        after = run.advance(onset_state, onset_state.t + probe)[-1]
        rigid = run.velocity_ratio(onset, run.record(after))
        bracket = (a, b)
    else:
        # force control (the thesis's procedure): start from the balanced state, loaded-end
        # stress = support stress -/+ weight stress (no wall friction needed), and raise the
        # loaded-end stress until no equilibrium exists
        weight_stress = case.material.unit_weight * case.column.length
        t0 = (max(case.loading.support - weight_stress, 0.0) if run.direction == "down"
              else case.loading.support + weight_stress)
        good = state
        good.t = t0
        a, b = t0, None
        dt = max(sigma_j - t0, sigma_j) / 10
        while b is None:
            target = good.t + dt
            try:
                new_steps = run.advance(good, target, dt)
            except ConvergenceError:
                b = target
                break
            for s in new_steps:
                steps_out.append(emit(s))
                good = s.state
            a = good.t
            dt *= 1.5
            if a > 1e3 * sigma_j:
                raise ConvergenceError("no loss of equilibrium found (force control)")
        while (b - a) > tolerance * b:
            mid = 0.5 * (a + b)
            try:
                reached = run.advance(good, mid, min_fraction=0.25)
            except ConvergenceError:
                b = mid
                continue
            good, a = reached[-1].state, mid
            newton += sum(s.iterations for s in reached)
        onset_state = good
        onset = None
        rigid = float("nan")
        bracket = (a, b)

    # the onset state as a StepResult (for reactions, wall and stresses)
    from granucol.fem.solver import StepResult

    ev_g = run.system.evaluate(onset_state.u, onset_state, onset_state.t).g
    reactions = run.system.reactions(ev_g, onset_state, onset_state.t)
    step_at = StepResult(step=onset_state.step, t=onset_state.t, dt=0.0, state=onset_state,
                         iterations=0, residuals=[], reactions=reactions,
                         force_balance_error=reactions["force_balance_error"])
    rec = run.record(step_at)
    if onset is None or control == "force":
        steps_out.append(rec)
    force = rec.loaded_force
    wall = wall_profile(run.system, step_at)
    loaded = face_section(run.system, onset_state.stress,
                          "top" if run.direction == "down" else "bottom")
    surface = {"r": loaded["r"], "sigma_z": loaded["sigma_z"]}
    wall_out = {k: wall[k] for k in ("z", "sigma_r", "tau", "status", "slip", "u_z",
                                     "normal_force", "friction_force")}
    return FemMobilization(
        control=control, direction=run.direction, sigma_load=force / run.area, force=force,
        support=case.loading.support, length=case.column.length, radius=case.column.radius,
        force_balance_error=reactions["force_balance_error"], onset=onset_state.t,
        bracket=bracket, rigid_ratio=rigid, steps=steps_out, wall=wall_out,
        loading_surface=surface, newton_iterations=newton,
        seconds=time.perf_counter() - start_time,
        material=getattr(run.material, "name", type(run.material).__name__),
        mesh=(run.mesh.nr, run.mesh.nz),
    )
