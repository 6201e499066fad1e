"""Material-point driver: mixed stress/strain control along piecewise-linear paths.

Each of the ``ncomp`` Voigt components (axisymmetric rr, zz, tt, rz; tension positive,
engineering shear strain) is either strain- or stress-controlled on each segment of a path;
targets are reached linearly in a number of increments. The unknown strain increments of the
stress-controlled components are found by Newton's method with the material's consistent
tangent (quadratic convergence for the implicit models).

Presets reproduce the thesis's single-element tests (section 5.4):

- :func:`hydrostatic`: isotropic consolidation to ``p``, unloading to zero, reloading (Figs
  5.7, 5.8);
- :func:`triaxial`: consolidation to the cell pressure ``p``, then axial compression at constant
  cell pressure until failure on the cone and a little beyond (Figs 5.9, 5.10); the shear phase
  is axial-strain controlled, because stress control cannot pass the failure load;
- :func:`oedometer`: uniaxial strain, axial stress to ``sigma`` and back to zero (Fig 4.9);
- :func:`read_path_csv`: any path from a CSV file.

Results (:class:`PointResult`) hold one entry per increment, the initial state first.
"""

from __future__ import annotations

import math
from collections.abc import Callable, Sequence
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from granucol.constitutive.base import REGIME_NAMES, Material, failed, invariants
from granucol.errors import ConvergenceError, InputError

STRAIN = "strain"
STRESS = "stress"
COMPONENTS = ("rr", "zz", "tt", "rz")
STAGNATION = 1e-8  # accept a Newton residual that stops decreasing below this (relative)
LINE_SEARCH_HALVINGS = 8  # at most 1/256 of a Newton step, then the step is taken anyway
CUTBACKS = 4  # halvings of an increment whose local integration or Newton failed


@dataclass(frozen=True)
class Segment:
    """One leg of a path: per-component target and control (``"strain"`` or ``"stress"``)."""

    target: tuple[float, ...]
    control: tuple[str, ...]
    increments: int = 10

    def __post_init__(self) -> None:
        if len(self.target) != len(self.control):
            raise ValueError("target and control must have the same length")
        for c in self.control:
            if c not in (STRAIN, STRESS):
                raise ValueError(f"control must be 'strain' or 'stress', got {c!r}")
        if self.increments < 1:
            raise ValueError(f"increments must be >= 1, got {self.increments}")


@dataclass
class PointResult:
    """Per-increment history of a material point (tension-positive tensors)."""

    stress: np.ndarray  # (N, ncomp)
    strain: np.ndarray  # (N, ncomp), engineering shear
    state: np.ndarray  # (N, n_state)
    state_names: tuple[str, ...]
    newton_iterations: list[int] = field(default_factory=list)

    def column(self, name: str) -> np.ndarray:
        return self.state[:, self.state_names.index(name)]

    @property
    def I1(self) -> np.ndarray:
        return invariants(self.stress)[0]

    @property
    def sqrtJ2(self) -> np.ndarray:
        return invariants(self.stress)[1]

    @property
    def eps_v(self) -> np.ndarray:
        """Total volumetric strain, tension positive."""
        return self.strain[:, :3].sum(axis=1)

    @property
    def eps_v_plastic(self) -> np.ndarray:
        """Plastic volumetric strain, tension positive (0 for elasticity)."""
        if "eps_v_p" in self.state_names:
            return self.column("eps_v_p")
        return np.zeros(self.stress.shape[0])

    @property
    def X(self) -> np.ndarray | None:
        """Cap position (compression-positive I1 at the hydrostatic axis), if any."""
        return self.column("X") if "X" in self.state_names else None

    @property
    def regime_code(self) -> np.ndarray:
        return self.column("regime").astype(np.int64)

    @property
    def regime(self) -> list[str]:
        return [REGIME_NAMES[c] for c in self.regime_code]

    def to_dict(self) -> dict:
        """The JSON payload of ``granucol point`` (tension-positive, MPa)."""
        out = {
            "I1": self.I1,
            "sqrtJ2": self.sqrtJ2,
            "eps_v": self.eps_v,
            "eps_v_plastic": self.eps_v_plastic,
            "stress": self.stress,
            "strain": self.strain,
            "regime": self.regime,
            "regime_code": self.regime_code,
        }
        if self.X is not None:
            out["X"] = self.X
        return out


