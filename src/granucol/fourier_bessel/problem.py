"""Inputs of the Fourier-Bessel analysis (thesis 3.5-3.6, 6.1.1) and their checks."""

from __future__ import annotations

import math
from dataclasses import dataclass, replace
from typing import Any

from granucol.errors import InputError

#: most series terms accepted: the K(z) iteration samples the wall at 8 N + 1 depths, so its
#: arrays grow as N^2 (about 1 GB at N = 2000, measured 0.9 GB peak)
MAX_TERMS = 3000


def series_memory(terms: int) -> float:
    """Bytes the K(z) iteration needs for ``terms``: four (8 N + 1) x N float arrays."""
    n = float(terms)
    return 4.0 * 8.0 * n * max(401.0, 8.0 * n + 1.0)


def check_terms(terms: int, field: str = "fourier_bessel.terms") -> int:
    """``terms`` as an int in [1, MAX_TERMS], refused at once (before any allocation)."""
    if isinstance(terms, bool) or int(terms) != terms or terms < 1:
        raise InputError(f"must be an integer >= 1, got {terms}", field=field)
    if terms > MAX_TERMS:
        raise InputError(
            f"must be <= {MAX_TERMS}, got {terms} (memory grows as N^2: "
            f"about {series_memory(terms) / 2**30:.3g} GiB)",
            field=field,
        )
    return int(terms)


@dataclass(frozen=True)
class FourierBesselProblem:
    """Inputs of the Fourier-Bessel analysis, internal units (N, mm, MPa).

    ``K`` is the constant Janssen lateral stress ratio of the Janssen-shear
    wall condition (eq 3.91); ``length`` is the column length Lcyl and
    ``sampling_length`` the period parameter L of the series (eq 3.95).
    """

    radius: float
    length: float
    sampling_length: float
    terms: int
    E: float
    nu: float
    mu: float
    K: float
    surcharge: float

    def __post_init__(self) -> None:
        check_terms(self.terms)
        if not (self.radius > 0 and math.isfinite(self.radius)):
            raise InputError(f"must be > 0, got {self.radius:g} mm", field="column.radius")
        if not (self.length > 0 and math.isfinite(self.length)):
            raise InputError(f"must be > 0, got {self.length:g} mm", field="column.length")
        if not (math.isfinite(self.sampling_length) and self.sampling_length > self.length):
            raise InputError(
                f"must exceed the column length {self.length:g} mm, "
                f"got {self.sampling_length:g} mm",
                field="fourier_bessel.sampling_length",
            )
        if not -1.0 < self.nu < 0.5:
            raise InputError(f"must lie in (-1, 0.5), got {self.nu:g}", field="material.nu")
        if not (self.E > 0 and math.isfinite(self.E)):
            raise InputError(f"must be > 0, got {self.E:g} MPa", field="material.E")
        if not (self.mu >= 0 and math.isfinite(self.mu)):
            raise InputError(f"must be >= 0, got {self.mu:g}", field="wall.mu")
        if not (self.K > 0 and math.isfinite(self.K)):
            raise InputError(f"must be > 0, got {self.K:g}", field="janssen.K")
        if not (math.isfinite(self.surcharge) and self.surcharge > 0.0):
            raise InputError(
                f"must be > 0 (the Fourier-Bessel column is weightless: the surcharge is "
                f"its only load), got {self.surcharge:g} MPa",
                field="loading.surcharge",
            )

    @property
    def shear_modulus(self) -> float:
        """G = E / (2 (1 + nu)) (:class:`granucol.constitutive.elastic.ElasticParameters`)."""
        return self._elastic.G

    @property
    def constrained_modulus(self) -> float:
        """M = E (1 - nu) / ((1 + nu)(1 - 2 nu)), the uniaxial-strain modulus (eq 4.6)."""
        return self._elastic.M

    @property
    def _elastic(self) -> Any:
        from granucol.constitutive.elastic import ElasticParameters

        return ElasticParameters(self.E, self.nu)

    @property
    def k_elastic(self) -> float:
        """nu / (1 - nu): the lateral ratio of the uniform compression state (eq 2.22)."""
        return self.nu / (1.0 - self.nu)

    @property
    def decay_rate(self) -> float:
        """Janssen decay rate 2 mu K / R (1/mm)."""
        return 2.0 * self.mu * self.K / self.radius

    def with_(self, **changes: Any) -> FourierBesselProblem:
        return replace(self, **changes)


def from_case(
    case: Any,
    terms: int | None = None,
    sampling_length: float | None = None,
) -> FourierBesselProblem:
    """A :class:`FourierBesselProblem` from a validated :class:`granucol.cases.Case`.

    ``janssen.K`` may be a number or a rule; the rule is resolved with
    :func:`granucol.janssen.k_value` (``elastic`` = nu / (1 - nu), eq 2.22).
    """
    fb = case.fourier_bessel
    return FourierBesselProblem(
        radius=case.column.radius,
        length=case.column.length,
        sampling_length=fb.sampling_length if sampling_length is None else sampling_length,
        terms=fb.terms if terms is None else terms,
        E=case.material.E,
        nu=case.material.nu,
        mu=case.wall.mu,
        K=resolve_k(case),
        surcharge=case.loading.surcharge,
    )


def resolve_k(case: Any) -> float:
    """The case's ``janssen.K`` (a number or a rule) as a number.

    :func:`granucol.janssen.k_value`: ``elastic`` = nu / (1 - nu) (eq 2.22).
    """
    from granucol.janssen.column import case_k

    return float(case_k(case))
