"""Janssen's bin analysis (thesis section 2.2, eqs 2.10-2.22, and eq 6.7).

Depth ``z`` is measured down from the top of the column (mm). All stresses
are compression-positive (MPa). The slice equilibrium (eq 2.10) of a column
of radius R with lateral stress ratio K = sigma_r / sigma_z (eq 2.11) and
Coulomb wall friction tau_w = mu sigma_r (eq 2.1) reads

    d sigma_z / dz = gamma - s (2 / R) mu K sigma_z,

with s = +1 when the column moves (or tends to move) down the tube, so that
the wall friction acts upwards on it (filling, a top push, Fig 6.16), and
s = -1 when it is pushed up (the upside-down test of Fig 4.14). With
constant K and mu and the decay rate a = 2 mu K / R the s = +1 solution is
eq 2.12

    sigma_z(z) = gamma / a (1 - exp(-a z)) + sigma_0 exp(-a z),

with sigma_r = K sigma_z (eq 2.13) and tau_w = mu K sigma_z (eq 2.14); at
depth sigma_z -> gamma R / (2 mu K) and tau_w -> gamma R / 2 (eqs 2.15, 2.16).

The generalized model (:class:`JanssenColumn`) takes a depth-dependent K(z)
and a stress-dependent wall friction mu(sigma_r) (measured in section 4.1)
and integrates the same slice equilibrium with scipy; for constant K and mu
it uses the closed forms.

The package: :mod:`~granucol.janssen.formulas` (closed forms, K rules, wall regime),
:mod:`~granucol.janssen.column` (:class:`JanssenColumn`, spring design, the case API),
:mod:`~granucol.janssen.bounds` (:func:`mobilization_bounds`).

A dilating wall (``wall.dilation_angle``, ``wall.dilation_limit``) raises the wall normal
stress at failure by Delta sigma_r = 4 G Delta r / D (:func:`icp_stress_rise`), sigma_r =
K sigma_z + Delta sigma_r in the slice equilibrium of the push
(:func:`mobilization_stress`'s ``wall_stress_rise``).
"""

from __future__ import annotations

from granucol.janssen.bounds import MobilizationBounds, mobilization_bounds
from granucol.janssen.column import (
    JanssenColumn,
    SpringDesign,
    column_from_case,
    profile,
    profile_values,
    spring_design,
)
from granucol.janssen.formulas import (
    MAX_EXPONENT,
    ArrayLike,
    Direction,
    WallRegime,
    compressed_length,
    cylinder_stress_rise,
    decay_rate,
    dilation_stress_rise,
    effective_mu_k,
    icp_stress_rise,
    k_value,
    mobilization_stress,
    overflow_field,
    sigma_r,
    sigma_z,
    tau_w,
    wall_regime,
    wall_regime_of_case,
)

__all__ = [
    "ArrayLike",
    "Direction",
    "JanssenColumn",
    "MAX_EXPONENT",
    "MobilizationBounds",
    "SpringDesign",
    "WallRegime",
    "column_from_case",
    "compressed_length",
    "cylinder_stress_rise",
    "decay_rate",
    "dilation_stress_rise",
    "icp_stress_rise",
    "k_value",
    "mobilization_bounds",
    "effective_mu_k",
    "mobilization_stress",
    "overflow_field",
    "profile",
    "profile_values",
    "sigma_r",
    "sigma_z",
    "spring_design",
    "tau_w",
    "wall_regime",
    "wall_regime_of_case",
]