def run_path(
    material: Material,
    segments: Sequence[Segment],
    initial_stress: np.ndarray | None = None,
    initial_state: np.ndarray | None = None,
    tol: float | None = None,
    maxit: int = 50,
    stop: Callable[[np.ndarray, np.ndarray], bool] | None = None,
) -> PointResult:
    """Drive one material point along ``segments`` (mixed control, Newton on stress comps).

    Convergence: ``|sigma_S - target_S| <= tol * max(|target|, |sigma|, 1e-6 E)`` where S are
    the stress-controlled components (or a residual below ``STAGNATION`` times that scale that
    stops decreasing after 5 iterations). Each Newton step is halved (up to
    ``LINE_SEARCH_HALVINGS`` times) until the residual decreases. An increment whose
    Newton fails, or whose local integration reports a failed status, is cut back into halves
    (``CUTBACKS`` levels); past that :class:`ConvergenceError` is raised.
    ``stop(stress, state)`` ends the run early when it returns True. ``tol`` defaults to the
    material's ``stress_tolerance`` attribute if it has one (``cap-thesis``: its regula falsi
    stops at 0.1 % of the cone strength, so its stresses carry noise of about 1e-3
    relative), else 1e-11.
    """
    if tol is None:
        tol = float(getattr(material, "stress_tolerance", 1e-11))
    stall = max(STAGNATION, tol)
    if not segments:
        raise ValueError("a path needs at least one segment")
    ncomp = len(segments[0].target)
    stress = np.zeros(ncomp) if initial_stress is None else np.array(initial_stress, float)
    state = material.initial_state(1)[0] if initial_state is None else np.array(initial_state)
    strain = np.zeros(ncomp)
    stresses, strains, states, iters = [stress.copy()], [strain.copy()], [state.copy()], []
    e_scale = getattr(material, "E", 1.0)
    for seg in segments:
        target = np.asarray(seg.target, dtype=float)
        s_idx = np.array([c == STRESS for c in seg.control])
        e_idx = ~s_idx
        start_stress, start_strain = stress.copy(), strain.copy()
        guess = np.zeros(ncomp)
        for i in range(1, seg.increments + 1):
            frac = i / seg.increments
            e_goal = start_strain + frac * (target - start_strain)
            s_goal = start_stress + frac * (target - start_stress)
            de = np.zeros(ncomp)
            de[e_idx] = e_goal[e_idx] - strain[e_idx]
            de[s_idx] = guess[s_idx]
            scale = max(float(np.abs(s_goal).max()), float(np.abs(stress).max()), 1e-6 * e_scale)
            try:
                de, new_s, new_state, it = _increment(
                    material, stress, state, de, s_idx, s_goal, tol * scale, stall * scale, maxit
                )
            except ConvergenceError as exc:
                raise ConvergenceError(f"at increment {i} of a segment: {exc}") from None
            iters.append(it)
            guess = de.copy()
            stress, state = new_s, new_state
            strain = strain + de
            stresses.append(stress.copy())
            strains.append(strain.copy())
            states.append(state.copy())
            if stop is not None and stop(stress, state):
                break
        else:
            continue
        break
    return PointResult(
        np.array(stresses), np.array(strains), np.array(states), material.state_names, iters
    )


def _increment(
    material: Material, stress: np.ndarray, state: np.ndarray, de: np.ndarray,
    s_idx: np.ndarray, s_goal: np.ndarray, tol: float, stall: float, maxit: int,
    cutbacks: int = CUTBACKS,
) -> tuple[np.ndarray, np.ndarray, np.ndarray, int]:  # fmt: skip
    """Newton on the stress-controlled components of one increment from ``de`` (the guess).

    Returns ``(de, stress, state, iterations)``. A failed local integration (status < 0)
    or a Newton that does not converge cuts the increment back: two halves (``cutbacks``
    times at most, the iterations of both reported); then :class:`ConvergenceError`.
    """
    try:
        return _newton(material, stress, state, de, s_idx, s_goal, tol, stall, maxit)
    except ConvergenceError:
        if cutbacks == 0:
            raise
    half_goal = stress + 0.5 * (s_goal - stress)
    de1, s1, st1, it1 = _increment(material, stress, state, 0.5 * de, s_idx, half_goal,
                                   tol, stall, maxit, cutbacks - 1)  # fmt: skip
    rest = de - de1
    rest[s_idx] = de1[s_idx]
    de2, s2, st2, it2 = _increment(material, s1, st1, rest, s_idx, s_goal, tol, stall, maxit,
                                   cutbacks - 1)  # fmt: skip
    return de1 + de2, s2, st2, it1 + it2


def _evaluate(material: Material, stress, state, de, tangent):
    up = material.update(stress[None], state[None], de[None], tangent)
    return up.stress[0], up.state[0], up.tangent[0], bool(failed(up.status)[0])


