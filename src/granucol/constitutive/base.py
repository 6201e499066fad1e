"""The one material interface of granucol (UMAT-like, vectorized over points).

Contract (:class:`Material`)
----------------------------
A material has ``name`` and ``state_names`` (the columns of its state array) and

``initial_state(n) -> state``
    ``(n, n_state)`` float64 array of the state at the start of an analysis.
``update(stress, state, dstrain, tangent="consistent") -> Update(stress, state, tangent, status)``
    ``stress`` ``(n, ncomp)``, ``state`` ``(n, n_state)``, ``dstrain`` ``(n, ncomp)``.
    ``ncomp`` is detected from ``shape[-1]``: 4 for axisymmetric components
    ``(rr, zz, tt, rz)``, 6 for 3D ``(xx, yy, zz, yz, xz, xy)``. Voigt notation with
    ENGINEERING shear strains (``gamma_rz = 2 eps_rz``); TENSION positive. Inputs are never
    modified. The caller says which operator it wants (MGIS's integration types):

    - ``"consistent"``: the algorithmic tangent ``d stress_new / d strain_new``
      ``(n, ncomp, ncomp)`` of this update, so that ``dsigma = tangent @ dstrain``;
    - ``"prediction"``: the operator for the first iterate of an increment, a function of the
      start ``(stress, state)`` only (not of ``dstrain``): the material's estimate of the
      tangent of continued loading (see each model; for the elastic and Drucker-Prager models
      it is the consistent tangent at a zero increment);
    - ``"none"``: no tangent (``Update.tangent`` is None) where only stresses are needed.

    The stress and the state do not depend on the requested tangent.
    ``status`` ``(n,)`` int64, per point (MGIS-style): 0 a plain update; > 0 integrated, with
    notes (a bit field of ``STATUS_*``); < 0 the local integration FAILED (``-status`` is the
    bit field, with a ``STATUS_*_NOT_CONVERGED`` bit): the stress and state of such a point
    must not be accepted; the caller cuts the increment back (:func:`failed`).
``elastic_tangent(ncomp=4) -> (ncomp, ncomp)``
    The elastic stiffness in the same Voigt convention.

:class:`MaterialBase` implements the bookkeeping (``n_state``, ``state_index``, ``regime``,
``initial_state``) for the models of this package. Every model here has a state column
``"regime"`` holding the regime of the last update: 0 elastic, 1 cone, 2 cap, 3 corner,
4 apex (:data:`REGIME_NAMES`).

Helpers here work on Voigt arrays: :func:`invariants` (I1, sqrt(J2), deviator) and the
deviatoric projector; the invariant-space return algorithms of :mod:`.plasticity` use them.
"""

from __future__ import annotations

from abc import ABC, abstractmethod
from typing import Literal, NamedTuple, Protocol, runtime_checkable

import numpy as np

REGIME_ELASTIC = 0
REGIME_CONE = 1
REGIME_CAP = 2
REGIME_CORNER = 3
REGIME_APEX = 4
REGIME_NAMES = ("elastic", "cone", "cap", "corner", "apex")

SQRT2 = float(np.sqrt(2.0))

TangentKind = Literal["consistent", "prediction", "none"]
TANGENT_KINDS: tuple[str, ...] = ("consistent", "prediction", "none")

#: per-point status bits (``Update.status``; negative where a ``*_NOT_CONVERGED`` bit is set)
STATUS_OK = 0
STATUS_CONE_TO_CORNER = 1  # the cone return crossed the retreating cap: corner return
STATUS_NEAR_CORNER = 2  # cap trial beside the corner line (round-off): corner return
STATUS_CAP_NOT_CONVERGED = 4  # failure: the cap's local Newton did not converge
STATUS_CORNER_NOT_CONVERGED = 8  # failure: the corner's local Newton stopped at its maximum
STATUS_CORNER_CLAMPED = 16  # corner below X = R k: the cap held at the origin
STATUS_HELD_TANGENT = 32  # prediction: the tangent of the previous plastic regime
STATUS_ORIGIN_TANGENT = 64  # prediction at the stress-free origin: the cap tangent
STATUS_NOT_CONVERGED = 128  # cap-thesis: the regula falsi stopped unconverged (accepted)
STATUS_FAILURES = STATUS_CAP_NOT_CONVERGED | STATUS_CORNER_NOT_CONVERGED


class Update(NamedTuple):
    """Result of :meth:`Material.update` (see the module docstring)."""

    stress: np.ndarray  # (n, ncomp)
    state: np.ndarray  # (n, n_state)
    tangent: np.ndarray | None  # (n, ncomp, ncomp), None for tangent="none"
    status: np.ndarray  # (n,) int64: 0 ok, > 0 ok with notes, < 0 failed


def failed(status: np.ndarray) -> np.ndarray:
    """Points whose local integration failed (``status < 0``)."""
    return np.asarray(status) < 0


def status_bits(status: np.ndarray) -> np.ndarray:
    """The ``STATUS_*`` bit field of a status array (its absolute value)."""
    return np.abs(np.asarray(status, dtype=np.int64))


def signed_status(bits: np.ndarray) -> np.ndarray:
    """Status from a bit field: negative where a failure bit is set."""
    bits = np.asarray(bits, dtype=np.int64)
    failing = (bits & STATUS_FAILURES) != 0
    if not failing.any():
        return bits
    return np.where(failing, -bits, bits)


def check_tangent_kind(tangent: str) -> str:
    if tangent not in TANGENT_KINDS:
        raise ValueError(f"tangent must be one of {', '.join(TANGENT_KINDS)}; got {tangent!r}")
    return tangent


