"""granucol's materials as ABAQUS / CalculiX material cards.

granucol writes its yield surfaces in the invariants ``I1`` (tension-positive)
and ``t = sqrt(J2)``; ABAQUS's Drucker-Prager family uses the pressure
``p = -I1 / 3`` and the Mises stress ``q = sqrt(3 J2)`` (ABAQUS Analysis User's
Guide, "Extended Drucker-Prager models" and "Modified Drucker-Prager/Cap
model"). With the flow-stress ratio ``K = 1`` ABAQUS's deviatoric measure is
``t = q`` (a circular cone, as granucol's), so:

- Drucker-Prager cone, thesis eq 5.14 ``sqrt(J2) + alpha I1 - k = 0`` with
  ``alpha, k`` from phi, c (eqs 5.15-5.17), against ABAQUS's linear criterion
  ``F = t - p tan(beta) - d = 0``:
  ``tan(beta) = 3 sqrt(3) alpha``, ``d = sqrt(3) k``; associated flow, so the
  dilation angle ``psi = beta``. The cohesion is given through
  ``*DRUCKER PRAGER HARDENING, TYPE=SHEAR``, whose yield stress in pure shear
  ``tau`` satisfies ``d = sqrt(3)/2 (1 + 1/K) tau = sqrt(3) tau`` (K = 1), so
  ``tau = k``.
- Cap, thesis eq 5.25 ``(xi - L)^2 + R^2 t^2 = (X - L)^2`` (``xi = -I1``,
  ``X = L + R F(L)``), against ABAQUS's cap (transition parameter ``alpha = 0``)
  ``sqrt((p - p_a)^2 + (R_abq t)^2) = R_abq (d + p_a tan(beta))``:
  dividing granucol's form by 9 with ``xi = 3 p``, ``t = q / sqrt(3)`` gives
  ``R_abq = R / (3 sqrt(3))``, ``p_a = L / 3`` and ``p_b = X / 3`` (the
  hydrostatic compression yield stress, where the cap meets the p axis).
- Hardening, thesis eq 4.14 in its hydrostatic-stress form
  ``-eps_v^p = W [1 - exp(-D X / 3)]``: ``*CAP HARDENING`` tabulates
  ``p_b = -ln(1 - eps / W) / D`` against the absolute plastic volumetric
  strain ``eps``; the cap never retreats below ``X = R k`` (granucol's
  dilatancy control: ``L >= 0``), so the curve is flat at ``p_b = R k / 3`` up
  to the strain where the law reaches it (ABAQUS holds a table's end values
  outside its range). The initial cap ``X0`` becomes ``eps_vol^pl|0``.

ABAQUS's cap has a transition surface and a non-associated flow on the cone
that granucol's model does not: the cards set the transition parameter to 0
(sharp corner, granucol's corner regime) and keep associated flow; ABAQUS's
cap flow on the shear surface is always non-dilatant (its flow potential on
the cone is an ellipse), a difference stated in docs/verification.md.

CalculiX 2.20 has neither Drucker-Prager nor cap plasticity (only Mises
plasticity, deformation plasticity and user materials): such a model is
refused (:func:`check_dialect`); the export writes its elastic part only when
asked (``substitute_elastic``, CLI ``--substitute-elastic``), with a comment
saying so.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Any

import numpy as np

from granucol.errors import InputError
from granucol.export.inp import Deck

SQRT3 = math.sqrt(3.0)
STANDARD_GRAVITY = 9810.0  # mm/s^2: density (t/mm^3) = unit weight (N/mm^3) / g
HARDENING_POINTS = 60


@dataclass(frozen=True)
class DruckerPragerCards:
    """ABAQUS linear Drucker-Prager data: beta, K, psi (deg) and the shear yield stress."""

    beta: float
    K: float
    psi: float
    shear_yield: float


def drucker_prager_cards(alpha: float, k: float) -> DruckerPragerCards:
    """``tan(beta) = 3 sqrt(3) alpha``, ``d = sqrt(3) k``.

    Thesis eq 5.14 against ABAQUS's linear criterion ``F = t - p tan(beta) - d``.
    """
    beta = math.degrees(math.atan(3.0 * SQRT3 * alpha))
    return DruckerPragerCards(beta=beta, K=1.0, psi=beta, shear_yield=k)


@dataclass(frozen=True)
class CapCards:
    """ABAQUS *CAP PLASTICITY data and the *CAP HARDENING table (p_b, eps_vol^pl)."""

    d: float
    beta: float
    R: float
    eps0: float
    transition: float
    K: float
    hardening: tuple[tuple[float, float], ...]


def cap_cards(alpha: float, k: float, R: float, W: float, D: float, X0: float) -> CapCards:
    """Thesis eqs 5.25 (cap) and 4.14 (hardening) in ABAQUS's parameters (module docstring)."""
    beta = math.degrees(math.atan(3.0 * SQRT3 * alpha))
    x_min = R * k
    X0 = max(X0, x_min)

    def eps_of(pb: float) -> float:
        return W * (1.0 - math.exp(-D * pb))

    pb_min = x_min / 3.0
    # p_b from the flat start to 99 % of W, quadratically spaced: dense at the low stresses
    # of a column, where the curve bends most in (eps, p_b) relative to its value
    pb_max = max(-math.log(0.01) / D, 2.0 * pb_min)
    s = np.linspace(0.0, 1.0, HARDENING_POINTS)
    pbs = pb_min + (pb_max - pb_min) * s**2
    table = [(pb_min, 0.0)] if eps_of(pb_min) > 0 else []
    for pb in pbs:
        e = eps_of(float(pb))
        if not table or e > table[-1][1]:
            table.append((float(pb), e))
    return CapCards(d=SQRT3 * k, beta=beta, R=R / (3.0 * SQRT3), eps0=eps_of(X0 / 3.0),
                    transition=0.0, K=1.0, hardening=tuple(table))