def _newton(material: Material, stress, state, de, s_idx, s_goal, tol, stall, maxit):
    # the first iterate of an increment that starts from the converged state (a zero
    # increment) gets the material's prediction operator; an extrapolated guess its own
    # consistent tangent
    first = "consistent" if de.any() else "prediction"
    new_s, new_state, tangent, bad = _evaluate(material, stress, state, de, first)
    if bad:
        raise ConvergenceError("the local integration of the material failed")
    r = new_s[s_idx] - s_goal[s_idx]
    for it in range(1, maxit + 1):
        r = new_s[s_idx] - s_goal[s_idx]
        err = float(np.abs(r).max()) if s_idx.any() else 0.0
        if err <= tol or (it > 5 and err <= stall):
            return de, new_s, new_state, it  # converged, or stalled at round-off level
        jac = tangent[np.ix_(s_idx, s_idx)]
        try:
            step = np.linalg.solve(jac, r)
        except np.linalg.LinAlgError:
            step = np.linalg.lstsq(jac, r, rcond=None)[0]
        # backtracking: a full Newton step from a kink of the update (a tangent of the
        # wrong side, e.g. plastic on unloading) can overshoot past the apex, where the
        # tangent degenerates; halve it until the residual decreases (a trial whose local
        # integration failed does not count as a decrease)
        lam = 1.0
        for _ in range(LINE_SEARCH_HALVINGS):
            trial = de.copy()
            trial[s_idx] -= lam * step
            t_s, t_state, t_tan, bad = _evaluate(material, stress, state, trial, "consistent")
            if not bad and float(np.abs(t_s[s_idx] - s_goal[s_idx]).max()) < err:
                break
            lam *= 0.5
        if bad:
            raise ConvergenceError("the local integration of the material failed")
        de = trial
        new_s, new_state, tangent = t_s, t_state, t_tan
    raise ConvergenceError(
        f"material-point Newton did not converge in {maxit} iterations "
        f"(residual {np.abs(r).max():.3g} MPa); "
        "a stress-controlled component may be beyond the failure load"
    )


# ------------------------------------------------------------------ presets


def hydrostatic_segments(pressure: float = 0.1, increments: int = 50) -> list[Segment]:
    """Load to ``p`` (compression, MPa), unload to 0, reload to ``p``; shear strain held 0."""
    ctrl = (STRESS, STRESS, STRESS, STRAIN)
    load = (-pressure, -pressure, -pressure, 0.0)
    return [
        Segment(load, ctrl, increments),
        Segment((0.0, 0.0, 0.0, 0.0), ctrl, increments),
        Segment(load, ctrl, increments),
    ]


def hydrostatic(material: Material, pressure: float = 0.1, increments: int = 50) -> PointResult:
    """Isotropic consolidation load-unload-reload (Figs 5.7, 5.8)."""
    _check(pressure, increments)
    return run_path(material, hydrostatic_segments(pressure, increments))


def triaxial_failure_stress(pressure: float, alpha: float, k: float = 0.0) -> float:
    """Compression-positive axial stress at which triaxial compression meets the cone.

    With cell pressure p and axial stress q: I1 = -(2p + q), sqrt(J2) = (q - p)/sqrt3;
    ``(q - p)/sqrt3 = k + alpha (2p + q)`` gives ``q = (p/sqrt3 + 2 alpha p + k) /
    (1/sqrt3 - alpha)``.
    """
    r3 = 1.0 / math.sqrt(3.0)
    if alpha >= r3:
        return math.inf
    return (pressure * r3 + 2.0 * alpha * pressure + k) / (r3 - alpha)


def triaxial(
    material: Material,
    pressure: float = 0.05,
    increments: int = 50,
    beyond: float = 0.25,
    max_axial_strain: float = 0.5,
) -> PointResult:
    """Consolidate to ``pressure``, then compress axially at constant cell pressure.

    The axial strain at failure is found by a pilot run (strain-controlled axial, radial and
    hoop stress held at the cell pressure) up to the first cone/corner/apex state or, for the
    cap, whose stress approaches the corner asymptotically, the first state within 1 % of the
    cone; the final
    path shears to ``(1 + beyond)`` times that strain in ``increments`` increments. For a model
    without a cone the elastic strain that reaches the Drucker-Prager failure stress of the
    reference material (alpha = 0.29) is used.
    """
    _check(pressure, increments)
    consolidate = Segment(
        (-pressure, -pressure, -pressure, 0.0), (STRESS, STRESS, STRESS, STRAIN), increments
    )
    shear_ctrl = (STRESS, STRAIN, STRESS, STRAIN)
    alpha = getattr(material, "alpha", None)
    base = run_path(material, [consolidate])
    eps_z0 = float(base.strain[-1, 1])
    if alpha is None:
        q = triaxial_failure_stress(pressure, 0.29)
        eps_f = (q - pressure) / material.E  # type: ignore[attr-defined]
    else:
        k = float(getattr(material, "k", 0.0))

        def near_cone(stress: np.ndarray, state: np.ndarray) -> bool:
            # the cap approaches the cone-cap corner asymptotically: 1 % from the cone counts
            i1, t, _ = invariants(stress[None])
            code = int(state[material.state_index("regime")])
            return code in (1, 3, 4) or float(t[0]) >= 0.99 * (k - alpha * float(i1[0]))

        pilot = run_path(
            material,
            [Segment((-pressure, -max_axial_strain, -pressure, 0.0), shear_ctrl, 500)],
            initial_stress=base.stress[-1],
            initial_state=base.state[-1],
            stop=near_cone,
        )
        if not near_cone(pilot.stress[-1], pilot.state[-1]):
            raise ConvergenceError(
                f"no failure within an axial strain of {max_axial_strain:g} in the triaxial test"
            )
        eps_f = -float(pilot.strain[-1, 1])
    shear = Segment(
        (-pressure, eps_z0 - (1.0 + beyond) * eps_f, -pressure, 0.0), shear_ctrl, increments
    )
    return run_path(material, [consolidate, shear])