@runtime_checkable
class Material(Protocol):
    """A vectorized small-strain material: the interface the FE solver and the driver use."""

    name: str
    state_names: tuple[str, ...]

    def initial_state(self, n: int) -> np.ndarray: ...

    def update(
        self,
        stress: np.ndarray,
        state: np.ndarray,
        dstrain: np.ndarray,
        tangent: TangentKind = "consistent",
    ) -> Update: ...

    def elastic_tangent(self, ncomp: int = 4) -> np.ndarray: ...


class MaterialBase(ABC):
    """Bookkeeping shared by the models of this package (implements :class:`Material`)."""

    name: str = "material"
    state_names: tuple[str, ...] = ("regime",)
    #: True when every update's tangent is :meth:`elastic_tangent` whatever the state and
    #: increment (linear elasticity): an FE code may then assemble its stiffness once
    constant_tangent: bool = False

    @property
    def n_state(self) -> int:
        return len(self.state_names)

    def state_index(self, name: str) -> int:
        """Column of state variable ``name``."""
        return self.state_names.index(name)

    def initial_state(self, n: int) -> np.ndarray:
        """``(n, n_state)`` zeros; models with a non-zero initial state override this."""
        return np.zeros((n, self.n_state), dtype=np.float64)

    @abstractmethod
    def update(
        self,
        stress: np.ndarray,
        state: np.ndarray,
        dstrain: np.ndarray,
        tangent: TangentKind = "consistent",
    ) -> Update:
        """:class:`Update` for a strain increment (see the module docstring)."""

    @abstractmethod
    def elastic_tangent(self, ncomp: int = 4) -> np.ndarray:
        """Elastic stiffness ``(ncomp, ncomp)`` (engineering shear strains)."""

    def regime(self, state: np.ndarray) -> np.ndarray:
        """Integer regime codes of a state array."""
        return np.asarray(state)[..., self.state_index("regime")].astype(np.int64)


# ------------------------------------------------------------------ Voigt helpers


def n_normal(ncomp: int) -> int:
    """Number of normal components: 3 for both axisymmetric (4) and 3D (6)."""
    if ncomp not in (4, 6):
        raise ValueError(f"ncomp must be 4 (axisymmetric) or 6 (3D), got {ncomp}")
    return 3


def unit_m(ncomp: int) -> np.ndarray:
    """The identity tensor in Voigt form: ones on the normal components."""
    n_normal(ncomp)
    m = np.zeros(ncomp)
    m[:3] = 1.0
    return m


def shear_weights(ncomp: int) -> np.ndarray:
    """Weights w with ``s:s = sum(w * s**2)`` for stress-like Voigt arrays (2 on shears)."""
    n_normal(ncomp)
    w = np.ones(ncomp)
    w[3:] = 2.0
    return w


def deviatoric_projector(ncomp: int) -> np.ndarray:
    """``dev(eps)`` as stress-like Voigt from engineering-strain Voigt (1/2 on the shears)."""
    m = unit_m(ncomp)
    p = np.diag(np.where(m > 0, 1.0, 0.5)) - np.outer(m, m) / 3.0
    return p


def isotropic_tangent(K: float, G: float, ncomp: int) -> np.ndarray:
    """``K m m^T + 2 G P_dev``: the isotropic elastic stiffness (engineering shears)."""
    m = unit_m(ncomp)
    return K * np.outer(m, m) + 2.0 * G * deviatoric_projector(ncomp)


def invariants(stress: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """``(I1, sqrt(J2), s)`` of Voigt stresses ``(..., ncomp)``; tension positive."""
    stress = np.asarray(stress, dtype=np.float64)
    ncomp = stress.shape[-1]
    i1 = stress[..., :3].sum(axis=-1)
    s = stress.copy()
    s[..., :3] -= i1[..., None] / 3.0
    j2 = 0.5 * np.einsum("...i,i,...i->...", s, shear_weights(ncomp), s)
    return i1, np.sqrt(np.maximum(j2, 0.0)), s


def volumetric(strain: np.ndarray) -> np.ndarray:
    """Volumetric strain (trace), tension positive."""
    return np.asarray(strain)[..., :3].sum(axis=-1)


def check_arrays(
    stress: np.ndarray, state: np.ndarray, dstrain: np.ndarray, n_state: int,
    copy: bool = True,
) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Validate shapes and return float64 2-D copies (inputs are never modified);
    ``copy=False``: C-contiguous float64 views where the inputs are already, for a caller
    that only reads them (the update loops)."""
    if copy:
        stress = np.array(stress, dtype=np.float64, ndmin=2)
        dstrain = np.array(dstrain, dtype=np.float64, ndmin=2)
        state = np.array(state, dtype=np.float64, ndmin=2)
    else:
        stress = np.ascontiguousarray(np.atleast_2d(np.asarray(stress, dtype=np.float64)))
        dstrain = np.ascontiguousarray(np.atleast_2d(np.asarray(dstrain, dtype=np.float64)))
        state = np.ascontiguousarray(np.atleast_2d(np.asarray(state, dtype=np.float64)))
    ncomp = stress.shape[-1]
    n_normal(ncomp)
    if stress.ndim != 2 or dstrain.shape != stress.shape:
        raise ValueError(
            f"stress and dstrain must both be (n, ncomp); got {stress.shape}, {dstrain.shape}"
        )
    if state.shape != (stress.shape[0], n_state):
        raise ValueError(f"state must be ({stress.shape[0]}, {n_state}); got {state.shape}")
    return stress, state, dstrain
