"""Drucker-Prager and Drucker-Prager cap plasticity: implicit returns in invariant space.

Both models are isotropic with associated flow, so the closest-point (backward Euler) return
keeps the direction ``n`` of the deviatoric trial stress and reduces to a problem in the two
invariants ``(I1, t)`` with ``t = sqrt(J2)`` (Simo & Hughes 1998, ch. 3; Hofstetter, Simo &
Taylor 1993). Each return gives ``(I1, t)`` and the 2x2 Jacobian
``a = d(I1, t) / d(I1_trial, t_trial)``; :func:`assemble` turns these into the stress and the
consistent (algorithmic) tangent

    D = m (x) (3K a11 m + sqrt2 G a12 n) / 3 + sqrt2 n (x) (3K a21 m + sqrt2 G a22 n)
        + 2G (t / t_trial) (P_dev - n (x) n).

Inside the return algorithms compression-positive auxiliaries are used: ``xi = -I1``.

Drucker-Prager (thesis 5.2, eq 5.14): ``f = t + alpha I1 - k = t - F(xi)``, ``F(xi) = k +
alpha xi``; alpha, k from phi, c by eqs 5.15-5.17 (outer cone), or inner cone / plane strain.

Cap (thesis 5.3): elliptic cap, eq 5.25, ``g = (xi - L)^2 + R^2 t^2 - (X - L)^2 = 0`` for
``xi >= L``, with ``X = L + R F(L)`` (Appendix B's XV). X is the compression-positive I1 at
which the cap meets the hydrostatic axis. Hardening (eq 4.14, hydrostatic-stress form, see the
errata): compaction ``kappa = -eps_v^p = W [1 - exp(-D X / 3)]``. The cap retreats with
dilatant cone flow but never past the origin: ``L >= 0``, i.e. ``X >= R k`` (dilatancy control
of Appendix B).
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from granucol.constitutive.base import (
    REGIME_APEX,
    REGIME_CAP,
    REGIME_CONE,
    REGIME_CORNER,
    REGIME_ELASTIC,
    SQRT2,
    Material,
    check_arrays,
    deviatoric_projector,
    invariants,
    isotropic_tangent,
    unit_m,
)
from granucol.constitutive.elastic import ElasticParameters

MATCHINGS = ("outer", "inner", "plane-strain")

#: relative tolerance of the yield checks and of the local Newton iterations
YIELD_TOL = 1e-12
NEWTON_TOL = 1e-14
NEWTON_MAXIT = 60
STAGNATION_TOL = 1e-9
#: trial states closer than this (relative) to the cone-cap corner line xi = L go to the corner
CORNER_TOL = 1e-10


def drucker_prager_constants(
    phi_rad: float, cohesion: float, matching: str = "outer"
) -> tuple[float, float]:
    """``(alpha, k)`` of ``alpha I1 + sqrt(J2) = k`` from Mohr-Coulomb phi, c.

    ``outer``: the cone through the compression corners (eqs 5.15-5.17, Chen & Mizuno 1990),
    ``alpha = 2 sin(phi) / (sqrt3 (3 - sin(phi)))``, ``k = 6 c cos(phi) / (sqrt3 (3 - sin(phi)))``;
    ``inner``: through the extension corners (3 + sin(phi)); ``plane-strain``:
    ``alpha = tan(phi) / sqrt(9 + 12 tan^2(phi))``, ``k = 3 c / sqrt(9 + 12 tan^2(phi))``.
    phi = 37 deg, c = 0 gives alpha = 0.290, k = 0 (outer).
    """
    s, c_ = math.sin(phi_rad), math.cos(phi_rad)
    if matching == "outer":
        den = math.sqrt(3.0) * (3.0 - s)
        return 2.0 * s / den, 6.0 * cohesion * c_ / den
    if matching == "inner":
        den = math.sqrt(3.0) * (3.0 + s)
        return 2.0 * s / den, 6.0 * cohesion * c_ / den
    if matching == "plane-strain":
        tan = math.tan(phi_rad)
        den = math.sqrt(9.0 + 12.0 * tan * tan)
        return tan / den, 3.0 * cohesion / den
    raise ValueError(f"matching must be one of {', '.join(MATCHINGS)}; got {matching!r}")


# ------------------------------------------------------------------ trial and assembly


@dataclass
class Trial:
    """Elastic predictor split into invariants (tension-positive I1)."""

    i1: np.ndarray  # (n,)
    t: np.ndarray  # (n,) sqrt(J2)
    s: np.ndarray  # (n, ncomp) deviator
    n: np.ndarray  # (n, ncomp) unit deviatoric direction (0 where t == 0)
    ncomp: int


def elastic_trial(stress: np.ndarray, dstrain: np.ndarray, K: float, G: float) -> Trial:
    ncomp = stress.shape[-1]
    trial = stress + dstrain @ isotropic_tangent(K, G, ncomp).T
    i1, t, s = invariants(trial)
    norm = SQRT2 * t
    safe = norm > 1e-300
    n = np.where(safe[:, None], s / np.where(safe, norm, 1.0)[:, None], 0.0)
    return Trial(i1, t, s, n, ncomp)


def assemble(
    trial: Trial,
    i1: np.ndarray,
    ratio: np.ndarray,
    a: np.ndarray,
    K: float,
    G: float,
) -> tuple[np.ndarray, np.ndarray]:
    """Stress ``I1/3 m + ratio s_trial`` and the consistent tangent (module docstring)."""
    ncomp = trial.ncomp
    m = unit_m(ncomp)
    n = trial.n
    stress = i1[:, None] * m / 3.0 + ratio[:, None] * trial.s
    left_vol = 3.0 * K * a[:, 0, 0, None] * m + SQRT2 * G * a[:, 0, 1, None] * n
    left_dev = 3.0 * K * a[:, 1, 0, None] * m + SQRT2 * G * a[:, 1, 1, None] * n
    nn = n[:, :, None] * n[:, None, :]
    tangent = (
        m[None, :, None] * left_vol[:, None, :] / 3.0
        + SQRT2 * n[:, :, None] * left_dev[:, None, :]
        + 2.0 * G * ratio[:, None, None] * (deviatoric_projector(ncomp)[None] - nn)
    )
    return stress, tangent


def _identity_jacobian(n: int) -> np.ndarray:
    a = np.zeros((n, 2, 2))
    a[:, 0, 0] = 1.0
    a[:, 1, 1] = 1.0
    return a


# ------------------------------------------------------------------ returns (xi = -I1)


@dataclass
class Return:
    """Result of a return for a subset of points (compression-positive xi)."""

    xi: np.ndarray
    t: np.ndarray
    ratio: np.ndarray  # t / t_trial (well defined where t_trial = 0)
    a: np.ndarray  # d(I1, t)/d(I1_tr, t_tr), tension-positive I1
    regime: np.ndarray


def cone_return(
    xi_tr: np.ndarray, t_tr: np.ndarray, K: float, G: float, alpha: float, k: float
) -> Return:
    """Radial return to ``t = k + alpha xi`` (eqs 5.18-5.23) or to the apex ``xi = -k/alpha``.

    ``dlambda = f_trial / (G + 9 K alpha^2)``, ``xi = xi_tr + 9 K alpha dlambda``,
    ``t = t_tr - G dlambda``; where that gives ``t < 0`` the point returns to the apex.
    """
    h = G + 9.0 * K * alpha * alpha
    f = t_tr - (k + alpha * xi_tr)
    dlam = f / h
    t = t_tr - G * dlam
    xi = xi_tr + 9.0 * K * alpha * dlam
    apex = t < 0.0
    n = xi_tr.shape[0]
    a = np.empty((n, 2, 2))
    # tension-positive a = d(I1, t)/d(I1_tr, t_tr); I1 = -xi
    a[:, 0, 0] = 1.0 - 9.0 * K * alpha * alpha / h
    a[:, 0, 1] = -9.0 * K * alpha / h
    a[:, 1, 0] = -G * alpha / h
    a[:, 1, 1] = 1.0 - G / h
    safe_t = np.where(t_tr > 0, t_tr, 1.0)
    ratio = np.where(t_tr > 0, t / safe_t, 0.0)
    regime = np.full(n, REGIME_CONE, dtype=np.int64)
    if alpha > 0:
        xi = np.where(apex, -k / alpha, xi)
    t = np.where(apex, 0.0, t)
    ratio = np.where(apex, 0.0, ratio)
    a[apex] = 0.0
    regime[apex] = REGIME_APEX
    return Return(xi, t, ratio, a, regime)


@dataclass(frozen=True)
class CapParameters:
    """Cap data: alpha, k of the cone, eccentricity R, hardening W, D (eq 4.14)."""

    alpha: float
    k: float
    R: float
    W: float
    D: float

    @property
    def x_min(self) -> float:
        """Smallest X: the cap does not retreat past L = 0 (Appendix B dilatancy control)."""
        return self.R * self.k

    def L(self, X: np.ndarray) -> np.ndarray:
        """Cap-cone intersection from ``X = L + R F(L)``, ``F(L) = k + alpha L`` (eq 5.25)."""
        return (X - self.R * self.k) / (1.0 + self.R * self.alpha)

    @property
    def dL(self) -> float:
        return 1.0 / (1.0 + self.R * self.alpha)

    def kappa(self, X: np.ndarray) -> np.ndarray:
        """Compaction ``W [1 - exp(-D X/3)]``: eq 4.14 with the hydrostatic stress X/3."""
        return self.W * (1.0 - np.exp(-self.D * X / 3.0))

    def dkappa(self, X: np.ndarray) -> np.ndarray:
        return self.W * self.D / 3.0 * np.exp(-self.D * X / 3.0)

    def X_of_kappa(self, kappa: np.ndarray) -> np.ndarray:
        """Inverse of :meth:`kappa` (eq 5.24 with X/3 in place of X)."""
        return -3.0 / self.D * np.log1p(-np.asarray(kappa) / self.W)


@dataclass
class CapSolve:
    """Local Newton of the cap return: solution and convergence history."""

    X: np.ndarray
    iterations: int
    history: list[float]  # max |residual| / scale before each iteration
    converged: np.ndarray
    dX: np.ndarray  # X - X_n, more accurate than X - X_n formed afterwards


def _cap_residual(dX, b0, c0, t_tr, X_n, K, G, p: CapParameters):
    """Residual r of the cap return as a function of the cap advance ``dX = X - X_n``.

    ``b0 = xi_tr - L_n`` and ``c0 = X_n - L_n`` are formed once; every small difference
    (``dkappa``, ``d = xi - L``) is evaluated without cancellation of large numbers, so the
    return stays accurate next to the cone-cap corner where ``d`` is tiny.
    Returns ``(r, dr/ddX, ok, dkappa, d, t, gamma, den, rho, kappa')``.
    """
    R2 = p.R * p.R
    e_n = np.exp(-p.D * X_n / 3.0)
    dkappa = -p.W * e_n * np.expm1(-p.D * dX / 3.0)  # kappa(X) - kappa_n
    kp = p.W * p.D / 3.0 * e_n * np.exp(-p.D * dX / 3.0)  # kappa'(X)
    d = b0 - p.dL * dX - 3.0 * K * dkappa
    dd = -3.0 * K * kp - p.dL
    ok = d > 0.0
    ds = np.where(ok, d, 1.0)
    gam = dkappa / (3.0 * ds)
    dgam = kp / (3.0 * ds) - gam * dd / ds
    den = 1.0 + G * R2 * gam
    t = t_tr / den
    dt = -t * G * R2 * dgam / den
    rho = np.sqrt(d * d + R2 * t * t)
    rs = np.where(rho > 0, rho, 1.0)
    r = rho - (c0 + (1.0 - p.dL) * dX)
    dr = (d * dd + R2 * t * dt) / rs - (1.0 - p.dL)
    return r, dr, ok, dkappa, d, t, gam, den, rho, kp


def cap_solve(
    xi_tr: np.ndarray,
    t_tr: np.ndarray,
    X_n: np.ndarray,
    K: float,
    G: float,
    p: CapParameters,
    tol: float = NEWTON_TOL,
    maxit: int = NEWTON_MAXIT,
) -> CapSolve:
    """Solve the closest-point cap return for X by a safeguarded, vectorized Newton method.

    Given X: ``kappa = kappa(X)``, ``xi = xi_tr - 3K (kappa - kappa_n)``, ``d = xi - L(X)``,
    multiplier ``gamma = (kappa - kappa_n) / (3 d)`` of the flow ``d eps^p = gamma dg/dsigma / 2``,
    ``t = t_tr / (1 + G R^2 gamma)`` and the residual
    ``r(X) = sqrt(d^2 + R^2 t^2) - (X - L(X))``: the return point lies on the cap, eq 5.25.
    r > 0 at X_n (trial outside the cap) and r < 0 as d -> 0+, so a bracket is kept and a
    Newton step leaving it is replaced by bisection (quadratic convergence near the root).
    The unknown is the advance ``dX = X - X_n`` (see :func:`_cap_residual`).
    """
    b0 = xi_tr - p.L(X_n)
    c0 = X_n - p.L(X_n)
    lo = np.zeros_like(X_n)
    hi = np.maximum(b0 / p.dL, 0.0)  # L advances to xi_tr >= xi: d(hi) <= 0
    dX = np.zeros_like(X_n)
    scale = np.maximum(np.abs(xi_tr) + t_tr, 1e-300)
    history: list[float] = []
    converged = np.zeros(X_n.shape, dtype=bool)
    it = 0
    for it in range(1, maxit + 1):  # noqa: B007
        r, dr, ok, *_ = _cap_residual(dX, b0, c0, t_tr, X_n, K, G, p)
        r = np.where(ok, r, -np.inf)
        err = np.where(ok, np.abs(r), np.inf) / scale
        history.append(float(err.max()) if err.size else 0.0)
        # converged, or the bracket has collapsed to round-off with a small residual
        collapsed = (hi - lo) <= 8.0 * np.finfo(float).eps * np.maximum(np.abs(dX), 1e-300)
        converged = (err <= tol) | (collapsed & (err <= STAGNATION_TOL))
        if converged.all():
            break
        lo = np.where(ok & (r > 0), dX, lo)
        hi = np.where(~ok | (r < 0), dX, hi)
        step = np.where(ok & (dr != 0), -np.where(ok, r, 0.0) / np.where(dr != 0, dr, 1.0), 0.0)
        new = dX + step
        bad = ~ok | ~(new > lo) | ~(new < hi) | ~np.isfinite(new)
        new = np.where(bad, 0.5 * (lo + hi), new)
        dX = np.where(converged, dX, new)
    return CapSolve(X_n + dX, it, history, converged, dX)


def cap_return(
    xi_tr: np.ndarray,
    t_tr: np.ndarray,
    X_n: np.ndarray,
    K: float,
    G: float,
    p: CapParameters,
    dX: np.ndarray | None = None,
) -> tuple[Return, np.ndarray, np.ndarray]:
    """Closest-point return to the cap (regime 2) with its exact local Jacobian.

    Returns ``(result, X, converged)``. With ``dX`` given (a trial on the cap: ``dX = 0``)
    the local solve is skipped and the Jacobian is the one of the cap return at that advance.
    """
    if dX is None:
        sol = cap_solve(xi_tr, t_tr, X_n, K, G, p)
        dX, converged = sol.dX, sol.converged
    else:
        dX = np.asarray(dX, dtype=float)
        converged = np.ones(X_n.shape, dtype=bool)
    b0 = xi_tr - p.L(X_n)
    c0 = X_n - p.L(X_n)
    r, dr, ok, dkappa, d, t, gam, den, rho, dkap = _cap_residual(dX, b0, c0, t_tr, X_n, K, G, p)
    xi = xi_tr - 3.0 * K * dkappa
    X = X_n + dX
    R2 = p.R * p.R
    rs = np.where(rho > 0, rho, 1.0)
    ds = np.where(d > 0, d, 1.0)
    # partials at fixed X
    dt_dxitr = t * G * R2 * gam / (ds * den)
    dt_dttr = 1.0 / den
    dr_dxitr = (d + R2 * t * dt_dxitr) / rs
    dr_dttr = R2 * t * dt_dttr / rs
    drs = np.where(dr != 0, dr, -1.0)
    dX_dxitr = -dr_dxitr / drs
    dX_dttr = -dr_dttr / drs
    # total derivative of t wrt X (at fixed trial)
    dd = -3.0 * K * dkap - p.dL
    dgam = dkap / (3.0 * ds) - gam * dd / ds
    dt_dX = -t * G * R2 * dgam / den
    dxi_dxitr = 1.0 - 3.0 * K * dkap * dX_dxitr
    dxi_dttr = -3.0 * K * dkap * dX_dttr
    dtt_dxitr = dt_dxitr + dt_dX * dX_dxitr
    dtt_dttr = dt_dttr + dt_dX * dX_dttr
    n = xi_tr.shape[0]
    a = np.empty((n, 2, 2))
    a[:, 0, 0] = dxi_dxitr
    a[:, 0, 1] = -dxi_dttr
    a[:, 1, 0] = -dtt_dxitr
    a[:, 1, 1] = dtt_dttr
    ratio = 1.0 / den
    regime = np.full(n, REGIME_CAP, dtype=np.int64)
    return Return(xi, t, ratio, a, regime), X, converged


def corner_return(
    xi_tr: np.ndarray, t_tr: np.ndarray, X_n: np.ndarray, K: float, G: float, p: CapParameters
) -> tuple[Return, np.ndarray]:
    """Return to the cone-cap corner ``xi = L(X)``, ``t = F(L)`` (regime 3).

    At the corner the cap normal is deviatoric, so only the cone multiplier changes the
    volume: ``xi = xi_tr - 3K (kappa(X) - kappa_n) = L(X)`` is one monotone equation for X
    (Newton with bisection safeguard). Below ``X = R k`` (cap at the origin) X is held there
    and the stress stays at the corner ``(L = 0, t = k)``.
    """
    kappa_n = p.kappa(X_n)
    lo = np.full_like(X_n, p.x_min)
    hi = X_n.copy()

    def h(X):
        return xi_tr - 3.0 * K * (p.kappa(X) - kappa_n) - p.L(X), -3.0 * K * p.dkappa(X) - p.dL

    hl, _ = h(lo)
    clamped = hl < 0.0  # the root lies below the origin limit: hold the cap at L = 0
    X = X_n.copy()
    scale = np.maximum(np.abs(xi_tr) + t_tr, 1e-300)
    for _ in range(NEWTON_MAXIT):
        val, der = h(X)
        if np.all((np.abs(val) <= NEWTON_TOL * scale) | clamped):
            break
        hi = np.where(val < 0, X, hi)
        lo = np.where(val > 0, X, lo)
        X_new = X - val / der
        bad = ~(X_new >= lo) | ~(X_new <= hi)
        X = np.where(bad, 0.5 * (lo + hi), X_new)
    X = np.where(clamped, p.x_min, X)
    L = p.L(X)
    _, der = h(X)
    t = p.k + p.alpha * L
    n = xi_tr.shape[0]
    a = np.zeros((n, 2, 2))
    dX = np.where(clamped, 0.0, -1.0 / der)
    a[:, 0, 0] = p.dL * dX  # dI1/dI1_tr = dxi/dxi_tr
    a[:, 1, 0] = -p.alpha * p.dL * dX
    safe_t = np.where(t_tr > 0, t_tr, 1.0)
    ratio = np.where(t_tr > 0, t / safe_t, 0.0)
    regime = np.where(t > 0, REGIME_CORNER, REGIME_APEX).astype(np.int64)
    return Return(L, t, ratio, a, regime), X


# ------------------------------------------------------------------ models


class _Plastic(Material):
    #: fraction of the elastic stiffness returned as tangent at apex points (regime 4). The
    #: consistent tangent there is exactly zero (perfect plasticity at a stress-free point for
    #: c = 0); a small positive value (e.g. 1e-6) keeps a global stiffness matrix regular at the
    #: price of an inexact tangent at those points only. Default 0: exact.
    apex_stiffness: float = 0.0

    def __init__(self, E: float, nu: float):
        self.params = ElasticParameters(float(E), float(nu))
        self.K = self.params.K
        self.G = self.params.G

    def _apex_floor(self, tangent: np.ndarray, regime: np.ndarray) -> np.ndarray:
        if self.apex_stiffness > 0:
            apex = regime == REGIME_APEX
            if apex.any():
                tangent[apex] += self.apex_stiffness * self.elastic_tangent(tangent.shape[-1])
        return tangent

    @property
    def E(self) -> float:
        return self.params.E

    @property
    def nu(self) -> float:
        return self.params.nu

    def elastic_tangent(self, ncomp: int = 4) -> np.ndarray:
        return isotropic_tangent(self.K, self.G, ncomp)

    def _scale(self, xi: np.ndarray, t: np.ndarray, k: float) -> np.ndarray:
        # stress scale of the yield checks; the floor (1e-4 E) keeps round-off at a
        # stress-free point (unloaded to zero) from counting as yielding
        return np.abs(xi) + t + abs(k) + 1e-4 * self.E


class DruckerPrager(_Plastic):
    """Perfectly plastic, associated Drucker-Prager (thesis 5.2, eqs 5.14-5.23).

    ``f = sqrt(J2) + alpha I1 - k`` (tension-positive I1). Returns to the cone or, where the
    cone return overshoots the axis, to the apex ``I1 = k / alpha``: with c = 0 the apex is the
    stress-free state. State: ``eps_v_p`` (plastic volumetric strain, tension positive),
    ``regime``.
    """

    name = "drucker-prager"
    state_names = ("eps_v_p", "regime")

    def __init__(self, E: float, nu: float, alpha: float, k: float = 0.0):
        super().__init__(E, nu)
        if alpha < 0 or k < 0:
            raise ValueError(f"alpha and k must be >= 0, got alpha={alpha}, k={k}")
        if alpha == 0 and k == 0:
            raise ValueError("alpha = k = 0 leaves no elastic domain")
        self.alpha = float(alpha)
        self.k = float(k)

    @classmethod
    def from_mohr_coulomb(
        cls, E: float, nu: float, phi_rad: float, cohesion: float = 0.0, matching: str = "outer"
    ) -> DruckerPrager:
        alpha, k = drucker_prager_constants(phi_rad, cohesion, matching)
        return cls(E, nu, alpha, k)

    def yield_function(self, stress: np.ndarray) -> np.ndarray:
        i1, t, _ = invariants(stress)
        return t + self.alpha * i1 - self.k

    def update(self, stress, state, dstrain):
        stress, state, dstrain = check_arrays(stress, state, dstrain, self.n_state)
        K, G = self.K, self.G
        tr = elastic_trial(stress, dstrain, K, G)
        xi_tr = -tr.i1
        npts = xi_tr.shape[0]
        f = tr.t - (self.k + self.alpha * xi_tr)
        plastic = f > YIELD_TOL * self._scale(xi_tr, tr.t, self.k)
        i1 = tr.i1.copy()
        ratio = np.ones(npts)
        a = _identity_jacobian(npts)
        regime = np.full(npts, REGIME_ELASTIC, dtype=np.int64)
        if plastic.any():
            ret = cone_return(xi_tr[plastic], tr.t[plastic], K, G, self.alpha, self.k)
            i1[plastic] = -ret.xi
            ratio[plastic] = ret.ratio
            a[plastic] = ret.a
            regime[plastic] = ret.regime
        stress_new, tangent = assemble(tr, i1, ratio, a, K, G)
        tangent = self._apex_floor(tangent, regime)
        state_new = state.copy()
        state_new[:, 0] += (tr.i1 - i1) / (3.0 * K)
        state_new[:, 1] = regime
        return stress_new, state_new, tangent

    def __repr__(self) -> str:
        return f"DruckerPrager(E={self.E:g}, nu={self.nu:g}, alpha={self.alpha:.4g}, k={self.k:g})"


class DruckerPragerCap(_Plastic):
    """Drucker-Prager cone with a hardening elliptic cap (thesis 5.3), fully implicit.

    Closest-point return (Hofstetter, Simo & Taylor 1993) in the regimes elastic, cone, apex,
    cap and corner, with the consistent tangent, so that a Newton iteration of the FE
    equilibrium converges quadratically. At a zero strain increment (the first Newton
    iteration of every FE increment) a point left on the cone, cap or corner by the last step
    returns the tangent of that regime, and the stress-free state with the cap at the origin
    (X0 = 0, c = 0) the cap tangent of hydrostatic compression (see ``_hold_tangent``): the
    elastic tangent there is only the derivative for unloading. State: ``eps_v_p`` (accumulated
    plastic volumetric strain, tension positive: compaction is negative), ``X``
    (compression-positive I1 where the cap meets the hydrostatic axis, MPa), ``regime``.
    """

    name = "cap"
    state_names = ("eps_v_p", "X", "regime")

    def __init__(
        self,
        E: float,
        nu: float,
        alpha: float,
        k: float = 0.0,
        R: float = 1.4,
        W: float = 0.28,
        D: float = 7.25,
        X0: float = 0.0,
    ):
        super().__init__(E, nu)
        if alpha <= 0 or k < 0 or R <= 0 or W <= 0 or D <= 0 or X0 < 0:
            raise ValueError("need alpha > 0, k >= 0, R > 0, W > 0, D > 0, X0 >= 0")
        self.cap = CapParameters(float(alpha), float(k), float(R), float(W), float(D))
        self.alpha, self.k, self.R, self.W, self.D = alpha, k, R, W, D
        self.X0 = max(float(X0), self.cap.x_min)

    @classmethod
    def from_mohr_coulomb(
        cls,
        E: float,
        nu: float,
        phi_rad: float,
        cohesion: float = 0.0,
        matching: str = "outer",
        **cap: float,
    ) -> DruckerPragerCap:
        alpha, k = drucker_prager_constants(phi_rad, cohesion, matching)
        return cls(E, nu, alpha, k, **cap)

    def initial_state(self, n: int) -> np.ndarray:
        state = np.zeros((n, self.n_state))
        state[:, 1] = self.X0
        return state

    # helpers for users and tests -------------------------------------------------
    def L(self, X: np.ndarray) -> np.ndarray:
        return np.maximum(self.cap.L(np.asarray(X, dtype=float)), 0.0)

    def yield_functions(self, stress: np.ndarray, X: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """``(f_cone, f_cap)`` in stress units; ``f_cap`` is -inf where ``xi < L``."""
        i1, t, _ = invariants(stress)
        xi = -i1
        X = np.asarray(X, dtype=float)
        L = self.cap.L(X)
        f_cone = t - (self.k + self.alpha * xi)
        rho = np.sqrt((xi - L) ** 2 + self.R**2 * t**2)
        f_cap = np.where(xi > L, rho - (X - L), -np.inf)
        return f_cone, f_cap

    def update(self, stress, state, dstrain):
        stress, state, dstrain = check_arrays(stress, state, dstrain, self.n_state)
        K, G, p = self.K, self.G, self.cap
        tr = elastic_trial(stress, dstrain, K, G)
        xi_tr, t_tr = -tr.i1, tr.t
        X_n = np.maximum(state[:, 1], p.x_min)
        L_n = p.L(X_n)
        npts = xi_tr.shape[0]
        scale = self._scale(xi_tr, t_tr, self.k)
        f_cone = t_tr - (p.k + p.alpha * xi_tr)
        rho = np.sqrt((xi_tr - L_n) ** 2 + p.R**2 * t_tr**2)
        f_cap = rho - (X_n - L_n)
        cone_side = xi_tr <= L_n
        on_cone = cone_side & (f_cone > YIELD_TOL * scale)
        on_cap = ~cone_side & (f_cap > YIELD_TOL * scale)

        xi = xi_tr.copy()
        ratio = np.ones(npts)
        a = _identity_jacobian(npts)
        regime = np.full(npts, REGIME_ELASTIC, dtype=np.int64)
        X = X_n.copy()

        if on_cone.any():
            idx = np.flatnonzero(on_cone)
            ret = cone_return(xi_tr[idx], t_tr[idx], K, G, p.alpha, p.k)
            # dilatancy: compaction decreases by the plastic volume change; cap >= origin
            kap = p.kappa(X_n[idx]) - (ret.xi - xi_tr[idx]) / (3.0 * K)
            kap = np.maximum(kap, p.kappa(np.full_like(kap, p.x_min)))
            X_c = np.maximum(p.X_of_kappa(kap), p.x_min)
            ok = ret.xi <= p.L(X_c) * (1.0 + 1e-14) + 1e-300
            good = idx[ok]
            xi[good], ratio[good], a[good], regime[good] = (
                ret.xi[ok],
                ret.ratio[ok],
                ret.a[ok],
                ret.regime[ok],
            )
            X[good] = X_c[ok]
            corner = idx[~ok]
            if corner.size:
                cret, X_k = corner_return(xi_tr[corner], t_tr[corner], X_n[corner], K, G, p)
                xi[corner], ratio[corner], a[corner], regime[corner] = (
                    cret.xi,
                    cret.ratio,
                    cret.a,
                    cret.regime,
                )
                X[corner] = X_k
        # a trial just beside the corner line (xi_tr - L_n at round-off level) is the limit
        # of the cap return in which the cap normal is deviatoric: the corner return
        near = on_cap & (xi_tr - L_n <= CORNER_TOL * scale)
        on_cap &= ~near
        if on_cap.any():
            idx = np.flatnonzero(on_cap)
            ret, X_c, conv = cap_return(xi_tr[idx], t_tr[idx], X_n[idx], K, G, p)
            xi[idx], ratio[idx], a[idx], regime[idx] = ret.xi, ret.ratio, ret.a, ret.regime
            X[idx] = X_c
            near[idx[~conv]] = True
        if near.any():
            idx = np.flatnonzero(near)
            cret, X_k = corner_return(xi_tr[idx], t_tr[idx], X_n[idx], K, G, p)
            xi[idx], ratio[idx], a[idx], regime[idx] = cret.xi, cret.ratio, cret.a, cret.regime
            X[idx] = X_k

        i1 = -xi
        stress_new, tangent = assemble(tr, i1, ratio, a, K, G)
        self._hold_tangent(tr, xi_tr, t_tr, X_n, L_n, dstrain, state[:, 2], regime, tangent)
        tangent = self._apex_floor(tangent, regime)
        state_new = state.copy()
        state_new[:, 0] += (tr.i1 - i1) / (3.0 * K)
        state_new[:, 1] = X
        state_new[:, 2] = regime
        return stress_new, state_new, tangent

    def _hold_tangent(self, tr, xi_tr, t_tr, X_n, L_n, dstrain, previous, regime, tangent):
        """Tangent of the previous plastic regime at a zero strain increment (in place).

        At ``dstrain = 0`` a point left on the yield surface by the last step sits on a kink
        of the stress update: the elastic tangent is the derivative for unloading, the
        plastic one for continued loading. Returning the elastic one there (the first Newton
        iteration of every increment) makes the first iterate of a soft cap (hardening ~30x
        softer than elasticity) overshoot and switch the regime of most points, and Newton
        then needs 10-20 iterations. For such points the tangent of the regime they were in
        (cone, cap, corner) is returned instead, as a continuation of the last converged
        step; the stress and the state are unchanged (the update is exact), and any
        non-zero increment gets the exact consistent tangent of its own regime.
        """
        K, G, p = self.K, self.G, self.cap
        zero = ~np.any(dstrain != 0.0, axis=1)
        free = zero & (regime == REGIME_ELASTIC)
        if p.k == 0.0:
            # the cap at the origin (X = R k = 0, no cohesion) leaves no elastic domain: from
            # the stress-free state every compression is cap loading. The derivative there
            # depends on the direction; the one of hydrostatic compression is returned.
            origin = free & (X_n <= p.x_min) & (xi_tr == 0.0) & (t_tr == 0.0)
            idx = np.flatnonzero(origin)
            if idx.size:
                tiny = np.full(idx.size, 1e-12 * max(self.E, 1.0))
                ret, _, _ = cap_return(tiny, np.zeros(idx.size), X_n[idx], K, G, p)
                sub = Trial(tr.i1[idx], tr.t[idx], tr.s[idx], tr.n[idx], tr.ncomp)
                _, tangent[idx] = assemble(sub, tr.i1[idx], ret.ratio, ret.a, K, G)
        held = free & (t_tr > 0)
        if not held.any():
            return
        prev = np.asarray(previous).astype(np.int64)
        for code in (REGIME_CONE, REGIME_CAP, REGIME_CORNER):
            sel = held & (prev == code)
            if code == REGIME_CAP:
                sel &= xi_tr > L_n
            idx = np.flatnonzero(sel)
            if not idx.size:
                continue
            if code == REGIME_CONE:
                ret = cone_return(xi_tr[idx], t_tr[idx], K, G, p.alpha, p.k)
            elif code == REGIME_CAP:
                ret, _, _ = cap_return(
                    xi_tr[idx], t_tr[idx], X_n[idx], K, G, p, dX=np.zeros(idx.size)
                )
            else:
                ret, _ = corner_return(xi_tr[idx], t_tr[idx], X_n[idx], K, G, p)
            sub = Trial(tr.i1[idx], tr.t[idx], tr.s[idx], tr.n[idx], tr.ncomp)
            _, tangent[idx] = assemble(sub, tr.i1[idx], ret.ratio, ret.a, K, G)
            regime[idx] = code

    def __repr__(self) -> str:
        return (
            f"DruckerPragerCap(E={self.E:g}, nu={self.nu:g}, alpha={self.alpha:.4g}, "
            f"k={self.k:g}, R={self.R:g}, W={self.W:g}, D={self.D:g}, X0={self.X0:g})"
        )