def density(unit_weight: float) -> float:
    """Mass density in t/mm^3 for ``*DENSITY`` (with GRAV at g = 9810 mm/s^2)."""
    return unit_weight / STANDARD_GRAVITY


#: material models each dialect can write
DIALECT_MODELS = {"abaqus": ("elastic", "drucker-prager", "cap", "cap-thesis"),
                  "calculix": ("elastic",)}


def substitution_note(model: str) -> str:
    """The note of a deck whose material is the elastic part of ``model`` (CalculiX)."""
    return (f"CalculiX has no Drucker-Prager or cap plasticity: material model '{model}' "
            "exported as its elastic part only (--substitute-elastic)")


def check_dialect(model: str, dialect: str, substitute_elastic: bool = False) -> str:
    """The model the deck writes: ``model``, or ``elastic`` where the dialect lacks it and
    ``substitute_elastic`` asks for its elastic part; else an :class:`InputError`."""
    if model in DIALECT_MODELS.get(dialect, (model,)):
        return model
    if substitute_elastic:
        return "elastic"
    raise InputError(
        f"CalculiX has no '{model}' material (no Drucker-Prager, no cap): export with "
        "--set material.model=elastic, or --substitute-elastic to write its elastic part",
        field="material.model")


def write_material(deck: Deck, name: str, material: Any, model: str, dialect: str,
                   unit_weight: float) -> str | None:
    """``*MATERIAL`` cards of the case's material (``case.material``) under ``model``.

    A model the dialect cannot express (CalculiX: no cap, no Drucker-Prager)
    raises :class:`InputError` (:func:`check_dialect`). Returns None.
    """
    from granucol.constitutive import drucker_prager_constants

    check_dialect(model, dialect)
    deck.keyword("MATERIAL", name=name)
    deck.keyword("ELASTIC")
    deck.data(material.E, material.nu)
    if unit_weight > 0:
        deck.keyword("DENSITY")
        deck.data(density(unit_weight))
    if model == "elastic":
        return None
    alpha, k = drucker_prager_constants(material.phi_rad, material.cohesion, material.dp_matching)
    if model == "drucker-prager":
        dp = drucker_prager_cards(alpha, k)
        deck.comment(f"granucol Drucker-Prager alpha = {alpha:.6g}, k = {k:.6g} MPa (eq 5.14)")
        deck.keyword("DRUCKER PRAGER", shear_criterion="LINEAR")
        deck.data(dp.beta, dp.K, dp.psi)
        deck.keyword("DRUCKER PRAGER HARDENING", type="SHEAR")
        deck.data(dp.shear_yield, 0.0)
        return None
    cap = material.cap
    cc = cap_cards(alpha, k, cap.R, cap.W, cap.D, cap.X0)
    deck.comment(f"granucol cap alpha = {alpha:.6g}, k = {k:.6g} MPa, R = {cap.R:g}, "
                 f"W = {cap.W:g}, D = {cap.D:g} 1/MPa, X0 = {cap.X0:g} MPa (eqs 5.25, 4.14)")
    if model == "cap-thesis":
        deck.comment("cap-thesis (Appendix B algorithm) has the same surfaces as cap")
    deck.keyword("CAP PLASTICITY")
    deck.data(cc.d, cc.beta, cc.R, cc.eps0, cc.transition, cc.K)
    deck.keyword("CAP HARDENING")
    deck.rows(cc.hardening)
    return None


def mapping_table() -> list[tuple[str, str, str]]:
    """(granucol, ABAQUS card and field, relation): the table of docs/verification.md."""
    return [
        ("E, nu", "*ELASTIC: E, nu", "same"),
        ("unit weight gamma", "*DENSITY rho + *DLOAD GRAV g", "rho = gamma / 9810 mm/s^2"),
        ("alpha (eqs 5.15-5.17)", "*DRUCKER PRAGER beta", "tan(beta) = 3 sqrt(3) alpha"),
        ("(circular cone)", "*DRUCKER PRAGER K", "K = 1"),
        ("associated flow", "*DRUCKER PRAGER psi", "psi = beta"),
        ("k", "*DRUCKER PRAGER HARDENING, TYPE=SHEAR tau", "tau = k (d = sqrt(3) k)"),
        ("k", "*CAP PLASTICITY d", "d = sqrt(3) k"),
        ("R (eq 5.25)", "*CAP PLASTICITY R", "R_abq = R / (3 sqrt(3))"),
        ("X0", "*CAP PLASTICITY eps_vol^pl|0", "W [1 - exp(-D X0 / 3)]"),
        ("(sharp corner)", "*CAP PLASTICITY alpha", "0"),
        ("W, D (eq 4.14)", "*CAP HARDENING p_b, eps_vol^pl",
         "p_b = -ln(1 - eps / W) / D, p_b >= R k / 3"),
    ]
