"""Isotropic linear elasticity (thesis 4.2, eqs 4.5-4.11): E and nu, or K and G, or M and nu.

The constrained (oedometric) modulus M of the uniaxial strain test (4.2.2) is
``M = E (1 - nu) / ((1 + nu)(1 - 2 nu))``; the reference case E = 15 MPa, nu = 0.32
gives M = 21.5 MPa.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from granucol.constitutive.base import (
    REGIME_ELASTIC,
    MaterialBase,
    TangentKind,
    Update,
    check_arrays,
    check_tangent_kind,
    isotropic_tangent,
)


def poisson_from_young_constrained(E: float, M: float) -> float:
    """nu from E and the constrained modulus M: eq 4.6 inverted, the root in [0, 1/2).

    ``M (1 + nu)(1 - 2 nu) = E (1 - nu)`` is ``2 M nu^2 + d nu - d = 0`` with ``d = M - E``;
    M >= E for every nu in [0, 1/2) (M/E = 1 at nu = 0), and for M > E the roots have
    opposite signs: the non-negative one is returned. Needs ``M >= E > 0``.
    """
    if not (E > 0 and M >= E):
        raise ValueError(f"need M >= E > 0, got M={M}, E={E}")
    d = M - E
    return float((-d + np.sqrt(d * d + 8.0 * M * d)) / (4.0 * M))


@dataclass(frozen=True)
class ElasticParameters:
    """E (MPa) and nu with the derived moduli K, G, M, lambda."""

    E: float
    nu: float

    def __post_init__(self) -> None:
        if not (self.E > 0 and np.isfinite(self.E)):
            raise ValueError(f"E must be > 0, got {self.E}")
        if not -1.0 < self.nu < 0.5:
            raise ValueError(f"nu must lie in (-1, 0.5), got {self.nu}")

    @property
    def K(self) -> float:
        """Bulk modulus E / (3 (1 - 2 nu))."""
        return self.E / (3.0 * (1.0 - 2.0 * self.nu))

    @property
    def G(self) -> float:
        """Shear modulus E / (2 (1 + nu))."""
        return self.E / (2.0 * (1.0 + self.nu))

    @property
    def M(self) -> float:
        """Constrained modulus E (1 - nu) / ((1 + nu)(1 - 2 nu))."""
        return self.E * (1.0 - self.nu) / ((1.0 + self.nu) * (1.0 - 2.0 * self.nu))

    @property
    def lame(self) -> float:
        """Lame's lambda E nu / ((1 + nu)(1 - 2 nu))."""
        return self.E * self.nu / ((1.0 + self.nu) * (1.0 - 2.0 * self.nu))


class LinearElastic(MaterialBase):
    """Isotropic linear elasticity; state is only the ``regime`` column (always 0)."""

    name = "elastic"
    state_names = ("regime",)
    constant_tangent = True

    def __init__(self, E: float, nu: float):
        self.params = ElasticParameters(float(E), float(nu))

    # alternative constructors -------------------------------------------------
    @classmethod
    def from_bulk_shear(cls, K: float, G: float) -> LinearElastic:
        """From bulk modulus K and shear modulus G: E = 9KG/(3K+G), nu = (3K-2G)/(2(3K+G))."""
        if K <= 0 or G <= 0:
            raise ValueError(f"K and G must be > 0, got K={K}, G={G}")
        return cls(9.0 * K * G / (3.0 * K + G), (3.0 * K - 2.0 * G) / (2.0 * (3.0 * K + G)))

    @classmethod
    def from_constrained(cls, M: float, nu: float) -> LinearElastic:
        """From the constrained modulus M and nu: E = M (1 + nu)(1 - 2 nu) / (1 - nu)."""
        if M <= 0:
            raise ValueError(f"M must be > 0, got {M}")
        return cls(M * (1.0 + nu) * (1.0 - 2.0 * nu) / (1.0 - nu), nu)

    @classmethod
    def from_constrained_young(cls, M: float, E: float) -> LinearElastic:
        """From M and E (section 4.2: nu from E and M), the root of M(nu) = M in (0, 1/2)."""
        if not M > E > 0:
            raise ValueError(f"need M > E > 0, got M={M}, E={E}")
        return cls(E, poisson_from_young_constrained(E, M))

    # moduli ----------------------------------------------------------------------
    @property
    def E(self) -> float:
        return self.params.E

    @property
    def nu(self) -> float:
        return self.params.nu

    @property
    def K(self) -> float:
        return self.params.K

    @property
    def G(self) -> float:
        return self.params.G

    @property
    def M(self) -> float:
        return self.params.M

    def elastic_tangent(self, ncomp: int = 4) -> np.ndarray:
        return isotropic_tangent(self.K, self.G, ncomp)

    def update(
        self,
        stress: np.ndarray,
        state: np.ndarray,
        dstrain: np.ndarray,
        tangent: TangentKind = "consistent",
    ) -> Update:
        """Hooke's law; every tangent kind but ``"none"`` is the elastic stiffness."""
        check_tangent_kind(tangent)
        stress, state, dstrain = check_arrays(stress, state, dstrain, self.n_state)
        d = self.elastic_tangent(stress.shape[-1])
        stress_new = stress + dstrain @ d.T
        state_new = state.copy()
        state_new[:, self.state_index("regime")] = REGIME_ELASTIC
        n = stress.shape[0]
        d_out = None if tangent == "none" else np.broadcast_to(d, (n, *d.shape)).copy()
        return Update(stress_new, state_new, d_out, np.zeros(n, dtype=np.int64))

    def __repr__(self) -> str:
        return f"LinearElastic(E={self.E:g}, nu={self.nu:g})"