def oedometer_segments(sigma: float = 0.1, increments: int = 50) -> list[Segment]:
    """Uniaxial strain: axial stress to ``sigma`` (compression, MPa) and back to zero."""
    ctrl = (STRAIN, STRESS, STRAIN, STRAIN)
    return [
        Segment((0.0, -sigma, 0.0, 0.0), ctrl, increments),
        Segment((0.0, 0.0, 0.0, 0.0), ctrl, increments),
    ]


def oedometer(material: Material, sigma: float = 0.1, increments: int = 50) -> PointResult:
    """Uniaxial strain (confined compression) load-unload (Fig 4.9)."""
    _check(sigma, increments, "sigma")
    return run_path(material, oedometer_segments(sigma, increments))


def _check(value: float, increments: int, name: str = "pressure") -> None:
    if not (value > 0 and math.isfinite(value)):
        raise InputError(f"must be > 0, got {value:g}", field=name)
    if increments < 1:
        raise InputError(f"must be >= 1, got {increments}", field="increments")


# ------------------------------------------------------------------ CSV paths


def read_path_csv(path: str | Path, increments: int | None = None) -> list[Segment]:
    """Segments from a CSV file, one row per segment end.

    Columns (header required, any order): ``rr, zz, tt, rz`` targets (strain, or stress in
    MPa, tension positive, engineering shear strain), ``ctrl_rr, ctrl_zz, ctrl_tt, ctrl_rz``
    with ``e``/``strain`` or ``s``/``stress``, and optionally ``increments``. Lines starting
    with ``#`` are ignored. ``increments`` (if given) replaces a missing column.
    """
    p = Path(path)
    try:
        lines = [
            ln.strip()
            for ln in p.read_text(encoding="utf-8-sig").splitlines()
            if ln.strip() and not ln.lstrip().startswith("#")
        ]
    except FileNotFoundError:
        raise InputError(f"path file not found: {p}", field="FILE") from None
    except (OSError, UnicodeDecodeError) as exc:
        raise InputError(f"cannot read {p}: {exc}", field="FILE") from None
    if len(lines) < 2:
        raise InputError("needs a header line and at least one segment row", field="FILE")
    header = [h.strip().lower() for h in lines[0].split(",")]
    needed = [*COMPONENTS, *(f"ctrl_{c}" for c in COMPONENTS)]
    missing = [h for h in needed if h not in header]
    if missing:
        raise InputError(f"missing columns: {', '.join(missing)}", field="FILE")
    segments = []
    for lineno, line in enumerate(lines[1:], start=2):
        cells = [c.strip() for c in line.split(",")]
        if len(cells) != len(header):
            raise InputError(f"line {lineno}: expected {len(header)} values", field="FILE")
        row = dict(zip(header, cells, strict=True))
        try:
            target = tuple(float(row[c]) for c in COMPONENTS)
        except ValueError:
            raise InputError(f"line {lineno}: targets must be numbers", field="FILE") from None
        if not all(math.isfinite(v) for v in target):
            raise InputError(f"line {lineno}: targets must be finite", field="FILE")
        control = []
        for c in COMPONENTS:
            flag = row[f"ctrl_{c}"].lower()
            if flag in ("e", "strain"):
                control.append(STRAIN)
            elif flag in ("s", "stress"):
                control.append(STRESS)
            else:
                raise InputError(
                    f"line {lineno}: ctrl_{c} must be e/strain or s/stress, got {flag!r}",
                    field="FILE",
                )
        n = increments
        if "increments" in row and row["increments"]:
            try:
                n = int(float(row["increments"]))
            except ValueError:
                raise InputError(
                    f"line {lineno}: increments must be an integer", field="FILE"
                ) from None
        if n is None:
            n = 10
        if n < 1:
            raise InputError(f"line {lineno}: increments must be >= 1", field="FILE")
        segments.append(Segment(target, tuple(control), n))
    return segments
