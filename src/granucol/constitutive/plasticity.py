"""Drucker-Prager and Drucker-Prager cap plasticity: the material models.

The classes here hold the parameters and state and dispatch each update to the compiled
kernel (:func:`kernel_module`) or to the numpy reference: the elastic predictor and the
assembly of stress and consistent tangent in :mod:`.assembly`, the implicit returns in
invariant space (cone, apex, cap, corner) in :mod:`.returns`, the routing of the cap's points
and its prediction operator in :mod:`.cap_integration`. Their names stay importable from
here. Inside the returns compression-positive auxiliaries are used: ``xi = -I1``.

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
from types import ModuleType

import numpy as np

from granucol.choices import DP_MATCHINGS
from granucol.compiled import compiled
from granucol.constitutive.assembly import Trial, assemble, elastic_trial, identity_jacobian
from granucol.constitutive.base import (
    REGIME_ELASTIC,
    MaterialBase,
    TangentKind,
    Update,
    check_arrays,
    check_tangent_kind,
    invariants,
    isotropic_tangent,
    signed_status,
)
from granucol.constitutive.cap_integration import (
    CapIntegration,
    integrate_cap,
    prediction_tangent,
)
from granucol.constitutive.elastic import ElasticParameters
from granucol.constitutive.returns import (
    CORNER_TOL,
    CORNER_ULPS,
    NEWTON_MAXIT,
    NEWTON_TOL,
    STAGNATION_TOL,
    YIELD_TOL,
    CapSolve,
    Return,
    cap_return,
    cap_solve,
    cone_return,
    corner_return,
    yield_scale,
)

__all__ = [
    "CORNER_TOL",
    "CORNER_ULPS",
    "MATCHINGS",
    "NEWTON_MAXIT",
    "NEWTON_TOL",
    "STAGNATION_TOL",
    "YIELD_TOL",
    "CapParameters",
    "CapSolve",
    "DruckerPrager",
    "DruckerPragerCap",
    "Return",
    "Trial",
    "assemble",
    "cap_return",
    "cap_solve",
    "cone_return",
    "corner_return",
    "drucker_prager_constants",
    "elastic_trial",
    "kernel_module",
]

MATCHINGS = DP_MATCHINGS


def kernel_module() -> ModuleType | None:
    """The compiled point loops (:mod:`._cap_kernel`), or None for the numpy reference.

    None where numba is not installed or ``GRANUCOL_NUMBA=0`` (:func:`granucol.compiled.compiled`);
    the import happens at the first update, not with granucol.
    """
    return compiled("granucol.constitutive._cap_kernel")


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



class _Plastic(MaterialBase):
    def __init__(self, E: float, nu: float):
        self.params = ElasticParameters(float(E), float(nu))
        self.K = self.params.K
        self.G = self.params.G

    @property
    def E(self) -> float:
        return self.params.E

    @property
    def nu(self) -> float:
        return self.params.nu

    def elastic_tangent(self, ncomp: int = 4) -> np.ndarray:
        return isotropic_tangent(self.K, self.G, ncomp)

    def _scale(self, xi: np.ndarray, t: np.ndarray, k: float) -> np.ndarray:
        return yield_scale(xi, t, k, self.E)

    def update(
        self,
        stress: np.ndarray,
        state: np.ndarray,
        dstrain: np.ndarray,
        tangent: TangentKind = "consistent",
    ) -> Update:
        """The return of the compiled kernel, or of :meth:`_update_numpy` (the reference)
        where numba is missing or ``GRANUCOL_NUMBA=0``."""
        check_tangent_kind(tangent)
        kernel = kernel_module()
        if kernel is None:
            return self._update_numpy(stress, state, dstrain, tangent)
        # the kernels only read their inputs (they return new arrays): no copies
        stress, state, dstrain = check_arrays(stress, state, dstrain, self.n_state, copy=False)
        s, st, d, status = self._kernel_update(kernel, stress, state, dstrain, tangent)
        return Update(s, st, d if tangent != "none" else None, signed_status(status))

    def _kernel_update(self, kernel, stress, state, dstrain, tangent):  # pragma: no cover
        raise NotImplementedError

    def _update_numpy(self, stress, state, dstrain, tangent="consistent") -> Update:
        raise NotImplementedError  # pragma: no cover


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

    def _kernel_update(self, kernel, stress, state, dstrain, tangent):
        return kernel.update_dp(self, stress, state, dstrain, tangent)

    def _update_numpy(self, stress, state, dstrain, tangent="consistent") -> Update:
        """The reference. ``"prediction"``: the consistent tangent at a zero increment."""
        check_tangent_kind(tangent)
        stress, state, dstrain = check_arrays(stress, state, dstrain, self.n_state)
        stress_new, state_new, d = self._integrate(stress, state, dstrain)
        if tangent == "prediction" and dstrain.any():
            d = self._integrate(stress, state, np.zeros_like(dstrain))[2]
        status = np.zeros(stress.shape[0], dtype=np.int64)
        return Update(stress_new, state_new, None if tangent == "none" else d, status)

    def _integrate(self, stress, state, dstrain):
        K, G = self.K, self.G
        tr = elastic_trial(stress, dstrain, K, G)
        xi_tr = -tr.i1
        npts = xi_tr.shape[0]
        f = tr.t - (self.k + self.alpha * xi_tr)
        plastic = f > YIELD_TOL * self._scale(xi_tr, tr.t, self.k)
        i1 = tr.i1.copy()
        ratio = np.ones(npts)
        a = identity_jacobian(npts)
        regime = np.full(npts, REGIME_ELASTIC, dtype=np.int64)
        if plastic.any():
            ret = cone_return(xi_tr[plastic], tr.t[plastic], K, G, self.alpha, self.k)
            i1[plastic] = -ret.xi
            ratio[plastic] = ret.ratio
            a[plastic] = ret.a
            regime[plastic] = ret.regime
        stress_new, tangent = assemble(tr, i1, ratio, a, K, G)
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
    equilibrium converges quadratically. The ``"prediction"`` operator (what a solver asks for
    at the first iterate of an increment) is, for a point left on the cone, cap or corner by
    the last step, the tangent of that regime, and at the stress-free state with the cap at
    the origin (X0 = 0, c = 0) the cap tangent of hydrostatic compression (see
    ``_prediction_tangent``): the consistent tangent of a zero increment there is the elastic
    one, only the derivative for unloading. A local return that does not converge in
    ``local_maxit`` iterations is reported with a failed status. State: ``eps_v_p`` (accumulated
    plastic volumetric strain, tension positive: compaction is negative), ``X``
    (compression-positive I1 where the cap meets the hydrostatic axis, MPa), ``regime``.
    """

    name = "cap"
    state_names = ("eps_v_p", "X", "regime")
    #: iterations of the cap return's local Newton at most; a return that has not converged
    #: then reports a failed status (the caller cuts back), it is not re-routed
    local_maxit: int = NEWTON_MAXIT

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

    def _kernel_update(self, kernel, stress, state, dstrain, tangent):
        return kernel.update_cap(self, stress, state, dstrain, tangent)

    def _update_numpy(self, stress, state, dstrain, tangent="consistent") -> Update:
        """The reference implementation; :mod:`._kernel_cap` transcribes it point by point."""
        check_tangent_kind(tangent)
        stress, state, dstrain = check_arrays(stress, state, dstrain, self.n_state)
        res = self._integrate(stress, state, dstrain)
        d, bits = res.tangent, res.bits
        if tangent == "prediction":
            start = res if not dstrain.any() else self._integrate(
                stress, state, np.zeros_like(dstrain))
            d = start.tangent.copy()
            bits = bits | self._prediction_tangent(start, state[:, 2], d)
        return Update(res.stress, res.state, None if tangent == "none" else d,
                      signed_status(bits))  # fmt: skip

    def _integrate(self, stress, state, dstrain) -> CapIntegration:
        """Stress, state, consistent tangent and status bits of the return
        (:func:`.cap_integration.integrate_cap`)."""
        return integrate_cap(self, stress, state, dstrain)

    def _prediction_tangent(self, start: CapIntegration, previous, tangent) -> np.ndarray:
        """The prediction operator, in ``tangent`` in place, and the status bits of the points
        concerned (:func:`.cap_integration.prediction_tangent`)."""
        return prediction_tangent(self, start, previous, tangent)

    def __repr__(self) -> str:
        return (
            f"DruckerPragerCap(E={self.E:g}, nu={self.nu:g}, alpha={self.alpha:.4g}, "
            f"k={self.k:g}, R={self.R:g}, W={self.W:g}, D={self.D:g}, X0={self.X0:g})"
        )
