"""Drucker-Prager and Drucker-Prager cap plasticity: the material models.

The classes here hold the parameters and state and run the update loops of
:mod:`.returns` (Drucker-Prager) and :mod:`.cap_returns` (the cap), the return algorithms in
invariant space written once: compiled by numba (:func:`kernel_module`), or as plain Python
where numba is missing or ``GRANUCOL_NUMBA=0``. Inside the returns compression-positive
auxiliaries are used: ``xi = -I1``.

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
from typing import Any

import numpy as np

from granucol.choices import DP_MATCHINGS
from granucol.compiled import compiled
from granucol.constitutive import cap_returns
from granucol.constitutive.base import (
    MaterialBase,
    TangentKind,
    Update,
    check_arrays,
    check_tangent_kind,
    deviatoric_projector,
    invariants,
    isotropic_tangent,
    signed_status,
    unit_m,
)
from granucol.constitutive.elastic import ElasticParameters
from granucol.constitutive.returns import (
    CORNER_TOL,
    CORNER_ULPS,
    MODES,
    NEWTON_MAXIT,
    NEWTON_TOL,
    STAGNATION_TOL,
    YIELD_TOL,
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
    "DruckerPrager",
    "DruckerPragerCap",
    "drucker_prager_constants",
    "kernel_module",
    "run_loop",
]

MATCHINGS = DP_MATCHINGS
#: the module of the update loops (its marked functions, :func:`granucol.compiled.jit`)
LOOPS = "granucol.constitutive.cap_returns"


def kernel_module() -> Any:
    """The numba twins of the update loops (:func:`granucol.compiled.compiled` of
    :mod:`.cap_returns`), or None where the plain-Python functions run (numba missing or
    ``GRANUCOL_NUMBA=0``); numba is imported at the first update, not with granucol."""
    return compiled(LOOPS)


def run_loop(name: str, *args: Any) -> Any:
    """The update loop ``name`` of :mod:`.cap_returns` on ``args``: compiled, or plain Python.

    The plain run takes the float parameters as numpy float64 and ignores floating-point
    warnings, so that a division by zero gives inf or nan as in the compiled code (numba's
    ``error_model="numpy"``), not a ZeroDivisionError.
    """
    kernel = kernel_module()
    if kernel is not None:
        return getattr(kernel, name)(*args)
    plain = tuple(np.float64(a) if type(a) is float else a for a in args)
    with np.errstate(all="ignore"):
        return getattr(cap_returns, name)(*plain)


_VOIGT: dict[int, tuple[np.ndarray, np.ndarray]] = {}


def _voigt(ncomp: int) -> tuple[np.ndarray, np.ndarray]:
    """``m`` and the deviatoric projector for ``ncomp`` (made once: the loops only read them)."""
    if ncomp not in _VOIGT:
        _VOIGT[ncomp] = (unit_m(ncomp), deviatoric_projector(ncomp))
    return _VOIGT[ncomp]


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

    def update(
        self,
        stress: np.ndarray,
        state: np.ndarray,
        dstrain: np.ndarray,
        tangent: TangentKind = "consistent",
    ) -> Update:
        """The update loop of the model (:func:`run_loop`): compiled, or plain Python."""
        check_tangent_kind(tangent)
        # the loops only read their inputs (they return new arrays): no copies
        stress, state, dstrain = check_arrays(stress, state, dstrain, self.n_state, copy=False)
        s, st, d, status = self._loop(stress, state, dstrain, MODES[tangent])
        return Update(s, st, d if tangent != "none" else None, signed_status(status))

    def _loop(self, stress, state, dstrain, mode):  # pragma: no cover
        raise NotImplementedError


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

    def _loop(self, stress, state, dstrain, mode):
        """:func:`.returns.dp_update`; ``"prediction"``: the consistent tangent at a zero
        increment."""
        return run_loop("dp_update", stress, state, dstrain, mode, self.K, self.G, self.E,
                        self.alpha, self.k, *_voigt(stress.shape[-1]))  # fmt: skip

    def __repr__(self) -> str:
        return f"DruckerPrager(E={self.E:g}, nu={self.nu:g}, alpha={self.alpha:.4g}, k={self.k:g})"


class DruckerPragerCap(_Plastic):
    """Drucker-Prager cone with a hardening elliptic cap (thesis 5.3), fully implicit.

    Closest-point return (Hofstetter, Simo & Taylor 1993) in the regimes elastic, cone, apex,
    cap and corner, with the consistent tangent, so that a Newton iteration of the FE
    equilibrium converges quadratically. The ``"prediction"`` operator (what a solver asks for
    at the first iterate of an increment) is, for a point left on the cone, cap or corner by
    the last step, the tangent of that regime, and at the stress-free state with the cap at
    the origin (X0 = 0, c = 0) the cap tangent of hydrostatic compression
    (:func:`.cap_returns._prediction`): the consistent tangent of a zero increment there is
    the elastic one, only the derivative for unloading. A local return that does not converge in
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

    def _loop(self, stress, state, dstrain, mode):
        """:func:`.cap_returns.cap_update`."""
        p = self.cap
        return run_loop("cap_update", stress, state, dstrain, mode, int(self.local_maxit),
                        self.K, self.G, self.E, p.alpha, p.k, p.R, p.W, p.D,
                        *_voigt(stress.shape[-1]))  # fmt: skip

    def __repr__(self) -> str:
        return (
            f"DruckerPragerCap(E={self.E:g}, nu={self.nu:g}, alpha={self.alpha:.4g}, "
            f"k={self.k:g}, R={self.R:g}, W={self.W:g}, D={self.D:g}, X0={self.X0:g})"
        )
